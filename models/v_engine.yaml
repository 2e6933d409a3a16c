# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The four-piston V-engine of manual chapter 4 (sections 4.2 and 4.3), joined from four copies
# of models/piston.yaml (AttachLinkage). Each copy is translated along the crankshaft by
# 0, d, 2d, 3d (In[64]-In[65], placement relative to the piston's own, which stands it upright
# and inclines it by its phi); phi is replaced by phi1..phi4 (In[70]) and p1, the crank's joint
# pose, stays one parameter per piston (p1, p1$1, p1$2, p1$3 in the manual; piston1.p1 ...
# piston4.p1 here). CommonParameters -> {l0, l1, l2, loffs, theta1, d} (In[72]): the four
# cranks share the single driving variable theta1. The values are those of In[74]: a 45deg V
# (phi -45, 45, -45, 45 deg) with crank phases 0, 90, -90, 0 deg.
# Simple parameters (Out[73]): d, l0, l1, l2, loffs, piston1.p1 .. piston4.p1, phi1 .. phi4.
name: V-Engine
units: {length: mm}
parameters:
  d: 70              # distance between the pistons along the crankshaft
  l0: 15
  l1: 45             # crank radius
  l2: 100            # connecting rod length
  loffs: 0
  phi1: -45deg       # inclinations of the four cylinders (In[74])
  phi2: 45deg
  phi3: -45deg
  phi4: 45deg
attach:
  - model: piston.yaml
    as: piston1
    common: [l0, l1, l2, loffs, theta1, d]
    parameters: {phi: phi1, p1: 0deg}
  - model: piston.yaml
    as: piston2
    placement: {translate: [d, 0, 0]}
    common: [l0, l1, l2, loffs, theta1, d]
    parameters: {phi: phi2, p1: 90deg}
  - model: piston.yaml
    as: piston3
    placement: {translate: [2*d, 0, 0]}
    common: [l0, l1, l2, loffs, theta1, d]
    parameters: {phi: phi3, p1: -90deg}
  - model: piston.yaml
    as: piston4
    placement: {translate: [3*d, 0, 0]}
    common: [l0, l1, l2, loffs, theta1, d]
    parameters: {phi: phi4, p1: 0deg}
drive: {theta1: 0deg}
geometry:
  Workbench:                    # the crankshaft axis (global x) through the four cranks
    - cylinder: {radius: 8, height: 3*d + 80}
      transform: {rotate: {axis: y, angle: 90deg}, translate: [1.5*d, 0, 0]}
      color: [0.6, 0.6, 0.6]
motions:
  run:                          # AnimateLinkage[vEngine, {{theta1 -> 0}, {theta1 -> 310deg}}, Resolution -> 5]
    keyframes: [{theta1: 0deg}, {theta1: 310deg}]
    resolution: 5
expect:
  mobility: 1
  loops: 4
  driving_variables: [theta1]

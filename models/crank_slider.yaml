# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The crank-slider mechanism of manual sections 1.3 and 2.4 (crankSliderMechanism.txt).
# Kinematic graph: Ground - Workbench - Crank - ConnectingRod - Slider - Workbench
# (5 links, 5 pairs, one loop). The parameters are those the manual lists in section 4.1
# ({p1 -> 0, l1 -> 5, l2 -> 10, l0 -> 15, loffs -> 0}); the pairs are reconstructed from the
# $LinkGroundTransformation record (section 2.5) and the constraint equations of the
# TranslationalJoint-4 (section 2.4.1):
#   l0 Sin[p1+t1+t2+t3] == loffs Cos[p1+t1+t2+t3] + l2 Sin[t3] + l1 Sin[t2+t3],
#   Cos[p1+t1+t2+t3] == 1
# i.e. the slider runs along the workbench x-axis, offset by loffs, and keeps its orientation.
name: CrankSlider
parameters:
  p1: 0              # joint pose (offset) of the crank's rotational joint
  l1: 5              # crank length
  l2: 10             # connecting rod length
  l0: 15             # x of the slider guide marker on the workbench (the slider's place at theta1 = 0)
  loffs: 0           # offset of the slider axis from the crank centre
pairs:
  - type: rotational            # RotationalJoint-1: Workbench -> Crank, Rz(p1 + theta1)
    variables: [theta1]
    lower: Workbench
    upper: Crank
    pose: {theta1: p1}
  - type: rotational            # RotationalJoint-2: crank pin
    variables: [theta2]
    lower: {link: Crank, marker: {translate: [l1, 0, 0]}}
    upper: ConnectingRod
  - type: rotational            # RotationalJoint-3: wrist pin
    variables: [theta3]
    lower: {link: ConnectingRod, marker: {translate: [l2, 0, 0]}}
    upper: Slider
  - type: translational         # TranslationalJoint-4 closes the loop: 2 non-redundant equations
    variables: [s]
    lower: {link: Workbench, marker: {origin: [l0, loffs, 0], z: [1, 0, 0]}}
    upper: {link: Slider, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    loop_variables: [theta2, theta3]
# Section 2.4.1: SetDrivingVariablesTo[crankSliderMechanism, {theta1 -> 30 deg}].
# Exact solution: theta2 = -30deg - asin(1/4) = -0.776279, theta3 = asin(1/4) = 0.252680
# (the manual prints -0.77638 and 0.253774: its Cos[..] == 1 equation is a double root).
drive: {theta1: 30deg}
geometry:
  Workbench:                    # pivot of the crank and the two rails of the slider guide
    - sphere: {radius: 0.6}
      color: [0.75, 0.75, 0.75]
    - box: {size: [20, 0.5, 0.5]}
      transform: {translate: [12, loffs + 4.25, 0]}
      color: [0.75, 0.75, 0.75]
    - box: {size: [20, 0.5, 0.5]}
      transform: {translate: [12, loffs - 4.25, 0]}
      color: [0.75, 0.75, 0.75]
  Crank:                        # the manual draws Line[{{0,0,0},{l1,0,0}}] in RGBColor[0, 0.5, 0.25]
    - link_shape: {length: l1, r1: 0.6, r2: 0.6, width: 0.2}
      color: [0, 0.5, 0.25]
  ConnectingRod:
    - link_shape: {length: l2, r1: 0.6, r2: 0.6, width: 0.2}
      transform: {translate: [0, 0, 0.3]}
      color: [0.5, 0.5, 1]
  Slider:                       # the block spanned by the manual's markers {-2,+-4,0}, {6,+-4,0}
    - box: {size: [8, 8, 1]}
      transform: {translate: [2, 0, -0.3]}
      color: [0.472663, 0, 0]
motions:
  crank:                        # AnimateLinkage[crankSliderMechanism, {{t1 -> 0}, {t1 -> 2 Pi}}]
    keyframes: [{theta1: 0}, {theta1: 2*pi}]
    resolution: 10              # the default Resolution -> 10: 11 frames
expect:
  mobility: 1
  loops: 1
  driving_variables: [theta1]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A crank-rocker four-bar with a gas strut from a frame anchor S to the middle of the rocker
# (a tailgate or hood linkage). Not a model of the manual: it exercises implicit derived
# parameters (the manual's $DerivedParametersB, section 2.4: "g[y, x1, x2, ...] = 0, y is an
# implicitly defined variable"). The strut is described in polar form by its extension e
# (relative to the free length L0) and its inclination psi, defined implicitly by
#   (P - S) / L0 = (1 + e) (cos psi, sin psi),   P = C + (c/2) (cos, sin)(phi + beta + gamma)
# where C = a (cos, sin)(phi) + b (cos, sin)(phi + beta) is the coupler-rocker pin. The two
# equations use the driving variable phi and the loop variables beta, gamma, so they are
# solved together with the loop (pose, motions) and differentiated with it (rates).
# Grashof crank-rocker: a + b = 160 <= c + d = 180, the crank a is the shortest link.
name: StrutRocker
units: {length: mm}
workbench: Frame
parameters:
  a: 40              # crank A-B
  b: 120             # coupler B-C
  c: 80              # rocker C-D
  d: 100             # frame A-D
  sx: 20             # strut anchor S on the frame
  sy: 110
  L0: 90             # strut free length
derived:
  r: c/2             # the strut's pin P on the rocker, from C towards D
implicit:
  - variables: [e, psi]
    equations:
      - "(a*cos(phi) + b*cos(phi + beta) + r*cos(phi + beta + gamma) - sx)/L0 = (1 + e)*cos(psi)"
      - "(a*sin(phi) + b*sin(phi + beta) + r*sin(phi + beta + gamma) - sy)/L0 = (1 + e)*sin(psi)"
pairs:
  - type: rotational            # A: the crank on the frame
    variables: [phi]
    lower: Frame
    upper: Crank
  - type: rotational            # B: crank pin
    variables: [beta]
    lower: {link: Crank, marker: {translate: [a, 0, 0]}}
    upper: Coupler
  - type: rotational            # C: coupler-rocker pin; the rocker's x-axis points from C to D
    variables: [gamma]
    lower: {link: Coupler, marker: {translate: [b, 0, 0]}}
    upper: Rocker
  - type: rotational            # D: the rocker on the frame closes the loop
    variables: [delta]
    lower: {link: Frame, marker: {translate: [d, 0, 0]}}
    upper: {link: Rocker, marker: {translate: [c, 0, 0]}}
# the open branch (C above the line B-D); e and psi start from 0 and close at
# e = 0.35349, psi = -37.27deg (the strut points down and right, from S to P)
drive: {phi: 60deg, beta: -0.72648, gamma: -2.32884}
geometry:
  Frame:
    - link_shape: {length: d, r1: 4, r2: 4, width: 2}
      transform: {translate: [0, 0, -3]}
      color: [0.75, 0.75, 0.75]
    - sphere: {radius: 4}
      transform: {translate: [sx, sy, 3]}
      color: [0.3, 0.3, 0.3]
  Crank:
    - link_shape: {length: a, r1: 4, r2: 4, width: 2}
      color: [1, 0.8, 0]
  Coupler:
    - link_shape: {length: b, r1: 4, r2: 4, width: 2}
      transform: {translate: [0, 0, 3]}
      color: [0.5, 0.5, 1]
  Rocker:
    - link_shape: {length: c, r1: 4, r2: 4, width: 2}
      color: [0.5, 0, 0.9]
    - sphere: {radius: 3}
      transform: {translate: [r, 0, 3]}
      color: [0.3, 0.3, 0.3]
motions:
  crank:                        # one crank turn, 36 segments: 37 frames
    keyframes: [{phi: 0deg}, {phi: 360deg}]
    resolution: 36
expect:
  mobility: 1
  loops: 1
  driving_variables: [phi]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# Theo Jansen's Strandbeest leg with his "holy numbers" (one degree of freedom: the crank).
# Points: crank centre O (the frame's origin), fixed pivot B = (-a, -l), crank pin A (|OA| = m),
# C, D, E, F and the foot G. Bars: j = AC, k = AD, c = BD, f = EF; the triangle B-C-E
# (sides b = BC, d = BE, e = CE) turns about B; the leg triangle D-F-G (sides g = DF, h = FG,
# i = DG) hangs at D. Three loops, each closed at a pivot. The linkage is a chain of three
# RRR dyads: (rod_j, triangle) from A and B, (rod_k, rocker_c) from A and B, then
# (rod_f, leg) from E and D.
name: JansenLeg
workbench: frame
parameters:
  a: 38
  b: 41.5
  c: 39.3
  d: 40.1
  e: 55.8
  f: 39.4
  g: 36.7
  h: 65.7
  i: 49
  j: 50
  k: 61.9
  l: 7.8
  m: 15
derived:                 # E in the triangle's frame (origin B, C on its x-axis), G in the leg's
  tri_x: (b^2 + d^2 - e^2)/(2*b)
  tri_y: sqrt(d^2 - tri_x^2)
  leg_x: (g^2 + i^2 - h^2)/(2*g)
  leg_y: sqrt(i^2 - leg_x^2)
pairs:
  - {type: rotational, name: O, variables: [theta], lower: frame, upper: crank}
  - type: rotational
    name: A1
    variables: [q_j]
    lower: {link: crank, marker: {translate: [m, 0, 0]}}
    upper: rod_j
  - type: rotational
    name: C
    variables: [q_c]
    lower: {link: rod_j, marker: {translate: [j, 0, 0]}}
    upper: {link: triangle, marker: {translate: [b, 0, 0]}}
  - type: rotational              # closes the first loop at the fixed pivot B
    name: B1
    variables: [q_b1]
    lower: {link: frame, marker: {translate: [-a, -l, 0]}}
    upper: triangle
    loop_variables: [q_j, q_c]
  - type: rotational
    name: A2
    variables: [q_k]
    lower: {link: crank, marker: {translate: [m, 0, 0]}}
    upper: rod_k
  - type: rotational
    name: D1
    variables: [q_d]
    lower: {link: rod_k, marker: {translate: [k, 0, 0]}}
    upper: {link: rocker_c, marker: {translate: [c, 0, 0]}}
  - type: rotational              # closes the second loop at B
    name: B2
    variables: [q_b2]
    lower: {link: frame, marker: {translate: [-a, -l, 0]}}
    upper: rocker_c
    loop_variables: [q_k, q_d]
  - type: rotational
    name: E
    variables: [q_e]
    lower: {link: triangle, marker: {translate: [tri_x, tri_y, 0]}}
    upper: rod_f
  - type: rotational
    name: F
    variables: [q_f]
    lower: {link: rod_f, marker: {translate: [f, 0, 0]}}
    upper: {link: leg, marker: {translate: [g, 0, 0]}}
  - type: rotational              # closes the third loop at D, on the rocker
    name: D2
    variables: [q_d2]
    lower: {link: rocker_c, marker: {translate: [c, 0, 0]}}
    upper: leg
    loop_variables: [q_e, q_f]
# crank along +x; the assembly of Jansen's figure (C above, D below, E and F to the left,
# the foot G at the bottom)
drive: {theta: 0deg, q_j: 2.4659, q_c: -1.2389, q_k: -2.3155, q_d: 1.0296, q_e: -2.3918,
        q_f: -2.4727}
geometry:
  frame:
    - sphere: {radius: 2}
      color: [0.6, 0.6, 0.6]
    - sphere: {radius: 2}
      transform: {translate: [-a, -l, 0]}
      color: [0.6, 0.6, 0.6]
  crank:
    - link_shape: {length: m, r1: 2, r2: 1.5, width: 1}
      color: [0.9, 0.3, 0.1]
  rod_j:
    - link_shape: {length: j, r1: 1.2, r2: 1.2, width: 0.8}
      transform: {translate: [0, 0, 1]}
      color: [0.2, 0.5, 0.9]
  rod_k:
    - link_shape: {length: k, r1: 1.2, r2: 1.2, width: 0.8}
      transform: {translate: [0, 0, -1]}
      color: [0.2, 0.5, 0.9]
  triangle:
    - polygon: {points: [[0, 0, 0], [b, 0, 0], [tri_x, tri_y, 0]]}
      color: [0.3, 0.7, 0.3]
  rocker_c:
    - link_shape: {length: c, r1: 1.2, r2: 1.2, width: 0.8}
      transform: {translate: [0, 0, 2]}
      color: [0.8, 0.7, 0.2]
  rod_f:
    - link_shape: {length: f, r1: 1.2, r2: 1.2, width: 0.8}
      transform: {translate: [0, 0, 1]}
      color: [0.2, 0.5, 0.9]
  leg:
    - polygon: {points: [[0, 0, 0], [g, 0, 0], [leg_x, leg_y, 0]]}
      color: [0.3, 0.7, 0.3]
motions:
  walk:
    keyframes: [{theta: 0deg}, {theta: 360deg}]
    resolution: 72
    trace: [{link: leg, point: [leg_x, leg_y, 0]}]
expect:
  mobility: 1
  loops: 3
  driving_variables: [theta]

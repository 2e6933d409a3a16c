# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A planar 3-RRR parallel manipulator: a triangular moving platform held by three legs, each
# an actuated revolute joint on the base (t1, t2, t3), a proximal link, a passive elbow
# (u1, u2, u3), a distal link and a passive revolute joint on the platform.
# Base pivots A_k on a circle of radius baseRadius at 90deg, 210deg and 330deg; platform
# pivots C_k on a circle of radius platformRadius at the same angles in the platform frame.
# Each joint frame's x-axis points radially outward, so t_k = 180deg points the proximal
# link at the centre.
# Spanning tree: leg 1 carries the platform (t1, u1, w1); legs 2 and 3 are open chains
# (t2, u2 and t3, u3) closed on the platform by their third revolute joints: 7 tree
# variables, 2 loops with 2 non-redundant (planar) equations each, mobility 3. With
# `actuated: [t1, t2, t3]` the compiler takes u1, w1, u2, u3 as the loop variables itself.
# The drive: pose is the home pose: the platform centred, at angle 0, every elbow bent the
# same way (t_k = 180deg - acos(3.5/5), u_k = 2 acos(3.5/5), w1 = t1). With the actuators
# held there the platform has 2 assembly modes (its forward kinematics; `linkc modes`
# lists them): expect: pins the home pose as mode 1.
name: RRR3
workbench: base
parameters:
  baseRadius: 10
  platformRadius: 3
  proximal: 5          # A_k B_k
  distal: 5            # B_k C_k
pairs:
  - type: rotational                         # leg 1, the actuated base joint at A_1 (90deg)
    name: A1
    variables: [t1]
    lower: {link: base, marker: [{rotate: {axis: z, angle: 90deg}}, {translate: [baseRadius, 0, 0]}]}
    upper: proximal1
  - type: rotational                         # leg 1 elbow B_1
    name: B1
    variables: [u1]
    lower: {link: proximal1, marker: {translate: [proximal, 0, 0]}}
    upper: distal1
  - type: rotational                         # leg 1 on the platform, C_1 (a tree pair)
    name: C1
    variables: [w1]
    lower: {link: distal1, marker: {translate: [distal, 0, 0]}}
    upper: {link: platform, marker: [{rotate: {axis: z, angle: 90deg}}, {translate: [platformRadius, 0, 0]}]}
  - type: rotational                         # leg 2 at A_2 (210deg)
    name: A2
    variables: [t2]
    lower: {link: base, marker: [{rotate: {axis: z, angle: 210deg}}, {translate: [baseRadius, 0, 0]}]}
    upper: proximal2
  - type: rotational
    name: B2
    variables: [u2]
    lower: {link: proximal2, marker: {translate: [proximal, 0, 0]}}
    upper: distal2
  - type: rotational                         # leg 3 at A_3 (330deg)
    name: A3
    variables: [t3]
    lower: {link: base, marker: [{rotate: {axis: z, angle: 330deg}}, {translate: [baseRadius, 0, 0]}]}
    upper: proximal3
  - type: rotational
    name: B3
    variables: [u3]
    lower: {link: proximal3, marker: {translate: [proximal, 0, 0]}}
    upper: distal3
  - type: rotational                         # C_2 closes the loop of leg 2
    name: C2
    variables: [w2]
    lower: {link: distal2, marker: {translate: [distal, 0, 0]}}
    upper: {link: platform, marker: [{rotate: {axis: z, angle: 210deg}}, {translate: [platformRadius, 0, 0]}]}
  - type: rotational                         # C_3 closes the loop of leg 3
    name: C3
    variables: [w3]
    lower: {link: distal3, marker: {translate: [distal, 0, 0]}}
    upper: {link: platform, marker: [{rotate: {axis: z, angle: 330deg}}, {translate: [platformRadius, 0, 0]}]}
actuated: [t1, t2, t3]
drive:
  t1: 134.427deg
  t2: 134.427deg
  t3: 134.427deg
  u1: 91.146deg
  u2: 91.146deg
  u3: 91.146deg
  w1: 134.427deg
geometry:
  base:                                      # the triangle of the base pivots
    - polygon:
        points:
          - [0, baseRadius, 0]
          - [-sqrt(3)/2*baseRadius, -baseRadius/2, 0]
          - [sqrt(3)/2*baseRadius, -baseRadius/2, 0]
      transform: {translate: [0, 0, -0.4]}
      color: [0.75, 0.75, 0.75]
  proximal1: [{link_shape: {length: proximal, r1: 0.6, r2: 0.5, width: 0.2}, color: steelblue}]
  proximal2: [{link_shape: {length: proximal, r1: 0.6, r2: 0.5, width: 0.2}, color: steelblue}]
  proximal3: [{link_shape: {length: proximal, r1: 0.6, r2: 0.5, width: 0.2}, color: steelblue}]
  distal1: [{link_shape: {length: distal, r1: 0.5, r2: 0.5, width: 0.2}, transform: {translate: [0, 0, 0.25]}, color: orange}]
  distal2: [{link_shape: {length: distal, r1: 0.5, r2: 0.5, width: 0.2}, transform: {translate: [0, 0, 0.25]}, color: orange}]
  distal3: [{link_shape: {length: distal, r1: 0.5, r2: 0.5, width: 0.2}, transform: {translate: [0, 0, 0.25]}, color: orange}]
  platform:                                  # the triangle of the platform pivots
    - polygon:
        points:
          - [0, platformRadius, 0]
          - [-sqrt(3)/2*platformRadius, -platformRadius/2, 0]
          - [sqrt(3)/2*platformRadius, -platformRadius/2, 0]
      transform: {translate: [0, 0, 0.5]}
      color: crimson
motions:
  swing:                                     # the actuators in turn; the platform translates and turns
    keyframes:
      - {t1: 134.427deg, t2: 134.427deg, t3: 134.427deg}
      - {t1: 150deg, t2: 125deg, t3: 134.427deg}
      - {t1: 134.427deg, t2: 145deg, t3: 120deg}
      - {t1: 134.427deg, t2: 134.427deg, t3: 134.427deg}
    resolution: 12
    trace: [{link: platform, point: [0, 0, 0]}]
expect:
  mobility: 3
  loops: 2
  driving_variables: [t1, t2, t3]
  mode: 1

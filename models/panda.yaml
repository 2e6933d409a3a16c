# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# Franka Emika Panda, a 7-joint arm, from Franka's published kinematics (Craig's modified
# Denavit-Hartenberg convention, metres; also rtb.models.DH.Panda):
#        a(i-1)   d(i)    alpha(i-1)  theta(i)
#   1    0        0.333   0           q1
#   2    0        0       -90deg      q2
#   3    0        0.316   90deg       q3
#   4    0.0825   0       90deg       q4
#   5    -0.0825  0.384   -90deg      q5
#   6    0        0       90deg       q6
#   7    0.088    0       90deg       q7
#   flange        0.107
# Each pair's lower marker is Tx(a) Rx(alpha) Tz(d); the joint turns about its z axis. The
# hand's tool frame sits 0.1034 m beyond the flange, turned -45deg about z.
# Axes 1-3 meet in the shoulder and axes 5 and 6 meet; with q7 kept as an input the other six
# joints have a closed form (the spherical shoulder seen from the hand: 8 branches):
#   linkc ik models/panda.yaml --base link0 --end hand --free q7
# (With q3 as the free joint instead, axes 1, 2 meet and 5, 6 meet but no three are
# concurrent or parallel: IK-Geo classes that as a one-dimensional search, no closed form.)
name: Panda
units: {length: m}
workbench: link0
parameters:
  d1: 0.333
  d3: 0.316
  a4: 0.0825
  a5: -0.0825
  d5: 0.384
  a7: 0.088
  flange: 0.107
  hand: 0.1034
pairs:
  - type: rotational
    variables: [q1]
    lower: {link: link0, marker: {translate: [0, 0, d1]}}
    upper: link1
    limits: {q1: [-2.8973, 2.8973]}
  - type: rotational
    variables: [q2]
    lower: {link: link1, marker: {rotate: {axis: x, angle: -90deg}}}
    upper: link2
    limits: {q2: [-1.7628, 1.7628]}
  - type: rotational
    variables: [q3]
    lower: {link: link2, marker: [{rotate: {axis: x, angle: 90deg}}, {translate: [0, 0, d3]}]}
    upper: link3
    limits: {q3: [-2.8973, 2.8973]}
  - type: rotational
    variables: [q4]
    lower: {link: link3, marker: [{translate: [a4, 0, 0]}, {rotate: {axis: x, angle: 90deg}}]}
    upper: link4
    limits: {q4: [-3.0718, -0.0698]}
  - type: rotational
    variables: [q5]
    lower: {link: link4, marker: [{translate: [a5, 0, 0]}, {rotate: {axis: x, angle: -90deg}},
                                  {translate: [0, 0, d5]}]}
    upper: link5
    limits: {q5: [-2.8973, 2.8973]}
  - type: rotational
    variables: [q6]
    lower: {link: link5, marker: {rotate: {axis: x, angle: 90deg}}}
    upper: link6
    limits: {q6: [-0.0175, 3.7525]}
  - type: rotational
    variables: [q7]
    lower: {link: link6, marker: [{translate: [a7, 0, 0]}, {rotate: {axis: x, angle: 90deg}}]}
    upper: link7
    limits: {q7: [-2.8973, 2.8973]}
  - type: fixed
    name: flange
    lower: {link: link7, marker: {translate: [0, 0, flange]}}
    upper: link8
  - type: fixed
    name: hand_tcp
    lower: {link: link8, marker: [{translate: [0, 0, hand]}, {rotate: {axis: z, angle: -45deg}}]}
    upper: hand
drive: {q1: 0, q2: -0.3, q3: 0, q4: -2.2, q5: 0, q6: 2.0, q7: 45deg}
geometry:
  link0:
    - cylinder: {radius: 0.08, height: d1}
      transform: {translate: [0, 0, d1/2]}
      color: [0.9, 0.9, 0.92]
  link1:
    - sphere: {radius: 0.07}
      color: [0.9, 0.9, 0.92]
  link2:                         # upper arm: link3's origin is d3 along -y of link2
    - cylinder: {radius: 0.06, height: d3}
      transform: {rotate: {axis: x, angle: 90deg}, translate: [0, -d3/2, 0]}
      color: [0.9, 0.9, 0.92]
  link3:
    - box: {size: [a4, 0.08, 0.08]}
      transform: {translate: [a4/2, 0, 0]}
      color: [0.9, 0.9, 0.92]
  link4:                         # forearm: link5's origin is at (a5, d5, 0) in link4
    - box: {size: [0.07, d5, 0.07]}
      transform: {translate: [a5, d5/2, 0]}
      color: [0.9, 0.9, 0.92]
  link5:
    - sphere: {radius: 0.06}
      color: [0.2, 0.2, 0.22]
  link6:
    - box: {size: [a7, 0.07, 0.07]}
      transform: {translate: [a7/2, 0, 0]}
      color: [0.9, 0.9, 0.92]
  link7:
    - cylinder: {radius: 0.045, height: flange}
      transform: {translate: [0, 0, flange/2]}
      color: [0.2, 0.2, 0.22]
  hand:
    - box: {size: [0.2, 0.06, 0.06]}
      transform: {translate: [0, 0, -0.06]}
      color: [0.9, 0.9, 0.92]
    - marker: {size: 0.08}
motions:
  nod:
    keyframes:
      - {q2: -0.3, q4: -2.2}
      - {q2: 0.3, q4: -1.6, q7: 0}
    resolution: 4
expect:
  mobility: 7
  loops: 0
  driving_variables: [q1, q2, q3, q4, q5, q6, q7]

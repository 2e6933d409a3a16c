# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# Universal Robots UR5 from its public Denavit-Hartenberg table (standard convention,
# metres; Universal Robots, "DH parameters for calculations of kinematics and dynamics"):
#        a         d          alpha   theta
#   1    0         0.089159   90deg   q1
#   2    -0.425    0          0       q2
#   3    -0.39225  0          0       q3
#   4    0         0.10915    90deg   q4
#   5    0         0.09465    -90deg  q5
#   6    0         0.0823     0       q6
# Axes 2, 3 and 4 are parallel and axes 5 and 6 meet: `linkc ik` solves it by subproblems
# (q1 SP4, q5 SP4, q2+q3+q4 SP1, q6 SP1, q3 SP3, q2 SP1, q4 by subtraction), 8 branches:
#   linkc ik models/ur5.yaml --base base --end tool0
name: UR5
units: {length: m}
workbench: base
parameters:
  d1: 0.089159
  a2: -0.425
  a3: -0.39225
  d4: 0.10915
  d5: 0.09465
  d6: 0.0823
pairs:
  - {type: rotational, name: shoulder_pan, variables: [q1], lower: base, upper: shoulder,
     dh: {a: 0, d: d1, alpha: 90deg, theta: q1}}
  - {type: rotational, name: shoulder_lift, variables: [q2], lower: shoulder, upper: upper_arm,
     dh: {a: a2, d: 0, alpha: 0, theta: q2}}
  - {type: rotational, name: elbow, variables: [q3], lower: upper_arm, upper: forearm,
     dh: {a: a3, d: 0, alpha: 0, theta: q3}}
  - {type: rotational, name: wrist_1, variables: [q4], lower: forearm, upper: wrist1,
     dh: {a: 0, d: d4, alpha: 90deg, theta: q4}}
  - {type: rotational, name: wrist_2, variables: [q5], lower: wrist1, upper: wrist2,
     dh: {a: 0, d: d5, alpha: -90deg, theta: q5}}
  - {type: rotational, name: wrist_3, variables: [q6], lower: wrist2, upper: tool0,
     dh: {a: 0, d: d6, alpha: 0, theta: q6}}
drive: {q1: 0, q2: -90deg, q3: 90deg, q4: -90deg, q5: -90deg, q6: 0}
geometry:
  base:
    - cylinder: {radius: 0.075, height: d1}
      transform: {translate: [0, 0, d1/2]}
      color: [0.6, 0.6, 0.65]
  shoulder:                      # hub about the q2 axis
    - cylinder: {radius: 0.06, height: 0.14}
      color: [0.25, 0.5, 0.8]
  upper_arm:                     # from the shoulder (-a2, 0, 0) to the elbow
    - cylinder: {radius: 0.045, height: abs(a2)}
      transform: {rotate: {axis: y, angle: 90deg}, translate: [-a2/2, 0, 0]}
      color: [0.8, 0.8, 0.82]
    - cylinder: {radius: 0.05, height: 0.12}
      color: [0.25, 0.5, 0.8]
  forearm:
    - cylinder: {radius: 0.035, height: abs(a3)}
      transform: {rotate: {axis: y, angle: 90deg}, translate: [-a3/2, 0, 0]}
      color: [0.8, 0.8, 0.82]
    - cylinder: {radius: 0.04, height: d4}
      transform: {translate: [0, 0, d4/2]}
      color: [0.25, 0.5, 0.8]
  wrist1:
    - cylinder: {radius: 0.04, height: d5}
      transform: {translate: [0, 0, d5/2]}
      color: [0.25, 0.5, 0.8]
  wrist2:
    - cylinder: {radius: 0.04, height: d6}
      transform: {translate: [0, 0, d6/2]}
      color: [0.25, 0.5, 0.8]
  tool0:
    - cylinder: {radius: 0.032, height: 0.01}
      transform: {translate: [0, 0, -0.005]}
      color: [0.2, 0.2, 0.2]
    - marker: {size: 0.08}
motions:
  wave:
    keyframes:
      - {q1: 0, q5: -90deg}
      - {q1: 60deg, q2: -60deg, q5: -45deg, q6: 90deg}
    resolution: 4
expect:
  mobility: 6
  loops: 0
  driving_variables: [q1, q2, q3, q4, q5, q6]

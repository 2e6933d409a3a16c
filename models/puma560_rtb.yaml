# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The real PUMA 560 as Robotics Toolbox for Python models it (rtb.models.DH.Puma560, standard
# Denavit-Hartenberg, metres; kinematics from Corke & Armstrong-Helouvry 1994, the pedestal of
# 26.45 in included). Unlike the manual's idealised table (models/puma560.yaml) it has the
# forearm offset a3 = 20.3 mm next to the shoulder offset d3:
#        a       d        alpha   theta
#   1    0       0.67183  90deg   q1
#   2    0.4318  0        0       q2
#   3    0.0203  0.15005  -90deg  q3
#   4    0       0.4318   90deg   q4
#   5    0       0        -90deg  q5
#   6    0       0        0       q6
# Axes 4-6 meet in the wrist centre and axes 2 and 3 are parallel: `linkc ik` solves it by
# subproblems (q1 SP4, q3 SP3, q2 SP1, wrist q5 SP4, q4 SP1, q6 SP1), 8 branches:
#   linkc ik models/puma560_rtb.yaml --base link0 --end link6
# Link shapes are plain cylinders and boxes along the DH frames.
name: Puma560RTB
units: {length: m}
workbench: link0
parameters:
  d1: 0.67183                  # 26.45 in: mounting surface to the shoulder axis
  a2: 0.4318                   # upper arm
  a3: 0.0203                   # forearm offset
  d3: 0.15005                  # shoulder offset
  d4: 0.4318                   # forearm
pairs:
  - type: rotational
    variables: [q1]
    lower: link0
    upper: link1
    dh: {a: 0, d: d1, alpha: 90deg, theta: q1}
    limits: {q1: [-160deg, 160deg]}
  - type: rotational
    variables: [q2]
    lower: link1
    upper: link2
    dh: {a: a2, d: 0, alpha: 0, theta: q2}
    limits: {q2: [-45deg, 225deg]}
  - type: rotational
    variables: [q3]
    lower: link2
    upper: link3
    dh: {a: a3, d: d3, alpha: -90deg, theta: q3}
    limits: {q3: [-225deg, 45deg]}
  - type: rotational
    variables: [q4]
    lower: link3
    upper: link4
    dh: {a: 0, d: d4, alpha: 90deg, theta: q4}
    limits: {q4: [-110deg, 170deg]}
  - type: rotational
    variables: [q5]
    lower: link4
    upper: link5
    dh: {a: 0, d: 0, alpha: -90deg, theta: q5}
    limits: {q5: [-100deg, 100deg]}
  - type: rotational
    variables: [q6]
    lower: link5
    upper: link6
    dh: {a: 0, d: 0, alpha: 0, theta: q6}
    limits: {q6: [-266deg, 266deg]}
drive: {q1: 0, q2: 0, q3: 0, q4: 0, q5: 0, q6: 0}
geometry:
  link0:                         # pedestal up to the shoulder axis
    - cylinder: {radius: 0.1, height: d1}
      transform: {translate: [0, 0, d1/2]}
      color: [0.55, 0.55, 0.6]
  link1:                         # shoulder hub about the q2 axis (z of link1)
    - cylinder: {radius: 0.09, height: 0.16}
      color: [0.85, 0.2, 0.2]
  link2:                         # upper arm from the shoulder (-a2, 0, 0) to the elbow; d3 along z
    - box: {size: [a2, 0.08, 0.06]}
      transform: {translate: [-a2/2, 0, 0]}
      color: [0.9, 0.6, 0.2]
    - cylinder: {radius: 0.05, height: d3}
      transform: {translate: [0, 0, d3/2]}
      color: [0.9, 0.6, 0.2]
  link3:                         # elbow and forearm up to the wrist centre (d4 along z)
    - box: {size: [a3, 0.05, 0.05]}
      transform: {translate: [-a3/2, 0, 0]}
      color: [0.3, 0.7, 0.3]
    - cylinder: {radius: 0.035, height: d4}
      transform: {translate: [0, 0, d4/2]}
      color: [0.3, 0.7, 0.3]
  link4:
    - sphere: {radius: 0.04}
      color: [0.2, 0.4, 0.9]
  link5:
    - cylinder: {radius: 0.03, height: 0.05}
      color: [0.6, 0.3, 0.8]
  link6:                         # flange on the q6 axis
    - cylinder: {radius: 0.03, height: 0.02}
      transform: {translate: [0, 0, 0.01]}
      color: [0.2, 0.2, 0.2]
    - marker: {size: 0.1}
motions:
  reach:
    keyframes:
      - {q1: 0, q2: 0, q3: 0}
      - {q1: 45deg, q2: -30deg, q3: -60deg, q5: 30deg}
    resolution: 4
expect:
  mobility: 6
  loops: 0
  driving_variables: [q1, q2, q3, q4, q5, q6]

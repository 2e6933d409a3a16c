# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The Stanford arm (Scheinman, 1969) as Robotics Toolbox for Python models it
# (rtb.models.DH.Stanford, standard Denavit-Hartenberg, metres): two revolute joints whose
# axes meet, a prismatic boom d3 (12 to 50 in) and a spherical wrist.
#        a       d       alpha   theta
#   1    0       0.412   -90deg  q1
#   2    0       0.154   90deg   q2
#   3    0.0203  d3      0       -90deg       (prismatic)
#   4    0       0       -90deg  q4
#   5    0       0       90deg   q5
#   6    0       0       0       q6
# `linkc ik` solves it with the manual's templates; `--method subproblems` decomposes it: d3
# from the distance of the wrist centre to the shoulder (a quadratic), q1 SP4, q2 SP1, the
# wrist q5 SP4, q4 SP1, q6 SP1; 8 branches either way (half of them with the boom through the
# shoulder, d3 < 0, outside its limits).
#   linkc ik models/stanford_arm.yaml --base link0 --end link6 [--method subproblems]
name: StanfordArm
units: {length: m}
workbench: link0
parameters:
  d1: 0.412
  d2: 0.154
  a3: 0.0203
pairs:
  - {type: rotational, variables: [q1], lower: link0, upper: link1,
     dh: {a: 0, d: d1, alpha: -90deg, theta: q1}, limits: {q1: [-170deg, 170deg]}}
  - {type: rotational, variables: [q2], lower: link1, upper: link2,
     dh: {a: 0, d: d2, alpha: 90deg, theta: q2}, limits: {q2: [-170deg, 170deg]}}
  - {type: translational, variables: [d3], lower: link2, upper: link3,
     dh: {a: a3, d: d3, alpha: 0, theta: -90deg}, limits: {d3: [0.3048, 1.27]}}
  - {type: rotational, variables: [q4], lower: link3, upper: link4,
     dh: {a: 0, d: 0, alpha: -90deg, theta: q4}, limits: {q4: [-170deg, 170deg]}}
  - {type: rotational, variables: [q5], lower: link4, upper: link5,
     dh: {a: 0, d: 0, alpha: 90deg, theta: q5}, limits: {q5: [-90deg, 90deg]}}
  - {type: rotational, variables: [q6], lower: link5, upper: link6,
     dh: {a: 0, d: 0, alpha: 0, theta: q6}, limits: {q6: [-170deg, 170deg]}}
drive: {q1: 0, q2: 0, d3: 0.5, q4: 0, q5: 0, q6: 0}
geometry:
  link0:
    - cylinder: {radius: 0.09, height: d1}
      transform: {translate: [0, 0, d1/2]}
      color: [0.55, 0.55, 0.6]
  link1:                         # shoulder: the q2 axis (z of link1), offset d2 along it
    - cylinder: {radius: 0.08, height: d2}
      transform: {translate: [0, 0, d2/2]}
      color: [0.8, 0.3, 0.2]
  link2:                         # boom sleeve along z of link2 (the prismatic direction)
    - box: {size: [0.1, 0.1, 0.3]}
      color: [0.85, 0.6, 0.2]
  link3:                         # the boom, ending at the wrist centre
    - box: {size: [0.05, 0.05, 0.6]}
      transform: {translate: [0, 0, -0.3]}
      color: [0.8, 0.8, 0.82]
  link4:
    - sphere: {radius: 0.04}
      color: [0.2, 0.4, 0.9]
  link5:
    - cylinder: {radius: 0.03, height: 0.05}
      color: [0.6, 0.3, 0.8]
  link6:
    - cylinder: {radius: 0.03, height: 0.02}
      transform: {translate: [0, 0, 0.01]}
      color: [0.2, 0.2, 0.2]
    - marker: {size: 0.1}
motions:
  extend:
    keyframes:
      - {d3: 0.5, q1: 0}
      - {d3: 0.9, q1: 40deg, q2: 30deg, q5: 20deg}
    resolution: 4
expect:
  mobility: 6
  loops: 0
  driving_variables: [q1, q2, d3, q4, q5, q6]

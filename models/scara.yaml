# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A SCARA arm: the Adept Cobra 600 as Robotics Toolbox for Python models it
# (rtb.models.DH.Cobra600, standard Denavit-Hartenberg, metres). Three vertical revolute axes
# and a vertical quill:
#        a       d       alpha   theta
#   1    0.325   0.387   0       q1
#   2    0.275   0       180deg  q2
#   3    0       d3      0       0          (prismatic, 0 to 0.21)
#   4    0       0       0       q4
# `linkc ik` solves it with the manual's templates; `--method subproblems` decomposes it: the
# tool's rotation about the vertical (SP1), d3 linearly, the elbow q2 by SP3, q1 by SP1 and q4
# by subtraction; 2 branches (elbow left and right). A reachable target is a rotation about
# the vertical only.
#   linkc ik models/scara.yaml --base base --end quill_tip [--method subproblems]
name: Cobra600
units: {length: m}
workbench: base
parameters:
  d1: 0.387
  a1: 0.325
  a2: 0.275
pairs:
  - {type: rotational, variables: [q1], lower: base, upper: arm1,
     dh: {a: a1, d: d1, alpha: 0, theta: q1}, limits: {q1: [-50deg, 50deg]}}
  - {type: rotational, variables: [q2], lower: arm1, upper: arm2,
     dh: {a: a2, d: 0, alpha: 180deg, theta: q2}, limits: {q2: [-88deg, 88deg]}}
  - {type: translational, variables: [d3], lower: arm2, upper: quill,
     dh: {a: 0, d: d3, alpha: 0, theta: 0}, limits: {d3: [0, 0.21]}}
  - {type: rotational, variables: [q4], lower: quill, upper: quill_tip,
     dh: {a: 0, d: 0, alpha: 0, theta: q4}, limits: {q4: [-180deg, 180deg]}}
drive: {q1: 0, q2: 0, d3: 0.1, q4: 0}
geometry:
  base:
    - cylinder: {radius: 0.1, height: d1}
      transform: {translate: [0, 0, d1/2]}
      color: [0.55, 0.55, 0.6]
  arm1:                          # inner arm from the q1 axis (-a1, 0, 0) to the q2 axis
    - box: {size: [a1, 0.12, 0.06]}
      transform: {translate: [-a1/2, 0, 0]}
      color: [0.85, 0.85, 0.88]
  arm2:                          # outer arm (its z points down: alpha = 180deg)
    - box: {size: [a2, 0.1, 0.05]}
      transform: {translate: [-a2/2, 0, 0]}
      color: [0.3, 0.5, 0.85]
  quill:
    - cylinder: {radius: 0.012, height: 0.3}
      transform: {translate: [0, 0, -0.15]}
      color: [0.75, 0.75, 0.75]
  quill_tip:
    - cylinder: {radius: 0.02, height: 0.02}
      color: [0.2, 0.2, 0.2]
    - marker: {size: 0.06}
motions:
  pick:
    keyframes:
      - {q1: 0, q2: 0, d3: 0.05}
      - {q1: 30deg, q2: -60deg, d3: 0.18, q4: 90deg}
    resolution: 4
expect:
  mobility: 4
  loops: 0
  driving_variables: [q1, q2, d3, q4]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The PUMA 560 industrial robot of manual section 6.1, defined by its Denavit-Hartenberg
# table (convention Rz(theta) Tz(d) Tx(a) Rx(alpha)):
#        a    d    alpha   theta
#   1    0    d1   -pi/2   q1
#   2    a2   d2   0       q2
#   3    0    -d3  pi/2    q3
#   4    0    d4   -pi/2   q4
#   5    0    0    pi/2    q5
#   6    0    0    0       q6
# At q = 0 the LLRF origins in the Ground frame are (section 3.4, DVAnimateLinkage):
#   link1 (0, 0, 500), link2 (400, 200, 500), link3 (400, 175, 500),
#   link4 = link5 = link6 (400, 175, 825).
# The manual's CAD meshes (Puma560_link0.stl ...) are not available: cylinders and boxes
# in the manual's colours (Hue[i/6] for link i) stand in for them.
name: Puma560
units: {length: mm}
workbench: link0
parameters:
  d1: 500
  d2: 200
  a2: 400
  d3: 25
  d4: 325
pairs:
  - type: rotational
    variables: [q1]
    lower: link0
    upper: link1
    dh: {a: 0, d: d1, alpha: -pi/2, theta: q1}
  - type: rotational
    variables: [q2]
    lower: link1
    upper: link2
    dh: {a: a2, d: d2, alpha: 0, theta: q2}
  - type: rotational
    variables: [q3]
    lower: link2
    upper: link3
    dh: {a: 0, d: -d3, alpha: pi/2, theta: q3}
  - type: rotational
    variables: [q4]
    lower: link3
    upper: link4
    dh: {a: 0, d: d4, alpha: -pi/2, theta: q4}
  - type: rotational
    variables: [q5]
    lower: link4
    upper: link5
    dh: {a: 0, d: 0, alpha: pi/2, theta: q5}
  - type: rotational
    variables: [q6]
    lower: link5
    upper: link6
    dh: {a: 0, d: 0, alpha: 0, theta: q6}
drive: {q1: 0, q2: 0, q3: 0, q4: 0, q5: 0, q6: 0}
geometry:
  link0:                        # pedestal, Hue[0]
    - cylinder: {radius: 90, height: 420}
      transform: {translate: [0, 0, 210]}
      color: [1, 0, 0]
  link1:                        # turret and shoulder hub, Hue[1/6]; link1 y points down, z along the shoulder axis
    - cylinder: {radius: 80, height: 80}
      transform: {rotate: {axis: x, angle: -90deg}, translate: [0, 40, 0]}
      color: [1, 1, 0]
    - cylinder: {radius: 60, height: 200}
      transform: {translate: [0, 0, 100]}
      color: [1, 1, 0]
  link2:                        # upper arm from the shoulder (-a2, 0, 0) to the elbow, Hue[1/3]
    - box: {size: [520, 120, 80]}
      transform: {translate: [-200, 0, 0]}
      color: [0, 1, 0]
    - cylinder: {radius: 60, height: 100}
      color: [0, 1, 0]
  link3:                        # elbow and forearm along z up to the wrist centre, Hue[1/2]
    - sphere: {radius: 60}
      color: [0, 1, 1]
    - cylinder: {radius: 40, height: d4}
      transform: {translate: [0, 0, d4/2]}
      color: [0, 1, 1]
  link4:                        # wrist housing about the q5 axis, Hue[2/3]
    - cylinder: {radius: 40, height: 100}
      color: [0, 0, 1]
  link5:                        # wrist flange carrier along the q6 axis, Hue[5/6]
    - cylinder: {radius: 30, height: 60}
      transform: {translate: [0, 0, 30]}
      color: [1, 0, 1]
  link6:                        # tool along x; its tip is the trace point {150, 0, 0} of section 3.4
    - cylinder: {radius: 35, height: 10}
      transform: {translate: [0, 0, 65]}
      color: [1, 0, 0]
    - box: {size: [150, 20, 20]}
      transform: {translate: [75, 0, 0]}
      color: [1, 0, 0]
    - marker: {size: 150}
motions:
  # Section 3.4: AnimateLinkage[puma560, {{q1 -> 0}, {q2 -> -70 deg, q3 -> 160 deg},
  #   {q1 -> 130 deg, q4 -> 60 deg, q6 -> 90 deg}}, Resolution -> 5, LinkMarkers -> {"link6"},
  #   MarkerSize -> 150, TracePoints -> {"link6", {150, 0, 0}}]: 11 frames. A variable a
  # base point leaves out keeps its value from the previous base point: the manual's last
  # frame puts the link6 origin at x = -430.902 (q = 130, -70, 160, 60, 0, 90 deg).
  three_keyframes:
    keyframes:
      - {q1: 0}
      - {q2: -70deg, q3: 160deg}
      - {q1: 130deg, q4: 60deg, q6: 90deg}
    resolution: 5
    trace: [{link: link6, point: [150, 0, 0]}]
expect:
  mobility: 6
  loops: 0
  driving_variables: [q1, q2, q3, q4, q5, q6]

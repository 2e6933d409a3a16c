# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A spherical four-bar: four rotational pairs whose axes meet at the origin. Each link is an
# arc of a great circle between its two axes: the frame (base) alpha0 = 70deg, the crank
# alpha1 = 20deg, the coupler alpha2 = 60deg, the follower alpha3 = 50deg (crank-rocker:
# 20 + 70 <= 60 + 50). In closed form: one spherical dyad, the input/output equation
# A cos(phi) + B sin(phi) = C of the follower's angle phi.
name: SphericalFourBar
workbench: base
parameters:
  alpha0: 70deg
  alpha1: 20deg
  alpha2: 60deg
  alpha3: 50deg
  r: 10              # radius of the drawn arcs
pairs:
  - {type: rotational, name: input, variables: [theta], lower: base, upper: crank}
  - type: rotational
    name: crank_pin
    variables: [q_cp]
    lower: {link: crank, marker: {rotate: {axis: x, angle: alpha1}}}
    upper: coupler
  - type: rotational
    name: follower_pin
    variables: [q_fp]
    lower: {link: coupler, marker: {rotate: {axis: x, angle: alpha2}}}
    upper: follower
  - type: rotational              # closes the loop: the follower's bearing on the base
    name: output
    variables: [phi]
    lower: {link: base, marker: {rotate: {axis: x, angle: alpha0}}}
    upper: {link: follower, marker: {rotate: {axis: x, angle: -alpha3}}}
drive: {theta: 30deg, q_cp: 264deg, q_fp: -65deg}
geometry:
  base:
    - cylinder: {radius: 0.4, height: 2*r}
      transform: {rotate: {axis: x, angle: 90deg}}
      color: [0.6, 0.6, 0.6]
    - cylinder: {radius: 0.4, height: 2*r}
      transform: {rotate: {axis: x, angle: alpha0 + 90deg}}
      color: [0.6, 0.6, 0.6]
    - sphere: {radius: r}          # the sphere the links move on
      color: [0.7, 0.8, 0.95]
      opacity: 0.15
  crank:                           # each link an arc (a tube) between its two axes
    - polyline: {points: [[0, 0, r], [0, -r*sin(alpha1/2), r*cos(alpha1/2)], [0, -r*sin(alpha1), r*cos(alpha1)]], radius: 0.35}
      color: [0.9, 0.3, 0.1]
  coupler:
    - polyline: {points: [[0, 0, r], [0, -r*sin(alpha2/4), r*cos(alpha2/4)], [0, -r*sin(alpha2/2), r*cos(alpha2/2)], [0, -r*sin(3*alpha2/4), r*cos(3*alpha2/4)], [0, -r*sin(alpha2), r*cos(alpha2)]], radius: 0.35}
      color: [0.3, 0.6, 0.9]
  follower:
    - polyline: {points: [[0, 0, r], [0, r*sin(alpha3/4), r*cos(alpha3/4)], [0, r*sin(alpha3/2), r*cos(alpha3/2)], [0, r*sin(3*alpha3/4), r*cos(3*alpha3/4)], [0, r*sin(alpha3), r*cos(alpha3)]], radius: 0.35}
      color: [0.3, 0.8, 0.4]
motions:
  crank:
    keyframes: [{theta: 0deg}, {theta: 360deg}]
    resolution: 72
expect:
  mobility: 1
  loops: 1
  driving_variables: [theta]

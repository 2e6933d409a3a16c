# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A Watt I six-bar: a crank-rocker four-bar (frame O1-O2, crank O1-A, ternary coupler A-B-E,
# ternary rocker O2-B-F) with a second dyad E-G-F between the coupler and the rocker. The two
# ternary links are joined directly (Watt's chain). Two loops, closed at O2 and at F; one
# degree of freedom. In closed form: two RRR dyads, (coupler, rocker) from A and O2, then
# (link_eg, link_gf) from E and F.
name: WattSixBar
workbench: frame
parameters:
  ground: 4          # O1-O2
  crank: 1.5         # O1-A
  coupler: 4         # A-B
  rocker: 3          # O2-B
  ex: 2              # E on the coupler (frame: A at the origin, B on the x-axis)
  ey: 2
  fx: 2              # F on the rocker (frame: O2 at the origin, B on the x-axis)
  fy: -1.5
  eg: 3
  gf: 3
pairs:
  - {type: rotational, name: O1, variables: [theta], lower: frame, upper: crank_link}
  - type: rotational
    name: A
    variables: [q_a]
    lower: {link: crank_link, marker: {translate: [crank, 0, 0]}}
    upper: coupler_link
  - type: rotational
    name: B
    variables: [q_b]
    lower: {link: coupler_link, marker: {translate: [coupler, 0, 0]}}
    upper: {link: rocker_link, marker: {translate: [rocker, 0, 0]}}
  - type: rotational              # closes the four-bar at the rocker's pivot
    name: O2
    variables: [q_o2]
    lower: {link: frame, marker: {translate: [ground, 0, 0]}}
    upper: rocker_link
  - type: rotational
    name: E
    variables: [q_e]
    lower: {link: coupler_link, marker: {translate: [ex, ey, 0]}}
    upper: link_eg
  - type: rotational
    name: G
    variables: [q_g]
    lower: {link: link_eg, marker: {translate: [eg, 0, 0]}}
    upper: link_gf
  - type: rotational              # closes the second loop on the rocker
    name: F
    variables: [q_f]
    lower: {link: rocker_link, marker: {translate: [fx, fy, 0]}}
    upper: {link: link_gf, marker: {translate: [gf, 0, 0]}}
drive: {theta: 60deg, q_a: -0.6147, q_b: 1.0107, q_e: -0.2184, q_g: -1.4155}
geometry:
  frame:
    - polyline: {points: [[0, 0, -0.2], [ground, 0, -0.2]]}
      color: [0.6, 0.6, 0.6]
  crank_link:
    - link_shape: {length: crank, r1: 0.3, r2: 0.2, width: 0.1}
      color: [0.9, 0.3, 0.1]
  coupler_link:
    - polygon: {points: [[0, 0, 0], [coupler, 0, 0], [ex, ey, 0]]}
      transform: {translate: [0, 0, 0.1]}
      color: [0.3, 0.6, 0.9]
  rocker_link:
    - polygon: {points: [[0, 0, 0], [rocker, 0, 0], [fx, fy, 0]]}
      transform: {translate: [0, 0, -0.1]}
      color: [0.3, 0.8, 0.4]
  link_eg:
    - link_shape: {length: eg, r1: 0.2, r2: 0.2, width: 0.1}
      transform: {translate: [0, 0, 0.2]}
      color: [0.8, 0.7, 0.2]
  link_gf:
    - link_shape: {length: gf, r1: 0.2, r2: 0.2, width: 0.1}
      transform: {translate: [0, 0, 0.3]}
      color: [0.8, 0.4, 0.7]
motions:
  crank:
    keyframes: [{theta: 0deg}, {theta: 360deg}]
    resolution: 72
expect:
  mobility: 1
  loops: 2
  driving_variables: [theta]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A Stephenson III six-bar: a crank-rocker four-bar (frame O1-O2, crank O1-A, ternary coupler
# A-B-E, rocker O2-B) and a dyad E-G-O3 from the coupler to a third frame pivot O3. The
# ternary links (frame and coupler) are not joined directly (Stephenson's chain). Written as
# two branches meeting at pins: the crank and the rocker hang on the frame, the first loop
# closes where the coupler meets the rocker (B), the second at the pivot O3.
name: StephensonSixBar
workbench: frame
parameters:
  o2x: 4             # O2 on the frame
  o3x: 1             # O3 on the frame
  o3y: 6
  crank: 1.5
  coupler: 4         # A-B
  rocker: 3          # O2-B
  ex: 2              # E on the coupler (A at the origin, B on the x-axis)
  ey: 2.5
  eg: 3.5
  go3: 2.5
pairs:
  - {type: rotational, name: O1, variables: [theta], lower: frame, upper: crank_link}
  - type: rotational
    name: O2
    variables: [phi_rocker]
    lower: {link: frame, marker: {translate: [o2x, 0, 0]}}
    upper: rocker_link
  - type: rotational
    name: A
    variables: [q_a]
    lower: {link: crank_link, marker: {translate: [crank, 0, 0]}}
    upper: coupler_link
  - type: rotational              # closes the four-bar where the coupler meets the rocker
    name: B
    variables: [q_b]
    lower: {link: coupler_link, marker: {translate: [coupler, 0, 0]}}
    upper: {link: rocker_link, marker: {translate: [rocker, 0, 0]}}
    loop_variables: [phi_rocker, q_a]
  - type: rotational
    name: E
    variables: [q_e]
    lower: {link: coupler_link, marker: {translate: [ex, ey, 0]}}
    upper: link_eg
  - type: rotational
    name: G
    variables: [q_g]
    lower: {link: link_eg, marker: {translate: [eg, 0, 0]}}
    upper: link_go3
  - type: rotational              # closes the dyad at the third pivot
    name: O3
    variables: [q_o3]
    lower: {link: frame, marker: {translate: [o3x, o3y, 0]}}
    upper: {link: link_go3, marker: {translate: [go3, 0, 0]}}
drive: {theta: 60deg, phi_rocker: 1.4432, q_a: -0.6147, q_e: 2.1739, q_g: -2.6833}
geometry:
  frame:
    - polygon: {points: [[0, 0, -0.2], [o2x, 0, -0.2], [o3x, o3y, -0.2]]}
      color: [0.7, 0.7, 0.7]
      opacity: 0.5
  crank_link:
    - link_shape: {length: crank, r1: 0.3, r2: 0.2, width: 0.1}
      color: [0.9, 0.3, 0.1]
  coupler_link:
    - polygon: {points: [[0, 0, 0], [coupler, 0, 0], [ex, ey, 0]]}
      transform: {translate: [0, 0, 0.1]}
      color: [0.3, 0.6, 0.9]
  rocker_link:
    - link_shape: {length: rocker, r1: 0.2, r2: 0.2, width: 0.1}
      color: [0.3, 0.8, 0.4]
  link_eg:
    - link_shape: {length: eg, r1: 0.2, r2: 0.2, width: 0.1}
      transform: {translate: [0, 0, 0.2]}
      color: [0.8, 0.7, 0.2]
  link_go3:
    - link_shape: {length: go3, r1: 0.2, r2: 0.2, width: 0.1}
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

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# An offset slider-crank whose slider pair closes the loop: the slider runs along the frame's
# y-axis at the distance e from the crank centre; every axis is given as an {origin, z}
# marker (rotation axes along z, the slide along y). In closed form: one RRP dyad (rod and
# slider from the crank pin and the slide line).
name: OffsetSliderCrank
workbench: frame
parameters:
  r: 4               # crank radius
  L: 11              # rod length
  e: 2               # offset of the slide line from the crank centre (along x)
pairs:
  - type: rotational
    name: crank_bearing
    variables: [theta]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [0, 0, 1]}}
    upper: {link: crank, marker: {origin: [0, 0, 0], z: [0, 0, 1]}}
  - type: rotational
    name: crank_pin
    variables: [beta]
    lower: {link: crank, marker: {origin: [r, 0, 0], z: [0, 0, 1]}}
    upper: {link: rod, marker: {origin: [0, 0, 0], z: [0, 0, 1]}}
  - type: rotational
    name: wrist_pin
    variables: [gamma]
    lower: {link: rod, marker: {origin: [L, 0, 0], z: [0, 0, 1]}}
    upper: {link: slider, marker: {origin: [0, 0, 0], z: [0, 0, 1]}}
  - type: translational           # closes the loop: the slider on its guide
    name: guide
    variables: [s]
    lower: {link: frame, marker: {origin: [e, 0, 0], z: [0, 1, 0]}}
    upper: {link: slider, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
drive: {theta: 0deg, beta: 100deg, gamma: -100deg}
geometry:
  frame:
    - box: {size: [0.4, 2*(r + L), 0.4]}
      transform: {translate: [e + 1, 0, 0]}
      color: [0.6, 0.6, 0.6]
    - sphere: {radius: 0.5}
      color: [0.6, 0.6, 0.6]
  crank:
    - link_shape: {length: r, r1: 0.6, r2: 0.4, width: 0.2}
      color: [0.9, 0.3, 0.1]
  rod:
    - link_shape: {length: L, r1: 0.4, r2: 0.4, width: 0.2}
      transform: {translate: [0, 0, 0.3]}
      color: [0.3, 0.6, 0.9]
  slider:
    - box: {size: [1.5, 2.5, 1]}
      color: [0.5, 0.1, 0.1]
motions:
  crank:
    keyframes: [{theta: 0deg}, {theta: 360deg}]
    resolution: 72
expect:
  mobility: 1
  loops: 1
  driving_variables: [theta]

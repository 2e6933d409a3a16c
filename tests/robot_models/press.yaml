linkc: 1
name: OffsetPress
units: {length: m}
ground: World
workbench: frame
placement: {rotate: {axis: [0, 1, 1], angle: 35deg}, translate: [0.2, -0.1, 0.5]}
parameters: {r: 0.05, l: 0.18, e: 0.02}
pairs:
  - type: revolute
    name: main
    variables: [phi]
    lower: {link: frame, marker: {origin: [0, 0, 0.01], z: [0, 0, 1]}}
    upper: {link: crankarm, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: revolute
    name: pin
    variables: [psi]
    lower: {link: crankarm, marker: {translate: [0, -r, 0]}}
    upper: {link: rod, marker: {translate: [-l/2, 0, 0]}}
  - type: revolute
    name: wrist
    variables: [chi]
    lower: {link: rod, marker: {translate: [l/2, 0, 0]}}
    upper: block
  - type: prismatic
    name: guide
    variables: [u]
    lower: {link: frame, marker: {origin: [0, e, 0.01], z: [1, 0, 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    limits: {u: [-0.5, -0.05]}
drive: {phi: 30deg, psi: -0.6, chi: 0.1}
geometry:
  rod: [{box: {size: [l, 0.01, 0.005]}}]
  block: [{box: {size: [0.04, 0.03, 0.02]}, color: red}]

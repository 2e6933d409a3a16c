linkc: 1
name: SpatialQuad
units: {length: mm}
workbench: base
parameters: {a: 40, b: 80, c: 70, d: 100, h: 30}
pairs:
  - type: rotational
    name: Crank
    variables: [alpha]
    lower: {link: base, marker: {rotate: {axis: [1, 1, 0], angle: 15deg}}}
    upper: arm
  - type: spherical
    name: BallA
    variables: [s1, s2, s3]
    lower: {link: arm, marker: {translate: [a, 0, 0]}}
    upper: {link: coupler, marker: {origin: [0, 0, 0], z: [0, 1, 1]}}
  - type: rotational
    name: Rocker
    variables: [beta]
    lower: {link: base, marker: {origin: [d, 0, h], z: [0, 1, 0]}}
    upper: rocker
  - type: spherical
    name: BallB
    variables: [t1, t2, t3]
    lower: {link: coupler, marker: {translate: [b, 0, 0]}}
    upper: {link: rocker, marker: {translate: [c, 0, 0]}}
drive: {alpha: 20deg, s1: 0.3, s2: 0.5, s3: 0.2, beta: -0.5}
geometry:
  arm: [{link_shape: {length: a, r1: 5, r2: 5, width: 3}, color: orange}]
  coupler: [{cylinder: {radius: 3, height: b}, transform: {origin: [b/2, 0, 0], z: [1, 0, 0]}}]
  rocker: [{box: {size: [c, 6, 6]}, transform: {translate: [c/2, 0, 0]}, color: "#3366cc"}]

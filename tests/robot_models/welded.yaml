linkc: 1
name: WeldedChain
pairs:
  - {type: rotational, variables: [q1], lower: Workbench, upper: L1, limits: {q1: [-3, 3]}}
  - {type: rotational, variables: [q2], lower: {link: L1, marker: {translate: [4, 0, 0]}}, upper: L2}
  - {type: rotational, variables: [q3], lower: {link: L2, marker: {translate: [5, 0, 0]}}, upper: L3}
  - {type: rotational, variables: [q4], lower: {link: L3, marker: {translate: [4.5, 0, 0]}}, upper: L4}
  - type: fixed
    name: weld
    lower: {link: L4, marker: {translate: [3, 0, 0], rotate: {axis: z, angle: 40deg}}}
    upper: {link: Workbench, marker: {translate: [6, 0, 0], rotate: {axis: z, angle: 40deg}}}
drive: {q1: 60deg, q2: -1.4, q3: -1.3, q4: 0.5}

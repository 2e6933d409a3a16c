# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The rotary table of manual section 1.4.3, defined with Denavit-Hartenberg parameters
# (linkage test3; convention Rz(theta) Tz(d) Tx(a) Rx(alpha)). The manual writes
# {a, d, alpha, theta} = {0, 6.2, 0, q1}, which leaves link2 upright (the dodecahedron looks
# the same either way); alpha = 180deg turns it upside down as in sections 1.4.1 and 1.4.2,
# so that all three files give the same link poses:
# T_link1_link2(q1) = Rz(q1) . [[diag(1, -1, -1), (0, 0, 6.2)], [0, 1]].
name: test3
workbench: link1
pairs:
  - type: rotational
    variables: [q1]
    lower: link1
    upper: link2
    dh: {a: 0, d: 6.2, alpha: 180deg, theta: q1}
drive: {q1: 0}
geometry:
  link1:
    - mesh: meshes/rotary_peak.obj
      color: [0.8, 0.8, 0.6]
  link2:
    - mesh: meshes/great_stellated_dodecahedron.obj
      color: [0.9, 0.5, 0.1]
motions:
  turn:                         # AnimateLinkage[test3, {{q1 -> 0}, {q1 -> 65 deg}}]
    keyframes: [{q1: 0}, {q1: 65deg}]
    resolution: 10
expect:
  mobility: 1
  loops: 0
  driving_variables: [q1]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The rotary table of manual section 1.4.1, "Out-Of-Place" scenario (linkage test1): the
# joint markers are given in each link's LLRF. link2 (a great stellated dodecahedron) sits
# upside down on the peak of link1 (the surface z = 5 exp(-sqrt(x^2 + y^2))) and turns about
# the common z-axis. rotary_test_in_place.yaml and rotary_test_dh.yaml define the same
# linkage: in all three, T_link1_link2(q1) = Rz(q1) . [[diag(1, -1, -1), (0, 0, 6.2)], [0, 1]].
name: test1
workbench: link1
pairs:
  - type: rotational
    variables: [q1]
    lower: {link: link1, marker: {translate: [0, 0, 5]}}          # mx1: the peak
    upper: {link: link2, marker: {origin: [0, 0, 1.2], z: [0, 0, -1]}}   # mx2: 180deg about x
drive: {q1: 0}
geometry:
  link1:
    - mesh: meshes/rotary_peak.obj
      color: [0.8, 0.8, 0.6]
  link2:
    - mesh: meshes/great_stellated_dodecahedron.obj
      color: [0.9, 0.5, 0.1]
motions:
  turn:                         # AnimateLinkage[test1, {{q1 -> 0}, {q1 -> 65 deg}}]
    keyframes: [{q1: 0}, {q1: 65deg}]
    resolution: 10
expect:
  mobility: 1
  loops: 0
  driving_variables: [q1]

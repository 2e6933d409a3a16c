# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The rotary table of manual section 1.4.2, "In-Place" scenario (linkage test2): both LLRFs
# and the joint centre marker are given in one common frame, as a CAD system would export
# them. The manual's test2 keeps both LLRFs at the common frame and places link2's geometry
# with MakeHomogenousMatrix[{0, 0, 6.2}, {0, 0, -1}] instead; here link2's LLRF is that frame,
# so that this file gives the same link poses as rotary_test_out_of_place.yaml and
# rotary_test_dh.yaml: T_link1_link2(q1) = Rz(q1) . [[diag(1, -1, -1), (0, 0, 6.2)], [0, 1]].
name: test2
workbench: link1
pairs:
  - type: rotational
    variables: [q1]
    lower: link1
    upper: link2
    in_place:
      lower_frame: {translate: [0, 0, 0]}               # LLRF of link1
      upper_frame: {origin: [0, 0, 6.2], z: [0, 0, -1]} # LLRF of link2, upside down
      joint: {translate: [0, 0, 5]}                     # joint centre: the peak of link1
drive: {q1: 0}
geometry:
  link1:
    - mesh: meshes/rotary_peak.obj
      color: [0.8, 0.8, 0.6]
  link2:
    - mesh: meshes/great_stellated_dodecahedron.obj
      color: [0.9, 0.5, 0.1]
motions:
  turn:                         # AnimateLinkage[test2, {{q1 -> 0}, {q1 -> 65 deg}}]
    keyframes: [{q1: 0}, {q1: 65deg}]
    resolution: 10
expect:
  mobility: 1
  loops: 0
  driving_variables: [q1]

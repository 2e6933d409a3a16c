# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A Stewart-Gough platform, 6-UPS: a hexagonal moving platform on six legs, each a
# universal joint on the base (u_ka, u_kb), an actuated prismatic joint (the leg length
# s_k) and a spherical joint on the platform (a_k, b_k, c_k).
# Base anchors on a circle of radius baseRadius at 15, 105, 135, 225, 255 and 345deg;
# platform anchors on a circle of radius platformRadius at 45, 75, 165, 195, 285 and 315deg
# (leg k joins base anchor k to platform anchor k: the legs cross in pairs).
# Joint conventions (README, "Parallel mechanisms"): the universal joint is Rz(u_ka) Rx(u_kb)
# about the base marker's z-axis (horizontal, tangent to the base circle) and then the
# cylinder's x-axis; the cylinder's z-axis (the leg axis) is the marker's y-axis, so at
# u = 0 a leg stands vertical. The prismatic joint moves the rod along that axis: s_k is the
# distance from the universal joint's centre to the spherical joint's centre. The spherical
# joint is Rz Rx Rz (singular when the rod is perpendicular to the platform, b = 0).
# Spanning tree: leg 1 carries the platform (U1, P1, S1: 6 variables); legs 2-6 are open
# U-P chains (3 variables each) closed on the platform by their spherical joints, 3
# non-redundant equations each: 21 - 5 * 3 = mobility 6, the six leg lengths (actuated:).
# drive: is the home pose: every leg 11.4924737 long, the platform level and centred, 10
# above the base (the universal angles and leg 1's spherical angles given so that it is
# found at once; the leg lengths alone assemble to the same pose from seeded restarts).
# The universal-joint limits (+-80deg) leave out the assemblies with a leg's yoke turned
# over: within them the home pose is the only assembly mode at these leg lengths
# (expect: mode 0; `linkc modes --ignore-limits` lists the others).
name: StewartPlatform
workbench: base
parameters:
  baseRadius: 10
  platformRadius: 6
  minLength: 8
  maxLength: 16
pairs:
  - type: universal                          # leg 1: U on the base at 15deg
    name: U1
    variables: [u1a, u1b]
    lower: {link: base, marker: {origin: [baseRadius*cos(15deg), baseRadius*sin(15deg), 0], z: [-sin(15deg), cos(15deg), 0]}}
    upper: {link: cylinder1, marker: {rotate: {axis: x, angle: 90deg}}}
    limits: {u1a: [-80deg, 80deg], u1b: [-80deg, 80deg]}
  - type: prismatic                          # leg 1: the actuated leg length
    name: P1
    variables: [s1]
    lower: cylinder1
    upper: rod1
    limits: {s1: [minLength, maxLength]}
  - type: spherical                          # leg 1 carries the platform (a tree pair)
    name: S1
    variables: [a1, b1, c1]
    lower: rod1
    upper: {link: platform, marker: {translate: [platformRadius*cos(45deg), platformRadius*sin(45deg), 0]}}
  - type: universal                          # leg 2: U on the base at 105deg
    name: U2
    variables: [u2a, u2b]
    lower: {link: base, marker: {origin: [baseRadius*cos(105deg), baseRadius*sin(105deg), 0], z: [-sin(105deg), cos(105deg), 0]}}
    upper: {link: cylinder2, marker: {rotate: {axis: x, angle: 90deg}}}
    limits: {u2a: [-80deg, 80deg], u2b: [-80deg, 80deg]}
  - type: prismatic                          # leg 2: the actuated leg length
    name: P2
    variables: [s2]
    lower: cylinder2
    upper: rod2
    limits: {s2: [minLength, maxLength]}
  - type: universal                          # leg 3: U on the base at 135deg
    name: U3
    variables: [u3a, u3b]
    lower: {link: base, marker: {origin: [baseRadius*cos(135deg), baseRadius*sin(135deg), 0], z: [-sin(135deg), cos(135deg), 0]}}
    upper: {link: cylinder3, marker: {rotate: {axis: x, angle: 90deg}}}
    limits: {u3a: [-80deg, 80deg], u3b: [-80deg, 80deg]}
  - type: prismatic                          # leg 3: the actuated leg length
    name: P3
    variables: [s3]
    lower: cylinder3
    upper: rod3
    limits: {s3: [minLength, maxLength]}
  - type: universal                          # leg 4: U on the base at 225deg
    name: U4
    variables: [u4a, u4b]
    lower: {link: base, marker: {origin: [baseRadius*cos(225deg), baseRadius*sin(225deg), 0], z: [-sin(225deg), cos(225deg), 0]}}
    upper: {link: cylinder4, marker: {rotate: {axis: x, angle: 90deg}}}
    limits: {u4a: [-80deg, 80deg], u4b: [-80deg, 80deg]}
  - type: prismatic                          # leg 4: the actuated leg length
    name: P4
    variables: [s4]
    lower: cylinder4
    upper: rod4
    limits: {s4: [minLength, maxLength]}
  - type: universal                          # leg 5: U on the base at 255deg
    name: U5
    variables: [u5a, u5b]
    lower: {link: base, marker: {origin: [baseRadius*cos(255deg), baseRadius*sin(255deg), 0], z: [-sin(255deg), cos(255deg), 0]}}
    upper: {link: cylinder5, marker: {rotate: {axis: x, angle: 90deg}}}
    limits: {u5a: [-80deg, 80deg], u5b: [-80deg, 80deg]}
  - type: prismatic                          # leg 5: the actuated leg length
    name: P5
    variables: [s5]
    lower: cylinder5
    upper: rod5
    limits: {s5: [minLength, maxLength]}
  - type: universal                          # leg 6: U on the base at 345deg
    name: U6
    variables: [u6a, u6b]
    lower: {link: base, marker: {origin: [baseRadius*cos(345deg), baseRadius*sin(345deg), 0], z: [-sin(345deg), cos(345deg), 0]}}
    upper: {link: cylinder6, marker: {rotate: {axis: x, angle: 90deg}}}
    limits: {u6a: [-80deg, 80deg], u6b: [-80deg, 80deg]}
  - type: prismatic                          # leg 6: the actuated leg length
    name: P6
    variables: [s6]
    lower: cylinder6
    upper: rod6
    limits: {s6: [minLength, maxLength]}
  - type: spherical                          # S2 closes the loop of leg 2
    name: S2
    variables: [a2, b2, c2]
    lower: rod2
    upper: {link: platform, marker: {translate: [platformRadius*cos(75deg), platformRadius*sin(75deg), 0]}}
  - type: spherical                          # S3 closes the loop of leg 3
    name: S3
    variables: [a3, b3, c3]
    lower: rod3
    upper: {link: platform, marker: {translate: [platformRadius*cos(165deg), platformRadius*sin(165deg), 0]}}
  - type: spherical                          # S4 closes the loop of leg 4
    name: S4
    variables: [a4, b4, c4]
    lower: rod4
    upper: {link: platform, marker: {translate: [platformRadius*cos(195deg), platformRadius*sin(195deg), 0]}}
  - type: spherical                          # S5 closes the loop of leg 5
    name: S5
    variables: [a5, b5, c5]
    lower: rod5
    upper: {link: platform, marker: {translate: [platformRadius*cos(285deg), platformRadius*sin(285deg), 0]}}
  - type: spherical                          # S6 closes the loop of leg 6
    name: S6
    variables: [a6, b6, c6]
    lower: rod6
    upper: {link: platform, marker: {translate: [platformRadius*cos(315deg), platformRadius*sin(315deg), 0]}}
actuated: [s1, s2, s3, s4, s5, s6]
drive:
  s1: 11.4924737
  s2: 11.4924737
  s3: 11.4924737
  s4: 11.4924737
  s5: 11.4924737
  s6: 11.4924737
  u1a: -25.6589deg
  u1b: 15.1318deg
  u2a: -25.6589deg
  u2b: -15.1318deg
  u3a: -25.6589deg
  u3b: 15.1318deg
  u4a: -25.6589deg
  u4b: -15.1318deg
  u5a: -25.6589deg
  u5b: 15.1318deg
  u6a: -25.6589deg
  u6b: -15.1318deg
  a1: -118.5196deg
  b1: 29.5257deg
  c1: -73.0152deg
geometry:
  base:
    - cylinder: {radius: baseRadius + 1, height: 0.5}
      transform: {translate: [0, 0, -0.25]}
      color: [0.75, 0.75, 0.75]
  platform:
    - cylinder: {radius: platformRadius + 0.5, height: 0.5}
      transform: {translate: [0, 0, 0.25]}
      color: crimson
  cylinder1: [{cylinder: {radius: 0.45, height: 6}, transform: {translate: [0, 0, 3]}, color: steelblue}]
  rod1: [{cylinder: {radius: 0.3, height: 6}, transform: {translate: [0, 0, -3]}, color: silver}]
  cylinder2: [{cylinder: {radius: 0.45, height: 6}, transform: {translate: [0, 0, 3]}, color: steelblue}]
  rod2: [{cylinder: {radius: 0.3, height: 6}, transform: {translate: [0, 0, -3]}, color: silver}]
  cylinder3: [{cylinder: {radius: 0.45, height: 6}, transform: {translate: [0, 0, 3]}, color: steelblue}]
  rod3: [{cylinder: {radius: 0.3, height: 6}, transform: {translate: [0, 0, -3]}, color: silver}]
  cylinder4: [{cylinder: {radius: 0.45, height: 6}, transform: {translate: [0, 0, 3]}, color: steelblue}]
  rod4: [{cylinder: {radius: 0.3, height: 6}, transform: {translate: [0, 0, -3]}, color: silver}]
  cylinder5: [{cylinder: {radius: 0.45, height: 6}, transform: {translate: [0, 0, 3]}, color: steelblue}]
  rod5: [{cylinder: {radius: 0.3, height: 6}, transform: {translate: [0, 0, -3]}, color: silver}]
  cylinder6: [{cylinder: {radius: 0.45, height: 6}, transform: {translate: [0, 0, 3]}, color: steelblue}]
  rod6: [{cylinder: {radius: 0.3, height: 6}, transform: {translate: [0, 0, -3]}, color: silver}]
motions:
  heave_and_tilt:                            # up, tilt, back: leg lengths as keyframes
    keyframes:
      - {s1: 11.4924737, s2: 11.4924737, s3: 11.4924737, s4: 11.4924737, s5: 11.4924737, s6: 11.4924737}
      - {s1: 12.5, s2: 12.5, s3: 12.5, s4: 12.5, s5: 12.5, s6: 12.5}
      - {s1: 13, s2: 13, s3: 12, s4: 12, s5: 12.5, s6: 12.5}
      - {s1: 11.4924737, s2: 11.4924737, s3: 11.4924737, s4: 11.4924737, s5: 11.4924737, s6: 11.4924737}
    resolution: 8
    trace: [{link: platform, point: [0, 0, 0]}]
expect:
  mobility: 6
  loops: 5
  driving_variables: [s1, s2, s3, s4, s5, s6]
  mode: 0

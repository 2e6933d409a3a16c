# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The Delta parallel manipulator of manual chapter 5: 11 links (basePlatform, three drive
# arms, six legs, movingPlatform), 3 rotational and 12 spherical joints, 5 loops.
# Section 5.1 defines the spanning tree (pairs 1-10, 24 joint variables); section 5.2 closes
# the five loops with spherical joints (pairs 11-15), each giving 3 non-redundant equations:
# mobility 24 - 5 * 3 = 9. The loop variables are the manual's manual choice (section 5.2.2,
# CandidateLoopVariables); the automatic choice of section 5.2.1 picks the leg spins and fails.
# The remaining driving variables are q1, q2, q3 and the six leg spins psi1A ... psi3B, which
# turn the legs about their own axes and move nothing else. Nothing is frozen here; section
# 5.2.3 freezes the six spins (freeze: [psi1A, psi1B, psi2A, psi2B, psi3A, psi3B], mobility 3),
# which makes the upper spherical joints equivalent to universal joints.
name: DeltaRobot
workbench: basePlatform
parameters:
  legLength: 20
  armLength: 5
  armWidth: 3
  basePlatformRadius: 10
  movingPlatformRadius: 5
  movingPlatformChamfer: 3
  p1: 0              # joint poses of the three drive arms
  p2: 0
  p3: 0
derived:             # corner of the moving platform where leg 1A ends (section 5.1.2, mx2)
  mpx: movingPlatformChamfer/2
  mpy: -movingPlatformRadius + sqrt(3)*movingPlatformChamfer/2
pairs:
  # 5.1.1: drive arms; base marker mx1 turned by 0, 120deg, 240deg about z (rotMx)
  - type: rotational
    variables: [q1]
    lower:
      link: basePlatform
      marker: {rotate: {axis: [1, 1, 1], angle: 120deg}, translate: [0, -basePlatformRadius/2, 0]}
    upper: {link: driveArm1, marker: {rotate: {axis: [1, 1, 1], angle: 120deg}, translate: [0, armLength, 0]}}
    pose: {q1: p1}
  - type: rotational
    variables: [q2]
    lower:
      link: basePlatform
      marker: [{rotate: {axis: z, angle: 120deg}}, {rotate: {axis: [1, 1, 1], angle: 120deg}, translate: [0, -basePlatformRadius/2, 0]}]
    upper: {link: driveArm2, marker: {rotate: {axis: [1, 1, 1], angle: 120deg}, translate: [0, armLength, 0]}}
    pose: {q2: p2}
  - type: rotational
    variables: [q3]
    lower:
      link: basePlatform
      marker: [{rotate: {axis: z, angle: 240deg}}, {rotate: {axis: [1, 1, 1], angle: 120deg}, translate: [0, -basePlatformRadius/2, 0]}]
    upper: {link: driveArm3, marker: {rotate: {axis: [1, 1, 1], angle: 120deg}, translate: [0, armLength, 0]}}
    pose: {q3: p3}
  # 5.1.2: legs on the arm tips (mx1A, mx1B); the leg LLRF is at the leg's middle, z along it
  - type: spherical
    variables: [theta1A, phi1A, psi1A]
    lower: {link: driveArm1, marker: {translate: [-armWidth/2, 0, 0]}}
    upper: {link: leg1A, marker: {translate: [0, 0, legLength/2]}}
  - type: spherical
    variables: [theta1B, phi1B, psi1B]
    lower: {link: driveArm1, marker: {translate: [armWidth/2, 0, 0]}}
    upper: {link: leg1B, marker: {translate: [0, 0, legLength/2]}}
  - type: spherical
    variables: [theta2A, phi2A, psi2A]
    lower: {link: driveArm2, marker: {translate: [-armWidth/2, 0, 0]}}
    upper: {link: leg2A, marker: {translate: [0, 0, legLength/2]}}
  - type: spherical
    variables: [theta2B, phi2B, psi2B]
    lower: {link: driveArm2, marker: {translate: [armWidth/2, 0, 0]}}
    upper: {link: leg2B, marker: {translate: [0, 0, legLength/2]}}
  - type: spherical
    variables: [theta3A, phi3A, psi3A]
    lower: {link: driveArm3, marker: {translate: [-armWidth/2, 0, 0]}}
    upper: {link: leg3A, marker: {translate: [0, 0, legLength/2]}}
  - type: spherical
    variables: [theta3B, phi3B, psi3B]
    lower: {link: driveArm3, marker: {translate: [armWidth/2, 0, 0]}}
    upper: {link: leg3B, marker: {translate: [0, 0, legLength/2]}}
  # 5.1.2: the moving platform hangs on leg1A (the last open pair)
  - type: spherical
    variables: [theta1C, phi1C, psi1C]
    lower: {link: leg1A, marker: {translate: [0, 0, -legLength/2]}}
    upper: {link: movingPlatform, marker: {translate: [-mpx, mpy, 0]}}
  # 5.2.2: the five loop-closing spherical joints, with the manual's loop variables
  - type: spherical
    variables: [theta2C, phi2C, psi2C]
    lower: {link: leg2A, marker: {translate: [0, 0, -legLength/2]}}
    upper: {link: movingPlatform, marker: [{rotate: {axis: z, angle: 120deg}}, {translate: [-mpx, mpy, 0]}]}
    loop_variables: [theta2A, phi2A, phi1A]
  - type: spherical
    variables: [theta3C, phi3C, psi3C]
    lower: {link: leg3A, marker: {translate: [0, 0, -legLength/2]}}
    upper: {link: movingPlatform, marker: [{rotate: {axis: z, angle: 240deg}}, {translate: [-mpx, mpy, 0]}]}
    loop_variables: [theta3A, phi3A, phi1C]
  - type: spherical
    variables: [theta1D, phi1D, psi1D]
    lower: {link: leg1B, marker: {translate: [0, 0, -legLength/2]}}
    upper: {link: movingPlatform, marker: {translate: [mpx, mpy, 0]}}
    loop_variables: [theta1B, phi1B, theta1A]
  - type: spherical
    variables: [theta2D, phi2D, psi2D]
    lower: {link: leg2B, marker: {translate: [0, 0, -legLength/2]}}
    upper: {link: movingPlatform, marker: [{rotate: {axis: z, angle: 120deg}}, {translate: [mpx, mpy, 0]}]}
    loop_variables: [theta2B, phi2B, theta1C]
  - type: spherical
    variables: [theta3D, phi3D, psi3D]
    lower: {link: leg3B, marker: {translate: [0, 0, -legLength/2]}}
    upper: {link: movingPlatform, marker: [{rotate: {axis: z, angle: 240deg}}, {translate: [mpx, mpy, 0]}]}
    loop_variables: [theta3B, phi3B, psi1C]
# In[97]: "Move the links closer to the loop closing position"; the loops close from here
# with the platform level and centred at z = -20.3316 (all arms at 20deg).
drive: {q1: 20deg, q2: 20deg, q3: 20deg, phi1C: -20deg}
geometry:
  basePlatform:                 # triangle of circumradius basePlatformRadius
    - polygon:
        points:
          - [0, basePlatformRadius, 0]
          - [-sqrt(3)/2*basePlatformRadius, -basePlatformRadius/2, 0]
          - [sqrt(3)/2*basePlatformRadius, -basePlatformRadius/2, 0]
      color: [0.574228, 0.574228, 0.996109]
  driveArm1:
    - polyline: {points: [[-armWidth/2, 0, 0], [armWidth/2, 0, 0]]}
      color: [1, 1, 0]
    - polyline: {points: [[-armWidth/2, armLength, 0], [armWidth/2, armLength, 0]]}
      color: [1, 1, 0]
    - polygon:
        points:
          - [-armWidth/4, 0, 0]
          - [-armWidth/4, armLength, 0]
          - [armWidth/4, armLength, 0]
          - [armWidth/4, 0, 0]
      color: [1, 1, 0]
  driveArm2:
    - polyline: {points: [[-armWidth/2, 0, 0], [armWidth/2, 0, 0]]}
      color: [1, 1, 0]
    - polyline: {points: [[-armWidth/2, armLength, 0], [armWidth/2, armLength, 0]]}
      color: [1, 1, 0]
    - polygon:
        points:
          - [-armWidth/4, 0, 0]
          - [-armWidth/4, armLength, 0]
          - [armWidth/4, armLength, 0]
          - [armWidth/4, 0, 0]
      color: [1, 1, 0]
  driveArm3:
    - polyline: {points: [[-armWidth/2, 0, 0], [armWidth/2, 0, 0]]}
      color: [1, 1, 0]
    - polyline: {points: [[-armWidth/2, armLength, 0], [armWidth/2, armLength, 0]]}
      color: [1, 1, 0]
    - polygon:
        points:
          - [-armWidth/4, 0, 0]
          - [-armWidth/4, armLength, 0]
          - [armWidth/4, armLength, 0]
          - [armWidth/4, 0, 0]
      color: [1, 1, 0]
  leg1A:
    - link_shape: {length: legLength, r1: 1.5, r2: 1.5, width: 0.5}
      transform: {rotate: {axis: [0, -1, 0], angle: 90deg}, translate: [0, 0, -legLength/2]}
      color: [0, 0, 1]
  leg1B:
    - link_shape: {length: legLength, r1: 1.5, r2: 1.5, width: 0.5}
      transform: {rotate: {axis: [0, -1, 0], angle: 90deg}, translate: [0, 0, -legLength/2]}
      color: [0, 0, 1]
  leg2A:
    - link_shape: {length: legLength, r1: 1.5, r2: 1.5, width: 0.5}
      transform: {rotate: {axis: [0, -1, 0], angle: 90deg}, translate: [0, 0, -legLength/2]}
      color: [0, 0, 1]
  leg2B:
    - link_shape: {length: legLength, r1: 1.5, r2: 1.5, width: 0.5}
      transform: {rotate: {axis: [0, -1, 0], angle: 90deg}, translate: [0, 0, -legLength/2]}
      color: [0, 0, 1]
  leg3A:
    - link_shape: {length: legLength, r1: 1.5, r2: 1.5, width: 0.5}
      transform: {rotate: {axis: [0, -1, 0], angle: 90deg}, translate: [0, 0, -legLength/2]}
      color: [0, 0, 1]
  leg3B:
    - link_shape: {length: legLength, r1: 1.5, r2: 1.5, width: 0.5}
      transform: {rotate: {axis: [0, -1, 0], angle: 90deg}, translate: [0, 0, -legLength/2]}
      color: [0, 0, 1]
  movingPlatform:               # the chamfered triangle, Hue[0]
    - polygon:
        points:
          - [-mpx, mpy, 0]
          - [mpx, mpy, 0]
          - [mpx/2 - sqrt(3)/2*mpy, -sqrt(3)/2*mpx - mpy/2, 0]
          - [-mpx/2 - sqrt(3)/2*mpy, sqrt(3)/2*mpx - mpy/2, 0]
          - [mpx/2 + sqrt(3)/2*mpy, sqrt(3)/2*mpx - mpy/2, 0]
          - [-mpx/2 + sqrt(3)/2*mpy, -sqrt(3)/2*mpx - mpy/2, 0]
      color: [1, 0, 0]
motions:
  tilt:                         # each arm in turn down and the other two up; the platform translates
    keyframes:
      - {q1: 20deg, q2: 20deg, q3: 20deg}
      - {q1: 30deg, q2: 10deg, q3: 10deg}
      - {q1: 10deg, q2: 30deg, q3: 10deg}
      - {q1: 10deg, q2: 10deg, q3: 30deg}
      - {q1: 20deg, q2: 20deg, q3: 20deg}
    resolution: 10
    trace: [{link: movingPlatform, point: [0, 0, 0]}]
expect:
  mobility: 9
  loops: 5
  driving_variables: [q1, q2, q3, psi1A, psi1B, psi2A, psi2B, psi3A, psi3B]

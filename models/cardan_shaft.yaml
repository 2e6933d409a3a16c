# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The double cardan shaft of manual section 7.1: the driving shaft link1 turns in the
# workbench, the intermediate shaft link2 hangs on two universal joints (forks in one plane),
# and the driven shaft link3 closes the loop with a rotational joint in the workbench. The
# closing pair gives 4 non-redundant equations of its 5 (mobility 5 - 4 = 1), with loop
# variables theta2 ... theta5 (the manual's automatic selection), leaving q1 to drive.
# Deflection angles phi1, psi1, phi2, psi2 are simple parameters; the values are the manual's
# aligned case (SetSimpleParametersTo[cardanShaft, {phi1 -> 0, phi2 -> -30 deg,
# psi1 -> 30 deg, psi2 -> 0}]), for which link3 turns exactly with link1.
name: cardanShaft
units: {length: mm}
parameters:
  l1: 150            # length of the driving and of the driven shaft
  l2: 310            # length of the intermediate shaft
  phi1: 0deg
  psi1: 30deg
  phi2: -30deg
  psi2: 0deg
derived:
  # JointMarker2 of the manual (the LLRF of link3 in the Workbench frame at q1 = 0,
  # theta2 -> phi1, theta3 -> psi1, theta4 -> phi2, theta5 -> psi2, times JointMarker1),
  # transcribed from its printed Simplify result (the OCR's "11", "12" are l1, l2).
  jm_xx: -cos(phi1)*sin(phi2 + psi1)
  jm_xy: cos(psi2)*sin(phi1) - cos(phi1)*cos(phi2 + psi1)*sin(psi2)
  jm_xz: cos(phi1)*cos(phi2 + psi1)*cos(psi2) + sin(phi1)*sin(psi2)
  jm_x: -cos(phi1)*(cos(psi1)*(l2 + l1*cos(phi2)*cos(psi2)) - l1*cos(psi2)*sin(phi2)*sin(psi1)) - l1*(1 + sin(phi1)*sin(psi2))
  jm_yx: -sin(phi1)*sin(phi2 + psi1)
  jm_yy: -cos(phi1)*cos(psi2) - cos(phi2 + psi1)*sin(phi1)*sin(psi2)
  jm_yz: cos(phi2)*cos(psi1)*cos(psi2)*sin(phi1) - cos(psi2)*sin(phi1)*sin(phi2)*sin(psi1) - cos(phi1)*sin(psi2)
  jm_y: -cos(psi1)*(l2 + l1*cos(phi2)*cos(psi2))*sin(phi1) + l1*(cos(psi2)*sin(phi1)*sin(phi2)*sin(psi1) + cos(phi1)*sin(psi2))
  jm_zx: cos(phi2 + psi1)
  jm_zy: -sin(phi2 + psi1)*sin(psi2)
  jm_zz: cos(psi2)*sin(phi2 + psi1)
  jm_z: -l2*sin(psi1) - l1*cos(psi2)*sin(phi2 + psi1)
pairs:
  - type: rotational            # RotationalJoint-1: the driving shaft's bearing (axis: Workbench x)
    variables: [q1]
    lower: {link: Workbench, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: link1, marker: {origin: [0, l1, 0], z: [0, 1, 0]}}
  - type: universal             # UniversalJoint-2: Rz(theta2) Rx(theta3)
    variables: [theta2, theta3]
    lower: link1
    upper: link2
  - type: universal             # UniversalJoint-3: its fork in the plane of the first one
    variables: [theta4, theta5]
    lower: {link: link2, marker: {rotate: {axis: y, angle: pi/2}, translate: [0, -l2, 0]}}
    upper: link3
  - type: rotational            # RotationalJoint-4 closes the loop: 4 non-redundant equations of 5
    variables: [theta6]
    lower: {link: link3, marker: {origin: [0, -l1, 0], z: [0, 1, 0]}}     # JointMarker1
    upper:
      link: Workbench
      marker:                   # JointMarker2
        matrix:
          - [jm_xx, jm_xy, jm_xz, jm_x]
          - [jm_yx, jm_yy, jm_yz, jm_y]
          - [jm_zx, jm_zy, jm_zz, jm_z]
          - [0, 0, 0, 1]
    # The manual leaves the choice to DefineKinematicPair, which removes theta5, theta4,
    # theta3, theta2 from the end of $DrivingVariables and keeps q1; stated here explicitly.
    loop_variables: [theta2, theta3, theta4, theta5]
# The pose the closing marker was built from: q1 = 0 and the universal joints at
# (phi1, psi1) and (phi2, psi2); the loop is closed exactly there.
drive: {q1: 0deg, theta2: 0deg, theta3: 30deg, theta4: -30deg, theta5: 0deg}
geometry:
  Workbench:                    # the two bearings
    - cylinder: {radius: 20, height: 30}
      transform: {origin: [0, 0, 0], z: [1, 0, 0]}
      color: [0.75, 0.75, 0.75]
    - cylinder: {radius: 20, height: 30}
      transform:
        matrix:
          - [jm_xx, jm_xy, jm_xz, jm_x]
          - [jm_yx, jm_yy, jm_yz, jm_y]
          - [jm_zx, jm_zy, jm_zz, jm_z]
          - [0, 0, 0, 1]
      color: [0.75, 0.75, 0.75]
  link1:                        # Hue[0]: shaft along +y, fork holding the cross pin along z
    - cylinder: {radius: 10, height: l1 - 30}
      transform: {rotate: {axis: x, angle: 90deg}, translate: [0, (l1 + 30)/2, 0]}
      color: [1, 0, 0]
    - box: {size: [16, 6, 50]}
      transform: {translate: [0, 30, 0]}
      color: [1, 0, 0]
    - box: {size: [16, 40, 6]}
      transform: {translate: [0, 10, 22]}
      color: [1, 0, 0]
    - box: {size: [16, 40, 6]}
      transform: {translate: [0, 10, -22]}
      color: [1, 0, 0]
    - cylinder: {radius: 4, height: 44}
      color: [0.3, 0.3, 0.3]
  link2:                        # Hue[0.33]: shaft along -y, forks at both ends holding pins along x
    - cylinder: {radius: 10, height: l2 - 60}
      transform: {rotate: {axis: x, angle: 90deg}, translate: [0, -l2/2, 0]}
      color: [0.02, 1, 0]
    - box: {size: [50, 6, 16]}
      transform: {translate: [0, -30, 0]}
      color: [0.02, 1, 0]
    - box: {size: [6, 40, 16]}
      transform: {translate: [22, -10, 0]}
      color: [0.02, 1, 0]
    - box: {size: [6, 40, 16]}
      transform: {translate: [-22, -10, 0]}
      color: [0.02, 1, 0]
    - cylinder: {radius: 4, height: 44}
      transform: {rotate: {axis: y, angle: 90deg}}
      color: [0.3, 0.3, 0.3]
    - box: {size: [50, 6, 16]}
      transform: {translate: [0, 30 - l2, 0]}
      color: [0.02, 1, 0]
    - box: {size: [6, 40, 16]}
      transform: {translate: [22, 10 - l2, 0]}
      color: [0.02, 1, 0]
    - box: {size: [6, 40, 16]}
      transform: {translate: [-22, 10 - l2, 0]}
      color: [0.02, 1, 0]
    - cylinder: {radius: 4, height: 44}
      transform: {rotate: {axis: y, angle: 90deg}, translate: [0, -l2, 0]}
      color: [0.3, 0.3, 0.3]
  link3:                        # Hue[0.66]: fork holding the pin along x, shaft along -y
    - box: {size: [50, 6, 16]}
      transform: {translate: [0, -30, 0]}
      color: [0, 0.04, 1]
    - box: {size: [6, 40, 16]}
      transform: {translate: [22, -10, 0]}
      color: [0, 0.04, 1]
    - box: {size: [6, 40, 16]}
      transform: {translate: [-22, -10, 0]}
      color: [0, 0.04, 1]
    - cylinder: {radius: 4, height: 44}
      transform: {rotate: {axis: y, angle: 90deg}}
      color: [0.3, 0.3, 0.3]
    - cylinder: {radius: 10, height: l1 - 30}
      transform: {rotate: {axis: x, angle: 90deg}, translate: [0, -(l1 + 30)/2, 0]}
      color: [0, 0.04, 1]
motions:
  turn:                         # AnimateLinkage[cardanShaft, {{q1 -> 0}, {q1 -> 360 deg}}, Resolution -> 5]
    keyframes: [{q1: 0deg}, {q1: 360deg}]
    resolution: 5
expect:
  mobility: 1
  loops: 1
  driving_variables: [q1]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# A five-axis milling machine (the manual's introduction pictures one), of the table-tilting
# (trunnion) kind: the spindle moves along X, Y and Z; the workpiece table tilts about the
# A-axis (parallel to X, carried by a trunnion cradle) and turns about the C-axis (its own
# normal). Two branches of the kinematic tree hang on the bed:
#   bed - XCarriage - YSaddle - ZRam - tool          (X, Y, Z and the tool holder)
#   bed - Trunnion - Table                           (A and C)
# At x = y = z = a = c = 0 the tool tip sits on the C-axis, 460 mm above the table
# surface (900 - 150 - (350 - 60)). The inverse kinematics of the tool relative to the table (the workpiece frame) is
# solved in closed form by `linkc ik models/five_axis_mill.yaml --end tool --base Table`.
name: FiveAxisMill
units: {length: mm}
workbench: bed
parameters:
  trunnion_height: 350        # A-axis above the bed
  table_offset: 60            # table surface below the A-axis (the cradle's drop)
  spindle_height: 900         # spindle nose above the bed at z = 0
  tool_length: 150            # tool tip below the spindle nose
derived:
  table_z: trunnion_height - table_offset          # table surface above the bed at a = 0
pairs:
  - type: translational       # X: the carriage runs along the bed's x-axis
    name: X
    variables: [x]
    lower: {link: bed, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: XCarriage, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    limits: {x: [-400, 400]}
  - type: translational       # Y: the saddle runs along y
    name: Y
    variables: [y]
    lower: {link: XCarriage, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    upper: {link: YSaddle, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    limits: {y: [-300, 300]}
  - type: translational       # Z: the ram with the spindle moves vertically
    name: Z
    variables: [z]
    lower: {link: YSaddle, marker: {translate: [0, 0, spindle_height]}}
    upper: ZRam
    limits: {z: [-450, 150]}
  - type: fixed               # the tool holder: the tool tip tool_length below the nose
    name: ToolHolder
    lower: {link: ZRam, marker: {translate: [0, 0, -tool_length]}}
    upper: tool
  - type: rotational          # A: the trunnion cradle tilts about an axis parallel to x
    name: A
    variables: [a]
    lower: {link: bed, marker: {origin: [0, 0, trunnion_height], z: [1, 0, 0]}}
    upper: {link: Trunnion, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    limits: {a: [-120deg, 120deg]}
  - type: rotational          # C: the rotary table turns about its normal
    name: C
    variables: [c]
    lower: {link: Trunnion, marker: {translate: [0, 0, -table_offset]}}
    upper: Table
drive: {x: 0, y: 0, z: 0, a: 0, c: 0}
geometry:
  bed:
    - box: {size: [1400, 900, 100]}
      transform: {translate: [0, 0, -50]}
      color: [0.55, 0.55, 0.6]
    - box: {size: [80, 300, trunnion_height]}        # trunnion supports
      transform: {translate: [-420, 0, trunnion_height/2]}
      color: [0.55, 0.55, 0.6]
    - box: {size: [80, 300, trunnion_height]}
      transform: {translate: [420, 0, trunnion_height/2]}
      color: [0.55, 0.55, 0.6]
  XCarriage:
    - box: {size: [300, 120, 80]}
      transform: {translate: [0, -520, spindle_height + 300]}
      color: [0.3, 0.4, 0.7]
  YSaddle:
    - box: {size: [220, 700, 120]}
      transform: {translate: [0, -180, spindle_height + 220]}
      color: [0.3, 0.5, 0.8]
  ZRam:
    - box: {size: [160, 160, 400]}
      transform: {translate: [0, 0, 200]}
      color: [0.85, 0.85, 0.9]
  tool:
    - cylinder: {radius: 8, height: tool_length}
      transform: {translate: [0, 0, tool_length/2]}
      color: [0.9, 0.7, 0.2]
    - marker: {size: 60}
  Trunnion:
    - box: {size: [760, 360, 40]}
      transform: {translate: [0, 0, -table_offset - 40]}
      color: [0.8, 0.3, 0.2]
  Table:
    - cylinder: {radius: 250, height: 30}
      transform: {translate: [0, 0, -15]}
      color: [0.7, 0.7, 0.7]
    - box: {size: [120, 80, 60]}                      # a workpiece
      transform: {translate: [60, 30, 30]}
      color: [0.2, 0.7, 0.3]
motions:
  five_axis_pass:             # a tilted-face pass: the table tilts and turns while XYZ follow
    keyframes:
      - {x: 0, y: 0, z: 0, a: 0, c: 0}
      - {x: 120, y: -80, z: -150, a: -30deg, c: 90deg}
      - {x: -100, y: 60, z: -250, a: -60deg, c: 270deg}
      - {x: 0, y: 0, z: 0, a: 0, c: 360deg}
    resolution: 20
    trace: [{link: tool, point: [0, 0, 0]}]
expect:
  mobility: 5
  loops: 0
  driving_variables: [x, y, z, a, c]

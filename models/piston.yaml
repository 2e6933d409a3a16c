# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# One piston of the V-engine (manual sections 4.1 and 4.2): the crank-slider mechanism renamed
# "Piston", resized to the CAD parts (SetSimpleParametersTo[piston, {l1 -> 45, l2 -> 100}])
# and extended with a "Pin" link fixed to the Slider. The manual starts from the closed-form
# crankSliderMechanism1; here the loop stays implicit and linkc solves it (same branch:
# theta3 = atan2((l1 sin(p1 + theta1) - loffs)/l2, +sqrt(...))).
# The CAD meshes of the manual (PistonCrank.stl, ...) are not available: simple shapes in
# the manual's colours stand in for them (crank with counterweight and pin, rod, piston head,
# wrist pin, a see-through cylinder liner and the main bearing). Section 4.2 places the piston upright
# (PlaceLinkageTo[piston, RotationMatrix[{0, -1, 0}, pi/2]]: the cylinder axis along z, the
# crank axis along -x) and then inclines it about the crank axis by phi
# (RotationMatrix[{-1, 0, 0}, phi], AbsolutePlacement -> False) and appends d, the distance
# between the pistons of the V-engine (In[60], In[63]). The V-engine (models/v_engine.yaml)
# attaches this file four times, with p1 and phi not common.
name: Piston
units: {length: mm}
parameters:
  p1: 0              # joint pose of the crank (the V-engine's firing offset)
  l1: 45             # crank radius
  l2: 100            # connecting rod length
  l0: 15             # x of the cylinder-axis marker on the workbench
  loffs: 0           # offset of the cylinder axis from the crank centre
  phi: 45deg         # inclination of the cylinder about the crank axis (In[60])
  d: 70              # distance between the pistons of the V-engine (In[63])
placement:           # Ground -> Workbench: incline by phi (about -x) after standing upright
  - rotate: {axis: [-1, 0, 0], angle: phi}
  - rotate: {axis: [0, -1, 0], angle: 90deg}
pairs:
  - type: rotational            # RotationalJoint-1: Workbench -> Crank
    variables: [theta1]
    lower: Workbench
    upper: Crank
    pose: {theta1: p1}
  - type: rotational            # RotationalJoint-2: crank pin
    variables: [theta2]
    lower: {link: Crank, marker: {translate: [l1, 0, 0]}}
    upper: ConnectingRod
  - type: rotational            # RotationalJoint-3: wrist pin
    variables: [theta3]
    lower: {link: ConnectingRod, marker: {translate: [l2, 0, 0]}}
    upper: Slider
  - type: translational         # TranslationalJoint-4: the piston in its cylinder, closes the loop
    variables: [s]
    lower: {link: Workbench, marker: {origin: [l0, loffs, 0], z: [1, 0, 0]}}
    upper: {link: Slider, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    loop_variables: [theta2, theta3]
  - type: fixed                 # FixedJoint-5: In[55], the Pin rigidly attached to the Slider
    lower: Slider
    upper: Pin
drive: {theta1: 0deg, theta2: -p1, theta3: 0}   # the rod along the cylinder: the +sqrt branch
geometry:
  Workbench:                    # the cylinder liner (see-through) and the main bearing
    - cylinder: {radius: 33, height: 2*l1 + 65}
      transform: {rotate: {axis: y, angle: 90deg}, translate: [l2 + 22.5, loffs, 20]}
      color: [0.72, 0.76, 0.82]
      opacity: 0.3
    - cylinder: {radius: 14, height: 20}
      transform: {translate: [0, 0, -16]}
      color: [0.6, 0.6, 0.6]
  Crank:                        # RGBColor[0.332036, 0.664073, 0.664073]
    - cylinder: {radius: 30, height: 12}
      color: [0.332036, 0.664073, 0.664073]
    - link_shape: {length: l1, r1: 20, r2: 12, width: 12}
      transform: {translate: [0, 0, 10]}
      color: [0.332036, 0.664073, 0.664073]
    - link_shape: {length: 0.5*l1, r1: 20, r2: 26, width: 12}   # the counterweight
      transform: {rotate: {axis: z, angle: 180deg}, translate: [0, 0, 10]}
      color: [0.332036, 0.664073, 0.664073]
    - cylinder: {radius: 8, height: 26}                          # the crank pin
      transform: {translate: [l1, 0, 17]}
      color: [0.5, 0.5, 0.5]
  ConnectingRod:                # RGBColor[0.5, 0.5, 1]
    - link_shape: {length: l2, r1: 14, r2: 10, width: 8}
      transform: {translate: [0, 0, 20]}
      color: [0.5, 0.5, 1]
  Slider:                       # the piston head, RGBColor[0.472663, 0, 0]; its axis is x
    - cylinder: {radius: 30, height: 50}
      transform: {rotate: {axis: y, angle: 90deg}, translate: [15, 0, 20]}
      color: [0.472663, 0, 0]
  Pin:                          # the wrist pin along z, RGBColor[1, 1, 0]
    - cylinder: {radius: 7, height: 64}
      transform: {translate: [0, 0, 20]}
      color: [1, 1, 0]
motions:
  turn:
    keyframes: [{theta1: 0deg}, {theta1: 360deg}]
    resolution: 36
expect:
  mobility: 1
  loops: 1
  driving_variables: [theta1]

# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The four-bar mechanism of the manual's Quick Tour (Figure 1): link0 is the workbench
# (the frame, A-D), link1 the crank (A-B), link2 the coupler (B-C), link3 the rocker (C-D).
# The manual's OCR prints l0..l3 as "10".."13". Grashof crank-rocker: 5 + 15 <= 10 + 15.
name: FourBar
workbench: link0
placement:                      # PlaceLinkageTo[fourBarMechanism, RotationMatrix[{0,0,1}, phi]]
  rotate: {axis: z, angle: phi}
parameters:
  phi: 0deg                     # angle of link0 to the reference x-axis
  l0: 15
  l1: 5
  l2: 10
  l3: 15
pairs:
  - type: rotational            # A: RotationalJoint-1
    variables: [theta1]
    lower: link0
    upper: link1
  - type: rotational            # B: RotationalJoint-2, at the end of link1
    variables: [theta2]
    lower: {link: link1, marker: {translate: [l1, 0, 0]}}
    upper: link2
  - type: rotational            # C: RotationalJoint-3, at the end of link2
    variables: [theta3]
    lower: {link: link2, marker: {translate: [l2, 0, 0]}}
    upper: {link: link3, marker: {translate: [0, 0, 0]}}
  - type: rotational            # D: RotationalJoint-4 closes the loop (2 non-redundant equations)
    variables: [theta4]
    lower: {link: link0, marker: {translate: [l0, 0, 0]}}
    upper: {link: link3, marker: {translate: [l3, 0, 0]}}
    loop_variables: [theta2, theta3]
# theta1 = 45deg as in the Quick Tour; theta2/theta3 are the assembly guess that selects the
# branch the manual prints ($DerivedParametersB: theta2 -> 0.40727, theta3 -> -2.21875).
# (All-zero is the folded, singular pose, from which the loop cannot be closed.)
drive:
  theta1: 45deg
  theta2: 0.40727
  theta3: -2.21875
geometry:                       # the Quick Tour's LinkShapes and SurfaceColors
  link0:
    - link_shape: {length: l0, r1: 0.5, r2: 0.5, width: 0.2}
      transform: {translate: [0, 0, -0.3]}
      color: [0.75, 0.75, 0.75]   # GrayLevel[0.75]
  link1:
    - link_shape: {length: l1, r1: 1, r2: 1, width: 0.1}
      color: [1, 1, 0]            # RGBColor[1, 1, 0]
  link2:
    - link_shape: {length: l2, r1: 1, r2: 1, width: 0.1}
      transform: {translate: [0, 0, 0.2]}
      color: [0.5, 0.5, 1]
  link3:
    - link_shape: {length: l3, r1: 1, r2: 1, width: 0.1}
      color: [0.5, 0, 0.9]
motions:
  crank:                        # full crank turn, 72 segments: 73 frames
    keyframes: [{theta1: 0deg}, {theta1: 360deg}]
    resolution: 72
  quick_tour:                   # WriteVRMLAnimation of the Quick Tour: Resolution -> 20,
    keyframes: [{theta1: 0deg}, {theta1: 360deg}]   # TracePoints -> {"link2", {0, 5, 0}}
    resolution: 20
    trace: [{link: link2, point: [0, 5, 0]}]
expect:
  mobility: 1
  loops: 1
  driving_variables: [theta1]

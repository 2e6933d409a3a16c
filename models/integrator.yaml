# yaml-language-server: $schema=../schemas/linkc-1.schema.json
linkc: 1
# The Abdank-Abakanowicz integrator (integraph) pictured in the manual's introduction: it
# draws Y(x) = (1/a) * integral of y dx while a stylus follows the curve y(x).
# - carriage: runs along x on the board's rails (driving variable x);
# - tracer: slides along y on the carriage, its stylus on the given curve (driving y);
# - arm: the measuring arm, pivoted on the carriage at O = (-a, 0); it passes through the
#   sleeve that turns on the tracer, so tan(phi) = y / a (the loop closed by "through");
# - wheelCarriage: slides along y on the carriage at x = xw and carries the pen of the
#   integral curve (driving Y); wheelFrame: the integrating wheel's fork, turning on it, is
#   kept parallel to the arm by a parallelogram (the guide sliding on the arm and the two
#   equal rods: loops "rod1" and "rod2"), so the wheel rolls along the slope y / a.
# The rolling wheel itself makes dY = (y / a) dx: a non-holonomic constraint (a relation of
# velocities that no pose equation expresses), which format v1 cannot state. Y therefore
# stays a driving variable; the motion "integrate" drives it with the integral of its curve
# y = A sin(2 pi x / L), Y = A L / (2 pi a) (1 - cos(2 pi x / L)), keyframe by keyframe.
name: Integrator
units: {length: mm}
parameters:
  a: 80              # the base: from the arm's pivot O to the tracer's rail
  xw: -20            # x of the wheel carriage's rail on the carriage
  c: 80              # length of the parallelogram's rods
  d: 40              # offset of the rods' ends on the wheel fork (across the fork)
  e: 40              # length of the parallelogram's sides (on the guide and on the fork)
  A: 30              # amplitude and period of the curve the motion follows
  L: 200
pairs:
  - type: translational         # the carriage on the board's rails
    name: rails
    variables: [x]
    lower: {link: Workbench, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: carriage, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - type: translational         # the tracer along the carriage
    name: tracing
    variables: [y]
    lower: {link: carriage, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    upper: {link: tracer, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
  - type: rotational            # the measuring arm's pivot O
    name: pivot
    variables: [phi]
    lower: {link: carriage, marker: {translate: [-a, 0, 0]}}
    upper: arm
  - type: rotational            # the sleeve turning on the tracer
    name: sleeve
    variables: [psi]
    lower: tracer
    upper: sleeve
  - type: translational         # the wheel carriage along the carriage (the integral Y)
    name: integral
    variables: [Y]
    lower: {link: carriage, marker: {origin: [xw, 0, 0], z: [0, 1, 0]}}
    upper: {link: wheelCarriage, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
  - type: rotational            # the wheel's fork turning on the wheel carriage
    name: fork
    variables: [theta]
    lower: wheelCarriage
    upper: wheelFrame
  - type: translational         # the parallelogram's guide sliding on the arm
    name: guiding
    variables: [v]
    lower: {link: arm, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: guide, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - type: rotational
    name: rod1Base
    variables: [r1]
    lower: guide
    upper: rod1
  - type: rotational
    name: rod2Base
    variables: [r2]
    lower: {link: guide, marker: {translate: [e, 0, 0]}}
    upper: rod2
  - type: translational         # the arm slides through the sleeve: closes the first loop
    name: through
    variables: [u]
    lower: {link: sleeve, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: arm, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    loop_variables: [phi, psi]
  - type: rotational            # rod 1 on the fork
    name: rod1End
    variables: [w1]
    lower: {link: rod1, marker: {translate: [c, 0, 0]}}
    upper: {link: wheelFrame, marker: {translate: [0, d, 0]}}
    loop_variables: [v, r1]
  - type: rotational            # rod 2 on the fork: the parallelogram is closed
    name: rod2End
    variables: [w2]
    lower: {link: rod2, marker: {translate: [c, 0, 0]}}
    upper: {link: wheelFrame, marker: {translate: [e, d, 0]}}
    loop_variables: [r2, theta]
# at rest: the stylus and the pen on the x-axis, the arm along it, the rods at 30 deg
drive: {x: 0, y: 0, Y: 0, phi: 0, psi: 0, theta: 0, v: -9.282, r1: 30deg, r2: 30deg}
geometry:
  Workbench:                    # the drawing board and the carriage's two rails
    - box: {size: [360, 160, 2]}
      transform: {translate: [70, 0, -14]}
      color: [0.96, 0.95, 0.9]
    - box: {size: [360, 8, 6]}
      transform: {translate: [70, 76, -10]}
      color: [0.55, 0.55, 0.6]
    - box: {size: [360, 8, 6]}
      transform: {translate: [70, -76, -10]}
      color: [0.55, 0.55, 0.6]
  carriage:                     # the bridge across the board, the wheel rail and the pivot bar
    - box: {size: [10, 160, 6]}
      transform: {translate: [0, 0, -4]}
      color: [0.3, 0.45, 0.7]
    - box: {size: [6, 160, 4]}
      transform: {translate: [xw, 0, -5]}
      color: [0.3, 0.45, 0.7]
    - box: {size: [a + 10, 8, 4]}
      transform: {translate: [-a/2, -74, -5]}
      color: [0.3, 0.45, 0.7]
    - box: {size: [8, 76, 4]}
      transform: {translate: [-a, -38, -5]}
      color: [0.3, 0.45, 0.7]
    - cylinder: {radius: 5, height: 6}
      transform: {translate: [-a, 0, -3]}
      color: [0.25, 0.25, 0.28]
  tracer:                       # the block on the bridge and its stylus
    - box: {size: [16, 12, 6]}
      transform: {translate: [0, 0, 2]}
      color: [0.85, 0.35, 0.2]
    - cylinder: {radius: 1.5, height: 14}
      transform: {translate: [0, 0, -6]}
      color: [0.15, 0.15, 0.15]
  sleeve:                       # the sleeve the arm slides through
    - box: {size: [18, 8, 8]}
      transform: {translate: [0, 0, 8]}
      color: [0.85, 0.6, 0.2]
  arm:                          # the measuring arm (a ruler from its pivot)
    - box: {size: [200, 4, 3]}
      transform: {translate: [80, 0, 8]}
      color: [0.9, 0.8, 0.3]
  guide:                        # the parallelogram's side sliding on the arm
    - box: {size: [e + 8, 8, 4]}
      transform: {translate: [e/2, 0, 12]}
      color: [0.5, 0.3, 0.6]
  rod1:
    - link_shape: {length: c, r1: 3, r2: 3, width: 2}
      transform: {translate: [0, 0, 15]}
      color: [0.6, 0.4, 0.7]
  rod2:
    - link_shape: {length: c, r1: 3, r2: 3, width: 2}
      transform: {translate: [0, 0, 15]}
      color: [0.6, 0.4, 0.7]
  wheelCarriage:                # the block on the wheel rail and the pen of Y(x)
    - box: {size: [12, 14, 6]}
      transform: {translate: [0, 0, 0]}
      color: [0.2, 0.6, 0.45]
    - cylinder: {radius: 1.5, height: 14}
      transform: {translate: [0, 0, -7]}
      color: [0.1, 0.3, 0.8]
  wheelFrame:                   # the fork (parallel to the arm) and the integrating wheel
    - box: {size: [e + 8, 6, 4]}
      transform: {translate: [e/2, d, 6]}
      color: [0.2, 0.6, 0.45]
    - box: {size: [6, d + 6, 4]}
      transform: {translate: [0, d/2, 6]}
      color: [0.2, 0.6, 0.45]
    - cylinder: {radius: 9, height: 3}
      transform: {rotate: {axis: x, angle: 90deg}, translate: [e/2, d, -4]}
      color: [0.25, 0.25, 0.28]
motions:
  integrate:                    # the stylus on y = A sin(2 pi x / L), the pen on its integral
    keyframes:
      - {x: 0, y: A*sin(2*pi*0/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*0/L))}
      - {x: 10, y: A*sin(2*pi*10/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*10/L))}
      - {x: 20, y: A*sin(2*pi*20/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*20/L))}
      - {x: 30, y: A*sin(2*pi*30/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*30/L))}
      - {x: 40, y: A*sin(2*pi*40/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*40/L))}
      - {x: 50, y: A*sin(2*pi*50/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*50/L))}
      - {x: 60, y: A*sin(2*pi*60/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*60/L))}
      - {x: 70, y: A*sin(2*pi*70/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*70/L))}
      - {x: 80, y: A*sin(2*pi*80/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*80/L))}
      - {x: 90, y: A*sin(2*pi*90/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*90/L))}
      - {x: 100, y: A*sin(2*pi*100/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*100/L))}
      - {x: 110, y: A*sin(2*pi*110/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*110/L))}
      - {x: 120, y: A*sin(2*pi*120/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*120/L))}
      - {x: 130, y: A*sin(2*pi*130/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*130/L))}
      - {x: 140, y: A*sin(2*pi*140/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*140/L))}
      - {x: 150, y: A*sin(2*pi*150/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*150/L))}
      - {x: 160, y: A*sin(2*pi*160/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*160/L))}
      - {x: 170, y: A*sin(2*pi*170/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*170/L))}
      - {x: 180, y: A*sin(2*pi*180/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*180/L))}
      - {x: 190, y: A*sin(2*pi*190/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*190/L))}
      - {x: 200, y: A*sin(2*pi*200/L), Y: A*L/(2*pi*a)*(1 - cos(2*pi*200/L))}
    resolution: 4
    trace:
      - {link: tracer, point: [0, 0, -12.5]}
      - {link: wheelCarriage, point: [0, 0, -12.5]}
expect:
  mobility: 3
  loops: 3
  driving_variables: [x, y, Y]

"""Mechanisms not in the repository, written here as a new user would write them: other names,
other marker frames ({origin, z} with axes along -z or y, rotated markers), other pairs closing
the loops, pairs in shuffled order, the four-bar as two branches meeting at a pin, a Klann
leg, Hoeken's linkage, a 5R five-bar (two drivers), the Peaucellier-Lipkin cell, crank-slider
formulations (slider driven with the crank closing the loop, the coupler closing it, the
rotating guide, the hand pump), a Scotch yoke, an elliptic trammel, a planar 3-RRR driven
by its platform and a boom lifted by a hydraulic cylinder. Each is resolved in closed form
and verified: printed branches (plain evaluator) against the closed-form pose, and every
branch against the numeric pose continued along it over a motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import closed_form
from resolved_checks import (
    check_every_loop_solved,
    check_motion_matches_numeric,
    check_printed_branches,
    compile_fresh,
    driver_frames,
    shuffled_stephenson,
)

import linkc
from linkc.symbolic.closed_form import ClosedFormLinkage

FOURBAR_PINS = """\
linkc: 1
name: PinnedFourBar
workbench: base
parameters: {g: 6, a: 2, b: 5, c: 4}
pairs:
  - type: rotational
    name: input
    variables: [alpha]
    lower: {link: base, marker: {origin: [0, 0, 0], z: [0, 0, -1]}}
    upper: arm
  - type: rotational
    name: output
    variables: [delta]
    lower: {link: base, marker: {origin: [g, 0, 0], z: [0, 0, -1]}}
    upper: {link: lever, marker: {origin: [0, 0, 0], z: [0, 0, -1]}}
  - type: rotational
    name: elbow
    variables: [beta]
    lower: {link: arm, marker: {origin: [a, 0, 0], z: [0, 0, 1]}}
    upper: {link: link_bc, marker: {origin: [0, 0, 0], z: [0, 0, -1]}}
  - type: rotational
    name: pin
    variables: [gamma]
    lower: {link: link_bc, marker: {origin: [b, 0, 0], z: [0, 0, 1]}}
    upper: {link: lever, marker: {origin: [c, 0, 0], z: [0, 0, 1]}}
drive: {alpha: 30deg, delta: 1.5, beta: 1.0}
motions:
  turn: {keyframes: [{alpha: 0deg}, {alpha: 360deg}], resolution: 72}
expect: {mobility: 1, loops: 1, driving_variables: [alpha]}
"""

FOURBAR_XZ = """\
linkc: 1
name: VerticalFourBar
workbench: stand
parameters: {ground: 6, crank: 2, coupler: 5, rocker: 4}
pairs:
  - type: revolute
    variables: [c3]
    lower: {link: coupler, marker: {origin: [coupler, 0, 0], z: [0, 1, 0]}}
    upper: {link: rocker, marker: {origin: [rocker, 0, 0], z: [0, 1, 0]}}
  - type: revolute
    variables: [c1]
    lower: {link: stand, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    upper: {link: crank, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
  - type: revolute
    variables: [c2]
    lower: {link: crank, marker: {origin: [crank, 0, 0], z: [0, 1, 0]}}
    upper: {link: coupler, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
  - type: revolute
    variables: [c4]
    lower: {link: stand, marker: {origin: [ground, 0, 0], z: [0, 1, 0]}}
    upper: {link: rocker, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    loop_variables: [c2, c3]
drive: {c1: 40deg, c2: -1.0, c3: 2.0}
motions:
  turn: {keyframes: [{c1: 0deg}, {c1: 360deg}], resolution: 72}
expect: {mobility: 1, loops: 1, driving_variables: [c1]}
"""

HOEKEN = """\
linkc: 1
name: HoekensLinkage
parameters: {crank: 1, ground: 2, coupler: 2.5, rocker: 2.5, tracer: 5}
pairs:
  - {type: revolute, variables: [t], lower: Workbench, upper: crank_bar}
  - type: revolute
    variables: [u]
    lower: {link: crank_bar, marker: {translate: [crank, 0, 0]}}
    upper: triangle_bar
  - type: revolute
    variables: [v]
    lower: {link: triangle_bar, marker: {translate: [coupler, 0, 0]}}
    upper: rocker_bar
  - type: revolute
    variables: [w]
    lower: {link: Workbench, marker: {translate: [ground, 0, 0]}}
    upper:
      link: rocker_bar
      marker: {rotate: {axis: z, angle: 180deg}, translate: [rocker, 0, 0]}
drive: {t: 90deg, u: -0.5, v: -1.5}
motions:
  stride:
    keyframes: [{t: 0deg}, {t: 360deg}]
    resolution: 72
    trace: [{link: triangle_bar, point: [tracer, 0, 0]}]
expect: {mobility: 1, loops: 1, driving_variables: [t]}
"""

KLANN = """\
linkc: 1
name: KlannLeg
workbench: chassis
parameters: {r: 1, px: -2.5, py: 2, qx: -3, qy: -1, rocker_a: 2, rocker_b: 2, ab: 3, cx: 5,
             cy: -1.5, cd: 3, fx: 2, fy: -4}
pairs:
  - {type: rotational, name: crank_axle, variables: [theta], lower: chassis, upper: crank}
  - type: rotational
    name: upper_pivot
    variables: [rho1]
    lower: {link: chassis, marker: {translate: [px, py, 0]}}
    upper: upper_rocker
  - type: rotational
    name: crank_pin
    variables: [q_a]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: connector
  - type: rotational
    name: rocker_pin
    variables: [q_b]
    lower: {link: connector, marker: {translate: [ab, 0, 0]}}
    upper: {link: upper_rocker, marker: {translate: [rocker_a, 0, 0]}}
    loop_variables: [rho1, q_a]
  - type: rotational
    name: knee
    variables: [q_c]
    lower: {link: connector, marker: {translate: [cx, cy, 0]}}
    upper: leg
  - type: rotational
    name: lower_pivot
    variables: [rho2]
    lower: {link: chassis, marker: {translate: [qx, qy, 0]}}
    upper: lower_rocker
  - type: rotational
    name: hip
    variables: [q_d]
    lower: {link: leg, marker: {translate: [cd, 0, 0]}}
    upper: {link: lower_rocker, marker: {translate: [rocker_b, 0, 0]}}
    loop_variables: [q_c, rho2]
drive: {theta: 0deg, rho1: -1.3177, q_a: 3.1204, q_c: 1.2446, rho2: -3.034}
motions:
  walk:
    keyframes: [{theta: 0deg}, {theta: 360deg}]
    resolution: 72
    trace: [{link: leg, point: [fx, fy, 0]}]
expect: {mobility: 1, loops: 2, driving_variables: [theta]}
"""

FIVEBAR = """\
linkc: 1
name: FiveBar5R
workbench: frame
parameters: {d: 3, l1: 2, l2: 2, l3: 3, l4: 3}
pairs:
  - {type: rotational, variables: [q1], lower: frame, upper: left_crank}
  - type: rotational
    variables: [q2]
    lower: {link: frame, marker: {translate: [d, 0, 0]}}
    upper: right_crank
  - type: rotational
    variables: [q3]
    lower: {link: left_crank, marker: {translate: [l1, 0, 0]}}
    upper: left_arm
  - type: rotational
    variables: [q4]
    lower: {link: right_crank, marker: {translate: [l2, 0, 0]}}
    upper: right_arm
  - type: rotational
    variables: [q5]
    lower: {link: left_arm, marker: {translate: [l3, 0, 0]}}
    upper: {link: right_arm, marker: {translate: [l4, 0, 0]}}
    loop_variables: [q3, q4]
drive: {q1: 100deg, q2: 80deg, q3: -0.9, q4: 0.9}
motions:
  sweep:
    keyframes: [{q1: 150deg, q2: 60deg}, {q1: 90deg, q2: 30deg}, {q1: 120deg, q2: 100deg}]
    resolution: 60
expect: {mobility: 2, loops: 1, driving_variables: [q1, q2]}
"""

PEAUCELLIER = """\
linkc: 1
name: PeaucellierLipkin
workbench: ground_link
parameters: {arm: 4, side: 3, crank: 2}
pairs:
  - type: rotational
    variables: [phi]
    lower: {link: ground_link, marker: {translate: [crank, 0, 0]}}
    upper: input_crank
  - {type: rotational, variables: [a1], lower: ground_link, upper: arm_a}
  - {type: rotational, variables: [a2], lower: ground_link, upper: arm_b}
  - type: rotational
    variables: [u1]
    lower: {link: input_crank, marker: {translate: [crank, 0, 0]}}
    upper: side_pa
  - type: rotational
    variables: [u2]
    lower: {link: input_crank, marker: {translate: [crank, 0, 0]}}
    upper: side_pb
  - type: rotational
    variables: [ca]
    lower: {link: side_pa, marker: {translate: [side, 0, 0]}}
    upper: {link: arm_a, marker: {translate: [arm, 0, 0]}}
  - type: rotational
    variables: [cb]
    lower: {link: side_pb, marker: {translate: [side, 0, 0]}}
    upper: {link: arm_b, marker: {translate: [arm, 0, 0]}}
  - type: rotational
    variables: [v1]
    lower: {link: arm_a, marker: {translate: [arm, 0, 0]}}
    upper: side_aq
  - type: rotational
    variables: [v2]
    lower: {link: arm_b, marker: {translate: [arm, 0, 0]}}
    upper: side_bq
  - type: rotational
    variables: [cq]
    lower: {link: side_aq, marker: {translate: [side, 0, 0]}}
    upper: {link: side_bq, marker: {translate: [side, 0, 0]}}
drive: {phi: 60deg, a1: 1.339, a2: -0.2918, u1: 1.2901, u2: -2.3373, v1: -2.6291, v2: 2.6291}
motions:
  sweep:
    keyframes: [{phi: -120deg}, {phi: 120deg}]
    resolution: 48
    trace: [{link: side_aq, point: [side, 0, 0]}]
expect: {mobility: 1, loops: 3, driving_variables: [phi]}
"""

SLIDER_DRIVEN = """\
linkc: 1
name: SliderDrivenCrank
workbench: bed
parameters: {r: 4, L: 10}
pairs:
  - type: prismatic
    variables: [s]
    lower: {link: bed, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - {type: revolute, variables: [b], lower: block, upper: rod}
  - type: revolute
    variables: [c]
    lower: {link: rod, marker: {translate: [L, 0, 0]}}
    upper: {link: crank, marker: {translate: [r, 0, 0]}}
  - {type: revolute, variables: [theta], lower: bed, upper: crank, loop_variables: [b, c]}
drive: {s: 11, b: 2.77, c: -1.63}
motions:
  push: {keyframes: [{s: 7}, {s: 13}], resolution: 40}
expect: {mobility: 1, loops: 1, driving_variables: [s]}
"""

COUPLER_CLOSED = """\
linkc: 1
name: CouplerClosedSliderCrank
workbench: frame
parameters: {r: 4, L: 10}
pairs:
  - {type: revolute, variables: [theta], lower: frame, upper: crank}
  - type: prismatic
    variables: [x]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: slider, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - {type: revolute, variables: [phi], lower: slider, upper: rod}
  - type: revolute
    variables: [psi]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: rod, marker: {translate: [L, 0, 0]}}
    loop_variables: [x, phi]
drive: {theta: 45deg, x: 12.42, phi: 2.854}
motions:
  turn: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
expect: {mobility: 1, loops: 1, driving_variables: [theta]}
"""

ROTATING_GUIDE = """\
linkc: 1
name: RotatingGuide
workbench: frame
parameters: {r: 3, c: 1}
pairs:
  - {type: rotational, variables: [theta], lower: frame, upper: crank}
  - type: rotational
    variables: [psi]
    lower: {link: frame, marker: {translate: [0, -c, 0]}}
    upper: guide
  - type: rotational
    variables: [beta]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: block
  - type: translational
    variables: [sigma]
    lower: {link: guide, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    loop_variables: [psi, beta]
drive: {theta: 30deg, psi: 0.766, beta: 0.242}
motions:
  turn: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
expect: {mobility: 1, loops: 1, driving_variables: [theta]}
"""

HAND_PUMP = """\
linkc: 1
name: HandPump
workbench: frame
parameters: {r: 2, L: 7, gy: 4}
pairs:
  - type: translational
    variables: [x]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: plunger, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - {type: rotational, variables: [theta], lower: plunger, upper: handle}
  - type: rotational
    variables: [beta]
    lower: {link: handle, marker: {translate: [r, 0, 0]}}
    upper: strut
  - type: rotational
    variables: [gamma]
    lower: {link: frame, marker: {translate: [0, gy, 0]}}
    upper: {link: strut, marker: {translate: [L, 0, 0]}}
    loop_variables: [x, beta]
drive: {theta: 30deg, x: 4.59, beta: 2.174}
motions:
  pump: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
expect: {mobility: 1, loops: 1, driving_variables: [theta]}
"""

SCOTCH_YOKE = """\
linkc: 1
name: ScotchYoke
workbench: frame
parameters: {r: 3}
pairs:
  - {type: rotational, variables: [theta], lower: frame, upper: crank}
  - type: rotational
    variables: [beta]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: block
  - type: translational
    variables: [u]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: yoke, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - type: translational
    variables: [v]
    lower: {link: yoke, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    loop_variables: [beta, u]
drive: {theta: 30deg, beta: -0.5236, u: 2.598}
motions:
  turn: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
expect: {mobility: 1, loops: 1, driving_variables: [theta]}
"""

TRAMMEL = """\
linkc: 1
name: EllipticTrammel
workbench: frame
parameters: {a: 5}
pairs:
  - type: translational
    variables: [x]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: slider_x, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - {type: rotational, variables: [theta], lower: slider_x, upper: bar}
  - type: rotational
    variables: [beta]
    lower: {link: bar, marker: {translate: [a, 0, 0]}}
    upper: slider_y
  - type: translational
    variables: [y]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    upper: {link: slider_y, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    loop_variables: [x, beta]
drive: {theta: 120deg, x: 2.5, beta: -2.094}
motions:
  swing: {keyframes: [{theta: 100deg}, {theta: 170deg}], resolution: 35}
expect: {mobility: 1, loops: 1, driving_variables: [theta]}
"""

THREE_RRR = """\
linkc: 1
name: PlanarThreeRRR
workbench: base
parameters: {rb: 5, rp: 1, l1: 4, l2: 4}
pairs:
  - {type: planar, variables: [px, py, pphi], lower: base, upper: platform}
  - type: rotational
    variables: [q11]
    lower:
      link: base
      marker: {rotate: {axis: z, angle: 90deg}, translate: [0, rb, 0]}
    upper: link11
  - type: rotational
    variables: [q12]
    lower: {link: link11, marker: {translate: [l1, 0, 0]}}
    upper: link12
  - type: rotational
    variables: [q13]
    lower: {link: link12, marker: {translate: [l2, 0, 0]}}
    upper: {link: platform, marker: {translate: [0, rp, 0]}}
    loop_variables: [q11, q12]
  - type: rotational
    variables: [q21]
    lower:
      link: base
      marker: {rotate: {axis: z, angle: 210deg}, translate: [-rb*sqrt(3)/2, -rb/2, 0]}
    upper: link21
  - type: rotational
    variables: [q22]
    lower: {link: link21, marker: {translate: [l1, 0, 0]}}
    upper: link22
  - type: rotational
    variables: [q23]
    lower: {link: link22, marker: {translate: [l2, 0, 0]}}
    upper: {link: platform, marker: {translate: [-rp*sqrt(3)/2, -rp/2, 0]}}
    loop_variables: [q21, q22]
  - type: rotational
    variables: [q31]
    lower:
      link: base
      marker: {rotate: {axis: z, angle: 330deg}, translate: [rb*sqrt(3)/2, -rb/2, 0]}
    upper: link31
  - type: rotational
    variables: [q32]
    lower: {link: link31, marker: {translate: [l1, 0, 0]}}
    upper: link32
  - type: rotational
    variables: [q33]
    lower: {link: link32, marker: {translate: [l2, 0, 0]}}
    upper: {link: platform, marker: {translate: [rp*sqrt(3)/2, -rp/2, 0]}}
    loop_variables: [q31, q32]
drive: {px: 0, py: 0, pphi: 0, q11: 2.094, q12: 2.094, q21: 2.094, q22: 2.094, q31: 2.094,
        q32: 2.094}
motions:
  shift: {keyframes: [{px: -1, pphi: -20deg}, {px: 1, py: 0.5, pphi: 20deg}], resolution: 40}
expect: {mobility: 3, loops: 3, driving_variables: [px, py, pphi]}
"""

BOOM = """\
linkc: 1
name: BoomCylinder
workbench: chassis
parameters: {ax: 1, ay: -1, boom: 3}
pairs:
  - {type: rotational, variables: [b], lower: chassis, upper: boom_arm}
  - type: rotational
    variables: [c]
    lower: {link: chassis, marker: {translate: [ax, ay, 0]}}
    upper: barrel
  - type: translational
    variables: [s]
    lower: {link: barrel, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: piston_rod, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - type: rotational
    variables: [e]
    lower: {link: piston_rod}
    upper: {link: boom_arm, marker: {translate: [boom, 0, 0]}}
    loop_variables: [b, c]
drive: {s: 3, b: 1.0, c: 1.5}
motions:
  lift: {keyframes: [{s: 2}, {s: 4}], resolution: 40}
expect: {mobility: 1, loops: 1, driving_variables: [s]}
"""


#: name -> (text, motion, dyad types per unit, valid branches per unit)
MECHANISMS = {
    "fourbar_pins": (FOURBAR_PINS, "turn", [["RRR"]], [2]),
    "fourbar_xz": (FOURBAR_XZ, "turn", [["RRR"]], [2]),
    "hoeken": (HOEKEN, "stride", [["RRR"]], [2]),
    "klann": (KLANN, "walk", [["RRR", "RRR"]], [2]),
    "fivebar": (FIVEBAR, "sweep", [["RRR"]], [2]),
    "peaucellier": (PEAUCELLIER, "sweep", [["RRR", "RRR", "RRR"]], [4]),
    "slider_driven": (SLIDER_DRIVEN, "push", [["RRR"]], [2]),
    "coupler_closed": (COUPLER_CLOSED, "turn", [["PRR"]], [2]),
    "rotating_guide": (ROTATING_GUIDE, "turn", [["RPR"]], [2]),
    "hand_pump": (HAND_PUMP, "pump", [["PRR"]], [2]),
    "scotch_yoke": (SCOTCH_YOKE, "turn", [["PPR"]], [1]),
    "trammel": (TRAMMEL, "swing", [["PRP"]], [1]),
    "three_rrr": (THREE_RRR, "shift", [["RRR"]] * 3, [2, 2, 2]),
    # a hydraulic cylinder of driven length: barrel and rod are one composite link
    "boom": (BOOM, "lift", [["RRR"]], [2]),
}


#: the module's tests share their mechanisms' resolution (a module fixture): one
#: worker runs them all (pytest-xdist, ``--dist loadgroup``)
pytestmark = pytest.mark.xdist_group("resolved_mechanisms")


@pytest.fixture(scope="module", params=sorted(MECHANISMS))
def mechanism(request, tmp_path_factory):
    name = request.param
    return name, *compile_fresh(tmp_path_factory.mktemp(name), name, MECHANISMS[name][0])


def test_every_loop_is_solved_by_dyads(mechanism):
    name, _, lk, cf, doc = mechanism
    check_every_loop_solved(doc)
    _, _, types, valid = MECHANISMS[name]
    assert [[d["type"] for d in u.structure["dyads"]] for u in cf.units] == types
    assert [len(u.valid) for u in cf.units] == valid
    assert all(u.method == "planar" for u in cf.units)


def test_printed_branches_equal_the_closed_form_pose(mechanism):
    name, path, lk, cf, doc = mechanism
    check_printed_branches(path, lk, doc, cf, cli=name in ("klann", "three_rrr"))


def test_branches_follow_the_numeric_pose(mechanism):
    name, _, lk, cf, _ = mechanism
    frames = driver_frames(lk, MECHANISMS[name][1])
    assert check_motion_matches_numeric(lk, cf, frames) >= frames.shape[0]


def test_peaucellier_draws_a_straight_line(tmp_path):
    path = tmp_path / "peaucellier.yaml"
    path.write_text(PEAUCELLIER)
    lk = linkc.compile_file(path)
    cf = ClosedFormLinkage(lk)
    # the rhombus flattens (A, P, Q, B on one line) where |OP| = sqrt(7), |phi| = 1.696: the
    # dyad of Q passes its singular point there, and the cell continues on its other sign
    phi = np.linspace(-1.69, 1.69, 41)
    x, p = cf.solve({"phi": phi})
    t = cf.link_transforms(x, p)[:, lk.link_index["side_aq"]]
    q = t[:, :3, :3] @ np.array([3.0, 0.0, 0.0]) + t[:, :3, 3]
    # inversion: OP * OQ = arm^2 - side^2 = 7, P on the circle of radius 2 about (2, 0)
    assert np.abs(q[:, 0] - 7 / 4).max() < 1e-12


def test_driven_from_its_dyad_the_stephenson_chain_is_a_triad(tmp_path):
    """In this order the compiler drives the six-bar at O3: the four remaining moving links
    form an Assur group of class III, which no chain of dyads solves; it says so."""
    lk = linkc.compile_file(shuffled_stephenson(tmp_path, {}))
    assert lk.driving_variables == ("q_o3",)
    cf = ClosedFormLinkage(lk)
    assert not cf.available and len(cf.numeric_loops) == 2
    planar = [a for lc in cf.loops for a in lc.attempts if a["method"] == "planar"]
    assert len(planar) == 2 and all("Assur group of a higher class" in a["reason"]
                                    for a in planar)


def test_shuffled_pairs_give_the_same_mechanism(tmp_path):
    """The bundled Stephenson six-bar with its pairs in another order (other closing pairs,
    other loop variables): the same link placements on every branch."""
    lk = linkc.compile_file(shuffled_stephenson(tmp_path, {"E": ["q_o3", "q_g"],
                                                           "O2": ["q_a", "q_b"]}))
    original = closed_form("stephenson_sixbar.yaml")
    shuffled = ClosedFormLinkage(lk)
    assert shuffled.available and shuffled.linkage.driving_variables == ("theta",)
    assert [p.name for p in shuffled.linkage.pairs if p.loop_closing] != \
        [p.name for p in original.linkage.pairs if p.loop_closing]
    theta = np.linspace(-math.pi, math.pi, 25)

    def placements(cf):
        out = []
        for k in range(len(cf.branches)):
            x, p = cf.solve({"theta": theta}, branch=k)
            t = cf.link_transforms(x, p)
            out.append(np.stack([t[:, cf.linkage.link_index[n]]
                                 for n in sorted(cf.linkage.links)], axis=1))
        return out

    def same(u, v) -> bool:  # frames where a branch is not real: the same in both
        real_u = ~np.isnan(u).reshape(len(theta), -1).any(axis=1)
        real_v = ~np.isnan(v).reshape(len(theta), -1).any(axis=1)
        return bool((real_u == real_v).all() and real_u.any()
                    and np.abs(u[real_u] - v[real_u]).max() < 1e-9)

    a, b = placements(original), placements(shuffled)
    assert len(a) == len(b) == 4
    for branch in b:
        assert sum(same(branch, other) for other in a) == 1

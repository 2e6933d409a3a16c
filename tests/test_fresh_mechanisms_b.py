"""Mechanisms written fresh (not bundled): serial arms with rotated markers and DH frames,
inverse kinematics, rates, time-dependent drives, attachments and exporters, each checked
against numbers computed here independently (numpy forward kinematics from the marker
definitions, central finite differences)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import compiled, run_cli
from frames import rot, trans

import linkc
from linkc.symbolic.ik import solve_model_ik

# --- independent forward kinematics ----------------------------------------------------------


def marker(axis: str = "z", angle: float = 0.0, at=(0.0, 0.0, 0.0)) -> np.ndarray:
    """``{rotate: {axis, angle}, translate: at}``: rotation, then translation."""
    return trans(*at) @ rot(axis, angle)


def chain(steps, q) -> np.ndarray:
    """Product of ``M_lower J(q) inv(M_upper)`` (J: Rz for "R", Tz for "P")."""
    t = np.eye(4)
    for (kind, lower, upper), v in zip(steps, q, strict=True):
        joint = rot("z", v) if kind == "R" else trans(0, 0, v)
        t = t @ lower @ joint @ np.linalg.inv(upper)
    return t


def dh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """Standard Denavit-Hartenberg: ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``."""
    return rot("z", theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot("x", alpha)


def link_pose(linkage, name: str) -> np.ndarray:
    """``T_ground_link`` of link ``name`` at the model's pose."""
    return linkage.link_transforms(linkage.reference)[linkage.link_index[name]]


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def check_branches(model_ik, target: np.ndarray, fk, q0) -> np.ndarray:
    """Every real branch reproduces ``target`` through ``fk`` to 1e-9 and one branch is
    ``q0``; returns the branches."""
    q, _ = model_ik.evaluate_target(target)
    real = q[~np.isnan(q).any(axis=1)]
    assert len(real) > 0
    for row in real:
        assert np.abs(fk(row) - target).max() < 1e-9
    gap = np.abs(np.angle(np.exp(1j * (real - np.asarray(q0))))).max(axis=1)
    assert gap.min() < 1e-9
    return real


DEG = math.pi / 180

# --- a 6R arm with a spherical wrist, written with rotated markers ---------------------------

# Its parameter z2 (and the joint names s1..s6) are names the ik target entries x1..O3 used
# to share: the target's z2 was the parameter's, and every branch failed.
WRIST6 = """\
linkc: 1
name: Wrist6
workbench: plinth
parameters: {h1: 0.3, a1: 0.1, z2: 0.2, l2: 0.6, e3: 0.05, b4: 0.1, l4: 0.4, w5: 0.3, f6: 0.08}
pairs:
  - {name: waist, type: rotational, variables: [s1],
     lower: {link: plinth, marker: {translate: [0, 0, h1]}}, upper: column}
  - {name: shoulder, type: rotational, variables: [s2],
     lower: {link: column, marker: {rotate: {axis: x, angle: 90deg}, translate: [a1, 0, z2]}},
     upper: {link: boom, marker: {rotate: {axis: y, angle: 90deg}}}}
  - {name: elbow, type: rotational, variables: [s3],
     lower: {link: boom, marker: {rotate: {axis: y, angle: -90deg}, translate: [0, l2, e3]}},
     upper: fore}
  - {name: roll, type: rotational, variables: [s4],
     lower: {link: fore, marker: {rotate: {axis: x, angle: -90deg}, translate: [b4, l4, 0]}},
     upper: wr1}
  - {name: pitch, type: rotational, variables: [s5],
     lower: {link: wr1, marker: {rotate: {axis: y, angle: 90deg}, translate: [0, 0, w5]}},
     upper: {link: wr2, marker: {rotate: {axis: z, angle: 45deg}}}}
  - {name: yaw, type: rotational, variables: [s6],
     lower: {link: wr2, marker: {rotate: {axis: x, angle: 90deg}}},
     upper: {link: flange, marker: {translate: [0, 0, -f6]}}}
drive: {s1: 0.1, s2: 0.2, s3: 0.3, s4: 0.4, s5: 0.5, s6: 0.6}
"""

WRIST6_STEPS = [
    ("R", marker(at=(0, 0, 0.3)), np.eye(4)),
    ("R", marker("x", 90 * DEG, (0.1, 0, 0.2)), marker("y", 90 * DEG)),
    ("R", marker("y", -90 * DEG, (0, 0.6, 0.05)), np.eye(4)),
    ("R", marker("x", -90 * DEG, (0.1, 0.4, 0)), np.eye(4)),
    ("R", marker("y", 90 * DEG, (0, 0, 0.3)), marker("z", 45 * DEG)),
    ("R", marker("x", 90 * DEG), marker(at=(0, 0, -0.08))),
]


def test_wrist6_ik_with_a_parameter_named_like_a_target_entry(tmp_path):
    path = write(tmp_path, "wrist6.yaml", WRIST6)
    linkage = linkc.compile_file(path)
    q0 = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    target = chain(WRIST6_STEPS, q0)
    # linkc's pose equals the independent forward kinematics
    assert np.abs(link_pose(linkage, "flange") - target).max() < 1e-12
    model_ik = solve_model_ik(linkage, "plinth", "flange", samples=200)
    assert model_ik.solution.structure["name"] == "spherical_wrist_2_parallel"
    assert model_ik.solution.verification.ok
    assert len(model_ik.solution.branches) == 8
    real = check_branches(model_ik, target, lambda q: chain(WRIST6_STEPS, q), q0)
    assert len(real) == 8
    # the expressions read the target as Tx1..TO3, the parameter z2 stays z2
    program = model_ik.solution.program
    assert {(s.name, pos) for s, pos in program.targets} >= {("TO1", (0, 3)), ("Tz2", (1, 2))}
    assert "z2" in {s.name for s in program.inputs}


def test_wrist6_ik_cli_target(tmp_path):
    path = write(tmp_path, "wrist6.yaml", WRIST6)
    q0 = [0.3, -0.5, 1.1, -0.7, 0.9, 2.0]
    target = chain(WRIST6_STEPS, q0)
    spec = ",".join(repr(float(x)) for x in target.ravel())
    out = run_cli(["ik", path, "--base", "plinth", "--end", "flange", "--samples", "50",
                   "--target", spec, "--json"])
    assert out.exit_code == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["verification"]["ok"]


# --- the same kind of arm written with Denavit-Hartenberg parameters -------------------------

KUKA_DH = """\
linkc: 1
name: KukaLikeDH
workbench: foot
placement: {rotate: {axis: z, angle: 20deg}, translate: [1, 2, 0]}
parameters: {ra1: 0.15, rd1: 0.45, ra2: 0.6, ra3: 0.12, rd4: 0.62, rd6: 0.1}
pairs:
  - {type: rotational, variables: [u1], lower: foot, upper: c1,
     dh: {a: ra1, d: rd1, alpha: -90deg, theta: u1}}
  - {type: rotational, variables: [u2], lower: c1, upper: c2,
     dh: {a: ra2, d: 0, alpha: 0, theta: u2 - 90deg}}
  - {type: rotational, variables: [u3], lower: c2, upper: c3,
     dh: {a: ra3, d: 0, alpha: -90deg, theta: u3}}
  - {type: rotational, variables: [u4], lower: c3, upper: c4,
     dh: {a: 0, d: rd4, alpha: 90deg, theta: u4}}
  - {type: rotational, variables: [u5], lower: c4, upper: c5,
     dh: {a: 0, d: 0, alpha: -90deg, theta: u5}}
  - {type: rotational, variables: [u6], lower: c5, upper: c6,
     dh: {a: 0, d: rd6, alpha: 0, theta: u6}}
drive: {u1: 0.3, u2: -0.4, u3: 0.5, u4: -0.6, u5: 0.7, u6: -0.8}
"""


def kuka_fk(q) -> np.ndarray:
    rows = [(0.15, 0.45, -90, 0), (0.6, 0, 0, -90), (0.12, 0, -90, 0), (0, 0.62, 90, 0),
            (0, 0, -90, 0), (0, 0.1, 0, 0)]
    t = np.eye(4)
    for (a, d, alpha, offset), v in zip(rows, q, strict=True):
        t = t @ dh(a, d, alpha * DEG, v + offset * DEG)
    return t


def test_dh_arm_pose_and_ik(tmp_path):
    linkage = linkc.compile_file(write(tmp_path, "kuka.yaml", KUKA_DH))
    q0 = [0.3, -0.4, 0.5, -0.6, 0.7, -0.8]
    placement = trans(1, 2, 0) @ rot("z", 20 * DEG)
    assert np.abs(link_pose(linkage, "c6") - placement @ kuka_fk(q0)).max() < 1e-12
    model_ik = solve_model_ik(linkage, "foot", "c6", samples=200)
    assert model_ik.solution.verification.ok
    real = check_branches(model_ik, kuka_fk(q0), kuka_fk, q0)
    assert len(real) == 8


# --- a SCARA-like arm with the lift first: the templates' branches are never real ----------

LIFT = """\
linkc: 1
name: LiftScara
workbench: stand
parameters: {b0: 0.2, r1: 0.35, r2: 0.25, t3: 0.05}
pairs:
  - {name: lift, type: translational, variables: [hz],
     lower: {link: stand, marker: {rotate: {axis: x, angle: 180deg}, translate: [b0, 0, 0]}},
     upper: {link: carriage, marker: {rotate: {axis: z, angle: 30deg}}}}
  - {name: hub, type: rotational, variables: [g1],
     lower: {link: carriage, marker: {rotate: {axis: y, angle: 180deg}, translate: [0, 0.1, 0]}},
     upper: arm1}
  - {name: mid, type: rotational, variables: [g2],
     lower: {link: arm1, marker: {translate: [r1, 0, 0.02]}},
     upper: {link: arm2, marker: {rotate: {axis: z, angle: -60deg}}}}
  - {name: tool, type: rotational, variables: [g3],
     lower: {link: arm2, marker: {translate: [r2, 0.04, -t3]}},
     upper: {link: tip, marker: {rotate: {axis: z, angle: 90deg}, translate: [0.01, 0, 0]}}}
drive: {hz: 0.3, g1: 0.4, g2: -0.7, g3: 1.1}
"""

LIFT_STEPS = [
    ("P", marker("x", math.pi, (0.2, 0, 0)), marker("z", 30 * DEG)),
    ("R", marker("y", math.pi, (0, 0.1, 0)), np.eye(4)),
    ("R", marker(at=(0.35, 0, 0.02)), marker("z", -60 * DEG)),
    ("R", marker(at=(0.25, 0.04, -0.05)), marker("z", 90 * DEG, (0.01, 0, 0))),
]


def test_lift_scara_auto_falls_back_to_subproblems(tmp_path):
    linkage = linkc.compile_file(write(tmp_path, "lift.yaml", LIFT))
    q0 = [0.3, 0.4, -0.7, 1.1]
    target = chain(LIFT_STEPS, q0)
    assert np.abs(link_pose(linkage, "tip") - target).max() < 1e-12
    # the manual's templates match z1 cos(g1) + z2 sin(g1) = 0, which every reachable target
    # satisfies (the tool's z stays vertical): they used to give branches that are never
    # real; the step is now judged at reachable targets and passed over
    templates = solve_model_ik(linkage, "stand", "tip", samples=100, method="templates")
    assert set(templates.solution.unsolved.values()) == {
        "every matching template degenerates at the reachable targets"}
    model_ik = solve_model_ik(linkage, "stand", "tip", samples=100)
    structure = model_ik.solution.structure
    assert structure["method"] == "subproblems" and structure["name"] == "planar_parallel"
    assert model_ik.solution.verification.ok
    real = check_branches(model_ik, target, lambda q: chain(LIFT_STEPS, q), q0)
    assert len(real) == 2  # elbow left and right


# --- five joints, axes 2-4 parallel -----------------------------------------------------------

FIVE = """\
linkc: 1
name: FiveAxis
workbench: root
parameters: {hb: 0.25, la: 0.4, lb: 0.35, lt: 0.12, off: 0}
pairs:
  - {type: rotational, variables: [j1], lower: {link: root, marker: {translate: [0, 0, hb]}},
     upper: turret}
  - {type: rotational, variables: [j2],
     lower: {link: turret, marker: {rotate: {axis: x, angle: 90deg}, translate: [0, off, 0]}},
     upper: {link: humerus, marker: {rotate: {axis: z, angle: 15deg}}}}
  - {type: rotational, variables: [j3],
     lower: {link: humerus, marker: {rotate: {axis: z, angle: 15deg}, translate: [la, 0, 0]}},
     upper: radius}
  - {type: rotational, variables: [j4], lower: {link: radius, marker: {translate: [lb, 0, 0]}},
     upper: hand}
  - {type: rotational, variables: [j5],
     lower: {link: hand, marker: {rotate: {axis: y, angle: 90deg}}},
     upper: {link: grip, marker: {translate: [0, 0, -lt]}}}
drive: {j1: 0.2, j2: 0.5, j3: -0.9, j4: 0.3, j5: 0.6}
"""


def five_steps(off: float):
    return [
        ("R", marker(at=(0, 0, 0.25)), np.eye(4)),
        ("R", marker("x", 90 * DEG, (0, off, 0)), marker("z", 15 * DEG)),
        ("R", marker("z", 15 * DEG, (0.4, 0, 0)), np.eye(4)),
        ("R", marker(at=(0.35, 0, 0)), np.eye(4)),
        ("R", marker("y", 90 * DEG), marker(at=(0, 0, -0.12))),
    ]


def test_five_axis_arm_in_closed_form(tmp_path):
    linkage = linkc.compile_file(write(tmp_path, "five.yaml", FIVE))
    q0 = [0.2, 0.5, -0.9, 0.3, 0.6]
    steps = five_steps(0.0)
    target = chain(steps, q0)
    assert np.abs(link_pose(linkage, "grip") - target).max() < 1e-12
    model_ik = solve_model_ik(linkage, "root", "grip", samples=200)
    assert model_ik.solution.structure["name"] == "three_parallel_5"
    assert model_ik.solution.verification.ok  # no offset: both waist roots fit every target
    real = check_branches(model_ik, target, lambda q: chain(steps, q), q0)
    assert len(real) == 4


def test_five_axis_arm_with_an_offset_is_selective(tmp_path):
    linkage = linkc.compile_file(write(tmp_path, "five.yaml", FIVE.replace("off: 0", "off: 0.07")))
    q0 = [-0.4, 0.8, -1.2, 0.5, -1.0]
    steps = five_steps(0.07)
    model_ik = solve_model_ik(linkage, "root", "grip", samples=200)
    ver = model_ik.solution.verification
    assert ver.selective and ver.covered == ver.samples == 200
    q, _ = model_ik.evaluate_target(chain(steps, q0))
    good = [row for row in q if not np.isnan(row).any()
            and np.abs(chain(steps, row) - chain(steps, q0)).max() < 1e-9]
    assert len(good) == 2
    assert min(np.abs(np.angle(np.exp(1j * (row - q0)))).max() for row in good) < 1e-9


def test_ur5_with_a_free_q6_is_a_five_joint_arm():
    linkage = compiled("ur5.yaml")
    model_ik = solve_model_ik(linkage, "base", "tool0", samples=100, free={"q6": 0.4})
    assert model_ik.solution.structure["name"] == "three_parallel_5"
    ver = model_ik.solution.verification
    assert ver.generating_found == ver.covered == ver.samples



# --- a 2R arm in a vertical plane: two elbow branches ----------------------------------------

TWO_R = """\
linkc: 1
name: TwoLink
workbench: wall
parameters: {p1: 0.5, p2: 0.3}
pairs:
  - {type: rotational, variables: [e1],
     lower: {link: wall, marker: {rotate: {axis: x, angle: -90deg}, translate: [0.1, 0, 0.2]}},
     upper: {link: upper, marker: {rotate: {axis: z, angle: 90deg}}}}
  - {type: rotational, variables: [e2], lower: {link: upper, marker: {translate: [0, p1, 0]}},
     upper: {link: lower, marker: {translate: [-p2, 0, 0]}}}
drive: {e1: 0.4, e2: 0.9}
"""

TWO_R_STEPS = [
    ("R", marker("x", -90 * DEG, (0.1, 0, 0.2)), marker("z", 90 * DEG)),
    ("R", marker(at=(0, 0.5, 0)), marker(at=(-0.3, 0, 0))),
]


def test_two_link_arm_elbow_branches(tmp_path):
    linkage = linkc.compile_file(write(tmp_path, "two.yaml", TWO_R))
    q0 = [0.4, 0.9]
    target = chain(TWO_R_STEPS, q0)
    assert np.abs(link_pose(linkage, "lower") - target).max() < 1e-12
    # the end point alone: both elbows reach it; the forearm points along -x of its frame
    # from the elbow and "upper" runs along y of the joint marker turned by 90deg, so the
    # mirrored elbow is e2' = pi - e2
    point = solve_model_ik(linkage, "wall", "lower", samples=100, position_only=True)
    assert point.solution.verification.ok
    q, _ = point.evaluate_target(target)
    assert q.shape == (2, 2)
    for row in q:
        assert np.abs(chain(TWO_R_STEPS, row)[:3, 3] - target[:3, 3]).max() < 1e-9
    assert sorted(np.round(q[:, 1], 12)) == sorted(np.round([0.9, math.pi - 0.9], 12))
    # the full pose: the orientation selects the branch
    full = solve_model_ik(linkage, "wall", "lower", samples=100)
    assert full.solution.verification.selective
    q, err = full.evaluate_target(target)
    assert np.nanmin(err) < 1e-12 and np.nanmax(err) > 0.1


# --- the wrist arm attached under a skew placement on a driven beam --------------------------

HOST_ARM = """\
linkc: 1
name: HostArm
workbench: deck
pairs:
  - {type: rotational, variables: [qa],
     lower: {link: deck, marker: {rotate: {axis: x, angle: 30deg}, translate: [0.2, 0, 0.1]}},
     upper: beam}
attach:
  - model: wrist6.yaml
    as: r
    base_link: beam
    placement: {rotate: {axis: [1, 1, 0], angle: 50deg}, translate: [0.5, 0.05, 0]}
drive: {qa: 0.7}
"""


def axis_angle(axis, angle: float) -> np.ndarray:
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    return m


def host_base(qa: float) -> np.ndarray:
    """``T_deck_plinth`` of the attached arm."""
    return (marker("x", 30 * DEG, (0.2, 0, 0.1)) @ rot("z", qa) @ trans(0.5, 0.05, 0)
            @ axis_angle([1, 1, 0], 50 * DEG))


def test_attached_arm_ik_through_a_free_joint(tmp_path):
    write(tmp_path, "wrist6.yaml", WRIST6)
    linkage = linkc.compile_file(write(tmp_path, "host.yaml", HOST_ARM))
    q0 = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    assert np.abs(link_pose(linkage, "r.flange")
                  - host_base(0.7) @ chain(WRIST6_STEPS, q0)).max() < 1e-12
    # the free joint qa and the placement precede every unknown: they move to the target
    # side (before, the arm's facts carried qa and were not recognised as identities)
    model_ik = solve_model_ik(linkage, "deck", "r.flange", samples=100, free={"qa": 0.7},
                              method="subproblems")
    assert model_ik.solution.structure["name"] == "spherical_wrist_2_parallel"
    assert model_ik.solution.verification.ok
    q1 = [-0.5, 0.9, -0.4, 1.3, -0.8, 2.5]
    target = host_base(0.7) @ chain(WRIST6_STEPS, q1)
    check_branches(model_ik, target, lambda q: host_base(0.7) @ chain(WRIST6_STEPS, q), q1)


# --- a four-bar driven by a function of time: rates against finite differences --------------

TIMED = """\
linkc: 1
name: TimedFourBar
workbench: frame
parameters: {g: 0.6, c: 0.2, k: 0.55, r: 0.45, w: 2.0, acc: 0.3}
pairs:
  - {name: crankpin, type: rotational, variables: [qa],
     lower: {link: frame, marker: {rotate: {axis: x, angle: 90deg}, translate: [0, 0, 0.1]}},
     upper: {link: crank, marker: {rotate: {axis: z, angle: 20deg}}}}
  - {name: rockerpin, type: rotational, variables: [qd],
     lower: {link: frame, marker: {rotate: {axis: x, angle: 90deg}, translate: [g, 0, 0.1]}},
     upper: rocker}
  - {name: elbowA, type: rotational, variables: [qb],
     lower: {link: crank, marker: {rotate: {axis: z, angle: 20deg}, translate: [c, 0, 0]}},
     upper: coupler}
  - {name: elbowB, type: rotational, variables: [qc],
     lower: {link: rocker, marker: {translate: [0, r, 0]}},
     upper: {link: coupler, marker: {translate: [k, 0, 0]}}}
drive: {qa: 0.5 + w*t + acc*t^2, qd: 2.89, qb: -1.51, qc: 2.38}
"""


def test_time_driven_four_bar_rates_match_finite_differences(tmp_path):
    from linkc.numeric.pose import solve_pose

    path = write(tmp_path, "timed.yaml", TIMED)
    linkage = linkc.compile_file(path)
    out = run_cli(["kinematics", path, "--link", "coupler", "--point", "0.1,0.05,0",
                   "--frame", "rocker", "--set", "t=0.25", "--order", "3", "--json"])
    assert out.exit_code == 0, out.stderr
    frame = json.loads(out.stdout)["frames"][0]
    t0, point = 0.25, np.array([0.1, 0.05, 0.0, 1.0])

    def at(t: float):
        pose = solve_pose(linkage, {"qa": 0.5 + 2.0 * t + 0.3 * t * t})
        links = pose.links
        return (links[linkage.link_index["coupler"]] @ point)[:3], pose.variables, \
            links[linkage.link_index["rocker"]][:3, :3]

    h = 1e-3
    samples = [at(t0 + k * h) for k in (-2, -1, 0, 1, 2)]
    p = np.array([s[0] for s in samples])
    rocker = samples[2][2]
    velocity = (p[3] - p[1]) / (2 * h)
    acceleration = (p[3] - 2 * p[2] + p[1]) / h**2
    jerk = (p[4] - 2 * p[3] + 2 * p[1] - p[0]) / (2 * h**3)
    # --frame rocker: Ground vectors written along the rocker's axes
    assert np.allclose(rocker @ frame["linear_velocity"], velocity, atol=1e-6)
    assert np.allclose(rocker @ frame["linear_acceleration"], acceleration, atol=1e-5)
    assert np.allclose(rocker @ frame["linear_jerk"], jerk, atol=1e-4)
    assert frame["rates"]["qa"] == pytest.approx(2.15, abs=1e-15)
    assert frame["variable_derivatives"]["2"]["qa"] == pytest.approx(0.6, abs=1e-15)
    for name in ("qb", "qc", "qd"):
        v = [s[1][name] for s in samples]
        assert frame["rates"][name] == pytest.approx((v[3] - v[1]) / (2 * h), abs=1e-5)
        assert frame["variable_derivatives"]["2"][name] == pytest.approx(
            (v[3] - 2 * v[2] + v[1]) / h**2, abs=1e-4)
    # the coupler turns about the pins' axis, Ground -y: omega = -(qa' + qb') y
    omega = rocker @ frame["angular_velocity"]
    assert np.allclose(omega, [0, -(frame["rates"]["qa"] + frame["rates"]["qb"]), 0],
                       atol=1e-12)


# --- exporters: the attached slider-crank's links where `linkc pose` puts them --------------

SUB_CRANK = """\
linkc: 1
name: SubCrank
units: {length: m}
workbench: body
parameters: {rc: 0.1, lc: 0.3}
pairs:
  - {type: rotational, variables: [ph], lower: body, upper: wheel}
  - {type: rotational, variables: [pc], lower: {link: wheel, marker: {translate: [rc, 0, 0]}},
     upper: rod}
  - {type: translational, variables: [sx],
     lower: {link: body, marker: {rotate: {axis: y, angle: 90deg}}},
     upper: {link: block, marker: {rotate: {axis: y, angle: 90deg}}}}
  - {type: rotational, variables: [pb], lower: {link: rod, marker: {translate: [lc, 0, 0]}},
     upper: block}
drive: {ph: 0.6, pc: -0.8, sx: 0.38, pb: 0.2}
geometry:
  rod: [{cylinder: {radius: 0.01, height: lc}, transform: {rotate: {axis: y, angle: 90deg}}}]
"""

HOST_CRANK = """\
linkc: 1
name: HostCrank
units: {length: m}
workbench: deck
parameters: {la: 0.5}
pairs:
  - {type: rotational, variables: [qa],
     lower: {link: deck, marker: {rotate: {axis: x, angle: 30deg}, translate: [0.2, 0, 0.1]}},
     upper: beam}
attach:
  - model: sub_crank.yaml
    as: m1
    base_link: beam
    placement: {rotate: {axis: [1, 1, 0], angle: 50deg}, translate: [la, 0.05, 0]}
    parameters: {rc: 0.12}
geometry:
  beam: [{box: {size: [0.5, 0.04, 0.02]}, transform: {translate: [0.25, 0, 0]}}]
drive: {qa: 0.7}
"""


def crank_block(qa: float, ph: float) -> np.ndarray:
    """``T_deck_block``: the slider at ``rc cos ph + sqrt(lc^2 - (rc sin ph)^2)``."""
    rc, lc = 0.12, 0.3
    sx = rc * math.cos(ph) + math.sqrt(lc**2 - (rc * math.sin(ph)) ** 2)
    return (marker("x", 30 * DEG, (0.2, 0, 0.1)) @ rot("z", qa) @ trans(0.5, 0.05, 0)
            @ axis_angle([1, 1, 0], 50 * DEG) @ trans(sx, 0, 0))


@pytest.fixture
def host_crank(tmp_path):
    write(tmp_path, "sub_crank.yaml", SUB_CRANK)
    path = write(tmp_path, "host.yaml", HOST_CRANK)
    out = run_cli(["pose", path, "--set", "m1.ph=1.0", "--json"])
    assert out.exit_code == 0, out.stderr
    pose = json.loads(out.stdout)
    links = {k: np.array(v) for k, v in pose["links"].items()}
    assert np.abs(links["m1.block"] - crank_block(0.7, 1.0)).max() < 1e-12
    return path, pose["variables"], links


def test_attached_crank_gltf_nodes_match_the_pose(host_crank, tmp_path):
    pygltflib = pytest.importorskip("pygltflib")
    path, _, links = host_crank
    glb = tmp_path / "host.glb"
    assert run_cli(["pose", path, "--set", "m1.ph=1.0", "--gltf", glb]).exit_code == 0
    doc = pygltflib.GLTF2().load(str(glb))

    def local(node) -> np.ndarray:
        if node.matrix:
            return np.array(node.matrix).reshape(4, 4).T
        m = np.eye(4)
        if node.rotation:
            x, y, z, w = node.rotation
            m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        if node.scale:
            m[:3, :3] = m[:3, :3] @ np.diag(node.scale)
        if node.translation:
            m[:3, 3] = node.translation
        return m

    world: dict[str, np.ndarray] = {}

    def walk(i: int, parent: np.ndarray) -> None:
        node = doc.nodes[i]
        world[node.name] = parent @ local(node)
        for c in node.children or []:
            walk(c, world[node.name])

    for i in doc.scenes[doc.scene or 0].nodes:
        walk(i, np.eye(4))
    root = world["HostCrank"]  # glTF is y-up: the root turns linkc's z-up frame
    for name in ("beam", "m1.wheel", "m1.rod", "m1.block"):
        got = np.linalg.inv(root) @ world[name]
        assert np.abs(got - links[name]).max() < 1e-6  # float32 storage


def test_attached_crank_urdf_and_mjcf_match_the_pose(host_crank, tmp_path):
    yourdfpy = pytest.importorskip("yourdfpy")
    mujoco = pytest.importorskip("mujoco")
    path, variables, links = host_crank
    urdf, mjcf = tmp_path / "host.urdf", tmp_path / "host.xml"
    for out in (urdf, mjcf):
        assert run_cli(["export", path, "--set", "m1.ph=1.0", "-o", out]).exit_code == 0
    robot = yourdfpy.URDF.load(str(urdf), build_scene_graph=True, load_meshes=False)
    robot.update_cfg({j: variables[j] for j in robot.actuated_joint_names})
    for name in ("beam", "m1.wheel", "m1.rod", "m1.block"):
        assert np.abs(robot.get_transform(name, robot.base_link) - links[name]).max() < 1e-12
    # the closing frames of the cut pair coincide
    a = robot.get_transform("closing_m1.RotationalJoint-4_1", robot.base_link)
    b = robot.get_transform("closing_m1.RotationalJoint-4_2", robot.base_link)
    assert np.abs(a[:3, 3] - b[:3, 3]).max() < 1e-12
    model = mujoco.MjModel.from_xml_path(str(mjcf))
    data = mujoco.MjData(model)
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        data.qpos[model.jnt_qposadr[j]] = variables[name]
    mujoco.mj_kinematics(model, data)
    for name in ("beam", "m1.wheel", "m1.rod", "m1.block"):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        assert np.abs(data.xmat[b].reshape(3, 3) - links[name][:3, :3]).max() < 1e-12
        assert np.abs(data.xpos[b] - links[name][:3, 3]).max() < 1e-12


def test_attached_arm_ik_seen_from_its_flange(tmp_path):
    """The chain from the flange back to the deck: the free joint qa is now the last step
    (after every unknown), and the arm is recognised seen from its far end."""
    write(tmp_path, "wrist6.yaml", WRIST6)
    linkage = linkc.compile_file(write(tmp_path, "host.yaml", HOST_ARM))
    model_ik = solve_model_ik(linkage, "r.flange", "deck", samples=60, free={"qa": 0.7},
                              method="subproblems")
    assert model_ik.solution.structure["name"] == "spherical_wrist_2_parallel"
    assert model_ik.solution.verification.ok
    q1 = [0.6, -0.3, 0.8, 2.0, 1.1, -1.4]

    def fk(q):
        return np.linalg.inv(host_base(0.7) @ chain(WRIST6_STEPS, q))

    check_branches(model_ik, fk(q1), fk, q1)


def test_spherical_wrist_alone_by_templates(tmp_path):
    """Three wrist joints (fore -> flange): T6 matched two proportional equations (its
    determinant b f - a e identically 0), its solution divided by zero and verification
    died with a traceback (``cannot evaluate ComplexInfinity``)."""
    linkage = linkc.compile_file(write(tmp_path, "wrist6.yaml", WRIST6))
    model_ik = solve_model_ik(linkage, "fore", "flange", samples=100, method="templates")
    assert model_ik.solution.verification.ok
    assert "T6" not in [s.template for s in model_ik.solution.steps]
    steps = WRIST6_STEPS[3:]
    q0 = [-2.1, 0.7, 1.9]
    real = check_branches(model_ik, chain(steps, q0), lambda q: chain(steps, q), q0)
    assert len(real) == 2  # the wrist and its flip
    # the flip keeps the angle between axes 4 and 6, which is s5 + 45deg here (the pitch
    # marker turned by 45deg on wr2): s5 -> -s5 - 90deg
    assert sorted(np.round(real[:, 1], 12)) == sorted(np.round([0.7, -0.7 - math.pi / 2], 12))


def test_timed_host_with_an_attached_common_driver(tmp_path):
    """``drive: {qa: 0.4 sin(t), ph: w t}`` with ``ph`` common to the attached crank: the
    block's velocity and acceleration against differences of the closed-form position."""
    write(tmp_path, "sub_crank.yaml", SUB_CRANK)
    host = HOST_CRANK.replace("    parameters: {rc: 0.12}\n",
                              "    parameters: {rc: 0.12}\n    common: [ph]\n")
    host = host.replace("drive: {qa: 0.7}", "drive: {qa: 0.4*sin(t), ph: 3*t}")
    path = write(tmp_path, "host.yaml", host)
    out = run_cli(["kinematics", path, "--link", "m1.block", "--set", "t=0.3", "--order", "2",
                   "--json"])
    assert out.exit_code == 0, out.stderr
    frame = json.loads(out.stdout)["frames"][0]

    def position(t: float) -> np.ndarray:
        return crank_block(0.4 * math.sin(t), 3 * t)[:3, 3]

    h, t0 = 1e-3, 0.3
    velocity = (position(t0 + h) - position(t0 - h)) / (2 * h)
    acceleration = (position(t0 + h) - 2 * position(t0) + position(t0 - h)) / h**2
    assert np.allclose(frame["linear_velocity"], velocity, atol=1e-6)
    assert np.allclose(frame["linear_acceleration"], acceleration, atol=1e-5)
    assert frame["rates"]["qa"] == pytest.approx(0.4 * math.cos(0.3), abs=1e-15)


def test_wrist6_rates_match_finite_differences(tmp_path):
    path = write(tmp_path, "wrist6.yaml", WRIST6)
    rates = [0.3, -0.7, 1.1, 0.2, -0.4, 0.9]
    args = [a for k, r in enumerate(rates) for a in ("--rate", f"s{k + 1}={r}")]
    out = run_cli(["kinematics", path, "--link", "flange", "--point", "0.01,0.02,0.03",
                   "--frame", "wr1", "--order", "2", "--set", "s1=0.1", "--json", *args])
    assert out.exit_code == 0, out.stderr
    frame = json.loads(out.stdout)["frames"][0]
    q0, qd = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]), np.array(rates)
    point = np.array([0.01, 0.02, 0.03, 1.0])

    def flange(t: float) -> np.ndarray:
        return chain(WRIST6_STEPS, q0 + qd * t)

    h = 1e-4
    p = [(flange(t) @ point)[:3] for t in (-h, 0.0, h)]
    r_wr1 = chain(WRIST6_STEPS[:4], q0[:4])[:3, :3]
    assert np.allclose(r_wr1 @ frame["linear_velocity"], (p[2] - p[0]) / (2 * h), atol=1e-7)
    assert np.allclose(r_wr1 @ frame["linear_acceleration"], (p[2] - 2 * p[1] + p[0]) / h**2,
                       atol=1e-6)
    spin = (flange(h)[:3, :3] - flange(-h)[:3, :3]) / (2 * h) @ flange(0.0)[:3, :3].T
    omega = np.array([spin[2, 1], spin[0, 2], spin[1, 0]])
    assert np.allclose(r_wr1 @ frame["angular_velocity"], omega, atol=1e-7)


FOUR_STEPS = {  # the timed four-bar's pairs: (lower link, lower marker, upper link, upper marker)
    "qa": ("frame", marker("x", 90 * DEG, (0, 0, 0.1)), "crank", marker("z", 20 * DEG)),
    "qd": ("frame", marker("x", 90 * DEG, (0.6, 0, 0.1)), "rocker", np.eye(4)),
    "qb": ("crank", marker("z", 20 * DEG, (0.2, 0, 0)), "coupler", np.eye(4)),
    "qc": ("rocker", marker(at=(0, 0.45, 0)), "coupler", marker(at=(0.55, 0, 0))),
}


def test_four_bar_closed_form_branches_close_the_loop(tmp_path):
    """Both branches of the rotated-marker four-bar (its plane is x-z, the loop closed at the
    coupler-rocker pin) close the loop by the independent forward kinematics."""
    path = write(tmp_path, "four.yaml", TIMED.replace("0.5 + w*t + acc*t^2", "0.5"))
    seen = []
    for branch in (0, 1):
        out = run_cli(["pose", path, "--set", "qa=1.0", "--branch", branch, "--json"])
        assert out.exit_code == 0, out.stderr
        v = json.loads(out.stdout)["variables"]
        frames = {"frame": np.eye(4)}
        for name in ("qa", "qd", "qb"):
            lower, m_lower, upper, m_upper = FOUR_STEPS[name]
            frames[upper] = frames[lower] @ m_lower @ rot("z", v[name]) @ np.linalg.inv(m_upper)
        lower, m_lower, upper, m_upper = FOUR_STEPS["qc"]
        closing = frames[lower] @ m_lower @ rot("z", v["qc"]) @ np.linalg.inv(m_upper)
        assert np.abs(closing - frames["coupler"]).max() < 1e-12
        seen.append(v["qd"])
    assert abs(seen[0] - seen[1]) > 0.1  # two assemblies


# --- a 6R arm written in place (CAD style: every frame in one common frame) ------------------

CAD6_JOINTS = [((0, 0, 0.3), (0, 0, 1)), ((0.1, 0, 0.5), (0, 1, 0)), ((0.1, 0, 1.1), (0, -1, 0)),
               ((0.3, 0, 1.2), (1, 0, 0)), ((0.6, 0, 1.2), (0, 1, 0)), ((0.7, 0, 1.2), (1, 0, 0))]
CAD6_LINKS = ["{translate: [0, 0, 0]}", "{origin: [0, 0, 0.3], z: [0, 0, 1]}",
              "{rotate: {axis: x, angle: 90deg}, translate: [0.1, 0, 0.5]}",
              "{rotate: {axis: y, angle: 30deg}, translate: [0.1, 0, 1.1]}",
              "{origin: [0.3, 0, 1.2], z: [1, 0, 0]}", "{translate: [0.6, 0, 1.2]}",
              "{translate: [0.75, 0, 1.2]}"]


def cad6_model() -> str:
    pairs = []
    for k, (origin, z) in enumerate(CAD6_JOINTS):
        pairs.append(
            f"  - {{type: rotational, variables: [v{k + 1}], lower: L{k}, upper: L{k + 1},\n"
            f"     in_place: {{lower_frame: {CAD6_LINKS[k]}, upper_frame: {CAD6_LINKS[k + 1]},\n"
            f"                joint: {{origin: {list(origin)}, z: {list(z)}}}}}}}")
    return ("linkc: 1\nname: Cad6\nworkbench: L0\npairs:\n" + "\n".join(pairs)
            + "\ndrive: {v1: 0.2, v2: -0.3, v3: 0.4, v4: 0.5, v5: -0.6, v6: 0.7}\n")


def cad6_fk(q) -> np.ndarray:
    """Product of exponentials of the world-frame joint screws, times L6's frame at zero
    (its rotation is the identity: the in-place frame is a pure translation)."""
    t = np.eye(4)
    for (origin, z), v in zip(CAD6_JOINTS, q, strict=True):
        o = np.asarray(origin, dtype=float)
        r = axis_angle(z, v)
        r[:3, 3] = o - r[:3, :3] @ o
        t = t @ r
    return t @ trans(0.75, 0, 1.2)


def test_in_place_arm_pose_and_ik(tmp_path):
    linkage = linkc.compile_file(write(tmp_path, "cad6.yaml", cad6_model()))
    q0 = [0.2, -0.3, 0.4, 0.5, -0.6, 0.7]
    assert np.abs(link_pose(linkage, "L6") - cad6_fk(q0)).max() < 1e-12
    model_ik = solve_model_ik(linkage, "L0", "L6", samples=100)
    assert model_ik.solution.verification.ok
    q1 = [1.2, 0.4, -0.9, -2.0, 0.8, 0.3]
    assert len(check_branches(model_ik, cad6_fk(q1), cad6_fk, q1)) == 8


def test_wrist_centre_position_only_by_subproblems(tmp_path):
    """The waist, shoulder and elbow of the wrist arm place the wrist centre (a point of
    the roll axis in ``fore``): the templates leave s2, s3 (the offsets e3, b4 and the
    rotated markers), the subproblems (axes 2 and 3 parallel) give four branches."""
    linkage = linkc.compile_file(write(tmp_path, "wrist6.yaml", WRIST6))
    centre = trans(0.1, 0.7, 0)
    model_ik = solve_model_ik(linkage, "plinth", "fore", end_marker=centre, samples=100,
                              position_only=True)
    assert model_ik.solution.structure["name"] == "point_2_parallel"
    assert model_ik.solution.verification.ok
    q0 = [0.9, -0.4, 1.3]

    def point(q) -> np.ndarray:
        return (chain(WRIST6_STEPS[:3], q) @ centre)[:3, 3]

    target = np.eye(4)
    target[:3, 3] = point(q0)
    q, _ = model_ik.evaluate_target(target)
    assert q.shape == (4, 3) and not np.isnan(q).any()
    for row in q:
        assert np.abs(point(row) - target[:3, 3]).max() < 1e-9
    assert np.abs(np.angle(np.exp(1j * (q - q0)))).max(axis=1).min() < 1e-9


def test_four_axis_pitch_arm(tmp_path):
    """Waist and three parallel pitch axes (the five-axis arm without its roll, the gripper
    fixed at an offset): the templates degenerate, the subproblems are selective."""
    text = FIVE.split("  - {type: rotational, variables: [j5]")[0] + (
        "  - {type: fixed, upper: grip, lower: {link: hand, marker: "
        "{rotate: {axis: y, angle: 90deg}, translate: [0.02, 0, 0.01]}}}\n"
        "drive: {j1: 0.2, j2: 0.5, j3: -0.9, j4: 0.3}\n")
    linkage = linkc.compile_file(write(tmp_path, "four.yaml", text))
    steps = five_steps(0.0)[:4]
    grip = marker("y", 90 * DEG, (0.02, 0, 0.01))

    def fk(q) -> np.ndarray:
        return chain(steps, q) @ grip

    q0 = [-0.7, 1.1, -1.6, 0.4]
    assert np.abs(link_pose(linkage, "grip") - fk([0.2, 0.5, -0.9, 0.3])).max() < 1e-12
    model_ik = solve_model_ik(linkage, "root", "grip", samples=200)
    assert model_ik.solution.structure["name"] == "three_parallel_4"
    ver = model_ik.solution.verification
    assert ver.selective and ver.covered == ver.samples
    q, _ = model_ik.evaluate_target(fk(q0))
    good = [row for row in q if np.abs(fk(row) - fk(q0)).max() < 1e-9]
    assert len(good) == 2  # elbow up and down
    assert min(np.abs(np.angle(np.exp(1j * (row - q0)))).max() for row in good) < 1e-9


def test_attached_crank_vrml_transforms_match_the_pose(host_crank, tmp_path):
    import re

    path, _, links = host_crank
    wrl = tmp_path / "host.wrl"
    assert run_cli(["pose", path, "--set", "m1.ph=1.0", "--vrml", wrl]).exit_code == 0
    text = wrl.read_text()
    found = 0
    pattern = (r"DEF (\S+) Transform \{\s*translation (\S+) (\S+) (\S+)\s*"
               r"rotation (\S+) (\S+) (\S+) (\S+)")
    for m in re.finditer(pattern, text):
        name = m.group(1).replace("m1_", "m1.")
        values = [float(x) for x in m.groups()[1:]]
        axis, angle = np.array(values[3:6]), values[6]
        got = axis_angle(axis, angle) if np.linalg.norm(axis) > 0 else np.eye(4)
        got[:3, 3] = values[:3]
        assert np.abs(got - links[name]).max() < 1e-5  # six significant digits
        found += 1
    assert found == 6  # deck, beam and the four links of the instance


def test_pose_of_a_time_driven_model_at_a_time(tmp_path):
    """``linkc pose --set t=EXPR`` poses a time-driven model at that time (it said "'t' is
    not a driving variable"), the same pose as ``linkc kinematics --set t=EXPR``."""
    path = write(tmp_path, "timed.yaml", TIMED)
    out = run_cli(["pose", path, "--set", "t=0.25", "--json"])
    assert out.exit_code == 0, out.stderr
    variables = json.loads(out.stdout)["variables"]
    assert variables["qa"] == pytest.approx(0.5 + 2 * 0.25 + 0.3 * 0.25**2, abs=1e-15)
    kin = run_cli(["kinematics", path, "--link", "coupler", "--set", "t=0.25", "--json"])
    for name, value in json.loads(kin.stdout)["frames"][0]["variables"].items():
        assert variables[name] == pytest.approx(value, abs=1e-12)
    clash = run_cli(["pose", path, "--set", "t=0.25", "--set", "qa=1"])
    assert clash.exit_code == 2 and "set t instead" in clash.stderr
    plain = run_cli(["pose", write(tmp_path, "two.yaml", TWO_R), "--set", "t=1"])
    assert plain.exit_code == 2 and "'t' is not a driving variable" in plain.stderr


def test_ik_target_on_the_waist_axis_is_a_located_error(tmp_path):
    """The identity target puts the wrist centre on the waist axis (s1 undetermined): the
    report of the failing condition divided by zero in Python floats (a traceback)."""
    path = write(tmp_path, "kuka.yaml", KUKA_DH)
    out = run_cli(["ik", path, "--base", "foot", "--end", "c6", "--samples", "20",
                   "--target", ",".join(str(float(x)) for x in np.eye(4).ravel())])
    assert out.exit_code == 1
    assert "kuka.yaml:" in out.stderr and "error: the target is out of reach" in out.stderr
    assert "!= 0 fails (value 0)" in out.stderr

"""Parallel mechanisms as users write them (issue 17): ``actuated:`` joints choose the loop
variables, assembly without a guess, assembly modes, and the same results as hand-picked
loop variables. Each comparison is with a model written here (a hand-picked copy, or a
mechanism that is not in ``models/``) and with geometry recomputed independently."""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS

import linkc
from linkc.errors import CompileError, SemanticError
from linkc.numeric.modes import find_modes
from linkc.numeric.pose import solve_pose

SPINS = "[psi1A, psi1B, psi2A, psi2B, psi3A, psi3B]"


def _write(tmp: Path, name: str, text: str) -> Path:
    path = tmp / name
    path.write_text(text)
    return path


@functools.cache
def _compiled_text(text: str):
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        return linkc.compile_file(_write(Path(folder), "model.yaml", text))


def _same_poses(a, b, settings: list[dict[str, float]]) -> None:
    """Both linkages give the same link placements (1e-9) at every driver setting."""
    assert a.mobility == b.mobility and set(a.driving_variables) == set(b.driving_variables)
    for values in settings:
        pa, pb = solve_pose(a, values), solve_pose(b, values)
        np.testing.assert_allclose(pa.links, pb.links, atol=1e-9)
        assert pa.residual < 1e-10 and pb.residual < 1e-10


# ----------------------------------------------------------------------------- actuated:
def _delta_texts() -> tuple[str, str]:
    text = (MODELS / "delta_robot.yaml").read_text()
    hand = text.replace("mobility: 9", "mobility: 3") + f"\nfreeze: {SPINS}\n"
    hand = re.sub(r"driving_variables: \[[^\]]*\]", "driving_variables: [q1, q2, q3]", hand)
    auto = re.sub(r"\n    loop_variables: \[[^\]]*\]", "", hand)
    auto += "actuated: [q1, q2, q3]\n"
    assert "loop_variables" not in auto and "loop_variables" in hand
    return hand, auto


def test_delta_with_actuated_arms_matches_the_hand_picked_loop_variables():
    hand, auto = (_compiled_text(t) for t in _delta_texts())
    assert auto.mobility == hand.mobility == 3
    assert auto.driving_variables == ("q1", "q2", "q3")
    assert not auto.warnings
    loop_vars = {v for lp in auto.loops for v in lp.loop_variables}
    assert loop_vars.isdisjoint({"q1", "q2", "q3", *SPINS.strip("[]").split(", ")})
    _same_poses(hand, auto, [{}, {"q1": 0.1, "q2": -0.05, "q3": 0.08},
                             {"q1": 0.5, "q2": 0.3, "q3": -0.2}])


def test_delta_actuated_without_freezing_the_spins_is_a_located_error_proposing_a_set(tmp_path):
    text = _delta_texts()[1].replace(f"\nfreeze: {SPINS}\n", "\n")
    path = _write(tmp_path, "delta.yaml", text)
    with pytest.raises(CompileError) as err:
        linkc.compile_file(path)
    message = err.value.message
    assert "under-determined" in message and "mobility is 9" in message
    assert "a set that drives it: actuated: [" in message and "freeze: [" in message
    line = text.splitlines()[err.value.location.line - 1]
    assert line.startswith("actuated:")
    # the proposal works: freeze what it names
    frozen = re.search(r"freeze: \[([^\]]*)\]", message).group(1)
    fixed = text + f"freeze: [{frozen}]\n"
    lk = linkc.compile_file(_write(tmp_path, "fixed.yaml", fixed))
    assert lk.driving_variables == ("q1", "q2", "q3")


def test_rrr3_bundled_with_actuated_base_joints_matches_hand_picked_loop_variables():
    text = (MODELS / "rrr3.yaml").read_text()
    hand = text.replace("actuated: [t1, t2, t3]\n", "")
    for k, names in ((2, "u2, w1"), (3, "u3, u1")):
        hand = re.sub(rf"(    name: C{k}\n    variables: \[w{k}\]\n    lower: [^\n]*\n"
                      r"    upper: [^\n]*\n)", rf"\1    loop_variables: [{names}]\n", hand)
    assert hand.count("loop_variables") == 2 and "\nactuated:" not in hand
    a, b = _compiled_text(text), _compiled_text(hand)
    assert a.driving_variables == b.driving_variables == ("t1", "t2", "t3")
    _same_poses(a, b, [{"t1": 2.5, "t2": 2.3, "t3": 2.4}, {"t1": 2.2, "t2": 2.4, "t3": 2.5}])


def test_stewart_with_actuated_leg_lengths_matches_hand_picked_loop_variables():
    text = (MODELS / "stewart.yaml").read_text()
    # what a user had to find by hand: each leg's universal joint and one of leg 1's angles
    # ([u2a, u2b, a1] is refused: at the symmetric home pose a1 cannot move leg 2's end
    # along leg 2)
    picks = {2: "u2a, u2b, u1a", 3: "u3a, u3b, u1b", 4: "u4a, u4b, a1", 5: "u5a, u5b, b1",
             6: "u6a, u6b, c1"}
    hand = text.replace("\nactuated: [s1, s2, s3, s4, s5, s6]\n", "\n")
    for k, names in picks.items():
        hand = re.sub(rf"(    name: S{k}\n    variables: \[a{k}, b{k}, c{k}\]\n    lower: rod{k}\n"
                      r"    upper: [^\n]*\n)", rf"\1    loop_variables: [{names}]\n", hand)
    assert hand.count("loop_variables") == 5
    a, b = _compiled_text(text), _compiled_text(hand)
    assert a.mobility == b.mobility == 6
    assert a.driving_variables == b.driving_variables == tuple(f"s{k}" for k in range(1, 7))
    _same_poses(a, b, [{"s1": 12.0, "s2": 11.8, "s3": 12.2, "s4": 11.6, "s5": 12.1, "s6": 11.9},
                       {f"s{k}": 12.5 for k in range(1, 7)}])


def test_refused_loop_variables_come_with_a_set_that_works(tmp_path):
    text = (MODELS / "stewart.yaml").read_text().replace(
        "\nactuated: [s1, s2, s3, s4, s5, s6]\n", "\n")
    text = re.sub(r"(    name: S2\n    variables: \[a2, b2, c2\]\n    lower: rod2\n"
                  r"    upper: [^\n]*\n)", r"\1    loop_variables: [u2a, u2b, a1]\n", text)
    with pytest.raises(CompileError) as err:
        linkc.compile_file(_write(tmp_path, "m.yaml", text))
    message = err.value.message
    assert "only 2 of them move it independently" in message
    works = re.search(r"loop_variables: \[([^\]]*)\] would close it", message).group(1)
    fixed = text.replace("loop_variables: [u2a, u2b, a1]", f"loop_variables: [{works}]")
    assert linkc.compile_file(_write(tmp_path, "fixed.yaml", fixed)).loops[0].loop_variables == (
        tuple(works.split(", ")))


def test_stewart_home_pose_from_the_leg_lengths_alone():
    text = (MODELS / "stewart.yaml").read_text()
    text = re.sub(r"\n  [uabc]\d[ab]?: -?[\d.]+deg", "", text)
    assert "u1a: -25" not in text
    lk = _compiled_text(text)
    platform = lk.link_transforms(lk.reference)[lk.link_index["platform"]]
    np.testing.assert_allclose(platform[:3, :3], np.eye(3), atol=1e-6)
    np.testing.assert_allclose(platform[:3, 3], [0, 0, 10], atol=1e-6)
    assert any("seeded restart" in w.message for w in lk.warnings)


# ----------------------------------------------------------------------------- 3-RRR elsewhere
RRR_OTHER = """
linkc: 1
name: Tripod
workbench: frame
parameters: {R: 12, r: 4, a: 6, b: 5.5}
pairs:
  - {type: revolute, name: J1, variables: [alpha],
     lower: {link: frame, marker: [{rotate: {axis: z, angle: 0deg}}, {translate: [R, 0, 0]}]},
     upper: crankA}
  - {type: revolute, name: J2, variables: [beta],
     lower: {link: frame, marker: [{rotate: {axis: z, angle: 120deg}}, {translate: [R, 0, 0]}]},
     upper: crankB}
  - {type: revolute, name: J3, variables: [gamma],
     lower: {link: frame, marker: [{rotate: {axis: z, angle: 240deg}}, {translate: [R, 0, 0]}]},
     upper: crankC}
  - {type: revolute, name: K1, variables: [pa],
     lower: {link: plate, marker: [{rotate: {axis: z, angle: 0deg}}, {translate: [r, 0, 0]}]},
     upper: {link: barA, marker: {translate: [b, 0, 0]}}}
  - {type: revolute, name: K2, variables: [pb],
     lower: {link: plate, marker: [{rotate: {axis: z, angle: 120deg}}, {translate: [r, 0, 0]}]},
     upper: {link: barB, marker: {translate: [b, 0, 0]}}}
  - {type: revolute, name: E1, variables: [ea],
     lower: {link: crankA, marker: {translate: [a, 0, 0]}},
     upper: barA}
  - {type: revolute, name: K3, variables: [pc],
     lower: {link: plate, marker: [{rotate: {axis: z, angle: 240deg}}, {translate: [r, 0, 0]}]},
     upper: {link: barC, marker: {translate: [b, 0, 0]}}}
  - {type: revolute, name: E2, variables: [eb],
     lower: {link: crankB, marker: {translate: [a, 0, 0]}},
     upper: barB}
  - {type: revolute, name: E3, variables: [ec],
     lower: {link: crankC, marker: {translate: [a, 0, 0]}},
     upper: barC}
actuated: [alpha, beta, gamma]
drive: {alpha: 150deg, beta: 150deg, gamma: 150deg}
"""


def _rrr_error(lk, pose) -> float:
    """Independent check of a 3-RRR pose: each elbow B_k (from the base pivot and the
    actuated angle alone) is ``b`` from its platform pivot C_k (from the platform frame)."""
    t = pose.links[lk.link_index["plate"]]
    worst = 0.0
    for k, name in enumerate(("alpha", "beta", "gamma")):
        phi = math.radians(120 * k)
        a_k = 12 * np.array([math.cos(phi), math.sin(phi)])
        th = phi + pose.variables[name]
        b_k = a_k + 6 * np.array([math.cos(th), math.sin(th)])
        c_k = t[:2, :2] @ (4 * np.array([math.cos(phi), math.sin(phi)])) + t[:2, 3]
        worst = max(worst, abs(float(np.linalg.norm(c_k - b_k)) - 5.5))
    return worst


def test_rrr_written_elsewhere_loops_closed_at_the_elbows():
    # the platform hangs on nothing in the tree: it is reached through the bars, and every
    # leg's elbow closes a loop (another pair closing the loop than the bundled model's)
    lk = _compiled_text(RRR_OTHER)
    assert lk.mobility == 3 and lk.driving_variables == ("alpha", "beta", "gamma")
    assert [lp.pair for lp in lk.loops] == ["E2", "E3"]
    for values in ({}, {"alpha": 2.7, "beta": 2.5, "gamma": 2.6}):
        pose = solve_pose(lk, values)
        assert _rrr_error(lk, pose) < 1e-9
    modes = find_modes(lk, {"alpha": 2.7, "beta": 2.5, "gamma": 2.6})
    assert modes.count >= 2
    for pose in modes.poses:
        assert _rrr_error(lk, pose) < 1e-9


def test_rrr_written_elsewhere_driven_by_its_plate_placement():
    from linkc.numeric.target import Target, solve_target
    from linkc.symbolic.ik_summary import rpy_matrix

    lk = _compiled_text(RRR_OTHER)
    want = rpy_matrix(0.4, -0.3, 0.0, 0.0, 0.0, math.radians(8))
    pose = solve_target(lk, Target("plate", "frame", want))
    np.testing.assert_allclose(pose.links[lk.link_index["plate"]], want, atol=1e-9)
    assert _rrr_error(lk, pose) < 1e-9  # the actuators found put every elbow at b


# ----------------------------------------------------------------------------- 3-RPR
RPR = """
linkc: 1
name: ThreeRPR
workbench: ground_plate
parameters: {R: 10}
pairs:
  - {type: rotational, variables: [g1],
     lower: {link: ground_plate, marker: {translate: [R, 0, 0]}},
     upper: sleeve1}
  - {type: prismatic, variables: [s1],
     lower: {link: sleeve1, marker: {rotate: {axis: y, angle: 90deg}}},
     upper: {link: ram1, marker: {rotate: {axis: y, angle: 90deg}}}}
  - {type: rotational, variables: [h1],
     lower: ram1,
     upper: {link: triangle, marker: {translate: [2.598076211353316, 1.5, 0]}}}
  - {type: rotational, variables: [g2],
     lower: {link: ground_plate, marker: {translate: [-5, 8.660254037844386, 0]}},
     upper: sleeve2}
  - {type: prismatic, variables: [s2],
     lower: {link: sleeve2, marker: {rotate: {axis: y, angle: 90deg}}},
     upper: {link: ram2, marker: {rotate: {axis: y, angle: 90deg}}}}
  - {type: rotational, variables: [g3],
     lower: {link: ground_plate, marker: {translate: [-5, -8.660254037844386, 0]}},
     upper: sleeve3}
  - {type: prismatic, variables: [s3],
     lower: {link: sleeve3, marker: {rotate: {axis: y, angle: 90deg}}},
     upper: {link: ram3, marker: {rotate: {axis: y, angle: 90deg}}}}
  - {type: rotational, variables: [h2],
     lower: ram2,
     upper: {link: triangle, marker: {translate: [-2.598076211353316, 1.5, 0]}}}
  - {type: rotational, variables: [h3],
     lower: ram3,
     upper: {link: triangle, marker: {translate: [0, -3, 0]}}}
actuated: [s1, s2, s3]
drive: {s1: 7.5, s2: 6.5, s3: 8}
"""
RPR_BASE = [(10.0, 0.0), (-5.0, 8.660254037844386), (-5.0, -8.660254037844386)]
RPR_PLATE = [(2.598076211353316, 1.5), (-2.598076211353316, 1.5), (0.0, -3.0)]


def _rpr_count(lengths: list[float]) -> int:
    """Real assemblies of a 3-RPR platform with these leg lengths, counted independently:
    for each platform angle the first two legs give two platform positions (circle
    intersections); the third leg's residual changes sign at each assembly."""
    base, plate = np.array(RPR_BASE), np.array(RPR_PLATE)
    phis = np.linspace(-math.pi, math.pi, 400001)
    c, s = np.cos(phis), np.sin(phis)
    rot = lambda p: np.stack([c * p[0] - s * p[1], s * p[0] + c * p[1]], axis=1)  # noqa: E731
    o0, o1 = base[0] - rot(plate[0]), base[1] - rot(plate[1])
    d = np.linalg.norm(o1 - o0, axis=1)
    x = (lengths[0] ** 2 - lengths[1] ** 2 + d**2) / (2 * d)
    h2 = lengths[0] ** 2 - x**2
    ok = h2 > 0
    u = (o1 - o0) / d[:, None]
    perp = np.stack([-u[:, 1], u[:, 0]], axis=1)
    count = 0
    for sign in (1, -1):
        p = o0 + x[:, None] * u + sign * np.sqrt(np.where(ok, h2, 0))[:, None] * perp
        res = np.linalg.norm(p + rot(plate[2]) - base[2], axis=1) - lengths[2]
        res = np.where(ok, res, np.nan)
        count += int(np.sum(res[:-1] * res[1:] < 0))
    return count


def test_three_rpr_modes_are_the_forward_kinematics_solutions():
    lk = _compiled_text(RPR)
    assert lk.driving_variables == ("s1", "s2", "s3")
    lengths = [7.5, 6.5, 8.0]
    modes = find_modes(lk, dict(zip(("s1", "s2", "s3"), lengths, strict=True)), starts=256)
    assert modes.count == _rpr_count(lengths) >= 2
    for pose in modes.poses:
        t = pose.links[lk.link_index["triangle"]]
        for (bx, by), (px, py), s in zip(RPR_BASE, RPR_PLATE, lengths, strict=True):
            c = t[:2, :2] @ np.array([px, py]) + t[:2, 3]
            assert abs(float(np.hypot(c[0] - bx, c[1] - by)) - s) < 1e-9


# ----------------------------------------------------------------------------- four-bar modes
FOURBAR_ELSEWHERE = """
linkc: 1
name: FourBarClosedAtC
workbench: frame
parameters: {l0: 15, l1: 5, l2: 10, l3: 15}
pairs:
  - {type: rotational, variables: [theta1], lower: frame, upper: crank}
  - {type: rotational, variables: [theta2],
     lower: {link: crank, marker: {translate: [l1, 0, 0]}},
     upper: coupler}
  - {type: rotational, variables: [theta4],
     lower: {link: frame, marker: {translate: [l0, 0, 0]}},
     upper: {link: rocker, marker: {translate: [l3, 0, 0]}}}
  - {type: rotational, variables: [theta3],
     lower: {link: coupler, marker: {translate: [l2, 0, 0]}},
     upper: rocker}
drive: {theta1: 45deg}
"""
MANUAL_MODES = [(-2.5763394, 2.2187466), (0.4072696, -2.2187466)]


@pytest.mark.parametrize("source", ["bundled", "elsewhere"])
def test_fourbar_has_exactly_the_two_modes_of_the_manual(source):
    lk = (linkc.compile_file(MODELS / "fourbar.yaml") if source == "bundled"
          else _compiled_text(FOURBAR_ELSEWHERE))
    modes = find_modes(lk, {"theta1": math.radians(45)})
    got = sorted((p.variables["theta2"], math.remainder(p.variables["theta3"], 2 * math.pi))
                 for p in modes.poses)
    assert len(got) == 2
    np.testing.assert_allclose(got, MANUAL_MODES, atol=5e-7)
    assert modes.model_mode is not None


# ----------------------------------------------------------------------------- Peaucellier
PEAUCELLIER = """
linkc: 1
name: Peaucellier
workbench: base
parameters: {a: 2.5, L: 5, s: 2}
pairs:
  - {type: rotational, variables: [th1],
     lower: {link: base, marker: {translate: [a, 0, 0]}},
     upper: crank}
  - {type: rotational, variables: [t2], lower: base, upper: armA}
  - {type: rotational, variables: [t3], lower: base, upper: armB}
  - {type: rotational, variables: [t4],
     lower: {link: crank, marker: {translate: [a, 0, 0]}},
     upper: sideA}
  - {type: rotational, variables: [t5],
     lower: {link: crank, marker: {translate: [a, 0, 0]}},
     upper: sideB}
  - {type: rotational, variables: [t6],
     lower: {link: armA, marker: {translate: [L, 0, 0]}},
     upper: sideA2}
  - {type: rotational, variables: [t7],
     lower: {link: armB, marker: {translate: [L, 0, 0]}},
     upper: sideB2}
  - {type: rotational, variables: [c1],
     lower: {link: sideA, marker: {translate: [s, 0, 0]}},
     upper: {link: armA, marker: {translate: [L, 0, 0]}}}
  - {type: rotational, variables: [c2],
     lower: {link: sideB, marker: {translate: [s, 0, 0]}},
     upper: {link: armB, marker: {translate: [L, 0, 0]}}}
  - {type: rotational, variables: [c3],
     lower: {link: sideA2, marker: {translate: [s, 0, 0]}},
     upper: {link: sideB2, marker: {translate: [s, 0, 0]}}}
drive: {th1: 30deg}
"""


def _peaucellier_guess() -> dict[str, float]:
    """The cell's joint angles at th1 = 30deg computed by hand: P on the crank circle, A and
    B the two intersections of the circles |OA| = L and |PA| = s, P' the mirror of P in AB
    (every angle is a link's direction relative to its parent's)."""
    a, big, s = 2.5, 5.0, 2.0
    th1 = math.radians(30)
    q = np.array([a, 0.0])
    p = q + a * np.array([math.cos(th1), math.sin(th1)])
    d = float(np.linalg.norm(p))
    x = (big**2 - s**2 + d**2) / (2 * d)
    h = math.sqrt(big**2 - x**2)
    u = p / d
    perp = np.array([-u[1], u[0]])
    pa, pb = x * u + h * perp, x * u - h * perp
    mid = (pa + pb) / 2
    pp = 2 * mid - p  # P' is the mirror of P in the line AB
    ang = lambda v: math.atan2(v[1], v[0])  # noqa: E731
    t2, t3 = ang(pa), ang(pb)
    t4, t5 = ang(pa - p) - th1, ang(pb - p) - th1
    t6, t7 = ang(pp - pa) - t2, ang(pp - pb) - t3
    assert abs(float(np.linalg.norm(pp)) * d - (big**2 - s**2)) < 1e-9  # the inversor
    return {"th1": th1, "t2": t2, "t3": t3, "t4": t4, "t5": t5, "t6": t6, "t7": t7}


def test_peaucellier_with_only_the_crank_assembles_and_lists_the_full_guess_mode():
    lk = _compiled_text(PEAUCELLIER)
    assert lk.mobility == 1 and lk.driving_variables == ("th1",)
    assert lk.reference.x[lk.index["th1"]] == pytest.approx(math.radians(30), abs=1e-12)
    assert lk.residual(lk.reference) < 1e-10
    guess = _peaucellier_guess()
    values = ", ".join(f"{k}: {v!r}" for k, v in guess.items())
    full = PEAUCELLIER.replace("drive: {th1: 30deg}", "drive: {" + values + "}")
    ref = _compiled_text(full)
    np.testing.assert_allclose([ref.reference.x[ref.index[k]] for k in guess],
                               list(guess.values()), atol=1e-9)
    modes = find_modes(lk, {"th1": math.radians(30)})
    # A and B on opposite sides of OP (2 ways) times P' beyond P or folded onto it (2):
    # the A = B foldings are continua (singular) and left out
    assert modes.count == 4
    want = ref.link_transforms(ref.reference)
    dist = [float(np.max(np.abs(p.links - want))) for p in modes.poses]
    assert min(dist) < 1e-9
    # P' of the full-guess mode is on the straight line x = (L^2 - s^2) / (2 a)
    pp = want[ref.link_index["sideA2"]] @ np.array([2.0, 0, 0, 1])
    assert pp[0] == pytest.approx((25 - 4) / 5, abs=1e-9)


def test_assembly_failure_names_the_loop_the_residual_and_the_starts(tmp_path):
    text = PEAUCELLIER.replace("{a: 2.5, L: 5, s: 2}", "{a: 2.5, L: 50, s: 2}")
    with pytest.raises(CompileError) as err:
        linkc.compile_file(_write(tmp_path, "bad.yaml", text))
    message = err.value.message
    assert "cannot be assembled" in message and "best residual" in message
    assert re.search(r"after \d+ starts", message)


# ----------------------------------------------------------------------------- five-bar
FIVE_BAR = """
linkc: 1
name: FiveBar
workbench: ground
ground: world
parameters: {d: 4, l1: 5, l2: 7}
pairs:
  - {type: rotational, variables: [q1], lower: ground, upper: left_arm}
  - {type: rotational, variables: [q2],
     lower: {link: ground, marker: {translate: [d, 0, 0]}},
     upper: right_arm}
  - {type: rotational, variables: [e1],
     lower: {link: left_arm, marker: {translate: [l1, 0, 0]}},
     upper: left_bar}
  - {type: rotational, variables: [e2],
     lower: {link: right_arm, marker: {translate: [l1, 0, 0]}},
     upper: right_bar}
  - {type: rotational, variables: [tip],
     lower: {link: left_bar, marker: {translate: [l2, 0, 0]}},
     upper: {link: right_bar, marker: {translate: [l2, 0, 0]}}}
actuated: [q1, q2]
drive: {q1: 120deg, q2: 60deg}
"""


def _five_bar_tip(q1: float, q2: float) -> list[np.ndarray]:
    """Both tip positions (circle intersections of the two distal bars)."""
    b1 = 5 * np.array([math.cos(q1), math.sin(q1)])
    b2 = np.array([4.0, 0]) + 5 * np.array([math.cos(q2), math.sin(q2)])
    dist = float(np.linalg.norm(b2 - b1))
    u = (b2 - b1) / dist
    h = math.sqrt(49 - (dist / 2) ** 2)
    return [b1 + dist / 2 * u + sg * h * np.array([-u[1], u[0]]) for sg in (1, -1)]


def test_five_bar_modes_are_the_two_tip_positions():
    lk = _compiled_text(FIVE_BAR)
    assert lk.driving_variables == ("q1", "q2") and len(lk.loops) == 1
    modes = find_modes(lk, {"q1": 2.0, "q2": 1.2})
    assert modes.count == 2
    tips = sorted(tuple(np.round(p.links[lk.link_index["left_bar"]] @ [7, 0, 0, 1], 9)[:2])
                  for p in modes.poses)
    want = sorted(tuple(np.round(t, 9)) for t in _five_bar_tip(2.0, 1.2))
    np.testing.assert_allclose(tips, want, atol=1e-8)


# ----------------------------------------------------------------------------- bad input
def test_actuated_name_that_is_not_a_variable_is_located_with_a_hint(tmp_path):
    text = FIVE_BAR.replace("actuated: [q1, q2]", "actuated: [q1, Q2]")
    with pytest.raises(SemanticError) as err:
        linkc.compile_file(_write(tmp_path, "m.yaml", text))
    assert "actuated variable 'Q2' is not a joint variable; did you mean 'q2'?" in err.value.message
    assert err.value.location.line == text.splitlines().index("actuated: [q1, Q2]") + 1


def test_actuated_set_that_over_determines_a_loop_names_it_and_proposes_a_set(tmp_path):
    # a four-bar has one freedom: actuating two of its joints leaves theta4 alone to close
    # a loop of two independent equations
    text = FOURBAR_ELSEWHERE + "actuated: [theta1, theta2]\n"
    with pytest.raises(CompileError) as err:
        linkc.compile_file(_write(tmp_path, "m.yaml", text))
    message = err.value.message
    assert "over-determines the loop closed by pair 'RotationalJoint-4'" in message
    assert "(theta4) can satisfy only 1 of them" in message
    proposal = re.search(r"a set that drives it: actuated: \[([^\]]*)\]", message).group(1)
    assert proposal in ("theta1", "theta2")
    fixed = text.replace("actuated: [theta1, theta2]", f"actuated: [{proposal}]")
    assert linkc.compile_file(_write(tmp_path, "fixed.yaml", fixed)).driving_variables == (
        proposal,)


def test_actuating_a_closing_pair_variable_is_a_located_error(tmp_path):
    text = FIVE_BAR.replace("actuated: [q1, q2]", "actuated: [q1, tip]")
    with pytest.raises(CompileError) as err:
        linkc.compile_file(_write(tmp_path, "m.yaml", text))
    assert "loop-closing pair" in err.value.message
    assert err.value.location.line == text.splitlines().index("actuated: [q1, tip]") + 1


def test_loop_variables_used_by_an_earlier_loop_are_skipped_with_a_note(tmp_path):
    text = RRR_OTHER.replace("actuated: [alpha, beta, gamma]\n", "")
    text = text.replace("upper: barB}", "upper: barB, loop_variables: [pb, pa]}")
    text = text.replace("upper: barC}", "upper: barC, loop_variables: [pb, pc, ea]}")
    assert text.count("loop_variables") == 2
    lk = linkc.compile_file(_write(tmp_path, "m.yaml", text))
    notes = [w for w in lk.warnings if w.severity == "note"]
    assert any("'pb'" in w.message and "earlier loop" in w.message for w in notes)
    assert lk.loops[0].loop_variables == ("pb", "pa")
    assert lk.loops[1].loop_variables == ("pc", "ea")


def test_undefined_name_suggests_the_other_case(tmp_path):
    text = FIVE_BAR.replace("{link: left_bar, marker: {translate: [l2, 0, 0]}}",
                            "{link: left_bar, marker: {translate: [L2, 0, 0]}}")
    assert "L2" in text
    with pytest.raises(SemanticError) as err:
        linkc.compile_file(_write(tmp_path, "m.yaml", text))
    assert "undefined name 'L2'" in err.value.message and "did you mean 'l2'?" in err.value.message


def test_dh_pair_without_variables_takes_theta_or_d(tmp_path):
    text = """
linkc: 1
name: DHArm
parameters: {a1: 3}
pairs:
  - {type: rotational, lower: Workbench, upper: l1, dh: {a: a1, theta: q1}}
  - {type: prismatic, lower: l1, upper: l2, dh: {d: z2, alpha: 90deg}}
drive: {q1: 30deg, z2: 2}
"""
    lk = linkc.compile_file(_write(tmp_path, "m.yaml", text))
    assert lk.driving_variables == ("q1", "z2")
    pose = solve_pose(lk, {"q1": math.radians(90), "z2": 4})
    np.testing.assert_allclose(pose.links[lk.link_index["l2"]][:3, 3], [0, 3, 4], atol=1e-12)


def test_far_from_the_guess_warns_with_the_mode_count_and_expect_pins_it(tmp_path):
    from linkc.compiler.expect import expectation_failures

    text = FOURBAR_ELSEWHERE.replace("drive: {theta1: 45deg}",
                                     "drive: {theta1: 45deg, theta2: -100deg}")
    lk = linkc.compile_file(_write(tmp_path, "m.yaml", text + "expect: {mode: 0}\n"))
    (warning,) = [w for w in lk.warnings if w.severity == "warning"]
    assert "theta2" in warning.message and "of the 2 found" in warning.message
    k = find_modes(lk, {}).model_mode
    assert expectation_failures(lk) == [] if k == 0 else expectation_failures(lk)
    other = 1 - k
    lk2 = linkc.compile_file(_write(tmp_path, "m2.yaml", text + f"expect: {{mode: {other}}}\n"))
    (failure,) = expectation_failures(lk2)
    assert f"expected assembly mode {other}" in failure.message
    value = find_modes(lk, {}).poses[k].variables["theta2"]
    good = text + f"expect: {{variables: {{theta2: {value:.6f}}}}}\n"
    assert expectation_failures(linkc.compile_file(_write(tmp_path, "m3.yaml", good))) == []
    bad = text + f"expect: {{variables: {{theta2: {value + 0.5:.6f}}}}}\n"
    (failure,) = expectation_failures(linkc.compile_file(_write(tmp_path, "m4.yaml", bad)))
    assert "expected theta2" in failure.message

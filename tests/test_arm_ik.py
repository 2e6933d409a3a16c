"""Serial arms in closed form by subproblem decomposition (issue 16): the bundled arms (real
PUMA 560, UR5, Stanford arm, SCARA, Panda with a free joint) and arms written here (KUKA- and
ABB-like with offsets, UR10 solved from its tool, an iiwa with a free q3, other names, pair
orders and DH conventions written as markers). Every branch is checked on 1,000 random
reachable targets through forward kinematics computed here from the DH tables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from arms import ArmTable, Row, arm_yaml, check_branches, end_link, forward, sample_joints
from conftest import compiled

import linkc
from linkc.symbolic.ik import solve_model_ik


def _tool(z: float = 0.0, rz: float = 0.0) -> np.ndarray:
    m = np.eye(4)
    c, s = math.cos(math.radians(rz)), math.sin(math.radians(rz))
    m[:2, :2] = [[c, -s], [s, c]]
    m[2, 3] = z
    return m


PUMA = ArmTable("Puma560RTB", (
    Row("R", 0, 0.67183, 90), Row("R", 0.4318, 0, 0), Row("R", 0.0203, 0.15005, -90),
    Row("R", 0, 0.4318, 90), Row("R", 0, 0, -90), Row("R", 0, 0, 0)),
    ("q1", "q2", "q3", "q4", "q5", "q6"), tuple(f"link{i}" for i in range(7)))
UR5 = ArmTable("UR5", (
    Row("R", 0, 0.089159, 90), Row("R", -0.425, 0, 0), Row("R", -0.39225, 0, 0),
    Row("R", 0, 0.10915, 90), Row("R", 0, 0.09465, -90), Row("R", 0, 0.0823, 0)),
    ("q1", "q2", "q3", "q4", "q5", "q6"),
    ("base", "shoulder", "upper_arm", "forearm", "wrist1", "wrist2", "tool0"))
STANFORD = ArmTable("StanfordArm", (
    Row("R", 0, 0.412, -90), Row("R", 0, 0.154, 90),
    Row("P", 0.0203, 0, 0, -90, (0.3048, 1.27)),
    Row("R", 0, 0, -90), Row("R", 0, 0, 90), Row("R", 0, 0, 0)),
    ("q1", "q2", "d3", "q4", "q5", "q6"), tuple(f"link{i}" for i in range(7)))
SCARA = ArmTable("Cobra600", (
    Row("R", 0.325, 0.387, 0), Row("R", 0.275, 0, 180), Row("P", 0, 0, 0, 0, (0.0, 0.21)),
    Row("R", 0, 0, 0)),
    ("q1", "q2", "d3", "q4"), ("base", "arm1", "arm2", "quill", "quill_tip"))
PANDA = ArmTable("Panda", (
    Row("R", 0, 0.333, 0), Row("R", 0, 0, -90), Row("R", 0, 0.316, 90),
    Row("R", 0.0825, 0, 90), Row("R", -0.0825, 0.384, -90), Row("R", 0, 0, 90),
    Row("R", 0.088, 0, 90)),
    tuple(f"q{i}" for i in range(1, 8)), tuple(f"link{i}" for i in range(8)), modified=True,
    tool=_tool(0.107) @ _tool(0.1034, -45))

# arms not in the repository
KUKA = ArmTable("KukaLike", (
    Row("R", 0.18, 0.4, -90), Row("R", 0.6, 0, 0), Row("R", 0.12, 0, 90),
    Row("R", 0, -0.62, -90), Row("R", 0, 0, 90), Row("R", 0, -0.115, 180)),
    ("J1", "J2", "J3", "J4", "J5", "J6"), ("A0", "A1", "A2", "A3", "A4", "A5", "A6"),
    tool=_tool(0.09, 30))
ABB = ArmTable("AbbLike", (
    Row("R", 0.07, 0.352, -90), Row("R", 0.36, 0, 0, -90), Row("R", 0, 0, -90),
    Row("R", 0, 0.38, 90), Row("R", 0, 0, -90), Row("R", 0, 0.065, 0)),
    tuple(f"axis_{i}" for i in range(1, 7)),
    ("base_link", "swing", "lower_arm", "elbow", "upper_arm", "wrist", "flange"))
ABB_MDH = ArmTable("AbbLikeModified", (
    Row("R", 0, 0.352, 0), Row("R", 0.07, 0, -90), Row("R", 0.36, 0, 0, -90),
    Row("R", 0, 0.38, -90), Row("R", 0, 0, 90), Row("R", 0, 0, -90)),
    tuple(f"t{i}" for i in range(1, 7)), tuple(f"L{i}" for i in range(7)), modified=True,
    tool=_tool(0.065))
UR10 = ArmTable("UR10", (
    Row("R", 0, 0.1273, 90), Row("R", -0.612, 0, 0), Row("R", -0.5723, 0, 0),
    Row("R", 0, 0.163941, 90), Row("R", 0, 0.1157, -90), Row("R", 0, 0.0922, 0)),
    ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"),
    ("base", "l1", "l2", "l3", "l4", "l5", "ee"))
IIWA = ArmTable("Iiwa14", (
    Row("R", 0, 0.36, -90), Row("R", 0, 0, 90), Row("R", 0, 0.42, 90), Row("R", 0, 0, -90),
    Row("R", 0, 0.4, -90), Row("R", 0, 0, 90), Row("R", 0, 0.126, 0)),
    tuple(f"a{i}" for i in range(1, 8)), tuple(f"s{i}" for i in range(8)))


def _model_matches_table(linkage, table: ArmTable, base: str, end: str, n: int = 20):
    """The model file's own forward kinematics equals the DH table's."""
    q = sample_joints(table, n, np.random.default_rng(5))
    for k in range(n):
        x = linkage.reference.x.copy()
        for col, name in enumerate(table.variables):
            x[linkage.index[name]] = q[k, col]
        t = linkage.link_transforms(linkage.reference.with_x(x))
        got = np.linalg.inv(t[linkage.link_index[base]]) @ t[linkage.link_index[end]]
        assert np.abs(got - forward(table, q[k:k + 1])[0]).max() < 1e-12


def _fresh(tmp_path, table: ArmTable, style: str, **kw):
    path = tmp_path / f"{table.name}.yaml"
    path.write_text(arm_yaml(table, style, **kw))
    return linkc.compile_file(path)


REPO_ARMS = [
    ("puma560_rtb.yaml", PUMA, "link0", "link6", "spherical_wrist_2_parallel", 8),
    ("ur5.yaml", UR5, "base", "tool0", "three_parallel_2_intersecting", 8),
    ("stanford_arm.yaml", STANFORD, "link0", "link6", "spherical_wrist_rrp", 8),
    ("scara.yaml", SCARA, "base", "quill_tip", "planar_parallel", 2),
]


@pytest.mark.parametrize(("model", "table", "base", "end", "structure", "branches"), REPO_ARMS,
                         ids=[r[0] for r in REPO_ARMS])
def test_bundled_arm_every_branch_reproduces_1000_targets(model, table, base, end, structure,
                                                          branches):
    linkage = compiled(model)
    _model_matches_table(linkage, table, base, end)
    result = solve_model_ik(linkage, base, end, samples=0, method="subproblems")
    sol = result.solution
    assert not sol.unsolved
    assert sol.structure["name"] == structure and not sol.structure["reversed"]
    assert len(sol.branches) == branches
    report = check_branches(sol, table, 1000, seed=3)
    assert report.branches == branches
    assert report.generating_found == 1000
    assert min(report.real) >= 100  # every branch is real on a good share of the targets


def test_real_puma_default_method_falls_back_to_subproblems_and_parameters_stay_symbols():
    linkage = compiled("puma560_rtb.yaml")
    result = solve_model_ik(linkage, "link0", "link6", samples=200, seed=4)
    sol = result.solution
    assert sol.structure["method"] == "subproblems"
    assert sol.structure["zero_parameters"] == []
    assert result.verified == [True] * 8
    names = {s.name for st in sol.steps for _, e in st.coefficients for s in e.free_symbols}
    names |= {s.name for st in sol.steps for br in st.branches for _, e in br
              for s in e.free_symbols}
    assert {"a3", "d3", "a2", "d4", "d1"} <= names  # symbols, not their numbers
    # the same closed form serves other values of the parameters (no re-derivation)
    other = dict(sol.parameters, a3=0.0, d3=0.1)
    table = ArmTable("p", tuple(Row("R", *r) for r in (
        (0, 0.67183, 90), (0.4318, 0, 0), (0.0, 0.1, -90), (0, 0.4318, 90), (0, 0, -90),
        (0, 0, 0))), PUMA.variables, PUMA.links)
    q = sample_joints(table, 300, np.random.default_rng(8))
    targets = forward(table, q)
    got = sol.evaluate(targets, other)
    for b in range(8):
        trial = got[:, b, :]
        ok = ~np.isnan(trial[:, 0])
        assert ok.sum() > 250
        assert np.abs(forward(table, trial[ok]) - targets[ok]).max() < 1e-9


def test_manual_puma_keeps_the_manual_templates():
    result = solve_model_ik(compiled("puma560.yaml"), "link0", "link6", samples=0)
    assert result.solution.structure["method"] == "templates"
    assert [s.template for s in result.solution.steps][:2] == ["T3", "T9"]


def test_auto_method_solves_stanford_and_scara_too():
    for model, table, base, end, _, branches in REPO_ARMS[2:]:
        sol = solve_model_ik(compiled(model), base, end, samples=0).solution
        assert not sol.unsolved and len(sol.branches) == branches
        assert check_branches(sol, table, 300, seed=1).generating_found == 300


def test_panda_with_free_q7_at_random_q7(tmp_path):
    linkage = compiled("panda.yaml")
    _model_matches_table(linkage, PANDA, "link0", "hand")
    result = solve_model_ik(linkage, "link0", "hand", free=["q7"], samples=0,
                            method="subproblems")
    sol = result.solution
    assert [u.name for u in sol.unknowns] == ["q1", "q2", "q3", "q4", "q5", "q6"]
    assert sol.free == ("q7",)
    assert sol.structure["name"] == "spherical_wrist_2_intersecting"
    assert sol.structure["reversed"]  # the spherical shoulder, seen from the hand
    assert len(sol.branches) == 8
    report = check_branches(sol, PANDA, 1000, seed=6, free={"q7": 6})
    assert report.generating_found == 1000 and min(report.real) >= 100


def test_panda_with_free_q3_is_refused_with_the_reason():
    result = solve_model_ik(compiled("panda.yaml"), "link0", "hand", free=["q3"], samples=0,
                            method="subproblems")
    why = next(iter(result.solution.unsolved.values()))
    assert "no subproblem decomposition" in why and "6-joint RRRRRR" in why


def test_seven_joints_without_free_suggest_free():
    result = solve_model_ik(compiled("panda.yaml"), "link0", "hand", samples=0,
                            method="subproblems")
    assert "--free" in next(iter(result.solution.unsolved.values()))


FRESH = [
    (KUKA, "upper", None, "spherical_wrist_2_parallel", False, {}),
    (ABB, "dh", [3, 0, 5, 1, 4, 2], "spherical_wrist_2_parallel", False, {}),
    (ABB_MDH, "lower", None, "spherical_wrist_2_parallel", False, {}),
    (UR10, "dh", [5, 4, 3, 2, 1, 0], "three_parallel_2_intersecting", False, {}),
    (IIWA, "dh", None, "spherical_wrist_2_intersecting", False, {"a3": 2}),
]


@pytest.mark.parametrize(("table", "style", "order", "structure", "reversed_", "free"), FRESH,
                         ids=[f"{t[0].name}-{t[1]}" for t in FRESH])
def test_arms_not_in_the_repository(tmp_path, table, style, order, structure, reversed_, free):
    linkage = _fresh(tmp_path, table, style, order=order)
    end = end_link(table)
    _model_matches_table(linkage, table, table.links[0], end)
    result = solve_model_ik(linkage, table.links[0], end, samples=0, free=list(free),
                            method="subproblems")
    sol = result.solution
    assert not sol.unsolved, sol.unsolved
    assert sol.structure["name"] == structure and sol.structure["reversed"] == reversed_
    assert len(sol.branches) == 8
    report = check_branches(sol, table, 1000, seed=2, free=free)
    assert report.generating_found == 1000 and min(report.real) >= 100


def test_ur10_solved_from_its_tool_is_seen_reversed(tmp_path):
    """``--base ee --end base``: the chain runs through inverse steps; the three parallel axes
    are found from the other end."""
    linkage = _fresh(tmp_path, UR10, "dh")
    sol = solve_model_ik(linkage, "ee", "base", samples=0, method="subproblems").solution
    assert not sol.unsolved and sol.structure["reversed"]
    assert sol.structure["name"] == "three_parallel_2_intersecting"
    q = sample_joints(UR10, 500, np.random.default_rng(9))
    targets = np.linalg.inv(forward(UR10, q))  # T_ee_base
    got = sol.evaluate(targets)
    found = np.zeros(500, dtype=bool)
    for b in range(got.shape[1]):
        ok = ~np.isnan(got[:, b, 0])
        assert ok.sum() > 100
        back = np.linalg.inv(forward(UR10, got[ok, b, :]))
        assert np.abs(back - targets[ok]).max() < 1e-9
        close = np.abs(np.angle(np.exp(1j * (got[ok, b, :] - q[ok])))).max(axis=1) < 1e-6
        found[np.flatnonzero(ok)[close]] = True
    assert found.all()


def test_a_zero_parameter_that_makes_the_wrist_spherical_is_substituted(tmp_path):
    """A wrist offset ``a_q5`` between axes 5 and 6 written as a parameter with the value 0:
    the axes meet only because it is 0, so the closed form takes it as 0 and says so; with
    another value the arm has no spherical wrist."""
    text = arm_yaml(PUMA, "dh").replace("dh: {a: 0, d: 0, alpha: -90.0deg, theta: q5",
                                        "dh: {a: e5, d: 0, alpha: -90.0deg, theta: q5")
    text = text.replace("parameters:\n", "parameters:\n  e5: 0\n")
    path = tmp_path / "puma_e5.yaml"
    path.write_text(text)
    sol = solve_model_ik(linkc.compile_file(path), "link0", "link6", samples=0,
                         method="subproblems").solution
    assert not sol.unsolved and sol.structure["zero_parameters"] == ["e5"]
    assert check_branches(sol, PUMA, 300, seed=4).generating_found == 300
    off = solve_model_ik(linkc.compile_file(path, parameters={"e5": 0.01}), "link0", "link6",
                         samples=0, method="subproblems").solution
    assert off.unsolved

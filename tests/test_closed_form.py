"""Resolved linkages: loop closures in closed form (the four-bar's RRR dyad, the crank-slider
of manual 2.4), batched evaluation, branch selection, the template fallback, the numeric
fallback and the CLI options."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import MODELS, closed_form, run_cli

import linkc
from linkc.errors import ArgumentError, SolveError
from linkc.expr import evaluate, parse_expression
from linkc.numeric.pose import solve_pose
from linkc.symbolic.closed_form import ClosedFormLinkage, wrap_angles


@pytest.fixture(scope="module")
def fourbar():
    return closed_form("fourbar.yaml")


@pytest.fixture(scope="module")
def crank_slider():
    return closed_form("crank_slider.yaml")


def _linkc(*args: str):
    """``linkc ARGS`` in-process."""
    return run_cli(list(args))


def test_fourbar_closed_form_gives_the_manual_two_branches(fourbar):
    assert fourbar.available and fourbar.reason is None
    (loop,) = fourbar.loops
    assert loop.solved and loop.units == [0]
    (unit,) = fourbar.units
    assert unit.method == "planar"
    assert [d["type"] for d in unit.structure["dyads"]] == ["RRR"]
    assert len(fourbar.branches) == 2
    values = []
    for b in range(2):
        x, _ = fourbar.solve({"theta1": math.radians(45)}, branch=b)
        values.append(tuple(round(float(v), 5) for v in x[0, 1:3]))
    assert sorted(values) == [(-2.57634, 2.21875), (0.40727, -2.21875)]
    # the model's drive: pose is on the (0.40727, -2.21875) branch
    x, _ = fourbar.solve({"theta1": math.radians(45)})
    assert fourbar.reference_branch == values.index((0.40727, -2.21875))
    assert x[0, 1] == pytest.approx(0.40727, abs=5e-6)


def test_fourbar_closed_form_matches_the_numeric_pose(fourbar):
    lk = fourbar.linkage
    for deg in (45.0, 100.0, 250.0):
        numeric = solve_pose(lk, {"theta1": math.radians(deg)})
        x, p = fourbar.solve({"theta1": math.radians(deg)})
        diff = wrap_angles(x[0] - numeric.state.x)
        assert np.abs(diff).max() < 1e-9
        pose = fourbar.pose({"theta1": math.radians(deg)})
        assert pose.residual < 1e-12
        assert pose.variables["theta4"] == pytest.approx(numeric.variables["theta4"], abs=1e-9)


def test_fourbar_whole_turn_is_evaluated_at_once(fourbar):
    theta1 = np.linspace(0.0, 2 * math.pi, 3600)
    x, p = fourbar.solve({"theta1": theta1})
    assert x.shape == (3600, 3)
    assert not np.isnan(x).any()  # a Grashof crank-rocker assembles at every crank angle
    assert fourbar.residuals(x, p).max() < 1e-10
    t = fourbar.link_transforms(x, p)
    assert t.shape == (3600, 5, 4, 4)
    # frame 900 (theta1 = 90.025 deg) agrees with the numeric solve
    numeric = solve_pose(fourbar.linkage, {"theta1": float(theta1[900])})
    assert np.abs(wrap_angles(x[900] - numeric.state.x)).max() < 1e-9


def test_crank_slider_reproduces_section_2_4(crank_slider):
    assert crank_slider.available
    x, _ = crank_slider.solve({"theta1": math.radians(30)})
    assert x[0, 2] == pytest.approx(math.asin(0.25), abs=1e-12)
    assert x[0, 1] == pytest.approx(-0.776279, abs=5e-7)


def test_crank_slider_branches_are_the_manual_formula(crank_slider):
    """theta3 = ArcTan[+-sqrt(1 - K^2), K] (= atan2(K, +-sqrt(1 - K^2))), theta2 = -p1 -
    theta1 - theta3, K = (l1 sin(p1 + theta1) - loffs) / l2, for random crank angles and
    parameters."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        params = {"p1": rng.uniform(-1, 1), "l1": rng.uniform(3, 6), "l2": rng.uniform(8, 12),
                  "loffs": rng.uniform(-1, 1), "l0": 15.0}
        theta1 = rng.uniform(-math.pi, math.pi, 50)
        k = (params["l1"] * np.sin(params["p1"] + theta1) - params["loffs"]) / params["l2"]
        manual = []
        for sign in (1, -1):
            t3 = np.arctan2(k, sign * np.sqrt(1 - k**2))
            manual.append(np.stack([-params["p1"] - theta1 - t3, t3], axis=1))
        got = [crank_slider.solve({"theta1": theta1}, branch=b, parameters=params)[0][:, 1:]
               for b in range(len(crank_slider.branches))]
        assert len(got) == 2
        for m in manual:
            assert any(np.abs(wrap_angles(g - m)).max() < 1e-9 for g in got)


def test_branch_out_of_range_and_unreachable_frames():
    cf = closed_form("crank_slider.yaml")
    with pytest.raises(ArgumentError, match="out of range"):
        cf.solve({"theta1": 0.1}, branch=2)
    # l1 > l2 + |loffs|: the rod cannot reach the guide at theta1 = 90deg
    x, _ = cf.solve({"theta1": np.array([0.0, math.pi / 2])},
                    parameters={"l1": 12.0, "l2": 10.0})
    assert not np.isnan(x[0]).any() and np.isnan(x[1, 1:]).all()
    with pytest.raises(SolveError, match="cannot close") as err:
        cf.pose({"theta1": math.pi / 2}, parameters={"l1": 12.0, "l2": 10.0})
    assert err.value.location.file.endswith("crank_slider.yaml")
    assert err.value.location.line > 0


def test_without_a_closed_form_it_says_why(tmp_path):
    from resolved_checks import shuffled_stephenson

    cf = ClosedFormLinkage(linkc.compile_file(shuffled_stephenson(tmp_path, {})))
    assert not cf.available
    assert "left numeric" in cf.reason and "Assur group of a higher class" in cf.reason
    assert cf.branches == [] and cf.document()["fallback"] == "numeric"
    with pytest.raises(SolveError, match="no closed form"):
        cf.solve({"q_o3": 0.2})


def test_the_cardan_shaft_is_solved_by_the_template_fallback():
    """Not planar, not spherical: the templates solve it, with the equations of the second
    cross's centre, which lies on the closing (driven shaft's) axis."""
    cf = closed_form("cardan_shaft.yaml")
    assert cf.available
    (unit,) = cf.units
    assert unit.method == "template" and unit.valid == [0, 1, 2, 3]
    assert [s.template for s in unit.solution.steps] == ["T1", "T5", "T1", "T5"]
    for b in range(4):
        x, p = cf.solve({"q1": np.linspace(-3, 3, 50)}, branch=b)
        assert cf.residuals(x, p).max() < 1e-10


def test_compile_closed_form_json_records_explicit_branches(fourbar):
    proc = _linkc("compile", str(MODELS / "fourbar.yaml"), "--closed-form")
    assert proc.exit_code == 0, proc.stderr
    doc = json.loads(proc.stdout)
    top = doc["closed_form"]
    assert top["available"] and top["fallback"] is None
    assert top["reference_branch"] == fourbar.reference_branch
    loop = doc["loops"][0]["closed_form"]
    (part,) = loop["parts"]
    assert loop["solved"] and part["structure"]["dyads"][0]["type"] == "RRR"
    assert [b["reference"] for b in part["branches"]].count(True) == 1
    ref = next(b for b in part["branches"] if b["reference"])
    assert ref["valid"] and ref["verification"]["failures"] == 0
    # the expressions are linkc syntax: parse them back and evaluate at theta1 = 45deg
    values = {**doc["parameters"], "theta1": math.radians(45)}
    for item in ref["intermediates"]:
        values[item["name"]] = evaluate(parse_expression(item["value"]), values)
    for name, text in ref["unknowns"].items():
        values[name] = evaluate(parse_expression(text), values)
    assert values["theta2"] == pytest.approx(0.40727, abs=5e-6)
    assert float(wrap_angles(np.array(values["theta3"]))) == pytest.approx(-2.21875, abs=5e-6)


def test_pose_branch_uses_the_closed_form_and_falls_back_only_when_allowed(tmp_path, crank_slider):
    proc = _linkc("pose", str(MODELS / "crank_slider.yaml"), "--set", "theta1=30deg",
                  "--branch", "1", "--json")
    assert proc.exit_code == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["closed_form"] == {"branch": 1, "used": True}
    # branch 1 on the command line is branch 1 of the library's closed form
    x, _ = crank_slider.solve({"theta1": math.radians(30)}, branch=1)
    assert doc["variables"]["theta3"] == pytest.approx(float(x[0, 2]), abs=1e-12)
    other, _ = crank_slider.solve({"theta1": math.radians(30)}, branch=0)
    pair = sorted([round(doc["variables"]["theta3"], 6), round(float(other[0, 2]), 6)])
    assert round(math.asin(0.25), 6) in pair
    from resolved_checks import shuffled_stephenson

    triad = str(shuffled_stephenson(tmp_path, {}))
    refused = _linkc("pose", triad, "--branch", "0", "--json")
    assert refused.exit_code == 1 and "loops left numeric" in refused.stderr
    assert refused.stdout == ""
    fallback = _linkc("pose", triad, "--branch", "0", "--json", "--allow-numeric")
    assert fallback.exit_code == 0, fallback.stderr
    assert "no closed form" in fallback.stderr and "solving numerically" in fallback.stderr
    assert json.loads(fallback.stdout)["closed_form"] == {"branch": 0, "used": False}
    bad = _linkc("pose", str(MODELS / "fourbar.yaml"), "--branch", "7")
    assert bad.exit_code == 2 and "out of range" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_animate_branch_evaluates_every_frame_in_closed_form(tmp_path):
    out = tmp_path / "frames.json"
    proc = _linkc("animate", str(MODELS / "fourbar.yaml"), "--motion", "crank", "--branch",
                  "1", "--json", str(out))
    assert proc.exit_code == 0, proc.stderr
    frames = json.loads(out.read_text())["frames"]
    assert len(frames) == 73
    assert max(f["residual"] for f in frames) < 1e-10
    assert frames[0]["variables"]["theta1"] == 0.0

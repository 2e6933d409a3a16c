"""Loop rates and link derivatives (linkc.numeric.rates, linkc.symbolic.derivatives)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import sympy
from conftest import MODELS, compiled

from linkc.api import compile_file
from linkc.errors import ArgumentError, CompileError, SemanticError, SolveError
from linkc.numeric import rates as R
from linkc.numeric.pose import solve_pose
from linkc.symbolic.derivatives import closed_form_rates

L1, L2 = 5.0, 10.0  # crank and rod of models/crank_slider.yaml (p1 = loffs = 0)


def _crank_slider_closed_form(theta1: float) -> dict[str, list[float]]:
    """Section 2.4's explicit solution theta3 = asin(l1 sin(theta1) / l2), theta2 = -theta1 -
    theta3, slider x = l1 cos(theta1) + l2 cos(theta3), differentiated in t with theta1 = t
    (unit crank rate): [value, 1st, 2nd, 3rd derivative] at theta1."""
    t = sympy.Symbol("t")
    th3 = sympy.asin(L1 * sympy.sin(t) / L2)
    exprs = {"theta3": th3, "theta2": -t - th3, "x": L1 * sympy.cos(t) + L2 * sympy.cos(th3)}
    return {k: [float(sympy.diff(e, t, n).subs(t, theta1)) for n in range(4)]
            for k, e in exprs.items()}


def test_crank_slider_rates_match_the_closed_form_solution() -> None:
    lk = compiled("crank_slider.yaml")
    theta1 = math.radians(30)
    pose = solve_pose(lk, {"theta1": theta1})
    exact = _crank_slider_closed_form(theta1)
    for method in (None, closed_form_rates):
        kin = R.analyse(lk, [pose.state], 3, method=method)
        for name in ("theta2", "theta3"):
            assert kin.variables[name][1:, 0] == pytest.approx(exact[name][1:], abs=1e-9)
        # the slider (link origin at the wrist pin) moves along Ground x
        d = kin.link("Slider")
        assert d.linear[:, 0, 0] == pytest.approx(exact["x"][1:], abs=1e-9)
        assert np.max(np.abs(d.linear[:, 0, 1:])) < 1e-12
        assert np.max(np.abs(d.angular[:, 0])) < 1e-12
        # the closing translational pair's own rate s' is the slider's velocity
        assert kin.variables["s"][1:, 0] == pytest.approx(exact["x"][1:], abs=1e-9)
    kin = R.analyse(lk, [pose.state], 1)
    assert kin.variables["theta3"][1, 0] == pytest.approx(1 / math.sqrt(5), abs=1e-12)
    assert kin.variables["theta3"][1, 0] == pytest.approx(0.4472136, abs=1e-7)
    assert kin.variables["theta2"][1, 0] == pytest.approx(-1.4472136, abs=1e-7)


def test_crank_slider_rates_match_finite_differences() -> None:
    """A check only: central differences of solved poses agree with the exact rates."""
    lk = compiled("crank_slider.yaml")
    theta1, h = math.radians(30), 1e-4
    poses = [solve_pose(lk, {"theta1": theta1 + k * h}) for k in (-1, 0, 1)]
    kin = R.analyse(lk, [poses[1].state], 2)
    x = [p.links[lk.link_index["Slider"], 0, 3] for p in poses]
    th3 = [p.variables["theta3"] for p in poses]
    assert (th3[2] - th3[0]) / (2 * h) == pytest.approx(kin.variables["theta3"][1, 0], abs=1e-7)
    assert (x[2] - x[0]) / (2 * h) == pytest.approx(kin.link("Slider").linear[0, 0, 0], abs=1e-7)
    assert (x[2] - 2 * x[1] + x[0]) / h**2 == pytest.approx(
        kin.link("Slider").linear[1, 0, 0], abs=1e-5)


def test_numeric_and_symbolic_agree_on_the_cardan_shaft() -> None:
    lk = compiled("cardan_shaft.yaml")
    lk = compile_file(MODELS / "cardan_shaft.yaml", {"phi2": math.radians(30),
                                                     "psi1": math.radians(-31)})
    states = R.solve_frames(lk, [{"q1": a} for a in (0.3, 1.2, 2.5)])
    num = R.analyse(lk, states, 1)
    sym = R.analyse(lk, states, 1, method=closed_form_rates)
    assert np.max(np.abs(num.xd - sym.xd)) < 1e-10
    assert np.max(np.abs(num.xd[1, :, 1:])) > 0.1  # the loop variables do move


def test_angular_velocity_equals_the_sum_of_joint_twists() -> None:
    """Jets against the kernel's Ground-frame twists: w_link = sum_k w_k q'_k on its path."""
    lk = compiled("cardan_shaft.yaml")
    state = R.solve_frames(lk, [{"q1": 0.7}])[0]
    kin = R.analyse(lk, [state], 1)
    _, xi = lk.kernel.forward(state.x[None, : lk.n_tree], state.p, twists=True)
    li = lk.link_index["link3"]
    twist = sum(xi[0, k] * kin.xd[1, 0, k] for k in range(lk.n_tree) if lk.kernel.affects[k, li])
    t = lk.link_transforms(state)[li]
    d = kin.link("link3", point=(0.0, -20.0, 5.0))
    assert d.angular[0, 0] == pytest.approx(twist[3:], abs=1e-12)
    r = t[:3, :3] @ np.array([0.0, -20.0, 5.0]) + t[:3, 3]
    assert d.linear[0, 0] == pytest.approx(twist[:3] + np.cross(twist[3:], r), abs=1e-10)
    # in link3's own axes the angular velocity lies along its shaft (y axis)
    local = kin.link("link3", frame="link3").angular[0, 0]
    assert local == pytest.approx(t[:3, :3].T @ twist[3:], abs=1e-12)


def test_implicit_parameters_have_rates_too() -> None:
    lk = compiled("piston.yaml")
    state = lk.reference
    num = R.analyse(lk, [state], 2)
    sym = R.analyse(lk, [state], 2, method=closed_form_rates)
    assert np.max(np.abs(num.xd - sym.xd)) < 1e-9
    assert np.max(np.abs(num.xd[1])) > 0.1


def test_dead_point_is_reported() -> None:
    lk = compiled("crank_slider.yaml")
    # a singular loop Jacobian (theta3 = 90 deg cannot occur here: build one by hand)
    x = lk.reference.x.copy()
    x[lk.index["theta3"]] = math.pi / 2
    x[lk.index["theta2"]] = -x[lk.index["theta1"]] - math.pi / 2
    xd = np.zeros((2, 1, x.size))
    xd[0, 0], xd[1, 0, lk.index["theta1"]] = x, 1.0
    with pytest.raises(SolveError, match="singular"):
        R.coordinate_derivatives(lk, xd, lk.reference.p)


def _variant(tmp_path: Path, text_from: str, text_to: str, name: str = "m.yaml") -> Path:
    text = (MODELS / "crank_slider.yaml").read_text()
    assert text_from in text
    path = tmp_path / name
    path.write_text(text.replace(text_from, text_to))
    return path


def test_rates_section_and_overrides(tmp_path: Path) -> None:
    path = _variant(tmp_path, "drive: {theta1: 30deg}",
                    "drive: {theta1: 30deg}\nrates: {theta1: l1/2}")
    lk = compile_file(path)
    assert R.driver_law(lk).rates == {"theta1": 2.5}
    assert R.driver_law(lk, {"theta1": -1.0}).rates == {"theta1": -1.0}
    kin = R.analyse(lk, [lk.reference], 1)
    assert kin.variables["theta3"][1, 0] == pytest.approx(2.5 / math.sqrt(5), abs=1e-12)
    with pytest.raises(ArgumentError, match="not a driving variable"):
        R.driver_law(lk, {"theta2": 1.0})


def test_time_driven_drive_and_its_errors(tmp_path: Path) -> None:
    path = _variant(tmp_path, "drive: {theta1: 30deg}", "drive: {theta1: 30deg + 3*t^2}")
    lk = compile_file(path)
    assert lk.resolved.time_drive and lk.reference.x[0] == pytest.approx(math.radians(30))
    law = R.driver_law(lk)
    assert law.timed and law.rates == {}
    ts = np.array([0.0, 0.5])
    states = R.solve_time_frames(lk, law, ts)
    kin = R.analyse(lk, states, 2, law=law, time=ts)
    assert kin.variables["theta1"][:, 1] == pytest.approx(
        [math.radians(30) + 0.75, 3.0, 6.0], abs=1e-12)
    bad = _variant(tmp_path, "drive: {theta1: 30deg}",
                   "drive: {theta1: 30deg*t}\nrates: {theta1: 2}", "bad.yaml")
    with pytest.raises(SemanticError) as info:
        compile_file(bad)
    d = info.value.diagnostics[0]
    assert "function of the time t" in d.message
    assert (d.location.line, d.location.column) == (42, 9)
    loop = _variant(tmp_path, "drive: {theta1: 30deg}", "drive: {theta1: 30deg, theta2: t}",
                    "loop.yaml")
    # the loop variables are the user's (loop_variables:), so theta2 cannot drive: an error
    # of the compile (linkc check reports it), no longer only of the kinematics
    with pytest.raises(CompileError, match="a loop variable") as info2:
        compile_file(loop)
    assert (info2.value.location.line, info2.value.location.column) == (41, 24)
    assert "actuated: [theta2]" in str(info2.value)

"""Automated pattern solving: the Quick Tour four-bar (T7), unsolved reports, exclusions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from linkc.symbolic.ik import solve_inverse_kinematics, starting_equations
from linkc.symbolic.pattern_solve import pattern_solve

R = lambda n: sp.Symbol(n, real=True)  # noqa: E731
th1, th2, th3, l0, l1, l2, l3 = (R(n) for n in "theta1 theta2 theta3 l0 l1 l2 l3".split())


def rz_tx(angle, length):
    """Rz(angle) Tx(length): one link of the planar RRR chain."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s, 0, length * c], [s, c, 0, length * s], [0, 0, 1, 0], [0, 0, 0, 1]])


def tx(length):
    return sp.Matrix([[1, 0, 0, length], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


FOURBAR = dict(l0=15.0, l1=5.0, l2=10.0, l3=15.0)


@pytest.fixture(scope="module")
def fourbar():
    # cut at D: TCP (l3, 0, 0) on link3 must meet BP (l0, 0, 0) on link0; theta1 is known
    chain = [rz_tx(th1, l1), rz_tx(th2, l2), rz_tx(th3, l3)]
    return solve_inverse_kinematics(chain, [th2, th3], parameters=FOURBAR, target=tx(l0),
                                    position_only=True)


def test_fourbar_closure_gives_the_manual_two_t7_branches(fourbar):
    assert not fourbar.unsolved
    assert [s.template for s in fourbar.steps] == ["T7"]
    assert len(fourbar.branches) == 2
    q = fourbar.evaluate(None, {"theta1": math.radians(45)})
    assert q.shape == (1, 2, 2)
    wrapped = np.angle(np.exp(1j * q[0]))  # into (-pi, pi]
    pairs = sorted((round(a, 5), round(b, 5)) for a, b in wrapped)
    assert (0.40727, -2.21875) in pairs
    assert (-2.57634, 2.21875) in pairs


def test_fourbar_branches_close_the_loop_for_every_crank_angle(fourbar):
    report = fourbar.verify(n_samples=500, seed=3)
    assert report.real == [500, 500]  # Grashof crank-rocker: always assembles
    assert max(report.max_error) < 1e-12
    assert report.failures == [0, 0]


def test_fourbar_conditions_name_the_reach_and_degenerate_links(fourbar):
    (br, _) = fourbar.branches
    kinds = sorted(c.kind for c in br.conditions)
    assert kinds == ["nonzero", "nonzero", "real"]
    real = next(c for c in br.conditions if c.kind == "real")
    # 1 - K^2 >= 0 with K = cos(theta3): at theta1 = 45deg it is sin(theta3)^2
    value = float(real.expr.subs({th1: math.pi / 4, **{R(k): v for k, v in FOURBAR.items()}}))
    assert value == pytest.approx(math.sin(2.2187466116841863) ** 2, abs=1e-12)
    nonzero = {c.expr for c in br.conditions if c.kind == "nonzero"}
    assert {e**2 for e in nonzero} == {l2**2, l3**2}  # up to the sign of the equations


def test_starting_equations_drop_identities_and_follow_paul_levels():
    chain = [rz_tx(th1, l1), rz_tx(th2, l2), rz_tx(th3, l3)]
    sets = starting_equations(chain, tx(l0), position_only=True)
    assert [s.level for s in sets] == [0, 1, 2]
    assert [len(s.equations) for s in sets] == [2, 2, 2]  # the z rows are identically true
    # level 1 (x row): l2 cos th2 + l3 cos(th2 + th3) + l1 - l0 cos th1 = 0, up to sign
    expected = l2 * sp.cos(th2) + l3 * sp.cos(th2 + th3) + l1 - l0 * sp.cos(th1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        point = {s: float(v) for s, v in zip((th1, th2, th3, l0, l1, l2, l3),
                                             rng.uniform(-2, 2, 7), strict=True)}
        got, want = float(sets[1].equations[0].subs(point)), float(expected.subs(point))
        assert abs(abs(got) - abs(want)) < 1e-12 and abs(want) > 1e-6


def test_no_template_reports_unsolved_with_reason():
    x = R("x")
    sol = pattern_solve([sp.sin(x) + x], [x], angles=[])
    assert not sol.steps
    assert x in sol.unsolved and "no template" in sol.unsolved[x]
    t = R("t")
    partial = pattern_solve([sp.sin(t) - 0.5 + 0 * x, sp.exp(x) - t], [t, x])
    assert [s.template for s in partial.steps] == ["T1"]
    assert list(partial.unsolved) == [x]


def test_step_budget_reports_remaining_unknowns_and_time_is_ignored():
    eq = [sp.sin(th1) + sp.cos(th1) - 1]
    sol = pattern_solve(eq, [th1], budget=0)
    assert sol.unsolved == {th1: "step budget of 0 template bindings spent"}
    # no wall-clock budget: a zero timeout is ignored, the result is the unbudgeted one
    full = pattern_solve(eq, [th1], timeout=0.0)
    assert not full.unsolved and [s.template for s in full.steps] == ["T3"]
    assert full.work > 0
    # the budget counts binding attempts: exactly the work used is enough; a budget of one
    # attempt is spent at once
    assert not pattern_solve(eq, [th1], budget=full.work).unsolved
    tiny = pattern_solve(eq, [th1], budget=1)
    assert tiny.work == 1 and tiny.unsolved == {th1: "step budget of 1 template bindings spent"}


def test_excluded_symbols_are_used_only_when_nothing_else_matches():
    y = R("y")
    eqs = [sp.cos(th1) - y, sp.sin(th1) * l1 - 1, sp.cos(th1) * l1 - 2]
    plain = pattern_solve(eqs, [th1])
    assert plain.steps[0].template == "T5"  # one branch beats the two of T2
    avoided = pattern_solve(eqs, [th1], excluded=["l1"])
    assert avoided.steps[0].template == "T2"
    assert {s.name for _, e in avoided.steps[0].coefficients for s in e.free_symbols} == {"y"}
    only = pattern_solve(eqs[1:], [th1], excluded=["l1"])
    assert only.steps[0].template == "T5"  # still solved: exclusion is a preference


def test_branches_combine_as_append_template_solution():
    t, u = R("t"), R("u")
    sol = pattern_solve([sp.sin(t) - sp.Rational(1, 2), sp.cos(u) * 2 - sp.sin(t)], [t, u])
    assert [s.template for s in sol.steps] == ["T1", "T2"]
    assert [b.choices for b in sol.branches] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    for br in sol.branches:
        env = {}
        for k, e in br.values.items():
            env[k] = float(e.subs(env))
        assert math.sin(env[t]) == pytest.approx(0.5)
        assert 2 * math.cos(env[u]) == pytest.approx(0.5)
    assert np.isfinite([float(c.expr.subs({})) for c in sol.branches[0].conditions
                        if c.kind == "real" and not c.expr.free_symbols]).all()

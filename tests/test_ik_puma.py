"""PUMA 560 of manual section 6.1: all 8 branches in closed form, verified on 1,000 targets."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from linkc.symbolic.ik import solve_inverse_kinematics, starting_equations

R = lambda n: sp.Symbol(n, real=True)  # noqa: E731
Q = [R(f"q{i}") for i in range(1, 7)]
D1, D2, A2, D3, D4 = (R(n) for n in "d1 d2 a2 d3 d4".split())
PARAMS = {"d1": 500.0, "d2": 200.0, "a2": 400.0, "d3": 25.0, "d4": 325.0}
# (a, d, alpha, theta) per the manual's table
DH_TABLE = [(0, D1, -sp.pi / 2, Q[0]), (A2, D2, 0, Q[1]), (0, -D3, sp.pi / 2, Q[2]),
            (0, D4, -sp.pi / 2, Q[3]), (0, 0, sp.pi / 2, Q[4]), (0, 0, 0, Q[5])]


def dh(a, d, alpha, theta) -> sp.Matrix:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                      [0, sa, ca, d], [0, 0, 0, 1]])


def puma_chain() -> list[sp.Matrix]:
    return [dh(*row) for row in DH_TABLE]


@functools.cache
def puma_solution():
    """The PUMA's closed-form IK, derived once per session (test_codegen shares it; the
    derivation's time is measured in bench/bench_ik.py)."""
    return solve_inverse_kinematics(puma_chain(), Q, parameters=PARAMS)


@pytest.fixture(scope="module")
def puma():
    return puma_solution()


def test_dh_table_reproduces_the_manual_link_origins_at_zero():
    chain = [m.subs({**{R(k): v for k, v in PARAMS.items()}, **{q: 0 for q in Q}})
             for m in puma_chain()]
    total = sp.eye(4)
    origins = []
    for m in chain:
        total = total * m
        origins.append(tuple(float(x) for x in total[:3, 3]))
    # origins of link2, link3, link4 (frames after pairs 2, 3, 4) relative to link0
    assert origins[1] == (400.0, 200.0, 500.0)
    assert origins[2] == (400.0, 175.0, 500.0)
    assert origins[3] == (400.0, 175.0, 825.0)


def test_starting_equations_have_twelve_per_level_minus_identities():
    sets = starting_equations(puma_chain())
    assert [s.level for s in sets] == [0, 1, 2, 3, 4, 5]
    assert all(len(s.equations) <= 12 for s in sets)
    # the manual's first equation: d2 - d3 - O2 cos q1 + O1 sin q1 = 0 (level 1, row y, origin)
    o1, o2 = R("O1"), R("O2")
    target = D2 - D3 - o2 * sp.cos(Q[0]) + o1 * sp.sin(Q[0])
    assert any(sp.expand(e - target) == 0 or sp.expand(e + target) == 0
               for e in sets[1].equations)


def test_puma_finds_all_eight_branches_with_the_manual_templates(puma):
    assert not puma.unsolved
    assert len(puma.branches) == 8
    steps = [(s.template, tuple(u.name for u in s.unknowns)) for s in puma.steps]
    assert steps[0] == ("T3", ("q1",))
    assert steps[1] == ("T9", ("q2", "q3"))
    assert {u for _, us in steps[2:] for u in us} == {"q4", "q5", "q6"}
    assert sorted(len(s.branches) for s in puma.steps) == [1, 1, 2, 2, 2]


def test_puma_reports_the_spherical_wrist_degeneracy(puma):
    # some step divides by a coefficient that vanishes with sin(q5)
    q5 = Q[4]
    conds = [c for s in puma.steps for c in s.expanded_conditions() if c.kind == "nonzero"]
    hits = [c for c in conds if sp.sin(q5) in c.expr.atoms(sp.sin)]
    assert hits
    values = {**{R(k): v for k, v in PARAMS.items()}, q5: 0.0}
    assert any(float(sp.simplify(c.expr.subs(values).subs({Q[3]: 0.3}))) == 0.0 for c in hits)


def test_puma_every_branch_reproduces_1000_random_targets(puma):
    report = puma.verify(n_samples=1000, seed=11)
    assert report.samples == 1000
    assert report.failures == [0] * 8
    assert max(report.max_error) < 1e-9
    assert report.generating_found == 1000
    assert report.ok


def test_puma_unreachable_target_gives_nan_in_every_branch(puma):
    far = np.eye(4)
    far[:3, 3] = [5000.0, 0.0, 0.0]
    q = puma.evaluate(far)
    assert q.shape == (1, 8, 6)
    assert np.isnan(q).all()

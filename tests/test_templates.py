"""Base templates T1-T9, T12 and user templates from YAML."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from linkc.errors import ExpressionError, SchemaError
from linkc.source import load_source
from linkc.symbolic.pattern_solve import pattern_solve
from linkc.symbolic.templates import (
    BASE_TEMPLATE_NAMES,
    base_template,
    base_templates,
    load_templates,
    parse_template_expression,
)

R = lambda n: sp.Symbol(n, real=True)  # noqa: E731
q, p, r = R("q"), R("p"), R("r")


def _values(solution, subs):
    """Numeric joint values of every branch (sequential substitution)."""
    out = []
    for br in solution.branches:
        env = dict(subs)
        for u, e in br.values.items():
            env[u] = float(sp.N(e.subs(env)))
        out.append(env)
    return out


def test_base_template_names_follow_the_manual_table():
    assert tuple(t.name for t in base_templates()) == BASE_TEMPLATE_NAMES
    assert BASE_TEMPLATE_NAMES == ("T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9", "T12")
    assert len(base_template("T3").solutions) == 2
    with pytest.raises(SchemaError):
        base_template("T10")


def test_t3_check_from_algorithms_a1_b0_c0_gives_0_or_pi():
    tpl = base_template("T3")
    a, b, c = (R(n) for n in "abc")
    vals = sorted(float(expr.subs({a: 1, b: 0, c: 0})) % (2 * math.pi)
                  for ((_, expr),) in tpl.solutions)
    assert vals == pytest.approx([0.0, math.pi], abs=1e-15)


@pytest.mark.parametrize("coef", [(2.0, -1.5, 0.7), (-1.0, 3.0, -2.5), (0.3, 0.4, 0.0)])
def test_t3_both_branches_satisfy_the_equation(coef):
    a, b, c = coef
    eq = a * sp.sin(q) + b * sp.cos(q) + c
    sol = pattern_solve([eq], [q])
    assert sol.steps[0].template == "T3"
    vals = [v[q] for v in _values(sol, {})]
    assert len(vals) == 2
    for t in vals:
        assert abs(a * math.sin(t) + b * math.cos(t) + c) < 1e-12
    assert abs(vals[0] - vals[1]) % (2 * math.pi) > 1e-6  # two distinct branches
    real = [c_ for c_ in sol.steps[0].conditions if c_.kind == "real"]
    assert real and float(sol.steps[0].expand(real[0].expr)) == pytest.approx(a * a + b * b - c * c)


def test_t1_t2_pick_sine_and_cosine_and_report_conditions():
    s1 = pattern_solve([3 + 6 * sp.sin(q)], [q])
    assert s1.steps[0].template == "T1"
    assert sorted(round(math.sin(v[q]), 12) for v in _values(s1, {})) == [-0.5, -0.5]
    s2 = pattern_solve([p + 2 * sp.cos(q)], [q])
    assert s2.steps[0].template == "T2"
    for v in _values(s2, {p: 1.0}):
        assert math.cos(v[q]) == pytest.approx(-0.5, abs=1e-12)
    conds = {str(c.kind): c for c in s2.steps[0].conditions}
    assert sp.simplify(s2.steps[0].expand(conds["real"].expr) - (4 - p**2)) == 0


def test_t5_two_equations_give_one_branch_with_degenerate_condition():
    # p sin q = 1, p cos q = 2 -> one branch, degenerate when p = 0
    sol = pattern_solve([p * sp.sin(q) - 1, p * sp.cos(q) - 2], [q])
    assert sol.steps[0].template == "T5"
    (v,) = _values(sol, {p: math.sqrt(5)})
    assert v[q] == pytest.approx(math.atan2(1, 2), abs=1e-12)
    nonzero = [sol.steps[0].expand(c.expr) for c in sol.steps[0].conditions if c.kind == "nonzero"]
    assert p in nonzero


def test_t4_t9_and_t7_two_angle_templates_solve_their_equations():
    t1, t2 = R("t1"), R("t2")
    a, b, c, d = 2.0, 1.5, -0.8, 1.1
    for name, eqs in {
        "T4": [a * sp.cos(t1) + b * sp.cos(t2) + c, d + a * sp.sin(t1) + b * sp.sin(t2)],
        "T7": [a * sp.cos(t1) + b * sp.cos(t1 + t2) + c, d + a * sp.sin(t1) + b * sp.sin(t1 + t2)],
        "T8": [a * sp.cos(t1) + b * sp.cos(t1 - t2) + c, d + a * sp.sin(t1) + b * sp.sin(t1 - t2)],
        "T9": [a * sp.cos(t1) + c + b * sp.sin(t1 + t2), b * sp.cos(t1 + t2) + d + a * sp.sin(t1)],
    }.items():
        sol = pattern_solve(eqs, [t1, t2])
        assert [s.template for s in sol.steps] == [name]
        vals = _values(sol, {})
        assert len(vals) == 2
        for v in vals:
            for eq in eqs:
                assert abs(float(eq.subs(v))) < 1e-12, name


def test_t12_linear_length():
    sol = pattern_solve([3 * r - p], [r])
    assert sol.steps[0].template == "T12"
    (v,) = _values(sol, {p: 6.0})
    assert v[r] == pytest.approx(2.0)


def test_t6_manual_form():
    a, b, c, d = 2.0, 0.5, -0.3, 0.9
    eqs = [b * sp.cos(q) + c + a * sp.sin(q), a * sp.cos(q) + d + b * sp.sin(q)]
    sol = pattern_solve(eqs, [q])
    assert sol.steps[0].template in ("T5", "T6")
    assert sol.steps[0].template == "T6"
    cs = np.linalg.solve([[b, a], [a, b]], [-c, -d])
    (v,) = _values(sol, {})
    assert v[q] == pytest.approx(math.atan2(cs[1], cs[0]), abs=1e-12)


def test_user_template_from_yaml_and_no_base_templates(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(
        "templates:\n"
        "  - name: MyTemplateEq\n"
        "    equations: ['a + b*x = 0']\n"
        "    variables: [x]\n"
        "    parameters: [a, b]\n"
        "    solutions: [{x: '-a/b'}]\n"
        "    conditions: ['b != 0']\n"
    )
    (tpl,) = load_templates(load_source(path))
    assert tpl.name == "MyTemplateEq"
    u = R("u")
    eq = sp.cos(p) * u - sp.sin(r) - 2  # cos(p) u = sin(r) + 2, solved for u
    sol = pattern_solve([eq], [u], templates=[tpl], use_base_templates=False)
    assert [s.template for s in sol.steps] == ["MyTemplateEq"]
    (br,) = sol.branches
    assert sp.simplify(br.values[u] - (sp.sin(r) + 2) / sp.cos(p)) == 0
    assert [str(c) for c in br.conditions] == ["cos(p) != 0"]
    # without base templates, a T3 equation is not solved
    none = pattern_solve([sp.sin(q) + sp.cos(q)], [q], templates=[tpl], use_base_templates=False)
    assert not none.steps and none.unsolved[q].startswith("no template")


def test_user_template_errors_are_located(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "templates:\n"
        "  - name: Bad\n"
        "    equations: ['a + b*foo(x) = 0']\n"
        "    variables: [x]\n"
        "    solutions: [{x: '-a/b'}]\n"
    )
    with pytest.raises(ExpressionError) as info:
        load_templates(load_source(path))
    loc = info.value.location
    assert (loc.line, loc.column) == (3, 24)  # the "f" of foo
    assert "unknown function 'foo'" in info.value.message
    path.write_text("templates:\n  - name: Bad\n    equations: ['a*b*x = 0']\n"
                    "    variables: [x]\n    solutions: [{x: '0'}]\n")
    with pytest.raises(SchemaError) as info:
        load_templates(load_source(path))
    assert info.value.location.line == 2
    assert "one parameter" in info.value.message


def test_parser_is_safe_and_rejects_python():
    assert parse_template_expression("2*a^2 - atan2(b, c)") == 2 * R("a") ** 2 - sp.atan2(
        R("b"), R("c"))
    for text in ["__import__('os')", "a.b", "lambda: 1", "a;b"]:
        with pytest.raises(ExpressionError):
            parse_template_expression(text)

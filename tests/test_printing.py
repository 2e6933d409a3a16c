"""Printing: ``to_text`` round trips through the parser; the closed-form printing helpers of
``linkc.symbolic.printing`` (small simplifications, named intermediates, listings) keep values.

Numeric checks use :func:`value_of`, a plain ``math`` evaluator of sympy trees written here,
independent of linkc's own evaluation.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Mapping

import pytest
import sympy
from conftest import examples
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from linkc.errors import ExpressionError
from linkc.expr import _FUNCTIONS as BUILDERS  # the language's own min/max/abs builders
from linkc.expr import parse_expression, symbol, to_text

NAMES = ("x", "y", "theta1", "l_2", "a")
x, y, t1, l2, a = (symbol(n) for n in NAMES)

# -- an independent evaluator ----------------------------------------------------------------

_MATH = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
    "atan": math.atan, "exp": math.exp, "log": math.log, "Abs": abs, "atan2": math.atan2,
    "Min": min, "Max": max, "cot": lambda u: math.cos(u) / math.sin(u),
}


def value_of(expr: sympy.Basic, values: Mapping[str, float]) -> float:
    """``expr`` at ``values`` with Python floats (ValueError/ZeroDivisionError/OverflowError
    where it is not a finite real number)."""
    if isinstance(expr, sympy.Symbol):
        return float(values[expr.name])
    if isinstance(expr, sympy.Rational):
        return int(expr.p) / int(expr.q)
    if isinstance(expr, sympy.Float):
        return float(expr)
    if expr is sympy.pi:
        return math.pi
    if expr is sympy.E:
        return math.e
    args = [value_of(arg, values) for arg in expr.args]
    if isinstance(expr, sympy.Add):
        return math.fsum(args)
    if isinstance(expr, sympy.Mul):
        return math.prod(args)
    if isinstance(expr, sympy.Pow):
        base, exponent = args
        result = base**exponent
        if isinstance(result, complex):
            raise ValueError("complex power")
        return float(result)
    name = type(expr).__name__
    result = _MATH[name](*args)
    if not math.isfinite(result):
        raise OverflowError(name)
    return float(result)


def agree(first: sympy.Expr, second: sympy.Expr, seed: object, points: int = 4,
          tol: float = 1e-9) -> int:
    """Compare the two at random points; returns how many points had a real value."""
    rng = random.Random(str(seed))
    checked = 0
    for _ in range(points):
        names = sorted({s.name for s in first.free_symbols | second.free_symbols})
        values = {n: rng.uniform(-2.0, 2.0) for n in names}
        try:
            want = value_of(first, values)
        except (ValueError, ZeroDivisionError, OverflowError):
            continue
        got = value_of(second, values)
        assert got == pytest.approx(want, rel=tol, abs=tol)
        checked += 1
    return checked


# -- random sympy expressions ----------------------------------------------------------------

SYMBOLS = st.sampled_from([x, y, t1, l2, a])
INTEGERS = st.integers(min_value=-60, max_value=60).map(sympy.Integer)
RATIONALS = st.tuples(
    st.integers(min_value=-40, max_value=40), st.integers(min_value=1, max_value=40)
).map(lambda pq: sympy.Rational(*pq))
FLOATS = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False).map(
    sympy.Float
)
TINY_FLOATS = st.floats(min_value=1e-12, max_value=1e-3).map(sympy.Float)
EXACT_LEAVES = st.one_of(SYMBOLS, SYMBOLS, INTEGERS, RATIONALS, st.just(sympy.pi))
ALL_LEAVES = st.one_of(EXACT_LEAVES, FLOATS, TINY_FLOATS)
EXPONENTS = st.one_of(
    st.integers(min_value=-4, max_value=5).map(sympy.Integer),
    st.sampled_from([sympy.Rational(1, 2), sympy.Rational(-1, 2), sympy.Rational(3, 2),
                     sympy.Rational(1, 3), sympy.Rational(-2, 3)]),
    SYMBOLS,
)
ONE_ARGUMENT = [BUILDERS[n][0] for n in
                ("sin", "cos", "tan", "asin", "acos", "atan", "exp", "log", "sqrt", "abs")]
ONE_ARGUMENT += [lambda u: sympy.tan(u + sympy.pi / 3)]  # sympy makes cot of shifted tan
TWO_ARGUMENTS = [BUILDERS[n][0] for n in ("atan2", "min", "max")]


def _compose(children: st.SearchStrategy[sympy.Expr]) -> st.SearchStrategy[sympy.Expr]:
    binary = st.tuples(children, st.sampled_from("+-*/"), children).map(_binary)
    power = st.tuples(children, st.one_of(EXPONENTS, children)).map(_power)
    negation = children.map(lambda c: -c)
    call = st.tuples(st.sampled_from(ONE_ARGUMENT), children).map(lambda t: _call(*t))
    two = st.tuples(st.sampled_from(TWO_ARGUMENTS), children, children).map(lambda t: _call(*t))
    return st.one_of(binary, binary, power, negation, call, two)


def _power(t: tuple[sympy.Expr, sympy.Expr]) -> sympy.Expr:
    """``base ** exponent`` with a numeric exponent kept within +-5 (sympy evaluates a
    number to a huge numeric power exactly, which takes minutes)."""
    base, exponent = t
    if exponent.is_Number and exponent.is_finite and abs(exponent) > 5:
        exponent = sympy.Integer(5 if exponent > 0 else -5)
    return base**exponent


def _call(function: Callable[..., sympy.Expr], *args: sympy.Expr) -> sympy.Expr:
    """A call as the parser builds it; ``nan`` where sympy refuses (``min`` of non-reals)."""
    try:
        return function(*args)
    except (TypeError, ValueError):
        return sympy.nan


def _binary(t: tuple[sympy.Expr, str, sympy.Expr]) -> sympy.Expr:
    left, op, right = t
    if op == "+":
        return left + right
    if op == "-":
        return left - right
    if op == "*":
        return left * right
    try:
        return left / right
    except ZeroDivisionError:  # a float divided by zero
        return sympy.nan


EXACT = st.recursive(EXACT_LEAVES, _compose, max_leaves=10)
WITH_FLOATS = st.recursive(ALL_LEAVES, _compose, max_leaves=10)


def writable(expr: sympy.Expr) -> bool:
    """Within what linkc's language has: real, finite, exponents and numbers in its limits."""
    if expr.has(sympy.I, sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        return False
    for node in sympy.preorder_traversal(expr):
        if isinstance(node, sympy.Rational) and max(abs(node.p), node.q) > 10**200:
            return False
        if isinstance(node, sympy.Float) and not (abs(node) == 0 or 1e-250 < abs(node) < 1e250):
            return False
        if isinstance(node, sympy.Pow) and isinstance(node.exp, sympy.Number):
            if abs(node.exp) > 1000 or (
                isinstance(node.exp, sympy.Rational) and node.exp.q > 1000
            ):
                return False
        if node.is_number and not isinstance(node, sympy.Number) and not _real(node):
            return False
        if not (
            isinstance(node, sympy.Number | sympy.Symbol | sympy.Add | sympy.Mul | sympy.Pow)
            or node in (sympy.pi, sympy.E)
            or type(node).__name__ in _MATH
        ):
            return False  # sympy's own rewriting can leave the language (cos(I) = cosh(1))
    return True


def _real(number: sympy.Expr) -> bool:
    if number.is_real is not None:
        return bool(number.is_real)
    try:
        value = complex(number.evalf(30))
    except (TypeError, ValueError):
        return False
    return value.imag == 0 and math.isfinite(value.real)


def rebuilt(expr: sympy.Expr, exact: bool = False) -> sympy.Expr:
    """``expr`` rebuilt bottom-up by the evaluating constructors (the parser's for ``abs``,
    ``min`` and ``max``). This is ``expr`` itself except for the few trees sympy leaves
    unevaluated inside (``Mul(2, x + 1)`` from its two-argument rule, nested products in
    numeric powers): no text gives those, since the parser evaluates as it builds.
    ``exact``: each float replaced by the exact decimal of its ``repr`` (what the parser makes
    of the printed float)."""
    if isinstance(expr, sympy.Float) and exact:
        return parse_expression(repr(float(expr)))
    if not expr.args or isinstance(expr, sympy.Number):
        return expr
    args = [rebuilt(arg, exact) for arg in expr.args]
    if isinstance(expr, sympy.Mul) and len(args) == 2 and args[0] == -1:
        return -args[1]  # the text '-X' is a negation, which sympy does not flatten
    builder = {"Abs": "abs", "Min": "min", "Max": "max"}.get(type(expr).__name__)
    return BUILDERS[builder][0](*args) if builder else expr.func(*args)


def shape(expr: sympy.Basic) -> tuple:
    """The tree with its number-valued parts (the numeric factors of a product, the numeric
    terms of a sum, numeric arguments) replaced by their values to 12 digits."""
    def number(value: sympy.Expr) -> tuple:
        v = complex(value.evalf(30))
        return ("number", f"{v.real:.12e}", f"{v.imag:.12e}")

    if expr.is_number:
        return number(expr)
    if isinstance(expr, sympy.Symbol):
        return ("symbol", expr.name)
    if isinstance(expr, sympy.Add | sympy.Mul):
        numbers = [a for a in expr.args if a.is_number]
        value = expr.func(*numbers) if numbers else expr.func.identity
        rest = sorted(repr(shape(a)) for a in expr.args if not a.is_number)
        return (type(expr).__name__, number(value), tuple(rest))
    return (type(expr).__name__, tuple(shape(a) for a in expr.args))


def round_trip(expr: sympy.Expr) -> sympy.Expr:
    text = to_text(expr)
    assert to_text(expr) == text  # deterministic
    assert "--" not in text and "+ -" not in text and "*-" not in text and "/-" not in text
    assert "^-" not in text
    try:
        return parse_expression(text)
    except ExpressionError as error:
        # the language's limits: long texts, deep nesting, huge powers
        limit = error.message.startswith(("expression too", "power too", "number too",
                                          "exponent"))
        assume(not limit)
        raise AssertionError(f"{text!r} does not parse: {error.message}") from None


@settings(max_examples=examples(300), deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much])
@given(EXACT)
def test_parse_of_printed_is_the_same_expression(expr: sympy.Expr) -> None:
    assume(writable(expr))
    back = round_trip(expr)
    same = rebuilt(expr)
    if same != expr:
        event("sympy's tree is not its own evaluated form")
    if back != same:
        # products of radicals of different numbers come out of sympy in forms that depend
        # on the order of construction (-2*2**(1/10)*3**(1/5)*3**(7/10)/9 from the text of
        # -2**(9/10)*3**(3/10)*54**(1/5)/9): the same tree up to the values of its numbers
        event("same tree up to the numbers' forms")
        assert shape(back) == shape(same), sympy.srepr(expr)
    agree(expr, back, to_text(expr))


@settings(max_examples=examples(300), deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much])
@given(WITH_FLOATS)
def test_printed_floats_are_their_exact_repr(expr: sympy.Expr) -> None:
    assume(writable(expr) and writable(rebuilt(expr, exact=True)))  # not 0.0^(-x)
    back = round_trip(expr)
    # both sides normalised: sympy's trees depend on the path (-(Rational(1, 2)**x) keeps
    # (1/2)**x, Mul(-1, Pow(Rational(1, 2), x)) makes 2**(-x)), and replacing floats by
    # rationals takes another path than parsing their text
    want = rebuilt(expr, exact=True)
    assert rebuilt(back) == want or shape(back) == shape(want), sympy.srepr(expr)
    agree(expr, back, to_text(expr))


# -- examples: the texts the closed-form engine printed wrongly ------------------------------

a1, a2, a3, th = symbol("a1"), symbol("a2"), symbol("a3"), symbol("theta")


def unevaluated_quotient(top: sympy.Expr, *bottom: sympy.Expr) -> sympy.Expr:
    """``top/(b1*b2*...)`` as the pattern solver's unevaluated substitution leaves it."""
    with sympy.evaluate(False):
        return sympy.Mul(top, sympy.Pow(sympy.Mul(*bottom), -1))


SPHERICAL = {"a1": 1.1, "a2": 0.7, "a3": 0.9, "theta": 0.4, "x": 0.3, "y": -1.3}


def test_negative_denominator_of_a_spherical_four_bar_branch() -> None:
    # -sin(a2)*sin(a3) in a denominator was printed as '.../-sin(a2)*sin(a3)', which reads as
    # (.../(-sin(a2)))*sin(a3)
    top = sympy.cos(a1) - sympy.cos(a2) * sympy.cos(a3) * sympy.cos(th)
    with sympy.evaluate(False):
        minus_sines = sympy.Mul(-1, sympy.sin(a2), sympy.sin(a3))
    expr = unevaluated_quotient(top, minus_sines)
    text = to_text(expr)
    assert "/-" not in text and "/(-" not in text
    want = value_of(expr, SPHERICAL)
    assert want == pytest.approx(-(math.cos(1.1) - math.cos(0.7) * math.cos(0.9) * math.cos(0.4))
                                 / (math.sin(0.7) * math.sin(0.9)), rel=1e-15)
    assert value_of(parse_expression(text), SPHERICAL) == pytest.approx(want, rel=1e-14)
    # the old text really is another number
    old = "(cos(a1) - cos(a2)*cos(a3)*cos(theta))/-sin(a2)*sin(a3)"
    assert value_of(parse_expression(old), SPHERICAL) != pytest.approx(want, rel=1e-3)


@pytest.mark.parametrize(
    ("expr", "text"),
    [
        (x / (-sympy.sin(a2) * sympy.sin(a3)), "-x/(sin(a2)*sin(a3))"),
        (x / (y - sympy.sin(a2)), "x/(y - sin(a2))"),
        (x / (-y - sympy.sin(a2)), "x/(-y - sin(a2))"),
        (-(x + y) / sympy.pi, "(-x - y)/pi"),
        (x * y ** -2, "x/y^2"),
        (1 / sympy.sqrt(x**2 + 1), "1/sqrt(x^2 + 1)"),
        (x / (2 * sympy.sqrt(y)), "x/(2*sqrt(y))"),
        (x ** sympy.Rational(-3, 2), "1/x^(3/2)"),
        (x ** (-y), "x^(-y)"),
        ((-x) ** sympy.Rational(1, 3), "(-x)^(1/3)"),
        (-(x**2), "-x^2"),
        (-(sympy.Rational(1, 2) ** x), "-(1/2)^x"),
        (sympy.Integer(-2) ** x, "(-2)^x"),
        (2 ** (x**2), "2^x^2"),
        (sympy.Float(2.5) * x - sympy.Float(1e-7), "2.5*x - 1e-07"),
        (sympy.Integer(10) ** 45 * x, "100000*10^40*x"),
        (sympy.Integer(10) ** 85 + 7, "100000*10^40*10^40 + 7"),
        (-(sympy.Integer(7) ** 48), "-(3*10^40 + 6703368217294125441230211032033660188801)"),
        (-sympy.Rational(2, 3) * x / y, "-2*x/(3*y)"),
        (sympy.atan2(-x, -y - 1), "atan2(-x, -y - 1)"),
        (sympy.tan(x - sympy.pi / 6), "tan(x - pi/6)"),  # sympy: -cot(x + pi/3)
        (y - sympy.cot(x + sympy.pi / 5), "y + tan(x - 3*pi/10)"),
        (sympy.cot(x), "tan(-x + pi/2)"),
        # sympy combines (x^(1/500))^(1/500); the parser takes denominators up to 1000 only
        (-(x ** sympy.Rational(1, 250000)), "-(x^(1/1000))^(1/250)"),
    ],
)
def test_printed_forms(expr: sympy.Expr, text: str) -> None:
    got = to_text(expr)
    back = parse_expression(got)
    assert back == rebuilt(expr, exact=True)
    agree(expr, back, got, tol=1e-13)
    assert got == text


def test_four_bar_forms_from_unevaluated_substitution() -> None:
    # the pattern solver substitutes the coefficients (-l2, -l3, -l0*sin(theta1), ...) into
    # the template's solution without evaluating: (-(-l2)^2 ...)/(2*-l2*-l3), --l0*sin(theta1)
    ka, kb, kc, kd = (sympy.Symbol(f"_k1_{n}", real=True) for n in "abcd")
    l0, l1, l2_, l3, t = (symbol(n) for n in ("l0", "l1", "l2", "l3", "theta1"))
    cosine = (-ka**2 - kb**2 + kc**2 + kd**2) / (2 * ka * kb)
    angle = sympy.atan2(-kc, -kd) - sympy.atan2(-kb * sympy.sin(th), ka + kb * sympy.cos(th))
    coefficients = {ka: -l2_, kb: -l3, kc: -l0 * sympy.sin(t), kd: l0 * sympy.cos(t) - l1}
    with sympy.evaluate(False):
        exprs = [cosine.xreplace(coefficients), angle.xreplace(coefficients)]
    values = {"l0": 15.0, "l1": 5.0, "l2": 10.0, "l3": 15.0, "theta1": 0.785, "theta": -2.2}
    for expr in exprs:
        text = to_text(expr)
        assert "(-l2)^2" not in text and "(-l3)^2" not in text
        assert "--" not in text and "*-" not in text and "/-" not in text
        assert value_of(parse_expression(text), values) == pytest.approx(value_of(expr, values),
                                                                         rel=1e-14)
    assert to_text(exprs[0]) == (
        "(l0^2*sin(theta1)^2 - l2^2 - l3^2 + (l0*cos(theta1) - l1)^2)/(2*l2*l3)"
    )
    assert to_text(exprs[1]) == (
        "atan2(l0*sin(theta1), -l0*cos(theta1) + l1) - atan2(l3*sin(theta), -l2 - l3*cos(theta))"
    )


# -- simplification and named intermediates --------------------------------------------------

TRIG_NAMES = ("q1", "q2", "la", "lb", "px")
TRIG_SYMBOLS = st.sampled_from([symbol(n) for n in TRIG_NAMES])
TRIG_LEAVES = st.one_of(
    TRIG_SYMBOLS,
    st.integers(min_value=-3, max_value=4).map(sympy.Integer),
    st.tuples(st.sampled_from([sympy.sin, sympy.cos]), TRIG_SYMBOLS).map(lambda t: t[0](t[1])),
)


def _trig_compose(children: st.SearchStrategy[sympy.Expr]) -> st.SearchStrategy[sympy.Expr]:
    binary = st.tuples(children, st.sampled_from("+-*"), children).map(_binary)
    square = children.map(lambda c: c**2)
    angle = st.tuples(st.sampled_from([sympy.sin, sympy.cos]), children).map(
        lambda t: t[0](t[1])
    )
    others = st.tuples(
        st.sampled_from([lambda u, v: u / (v**2 + 1), lambda u, v: sympy.atan2(u, v),
                         lambda u, v: sympy.sqrt(u**2 + v**2 + 1), lambda u, v: -u * v]),
        children, children,
    ).map(lambda t: t[0](t[1], t[2]))
    return st.one_of(binary, binary, square, angle, others)


TRIG = st.recursive(TRIG_LEAVES, _trig_compose, max_leaves=12)


def _points(names: list[str], seed: object, count: int = 5) -> list[dict[str, float]]:
    rng = random.Random(str(seed))
    return [{n: rng.uniform(-1.5, 1.5) for n in names} for _ in range(count)]


def _close(got: float, want: float, tol: float = 1e-12) -> bool:
    return abs(got - want) <= tol * max(1.0, abs(want))


@settings(max_examples=300, deadline=None)
@given(TRIG)
def test_simplify_small_keeps_the_value(expr: sympy.Expr) -> None:
    from linkc.symbolic.printing import simplify_small

    assume(writable(expr))
    simple = simplify_small(expr)
    assert simplify_small(expr) == simple
    assert len(to_text(simple)) <= len(to_text(expr))
    assert simple.free_symbols <= expr.free_symbols
    for values in _points(sorted(NAMES + TRIG_NAMES), to_text(expr)):
        try:
            want = value_of(expr, values)
        except (ValueError, ZeroDivisionError, OverflowError):
            continue
        assert _close(value_of(simple, values), want, 1e-10)


def evaluate_listing(rows: list[dict[str, str]], values: Mapping[str, float]) -> dict[str, float]:
    """The rows evaluated in order from their text: each name's value joins the next rows'."""
    env = dict(values)
    for row in rows:
        assert row["name"] not in env, f"{row['name']} assigned twice or shadows an input"
        env[row["name"]] = value_of(parse_expression(row["expr"]), env)
    return env


@st.composite
def branches(draw: st.DrawFn) -> dict[sympy.Symbol, sympy.Expr]:
    """An ordered branch: unknown i may use unknowns before it and a shared subexpression."""
    q1, q2, la, lb = (symbol(n) for n in TRIG_NAMES[:4])
    shared = draw(TRIG) + la * sympy.cos(q1) - lb * sympy.sin(q2)  # big enough to be named
    count = draw(st.integers(min_value=1, max_value=4))
    out: dict[sympy.Symbol, sympy.Expr] = {}
    for i in range(count):
        body = draw(TRIG)
        mix = draw(st.sampled_from([lambda b, s: b + s, lambda b, s: b * sympy.sin(s),
                                    lambda b, s: sympy.atan2(b, s**2 + 1), lambda b, s: b]))
        value = mix(body, shared)
        if out and draw(st.booleans()):
            value = value + draw(st.sampled_from(list(out)))
        out[symbol(f"u{i + 1}")] = value
    return out


@settings(max_examples=200, deadline=None)
@given(branches())
def test_listing_evaluated_in_order_equals_the_branch(values: dict[sympy.Symbol, sympy.Expr]):
    from linkc.symbolic.printing import branch_assignments, branch_text, listing

    assume(all(writable(e) for e in values.values()))  # not atan2(0, 0)
    assignments = branch_assignments(values, min_size=6)
    rows = listing(assignments)
    assert [r["name"] for r in rows if r["name"].startswith("u")] == [u.name for u in values]
    assert listing(branch_assignments(values, min_size=6)) == rows  # deterministic
    texts = branch_text(values)
    checked = 0
    for point in _points(list(TRIG_NAMES), rows):
        direct = dict(point)
        try:
            for unknown, expr in values.items():
                direct[unknown.name] = value_of(expr, direct)
        except (ValueError, ZeroDivisionError, OverflowError):
            continue
        env = evaluate_listing(rows, point)
        standalone = dict(point)
        for unknown in values:
            standalone[unknown.name] = value_of(parse_expression(texts[unknown.name]),
                                                standalone)
            assert _close(env[unknown.name], direct[unknown.name]), unknown
            assert _close(standalone[unknown.name], direct[unknown.name]), unknown
        checked += 1
    event(f"points checked: {checked}")
    event(f"intermediates: {min(3, len(rows) - len(values))}")


def test_simplify_small_examples() -> None:
    from linkc.symbolic.printing import simplify_small

    l0, l1, t, u = symbol("l0"), symbol("l1"), symbol("theta1"), symbol("u")
    cases = {
        l0**2 * sympy.sin(t) ** 2 + (l0 * sympy.cos(t) - l1) ** 2:
            "l0^2 - 2*l0*l1*cos(theta1) + l1^2",
        sympy.sin(t) * sympy.cos(u) + sympy.sin(u) * sympy.cos(t): "sin(theta1 + u)",
        sympy.Mul(-1, l0 - l1 * sympy.cos(t), 1 / u, evaluate=False): "(-l0 + l1*cos(theta1))/u",
        l1 / (-l0 - u): "-l1/(l0 + u)",
        (-l0 + l1) ** 2 + u: "u + (l0 - l1)^2",
    }
    for expr, text in cases.items():
        assert to_text(simplify_small(expr)) == text


def test_simplify_small_is_bounded_by_nodes_not_time() -> None:
    from linkc.symbolic.printing import PIECE_NODES, simplify_small, size

    terms = [symbol(f"p{i}") for i in range(60)]
    expr = sympy.sin(x) ** 2 + sympy.cos(x) ** 2 + sympy.Add(*terms)
    assert size(expr) > PIECE_NODES
    assert simplify_small(expr) == expr  # too large a piece: left alone
    assert simplify_small(expr, piece_nodes=200) == 1 + sympy.Add(*terms)


def test_intermediates_names_threshold_and_order() -> None:
    from linkc.symbolic.printing import intermediates, size

    k1, k2 = symbol("k1"), symbol("k2")
    shared = (x * sympy.cos(y) - a * sympy.sin(y)) ** 2 + k1
    exprs = [sympy.sqrt(shared + 1), sympy.atan2(shared, k2) + sympy.sin(y) * k1]
    assignments, reduced = intermediates(exprs, min_size=5)
    assert [s.name for s, _ in assignments] == ["k3"]  # k1, k2 are the model's
    assert assignments[0][1] == shared
    name = assignments[0][0]
    assert reduced == [sympy.sqrt(name + 1), sympy.atan2(name, k2) + sympy.sin(y) * k1]
    assert intermediates(exprs, min_size=5) == (assignments, reduced)
    # below the threshold everything is inlined again
    none, same = intermediates(exprs, min_size=size(shared) + 1)
    assert none == [] and same == exprs
    assert intermediates(exprs, prefix="c", min_size=5)[0][0][0].name == "c1"


def test_branch_assignments_place_intermediates_before_first_use() -> None:
    from linkc.symbolic.printing import branch_assignments

    u1, u2, u3 = symbol("u1"), symbol("u2"), symbol("u3")
    big = x**2 * sympy.cos(y) + a * sympy.sin(y) + 7
    values = {u1: sympy.atan2(x, y), u2: sympy.sqrt(big + u1**2), u3: big * sympy.cos(u2) + u1}
    rows = branch_assignments(values, min_size=6)
    names = [s.name for s, _ in rows]
    assert names == ["u1", "k1", "u2", "u3"]
    defined = {"x", "y", "a"}
    for name, expr in rows:
        assert {s.name for s in expr.free_symbols} <= defined
        defined.add(name.name)


# -- the printed closed forms of the CLI, read back ------------------------------------------


def _wrapped(angle: float) -> float:
    return math.remainder(angle, 2 * math.pi)


def _listing_values(rows: list[dict[str, str]], values: Mapping[str, float]):
    """The listing evaluated from its text, or None where the branch is not real there."""
    try:
        return evaluate_listing(rows, values)
    except (ValueError, ZeroDivisionError, OverflowError):
        return None


def _rows(items: list[dict[str, str]] | Mapping[str, str]) -> list[dict[str, str]]:
    """Printed assignments (``[{name, value}]`` or ``{name: value}``) as listing rows."""
    if isinstance(items, Mapping):
        return [{"name": name, "expr": text} for name, text in items.items()]
    return [{"name": row["name"], "expr": row["value"]} for row in items]


def _branch_rows(branch: Mapping) -> list[dict[str, str]]:
    """A structural unit's branch in evaluation order: intermediates, unknowns, closing."""
    return [*_rows(branch["intermediates"]), *_rows(branch["unknowns"]),
            *_rows(branch.get("closing") or {})]


def _check_loop_branches(model, drivers: list[dict[str, float]]) -> int:
    """Every valid printed branch of every unit of every loop, evaluated from its text (the
    intermediates, then the unknowns in terms of them) with the other unknowns at the numeric
    pose, satisfies the printed closure equations at each driver value, and the numeric pose
    is on one of each unit's branches. Returns the branches checked."""
    import json

    from conftest import run_cli

    from linkc.expr import parse_equation

    res = run_cli(["compile", str(model), "--closed-form"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    scale = max([1.0, *(abs(v) for v in doc["parameters"].values())])
    checked = 0
    for drive in drivers:
        args = ["pose", str(model), "--json"]
        for name, v in drive.items():
            args += ["--set", f"{name}={v!r}"]
        pose = run_cli(args)
        assert pose.exit_code == 0, pose.stderr
        numeric = json.loads(pose.stdout)["variables"]
        for loop in doc["loops"]:
            cf = loop["closed_form"]
            assert cf["solved"], cf["reason"]
            equations = [parse_equation(text) for text in loop["equations"]]
            for part in cf["parts"]:
                mine = set(part["unknowns"]) | set(part.get("closing") or [])
                known = {**doc["parameters"],
                         **{n: v for n, v in numeric.items() if n not in mine}, **drive}
                distances = []
                for branch in part["branches"]:
                    rows = _branch_rows(branch)
                    env = _listing_values(rows, known) if branch["valid"] else None
                    if env is None:
                        continue
                    at = dict(env)  # the loop's own intermediates, then its equations
                    for row in loop["intermediates"]:
                        at[row["name"]] = value_of(parse_expression(row["expr"]), at)
                    for eq in equations:
                        assert abs(value_of(eq, at)) < 1e-9 * scale
                    distances.append(max(abs(_wrapped(env[u] - numeric[u]))
                                         for u in part["unknowns"]))
                    checked += 1
                assert distances and min(distances) < 1e-9, (drive, distances)
    return checked


def test_printed_four_bar_branches_read_back(models_dir) -> None:
    drivers = [{"theta1": v} for v in (0.2, math.radians(45), 1.7, 3.0, -2.0)]
    assert _check_loop_branches(models_dir / "fourbar.yaml", drivers) == 2 * len(drivers)


def test_printed_crank_slider_branches_read_back(models_dir) -> None:
    drivers = [{"theta1": v} for v in (0.1, math.radians(30), 2.0, -1.2)]
    assert _check_loop_branches(models_dir / "crank_slider.yaml", drivers) >= len(drivers)


TARGET_NAMES = ("x1", "x2", "x3", "y1", "y2", "y3", "z1", "z2", "z3", "O1", "O2", "O3")


def _forward(linkage, joints: Mapping[str, float], base: str, end: str):
    """``T_base_end`` of the compiled linkage at ``joints`` (numeric forward kinematics)."""
    import numpy as np

    x = linkage.reference.x.copy()
    for name, v in joints.items():
        x[linkage.index[name]] = v
    t = linkage.link_transforms(linkage.reference.with_x(x))
    return np.linalg.inv(t[linkage.link_index[base]]) @ t[linkage.link_index[end]]


def test_printed_puma_branches_reach_their_targets(models_dir) -> None:
    import json

    import numpy as np
    from conftest import compiled, run_cli

    res = run_cli(["ik", str(models_dir / "puma560.yaml"), "--end", "link6", "--base", "link0",
                   "--json", "--samples", "20"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    unknowns = doc["unknowns"]
    assert len(doc["branches"]) == 8
    linkage = compiled("puma560.yaml")
    rng = random.Random(560)
    for _ in range(4):
        generating = {u: rng.uniform(-math.pi, math.pi) for u in unknowns}
        target = _forward(linkage, generating, "link0", "link6")
        inputs = {**doc["parameters"],
                  **{n: float(target[i % 3, i // 3]) for i, n in enumerate(TARGET_NAMES)}}
        found = 0
        distances = []
        for branch in doc["branches"]:
            env = _listing_values(_rows(branch["sequence"]), inputs)
            if env is None:
                continue
            standalone = dict(inputs)
            for name, text in branch["values"].items():
                standalone[name] = value_of(parse_expression(text), standalone)
                assert _close(standalone[name], env[name], 1e-10), name
            reached = _forward(linkage, {u: env[u] for u in unknowns}, "link0", "link6")
            assert np.abs(reached - target).max() < 1e-9 * max(1.0, np.abs(target).max())
            distances.append(max(abs(_wrapped(env[u] - generating[u])) for u in unknowns))
            found += 1
        assert found >= 2 and min(distances) < 1e-9


FRESH_ROCKER = """\
linkc: 1
name: FreshRocker
workbench: frame
parameters: {d: 12, a: 4, b: 11, c: 9}
pairs:
  - {type: rotational, variables: [alpha], lower: frame, upper: crank}
  - type: rotational
    variables: [beta]
    lower: {link: crank, marker: {translate: [a, 0, 0]}}
    upper: coupler
  - type: rotational
    variables: [gamma]
    lower: {link: coupler, marker: {translate: [b, 0, 0]}}
    upper: rocker
  - type: rotational
    variables: [delta]
    lower: {link: frame, marker: {translate: [d, 0, 0]}}
    upper: {link: rocker, marker: {translate: [c, 0, 0]}}
    loop_variables: [beta, gamma]
drive: {alpha: 60deg, beta: 0.3, gamma: -2.0}
"""


def test_printed_branches_of_a_fresh_four_bar_read_back(tmp_path) -> None:
    model = tmp_path / "rocker.yaml"
    model.write_text(FRESH_ROCKER)
    drivers = [{"alpha": v} for v in (0.05, 1.0, 2.2, -2.9)]
    assert _check_loop_branches(model, drivers) == 2 * len(drivers)


def test_printing_is_deterministic_whatever_the_cache() -> None:
    from linkc.symbolic import printing

    u1, u2 = symbol("u1"), symbol("u2")
    values = {u1: sympy.atan2(x * sympy.sin(y) + a * sympy.cos(y), (x - a) ** 2 + 1),
              u2: sympy.sqrt(1 - (x * sympy.sin(y) + a * sympy.cos(y)) ** 2) * sympy.cos(u1)}
    first = printing.branch_listing(values), printing.branch_text(values)
    printing._CACHE.clear()
    assert (printing.branch_listing(values), printing.branch_text(values)) == first

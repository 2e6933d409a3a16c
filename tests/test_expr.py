"""Tests of linkc.expr: grammar, precedence, units, functions, errors, limits, printing."""

from __future__ import annotations

import math

import pytest
import sympy
from conftest import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from linkc.errors import ExpressionError, LinkcError, Location
from linkc.expr import (
    evaluate,
    free_names,
    parse_equation,
    parse_expression,
    symbol,
    to_text,
)

x, y, z = symbol("x"), symbol("y"), symbol("z")
AT = Location("m.yaml", 7, 12)


def error_of(text: object, location: Location | None = AT) -> ExpressionError:
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, location)  # type: ignore[arg-type]
    return info.value


def column_of(text: str) -> int:
    """Column inside the expression of the error for ``text`` (located at column 1)."""
    return error_of(text, Location("e", 1, 1)).location.column


# -- symbols and numbers --------------------------------------------------------------------


def test_symbol_is_real_and_cached() -> None:
    assert symbol("theta1") is symbol("theta1")
    assert symbol("theta1").is_real is True
    assert parse_expression("theta1") is symbol("theta1")


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("2", sympy.Integer(2)),
        ("0.1", sympy.Rational(1, 10)),
        ("1.25e-3", sympy.Rational(1, 800)),
        ("2E3", sympy.Integer(2000)),
        (".5", sympy.Rational(1, 2)),
        ("5.", sympy.Integer(5)),
        ("007", sympy.Integer(7)),
        ("1e+2", sympy.Integer(100)),
    ],
)
def test_numbers_are_exact(text: str, value: sympy.Expr) -> None:
    result = parse_expression(text)
    assert result == value
    assert isinstance(result, sympy.Rational)


def test_yaml_numbers() -> None:
    assert parse_expression(15) == sympy.Integer(15)
    assert parse_expression(0.1) == sympy.Rational(1, 10)
    assert parse_expression(-2.5e-7) == sympy.Rational(-25, 10**8)
    assert parse_expression(1e20) == sympy.Integer(10**20)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (True, "expected an expression, got a boolean"),
        (None, "expected an expression, got null"),
        ([1], "expected an expression, got a list"),
        ({"a": 1}, "expected an expression, got a mapping"),
        (math.inf, "number must be finite, not inf"),
        (math.nan, "number must be finite, not nan"),
        (10**40, "number too long (more than 40 digits)"),
    ],
)
def test_non_expression_values(value: object, message: str) -> None:
    error = error_of(value)
    assert error.message == message
    assert error.location == AT


# -- grammar and precedence -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1 + 2*x", 2 * x + 1),
        ("x - y - z", x - y - z),
        ("x/y/z", x / (y * z)),
        ("x/y*z", x * z / y),
        ("2^3^2", sympy.Integer(512)),
        ("2**3**2", sympy.Integer(512)),
        ("x^y^z", x ** (y**z)),
        ("(x^y)^z", (x**y) ** z),
        ("-x^2", -(x**2)),
        ("(-x)^2", x**2),
        ("-2^2", sympy.Integer(-4)),
        ("2^-1", sympy.Rational(1, 2)),
        ("x^-y^2", x ** (-(y**2))),
        ("a*-b", -symbol("a") * symbol("b")),
        ("--x", x),
        ("+x", x),
        ("-(x + y)", -x - y),
        ("x*(y + z)", x * (y + z)),
        ("2*pi/180*30", sympy.pi / 3),
        ("pi/180*30", sympy.pi / 6),
        ("sqrt(3)*c/2", sympy.sqrt(3) * symbol("c") / 2),
        ("  x\t+\n1 ", x + 1),
    ],
)
def test_precedence(text: str, expected: sympy.Expr) -> None:
    assert parse_expression(text) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("30deg", sympy.pi / 6),
        ("30 deg", sympy.pi / 6),
        ("-45 deg", -sympy.pi / 4),
        ("90.5deg", sympy.Rational(181, 360) * sympy.pi),
        ("(pi/6)rad", sympy.pi / 6),
        ("2rad", sympy.Integer(2)),
        ("(x + 10)deg", sympy.pi * (x + 10) / 180),
        ("2*30deg", sympy.pi / 3),
        ("30deg^2", (sympy.pi / 6) ** 2),
        ("1e1deg", sympy.pi / 18),
    ],
)
def test_units(text: str, expected: sympy.Expr) -> None:
    assert sympy.simplify(parse_expression(text) - expected) == 0


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("sin(x)", sympy.sin(x)),
        ("cos(x)", sympy.cos(x)),
        ("tan(x)", sympy.tan(x)),
        ("asin(x)", sympy.asin(x)),
        ("acos(x)", sympy.acos(x)),
        ("atan(x)", sympy.atan(x)),
        ("atan2(y, x)", sympy.atan2(y, x)),
        ("sqrt(x)", sympy.sqrt(x)),
        ("exp(x)", sympy.exp(x)),
        ("log(x)", sympy.log(x)),
        ("abs(x)", sympy.Abs(x)),
        ("min(x, y)", sympy.Min(x, y)),
        ("max(x, y, z)", sympy.Max(x, y, z)),
        ("sin(30deg)", sympy.Rational(1, 2)),
        ("acos(0)", sympy.pi / 2),
        ("pi", sympy.pi),
        ("pix", symbol("pix")),
        ("sine", symbol("sine")),
        ("degrees_x", symbol("degrees_x")),
    ],
)
def test_functions_and_constants(text: str, expected: sympy.Expr) -> None:
    assert parse_expression(text) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("atan2(1)", "atan2() takes 2 arguments, got 1"),
        ("atan2(1, 2, 3)", "atan2() takes 2 arguments, got 3"),
        ("sin()", "sin() takes 1 argument, got 0"),
        ("sin(x, y)", "sin() takes 1 argument, got 2"),
        ("min(x)", "min() takes at least 2 arguments, got 1"),
        ("max()", "max() takes at least 2 arguments, got 0"),
    ],
)
def test_function_arity(text: str, message: str) -> None:
    error = error_of("1 + " + text)
    assert error.message == message
    assert error.location == Location("m.yaml", 7, 16)


def test_parse_equation() -> None:
    beta, phi = symbol("beta"), symbol("phi")
    expected = sympy.sin(beta) + sympy.cos(phi) - sympy.Rational(1, 2)
    assert parse_equation("sin(beta) + cos(phi) = 0.5") == expected
    assert parse_equation("sin(beta) + cos(phi) == 0.5") == expected


@pytest.mark.parametrize(
    ("text", "message", "column"),
    [
        ("x + 1", "expected an equation 'lhs = rhs' (no '=' found)", 1),
        ("x = y = z", "an equation has exactly one '='", 7),
        ("x == y == z", "an equation has exactly one '='", 8),
        (" = y", "empty left-hand side", 2),
        ("x =  ", "empty right-hand side", 6),
        ("x = y +", "unexpected end of expression", 8),
        ("x = $", "unexpected character '$'", 5),
        ("x == y__", "names may not contain '__' (in 'y__')", 7),
    ],
)
def test_equation_errors(text: str, message: str, column: int) -> None:
    with pytest.raises(ExpressionError) as info:
        parse_equation(text, Location("m.yaml", 3, 10))
    assert info.value.message == message
    assert info.value.location == Location("m.yaml", 3, 9 + column)


# -- errors with exact columns --------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message", "column"),
    [
        ("lambda(x)", "unknown function 'lambda'", 1),
        ("1 + foo(2)", "unknown function 'foo'", 5),
        ("x + _a__b", "names may not contain '__' (in '_a__b')", 7),
        ("__x", "names may not contain '__' (in '__x')", 1),
        ("x + $", "unexpected character '$'", 5),
        ("x.y", "unexpected character '.'", 2),
        ("2 x", "unexpected name 'x' (missing operator?)", 3),
        ("x 2", "unexpected number '2' (missing operator?)", 3),
        ("(x + 1", "unexpected end of expression", 7),
        ("x + ", "unexpected end of expression", 4),
        ("x + )", "unexpected ')'", 5),
        ("x ^^ 2", "unexpected '^'", 4),
        ("sin + 1", "'sin' is a function; call it as sin(...)", 1),
        ("2*deg", "unit 'deg' must follow a number or a parenthesised group, as in 30deg", 3),
        ("x rad", "unit 'rad' must follow a number or a parenthesised group, as in 30rad", 3),
        ("pi(2)", "unexpected '('", 3),
        ("deg(2)", "'deg' is not a function", 1),
        ("30degree", "unknown unit 'degree' after 30: the only units are deg and rad (lengths "
         "are in the model's units: {length: ..}); for a product write 30*degree", 3),
        ("", "empty expression", 1),
        ("   ", "empty expression", 4),
        ("1/0", "division by zero", 2),
        ("x/(1 - 1)", "division by zero", 2),
        ("0^-1", "division by zero (0 to a negative power)", 2),
        ("log(0)", "expression is undefined here (division by zero?)", 1),
        ("tan(pi/2)", "expression is undefined here (division by zero?)", 1),
        ("sqrt(-1)", "expression has no real value here", 1),
        ("1 + (-8)^(1/3)", "expression has no real value here", 9),
        ("é", "unexpected character 'é'", 1),
    ],
)
def test_errors_have_exact_columns(text: str, message: str, column: int) -> None:
    error = error_of(text)
    assert error.message == message
    assert error.location == Location("m.yaml", 7, 11 + column)


def test_error_without_location_uses_expression_columns() -> None:
    error = error_of("x + $", None)
    assert error.location == Location("<expression>", 1, 5)


# -- limits ---------------------------------------------------------------------------------


def test_length_limit() -> None:
    ok = "+".join(["x"] * 1000)  # 1999 characters
    assert parse_expression(ok) == 1000 * x
    error = error_of(ok + "+x")
    assert error.message == "expression too long (2001 characters, limit 2000)"
    assert error.location == AT


def test_parenthesis_depth_limit() -> None:
    assert parse_expression("(" * 50 + "x" + ")" * 50) == x
    assert column_of("(" * 51 + "x" + ")" * 51) == 51
    assert error_of("(" * 51 + "x" + ")" * 51).message == (
        "expression too deeply nested (more than 50 levels)"
    )
    assert column_of("sin(" * 51 + "x" + ")" * 51) == 4 * 50 + 4


def test_power_chain_depth_limit() -> None:
    assert parse_expression("^".join(["x"] * 50)) is not None
    error = error_of("^".join(["x"] * 52))
    assert error.message == "expression too deeply nested (more than 50 levels)"


def test_digit_limit() -> None:
    assert parse_expression("1" * 40) == sympy.Integer(int("1" * 40))
    assert parse_expression("0." + "0" * 50 + "1") == sympy.Rational(1, 10**51)
    error = error_of("x + " + "1" * 41)
    assert error.message == "number too long (more than 40 digits)"
    assert error.location == Location("m.yaml", 7, 16)


def test_literal_exponent_limit() -> None:
    assert parse_expression("1e300") == sympy.Integer(10**300)
    assert error_of("1e301").message == "exponent of number too large (at most e300)"
    assert error_of("1e99999999999999").message == "exponent of number too large (at most e300)"


@pytest.mark.parametrize(
    ("text", "message", "column"),
    [
        ("9^9^9^9", "exponent too large (at most 1000)", 4),
        ("2^1000", "power too large (more than 300 digits)", 2),
        ("10^301", "power too large (more than 300 digits)", 3),
        ("(1/10)^301", "power too large (more than 300 digits)", 7),
        ("x^1001", "exponent too large (at most 1000)", 2),
        ("x^-1001", "exponent too large (at most 1000)", 2),
        ("2^(1/1001)", "exponent must be a simple fraction", 2),
        ("2^(400*pi)", "power too large (more than 300 digits)", 2),
    ],
)
def test_power_limits(text: str, message: str, column: int) -> None:
    error = error_of(text, Location("e", 1, 1))
    assert error.message == message
    assert error.location.column == column


def test_powers_within_limits() -> None:
    assert parse_expression("10^300") == sympy.Integer(10**300)
    assert parse_expression("x^1000") == x**1000
    assert parse_expression("2^(1/3)") == sympy.root(2, 3)
    assert parse_expression("2^pi") == sympy.Integer(2) ** sympy.pi


def test_number_size_limit() -> None:
    assert parse_expression("10^200*10^100") == sympy.Integer(10**300)
    error = error_of("x + 10^200*10^200", Location("e", 1, 1))
    assert error.message == "number too large (more than 300 digits)"
    assert error.location.column == 11
    assert parse_expression("(10^300*x)/10^300/10") == x / 10
    error = error_of("x/10^200/10^200", Location("e", 1, 1))
    assert error.message == "number too large (more than 300 digits)"
    assert error.location.column == 2
    error = error_of("(x+1)^600*(x+1)^600", Location("e", 1, 1))
    assert error.message == "exponent too large (at most 1000)"


def test_min_max_are_flattened_and_capped() -> None:
    a, b = symbol("a"), symbol("b")
    assert parse_expression("max(a, max(b, 2), 3, a)") == sympy.Max(a, b, 3)
    assert parse_expression("min(2, sqrt(3), 7/4)") == sympy.sqrt(3)
    assert parse_expression("max(a, a)") == a
    assert parse_expression("max(a, b, a, b, a, b, a, b)") == sympy.Max(a, b)
    error = error_of("1 + max(a, b, max(c, d, e, f, g, h, i))")
    assert error.message == "max() takes at most 8 values (counting those of nested calls)"
    assert error.location == Location("m.yaml", 7, 16)


def test_abs_of_numbers_evaluates() -> None:
    assert parse_expression("abs(-3/2)") == sympy.Rational(3, 2)
    assert parse_expression("abs(x)") == sympy.Abs(x)
    nested = parse_expression("abs(x - " * 48 + "x" + ")" * 48)
    assert evaluate(nested, {"x": 0.25}) == 0.25


# -- free names, evaluation -----------------------------------------------------------------


def test_free_names() -> None:
    assert free_names(parse_expression("l1*cos(theta1) + pi + 30deg")) == {"l1", "theta1"}
    assert free_names(parse_expression("2")) == set()


def test_evaluate() -> None:
    expr = parse_expression("l1*cos(theta1) + sqrt(l2)")
    assert evaluate(expr, {"l1": 2.0, "theta1": 0.5, "l2": 9}) == pytest.approx(
        2 * math.cos(0.5) + 3, abs=1e-15
    )
    # correctly rounded pi/6 (math.pi / 6 is one ulp lower)
    assert evaluate(parse_expression("30deg"), {}) == 0.5235987755982989
    assert evaluate(parse_expression("atan2(1, -1)"), {}) == pytest.approx(3 * math.pi / 4)
    assert evaluate(parse_expression("max(a, 2)"), {"a": 1.5}) == 2.0


def test_evaluate_names_missing_values() -> None:
    expr = parse_expression("a + b*c")
    with pytest.raises(ExpressionError) as info:
        evaluate(expr, {"b": 1.0})
    assert info.value.message == "no value for 'a', 'c'"
    with pytest.raises(ExpressionError) as info:
        evaluate(expr, {"a": 1, "b": 2, "c": "x"}, Location("m.yaml", 2, 3))  # type: ignore[dict-item]
    assert info.value.message == "value of 'c' is not a number"
    assert info.value.location == Location("m.yaml", 2, 3)


@pytest.mark.parametrize(
    ("text", "values", "message"),
    [
        ("sqrt(x)", {"x": -1.0}, "expression has no real value here"),
        ("asin(x)", {"x": 2.0}, "expression has no real value here"),
        ("1/x", {"x": 0.0}, "expression is undefined here (division by zero?)"),
        ("exp(x)", {"x": 1e6}, "expression value is not finite"),
    ],
)
def test_evaluate_without_real_value(text: str, values: dict[str, float], message: str) -> None:
    with pytest.raises(ExpressionError) as info:
        evaluate(parse_expression(text), values)
    assert info.value.message == message


# -- printing -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "printed"),
    [
        ("1 + 2*x", "2*x + 1"),
        ("-x^2", "-x^2"),
        ("x^y^z", "x^y^z"),
        ("(x^y)^z", "(x^y)^z"),
        ("x^-1", "1/x"),
        ("x^(3/2)", "x^(3/2)"),
        ("x^-y", "x^(-y)"),
        ("sqrt(x + 1)", "sqrt(x + 1)"),
        ("1/sqrt(x)", "1/sqrt(x)"),
        ("x/(y*z)", "x/(y*z)"),
        ("-3*x/2", "-3*x/2"),
        ("(-2)^x", "(-2)^x"),
        ("(1/2)^x", "(1/2)^x"),
        ("pi/6", "pi/6"),
        ("-1/2", "-1/2"),
        ("exp(1)", "exp(1)"),
        ("abs(x) + min(y, x)", "abs(x) + min(x, y)"),
        ("atan2(y, x)", "atan2(y, x)"),
        ("x - y", "x - y"),
        ("-x - 1", "-x - 1"),
    ],
)
def test_to_text(text: str, printed: str) -> None:
    expr = parse_expression(text)
    assert to_text(expr) == printed
    assert parse_expression(to_text(expr)) == expr


def test_to_text_writes_long_integers_within_the_digit_limit() -> None:
    big = sympy.Integer(7) ** 48  # 41 digits
    assert to_text(big) == "3*10^40 + 6703368217294125441230211032033660188801"
    for value in (big, -(sympy.Integer(10) ** 130) - 3, big / 3**90, big * x, 10**40 * x):
        assert parse_expression(to_text(value)) == value


def test_to_text_floats_use_repr() -> None:
    assert to_text(sympy.Float(0.1) * x) == "0.1*x"
    assert to_text(sympy.Float(-1e-05)) == "-1e-05"
    assert parse_expression(to_text(sympy.Float(0.1) * x)) == sympy.Rational(1, 10) * x


def test_to_text_refuses_what_the_language_cannot_write() -> None:
    for value in (sympy.I, sympy.oo, sympy.zoo, sympy.Function("f")(x)):
        with pytest.raises(ExpressionError):
            to_text(value)


NAMES = st.sampled_from(["x", "y", "theta1", "l_2", "a"])
LEAVES = st.one_of(
    NAMES,
    st.integers(min_value=0, max_value=50).map(str),
    st.sampled_from(["0.5", "1.25", "2e-3", "pi", "30deg", "(pi/4)rad", "3"]),
)


def _compose(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "^"]), children).map(
        lambda t: f"({t[0]}){t[1]}({t[2]})" if t[1] == "^" else f"{t[0]} {t[1]} {t[2]}"
    )
    unary = children.map(lambda c: f"-({c})")
    call = st.tuples(
        st.sampled_from(["sin", "cos", "tan", "atan", "exp", "abs", "sqrt"]), children
    ).map(lambda t: f"{t[0]}({t[1]})")
    two = st.tuples(st.sampled_from(["atan2", "min", "max"]), children, children).map(
        lambda t: f"{t[0]}({t[1]}, {t[2]})"
    )
    group = children.map(lambda c: f"({c})")
    return st.one_of(binary, unary, call, two, group)


EXPRESSIONS = st.recursive(LEAVES, _compose, max_leaves=12)


@settings(max_examples=examples(400), deadline=None)
@given(EXPRESSIONS)
def test_to_text_round_trip(text: str) -> None:
    try:
        expr = parse_expression(text)
    except ExpressionError:
        return  # e.g. a power over the limits or a division by zero
    printed = to_text(expr)
    assert to_text(expr) == printed  # deterministic
    back = parse_expression(printed)
    assert back == expr, printed


@settings(max_examples=500, deadline=None)
@given(st.text(max_size=80))
def test_arbitrary_text_raises_only_expression_errors(text: str) -> None:
    try:
        parse_expression(text)
    except LinkcError as error:
        assert isinstance(error, ExpressionError)
        assert error.location.column >= 1


EXPRESSION_ALPHABET = st.sampled_from(
    list("xy12.e+-*/^()=, ") + ["**", "deg", "rad", "pi", "sin", "atan2", "min", "__", "9^9"]
)


@settings(max_examples=500, deadline=None)
@given(st.lists(EXPRESSION_ALPHABET, max_size=30).map("".join))
def test_expressionish_text_raises_only_expression_errors(text: str) -> None:
    for parse in (parse_expression, parse_equation):
        try:
            parse(text)
        except ExpressionError:
            pass

"""The safe expression language of linkc, parsed by a lark LALR grammar straight into sympy.

Syntax: numbers (``2``, ``1.5``, ``1e-3``; decimals become exact rationals), names
``[A-Za-z_][A-Za-z0-9_]*`` without ``__``, ``+ - * / ^ **`` (``^`` and ``**`` are both the
right-associative power; unary minus binds looser than power, so ``-x^2 = -(x^2)``),
parentheses, the functions ``sin cos tan asin acos atan atan2 sqrt exp log abs min max``, the
constant ``pi`` and the unit suffixes ``deg`` and ``rad`` on numbers and parenthesised groups
(``30deg``, ``-45 deg``, ``(pi/6)rad``). Angles are radians inside linkc: ``deg`` multiplies
by ``pi/180`` exactly, ``rad`` by 1.

User text is never evaluated: no ``eval``, ``sympify`` or ``parse_expr``; only the grammar
below builds sympy objects, and limits on length, nesting and power sizes are checked before
or while parsing so that nothing can hang. Every error is an :class:`ExpressionError` located
at the column inside the expression, shifted onto the file position given by the caller.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache, partial
from typing import Any

import sympy
from lark import Lark, Token, UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from linkc.errors import ExpressionError, Location

MAX_LENGTH = 2000
MAX_DEPTH = 50
MAX_DIGITS = 40
MAX_EXPONENT = 1000
MAX_POWER_DIGITS = 300
MAX_LITERAL_EXPONENT = 300  # e-notation: 1e300 at most
MAX_DENOMINATOR = 1000  # numeric powers take exponents p/q with q at most this
_LARGEST = 10**MAX_POWER_DIGITS  # no exact number beyond this (numerator or denominator)

_FUNCTIONS: dict[str, tuple[Callable[..., Any], int, int | None]] = {
    # linkc name: (sympy builder, minimum arguments, maximum arguments or None)
    "sin": (sympy.sin, 1, 1),
    "cos": (sympy.cos, 1, 1),
    "tan": (sympy.tan, 1, 1),
    "asin": (sympy.asin, 1, 1),
    "acos": (sympy.acos, 1, 1),
    "atan": (sympy.atan, 1, 1),
    "atan2": (sympy.atan2, 2, 2),
    "sqrt": (sympy.sqrt, 1, 1),
    "exp": (sympy.exp, 1, 1),
    "log": (sympy.log, 1, 1),
    "abs": (lambda arg: _abs(arg), 1, 1),
    "min": (lambda *args: _lattice(sympy.Min, args), 2, None),
    "max": (lambda *args: _lattice(sympy.Max, args), 2, None),
}
MAX_LATTICE_ARGUMENTS = 8  # min/max: sympy's later work on them grows quadratically


def _abs(arg: Any) -> Any:
    """``Abs``; symbolic arguments stay unevaluated, because sympy's simplification of nested
    ``Abs`` queries assumptions exponentially (48 nested levels take seconds)."""
    if arg.is_number:
        return sympy.Abs(arg)
    return sympy.Abs(arg, evaluate=False)


class _TooManyArguments(Exception):
    """Raised by :func:`_lattice`; turned into a located error by the parser."""


def _lattice(kind: type, args: tuple[Any, ...]) -> Any:
    """``Min``/``Max`` without sympy's simplification, which is quadratic in assumption queries
    (``Max`` of 400 symbols takes minutes). Nested calls of the same kind are flattened,
    repeated arguments dropped and numeric arguments reduced to one; numbers give a number.
    """
    flat: list[Any] = []
    for arg in args:
        flat.extend(arg.args if isinstance(arg, kind) else (arg,))
    if len(flat) > MAX_LATTICE_ARGUMENTS:
        raise _TooManyArguments()
    numbers = [a for a in flat if a.is_number]
    if numbers:
        pick = max if kind is sympy.Max else min
        best = pick(numbers, key=lambda a: float(a.evalf(30)))
        flat = [a for a in flat if not a.is_number] + [best]
    unique: list[Any] = []
    for arg in flat:
        if arg not in unique:
            unique.append(arg)
    if len(unique) == 1:
        return unique[0]
    return kind(*unique, evaluate=False)


FUNCTION_NAMES: frozenset[str] = frozenset(_FUNCTIONS)
RESERVED_NAMES: frozenset[str] = frozenset({*_FUNCTIONS, "pi", "deg", "rad"})
NAME_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

_GRAMMAR = r"""
?start: sum
?sum: product
    | sum PLUS product    -> add
    | sum MINUS product   -> sub
?product: unary
    | product STAR unary  -> mul
    | product SLASH unary -> div
?unary: power
    | MINUS unary         -> neg
    | PLUS unary          -> pos
?power: postfix
    | postfix POW unary   -> pow
?postfix: atom
    | NUMBER UNIT         -> number_unit
    | LPAR sum RPAR UNIT  -> group_unit
?atom: NUMBER             -> number
    | NAME                -> name
    | PI                  -> pi
    | LPAR sum RPAR       -> group
    | NAME LPAR [args] RPAR -> call
args: sum (COMMA sum)*

UNIT: /(deg|rad)(?![A-Za-z0-9_])/
PI: "pi"
NAME: /[A-Za-z_][A-Za-z0-9_]*/
NUMBER: /([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?/
POW: "^" | "**"
PLUS: "+"
MINUS: "-"
STAR: "*"
SLASH: "/"
LPAR: "("
RPAR: ")"
COMMA: ","
%ignore /[ \t\r\n]+/
"""

_TOKEN_WORDS = {
    "PLUS": "'+'",
    "MINUS": "'-'",
    "STAR": "'*'",
    "SLASH": "'/'",
    "POW": "'^'",
    "LPAR": "'('",
    "RPAR": "')'",
    "COMMA": "','",
    "NUMBER": "a number",
    "NAME": "a name",
    "PI": "'pi'",
    "UNIT": "a unit",
}


def as_expr(value: Any) -> sympy.Expr:
    """A sympy object as an expression; ints and floats become exact numbers.

    The one conversion linkc uses internally instead of ``sympy.sympify``, which would parse
    a string: text is refused here (user text goes through :func:`parse_expression`).
    """
    if isinstance(value, sympy.Basic | sympy.MatrixBase):
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"as_expr takes sympy objects or numbers, not {type(value).__name__}")
    return sympy.Integer(value) if isinstance(value, int) else sympy.Float(value)


@cache
def symbol(name: str) -> sympy.Symbol:
    """The real sympy symbol of a linkc name (cached, so equal names give the same object)."""
    return sympy.Symbol(name, real=True)


def parse_expression_naming(text: str, location: Location | None,
                            names: Iterable[str]) -> sympy.Expr:
    """:func:`parse_expression` where the dotted names among ``names`` (the variables and
    parameters of attached instances, ``qa.w``), which the syntax has no place for, may be
    written too: each is read as a plain identifier and put back after parsing."""
    dotted = sorted((n for n in names if "." in n), key=len, reverse=True)  # qa.w1 first
    taken = set(names)
    back: dict[sympy.Symbol, sympy.Symbol] = {}
    for name in dotted:
        pattern = re.compile(rf"(?<![A-Za-z0-9_.]){re.escape(name)}(?![A-Za-z0-9_.])")
        if pattern.search(text):
            alias = f"_q{len(back)}"
            while alias in taken or alias in text:
                alias += "_"
            text = pattern.sub(alias, text)
            back[symbol(alias)] = symbol(name)
    expr = parse_expression(text, location)
    return expr.xreplace(back) if back else expr


def parse_expression(text: str | int | float, location: Location | None = None) -> sympy.Expr:
    """Parse a linkc expression (or a YAML number) into a sympy expression.

    ``location`` is where the expression's first character sits in the file; error columns
    are added to it. Raises :class:`ExpressionError`.
    """
    base = location if location is not None else Location("<expression>", 1, 1)
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise ExpressionError(f"expected an expression, got {_describe(text)}", base)
    if isinstance(text, int):
        if abs(text) >= 10**MAX_DIGITS:
            raise ExpressionError(f"number too long (more than {MAX_DIGITS} digits)", base)
        return sympy.Integer(text)
    if isinstance(text, float):
        if not math.isfinite(text):
            raise ExpressionError(f"number must be finite, not {text!r}", base)
        magnitude = _number_from_text(repr(abs(text)), base, 0)
        return -magnitude if text < 0 else magnitude
    return _Parser(text, base).parse_all()


def parse_equation(text: str, location: Location | None = None) -> sympy.Expr:
    """Parse ``"lhs = rhs"`` (or ``"lhs == rhs"``) into ``lhs - rhs``."""
    base = location if location is not None else Location("<expression>", 1, 1)
    if not isinstance(text, str):
        raise ExpressionError(f"expected an equation 'lhs = rhs', got {_describe(text)}", base)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(_length_message(len(text)), base)
    first = text.find("=")
    if first < 0:
        raise ExpressionError("expected an equation 'lhs = rhs' (no '=' found)", base)
    width = 2 if text.startswith("==", first) else 1
    second = text.find("=", first + width)
    if second >= 0:
        raise ExpressionError("an equation has exactly one '='", base.shifted(second))
    lhs = _Parser(text[:first], base, side="left-hand side").parse_all()
    rhs = _Parser(text[first + width :], base, offset=first + width, side="right-hand side")
    return lhs - rhs.parse_all()


def free_names(expr: sympy.Expr) -> set[str]:
    """Names of the free symbols of ``expr``."""
    return {s.name for s in expr.free_symbols}


def evaluate(
    expr: sympy.Expr, values: Mapping[str, float], location: Location | None = None
) -> float:
    """Numeric value of ``expr`` with ``values`` for its names (radians, model lengths).

    Raises :class:`ExpressionError` naming the names that have no value, or when the value is
    not a finite real number.
    """
    where = location if location is not None else Location()
    try:
        names = free_names(expr)
    except AttributeError:
        raise ExpressionError(f"not an expression: {expr!r}", where) from None
    missing = sorted(names - set(values))
    if missing:
        shown = ", ".join(f"'{n}'" for n in missing)
        raise ExpressionError(f"no value for {shown}", where)
    substitution: dict[Any, sympy.Float] = {}
    for free in sorted(expr.free_symbols, key=lambda s: s.name):
        try:
            number = float(values[free.name])
        except (TypeError, ValueError):
            raise ExpressionError(f"value of '{free.name}' is not a number", where) from None
        substitution[free] = sympy.Float(number)
    try:
        result = expr.xreplace(substitution).evalf(30)
        real, imag = (float(part) for part in result.as_real_imag())
    except RecursionError:
        raise ExpressionError("expression too deeply nested to evaluate", where) from None
    except Exception:  # noqa: BLE001 - sympy raises many kinds on extreme values
        raise ExpressionError("expression has no numeric value", where) from None
    if math.isnan(real) or math.isnan(imag) or result.has(sympy.zoo, sympy.nan):
        raise ExpressionError("expression is undefined here (division by zero?)", where)
    if abs(imag) > 1e-12 * max(1.0, abs(real)):
        raise ExpressionError("expression has no real value here", where)
    if not math.isfinite(real):
        raise ExpressionError("expression value is not finite", where)
    return real


# -- printing -------------------------------------------------------------------------------
#
# The printer follows the grammar above level by level: a sum's terms are products, a
# product's factors are powers or atoms (a sign is written once, in front of the product; a
# denominator of more than one factor is parenthesised), a power's base is an atom and its
# exponent a power or an atom without a sign. Everything else is parenthesised, so the parser
# reads the text back as the same tree. The tree printed is the *evaluated* one: an
# unevaluated sympy tree (``Mul(-1, -l2, evaluate=False)``) is rebuilt by sympy's own
# constructors first, which is what the parser does with the text anyway.

_ADD, _MUL, _NEG, _POW, _ATOM = 10, 20, 25, 30, 40
_PRINT_NAMES: dict[str, str] = {
    "sin": "sin",
    "cos": "cos",
    "tan": "tan",
    "asin": "asin",
    "acos": "acos",
    "atan": "atan",
    "atan2": "atan2",
    "exp": "exp",
    "log": "log",
    "Abs": "abs",
    "Min": "min",
    "Max": "max",
}


def to_text(expr: sympy.Expr | int | float) -> str:
    """``expr`` in linkc syntax, read back by :func:`parse_expression` as the same expression.

    ``parse_expression(to_text(e)) == e`` for evaluated sympy expressions of the language
    without floats; floats are written with ``repr`` (the shortest text of the same double,
    which the parser reads as that decimal, exactly). Unevaluated trees are evaluated first.
    Names are written as they are (the qualified names of attached instances, such as
    ``piston1.p1``, do not parse). Raises :class:`ExpressionError` for what the language
    cannot write (``I``, ``oo``, ``zoo``, unknown functions, floats beyond 1e300).
    """
    return _print(canonical(as_expr(expr)))[0]


def evaluated_text(expr: sympy.Expr) -> str:
    """:func:`to_text` of an expression already evaluated (built by sympy's evaluating
    constructors or by :func:`canonical`), without rebuilding it first."""
    return _print(expr)[0]


def canonical(expr: sympy.Expr) -> sympy.Expr:
    """``expr`` rebuilt bottom-up by sympy's evaluating constructors (``abs``, ``min`` and
    ``max`` as the parser builds them): the tree the parser makes of its printed text."""
    memo = _CANONICAL

    def rebuild(node: Any) -> Any:
        if not node.args or isinstance(node, sympy.Rational | sympy.Float):
            return node
        known = memo.get(node)
        if known is not None:
            return known
        result = rebuilt_node(node, [rebuild(arg) for arg in node.args])
        if len(memo) >= _PRINTED_LIMIT:
            memo.clear()
        memo[node] = result
        return result

    with sympy.evaluate(True):
        return rebuild(expr)


_CANONICAL: dict[Any, Any] = {}  # trees already rebuilt (the result of an expression only)


def rebuilt_node(node: sympy.Basic, args: Sequence[Any]) -> Any:
    """``node``'s kind built (evaluated) from new ``args``, as the parser builds it from the
    node's text: ``-X`` by negation (sympy keeps ``Mul(-1, (1/2)**x)`` so, while its ``Mul``
    constructor makes ``-2**(-x)``), ``abs``, ``min`` and ``max`` by the parser's builders."""
    if isinstance(node, sympy.Mul) and len(args) == 2 and args[0] is sympy.S.NegativeOne:
        return -args[1]
    if isinstance(node, sympy.Abs):
        return _abs(args[0])
    if isinstance(node, sympy.Min | sympy.Max):
        try:
            return _lattice(type(node), tuple(args))
        except _TooManyArguments:
            return type(node)(*args, evaluate=False)
    return node.func(*args)


_PRINTED: dict[Any, tuple[str, int]] = {}  # texts of sums and products already printed
_PRINTED_LIMIT = 50000


def _print(expr: Any) -> tuple[str, int]:
    """Text of ``expr`` and the precedence of its outermost operator."""
    if isinstance(expr, sympy.Add | sympy.Mul):
        known = _PRINTED.get(expr)
        if known is None:
            known = _print_add(expr) if isinstance(expr, sympy.Add) else _print_mul(expr)
            if len(_PRINTED) >= _PRINTED_LIMIT:
                _PRINTED.clear()
            _PRINTED[expr] = known
        return known
    if isinstance(expr, sympy.Number):
        return _print_number(expr)
    if isinstance(expr, sympy.Symbol):
        # written as it is: the names of attached instances (``piston1.p1``) are not names
        # of the language, and their texts do not parse
        return expr.name, _ATOM
    if expr is sympy.pi:
        return "pi", _ATOM
    if expr is sympy.E:
        return "exp(1)", _ATOM
    if isinstance(expr, sympy.Pow):
        return _print_pow(expr)
    if isinstance(expr, sympy.cot):
        return _print_cot(expr.args[0])
    if isinstance(expr, sympy.Function | sympy.Min | sympy.Max):
        name = _PRINT_NAMES.get(type(expr).__name__)
        if name is not None:
            arguments = expr.args
            if name in ("min", "max"):
                arguments = tuple(sorted(arguments, key=sympy.default_sort_key))
            return f"{name}({', '.join(_print(a)[0] for a in arguments)})", _ATOM
    raise ExpressionError(f"cannot write {expr} as a linkc expression")


def _print_number(expr: sympy.Number) -> tuple[str, int]:
    """A number: integers (long ones in Horner form), ``p/q``, floats by ``repr``."""
    if isinstance(expr, sympy.Integer):
        value = int(expr)
        text, precedence = _print_natural(abs(value))
        if value < 0:
            return "-" + (text if precedence >= _MUL else f"({text})"), _NEG
        return text, precedence
    if isinstance(expr, sympy.Rational):
        top, top_precedence = _print_natural(abs(int(expr.p)))
        bottom, bottom_precedence = _print_natural(int(expr.q))
        top = top if top_precedence > _ADD else f"({top})"
        bottom = bottom if bottom_precedence > _MUL else f"({bottom})"
        text = f"{top}/{bottom}"
        return ("-" + text, _NEG) if expr < 0 else (text, _MUL)
    if isinstance(expr, sympy.Float):
        value = float(expr)
        if not math.isfinite(value):
            raise ExpressionError(f"cannot write {value!r} as a linkc expression")
        if value == 0:
            return "0.0", _ATOM
        text = repr(abs(value))
        mantissa, _, exponent = text.partition("e")
        digits = mantissa.replace(".", "").lstrip("0")
        if exponent and (
            abs(int(exponent)) > MAX_LITERAL_EXPONENT
            or abs(int(exponent)) + len(digits) > MAX_POWER_DIGITS
        ):
            raise ExpressionError(f"cannot write {value!r}: beyond the numbers of linkc")
        return ("-" + text, _NEG) if value < 0 else (text, _ATOM)
    raise ExpressionError(f"cannot write {expr} as a linkc expression")


def _print_cot(angle: Any) -> tuple[str, int]:
    """``cot``, which sympy makes of a tan shifted by pi/2 (``tan(x - 30deg)`` is
    ``-cot(x + pi/3)``), as the tan that sympy turns back into the same cot: ``tan(pi/2 - u)``
    when ``u`` has no multiple of pi, else ``-tan(u - pi/2)`` (sympy's cot(u) has pi/2 peeled
    off ``u``, leaving ``c*pi`` with ``0 <= c < 1/2``, and peels it off ``u - pi/2`` again)."""
    if not angle.has(sympy.pi):
        return f"tan({_print(sympy.pi / 2 - angle)[0]})", _ATOM
    return f"-tan({_print(angle - sympy.pi / 2)[0]})", _NEG


def _print_natural(value: int) -> tuple[str, int]:
    """A natural number; beyond the literal limit of 40 digits in Horner form over 10^40
    (``(d1*10^40 + d2)*10^40 + d3``, groups of zeros left out)."""
    digits = str(value)
    if len(digits) <= MAX_DIGITS:
        return digits, _ATOM
    head = len(digits) % MAX_DIGITS or MAX_DIGITS
    text, precedence = digits[:head], _ATOM
    for start in range(head, len(digits), MAX_DIGITS):
        group = digits[start : start + MAX_DIGITS].lstrip("0")
        text = (text if precedence >= _MUL else f"({text})") + f"*10^{MAX_DIGITS}"
        precedence = _MUL
        if group:
            text, precedence = f"{text} + {group}", _ADD
    return text, precedence


def _wrap(expr: Any, least: int, signed: bool = False) -> str:
    """Text of ``expr``, parenthesised unless its precedence is at least ``least`` and (unless
    ``signed``, for a leading term) it does not begin with a sign: no ``a*-b``, no ``a - -b``."""
    text, precedence = _print(expr)
    if precedence >= least and (signed or not text.startswith("-")):
        return text
    return f"({text})"


def _is_negative(term: Any) -> bool:
    """Whether ``term`` is written with a leading minus (a negative number or coefficient)."""
    if isinstance(term, sympy.Number):
        return bool(term < 0)
    if isinstance(term, sympy.Mul):
        coefficient = term.args[0]
        return isinstance(coefficient, sympy.Number) and bool(coefficient < 0)
    return False


def _print_add(expr: sympy.Add) -> tuple[str, int]:
    parts: list[str] = []
    for term in expr.as_ordered_terms():
        if not parts:  # the first term carries its own sign
            parts.append(_wrap(term, _MUL, signed=True))
            continue
        sign = "-" if _is_negative(term) else "+"
        text, precedence = _print(_negated(term) if sign == "-" else term)
        if precedence == _NEG:  # only a cot written as -tan(...): its sign joins this one
            sign, text = ("+" if sign == "-" else "-"), text[1:]
        elif precedence < _MUL:
            text = f"({text})"
        parts.append(f" {sign} {text}")
    return "".join(parts), _ADD


def _negated(term: Any) -> Any:
    """``-term`` for a negative number or product (its coefficient negated, nothing else)."""
    if isinstance(term, sympy.Number):
        return -term
    coefficient, *rest = term.args
    if coefficient == -1:
        return rest[0] if len(rest) == 1 else sympy.Mul._from_args(rest)
    return sympy.Mul._from_args((-coefficient, *rest))


def _print_mul(expr: sympy.Mul) -> tuple[str, int]:
    # a cot of an angle with pi in it is written -tan(u - pi/2): its sign joins the product's
    shifted = [f for f in expr.args if isinstance(f, sympy.cot) and f.args[0].has(sympy.pi)]
    negative = _is_negative(expr) != (len(shifted) % 2 == 1)
    positive = _negated(expr) if _is_negative(expr) else expr
    if not isinstance(positive, sympy.Mul):
        if shifted:  # -cot(u) itself
            return f"tan({_print(positive.args[0] - sympy.pi / 2)[0]})", _ATOM
        return "-" + _wrap(positive, _MUL), _NEG
    numerator, denominator = _numerator(positive), _denominator(positive)
    if negative and numerator and isinstance(numerator[0], sympy.Add):
        # the parser binds '-' to the first factor, and -(a + b) is distributed there: a
        # factor that is not a sum goes first (-c*(a + b)), or the whole product is grouped
        plain = next((f for f in numerator if not isinstance(f, sympy.Add)), None)
        if plain is not None:
            numerator = [plain, *(f for f in numerator if f is not plain)]
    texts = [
        f"tan({_print(f.args[0] - sympy.pi / 2)[0]})" if f in shifted
        # a long integer (d*10^40) needs no parentheses in a product's numerator
        else _wrap(f, _MUL if f.is_Integer else _POW)
        for f in numerator
    ]
    text = "*".join(texts) or "1"
    if denominator:
        text = f"{text}/{_print_denominator(denominator)}"
    if not negative:
        return text, _MUL
    if numerator and isinstance(numerator[0], sympy.Add):
        text = f"({text})"
    return "-" + text, _NEG


def _print_denominator(denominator: list[Any]) -> str:
    if len(denominator) == 1:
        return _wrap(denominator[0], _POW)
    if len(denominator) == 2 and denominator[0].is_Number and denominator[1].is_Add:
        # not /(2*(a + b)): the parser distributes a number over a sum, 2*(a + b) = 2*a + 2*b
        return f"{_wrap(denominator[1], _POW)}/{_wrap(denominator[0], _POW)}"
    return "(" + "*".join(_wrap(d, _POW) for d in denominator) + ")"


def _numerator(expr: sympy.Mul) -> list[Any]:
    """Factors written before the '/' of a product with a positive coefficient, in order."""
    coefficient, rest = expr.as_coeff_Mul()
    factors: list[Any] = []
    if coefficient != 1:
        if isinstance(coefficient, sympy.Rational):
            if coefficient.p != 1:
                factors.append(sympy.Integer(coefficient.p))
        else:
            factors.append(coefficient)
    factors.extend(f for f in rest.as_ordered_factors() if not _in_denominator(f))
    return factors


def _denominator(expr: sympy.Mul) -> list[Any]:
    """Factors written after the '/' (positive powers), in order."""
    coefficient, rest = expr.as_coeff_Mul()
    factors: list[Any] = []
    if isinstance(coefficient, sympy.Rational) and coefficient.q != 1:
        factors.append(sympy.Integer(coefficient.q))
    factors.extend(
        sympy.Pow(f.base, -f.exp) for f in rest.as_ordered_factors() if _in_denominator(f)
    )
    return factors


def _in_denominator(factor: Any) -> bool:
    return (
        isinstance(factor, sympy.Pow)
        and isinstance(factor.exp, sympy.Rational)
        and bool(factor.exp.is_negative)
    )


def _print_pow(expr: sympy.Pow) -> tuple[str, int]:
    base, exponent = expr.base, expr.exp
    if exponent == sympy.Rational(1, 2):
        return f"sqrt({_print(base)[0]})", _ATOM
    if isinstance(exponent, sympy.Rational) and exponent.is_negative:
        return "1/" + _wrap(sympy.Pow(base, -exponent), _POW), _MUL
    if isinstance(exponent, sympy.Rational) and exponent.q > MAX_DENOMINATOR:
        return _print_nested_root(base, exponent)
    return f"{_wrap(base, _ATOM)}^{_wrap(exponent, _POW)}", _POW


def _print_nested_root(base: Any, exponent: sympy.Rational) -> tuple[str, int]:
    """``x^(p/q)`` with ``q`` beyond the literal limit (sympy makes ``x^(1/250000)`` of
    ``(x^(1/500))^(1/500)``) as the nested roots that sympy combines back:
    ``(x^(1/500))^(1/500)``, each denominator a divisor of ``q`` within the limit."""
    roots: list[int] = []
    rest = int(exponent.q)
    while rest > MAX_DENOMINATOR:
        divisor = next((d for d in range(MAX_DENOMINATOR, 1, -1) if rest % d == 0), None)
        if divisor is None:  # a prime factor beyond the limit: one literal (it does not parse)
            return f"{_wrap(base, _ATOM)}^({exponent.p}/{exponent.q})", _POW
        roots.append(divisor)
        rest //= divisor
    text = _wrap(base, _ATOM) + f"^(1/{roots[0]})"
    for divisor in roots[1:]:
        text = f"({text})^(1/{divisor})"
    last = sympy.Rational(exponent.p, rest)
    return f"({text})^{_wrap(last, _POW)}", _POW


# -- parsing ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Node:
    """A parsed sub-expression: its sympy value, 0-based start index and nesting depth."""

    value: Any
    start: int
    depth: int = 0


def _describe(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _length_message(length: int) -> str:
    return f"expression too long ({length} characters, limit {MAX_LENGTH})"


def _unit_message(unit: str) -> str:
    return f"unit '{unit}' must follow a number or a parenthesised group, as in 30{unit}"


def _suffix_message(number: str, word: str) -> str:
    """A name written right after a number (``2mm``, ``30degrees``, ``2l``)."""
    return (f"unknown unit '{word}' after {number}: the only units are deg and rad (lengths are "
            f"in the model's units: {{length: ..}}); for a product write {number}*{word}")


def _depth_message() -> str:
    return f"expression too deeply nested (more than {MAX_DEPTH} levels)"


_NUMBER = re.compile(r"([0-9]*)(?:\.([0-9]*))?(?:[eE]([+-]?[0-9]+))?\Z")  # ASCII digits only


def _number_from_text(text: str, base: Location, start: int) -> sympy.Rational:
    """Exact rational value of a numeric literal (``"1.25e-3"``); ``start`` is its index."""
    match = _NUMBER.match(text)
    if match is None or not (match.group(1) or match.group(2)):
        raise ExpressionError(f"invalid number '{text}'", base.shifted(start))
    whole, fraction, exponent = match.group(1), match.group(2) or "", match.group(3)
    digits = (whole + fraction).lstrip("0")
    if len(whole + fraction) > MAX_DIGITS and len(digits) > MAX_DIGITS:
        raise ExpressionError(
            f"number too long (more than {MAX_DIGITS} digits)", base.shifted(start)
        )
    power = -len(fraction)
    if exponent is not None:
        if len(exponent.lstrip("+-").lstrip("0")) > 4 or abs(int(exponent)) > MAX_LITERAL_EXPONENT:
            raise ExpressionError(
                f"exponent of number too large (at most e{MAX_LITERAL_EXPONENT})",
                base.shifted(start),
            )
        power += int(exponent)
    mantissa = int(whole + fraction or "0")
    if power >= 0:
        return sympy.Integer(mantissa * 10**power)
    return sympy.Rational(mantissa, 10**-power)


def _prescan(text: str, base: Location, offset: int) -> None:
    """Checks run before lark: nesting depth of parentheses and dunder names."""
    depth = 0
    for index, char in enumerate(text):
        if char == "(":
            depth += 1
            if depth > MAX_DEPTH:
                raise ExpressionError(_depth_message(), base.shifted(offset + index))
        elif char == ")":
            depth -= 1
    for match in NAME_PATTERN.finditer(text):
        if "__" in match.group(0):
            at = match.start() + match.group(0).index("__")
            raise ExpressionError(
                f"names may not contain '__' (in '{match.group(0)[:40]}')",
                base.shifted(offset + at),
            )


@lru_cache(maxsize=1)
def _lark() -> Lark:
    return Lark(_GRAMMAR, parser="lalr", lexer="contextual", maybe_placeholders=True)


class _Parser:
    """One parse of one expression text (index ``offset`` within the caller's text)."""

    def __init__(self, text: str, base: Location, offset: int = 0, side: str = "") -> None:
        self.text = text
        self.base = base
        self.offset = offset
        self.side = side

    def at(self, index: int) -> Location:
        """File location of 0-based index ``index`` of this text."""
        return self.base.shifted(self.offset + index)

    def error(self, message: str, index: int) -> ExpressionError:
        return ExpressionError(message, self.at(index))

    def parse_all(self) -> sympy.Expr:
        text = self.text
        if len(text) > MAX_LENGTH:
            raise self.error(_length_message(len(text)), 0)
        if not text.strip():
            what = f"empty {self.side}" if self.side else "empty expression"
            raise self.error(what, len(text) - len(text.lstrip()))
        _prescan(text, self.base, self.offset)
        try:
            tree = _lark().parse(text)
        except UnexpectedInput as exc:
            raise self._syntax_error(exc) from None
        node = self._build(tree)
        value = node.value
        if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            raise self.error("expression is undefined (division by zero?)", 0)
        if value.has(sympy.I):
            raise self.error("expression has no real value", 0)
        return value

    # -- syntax errors --------------------------------------------------------------------
    def _syntax_error(self, exc: UnexpectedInput) -> ExpressionError:
        if isinstance(exc, UnexpectedCharacters):
            index = exc.pos_in_stream
            char = self.text[index] if index < len(self.text) else ""
            hint = " (write angles as 30deg)" if char == "\u00b0" else ""
            return self.error(f"unexpected character {char!r}{hint}", index)
        if isinstance(exc, UnexpectedToken):
            token = exc.token
            if token.type == "$END":
                return self.error("unexpected end of expression", len(self.text.rstrip()))
            index = token.start_pos if token.start_pos is not None else 0
            if token.type == "NAME" and index > 0 and self.text[index - 1] in "0123456789.":
                number = re.search(r"[0-9.]+(?:[eE][+-]?[0-9]+)?\Z", self.text[:index])
                return self.error(_suffix_message(number.group() if number else "2", str(token)),
                                  index)
            return self.error(self._token_message(token), index)
        return self.error("invalid expression", 0)  # pragma: no cover - lalr raises the above

    @staticmethod
    def _token_message(token: Token) -> str:
        value = str(token)
        if token.type == "UNIT" or (token.type == "NAME" and value in ("deg", "rad")):
            return _unit_message(value)
        if token.type == "NAME" and value in _FUNCTIONS:
            return f"unexpected function name '{value}'"
        if token.type in ("NAME", "NUMBER"):
            kind = "name" if token.type == "NAME" else "number"
            return f"unexpected {kind} '{value}' (missing operator?)"
        if token.type == "PI":
            return "unexpected 'pi' (missing operator?)"
        return f"unexpected {_TOKEN_WORDS.get(token.type, repr(value))}"

    # -- building sympy -------------------------------------------------------------------
    def _build(self, tree: Any) -> _Node:
        """Post-order walk without recursion (the tree may be long, e.g. many '+' terms).

        Chains of ``+ -`` and of ``* /`` are combined by one ``Add``/``Mul`` each: sympy's
        pairwise ``a + b`` re-sorts the whole sum every time (quadratic in the terms).
        """
        results: dict[int, _Node] = {}
        chains: dict[int, tuple[Any, list[tuple[Token, Any]]]] = {}
        stack: list[tuple[Any, bool]] = [(tree, False)]
        while stack:
            item, expanded = stack.pop()
            if not expanded:
                stack.append((item, True))
                if item.data in _CHAINS:
                    first, links = chains[id(item)] = _chain(item)
                    operands = [first, *(operand for _, operand in links)]
                else:
                    operands = item.children
                for child in operands:
                    if child is not None and not isinstance(child, Token):
                        stack.append((child, False))
                continue
            if id(item) in chains:
                first, links = chains.pop(id(item))
                head = results.pop(id(first))
                pairs = [(op, results.pop(id(right))) for op, right in links]
                build = partial(self._combine, head, pairs)
                where = head.start
            else:
                children = [
                    child if isinstance(child, Token) or child is None else results.pop(id(child))
                    for child in item.children
                ]
                build = partial(getattr(self, "_" + item.data), *children)
                where = _start_of(children)
            results[id(item)] = self._guarded(build, where)
        return results[id(tree)]

    def _guarded(self, build: Callable[[], _Node], where: int) -> _Node:
        """``build()``; any error sympy raises while building (it raises many kinds, even
        AttributeError for some huge arguments) becomes an error located at ``where``."""
        try:
            return build()
        except ExpressionError:
            raise
        except RecursionError:
            raise self.error(_depth_message(), where) from None
        except Exception as exc:  # noqa: BLE001 - the boundary where the model's text is known
            raise self.error(f"cannot evaluate this expression ({type(exc).__name__} in "
                             "sympy; is a number too large?)", where) from None

    def _combine(self, first: _Node, links: list[tuple[Token, _Node]]) -> _Node:
        """``first`` followed by ``(operator, operand)`` links of one precedence level."""
        depth = max([first.depth, *(node.depth for _, node in links)])
        if links[0][0].type in ("PLUS", "MINUS"):
            terms = [first.value]
            terms += [node.value if op.type == "PLUS" else -node.value for op, node in links]
            return _Node(sympy.Add(*terms), first.start, depth)
        factors = [first.value]
        for op, node in links:
            if op.type == "STAR":
                factors.append(node.value)
            elif node.value == 0:
                raise self.error("division by zero", op.start_pos)
            else:
                factors.append(sympy.Pow(node.value, -1))
        value = sympy.Mul(*factors)
        self._check_size(value, links[0][0].start_pos)
        self._check_defined(value, links[0][0].start_pos)
        return _Node(value, first.start, depth)

    def _guard(self, node: _Node) -> _Node:
        if node.depth > MAX_DEPTH:
            raise self.error(_depth_message(), node.start)
        return node

    def _number(self, token: Token) -> _Node:
        return _Node(
            _number_from_text(str(token), self.base, self.offset + token.start_pos), token.start_pos
        )

    def _name(self, token: Token) -> _Node:
        name = str(token)
        if name in _FUNCTIONS:
            raise self.error(f"'{name}' is a function; call it as {name}(...)", token.start_pos)
        if name in ("deg", "rad"):
            raise self.error(_unit_message(name), token.start_pos)
        if name == "pi":  # pragma: no cover - the lexer makes it the constant
            return _Node(sympy.pi, token.start_pos)
        return _Node(symbol(name), token.start_pos)

    def _pi(self, token: Token) -> _Node:
        return _Node(sympy.pi, token.start_pos)

    def _group(self, lpar: Token, inner: _Node, rpar: Token) -> _Node:
        return self._guard(_Node(inner.value, lpar.start_pos, inner.depth + 1))

    def _unit(self, value: Any, unit: Token) -> Any:
        return value * sympy.pi / 180 if str(unit) == "deg" else value

    def _number_unit(self, token: Token, unit: Token) -> _Node:
        number = self._number(token)
        return _Node(self._unit(number.value, unit), number.start)

    def _group_unit(self, lpar: Token, inner: _Node, rpar: Token, unit: Token) -> _Node:
        group = self._group(lpar, inner, rpar)
        return _Node(self._unit(group.value, unit), group.start, group.depth)

    def _args(self, *items: Any) -> list[_Node]:
        return [item for item in items if isinstance(item, _Node)]

    def _call(self, name: Token, lpar: Token, args: list[_Node] | None, rpar: Token) -> _Node:
        fname = str(name)
        start = name.start_pos
        if fname not in _FUNCTIONS:
            if fname in ("pi", "deg", "rad"):
                raise self.error(f"'{fname}' is not a function", start)
            raise self.error(f"unknown function '{fname}'", start)
        builder, least, most = _FUNCTIONS[fname]
        arguments = args or []
        count = len(arguments)
        if count < least or (most is not None and count > most):
            if most is None:
                wanted = f"at least {least} arguments"
            else:
                wanted = f"{least} argument" + ("s" if least != 1 else "")
            raise self.error(f"{fname}() takes {wanted}, got {count}", start)
        depth = max(a.depth for a in arguments) + 1 if arguments else 1
        self._guard(_Node(None, start, depth))
        try:
            value = builder(*(a.value for a in arguments))
        except _TooManyArguments:
            raise self.error(
                f"{fname}() takes at most {MAX_LATTICE_ARGUMENTS} values"
                " (counting those of nested calls)",
                start,
            ) from None
        self._check_defined(value, start)
        return _Node(value, start, depth)

    def _check_defined(self, value: Any, index: int) -> None:
        if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            raise self.error("expression is undefined here (division by zero?)", index)
        if value.has(sympy.I) or (
            not isinstance(value, sympy.Number) and value.is_number and value.is_real is False
        ):
            raise self.error("expression has no real value here", index)

    def _check_size(self, value: Any, index: int) -> None:
        """Refuse numbers beyond 10^300 and powers beyond 1000 that an operation just made.

        Only multiplication, division and powers make numbers grow; they create new numbers
        only in the top two levels of their result (coefficients, distributed terms, combined
        exponents), so a shallow scan is enough.
        """
        items = [value]
        if isinstance(value, sympy.Add | sympy.Mul):
            for arg in value.args:
                items.append(arg)
                if isinstance(arg, sympy.Mul | sympy.Pow):
                    items.extend(arg.args)
        elif isinstance(value, sympy.Pow):
            items.extend(value.args)
        for item in items:
            if isinstance(item, sympy.Rational):
                if max(abs(int(item.p)), int(item.q)) > _LARGEST:
                    raise self.error(
                        f"number too large (more than {MAX_POWER_DIGITS} digits)", index
                    )
            elif isinstance(item, sympy.Pow) and isinstance(item.exp, sympy.Number):
                if abs(item.exp) > MAX_EXPONENT:
                    raise self.error(f"exponent too large (at most {MAX_EXPONENT})", index)

    def _neg(self, op: Token, operand: _Node) -> _Node:
        return _Node(-operand.value, op.start_pos, operand.depth)

    def _pos(self, op: Token, operand: _Node) -> _Node:
        return _Node(operand.value, op.start_pos, operand.depth)

    def _pow(self, base: _Node, op: Token, exponent: _Node) -> _Node:
        node = self._guard(_Node(None, base.start, max(base.depth, exponent.depth + 1)))
        b, e = base.value, exponent.value
        where = op.start_pos
        if isinstance(e, sympy.Number):
            if abs(e) > MAX_EXPONENT:
                raise self.error(f"exponent too large (at most {MAX_EXPONENT})", where)
            if isinstance(e, sympy.Rational) and e.q > MAX_DENOMINATOR:
                raise self.error("exponent must be a simple fraction", where)
            if isinstance(b, sympy.Number) and b != 0:
                magnitude = abs(float(e)) * abs(_log10(b))
                if magnitude > MAX_POWER_DIGITS:
                    raise self.error(
                        f"power too large (more than {MAX_POWER_DIGITS} digits)", where
                    )
            if b == 0 and e < 0:
                raise self.error("division by zero (0 to a negative power)", where)
        elif isinstance(b, sympy.Number) and e.is_number:
            # a numeric base to a numeric but non-rational power (such as 2^pi) stays symbolic;
            # keep its size sane all the same
            try:
                size = abs(float(e.evalf(15))) * abs(_log10(b)) if b != 0 else 0.0
            except (TypeError, ValueError):
                size = math.inf
            if size > MAX_POWER_DIGITS:
                raise self.error(f"power too large (more than {MAX_POWER_DIGITS} digits)", where)
        value = b**e
        self._check_defined(value, where)
        self._check_size(value, where)
        return _Node(value, node.start, node.depth)


def _start_of(children: list[Any]) -> int:
    """Index in the text of the first token or node among ``children``."""
    for child in children:
        if isinstance(child, Token) and child.start_pos is not None:
            return int(child.start_pos)
        if isinstance(child, _Node):
            return child.start
    return 0


_CHAINS = frozenset({"add", "sub", "mul", "div"})
_SAME_LEVEL = {"add": "sum", "sub": "sum", "mul": "product", "div": "product"}


def _chain(tree: Any) -> tuple[Any, list[tuple[Token, Any]]]:
    """The left spine of a ``+ -`` (or ``* /``) chain: first operand and (operator, operand)."""
    level = _SAME_LEVEL[tree.data]
    links: list[tuple[Token, Any]] = []
    node = tree
    while not isinstance(node, Token) and _SAME_LEVEL.get(node.data) == level:
        left, op, right = node.children
        links.append((op, right))
        node = left
    links.reverse()
    return node, links


def _log10(number: sympy.Number) -> float:
    """log10 of |number| for an exact sympy rational (no overflow for big integers)."""
    if isinstance(number, sympy.Rational):
        p, q = abs(int(number.p)), int(number.q)
        return _int_log10(p) - _int_log10(q)
    return math.log10(abs(float(number)))


def _int_log10(n: int) -> float:
    if n.bit_length() < 1000:
        return math.log10(n)
    return (n.bit_length() - 1) * math.log10(2)


def syntax_tree(text: str) -> Any | None:
    """The lark parse tree of ``text`` (rules named as in the grammar: ``add``, ``mul``,
    ``number_unit``, ``call``, ...), or None when it does not parse (parse it with
    :func:`parse_expression` for the located error)."""
    if not isinstance(text, str) or len(text) > MAX_LENGTH or not text.strip():
        return None
    try:
        return _lark().parse(text)
    except UnexpectedInput:
        return None

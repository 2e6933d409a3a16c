"""Template equations of the closed-form solver (manual chapter 6, "Base template equations").

A :class:`Template` is one or two pattern equations ``expr = 0`` in placeholder *variables*
(angles ``t, t1, t2`` or a length ``t``) and placeholder *parameters* (``a, b, c, d``: anything
free of unknowns), with its solution branches (ordered assignments; a later one may use an
earlier variable) and the conditions for a real solution (``expr >= 0``) and for a
non-degenerate one (``expr != 0``). Patterns are matched through their normal form
(:mod:`linkc.symbolic.normal_form`): a pattern coefficient must be ``k * parameter`` or a number.
Parameters listed as ``optional`` are additive terms that may be absent (Mathematica's ``$c_.``).

The base templates T1-T9 and T12 follow the manual's table; solutions use ``atan2`` throughout
(ALGORITHMS.md "Closed form").
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import sympy as sp

from linkc.errors import ExpressionError, Location, SchemaError

from .normal_form import Monomial, NotPolynomial, detect_angles, normal_form, polynomial_equation


@dataclass(frozen=True)
class PatternTerm:
    """A pattern coefficient ``factor * parameter`` (``parameter`` None: the number ``factor``)."""

    parameter: sp.Symbol | None
    factor: sp.Expr


@dataclass(frozen=True, eq=False)
class PatternEquation:
    """One pattern equation in normal form over the template's placeholder variables."""

    terms: dict[Monomial, PatternTerm]
    optional: frozenset[Monomial]
    variables: tuple[sp.Symbol, ...]


@dataclass(frozen=True, eq=False)
class Template:
    """A template equation (system) with solution branches and conditions."""

    name: str
    equations: tuple[sp.Expr, ...]
    variables: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]
    solutions: tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], ...]
    real_conditions: tuple[sp.Expr, ...] = ()
    nonzero_conditions: tuple[sp.Expr, ...] = ()
    optional: tuple[sp.Symbol, ...] = ()
    location: Location = field(default_factory=Location)
    same_magnitude: tuple[tuple[sp.Symbol, sp.Symbol], ...] = ()

    @cached_property
    def angle_variables(self) -> tuple[sp.Symbol, ...]:
        """Variables occurring inside sin/cos (the others are lengths)."""
        found = set(detect_angles(self.equations))
        return tuple(v for v in self.variables if v in found)

    @cached_property
    def patterns(self) -> tuple[PatternEquation, ...]:
        """The pattern equations in normal form (computed once)."""
        return tuple(self._pattern(eq) for eq in self.equations)

    def _pattern(self, eq: sp.Expr) -> PatternEquation:
        angles = self.angle_variables
        lengths = tuple(v for v in self.variables if v not in angles)
        try:
            poly = polynomial_equation(eq, angles, lengths)
        except NotPolynomial as exc:
            raise SchemaError(f"template {self.name}: {exc}", self.location) from None
        nf = normal_form(poly, self.variables)
        params = set(self.parameters)
        terms: dict[Monomial, PatternTerm] = {}
        optional: set[Monomial] = set()
        for mono, coef in nf.monomials.items():
            factor, rest = coef.as_coeff_Mul()
            if rest == 1:
                terms[mono] = PatternTerm(None, factor)
            elif rest in params:
                terms[mono] = PatternTerm(rest, factor)
                if rest in self.optional:
                    optional.add(mono)
            else:
                raise SchemaError(
                    f"template {self.name}: coefficient {coef} of the pattern must be a number "
                    "times one parameter",
                    self.location,
                )
        used = [v for v in self.variables if v in nf.involved]
        return PatternEquation(terms, frozenset(optional), tuple(used))


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


a, b, c, d, e, f = (_sym(n) for n in "abcdef")
t, t1, t2 = _sym("t"), _sym("t1"), _sym("t2")
_sin, _cos, _atan2, _sqrt = sp.sin, sp.cos, sp.atan2, sp.sqrt


def _pm(make) -> tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], ...]:
    """Two branches from ``make(sign)`` with sign = +1 then -1."""
    return tuple(tuple(make(sgn)) for sgn in (1, -1))


def _two_link(sign: int, flip: int) -> list[tuple[sp.Symbol, sp.Expr]]:
    """T7 (flip=+1) / T8 (flip=-1): law of cosines for t2, then t1."""
    k = (c**2 + d**2 - a**2 - b**2) / (2 * a * b)
    rel = _atan2(sign * _sqrt(1 - k**2), k)  # t1 +- t2 relative angle
    return [
        (t2, flip * rel),
        (t1, _atan2(-d, -c) - _atan2(flip * b * _sin(t2), a + b * _cos(t2))),
    ]


def _sum_of_squares_t1(sign: int) -> sp.Expr:
    """t1 of T4/T9 from (c + a cos t1)^2 + (d + e sin t1)^2 = b^2 (a^2 = e^2), solved as T3:
    2ac cos t1 + 2ed sin t1 + (a^2 + c^2 + d^2 - b^2) = 0."""
    big_c = a**2 + c**2 + d**2 - b**2
    return _atan2(e * d, a * c) + _atan2(sign * _sqrt(4 * a**2 * (c**2 + d**2) - big_c**2), -big_c)


def base_templates() -> tuple[Template, ...]:
    """T1-T9 and T12 of the manual's table, in that order.

    T4, T6 and T9 carry the coefficients of their second equation as ``e`` (for the manual's
    ``a``) and ``f`` (for ``b``) with ``e^2 = a^2``, ``f^2 = b^2``: the manual's form is the
    case e = a, f = b, and the solutions hold for either sign (PUMA 560's arm equations have
    f = -b). Every two-equation template also matches with either equation negated.
    """
    s_ab = -a / b
    big_c = a**2 + c**2 + d**2 - b**2
    k = (c**2 + d**2 - a**2 - b**2) / (2 * a * b)
    real_t4 = 4 * a**2 * (c**2 + d**2) - big_c**2
    det = b * f - a * e
    return (
        Template("T1", (a + b * _sin(t),), (t,), (a, b),
                 _pm(lambda s: [(t, _atan2(s_ab, s * _sqrt(1 - s_ab**2)))]),
                 (b**2 - a**2,), (b,)),
        Template("T2", (b * _cos(t) + a,), (t,), (a, b),
                 _pm(lambda s: [(t, _atan2(s * _sqrt(1 - s_ab**2), s_ab))]),
                 (b**2 - a**2,), (b,)),
        Template("T3", (c + b * _cos(t) + a * _sin(t),), (t,), (a, b, c),
                 _pm(lambda s: [(t, _atan2(a, b) + _atan2(s * _sqrt(a**2 + b**2 - c**2), -c))]),
                 (a**2 + b**2 - c**2,), (a**2 + b**2,), optional=(c,)),
        Template("T4", (a * _cos(t1) + b * _cos(t2) + c, d + e * _sin(t1) + f * _sin(t2)),
                 (t1, t2), (a, b, c, d, e, f),
                 _pm(lambda s: [(t1, _sum_of_squares_t1(s)),
                                (t2, _atan2(-(d + e * _sin(t1)) / f, -(c + a * _cos(t1)) / b))]),
                 (real_t4,), (a, b), same_magnitude=((a, e), (b, f))),
        Template("T5", (a + b * _sin(t), c * _cos(t) + d), (t,), (a, b, c, d),
                 (((t, _atan2(-a / b, -d / c)),),), (), (b, c)),
        Template("T6", (b * _cos(t) + c + a * _sin(t), e * _cos(t) + d + f * _sin(t)),
                 (t,), (a, b, c, d, e, f),
                 (((t, _atan2((c * e - b * d) / det, (a * d - c * f) / det)),),),
                 (), (det,), same_magnitude=((a, e), (b, f))),
        Template("T7", (a * _cos(t1) + b * _cos(t1 + t2) + c, d + a * _sin(t1) + b * _sin(t1 + t2)),
                 (t1, t2), (a, b, c, d), _pm(lambda s: _two_link(s, 1)), (1 - k**2,), (a, b)),
        Template("T8", (a * _cos(t1) + b * _cos(t1 - t2) + c, d + a * _sin(t1) + b * _sin(t1 - t2)),
                 (t1, t2), (a, b, c, d), _pm(lambda s: _two_link(s, -1)), (1 - k**2,), (a, b)),
        Template("T9", (a * _cos(t1) + c + b * _sin(t1 + t2), f * _cos(t1 + t2) + d + e * _sin(t1)),
                 (t1, t2), (a, b, c, d, e, f),
                 _pm(lambda s: [(t1, _sum_of_squares_t1(s)),
                                (t2, _atan2(-(c + a * _cos(t1)) / b, -(d + e * _sin(t1)) / f)
                                 - t1)]),
                 (real_t4,), (a, b), same_magnitude=((a, e), (b, f))),
        Template("T12", (b + a * t,), (t,), (a, b), (((t, -b / a),),), (), (a,), optional=(b,)),
    )


BASE_TEMPLATE_NAMES = ("T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9", "T12")


def base_template(name: str) -> Template:
    """One base template by name (BaseTemplateEquations[s])."""
    for tpl in base_templates():
        if tpl.name == name:
            return tpl
    raise SchemaError(f"unknown base template {name!r}; known: {', '.join(BASE_TEMPLATE_NAMES)}")


# --- user templates -------------------------------------------------------------------------

_TOKEN = re.compile(
    r"\s*(?:(?P<num>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<op>\*\*|!=|>=|<=|==|[-+*/^(),=<>]))"
)
_FUNCS = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos,
          "atan": sp.atan, "atan2": sp.atan2, "sqrt": sp.sqrt, "exp": sp.exp, "log": sp.log,
          "abs": sp.Abs}
_MAX_EXPR = 4000


class _Parser:
    """A small recursive-descent parser for template text (numbers, names, + - * / ^, calls).

    Used until :mod:`linkc.expr` exists; user text is never evaluated.
    """

    def __init__(self, text: str, location: Location) -> None:
        if len(text) > _MAX_EXPR:
            raise ExpressionError("expression too long", location)
        self.text, self.location, self.pos = text, location, 0
        self.tokens: list[tuple[str, str, int]] = []
        while True:
            m = _TOKEN.match(text, self.pos)
            if not m or m.end() == self.pos:
                break
            kind = m.lastgroup or "op"
            self.tokens.append((kind, m.group(kind), m.start(kind)))
            self.pos = m.end()
        if text[self.pos:].strip():
            self._fail("unexpected character", self.pos + len(text[self.pos:]) - len(
                text[self.pos:].lstrip()))
        self.i = 0

    def _fail(self, message: str, column: int | None = None) -> None:
        col = column if column is not None else (
            self.tokens[self.i][2] if self.i < len(self.tokens) else len(self.text))
        raise ExpressionError(f"{message} in {self.text!r}", self.location.shifted(col))

    def _peek(self) -> str | None:
        return self.tokens[self.i][1] if self.i < len(self.tokens) else None

    def _take(self, expected: str | None = None) -> tuple[str, str, int]:
        if self.i >= len(self.tokens):
            self._fail("unexpected end")
        tok = self.tokens[self.i]
        if expected is not None and tok[1] != expected:
            self._fail(f"expected {expected!r}")
        self.i += 1
        return tok

    def parse(self) -> sp.Expr:
        expr = self._sum()
        if self.i != len(self.tokens):
            self._fail("unexpected token")
        return expr

    def _sum(self) -> sp.Expr:
        out = self._product()
        while self._peek() in ("+", "-"):
            op = self._take()[1]
            rhs = self._product()
            out = out + rhs if op == "+" else out - rhs
        return out

    def _product(self) -> sp.Expr:
        out = self._unary()
        while self._peek() in ("*", "/"):
            op = self._take()[1]
            rhs = self._unary()
            out = out * rhs if op == "*" else out / rhs
        return out

    def _unary(self) -> sp.Expr:
        if self._peek() in ("+", "-"):
            op = self._take()[1]
            val = self._unary()
            return -val if op == "-" else val
        return self._power()

    def _power(self) -> sp.Expr:
        base = self._atom()
        if self._peek() in ("^", "**"):
            self._take()
            return base ** self._unary()
        return base

    def _atom(self) -> sp.Expr:
        kind, text, _ = self._take()
        if kind == "num":
            return sp.Rational(text) if re.fullmatch(r"[0-9]+", text) else sp.Float(text)
        if kind == "name":
            if self._peek() == "(":
                if text not in _FUNCS:
                    self.i -= 1
                    self._fail(f"unknown function {text!r}")
                self._take("(")
                args = [self._sum()]
                while self._peek() == ",":
                    self._take()
                    args.append(self._sum())
                self._take(")")
                try:
                    return _FUNCS[text](*args)
                except TypeError:
                    self.i -= 1
                    self._fail(f"wrong number of arguments to {text}")
            if text == "pi":
                return sp.pi
            return _sym(text)
        if text == "(":
            inner = self._sum()
            self._take(")")
            return inner
        self.i -= 1
        self._fail("unexpected token")
        raise AssertionError  # unreachable


def parse_template_expression(text: str, location: Location | None = None) -> sp.Expr:
    """Parse template text into sympy safely (never ``sympify``); errors are located."""
    loc = location or Location()
    if not isinstance(text, str | int | float) or isinstance(text, bool):
        raise SchemaError("expected an expression string", loc)
    return _Parser(str(text), loc).parse()


def _split_relation(text: str, ops: Sequence[str], location: Location) -> tuple[str, str, str]:
    for op in ops:
        idx = text.find(op)
        if idx >= 0:
            return text[:idx], op, text[idx + len(op):]
    raise SchemaError(f"expected one of {', '.join(ops)} in {text!r}", location)


def template_from_data(data: Mapping, locate=None) -> Template:
    """Build a :class:`Template` from a mapping (one entry of a templates file).

    Keys: ``name``, ``equations`` (strings ``lhs = rhs`` or expressions = 0), ``variables``,
    ``parameters`` (default: every other name of the equations), ``optional``,
    ``solutions`` (list of mappings variable -> expression) and ``conditions``
    (``E >= 0`` real-solution or ``E != 0`` degenerate conditions).
    """
    def where(*path) -> Location:
        return locate(path) if locate else Location()

    if not isinstance(data, Mapping):
        raise SchemaError("a template must be a mapping", where())
    allowed = {"name", "equations", "pattern", "variables", "parameters", "optional",
               "solutions", "solution", "conditions", "condition"}
    for key in data:
        if key not in allowed:
            raise SchemaError(f"unknown template key {key!r}", where(key))
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise SchemaError("template needs a 'name' string", where("name"))
    equations = _template_equations(data, name, where)
    names = {s.name for e in equations for s in e.free_symbols}
    variables = _name_list(data.get("variables"), "variables", name, where("variables"))
    if not variables:
        raise SchemaError(f"template {name}: 'variables' must name the unknowns",
                          where("variables"))
    for v in variables:
        if v not in names:
            raise SchemaError(f"template {name}: variable {v!r} is not in the equations",
                              where("variables"))
    if data.get("parameters") is None:
        parameters = sorted(names - set(variables))
    else:
        parameters = _name_list(data.get("parameters"), "parameters", name, where("parameters"))
    optional = _name_list(data.get("optional", []), "optional", name, where("optional"))
    branches = _template_branches(data, name, variables, where)
    real, nonzero = _template_conditions(data, where)
    tpl = Template(name, tuple(equations), tuple(_sym(v) for v in variables),
                   tuple(_sym(p) for p in parameters), tuple(branches), tuple(real),
                   tuple(nonzero), tuple(_sym(o) for o in optional), where())
    _ = tpl.patterns  # validate the pattern shape now, with the template's location
    return tpl


def _template_equations(data: Mapping, name: str, where) -> list[sp.Expr]:
    """The template's equations as expressions equal to zero (``lhs - rhs``)."""
    eq_key = "equations" if "equations" in data else "pattern"
    raw_eqs = data.get(eq_key)
    if isinstance(raw_eqs, str):
        raw_eqs = [raw_eqs]
    if not isinstance(raw_eqs, list) or not raw_eqs or len(raw_eqs) > 4:
        raise SchemaError(f"template {name}: 'equations' must list 1-4 equations", where(eq_key))
    equations = []
    for i, text in enumerate(raw_eqs):
        loc = where(eq_key, i) if isinstance(data.get(eq_key), list) else where(eq_key)
        if not isinstance(text, str):
            raise SchemaError("an equation must be a string", loc)
        if "=" in text.replace("==", "="):
            lhs, _, rhs = _split_relation(text, ("==", "="), loc)
            eq = parse_template_expression(lhs, loc) - parse_template_expression(rhs, loc)
        else:
            eq = parse_template_expression(text, loc)
        equations.append(eq)
    return equations


def _template_branches(data: Mapping, name: str, variables: list[str], where) -> list[tuple]:
    """Solution branches: one tuple of (variable symbol, expression) per branch."""
    sol_key = "solutions" if "solutions" in data else "solution"
    raw_sol = data.get(sol_key)
    if isinstance(raw_sol, Mapping):
        raw_sol = [raw_sol]
    if not isinstance(raw_sol, list) or not raw_sol:
        raise SchemaError(f"template {name}: 'solutions' must list branches", where(sol_key))
    branches = []
    for i, branch in enumerate(raw_sol):
        loc = where(sol_key, i)
        if not isinstance(branch, Mapping) or set(branch) != set(variables):
            raise SchemaError(
                f"template {name}: each solution must give every variable "
                f"({', '.join(variables)})", loc)
        branches.append(tuple((_sym(v), parse_template_expression(branch[v], where(sol_key, i, v)))
                              for v in branch))
    return branches


def _template_conditions(data: Mapping, where) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """``(real, nonzero)``: expressions that must be >= 0, and that must not vanish."""
    cond_key = "conditions" if "conditions" in data else "condition"
    raw_cond = data.get(cond_key, [])
    if isinstance(raw_cond, str):
        raw_cond = [raw_cond]
    real, nonzero = [], []
    for i, text in enumerate(raw_cond or []):
        loc = where(cond_key, i)
        if not isinstance(text, str):
            raise SchemaError("a condition must be a string", loc)
        lhs, op, rhs = _split_relation(text, ("!=", ">=", "<="), loc)
        expr = parse_template_expression(lhs, loc) - parse_template_expression(rhs, loc)
        if op == "!=":
            nonzero.append(expr)
        else:
            real.append(expr if op == ">=" else -expr)
    return real, nonzero


def _name_list(value, key: str, name: str, loc: Location) -> list[str]:
    if isinstance(value, str):
        value = [v.strip() for v in value.split(",") if v.strip()]
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SchemaError(f"template {name}: '{key}' must be a list of names", loc)
    return list(value)


def load_templates(doc: Any) -> list[Template]:
    """User templates from a loaded YAML/JSON file (``doc``: a
    ``linkc.source.SourceDocument``, with ``data`` and ``locate(path)``): ``templates: [...]``
    (or a bare list)."""
    data = doc.data
    prefix: tuple = ()
    if isinstance(data, Mapping):
        if set(data) != {"templates"}:
            raise SchemaError("a templates file has one key, 'templates'", doc.locate(()))
        data = data["templates"]
        prefix = ("templates",)
    if not isinstance(data, list):
        raise SchemaError("'templates' must be a list", doc.locate(prefix))
    out = []
    for i, item in enumerate(data):
        out.append(template_from_data(item, lambda p, i=i: doc.locate((*prefix, i, *p))))
    return out

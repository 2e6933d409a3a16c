"""A plain arithmetic evaluator for printed closed forms (independent of linkc and sympy).

Reads the text linkc prints: numbers, names (dots allowed, as in attached models), ``+ - * /``,
``^`` (right-associative, binding tighter than unary minus: ``-x^2 = -(x^2)``), parentheses and
the functions ``sin cos tan asin acos atan atan2 sqrt exp log abs min max``, the constant
``pi``. Evaluates with Python floats; a square root or arc function outside its domain
gives NaN.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

_TOKEN = re.compile(r"\s*(?:(\d+\.\d*(?:[eE][-+]?\d+)?|\d+(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)"
                    r"|([A-Za-z_][A-Za-z0-9_.]*)|(\*\*|[-+*/^(),]))")


def _nan_safe(f):
    def g(*args):
        try:
            return f(*args)
        except (ValueError, ZeroDivisionError):
            return math.nan
    return g


FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": _nan_safe(math.asin),
    "acos": _nan_safe(math.acos), "atan": math.atan, "atan2": math.atan2,
    "sqrt": _nan_safe(math.sqrt), "exp": math.exp, "log": _nan_safe(math.log), "abs": abs,
    "min": min, "max": max,
}


def tokens(text: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise ValueError(f"cannot read {text[pos:]!r}")
        number, name, op = m.groups()
        out.append(("num", number) if number else ("name", name) if name else ("op", op))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, text: str, env: Mapping[str, float]) -> None:
        self.toks = tokens(text)
        self.i = 0
        self.env = env

    def peek(self) -> tuple[str, str] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self, value: str | None = None) -> tuple[str, str]:
        tok = self.peek()
        if tok is None or (value is not None and tok[1] != value):
            raise ValueError(f"expected {value!r} at token {self.i}")
        self.i += 1
        return tok

    def sum(self) -> float:
        value = self.product()
        while self.peek() in (("op", "+"), ("op", "-")):
            op = self.take()[1]
            rhs = self.product()
            value = value + rhs if op == "+" else value - rhs
        return value

    def product(self) -> float:
        value = self.unary()
        while self.peek() in (("op", "*"), ("op", "/")):
            op = self.take()[1]
            rhs = self.unary()
            if op == "*":
                value = value * rhs
            else:
                value = value / rhs if rhs != 0 else math.nan
        return value

    def unary(self) -> float:
        if self.peek() == ("op", "-"):
            self.take()
            return -self.unary()
        if self.peek() == ("op", "+"):
            self.take()
            return self.unary()
        return self.power()

    def power(self) -> float:
        base = self.atom()
        if self.peek() in (("op", "^"), ("op", "**")):
            self.take()
            exponent = self.unary()
            try:
                return float(base**exponent) if not isinstance(base**exponent, complex) \
                    else math.nan
            except (ZeroDivisionError, OverflowError):
                return math.nan
        return base

    def atom(self) -> float:
        kind, value = self.take()
        if kind == "num":
            return float(value)
        if kind == "op" and value == "(":
            inner = self.sum()
            self.take(")")
            return inner
        if kind == "name":
            if self.peek() == ("op", "("):
                self.take("(")
                args = [self.sum()]
                while self.peek() == ("op", ","):
                    self.take(",")
                    args.append(self.sum())
                self.take(")")
                if any(math.isnan(a) for a in args):
                    return math.nan
                return float(FUNCTIONS[value](*args))
            if value == "pi":
                return math.pi
            return float(self.env[value])
        raise ValueError(f"unexpected {value!r}")


def evaluate(text: str, env: Mapping[str, float]) -> float:
    """The value of ``text`` with the names' values in ``env``."""
    p = _Parser(text, env)
    value = p.sum()
    if p.peek() is not None:
        raise ValueError(f"trailing input in {text!r}")
    return value


def evaluate_branch(record: Mapping, env: Mapping[str, float]) -> dict[str, float]:
    """A printed branch (``intermediates``, ``unknowns``, ``closing``) evaluated in order;
    returns every unknown and closing variable."""
    values = dict(env)
    for item in record["intermediates"]:
        values[item["name"]] = evaluate(item["value"], values)
    out = {}
    for key in ("unknowns", "closing"):
        for name, text in record[key].items():
            out[name] = values[name] = evaluate(text, values)
    return out

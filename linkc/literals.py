"""Numeric literals of linkc's expression language, read without sympy.

An option value or a CSV cell is most often a plain literal: ``0.5``, ``-2.5e-3``, ``30deg``,
``1.2rad``. Those are read here (the common command lines then never import sympy); anything
else (names, operators, spaces inside, long or huge literals) returns None and goes through
:func:`linkc.expr.parse_expression`. The value is the one the parser's exact arithmetic gives:
the literal as an exact decimal, times pi/180 for ``deg`` with 60 significant digits of pi,
rounded once to the nearest float.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from decimal import Context, Decimal
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.errors import Location

_LITERAL = re.compile(r"([+-]?)((?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]{1,3})?)(deg|rad)?")
_PI = Decimal("3.14159265358979323846264338327950288419716939937510582097494459")
_CONTEXT = Context(prec=60)
#: longest literal read here (at most the parser's digit limit)
MAX_LENGTH = 40
#: largest decimal exponent read here (the parser's limit)
MAX_EXPONENT = 300


def literal_value(text: str) -> float | None:
    """The finite value of ``text`` when it is a signed numeric literal with an optional
    ``deg``/``rad`` unit, else None."""
    text = text.strip()
    if len(text) > MAX_LENGTH:
        return None
    match = _LITERAL.fullmatch(text)
    if match is None:
        return None
    sign, number, unit = match.groups()
    exponent = number.lower().partition("e")[2]
    if exponent and abs(int(exponent)) > MAX_EXPONENT:
        return None  # the parser's error (exponent too large)
    value = Decimal(number)
    if unit == "deg":
        value = _CONTEXT.divide(_CONTEXT.multiply(value, _PI), Decimal(180))
    result = float(value)
    if not math.isfinite(result):
        return None
    return -result if sign == "-" and result != 0.0 else result  # -0 is the parser's 0


def literal_unit(text: str) -> str | None:
    """``"deg"``, ``"rad"`` or ``""`` (no unit) when ``text`` is a numeric literal, else
    None (an expression)."""
    match = _LITERAL.fullmatch(text.strip())
    return None if match is None else match.group(3) or ""


def value_of_text(text: str, values: Mapping[str, float], where: Location) -> float:
    """``text``, a linkc expression of ``values`` (dotted names of attached instances
    allowed), evaluated: a plain literal here, anything else by the parser (which imports
    sympy); errors are located at ``where``."""
    literal = literal_value(text)
    if literal is not None:
        return literal
    from linkc.expr import evaluate, parse_expression_naming

    return float(evaluate(parse_expression_naming(text, where, values), values, where))

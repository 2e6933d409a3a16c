"""Generated kernels specialised at one set of constants: ``c`` and ``s`` written in.

The generated pose system (:mod:`linkc.compiler.codegen`) reads the parameter-dependent
entries of the constant matrices from ``c`` and the joint offsets from ``s``, so one source
serves every parameter set. A motion is solved at one parameter set, where many of those
entries are exact zeros and ones (marker rotations that happen to be the identity, zero
offsets). :func:`fold_constants` rewrites the source with the values written in: a product
with a zero is dropped, a factor one disappears, products of numbers are computed, a line
that became a number or a plain copy is substituted into the lines below, dead lines go.

The rewritten code computes the same values bit for bit, up to the sign of a zero: the
terms of each sum stay in their order (Python adds left to right), ``a*1.0`` is ``a``,
``a + b*0.0`` is ``a`` for finite ``b``, and a product of two numbers is the same IEEE
product at generation time as at run time. It reads only the generator's own grammar
(``[sign] factor[*factor] (sign factor[*factor])*`` or ``fn(factor)``, identifiers ``tN``,
``x[i]``, ``c[i]``, ``s[i]``, numbers by ``repr``) and refuses anything else.
"""

from __future__ import annotations

import math
import re

from linkc.compiler.codegen import live_lines, temporaries

_LINE = re.compile(r"^    (t\d+) = (.+)$")
_CALL = re.compile(r"^(cos|sin)\((.+)\)$")
_ATOM = r"(\(-[^)]+\)|\d[\d.]*(?:e[+-]?\d+)?|[a-z]\w*(?:\[\d+\])?)"
_TERM = re.compile(r"\s*([+-])?\s*" + _ATOM + r"(?:\*" + _ATOM + r")?\s*")
_REF = re.compile(r"^([cs])\[(\d+)\]$")
_FUNCS = {"cos": math.cos, "sin": math.sin}

#: a folded factor: a number, or (identifier, sign)
Factor = float | tuple[str, float]


class FoldError(ValueError):
    """The source is not the generator's grammar."""


def fold_constants(src: str, c: list[float], s: list[float]) -> str:
    """``src`` (a generated ``def kernel(x, c, s)``) with ``c`` and ``s`` written in and
    folded; the function keeps its signature (``c`` and ``s`` are then unused)."""
    lines = src.rstrip("\n").split("\n")
    if not lines[0].startswith("def kernel(x, c, s):") or not lines[-1].startswith(
            "    return ["):
        raise FoldError("not a generated kernel")
    known: dict[str, Factor] = {}
    body: list[tuple[str, str]] = []
    named: dict[str, str] = {}  # folded text -> the line that computes it
    for line in lines[1:-1]:
        if line == "    pass":
            continue
        m = _LINE.match(line)
        if m is None:
            raise FoldError(f"unexpected line {line!r}")
        name, expr = m.groups()
        value = _fold_expr(expr, known, c, s)
        if isinstance(value, str) and value in named:
            known[name] = (named[value], 1.0)
        elif isinstance(value, str):
            body.append((name, value))
            known[name] = (name, 1.0)
            named[value] = name
        else:
            known[name] = value
    outputs = [_text(_factor(v.strip(), known, c, s))
               for v in lines[-1][len("    return ["):-1].split(",") if v.strip()]
    return _assemble(body, outputs)


def _factor(tok: str, known: dict[str, Factor], c: list[float], s: list[float]) -> Factor:
    ref = _REF.match(tok)
    if ref:
        table = c if ref.group(1) == "c" else s
        return float(table[int(ref.group(2))])
    if tok in known:
        return known[tok]
    if tok.startswith("x[") or re.fullmatch(r"t\d+", tok):
        return (tok, 1.0)
    try:
        return float(tok.strip("()"))
    except ValueError:
        raise FoldError(f"unexpected factor {tok!r}") from None


def _text(f: Factor) -> str:
    if isinstance(f, float):
        return repr(f)
    name, sign = f
    return name if sign > 0 else f"(- {name})"


def _fold_expr(expr: str, known: dict[str, Factor], c: list[float], s: list[float]
               ) -> str | Factor:
    """The folded right-hand side: new text, or a number / identifier it reduced to."""
    call = _CALL.match(expr)
    if call:
        arg = _factor(call.group(2), known, c, s)
        if isinstance(arg, float):
            return float(_FUNCS[call.group(1)](arg))
        if arg[1] < 0:
            raise FoldError("negated function argument")
        return f"{call.group(1)}({arg[0]})"
    pos, parts = 0, []
    while pos < len(expr):
        m = _TERM.match(expr, pos)
        if m is None or m.end() == pos:
            raise FoldError(f"unexpected expression {expr!r}")
        pos = m.end()
        sign = -1.0 if m.group(1) == "-" else 1.0
        fa = _factor(m.group(2), known, c, s)
        fb = _factor(m.group(3), known, c, s) if m.group(3) else 1.0
        parts.append(_term(sign, fa, fb))
    return _sum([p for p in parts if p is not None])


def _term(sign: float, a: Factor, b: Factor) -> tuple[float, str | None, float] | None:
    """``sign * a * b`` as ``(sign, identifier or None, number)``; None when it is zero."""
    if isinstance(a, float) and isinstance(b, float):
        v = a * b
        return None if v == 0.0 else (sign, None, v)
    if isinstance(a, float):
        a, b = b, a
    name, s_a = a  # type: ignore[misc]
    if isinstance(b, float):
        if b == 0.0:
            return None
        return (sign * s_a, name, b)
    name_b, s_b = b
    return (sign * s_a * s_b, f"{name}*{name_b}", 1.0)


def _sum(parts: list[tuple[float, str | None, float]]) -> str | Factor:
    if not parts:
        return 0.0
    total, first = 0.0, 0
    while first < len(parts) and parts[first][1] is None:  # a numeric prefix, added in order
        sign, _, v = parts[first]
        total = total + sign * v if first else sign * v
        first += 1
    rest = parts[first:]
    if not rest:
        return total
    if total == 0.0 and len(rest) == 1 and "*" not in rest[0][1] and rest[0][2] == 1.0:
        return (rest[0][1], rest[0][0])
    words = [] if total == 0.0 and first == 0 else [repr(total)]
    for sign, name, v in rest:
        if name is None:
            term = repr(abs(v)) if v == abs(v) else f"({v!r})"
        elif v == 1.0:
            term = name
        elif v == -1.0:
            term, sign = name, -sign
        else:
            term = f"{v!r}*{name}" if v > 0 else f"({v!r})*{name}"
        words.append(("- " if sign < 0 else "+ ") + term if words or sign < 0 else term)
    return " ".join(words)


def _assemble(body: list[tuple[str, str]], outputs: list[str]) -> str:
    """The kernel's source from the folded lines, those the outputs do not need dropped."""
    lines = live_lines([f"    {name} = {expr}" for name, expr in body],
                       temporaries(" ".join(outputs))) or ["    pass"]
    return "def kernel(x, c, s):\n" + "\n".join(lines) + f"\n    return [{', '.join(outputs)}]\n"

"""JavaScript of a closed-form :class:`~linkc.symbolic.program.Program` (the viewer page's
exact poses), as :mod:`linkc.export.python_module` writes it for Python.

:func:`emit_function` writes one function expression ``function (inputs) {...}``: it reads
every input of the program by name from ``inputs`` (an object: parameter, derived
parameter and known variable values, radians and model lengths), runs the straight-line
assignments and returns one array per branch of the values of the program's unknowns
(``NaN`` where a branch is not real), angles wrapped into (-pi, pi]. The text depends only
on the program.
"""

from __future__ import annotations

import json
import re
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.symbolic.program import Program

#: JavaScript reserved words and the names the emitted function uses itself
_RESERVED = frozenset(
    "break case catch class const continue debugger default delete do else export extends "
    "false finally for function if import in instanceof new null return super switch this "
    "throw true try typeof var void while with yield let static enum await implements "
    "package protected interface private public arguments eval inputs out wrap Math NaN "
    "Infinity undefined".split())


def _identifier(name: str, taken: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_$]", "_", name)
    if not base or base[0].isdigit():
        base = "_" + base
    out, k = base, 1
    while out in taken or out in _RESERVED:
        out = f"{base}_{k}"
        k += 1
    taken.add(out)
    return out


def _printer() -> Any:
    """A sympy JavaScript printer with exact float literals, ``NaN`` and ``Math.sqrt``."""
    import sympy as sp
    from sympy.printing.jscode import JavascriptCodePrinter

    class Printer(JavascriptCodePrinter):
        def _print_Float(self, expr: Any) -> str:
            return repr(float(expr))

        def _print_NaN(self, expr: Any) -> str:
            return "NaN"

        def _print_Pow(self, expr: Any) -> str:
            base, exp = expr.args
            if exp == sp.Rational(1, 2):
                return f"Math.sqrt({self._print(base)})"
            if exp == sp.Rational(-1, 2):
                return f"(1/Math.sqrt({self._print(base)}))"
            if exp == -1:
                return f"(1/({self._print(base)}))"
            if exp == 2:
                text = self.parenthesize(base, 100)
                return f"({text}*{text})"
            return super()._print_Pow(expr)

    return Printer({"allow_unknown_functions": False, "strict": True})


def emit_function(program: Program) -> str:
    """``function (inputs) {...}`` returning ``[[unknowns of branch 0], ...]``."""
    import sympy as sp

    printer = _printer()
    taken: set[str] = set()
    rename: dict[sp.Symbol, sp.Symbol] = {}
    lines = ["function (inputs) {"]
    if program.targets:
        raise ValueError("a page program reads no target matrix")
    for sym in program.inputs:
        ident = _identifier(sym.name, taken)
        rename[sym] = sp.Symbol(ident, real=True)
        lines.append(f"  const {ident} = inputs[{json.dumps(sym.name)}];")
    for sym, _ in program.assignments:
        rename[sym] = sp.Symbol(_identifier(sym.name, taken), real=True)
    for sym, expr in program.assignments:
        lines.append(f"  const {rename[sym].name} = {printer.doprint(expr.xreplace(rename))};")
    wrap = list(program.wrap) + [False] * (len(program.unknowns) - len(program.wrap))
    rows = []
    for row in program.outputs:
        values = []
        for sym, is_angle in zip(row, wrap, strict=True):
            value = "NaN" if sym is sp.nan else rename[sym].name
            values.append(f"wrap({value})" if is_angle and sym is not sp.nan else value)
        rows.append("[" + ", ".join(values) + "]")
    lines += [
        "  const wrap = (q) => q - 2 * Math.PI * Math.ceil((q - Math.PI) / (2 * Math.PI));",
        "  return [" + ", ".join(rows) + "];",
        "}",
    ]
    return "\n".join(lines)

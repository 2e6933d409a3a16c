"""Units of a resolved linkage: each solves some loop variables in closed form.

A *structural* unit comes from the geometric decomposition (a planar or spherical group of
dyads, :mod:`linkc.symbolic.structure`); it gives the loop variables and the closing pairs'
variables of its pairs as straight-line derivations (named intermediates). A *template* unit
is one loop solved by the pattern solver (the manual's method, the fallback). Both carry a
:class:`~linkc.symbolic.program.Program` evaluating every branch, the per-branch records the
JSON shows, and the numeric verification of each branch (:class:`BranchCheck`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import sympy as sp

from linkc.errors import Location

from .derivation import Choice, Derivation, merge_program, needed_steps

if TYPE_CHECKING:
    from .pattern_solve import PatternSolution
    from .program import Program


def print_expression(expr: sp.Expr, names: dict[sp.Symbol, sp.Symbol] | None = None) -> str:
    """The one printer of closed forms (linkc syntax; intermediates by their names)."""
    from linkc.expr import to_text

    return to_text(expr.xreplace(names) if names else expr)


def _sig(x: float) -> float:
    """``x`` to 3 significant digits (stable JSON)."""
    return float(f"{x:.3g}") if math.isfinite(x) else x


@dataclass
class BranchCheck:
    """Numeric verification of one unit branch on random driver values: ``real`` samples
    where every unit is real, ``failures`` among them not closing a checked loop (or giving a
    closing variable other than the loop's), over ``loops`` checked loops."""

    samples: int
    real: int
    failures: int
    max_residual: float
    loops: int
    closing_error: float = 0.0
    impossible: str | None = None  # the derivation found it degenerate everywhere

    @property
    def valid(self) -> bool:
        return self.real > 0 and self.failures == 0 and self.loops > 0

    @property
    def reason(self) -> str | None:
        if self.impossible:
            return f"never real: {self.impossible} (identically)"
        if not self.loops:
            return "no loop it closes can be checked (they depend on variables left numeric)"
        if self.failures:
            return (f"does not close the loop at {self.failures} of {self.real} real samples "
                    f"(largest residual {self.max_residual:.3g}): a spurious root")
        if not self.real:
            return f"not real at any of {self.samples} sampled driver values"
        return None

    def record(self) -> dict[str, Any]:
        return {"samples": self.samples, "real": self.real, "failures": self.failures,
                "loops_checked": self.loops, "max_residual": _sig(self.max_residual),
                "max_closing_error": _sig(self.closing_error)}


@dataclass(eq=False)
class UnitClosedForm:
    """Closed form of ``unknowns`` (loop variables) and ``closing`` (closing-pair variables)
    of ``loops``; ``describe(b, names)`` is branch ``b``'s record for the variables ``names``."""

    index: int
    method: str  # "planar", "spherical" or "template"
    unknowns: tuple[str, ...]
    closing: tuple[str, ...]
    loops: tuple[int, ...]
    location: Location
    program: Program
    angles: tuple[bool, ...]  # per program output (unknowns, then closing)
    structure: dict[str, Any]
    describe: Callable[[int, set[str]], dict[str, Any]]
    n_branches: int
    solution: PatternSolution | None = None
    checks: list[BranchCheck] = field(default_factory=list)
    reference: int | None = None
    #: per branch: why it is degenerate everywhere (from the derivation), or None
    impossible: tuple[str | None, ...] = ()

    @property
    def valid(self) -> list[int]:
        """Indices of the verified branches (those a linkage may be resolved on)."""
        return [b for b, c in enumerate(self.checks) if c.valid]

    @property
    def outputs(self) -> tuple[str, ...]:
        return (*self.unknowns, *self.closing)

    @cached_property
    def function(self):
        """``f(*inputs) -> list per branch of lists per output`` (numpy, lambdified once)."""
        return lambdify_program(self.program)


@dataclass(eq=False)
class LoopClosedForm:
    """What became of one loop: the units solving its variables, or why it stays numeric;
    ``attempts`` are the methods tried, each with the reason it did not apply."""

    loop: int
    pair: str
    unknowns: tuple[str, ...]
    location: Location
    units: list[int] = field(default_factory=list)
    attempts: list[dict[str, str]] = field(default_factory=list)
    reason: str | None = None
    solved: bool = False


def lambdify_program(program: Program):
    """The straight-line program as one numpy function of its inputs (``sympy.lambdify``
    on our own expression trees, with the program's assignments as the CSE)."""
    outputs = [[sp.Float("nan") if s is sp.nan else s for s in row] for row in program.outputs]

    def cse(_exprs):
        return list(program.assignments), outputs

    return sp.lambdify(list(program.inputs), outputs, modules="numpy", cse=cse)


# --- structural units -----------------------------------------------------------------------


def structural_unit(index: int, method: str, unknowns: Sequence[str], closing: Sequence[str],
                    loops: Sequence[int], location: Location, angles: Sequence[bool],
                    structure: dict[str, Any], choices: list[Choice],
                    branches: list[Derivation]) -> UnitClosedForm:
    """A unit from a structural derivation (one :class:`Derivation` per branch)."""
    outputs = [*unknowns, *closing]
    program = merge_program(branches, outputs, angles)
    structure = {**structure, "choices": [{"what": c.what, "options": list(c.options)}
                                          for c in choices]}

    def describe(b: int, names: set[str]) -> dict[str, Any]:
        return derivation_record(branches[b], choices, [v for v in outputs if v in names],
                                 set(closing))

    return UnitClosedForm(index, method, tuple(unknowns), tuple(closing), tuple(loops),
                          location, program, tuple(angles), structure, describe, len(branches),
                          impossible=tuple(d.impossible for d in branches))


def derivation_record(d: Derivation, choices: list[Choice], names: list[str],
                      closing: set[str]) -> dict[str, Any]:
    """Intermediates, unknowns, closing variables, conditions of one branch (JSON-ready),
    restricted to what ``names`` need."""
    exprs = [d.outputs[v] for v in names if not d.outputs[v].has(sp.nan)]
    steps = needed_steps(d, exprs)
    defined = {st.symbol for st in d.steps}
    kept = {st.symbol for st in steps}
    display = {st.symbol: sp.Symbol(st.name, real=True) for st in d.steps}
    conditions = []
    for c in d.conditions:
        if (c.expr.free_symbols & defined) <= kept:
            text = print_expression(c.expr, display)
            conditions.append({"kind": c.kind, "expression": text,
                               "text": f"{text} {'>=' if c.kind == 'real' else '!='} 0",
                               "meaning": c.meaning})
    return {
        "choices": [{"what": ch.what, "option": ch.options[s]}
                    for ch, s in zip(choices, d.signs, strict=True)],
        "intermediates": [{"name": st.name, "value": print_expression(st.expr, display),
                           "meaning": st.meaning} for st in steps],
        "unknowns": {v: _printed(d.outputs[v], display) for v in names if v not in closing},
        "closing": {v: _printed(d.outputs[v], display) for v in names if v in closing},
        "impossible": d.impossible,
        "conditions": conditions,
        "degenerate": [c["meaning"] for c in conditions if c["kind"] == "nonzero"],
    }


def _printed(expr: sp.Expr, display: dict) -> str | None:
    """The expression's text, None where the branch is degenerate (no value)."""
    return None if expr.has(sp.nan) else print_expression(expr, display)


# --- template units -------------------------------------------------------------------------


def template_unit(index: int, loop: int, unknowns: Sequence[str], location: Location,
                  angles: Sequence[bool], solution: PatternSolution) -> UnitClosedForm:
    """A unit from a pattern solution of one loop."""
    from .ik import IKSolution

    syms = tuple(sp.Symbol(n, real=True) for n in unknowns)
    angle_syms = tuple(s for s, a in zip(syms, angles, strict=True) if a)
    ik = IKSolution(syms, solution.steps, dict(solution.unsolved), 0.0, (), sp.eye(4),
                    pattern=solution, angles=angle_syms)
    structure = {"steps": [{"template": s.template, "unknowns": [u.name for u in s.unknowns],
                            "branches": len(s.branches)} for s in solution.steps]}

    def describe(b: int, names: set[str]) -> dict[str, Any]:
        from .printing import branch_assignments

        br = solution.branches[b]
        mine = {u: e for u, e in br.values.items() if u.name in names}
        shared, values = _before_unknowns(branch_assignments(mine), set(mine))
        return {
            "choices": [{"what": f"step {k + 1} ({t})", "option": str(c)}
                        for k, (t, c) in enumerate(zip(br.templates, br.choices, strict=True))],
            "intermediates": [{"name": s.name, "value": print_expression(e),
                               "meaning": "a common subexpression of the branch"}
                              for s, e in shared],
            "unknowns": {s.name: print_expression(e) for s, e in values.items()},
            "closing": {},
            "impossible": None,
            "templates": list(br.templates),
            "conditions": [{"kind": c.kind, "expression": print_expression(c.expr),
                            "text": condition_text(c), "meaning": f"template {c.template}"}
                           for c in br.conditions],
            "degenerate": [condition_text(c) for c in br.conditions if c.kind != "real"],
        }

    return UnitClosedForm(index, "template", tuple(unknowns), (), (loop,), location,
                          ik.program, tuple(angles), structure, describe,
                          len(solution.branches), solution=solution)


def _before_unknowns(assignments: Sequence[tuple[sp.Symbol, sp.Expr]], unknowns: set[sp.Symbol]
                     ) -> tuple[list[tuple[sp.Symbol, sp.Expr]], dict[sp.Symbol, sp.Expr]]:
    """An ordered branch listing split as the JSON prints it: the intermediates that use no
    unknown of the unit (renumbered k1, k2, ... in order), then the unknowns in terms of
    them; an intermediate that uses an unknown is written back into the later values."""
    inline: dict[sp.Symbol, sp.Expr] = {}
    kept: list[tuple[sp.Symbol, sp.Expr]] = []
    values: dict[sp.Symbol, sp.Expr] = {}
    for name, expr in assignments:
        expr = expr.xreplace(inline)
        if name in unknowns:
            values[name] = expr
        elif expr.free_symbols & unknowns:
            inline[name] = expr
        else:
            kept.append((name, expr))
    if not inline:
        return kept, values
    prefix = kept[0][0].name.rstrip("0123456789") if kept else "k"
    rename = {old: sp.Symbol(f"{prefix}{i + 1}", real=True) for i, (old, _) in enumerate(kept)}
    return ([(rename[n], e.xreplace(rename)) for n, e in kept],
            {u: e.xreplace(rename) for u, e in values.items()})


def condition_text(c) -> str:
    """``"expr >= 0"`` / ``"expr != 0"`` in linkc syntax (simplified where short)."""
    from .printing import condition_text as text

    return text(c.kind, c.expr)

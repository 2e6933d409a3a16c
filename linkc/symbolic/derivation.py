"""Straight-line derivations of closed forms: named intermediates, conditions, branches.

A structural solver (planar dyads, spherical dyads) runs once per branch with a
:class:`Derivation` that hands out the branch's choices (:meth:`Derivation.choose`, one per
assembly sign) and records every non-trivial quantity as a named intermediate
(:meth:`Derivation.let`): ``k1, k2, ...`` in order, each an expression of the inputs (drivers,
parameters) and earlier intermediates. The control flow of a solver never depends on the
choices, so every branch has the same intermediates in the same order; an intermediate's
program symbol is tagged with the choices made before it, which lets branches share the
intermediates computed before their first differing choice (:func:`merge_program`).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import sympy as sp

from .program import Program, needed_definitions

#: at most this many branches per unit (product of the choices' options)
MAX_BRANCHES = 4096


@dataclass(frozen=True)
class Intermediate:
    """``name = expr``: ``symbol`` is its program symbol (unique per choice prefix)."""

    symbol: sp.Symbol
    name: str
    expr: sp.Expr
    meaning: str


@dataclass(frozen=True)
class DerivedCondition:
    """``expr >= 0`` ("real": a square root's argument) or ``expr != 0`` ("nonzero": a
    divisor), with what failing it means."""

    kind: str
    expr: sp.Expr
    meaning: str


@dataclass(frozen=True)
class Choice:
    """One assembly choice: what it decides and its options' labels (index = option)."""

    what: str
    options: tuple[str, ...]


@dataclass(eq=False)
class Derivation:
    """One branch being derived (see the module docstring)."""

    signs: tuple[int, ...]
    namer: Callable[[int], str]
    steps: list[Intermediate] = field(default_factory=list)
    conditions: list[DerivedCondition] = field(default_factory=list)
    degenerate: list[str] = field(default_factory=list)
    choices: list[Choice] = field(default_factory=list)
    outputs: dict[str, sp.Expr] = field(default_factory=dict)
    named: dict[sp.Expr, sp.Symbol] = field(default_factory=dict)
    #: why this branch can never be real (a divisor identically zero, ...), if so
    impossible: str | None = None

    def choose(self, what: str, options: Sequence[str]) -> int:
        """The branch's option for the next choice (0 while exploring)."""
        k = len(self.choices)
        self.choices.append(Choice(what, tuple(options)))
        return self.signs[k] if k < len(self.signs) else 0

    def let(self, expr: sp.Expr, meaning: str) -> sp.Expr:
        """``expr`` itself when atomic, the intermediate already holding it, else a new
        intermediate's symbol."""
        expr = tidy(expr)
        if expr.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
            return sp.nan
        if atomic(expr):
            return expr
        if expr in self.named:
            return self.named[expr]
        name = self.namer(len(self.steps) + 1)
        tag = "".join(str(s) for s in self.signs[: len(self.choices)])
        sym = sp.Symbol(f"_{name}_{tag}", real=True)
        self.steps.append(Intermediate(sym, name, expr, meaning))
        self.named[expr] = sym
        return sym

    def require(self, kind: str, expr: sp.Expr, meaning: str) -> None:
        expr = tidy(expr)
        if expr.is_number:
            failed = expr is sp.nan or (expr == 0 if kind == "nonzero" else expr.is_negative)
            if failed and self.impossible is None:
                self.impossible = meaning
            return
        self.conditions.append(DerivedCondition(kind, expr, meaning))

    def note(self, text: str) -> None:
        if text not in self.degenerate:
            self.degenerate.append(text)


def atomic(expr: sp.Expr) -> bool:
    """A symbol, a number or the negative of one: never worth a name."""
    if expr.is_Symbol or expr.is_Number or expr.is_NumberSymbol:
        return True
    if expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1:
        return atomic(expr.args[1])
    return False


def tidy(expr: sp.Expr, trig: bool = False) -> sp.Expr:
    """Small, local simplification: integral floats become integers; with ``trig``, trig
    identities of small pieces (``trigsimp`` only below a size bound, never on branches)."""
    from linkc.expr import as_expr

    from .ik import clean_numbers

    expr = clean_numbers(as_expr(expr))
    if trig and expr.has(sp.sin, sp.cos) and sp.count_ops(expr) <= 12:
        simpler = sp.trigsimp(expr)
        if sp.count_ops(simpler) < sp.count_ops(expr):
            expr = simpler
    return expr


def namer_for(taken: Iterable[str]) -> Callable[[int], str]:
    """``k1, k2, ...`` unless a model name looks like that, then ``kk1, ...``."""
    taken = set(taken)
    for prefix in ("k", "kk", "cfk", "cf_k"):
        pattern = re.compile(rf"{prefix}\d+$")
        if not any(pattern.match(n) for n in taken):
            return lambda i, p=prefix: f"{p}{i}"
    raise ValueError("no free name for intermediates")


def explore(run: Callable[[Derivation], None], namer: Callable[[int], str]
            ) -> tuple[list[Choice], list[Derivation]]:
    """Every branch of a solver: run it once to learn its choices, then once per branch
    (options combined with the first choice varying slowest)."""
    probe = Derivation((), namer)
    run(probe)
    sizes = [len(c.options) for c in probe.choices]
    count = 1
    for s in sizes:
        count *= s
    if count > MAX_BRANCHES:
        from .structure import NotSolvable

        raise NotSolvable(f"{count} branches, more than the budget of {MAX_BRANCHES}")
    out = []
    for signs in itertools.product(*(range(s) for s in sizes)):
        d = Derivation(tuple(signs), namer)
        run(d)
        out.append(d)
    return probe.choices, out


def merge_program(branches: Sequence[Derivation], unknowns: Sequence[str],
                  wrap: Sequence[bool]) -> Program:
    """One :class:`Program` computing every branch's ``unknowns`` (shared intermediates once;
    only what the outputs need)."""
    from linkc.expr import symbol

    defs: dict[sp.Symbol, sp.Expr] = {}
    order: list[sp.Symbol] = []
    for d in branches:
        for st in d.steps:
            if st.symbol not in defs:
                defs[st.symbol] = st.expr
                order.append(st.symbol)
    outputs = []
    for b, d in enumerate(branches):
        row = []
        for k, u in enumerate(unknowns):
            if d.outputs[u].has(sp.nan):
                row.append(sp.nan)
                continue
            sym = sp.Symbol(f"_out{b}_{k}", real=True)
            defs[sym] = d.outputs[u]
            order.append(sym)
            row.append(sym)
        outputs.append(tuple(row))
    needed = needed_definitions(defs, [s for row in outputs for s in row if s is not sp.nan])
    assignments = [(s, defs[s]) for s in order if s in needed]
    free = set().union(*(e.free_symbols for _, e in assignments)) - set(defs) if assignments \
        else set()
    inputs = tuple(sorted(free, key=lambda s: s.name))
    return Program((), inputs, tuple(assignments), tuple(outputs),
                   tuple(symbol(u) for u in unknowns), tuple(wrap))


def needed_steps(d: Derivation, exprs: Iterable[sp.Expr]) -> list[Intermediate]:
    """The intermediates of ``d`` that ``exprs`` depend on, in order."""
    by_symbol = {st.symbol: st for st in d.steps}
    needed: set[sp.Symbol] = set()
    stack = [s for e in exprs for s in e.free_symbols if s in by_symbol]
    while stack:
        s = stack.pop()
        if s in needed:
            continue
        needed.add(s)
        stack.extend(x for x in by_symbol[s].expr.free_symbols if x in by_symbol)
    return [st for st in d.steps if st.symbol in needed]

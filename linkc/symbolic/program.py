"""Numeric programs of closed-form solutions: a layered, CSE'd assignment list that is
interpreted with numpy (:func:`evaluate_program`) or printed as a standalone module
(:mod:`linkc.export.python_module`). It knows nothing of inverse kinematics: a solution is
anything with ordered steps of coefficients and branches (:class:`SteppedSolution`).

Layers follow the solution's steps: the values of one unknown for every distinct choice of the
earlier steps' branches are computed together, after ``sympy.cse`` over that layer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import sympy as sp

TARGET_INDEX = {
    "x1": (0, 0), "x2": (1, 0), "x3": (2, 0),
    "y1": (0, 1), "y2": (1, 1), "y3": (2, 1),
    "z1": (0, 2), "z2": (1, 2), "z3": (2, 2),
    "O1": (0, 3), "O2": (1, 3), "O3": (2, 3),
}


def target_index(target: Any) -> dict[sp.Symbol, tuple[int, int]]:
    """Target symbol -> (row, col) of the target matrix: every entry of a generic target
    (the 12 upper entries distinct symbols, whatever their names: a model whose own names
    clash with ``x1..O3`` gets other names for them), else the entries named as
    :data:`TARGET_INDEX` where they stand (a constant loop-closure target has none)."""
    m = sp.Matrix(target)
    entries = [(m[i, j], (i, j)) for i in range(3) for j in range(4)]
    if all(e.is_Symbol for e, _ in entries) and len({e for e, _ in entries}) == 12:
        return dict(entries)
    return {e: pos for e, pos in entries if e.is_Symbol and TARGET_INDEX.get(e.name) == pos}


@dataclass(frozen=True)
class Program:
    """Straight-line code computing every branch.

    ``targets``: (symbol, (row, col)) read from the target matrix; ``inputs``: other free
    symbols (parameters, known joint variables); ``assignments``: (symbol, expression) in
    order; ``outputs[b][k]``: the symbol holding unknown ``k`` of branch ``b``.
    """

    targets: tuple[tuple[sp.Symbol, tuple[int, int]], ...]
    inputs: tuple[sp.Symbol, ...]
    assignments: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[sp.Symbol, ...], ...]
    unknowns: tuple[sp.Symbol, ...]
    wrap: tuple[bool, ...] = ()  # per unknown: an angle, wrapped into (-pi, pi] on output


class SteppedSolution(Protocol):
    """A solution in steps (:class:`linkc.symbolic.pattern_solve.Step`): each step's
    ``coefficients`` [(symbol, expr)] and ``branches`` [[(unknown, expr), ...], ...];
    ``unknowns`` in output order; ``target`` the symbolic target matrix (its entries read by
    :func:`target_index`); ``angle_unknowns`` which unknowns are angles."""

    steps: Sequence[Any]
    unknowns: tuple[sp.Symbol, ...]
    target: Any

    @property
    def angle_unknowns(self) -> tuple[bool, ...]: ...


def _cse_layer(
    exprs: list[sp.Expr], names: list[sp.Symbol], tag: str
) -> list[tuple[sp.Symbol, sp.Expr]]:
    repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(tag, real=True),
                           optimizations="basic")
    return [*repl, *zip(names, reduced, strict=True)]


class _ProgramBuilder:
    """Assignments of a layered program, with cos/sin of computed angles shared."""

    def __init__(self) -> None:
        self.assignments: list[tuple[sp.Symbol, sp.Expr]] = []
        self.value_symbol: dict[tuple[sp.Symbol, tuple[int, ...]], sp.Symbol] = {}
        self.defs: dict[sp.Symbol, sp.Expr] = {}
        self.trig: dict[sp.Symbol, tuple[sp.Expr, sp.Expr]] = {}
        self.counter = 0

    def fresh(self) -> sp.Symbol:
        self.counter += 1
        return sp.Symbol(f"_v{self.counter - 1}", real=True)

    def earlier(self, prefix: tuple[int, ...]) -> dict[sp.Symbol, sp.Symbol]:
        """Values of the unknowns solved on the branch path ``prefix``."""
        return {u: sym for (u, p), sym in self.value_symbol.items() if prefix[: len(p)] == p}

    def emit(self, pairs: list[tuple[sp.Symbol, sp.Expr]]) -> None:
        self.assignments.extend(pairs)
        self.defs.update(pairs)

    def cos_sin(self, expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """cos and sin of ``expr`` without trig calls where it is built of atan2 terms."""
        if expr.is_Symbol:
            if expr in self.defs:
                return self.trig_of(expr)
            return sp.cos(expr), sp.sin(expr)
        if expr.is_Add:
            c, s_ = sp.Integer(1), sp.Integer(0)
            for term in expr.args:
                ct, st = self.cos_sin(term)
                c, s_ = c * ct - s_ * st, s_ * ct + c * st
            return c, s_
        if expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1:
            c, s_ = self.cos_sin(expr.args[1])
            return c, -s_
        if isinstance(expr, sp.atan2):
            y, x = expr.args
            r = self.fresh()
            self.emit([(r, sp.sqrt(x**2 + y**2))])
            return x / r, y / r
        return sp.cos(expr), sp.sin(expr)

    def trig_of(self, sym: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        if sym not in self.trig:
            c, s_ = self.cos_sin(self.defs[sym])
            cs, ss = self.fresh(), self.fresh()
            self.emit([(cs, c), (ss, s_)])
            self.trig[sym] = (cs, ss)
        return self.trig[sym]

    def untrig(self, expr: sp.Expr) -> sp.Expr:
        """Replace cos/sin of already computed values by their (trig-free) symbols."""
        mapping = {}
        for f in expr.atoms(sp.sin, sp.cos):
            arg = f.args[0]
            if arg.is_Symbol and arg in self.defs:
                c, s_ = self.trig_of(arg)
                mapping[f] = c if isinstance(f, sp.cos) else s_
        return expr.xreplace(mapping) if mapping else expr

    def add_step(self, s: int, step, prefixes: list[tuple[int, ...]]) -> list[tuple[int, ...]]:
        """Emit step ``s`` for every prefix; return the prefixes extended by its branches."""
        coef_syms: dict[tuple[tuple[int, ...], sp.Symbol], sp.Symbol] = {}
        exprs, names = [], []
        for prefix in prefixes:
            subs = self.earlier(prefix)
            for sym, expr in step.coefficients:
                exprs.append(self.untrig(expr.xreplace(subs)))
                names.append(self.fresh())
                coef_syms[(prefix, sym)] = names[-1]
        if exprs:
            self.emit(_cse_layer(exprs, names, f"_c{s}_k_"))
        new_prefixes = [(*p, k) for p in prefixes for k in range(len(step.branches))]
        for position in range(len(step.branches[0])):
            unknown = step.branches[0][position][0]
            exprs, names = [], []
            for prefix in new_prefixes:
                subs = self.earlier(prefix)
                subs.update({sym: coef_syms[(prefix[:-1], sym)] for sym, _ in step.coefficients})
                exprs.append(self.untrig(step.branches[prefix[-1]][position][1].xreplace(subs)))
                names.append(self.fresh())
                self.value_symbol[(unknown, prefix)] = names[-1]
            self.emit(_cse_layer(exprs, names, f"_c{s}_{position}_"))
        return new_prefixes


def build_program(solution: SteppedSolution) -> Program:
    """Layered CSE program of a solution's branches (targets read by their matrix position).

    For every step and every distinct choice of the earlier steps' branches (a *prefix*), the
    step's coefficients are computed once, then each of its unknowns for every branch.
    """
    builder = _ProgramBuilder()
    prefixes: list[tuple[int, ...]] = [()]
    for s, step in enumerate(solution.steps):
        prefixes = builder.add_step(s, step, prefixes)
    outputs = []
    for prefix in prefixes:
        found = builder.earlier(prefix)
        outputs.append(tuple(found.get(u, sp.nan) for u in solution.unknowns))
    assignments = builder.assignments
    defined = {sym for sym, _ in assignments}
    free: set[sp.Symbol] = set()
    for _, expr in assignments:
        free |= expr.free_symbols
    free -= defined
    index = target_index(solution.target)
    ordered = sorted(free, key=lambda s: s.name)
    targets = tuple((s, index[s]) for s in ordered if s in index)
    inputs = tuple(s for s in ordered if s not in index)
    wrap = tuple(getattr(solution, "angle_unknowns", ()) or ())
    return Program(targets, inputs, tuple(assignments), tuple(outputs), solution.unknowns, wrap)


# --- interpretation -------------------------------------------------------------------------

_UNARY = {sp.sin: np.sin, sp.cos: np.cos, sp.tan: np.tan, sp.asin: np.arcsin,
          sp.acos: np.arccos, sp.atan: np.arctan, sp.exp: np.exp, sp.log: np.log,
          sp.Abs: np.abs, sp.sign: np.sign}


def evaluate_expression(expr: sp.Expr, env: Mapping[sp.Symbol, Any]) -> Any:
    """Evaluate a sympy expression with numpy over ``env`` (symbol -> scalar or array)."""
    if expr.is_Symbol:
        return env[expr]
    if expr.is_Number or expr is sp.pi or expr.is_NumberSymbol:
        return float(expr)
    if expr.is_Add:
        args = [evaluate_expression(a, env) for a in expr.args]
        out = args[0]
        for x in args[1:]:
            out = out + x
        return out
    if expr.is_Mul:
        args = [evaluate_expression(a, env) for a in expr.args]
        out = args[0]
        for x in args[1:]:
            out = out * x
        return out
    if expr.is_Pow:
        base, exp = expr.args
        x = evaluate_expression(base, env)
        if exp == sp.Rational(1, 2):
            return np.sqrt(x)
        if exp == sp.Rational(-1, 2):
            return 1.0 / np.sqrt(x)
        if exp == -1:
            return 1.0 / x
        if exp.is_Integer and 0 < exp <= 4:
            out = x
            for _ in range(int(exp) - 1):
                out = out * x
            return out
        return np.power(x, evaluate_expression(exp, env))
    if isinstance(expr, sp.atan2):
        y, x = (evaluate_expression(a, env) for a in expr.args)
        return np.arctan2(y, x)
    func = _UNARY.get(type(expr))
    if func is not None:
        return func(evaluate_expression(expr.args[0], env))
    raise TypeError(f"cannot evaluate {expr.func.__name__} numerically")


def evaluate_program(
    program: Program, targets: np.ndarray | None, inputs: Mapping[str, Any], chunk: int = 4096
) -> np.ndarray:
    """Run ``program``: targets (N, 4, 4) or None, inputs by name (scalars or (N,) arrays).

    Returns (N, branches, dof) with NaN in every entry of a branch that is not real there.
    """
    n = 1
    env: dict[sp.Symbol, Any] = {}
    if targets is not None:
        targets = np.asarray(targets, dtype=float)
        if targets.ndim == 2:
            targets = targets[None]
        n = targets.shape[0]
        for sym, (i, j) in program.targets:
            env[sym] = targets[:, i, j]
    elif program.targets:
        raise ValueError("this solution needs a target matrix")
    for sym in program.inputs:
        if sym.name not in inputs:
            raise KeyError(sym.name)
        value = np.asarray(inputs[sym.name], dtype=float)
        if value.ndim:
            n = max(n, value.shape[0])
        env[sym] = value
    out = np.empty((n, len(program.outputs), len(program.unknowns)))
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        block = {s: (v[start:stop] if np.ndim(v) else v) for s, v in env.items()}
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            for sym, expr in program.assignments:
                block[sym] = evaluate_expression(expr, block)
        for b, row in enumerate(program.outputs):
            for k, sym in enumerate(row):
                out[start:stop, b, k] = np.nan if sym is sp.nan else block[sym]
    from linkc.numeric.straight_line import finish_branches

    return finish_branches(out, program.wrap)


def needed_definitions(defs: Mapping[Any, Any], roots: Any) -> set[Any]:
    """The symbols of ``defs`` (symbol -> expression) that the ``roots`` depend on,
    directly or through other definitions (roots that are definitions included)."""
    needed: set[Any] = set()
    stack = [s for s in roots if s in defs]
    while stack:
        s = stack.pop()
        if s in needed:
            continue
        needed.add(s)
        stack.extend(x for x in defs[s].free_symbols if x in defs and x not in needed)
    return needed


class _LineWriter:
    """Writes :func:`evaluate_expression` as straight-line source: one statement per
    compound node (a node met again, the same object, is read back), constants as
    ``_c[k]``."""

    def __init__(self, names: Mapping[sp.Symbol, str]) -> None:
        self.names = dict(names)
        self.lines: list[str] = []
        self.constants: list[float] = []
        self.memo: dict[int, tuple[sp.Expr, str]] = {}  # id -> (node kept alive, name)

    def constant(self, value: float) -> str:
        self.constants.append(value)
        return f"_c[{len(self.constants) - 1}]"

    def value(self, expr: sp.Expr) -> str:
        """The identifier (or constant) holding ``expr``'s value, as evaluate_expression
        computes it."""
        if expr.is_Symbol:
            return self.names[expr]
        if expr.is_Number or expr is sp.pi or expr.is_NumberSymbol:
            return self.constant(float(expr))
        known = self.memo.get(id(expr))
        if known is not None:
            return known[1]
        text = self._text(expr)
        name = f"_t{len(self.memo)}"
        self.lines.append(f"    {name} = {text}")
        self.memo[id(expr)] = (expr, name)
        return name

    def _text(self, expr: sp.Expr) -> str:
        if expr.is_Add or expr.is_Mul:  # left to right, as the loops of evaluate_expression
            return (" + " if expr.is_Add else " * ").join(self.value(a) for a in expr.args)
        if expr.is_Pow:
            base, exp = expr.args
            x = self.value(base)
            if exp == sp.Rational(1, 2):
                return f"_np.sqrt({x})"
            if exp == sp.Rational(-1, 2):
                return f"{self.constant(1.0)} / _np.sqrt({x})"
            if exp == -1:
                return f"{self.constant(1.0)} / {x}"
            if exp.is_Integer and 0 < exp <= 4:
                return " * ".join([x] * int(exp))
            return f"_np.power({x}, {self.value(exp)})"
        if isinstance(expr, sp.atan2):
            y, x = (self.value(a) for a in expr.args)
            return f"_np.arctan2({y}, {x})"
        func = _UNARY.get(type(expr))
        if func is not None:
            return f"_np.{func.__name__}({self.value(expr.args[0])})"
        raise TypeError(f"cannot evaluate {expr.func.__name__} numerically")


def straight_line(args: Sequence[sp.Symbol], assignments: Sequence[tuple[sp.Symbol, sp.Expr]],
                  outputs: Sequence[sp.Expr]):
    """Generated code ``run(*args) -> tuple(outputs)`` evaluating ``assignments`` in order
    (:class:`linkc.numeric.straight_line.StraightLine`; the same numbers as
    :func:`evaluate_expression` over them); None when an expression cannot be written (the
    caller then interprets)."""
    from linkc.numeric.straight_line import StraightLine

    writer = _LineWriter({s: f"_a{k}" for k, s in enumerate(args)})
    try:
        for sym, expr in assignments:
            writer.names[sym] = writer.value(expr)
        results = [writer.value(e) for e in outputs]
    except (KeyError, TypeError, RecursionError):
        return None
    source = "\n".join([f"def run({', '.join(f'_a{k}' for k in range(len(args)))}):",
                        *writer.lines, f"    return ({', '.join(results)},)", ""])
    code = StraightLine(source, writer.constants)
    try:
        code.function()  # compiled once here: the caller runs it
    except (SyntaxError, RecursionError, MemoryError, ValueError):
        return None
    return code


def compile_program(program: Program):
    """``program`` as generated code (:class:`linkc.numeric.straight_line.CompiledProgram`,
    the same numbers as :func:`evaluate_program`); None when it cannot be written."""
    from linkc.numeric.straight_line import CompiledProgram

    args = [s for s, _ in program.targets] + list(program.inputs)
    outputs = [sym for row in program.outputs for sym in row]
    code = straight_line(args, program.assignments, outputs)
    if code is None:
        return None
    return CompiledProgram(code, tuple(ij for _, ij in program.targets),
                           tuple(s.name for s in program.inputs), len(program.outputs),
                           len(program.unknowns), tuple(program.wrap))

"""The resolved closed form of a linkage's reference branch, evaluated on whole arrays.

:class:`ClosedModel` turns the units of a :class:`~linkc.symbolic.closed_form.ClosedFormLinkage`
on the branch of the model's reference assembly (the branch the numeric continuation keeps:
sign(det J_u) and the closed form's assembly signs change together, at a dead point) into
numpy functions of broadcastable arrays: parameters as per-design columns (R, 1), driver
values as per-frame rows (1, F), so that every expression node is one array operation over
designs x frames. Only the outputs asked for (and what later units need) are computed.

Each function also returns the *margins* of the branch: the arguments of its square roots
(and ``1 - a**2`` of its ``acos(a)`` / ``asin(a)``, the argument of its logarithms); the
branch is real exactly where every margin is >= 0 (and the outputs are finite). Margins
are what :mod:`linkc.design.closed_paths` looks at between sampled frames.

Angles are returned as computed (not wrapped): callers unwrap along their paths.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from linkc.compiler.model import Linkage


@dataclass(frozen=True)
class UnitFunction:
    """One unit on its reference branch: ``fn(*inputs)`` -> outputs then margins."""

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    margins: int
    fn: Callable[..., list]


@dataclass
class Evaluation:
    """Values (name -> array) of the outputs asked for, the margins (arrays) and ``ok``
    (bool array of the broadcast shape): the branch is real and the outputs finite."""

    values: dict[str, Any]
    margins: list[Any]
    ok: np.ndarray


class ClosedModel:
    """The reference branch of ``cf`` (a resolved, available closed form of ``linkage``)."""

    def __init__(self, linkage: Linkage, cf: Any) -> None:
        self.lk = linkage
        self.cf = cf
        self.branch = cf.branches[cf.reference_branch]
        self.provided: dict[str, int] = {}
        self.is_angle: dict[str, bool] = {}
        for k, u in enumerate(cf.units):
            for name, angle in zip(u.outputs, u.angles, strict=True):
                self.provided[name] = k
                self.is_angle[name] = bool(angle)
        self._functions: dict[frozenset[str], list[UnitFunction]] = {}
        lk = linkage
        #: loop-closing variables no unit gives (loops solved by a template): from the loop
        #: pose at the closed-form states, name -> whether it is an angle
        self.from_pose = _pose_closing(lk, self.provided)
        #: how inputs vary in a motion evaluation (parameters per design, drivers per frame)
        self.levels = {**{n: DESIGN for n in (*lk.parameter_names, *lk.derived)},
                       **{n: FRAME for n in lk.driving_variables},
                       **{n: FULL for n in self.provided},
                       **{n: CONSTANT for n in lk.frozen}}

    @property
    def unknowns(self) -> tuple[str, ...]:
        """The loop variables the units solve (tree coordinates)."""
        return tuple(v for u in self.cf.units for v in u.unknowns)

    def functions(self, wanted: Iterable[str]) -> list[UnitFunction]:
        """Unit functions computing the ``wanted`` outputs (and the inputs later units
        need), cached per set."""
        key = frozenset(v for v in wanted if v in self.provided)
        if key not in self._functions:
            units = self.cf.units
            need = set(key)
            fns: list[UnitFunction] = []
            for k in range(len(units) - 1, -1, -1):
                u = units[k]
                fn = unit_function(u, self.branch[k], [v for v in u.outputs if v in need],
                                   self.levels)
                fns.append(fn)
                need |= {n for n in fn.inputs if n in self.provided}
            self._functions[key] = fns[::-1]
        return self._functions[key]

    def evaluate(self, env: Mapping[str, Any], wanted: Iterable[str] = (),
                 block: int = 0) -> Evaluation:
        """The closed form at ``env`` (names of parameters, derived parameters, driving
        and frozen coordinates -> scalars or broadcastable arrays). With ``block``, 2-D
        arrays are evaluated ``block`` rows at a time (intermediates stay in cache)."""
        wanted = tuple(wanted)
        rows = max((np.shape(v)[0] for v in env.values() if np.ndim(v) == 2), default=1)
        if block <= 0 or rows <= block:
            return self._evaluate(env, wanted)
        whole: Evaluation | None = None
        for a in range(0, rows, block):
            sub = {k: v[a: a + block] if np.ndim(v) == 2 and np.shape(v)[0] == rows else v
                   for k, v in env.items()}
            part = self._evaluate(sub, wanted)
            if whole is None:
                whole = Evaluation({k: _room(v, rows) for k, v in part.values.items()},
                                   [_room(m, rows) for m in part.margins], _room(part.ok, rows))
            for k, v in part.values.items():
                _fill(whole.values[k], v, a)
            for j, m in enumerate(part.margins):
                _fill(whole.margins[j], m, a)
            _fill(whole.ok, part.ok, a)
        assert whole is not None
        return whole

    def _evaluate(self, env: Mapping[str, Any], wanted: tuple[str, ...]) -> Evaluation:
        scope = dict(env)
        values: dict[str, Any] = {}
        margins: list[Any] = []
        finite: list[Any] = []
        with np.errstate(all="ignore"):
            for f in self.functions(wanted):
                got = f.fn(*(scope[n] for n in f.inputs))
                for name, v in zip(f.outputs, got[: len(f.outputs)], strict=True):
                    scope[name] = values[name] = v
                    finite.append(np.isfinite(v))
                margins.extend(got[len(f.outputs):])
        checks = [m >= 0.0 for m in margins] + finite
        shape = np.broadcast_shapes(*(np.shape(c) for c in checks)) if checks else ()
        ok = np.ones(shape, dtype=bool)
        for c in checks:
            ok &= c
        return Evaluation(values, margins, ok)


def _room(v: Any, rows: int) -> Any:
    """Space for a result of ``rows`` rows shaped as the block result ``v`` (a number or a
    (1, K) row is the same for every block: kept as it is)."""
    if np.ndim(v) < 2 or np.shape(v)[0] == 1:
        return v
    return np.empty((rows, *np.shape(v)[1:]), dtype=np.asarray(v).dtype)


def _fill(whole: Any, part: Any, start: int) -> None:
    if isinstance(whole, np.ndarray) and whole is not part and np.ndim(whole) == 2 \
            and whole.shape[0] > 1:
        whole[start: start + np.shape(part)[0]] = part


def _pose_closing(lk: Linkage, provided: Mapping[str, int]) -> dict[str, bool]:
    from linkc.joint_types import get

    out = {}
    for lp in lk.loops:
        kinds = get(lp.joint_type).freedoms
        for k, name in enumerate(lp.closing_variables):
            if name not in provided:
                out[name] = kinds[k] == "R"
    return out


def margin_expressions(exprs: Iterable[Any]) -> list[Any]:
    """The real-solution margins of sympy expressions (each >= 0 where they are real)."""
    import sympy as sp

    out: list[Any] = []
    for expr in exprs:
        for node in sp.preorder_traversal(expr):
            m = None
            if node.is_Pow and node.exp.is_Rational and not node.exp.is_Integer \
                    and node.exp.q % 2 == 0:
                m = node.base
            elif isinstance(node, (sp.acos, sp.asin)):
                a = node.args[0]
                m = (1 - a) * (1 + a)
            elif isinstance(node, sp.log):
                m = node.args[0]
            if m is not None and not m.is_number and m not in out:
                out.append(m)
    return out


#: levels of a value: a number, per design (R, 1), per frame (1, F), both (R, F)
CONSTANT, DESIGN, FRAME, FULL = 0, 1, 2, 3


def hoisted(assignments: list[tuple[Any, Any]], levels: Mapping[str, int]
            ) -> list[tuple[Any, Any]]:
    """``assignments`` with the per-design (and per-frame) factors and terms of every
    product and sum over designs x frames computed first, as their own assignments
    (``l2*(a - b)/k3`` becomes ``g = l2/k3; g*(a - b)``): one (R, F) operation per
    remaining factor or term. ``levels`` gives the inputs' levels by name."""
    import sympy as sp

    level: dict[Any, int] = {}
    out: list[tuple[Any, Any]] = []
    fresh = iter(sp.numbered_symbols("_lift", real=True))

    def lv(e: Any) -> int:
        v = CONSTANT
        for s in e.free_symbols:
            v |= level.get(s, levels.get(s.name, FULL))
        return v

    def lift(group: list[Any], op: Any) -> list[Any]:
        if len(group) < 2:
            return group
        sym = next(fresh)
        out.append((sym, op(*group)))
        level[sym] = lv(out[-1][1])
        return [sym]

    def visit(e: Any) -> Any:
        if e.is_Atom or not e.args:
            return e
        args = [visit(a) for a in e.args]
        if (e.is_Mul or e.is_Add) and lv(e) == FULL:
            op = sp.Mul if e.is_Mul else sp.Add
            design = [a for a in args if lv(a) in (CONSTANT, DESIGN)]
            frame = [a for a in args if lv(a) == FRAME]
            rest = [a for a in args if lv(a) == FULL]
            return op(*lift(design, op), *lift(frame, op), *rest, evaluate=False)
        return e.func(*args)

    for sym, expr in assignments:
        new = visit(expr)
        out.append((sym, new))
        level[sym] = lv(new)
    return out


def unit_function(u: Any, branch: int, outputs: list[str],
                  levels: Mapping[str, int] | None = None) -> UnitFunction:
    """Unit ``u`` on ``branch``: the ``outputs`` asked for, then the branch's margins
    (products and sums rearranged by :func:`hoisted` for the input ``levels``)."""
    import sympy as sp

    from linkc.symbolic.closed_form_units import lambdify_program
    from linkc.symbolic.program import Program, needed_definitions

    program = u.program
    defs = dict(program.assignments)
    order = [s for s, _ in program.assignments]
    row = program.outputs[branch]
    every = needed_definitions(defs, [s for s in row if s is not sp.nan])
    margins = margin_expressions(defs[s] for s in order if s in every)
    msyms = [sp.Symbol(f"_margin{i}", real=True) for i in range(len(margins))]
    chosen = [row[u.outputs.index(name)] for name in outputs]
    roots = set(chosen) | {x for m in margins for x in m.free_symbols}
    needed = needed_definitions(defs, roots)
    assignments = [(s, defs[s]) for s in order if s in needed]
    assignments += list(zip(msyms, margins, strict=True))
    if levels is not None:
        assignments = hoisted(assignments, levels)
    free: set[Any] = set()
    for _, e in assignments:
        free |= e.free_symbols
    free |= {s for s in chosen if s not in defs}
    free -= {s for s, _ in assignments}
    inputs = tuple(sorted(free, key=lambda s: s.name))
    sub = Program((), inputs, tuple(assignments), (tuple(chosen) + tuple(msyms),), ())
    fn = lambdify_program(sub)

    def call(*args: Any) -> list:
        return list(fn(*args)[0])

    return UnitFunction(tuple(s.name for s in inputs), tuple(outputs), len(margins), call)


def parameter_env(linkage: Linkage, P: np.ndarray, column: bool = True) -> dict[str, Any]:
    """Simple and derived parameter values of the designs ``P`` (R, P): a float where
    every design agrees, else an (R, 1) column (``column``) or an (R,) array."""
    from linkc.design.params import parameter_function

    P = np.asarray(P, dtype=float)
    cols = [P[:, j] for j in range(P.shape[1])]
    names = list(linkage.parameter_names)
    if linkage.derived:
        derived = parameter_function(linkage, [linkage.derived[k] for k in linkage.derived])(P)
        cols += [derived[:, j] for j in range(derived.shape[1])]
        names += list(linkage.derived)
    env: dict[str, Any] = {}
    for name, c in zip(names, cols, strict=True):
        if c.size and np.all(c == c[0]):
            env[name] = float(c[0])
        else:
            env[name] = np.ascontiguousarray(c)[:, None] if column else c
    return env


def coordinate_env(linkage: Linkage) -> dict[str, float]:
    """Every tree coordinate at its reference value (frozen ones stay there)."""
    x = linkage.reference.x
    return {name: float(x[linkage.index[name]]) for name in linkage.coordinates}


def resolve_closed_model(linkage: Linkage) -> tuple[ClosedModel | None, str]:
    """The closed model of ``linkage``, or None and why there is none."""
    from linkc.symbolic.closed_form import resolve_closed_form

    cf = resolve_closed_form(linkage)
    if not cf.available:
        return None, str(cf.reason)
    if cf.reference_branch is None:
        return None, "no closed-form branch reproduces the model's reference assembly"
    return ClosedModel(linkage, cf), ""

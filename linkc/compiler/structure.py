"""The kinematic structure of a resolved model: links, graph, coordinates and kernels.

This is the first half of compilation (the second, :mod:`linkc.compiler.closure`, analyses
the loops): the kinematic graph and its spanning tree, the coordinates (tree-pair joint
variables in definition order, then implicit variables), the parameter-dependent constants
(joint markers, the placement, joint offsets; derived parameters substituted), the numeric
:class:`~linkc.compiler.kinematics.Kernel` over them, the simple parameters' values and the
model's length scale. Angles in radians, lengths in model units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy

from linkc import joint_types
from linkc.compiler.constants import KernelConstants
from linkc.compiler.graph import KinematicGraph, build_graph
from linkc.compiler.implicit import ImplicitSystem, implicit_system
from linkc.compiler.kinematics import Factor, Kernel, LoopKernel, StepKernel
from linkc.compiler.model import PairInfo
from linkc.compiler.pairs import base_pair, expand_derived, pair_factors
from linkc.compiler.resolved import ResolvedModel, ResolvedPair
from linkc.compiler.serial import Deferred, lambdify_numpy
from linkc.compiler.values import parameter_values
from linkc.errors import CompileError
from linkc.expr import as_expr, symbol


@dataclass(frozen=True)
class KinematicStructure:
    """Everything about a linkage that does not need its loops solved.

    ``pairs`` starts with the Base pair (index 0); ``coordinates``/``kinds`` ("R", "T",
    "I" implicit) index ``State.x``; ``structure`` holds per constant matrix its value where
    it does not depend on the parameters and NaN where it does (for generated code).
    """

    model: ResolvedModel
    pairs: tuple[ResolvedPair, ...]
    links: tuple[str, ...]
    graph: KinematicGraph
    coordinates: tuple[str, ...]
    kinds: tuple[str, ...]
    n_tree: int
    kernel: Kernel
    structure: tuple[np.ndarray, ...]
    p0: np.ndarray
    length_scale: float
    implicit: ImplicitSystem | None
    pair_infos: tuple[PairInfo, ...]

    @property
    def closing_pairs(self) -> list[ResolvedPair]:
        return [self.pairs[k] for k in self.graph.closing]

    @property
    def loop_scales(self) -> list[float]:
        """Per loop: its own length scale, the largest translation of the constants on its
        paths (its joint markers and the tree steps between them); closure rows are scaled
        by it, so a small loop far from the origin is judged by its own size."""
        mats, _ = self.kernel.constants(self.p0)
        out = []
        for li, k in enumerate(self.graph.closing):
            lk = self.kernel.loops[li]
            consts = [lk.lower_marker, lk.upper_marker]
            down_lower, down_upper = self.graph.loop_path(k)
            for step in (*down_lower, *down_upper):
                consts += [f.const for f in self.kernel.steps[step].factors if f.motion is None]
            scale = max([float(np.linalg.norm(mats[c][:3, 3])) for c in consts] + [0.0])
            out.append(scale if scale > 0 else self.length_scale)
        return out

    @property
    def col_scale(self) -> np.ndarray:
        """Per coordinate: the length scale for translations, 1 otherwise."""
        return np.array([self.length_scale if k == "T" else 1.0 for k in self.kinds])


def build_structure(model: ResolvedModel) -> KinematicStructure:
    """The kinematic structure of ``model``; raises a located :class:`CompileError`."""
    pairs = (base_pair(model), *model.pairs)
    links = _links(model)
    graph = build_graph(links, [(p.lower, p.upper) for p in pairs], [p.location for p in pairs])
    coords, kinds = _coordinates(model, pairs, graph)
    n_tree = len(coords)
    implicit_vars = [v for blk in model.implicit for v in blk.variables]
    coords += implicit_vars
    kinds += ["I"] * len(implicit_vars)
    derived = expand_derived(model.derived)
    table = _ConstantTable(derived)
    kernel = _kernel(model, pairs, graph, links, coords, n_tree, table)
    p0 = _parameter_values(model)
    table.check_rigid(kernel, p0, pairs)
    mats, _ = kernel.constants(p0)
    scale = max([float(np.linalg.norm(a[:3, 3])) for a in mats] + [0.0])
    return KinematicStructure(
        model=model, pairs=pairs, links=tuple(links), graph=graph, coordinates=tuple(coords),
        kinds=tuple(kinds), n_tree=n_tree, kernel=kernel, structure=tuple(table.structure()),
        p0=p0, length_scale=scale if scale > 0 else 1.0,
        implicit=implicit_system(model.implicit, coords, tuple(model.parameters), derived),
        pair_infos=tuple(_pair_infos(model, pairs, set(graph.closing), p0, derived)),
    )


def _links(model: ResolvedModel) -> list[str]:
    links = [model.ground, model.workbench]
    for pr in model.pairs:
        for ln in (pr.lower, pr.upper):
            if ln not in links:
                links.append(ln)
    return links


def _coordinates(model: ResolvedModel, pairs: tuple[ResolvedPair, ...],
                 graph: KinematicGraph) -> tuple[list[str], list[str]]:
    """Tree-pair joint variables in definition order (a common variable of attached
    instances is one coordinate) and their kinds."""
    closing = set(graph.closing)
    coords: list[str] = []
    kinds: list[str] = []
    for k, pr in enumerate(pairs):
        if k in closing:
            continue
        freedoms = joint_types.get(pr.type, pr.location).freedoms
        for kind, v in zip(freedoms, pr.variables, strict=True):
            if v in coords:
                if kinds[coords.index(v)] != kind:
                    raise CompileError(f"the shared variable {v!r} moves a rotation in one "
                                       "pair and a translation in another", pr.location)
                continue
            coords.append(v)
            kinds.append(kind)
    for k in closing:
        shared = [v for v in pairs[k].variables if v in coords]
        if shared:
            raise CompileError(f"the variable {shared[0]!r} of loop-closing pair "
                               f"{pairs[k].name!r} is also a tree joint variable: "
                               "a shared (common) variable must belong to tree pairs",
                               pairs[k].location)
    return coords, kinds


class _ConstantTable:
    """The parameter-dependent constants of the kernels: 4x4 matrices and scalar offsets,
    each remembered with the pair it comes from (for located errors)."""

    def __init__(self, derived: dict[sympy.Symbol, sympy.Expr]) -> None:
        self.derived = derived
        self.mats: list[sympy.Matrix] = []
        self.scalars: list[sympy.Expr] = []
        self.mat_pairs: list[int] = []
        self.scalar_pairs: list[int] = []

    def matrix(self, mat: sympy.Matrix, pair: int) -> int:
        self.mats.append(sympy.Matrix(mat).xreplace(self.derived))
        self.mat_pairs.append(pair)
        return len(self.mats) - 1

    def scalar(self, e: sympy.Expr | None, pair: int) -> int:
        if e is None or e == 0:
            return -1
        self.scalars.append(as_expr(e).xreplace(self.derived))
        self.scalar_pairs.append(pair)
        return len(self.scalars) - 1

    def constants_fn(self, model: ResolvedModel, pairs: tuple[ResolvedPair, ...]):
        """``p (P,) -> (matrices, scalars)``: numbers where a constant does not depend on
        the parameters, the other entries lambdified once (with CSE)."""
        param_syms = [symbol(n) for n in model.parameters]
        allowed = set(param_syms)
        everything = self.mats + [sympy.Matrix([s]) for s in self.scalars]
        for i, mat in enumerate(everything):
            extra = {s for s in mat.free_symbols if s not in allowed}
            if extra:
                names = ", ".join(sorted(str(s) for s in extra))
                pair = (self.mat_pairs + self.scalar_pairs)[i]
                raise CompileError(f"a marker or offset of pair {pairs[pair].name!r} uses "
                                   f"{names}, which is not a simple or derived parameter",
                                   pairs[pair].location)
        # only the entries that depend on parameters are generated code; the parameters are
        # renamed first (qualified names such as "fb0.l1" are not identifiers)
        safe = [sympy.Symbol(f"p{i}", real=True) for i in range(len(param_syms))]
        ren = dict(zip(param_syms, safe, strict=True))
        base = self.structure()
        where = [(m, int(i), int(j)) for m, arr in enumerate(base)
                 for i, j in np.argwhere(np.isnan(arr))]
        exprs = [self.mats[m][i, j].xreplace(ren) for m, i, j in where]
        exprs += [as_expr(e).xreplace(ren) for e in self.scalars]
        fn = lambdify_numpy(safe, exprs, cse=True) if exprs else None
        owners = self.mat_pairs + self.scalar_pairs
        return KernelConstants(
            base, where, fn, [(pairs[k].name, pairs[k].location) for k in owners],
            Deferred((tuple(self.mats) + tuple(self.scalars), tuple(param_syms))))

    def structure(self) -> list[np.ndarray]:
        """Per matrix: the entry where it is a number, NaN where it depends on parameters
        (or has no float value: it is then evaluated, and checked, with the others)."""
        return [np.array([[_float(e) if not e.free_symbols else np.nan for e in row]
                          for row in mat.tolist()]) for mat in self.mats]

    def check_rigid(self, kernel: Kernel, p0: np.ndarray,
                    pairs: tuple[ResolvedPair, ...]) -> None:
        mats, _ = kernel.constants(p0)
        for a, pair in zip(mats, self.mat_pairs, strict=True):
            r = a[:3, :3]
            if not (np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.allclose(a[3], [0, 0, 0, 1])
                    and np.linalg.det(r) > 0):
                pr = pairs[pair]
                what = "the placement" if pair == 0 else f"a joint marker of pair {pr.name!r}"
                raise CompileError(f"{what} is not a rigid transform (its rotation part must be "
                                   "orthonormal with determinant +1)", pr.location)


def _kernel(model: ResolvedModel, pairs: tuple[ResolvedPair, ...], graph: KinematicGraph,
            links: list[str], coords: list[str], n_tree: int, table: _ConstantTable) -> Kernel:
    """Tree steps and loop kernels over the constant table."""
    cindex = {n: i for i, n in enumerate(coords)}
    steps = []
    for st in graph.tree:
        facs = []
        for f in pair_factors(pairs[st.pair], st.forward):
            if f.matrix is not None:
                facs.append(Factor(const=table.matrix(f.matrix, st.pair)))
            else:
                facs.append(Factor(motion=f.motion, coord=cindex[f.variable], sign=f.sign,
                                   offset=table.scalar(f.offset, st.pair)))
        steps.append(StepKernel(st.parent, st.child, tuple(facs)))
    loop_kernels = []
    for k in graph.closing:
        pr = _closing_pair(pairs[k])
        loop_kernels.append(LoopKernel(graph.edges[k].lower, graph.edges[k].upper,
                                       table.matrix(pr.lower_marker, k),
                                       table.matrix(pr.upper_marker, k)))
    return Kernel(len(links), n_tree, tuple(steps), tuple(loop_kernels),
                  table.constants_fn(model, pairs))


def _closing_pair(pr: ResolvedPair) -> ResolvedPair:
    """``pr``, checked to be able to close a loop (joint markers and closure rows)."""
    if pr.dh is not None:
        raise CompileError(
            f"pair {pr.name!r} closes a loop; Denavit-Hartenberg pairs can only be "
            "open (tree) pairs: give it joint markers instead", pr.location)
    if not joint_types.get(pr.type, pr.location).closes_loops:
        raise CompileError(
            f"pair {pr.name!r} closes a loop, but a {pr.type} pair has no loop-closure "
            "equations: it can only be an open (tree) pair; list it before another "
            "pair of the loop so that one closes it", pr.location)
    return pr


def _float(e: sympy.Expr) -> float:
    try:
        value = float(e)
    except (TypeError, ValueError, ArithmeticError):
        return np.nan
    return value if np.isfinite(value) else np.nan


def _parameter_values(model: ResolvedModel) -> np.ndarray:
    """Values of the simple parameters (each a number, or an expression of earlier ones),
    every simple and derived parameter finite and real, or a located error."""
    return parameter_values(model, [symbol(n) for n in model.parameters])


def _pair_infos(model: ResolvedModel, pairs: tuple[ResolvedPair, ...], closing: set[int],
                p0: np.ndarray, derived: dict[sympy.Symbol, sympy.Expr]) -> list[PairInfo]:
    vals = dict(zip([symbol(n) for n in model.parameters], p0, strict=True))

    def num(e: sympy.Expr) -> float:
        return float(as_expr(e).xreplace(derived).xreplace(vals))

    return [PairInfo(
        name=pr.name, type=pr.type, lower=pr.lower, upper=pr.upper,
        variables=tuple(pr.variables), loop_closing=k in closing, location=pr.location,
        limits={v: (num(a), num(b)) for v, (a, b) in pr.limits.items()},
        pose={v: num(e) for v, e in pr.pose.items()},
    ) for k, pr in enumerate(pairs)]

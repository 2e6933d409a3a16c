"""The compiled, immutable :class:`Linkage` (the Model of the Model/Data split) and the
:class:`State` that solvers read and write (the Data).

Coordinates are the joint variables of the spanning-tree pairs (definition order) followed
by the implicit derived parameters. Angles in radians, lengths in model units.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.compiler.constraints import Equation
from linkc.compiler.graph import KinematicGraph
from linkc.compiler.kinematics import ClosureRow, Kernel
from linkc.errors import Location
from linkc.expr import as_expr

if TYPE_CHECKING:
    import sympy

    from linkc.compiler.resolved import ResolvedModel


@dataclass(frozen=True)
class PairInfo:
    """A kinematic pair of the compiled linkage (index 0 is the Base pair)."""

    name: str
    type: str
    lower: str
    upper: str
    variables: tuple[str, ...]
    loop_closing: bool
    location: Location
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    pose: dict[str, float] = field(default_factory=dict)  # JointPose offsets (radians/lengths)


@dataclass(frozen=True)
class Loop:
    """A fundamental loop, closed by ``pair``; the audit trail of its equations."""

    pair: str
    pair_index: int
    joint_type: str
    equations_generated: tuple[Equation, ...]
    selected: tuple[int, ...]  # indices into equations_generated, the non-redundant ones
    dropped: tuple[int, ...]  # redundant ones (checked to vanish at sampled poses)
    redundancy_residual: float | None  # largest |dropped equation| seen; None: unchecked
    loop_variables: tuple[str, ...]
    closing_variables: tuple[str, ...]  # the closing pair's own joint variables
    location: Location


@dataclass(frozen=True)
class ImplicitSystem:
    """Implicit derived parameters: ``fn(x, p) -> (F (N, m), J (N, m, n))``."""

    variables: tuple[str, ...]
    equations: tuple[Any, ...]  # sympy expressions (== 0)
    fn: Any


@dataclass(frozen=True)
class State:
    """One pose: coordinate values ``x`` (n,) and simple parameter values ``p`` (P,)."""

    x: np.ndarray
    p: np.ndarray

    def with_x(self, x: np.ndarray) -> State:
        return replace(self, x=np.asarray(x, dtype=float))


@dataclass(frozen=True, eq=False)
class Linkage:
    """A compiled linkage. Never changes after compilation; holds no current pose except
    the immutable ``reference`` state (the assembled ``drive:`` pose, which fixes the
    assembly mode)."""

    name: str
    path: str
    ground: str
    workbench: str
    length_unit: str
    links: tuple[str, ...]
    pairs: tuple[PairInfo, ...]
    graph: KinematicGraph
    parameter_names: tuple[str, ...]
    derived: dict[str, Any]  # name -> sympy expression in simple parameters
    coordinates: tuple[str, ...]
    coordinate_kinds: tuple[str, ...]  # "R" / "T" per tree coordinate, "I" implicit
    n_tree: int
    driving_variables: tuple[str, ...]
    frozen: tuple[str, ...]
    loops: tuple[Loop, ...]
    kernel: Kernel
    rows: tuple[tuple[ClosureRow, ...], ...]  # selected rows per loop
    implicit: ImplicitSystem | None
    reference: State
    length_scale: float
    resolved: ResolvedModel
    warnings: tuple[Any, ...] = ()
    #: generated straight-line residual/Jacobian of the pose system (codegen.PoseSystem)
    pose_system: Any = None

    # ----------------------------------------------------------------- derived views
    @property
    def mobility(self) -> int:
        return len(self.driving_variables)

    @cached_property
    def index(self) -> dict[str, int]:
        """Coordinate name -> index into ``State.x``."""
        return {n: i for i, n in enumerate(self.coordinates)}

    @cached_property
    def link_index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.links)}

    @cached_property
    def driving_index(self) -> np.ndarray:
        return np.array([self.index[n] for n in self.driving_variables], dtype=int)

    @cached_property
    def unknown_index(self) -> np.ndarray:
        """Coordinates solved for at a pose: loop variables, then implicit variables."""
        names = [v for lp in self.loops for v in lp.loop_variables]
        if self.implicit is not None:
            names += list(self.implicit.variables)
        return np.array([self.index[n] for n in names], dtype=int)

    @cached_property
    def col_scale(self) -> np.ndarray:
        return np.array([self.length_scale if k == "T" else 1.0 for k in self.coordinate_kinds])

    @cached_property
    def closing_variables(self) -> tuple[str, ...]:
        return tuple(v for lp in self.loops for v in lp.closing_variables)

    @cached_property
    def variables(self) -> tuple[str, ...]:
        """Every joint variable, in pair definition order."""
        return tuple(v for p in self.pairs for v in p.variables)

    def parameter_values(self, state: State | None = None) -> dict[str, float]:
        """Simple parameter values at ``state`` (default: the reference state)."""
        st = state or self.reference
        return dict(zip(self.parameter_names, map(float, st.p), strict=True))

    def expression_values(self, state: State | None = None) -> dict[str, float]:
        """Values of every name an expression of the model may use at ``state``: simple
        and derived parameters and every joint/implicit variable."""

        from linkc.expr import symbol

        st = state or self.reference
        out = self.parameter_values(st)
        subs = {symbol(k): v for k, v in out.items()}
        for name, expr in self.derived.items():
            value = float(as_expr(expr).xreplace(subs))
            out[name] = value
            subs[symbol(name)] = value
        out.update(self.variable_values(st))
        return out

    # ----------------------------------------------------------------- numeric kernels
    def system(self, p: np.ndarray):
        """The square pose system at parameters ``p``: selected closure rows of every loop
        plus implicit equations, as ``fn(x) -> (F, J)`` batched over x (N, n)."""
        rows = [list(r) for r in self.rows]
        fast = self.pose_system
        mats, scalars = self.kernel.constants(p)
        consts = fast.system.bind(mats, scalars) if fast is not None else None

        def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            if fast is not None:
                f, jac = fast.evaluate(x, consts=consts)
            else:
                f, jac, _ = self.kernel.closure(x, p, rows)
            jac = _pad(jac, x.shape[1])
            if self.implicit is not None:
                fi, ji = self.implicit.fn(x, p)
                f = np.concatenate([f, fi], axis=1)
                jac = np.concatenate([jac, ji], axis=1)
            return f, jac

        return fn

    def forward(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """``T_ground_link`` (N, L, 4, 4) and each loop's relative marker pose E (N, 4, 4)
        for coordinates ``x`` (N, n) at parameters ``p``."""
        mats, scalars = self.kernel.constants(p)
        if self.pose_system is not None:
            return self.pose_system.forward(x, mats, scalars)
        t, _ = self.kernel.forward(x[:, : self.n_tree], p)
        return t, [ia @ b for ia, b in self.kernel.loop_poses(t, p)]

    def link_transforms(self, state: State) -> np.ndarray:
        """``T_ground_link`` for every link, (L, 4, 4)."""
        return self.forward(state.x[None], state.p)[0][0]

    def variable_values(self, state: State) -> dict[str, float]:
        """Every joint variable (tree, closing pairs) and implicit variable at ``state``."""
        return self.variable_values_batch(state.x[None], state.p)[0]

    def variable_values_batch(
        self, x: np.ndarray, p: np.ndarray, es: list[np.ndarray] | None = None
    ) -> list[dict[str, float]]:
        """Per row of ``x``: every variable's value (closing pairs' from the loop poses)."""
        from linkc.compiler.joints import joint_values_from_transform

        if es is None:
            es = self.forward(x, p)[1]
        closing: dict[str, np.ndarray] = {}
        for lp, e in zip(self.loops, es, strict=True):
            vals = joint_values_from_transform(lp.joint_type, e)
            pair = self.pairs[lp.pair_index]
            for k, name in enumerate(lp.closing_variables):
                closing[name] = vals[:, k] - pair.pose.get(name, 0.0)
        out = []
        for i in range(x.shape[0]):
            d: dict[str, float] = {}
            for pair in self.pairs:
                for v in pair.variables:
                    d[v] = float(closing[v][i]) if v in closing else float(x[i, self.index[v]])
            if self.implicit is not None:
                for v in self.implicit.variables:
                    d[v] = float(x[i, self.index[v]])
            out.append(d)
        return out

    def residual(self, state: State) -> float:
        """Max abs loop-closure error (all generated equations, model length units for
        positions) and implicit-equation error."""
        return float(self.residual_batch(state.x[None], state.p)[0])

    def residual_batch(
        self, x: np.ndarray, p: np.ndarray, es: list[np.ndarray] | None = None
    ) -> np.ndarray:
        from linkc.compiler.constraints import GENERATED

        if es is None:
            es = self.forward(x, p)[1]
        res = np.zeros(x.shape[0])
        for lp, e in zip(self.loops, es, strict=True):
            eqs = GENERATED[lp.joint_type]
            if eqs:
                ii = [q.i for q in eqs]
                jj = [q.j for q in eqs]
                res = np.maximum(res, np.max(np.abs(e[:, ii, jj]), axis=1))
        if self.implicit is not None:
            fi, _ = self.implicit.fn(x, p)
            if fi.shape[1]:
                res = np.maximum(res, np.max(np.abs(fi), axis=1))
        return res

    # ----------------------------------------------------------------- symbolic views
    @cached_property
    def symbolic(self):
        """Symbolic link transforms and loop equations (sympy), built on first use."""
        from linkc.compiler.symbolic import SymbolicLinkage

        return SymbolicLinkage(self)


def _pad(jac: np.ndarray, n: int) -> np.ndarray:
    """Pad a tree-coordinate Jacobian (N, m, n_tree) with zero implicit columns."""
    if jac.shape[2] == n:
        return jac
    out = np.zeros(jac.shape[:2] + (n,))
    out[:, :, : jac.shape[2]] = jac
    return out


def sympy_symbols(names: tuple[str, ...]) -> list[sympy.Symbol]:
    from linkc.expr import symbol

    return [symbol(n) for n in names]

"""The compiled, immutable :class:`Linkage` (the Model of the Model/Data split) and the
:class:`State` that solvers read and write (the Data).

Coordinates are the joint variables of the spanning-tree pairs (definition order) followed
by the implicit derived parameters. Angles in radians, lengths in model units.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.compiler import immutable
from linkc.compiler.graph import KinematicGraph
from linkc.compiler.implicit import ImplicitSystem
from linkc.compiler.kinematics import ClosureRow, Kernel
from linkc.errors import LinkcError, Location
from linkc.joint_types import Equation

if TYPE_CHECKING:
    import sympy

    from linkc.compiler.resolved import GeometryItem, ResolvedModel, ResolvedMotion


#: largest value an equation dropped as redundant may take at a solved pose (relative to
#: the model's length scale); above it the pose is a false root of the selected equations
DROPPED_TOL = 1e-7


def turns_into_limits(v: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Angles ``v`` (any shape, radians) moved by whole turns into ``[lo, hi]`` where they
    are outside it and a turn fits (the same joint position); others unchanged."""
    v = np.asarray(v, dtype=float)
    moved = v + 2.0 * np.pi * np.ceil((lo - 1e-9 - v) / (2.0 * np.pi))
    fits = np.isfinite(moved) & (moved <= hi + 1e-9) & ((v < lo - 1e-9) | (v > hi + 1e-9))
    return np.where(fits, moved, v)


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
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    pose: Mapping[str, float] = field(default_factory=dict)  # JointPose offsets (rad/lengths)

    def __post_init__(self) -> None:
        object.__setattr__(self, "limits", immutable.frozen(self.limits))
        object.__setattr__(self, "pose", immutable.frozen(self.pose))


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
class State:
    """One pose: coordinate values ``x`` (n,) and simple parameter values ``p`` (P,)."""

    x: np.ndarray
    p: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", immutable.readonly(self.x))
        object.__setattr__(self, "p", immutable.readonly(self.p))

    def with_x(self, x: np.ndarray) -> State:
        return replace(self, x=x)


@dataclass(frozen=True)
class MotionValues:
    """A motion of ``motions:`` with its expressions evaluated (numbers only): keyframes
    (variable -> value, radians / model lengths), the resolution as written, traces as
    ``(link, point, location)``, the cycle time (seconds) or None, with the locations of
    :class:`~linkc.compiler.resolved.ResolvedMotion`."""

    keyframes: tuple[dict[str, float], ...]
    key_locations: tuple[Mapping[str, Location], ...]
    resolution: int | tuple[int, ...] | None
    resolution_location: Location
    trace: tuple[tuple[str, tuple[float, ...], Location], ...]
    cycle_time: float | None
    cycle_time_location: Location
    location: Location
    keyframe_locations: tuple[Location, ...]


@dataclass(frozen=True)
class GeometryValues:
    """A geometry item (as :class:`~linkc.compiler.resolved.GeometryItem`) whose
    expressions are evaluated: ``data`` holds plain numbers, dicts and tuples only."""

    kind: str
    data: Mapping[str, Any]
    location: Location
    base_dir: str = "."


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
    derived: Mapping[str, Any]  # name -> sympy expression in simple parameters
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

    def __post_init__(self) -> None:
        object.__setattr__(self, "derived", immutable.frozen(self.derived))

    # ----------------------------------------------------------------- pickling
    def __getstate__(self) -> dict[str, Any]:
        """The fields (no cached views); the sympy-bearing ones (the resolved model and the
        derived expressions) pickled apart, unpickled on first access (compile cache: a
        numeric command never imports sympy)."""
        from linkc.compiler.serial import Deferred

        d = self.__dict__
        cached = {k for k, v in vars(type(self)).items() if isinstance(v, cached_property)}
        state = {k: v for k, v in d.items() if k not in cached and k not in _DEFERRED}
        if "_deferred" in d:
            state["_deferred"] = d["_deferred"]
        else:
            state["_deferred"] = Deferred({k: d[k] for k in _DEFERRED})
        state["_derived_at_reference"] = tuple(self.derived_values(self.reference.p).items())
        state["_motions_at_reference"] = tuple(self.motion_values().items())
        state["_locations"] = immutable.frozen(dict(self.locations))
        geometry = self.geometry_values()
        state["_geometry_at_reference"] = None if geometry is None else tuple(geometry.items())
        try:
            state["_markers_at_reference"] = self.marker_values()
        except LinkcError:
            pass  # a marker that does not evaluate: exporters report it from the model
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def __getattr__(self, name: str) -> Any:
        d = self.__dict__
        if name in _DEFERRED and "_deferred" in d:
            for k, v in d["_deferred"].get().items():
                d.setdefault(k, v)
            return d[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # ----------------------------------------------------------------- derived views
    @property
    def geometry(self) -> Mapping[str, tuple[GeometryItem, ...]]:
        """The model's resolved geometry items per link."""
        return self.resolved.geometry

    @property
    def motions(self) -> Mapping[str, ResolvedMotion]:
        """The model's resolved ``motions:``, in file order."""
        return self.resolved.motions

    def geometry_values(self) -> dict[str, tuple[GeometryValues, ...]] | None:
        """Every link's geometry items (attached models' included, as
        :func:`~linkc.compiler.attach.attached_geometry`) with their expressions evaluated
        at the linkage's parameters (plain numbers, which the geometry builders take as
        they are); None when one does not evaluate or names a joint variable (the caller
        then builds from the expressions, at its state, and reports errors). From the
        pickled numbers at the reference parameters: a warm compile-cache load exports
        without sympy."""
        if "_geometry_at_reference" in self.__dict__:
            cached = self.__dict__["_geometry_at_reference"]
            return None if cached is None else dict(cached)
        from linkc.compiler.attach import attached_geometry

        values = self.constant_values()
        try:
            return {link: tuple(GeometryValues(item.kind, _evaluated(item.data, values,
                                                                     item.location),
                                               item.location, item.base_dir)
                                for item in items)
                    for link, items in attached_geometry(self.resolved).items()}
        except LinkcError:
            return None

    def marker_values(self) -> tuple[tuple[str, str, str, bool, np.ndarray, np.ndarray], ...]:
        """Per pair (definition order): ``(type, lower, upper, is_dh, lower marker, upper
        marker)``, the markers as 4x4 arrays at the linkage's parameters (identities for a
        Denavit-Hartenberg pair; pickled at the reference parameters, as
        :meth:`geometry_values`)."""
        cached = self.__dict__.get("_markers_at_reference")
        if cached is not None:
            return cached
        from linkc.expr import evaluate

        values = self.constant_values()

        def matrix(m, where) -> np.ndarray:
            return immutable.readonly([[float(evaluate(m[i, j], values, where))
                                        for j in range(4)] for i in range(4)])

        eye = immutable.readonly(np.eye(4))
        return tuple((pair.type, pair.lower, pair.upper, True, eye, eye) if pair.dh is not None
                     else (pair.type, pair.lower, pair.upper, False,
                           matrix(pair.lower_marker, pair.location),
                           matrix(pair.upper_marker, pair.location))
                     for pair in self.resolved.pairs)

    def motion_values(self) -> dict[str, MotionValues | None]:
        """Every motion of ``motions:`` (file order) with its expressions evaluated at the
        linkage's parameters; None for one whose expressions do not evaluate (its caller
        then reports why from :attr:`motions`). At the reference parameters these come
        from the pickled numbers: a warm compile-cache load animates without sympy."""
        cached = self.__dict__.get("_motions_at_reference")
        if cached is not None:
            return dict(cached)
        values = self.expression_values()
        out: dict[str, MotionValues | None] = {}
        for name, m in self.motions.items():
            try:
                out[name] = evaluated_motion(m, values)
            except LinkcError:
                out[name] = None
        return out

    @property
    def locations(self) -> Mapping[str, Location]:
        """Where each named entity is in the source: ``"parameters.l1"``, ``"pairs.3"``,
        ``"drive.theta1"``, ``"geometry.link1"``, ``"motions.crank"``, ..."""
        cached = self.__dict__.get("_locations")  # pickled with the linkage: no sympy
        return cached if cached is not None else self.resolved.locations

    def location_of(self, key: str) -> Location:
        """Best known location of ``key`` (falls back to the model file)."""
        return self.locations.get(key, Location(self.path))

    @property
    def mobility(self) -> int:
        return len(self.driving_variables)

    @cached_property
    def index(self) -> Mapping[str, int]:
        """Coordinate name -> index into ``State.x``."""
        return immutable.frozen({n: i for i, n in enumerate(self.coordinates)})

    @cached_property
    def link_index(self) -> Mapping[str, int]:
        return immutable.frozen({n: i for i, n in enumerate(self.links)})

    @cached_property
    def driving_index(self) -> np.ndarray:
        return immutable.readonly([self.index[n] for n in self.driving_variables], int)

    @cached_property
    def unknown_index(self) -> np.ndarray:
        """Coordinates solved for at a pose: loop variables, then implicit variables."""
        names = [v for lp in self.loops for v in lp.loop_variables]
        if self.implicit is not None:
            names += list(self.implicit.variables)
        return immutable.readonly([self.index[n] for n in names], int)

    @cached_property
    def col_scale(self) -> np.ndarray:
        return immutable.readonly([self.length_scale if k == "T" else 1.0
                                   for k in self.coordinate_kinds])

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

        st = state or self.reference
        out = self.parameter_values(st)
        out.update(self.derived_values(st.p))
        out.update(self.variable_values(st))
        return out

    def constant_values(self) -> dict[str, float]:
        """Simple and derived parameter values at the reference parameters (the names
        geometry and joint markers may use)."""
        return {**self.parameter_values(), **self.derived_values(self.reference.p)}

    def derived_values(self, p: np.ndarray) -> dict[str, float]:
        """Derived parameter values at simple parameters ``p``, in definition order (at the
        reference parameters from the pickled numbers: no sympy on a warm cache load)."""
        cached = self.__dict__.get("_derived_at_reference")
        if cached is not None and np.array_equal(p, self.reference.p):
            return dict(cached)
        from linkc.expr import as_expr, symbol

        out: dict[str, float] = {}
        subs = {symbol(k): float(v) for k, v in zip(self.parameter_names, p, strict=True)}
        for name, expr in self.derived.items():
            value = float(as_expr(expr).xreplace(subs))
            out[name] = value
            subs[symbol(name)] = value
        return out

    # ----------------------------------------------------------------- numeric kernels
    def system(self, p: np.ndarray):
        """The square pose system at parameters ``p``: selected closure rows of every loop
        plus implicit equations, as ``fn(x) -> (F, J)`` batched over x (N, n)."""
        return closure_system(self.kernel, [list(r) for r in self.rows], p, self.implicit,
                              len(self.coordinates), fast=self.pose_system)

    @cached_property
    def sparse_pattern(self) -> np.ndarray:
        """(nnz, 2) (row, coordinate) of the pose system's structurally non-zero Jacobian
        entries: the generated closure rows, then the implicit equations."""
        loops = self.pose_system.pattern
        parts = [loops]
        if self.implicit is not None:
            offset = np.array([self.pose_system.m, 0])
            parts.append(self.implicit.pattern + offset)
        return immutable.readonly(np.concatenate(parts), np.int64)

    def sparse_system(self, p: np.ndarray):
        """The pose system at ``p`` as ``fn(x) -> (F (N, m), J values (N, nnz))`` at
        :attr:`sparse_pattern` (needs the generated kernel)."""
        fast = self.pose_system
        mats, scalars = self.kernel.constants(p)
        consts = fast.system.bind(mats, scalars)
        implicit = self.implicit

        def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            f, vals = fast.evaluate_sparse(x, consts)
            if implicit is not None:
                fi, ji = implicit.fn(x, p)
                ip = implicit.pattern
                f = np.concatenate([f, fi], axis=1)
                vals = np.concatenate([vals, ji[:, ip[:, 0], ip[:, 1]]], axis=1)
            return f, vals

        return fn

    def forward(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """``T_ground_link`` (N, L, 4, 4) and each loop's relative marker pose E (N, 4, 4)
        for coordinates ``x`` (N, n) at parameters ``p``."""
        mats, scalars = self.kernel.constants(p)
        if self.pose_system is not None:
            return self.pose_system.forward(x, mats, scalars)
        t, _ = self.kernel.forward(x[:, : self.n_tree], p)
        return t, [ia @ b for ia, b in self.kernel.loop_poses(t, p)]

    def loop_poses(self, x: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
        """Each loop's relative marker pose E (N, 4, 4) for coordinates ``x`` (N, n) at
        parameters ``p`` (the loop part of :meth:`forward`)."""
        if self.pose_system is not None:
            mats, scalars = self.kernel.constants(p)
            return self.pose_system.loop_poses(x, mats, scalars)
        return self.forward(x, p)[1]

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
        columns = self.variable_columns(x, self.loop_poses(x, p) if es is None else es)
        values = {name: column.tolist() for name, column in columns.items()}
        return [{name: v[i] for name, v in values.items()} for i in range(x.shape[0])]

    @property
    def closing_angles(self) -> tuple[str, ...]:
        """The loop-closing pairs' angles of period 2 pi (given in (-pi, pi] plus the pair's
        pose offset by the loop pose, so a path through frames must unwrap them)."""
        from linkc import joint_types

        out: list[str] = []
        for lp in self.loops:
            pair = self.pairs[lp.pair_index]
            periodic = joint_types.get(pair.type).periodic
            out += [v for v, per in zip(pair.variables, periodic, strict=True)
                    if per and v in lp.closing_variables]
        return tuple(out)

    def variable_columns(self, x: np.ndarray, es: list[np.ndarray]) -> dict[str, np.ndarray]:
        """Every joint variable (tree pairs, closing pairs from the loop poses ``es``) and
        implicit variable at rows ``x`` (r, n): name -> (r,), in pair definition order."""
        from linkc import joint_types
        from linkc.compiler.joints import joint_values_from_transform

        closing: dict[str, np.ndarray] = {}
        for lp, e in zip(self.loops, es, strict=True):
            vals = joint_values_from_transform(lp.joint_type, e)
            pair = self.pairs[lp.pair_index]
            periodic = joint_types.get(pair.type).periodic
            for k, name in enumerate(lp.closing_variables):
                closing[name] = vals[:, k] - pair.pose.get(name, 0.0)
                if name in pair.limits and periodic[pair.variables.index(name)]:
                    closing[name] = turns_into_limits(closing[name], *pair.limits[name])
        out: dict[str, np.ndarray] = {}
        for pair in self.pairs:
            for v in pair.variables:
                out[v] = closing[v] if v in closing else x[:, self.index[v]].copy()
        if self.implicit is not None:
            for v in self.implicit.variables:
                out[v] = x[:, self.index[v]].copy()
        return out

    def residual(self, state: State) -> float:
        """Max abs loop-closure error (all generated equations, model length units for
        positions) and implicit-equation error."""
        return float(self.residual_batch(state.x[None], state.p)[0])

    def residual_batch(
        self, x: np.ndarray, p: np.ndarray, es: list[np.ndarray] | None = None
    ) -> np.ndarray:
        from linkc.compiler.constraints import generated_equations

        if es is None:
            es = self.loop_poses(x, p)
        res = np.zeros(x.shape[0])
        for lp, e in zip(self.loops, es, strict=True):
            eqs = generated_equations(lp.joint_type)
            if eqs:
                ii = [q.i for q in eqs]
                jj = [q.j for q in eqs]
                res = np.maximum(res, np.max(np.abs(e[:, ii, jj]), axis=1))
        if self.implicit is not None:
            fi, _ = self.implicit.fn(x, p)
            if fi.shape[1]:
                res = np.maximum(res, np.max(np.abs(fi), axis=1))
        return res

    def false_roots(self, x: np.ndarray, p: np.ndarray,
                    es: list[np.ndarray] | None = None) -> np.ndarray:
        """(N,) True where coordinates ``x`` (N, n) solve the selected closure equations but
        are no assembly: a flipped joint axis (a spurious root of the well-conditioned
        forms) or an equation dropped as redundant that does not hold there (positions
        relative to the model's length scale)."""
        from linkc.compiler.constraints import spurious

        if es is None and x.shape[0] > 1 and self.static_false_roots:
            return np.repeat(self.false_roots(x[:1], p), x.shape[0])
        if es is None:
            es = self.loop_poses(x, p)
        bad = np.zeros(x.shape[0], dtype=bool)
        tol = DROPPED_TOL * max(1.0, self.length_scale)
        for lp, e in zip(self.loops, es, strict=True):
            bad |= spurious(lp.joint_type, e)
            if lp.dropped:
                eqs = [lp.equations_generated[i] for i in lp.dropped]
                vals = e[:, [q.i for q in eqs], [q.j for q in eqs]]
                bad |= np.max(np.abs(vals), axis=1) > tol
        return bad

    @cached_property
    def static_false_roots(self) -> bool:
        """Whether every entry of the loops' relative marker poses that :meth:`false_roots`
        reads is structurally independent of the coordinates (a planar model's dropped
        z rows and axis tests): the verdict of one configuration is then every
        configuration's. The generated forward kernel returns such entries as plain floats
        in a batch (its other outputs are arrays)."""
        from linkc.compiler.codegen import Generated
        from linkc.joint_types import get

        if self.pose_system is None or not self.loops:
            return False
        x = np.tile(self.reference.x, (2, 1))
        mats, scalars = self.kernel.constants(self.reference.p)
        values = self.pose_system.forward_fn.columns(x, Generated.bind(mats, scalars))
        base = 12 * self.pose_system.n_links
        for i, lp in enumerate(self.loops):
            jt = get(lp.joint_type)
            if jt.spurious is not None:
                return False  # a custom test may read any entry
            entries = [(q.i, q.j) for q in jt.exclusions if q.target == 1.0]
            entries += [(lp.equations_generated[k].i, lp.equations_generated[k].j)
                        for k in lp.dropped]
            for r, c in entries:
                k = 9 + r if c == 3 else 3 * r + c
                if not isinstance(values[base + 12 * i + k], float):
                    return False
        return True

    # ----------------------------------------------------------------- symbolic views
    @cached_property
    def symbolic(self):
        """Symbolic link transforms and loop equations (sympy), built on first use."""
        from linkc.compiler.symbolic import SymbolicLinkage

        return SymbolicLinkage(self)


def evaluated_motion(m: ResolvedMotion, values: Mapping[str, float]) -> MotionValues:
    """Motion ``m`` with its expressions evaluated with ``values``; a located
    :class:`~linkc.errors.ExpressionError` at the first that does not evaluate."""
    from linkc.expr import evaluate

    keyframes = tuple({v: float(evaluate(e, values, locs[v])) for v, e in kf.items()}
                      for kf, locs in zip(m.keyframes, m.value_locations, strict=True))
    trace = tuple((tr.link, tuple(float(evaluate(v, values, tr.location)) for v in tr.point),
                   tr.location) for tr in m.trace)
    cycle = None if m.cycle_time is None else float(
        evaluate(m.cycle_time, values, m.cycle_time_location))
    return MotionValues(keyframes, m.key_locations, m.resolution, m.resolution_location,
                        trace, cycle, m.cycle_time_location, m.location, m.keyframe_locations)


def _evaluated(value: Any, values: Mapping[str, float], where: Location) -> Any:
    """``value`` (a geometry item's data) with every expression evaluated to a float and
    mappings as plain dicts (picklable)."""
    if isinstance(value, Mapping):
        return {k: _evaluated(v, values, where) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return type(value)(_evaluated(v, values, where) for v in value)
    if getattr(value, "is_Atom", None) is not None:  # a sympy expression
        from linkc.expr import evaluate

        return float(evaluate(value, values, where))
    return value


#: fields a pickled linkage restores on first access
_DEFERRED = ("resolved", "derived")


def closure_system(kernel: Kernel, rows: list[list[ClosureRow]], p: np.ndarray,
                   implicit: ImplicitSystem | None, n: int, *, fast: Any = None):
    """The system ``fn(x (N, n)) -> (F (N, m), J (N, m, n))`` of the given closure rows per
    loop (scaled entries of the relative marker poses), then the implicit equations, at
    parameters ``p``. ``fast``: the generated straight-line kernel of exactly these rows
    (:class:`linkc.compiler.codegen.PoseSystem`), else the matrix kernel is used."""
    consts = None
    if fast is not None:
        mats, scalars = kernel.constants(p)
        consts = fast.system.bind(mats, scalars)

    def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if consts is not None:
            f, jac = fast.evaluate(x, consts=consts)
        else:
            f, jac, _ = kernel.closure(x[:, : kernel.n_tree], p, rows)
        if jac.shape[2] != n:
            pad = np.zeros(jac.shape[:2] + (n,))
            pad[:, :, : jac.shape[2]] = jac
            jac = pad
        if implicit is not None:
            fi, ji = implicit.fn(x, p)
            f = np.concatenate([f, fi], axis=1)
            jac = np.concatenate([jac, ji], axis=1)
        return f, jac

    return fn


def sympy_symbols(names: tuple[str, ...]) -> list[sympy.Symbol]:
    from linkc.expr import symbol

    return [symbol(n) for n in names]

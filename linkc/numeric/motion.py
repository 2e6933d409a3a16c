"""Motions: keyframes of driving variables, interpolated and solved frame after frame.

A motion is a list of keyframes (driving variable -> value; a keyframe that omits a
variable keeps its value from the previous keyframe, the first starts from the reference
values), linearly interpolated with ``resolution[k]`` intervals on segment ``k`` (so a
single segment of resolution 10 gives 11 frames, as AnimateLinkage does).

Solving keeps the assembly branch:

1. the first frame is reached from the reference state by the same march as step 2
   (``solve_pose`` when that march stops: its errors say why);
2. a coarse sequential pass marches over every ``stride``-th frame with a tangent predictor
   ``dx/ds = -J_x^-1 J_d dd/ds``, a Newton corrector and step halving when Newton fails or
   the corrected point jumps away from the prediction (a branch change), on Python floats
   for small square systems (:mod:`linkc.numeric.single`);
3. finer levels are predicted by cubic Hermite interpolation between solved frames (using
   their tangents) and corrected by a batched square Newton over all their frames at once
   (over coordinate columns for up to three unknowns, :mod:`linkc.numeric.columns`; the last
   level accepts a frame after one step of at most STEP_TOL);
4. frames whose correction did not converge or moved far from the prediction are re-solved
   sequentially from their predecessor.

A frame where the loop cannot close, or a dead (toggle) point where refinement fails, stops
the motion with a :class:`SolveError` located at the closing pair (or, with
``allow_partial``, returns the frames up to there with a warning).
Angles in radians, lengths in model units, times in seconds.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from linkc import budgets
from linkc.compiler.constraints import generated_rows
from linkc.compiler.model import Linkage, State, evaluated_motion
from linkc.compiler.values import linalg_boundary
from linkc.errors import ArgumentError, Diagnostic, Location, SemanticError, SolveError
from linkc.numeric import columns, single
from linkc.numeric.blocks import motion_system
from linkc.numeric.core import keeps_branch, newton, single_threaded_blas

#: Newton tolerance on the scaled selected closure rows (as pose solving).
TOL = 1e-12
#: Largest scaled driver change of one step of the coarse pass (radians / length scales).
COARSE_STEP = 0.7
#: Newton tolerance of the coarse pass (its frames are polished to TOL in the last pass);
#: the march on floats (:mod:`linkc.numeric.single`) goes to TOL at once (one more
#: iteration costs it a microsecond).
COARSE_TOL = 1e-8
#: Largest scaled driver spacing of the frames a final batched level is predicted from.
FINE_STEP = 0.03
#: A frame of the last level whose Newton step from its prediction is at most this long
#: (scaled) is accepted after that step: the closure rows are smooth (products of rotations
#: and translations, second derivatives of the order of the loop's size over the length
#: scale), so the residual after it is of the order of the step squared, ~1e-16, far inside
#: TOL; longer steps go on with checked Newton iterations.
STEP_TOL = 1e-8
#: Step halvings before a step of the sequential pass is declared impossible.
MAX_HALVINGS = 20
#: Default cycle time of an animation (seconds) and default resolution (AnimateLinkage).
DEFAULT_CYCLE_TIME = 10.0
DEFAULT_RESOLUTION = 10
#: Frames above which the command line shows a progress bar.
PROGRESS_FRAMES = 500

Progress = Callable[[int, int], None]


# ----------------------------------------------------------------------------- specs


@dataclass(frozen=True)
class TracePoint:
    """A point ``point`` (3,) in the LLRF of ``link`` whose path is traced."""

    link: str
    point: tuple[float, float, float]
    location: Location = Location()


@dataclass(frozen=True)
class MotionSpec:
    """A motion to solve: ``keyframes`` as given (partial mappings, radians / model
    lengths), ``resolution`` intervals per segment (len(keyframes) - 1 entries)."""

    name: str
    keyframes: tuple[dict[str, float], ...]
    resolution: tuple[int, ...]
    traces: tuple[TracePoint, ...] = ()
    cycle_time: float = DEFAULT_CYCLE_TIME
    location: Location = Location()
    #: location of each keyframe (for errors about its names)
    keyframe_locations: tuple[Location, ...] = ()

    @property
    def frame_count(self) -> int:
        return sum(self.resolution) + 1


def resolutions(
    resolution: int | Sequence[int] | None, segments: int, where: Location = Location(),
    usage: bool = False,
) -> tuple[int, ...]:
    """Intervals per segment: an int for every segment, or a list with one per segment
    (``usage``: a caller's value, an :class:`ArgumentError`; else a model's, located)."""
    err = ArgumentError if usage else SemanticError
    what = "`resolution`" if usage else "resolution"
    if resolution is None:
        return (DEFAULT_RESOLUTION,) * segments
    if isinstance(resolution, int):
        values = [resolution] * segments
    else:
        values = list(resolution)
        if len(values) != segments:
            raise err(f"{what} has {len(values)} entries but the motion has {segments} "
                      f"segment{'s' if segments != 1 else ''}", where)
    for v in values:
        if v < 1:
            raise err(f"{what} must be at least 1, got {v}", where)
    budgets.check_frames(sum(values) + 1, where, usage=usage,
                         what=f"{what}: the motion has too many frames")
    return tuple(int(v) for v in values)


def distribute_frames(linkage: Linkage, keyframes: Sequence[Mapping[str, float]],
                      frames: int) -> tuple[int, ...]:
    """Split ``frames - 1`` intervals over the segments in proportion to their scaled
    driver distance (at least one each; largest remainders)."""
    segments = len(keyframes) - 1
    budgets.check_frames(frames, usage=True, what=f"`frames` {frames}")
    if frames - 1 < segments:
        raise ArgumentError(f"`frames` {frames} is too small for {segments} segments "
                         f"(needs at least {segments + 1})")
    full = full_keyframes(linkage, keyframes)
    scale = linkage.col_scale[linkage.driving_index] if linkage.mobility else np.ones(0)
    dist = np.array([float(np.max(np.abs((full[k + 1] - full[k]) / scale), initial=0.0))
                     for k in range(segments)])
    if dist.sum() <= 0:
        dist = np.ones(segments)
    spare = frames - 1 - segments
    share = dist / dist.sum() * spare
    base = np.floor(share).astype(int)
    order = np.argsort(-(share - base), kind="stable")
    for i in order[: spare - int(base.sum())]:
        base[i] += 1
    return tuple(int(b) + 1 for b in base)


def check_keyframe_names(linkage: Linkage, keyframe: Mapping[str, float],
                         where: Location | None) -> None:
    """Every name must be a driving variable: an ArgumentError (a caller's keyframe) or a
    located SemanticError (``where``, a model's motion)."""
    from linkc.numeric.pose import check_values

    try:
        check_values(linkage, keyframe)
    except ArgumentError as exc:
        if where is None:
            raise
        raise SemanticError(exc.message, where) from None


def full_keyframes(linkage: Linkage, keyframes: Sequence[Mapping[str, float]]) -> np.ndarray:
    """(K, m) values of every driving variable at each keyframe (omitted ones carried
    over from the previous keyframe, the first from the reference state)."""
    current = linkage.reference.x[linkage.driving_index].astype(float).copy()
    pos = {n: i for i, n in enumerate(linkage.driving_variables)}
    out = []
    for kf in keyframes:
        current = current.copy()
        for name, value in kf.items():
            current[pos[name]] = float(value)
        out.append(current)
    return np.array(out, dtype=float).reshape(len(keyframes), linkage.mobility)


def driver_frames(linkage: Linkage, spec: MotionSpec) -> tuple[np.ndarray, np.ndarray]:
    """Driving values of every frame (F, m) and the segment index of each frame's
    interval start (F,), the last frame belonging to the last segment."""
    keys = full_keyframes(linkage, spec.keyframes)
    rows = [keys[:1]]
    seg = [np.zeros(1, dtype=int)]
    for k, res in enumerate(spec.resolution):
        t = (np.arange(1, res + 1) / res)[:, None]
        rows.append(keys[k] + (keys[k + 1] - keys[k]) * t)
        seg.append(np.full(res, k))
    # frame f's interval (f, f+1) belongs to the segment of frame f+1
    seg_all = np.concatenate(seg)
    seg_of_interval = np.concatenate([seg_all[1:], [len(spec.resolution) - 1]])
    return np.concatenate(rows).reshape(-1, linkage.mobility), seg_of_interval


def motion_names(linkage: Linkage) -> list[str]:
    """Names of the model's ``motions:``, in file order."""
    return list(linkage.motion_values())


def motion_from_document(
    linkage: Linkage,
    name: str,
    *,
    resolution: int | None = None,
    frames: int | None = None,
    cycle_time: float | None = None,
) -> MotionSpec:
    """The model's motion ``name`` (expressions evaluated with the linkage's values,
    :meth:`~linkc.compiler.model.Linkage.motion_values`). ``resolution``/``frames``/
    ``cycle_time`` override the file's. Unknown names are usage errors
    (:class:`ArgumentError`) with a did-you-mean hint."""
    motions = linkage.motion_values()
    if name not in motions:
        close = difflib.get_close_matches(name, list(motions), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        known = ", ".join(motions) or "none"
        raise ArgumentError(f"{linkage.name} has no motion {name!r} (motions: {known}){hint}")
    m = motions[name]
    if m is None:  # an expression that does not evaluate: its located error
        m = evaluated_motion(linkage.motions[name], linkage.expression_values())
    keyframes = []
    for kf, keys in zip(m.keyframes, m.key_locations, strict=True):
        for var, value in kf.items():
            check_keyframe_names(linkage, {var: value}, keys[var])
        keyframes.append(dict(kf))
    segments = len(keyframes) - 1
    if frames is not None:
        res = distribute_frames(linkage, keyframes, frames)
    elif resolution is not None:
        res = resolutions(resolution, segments, usage=True)
    else:
        res = resolutions(m.resolution, segments, m.resolution_location)
    traces = []
    for link, point, where in m.trace:
        if link not in linkage.link_index:
            raise SemanticError(unknown_link(linkage, link), where)
        traces.append(TracePoint(link, point, where))  # type: ignore[arg-type]
    if cycle_time is None:
        cycle_time = DEFAULT_CYCLE_TIME
        if m.cycle_time is not None:
            cycle_time = budgets.check_cycle_time(m.cycle_time, m.cycle_time_location)
    else:
        cycle_time = budgets.check_cycle_time(cycle_time, usage=True, what="`cycle_time`")
    return MotionSpec(name, tuple(keyframes), res, tuple(traces), float(cycle_time),
                      m.location, tuple(m.keyframe_locations))


def motion_from_keyframes(
    linkage: Linkage,
    keyframes: Sequence[Mapping[str, float]],
    *,
    resolution: int | Sequence[int] | None = None,
    frames: int | None = None,
    cycle_time: float | None = None,
    traces: Sequence[TracePoint] = (),
    name: str = "motion",
) -> MotionSpec:
    """A motion from keyframes given by a caller (bad values are ArgumentErrors)."""
    if len(keyframes) < 2:
        raise ArgumentError("a motion needs at least 2 keyframes")
    for kf in keyframes:
        check_keyframe_names(linkage, kf, None)
    segments = len(keyframes) - 1
    if frames is not None:
        if frames < 2:
            raise ArgumentError(f"`frames` must be at least 2, got {frames}")
        res = distribute_frames(linkage, keyframes, frames)
    else:
        res = resolutions(resolution, segments, usage=True)
    ct = DEFAULT_CYCLE_TIME if cycle_time is None else float(cycle_time)
    budgets.check_cycle_time(ct, usage=True, what="`cycle_time`")
    return MotionSpec(name, tuple(dict(k) for k in keyframes), res, tuple(traces), ct,
                      Location(linkage.path))


def unknown_link(linkage: Linkage, link: str) -> str:
    """The message about a name that is not a link of ``linkage`` (did-you-mean hint)."""
    close = difflib.get_close_matches(link, linkage.links, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"{link!r} is not a link of {linkage.name}{hint}"


# ----------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class Motion:
    """A solved motion: coordinates ``x`` (F, n) at parameters ``p`` (P,), driving values
    ``drivers`` (F, m) in ``linkage.driving_variables`` order, ``times`` (F,) from 0 to
    ``cycle_time`` seconds. ``complete`` is False when ``allow_partial`` cut it short."""

    linkage: Linkage
    spec: MotionSpec
    x: np.ndarray
    p: np.ndarray
    drivers: np.ndarray
    times: np.ndarray
    complete: bool = True
    warnings: tuple[Diagnostic, ...] = field(default_factory=tuple)

    @property
    def frame_count(self) -> int:
        return int(self.x.shape[0])

    @property
    def cycle_time(self) -> float:
        return self.spec.cycle_time

    @cached_property
    def frames(self) -> list[State]:
        """One :class:`State` per frame."""
        return [State(row.copy(), self.p) for row in self.x]

    @cached_property
    def residuals(self) -> np.ndarray:
        """Max abs loop-closure error of every frame (F,), model length units / radians."""
        return self.linkage.residual_batch(self.x, self.p)

    @cached_property
    def link_transforms(self) -> np.ndarray:
        """``T_ground_link`` of every frame (F, L, 4, 4)."""
        t, _ = self.linkage.kernel.forward(self.x[:, : self.linkage.n_tree], self.p)
        return t

    @cached_property
    def variables(self) -> list[dict[str, float]]:
        """Every joint variable's value per frame; the loop-closing pairs' angles unwrapped
        frame to frame from the first (continuous along the motion, like the tree ones)."""
        lk = self.linkage
        columns = lk.variable_columns(self.x, lk.loop_poses(self.x, self.p))
        for name in lk.closing_angles:
            columns[name] = np.unwrap(columns[name])
        values = {name: column.tolist() for name, column in columns.items()}
        return [{name: v[i] for name, v in values.items()} for i in range(self.x.shape[0])]

    def pose(self, f: int):
        """Frame ``f`` as a :class:`linkc.numeric.pose.Pose`."""
        from linkc.numeric.pose import Pose

        return Pose(self.frames[f], self.variables[f], self.link_transforms[f],
                    float(self.residuals[f]))

    def trace_points(self, trace: TracePoint) -> np.ndarray:
        """(F, 3) Ground positions of a link-attached point over the frames."""
        t = self.link_transforms[:, self.linkage.link_index[trace.link]]
        return t[:, :3, :3] @ np.asarray(trace.point, dtype=float) + t[:, :3, 3]


# ----------------------------------------------------------------------------- Newton


def _batch_newton(fn, x0: np.ndarray, linear, *, tol: float = TOL, max_iter: int = 8):
    """Plain batched Newton of the core (each step accepted, at most 0.5 scaled) with the
    motion system's linear solver: ``(x, residual, J at x)``."""
    r = newton(fn, x0, linear.unknown, tol=tol, max_iter=max_iter, max_step=0.5,
               line_search=0, linear=linear)
    return r.x, r.residual, r.jacobian


def sigma_min(linkage: Linkage, x: np.ndarray, p: np.ndarray) -> float:
    """Smallest singular value of the scaled loop Jacobian at one point ``x`` (n,)."""
    u = linkage.unknown_index
    if u.size == 0:
        return math.inf
    _, jac = linkage.system(p)(x[None])
    sv = np.linalg.svd(jac[0][:, u] * linkage.col_scale[u], compute_uv=False)
    return float(sv[-1]) if sv.size else math.inf


# ----------------------------------------------------------------------------- solver


def _apply(gain: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``gain @ d`` per row: (F, k, m) times (F, m) -> (F, k)."""
    if d.shape[1] == 0:
        return np.zeros(gain.shape[:2])
    out = gain[:, :, 0] * d[:, :1]
    for i in range(1, d.shape[1]):
        out += gain[:, :, i] * d[:, i:i + 1]
    return out


class _Stuck(Exception):
    """The sequential march could not reach a frame."""

    def __init__(self, frame: int, reached: float, x: np.ndarray, d: np.ndarray) -> None:
        super().__init__(frame)
        self.frame, self.reached, self.x, self.d = frame, reached, x, d


class _RowFrame:
    """The motion system on one frame through numpy (any size; singular J_u by
    pseudo-inverse steps): the frame interface of :func:`linkc.numeric.single.march`."""

    def __init__(self, solver: _Solver) -> None:
        self.solver = solver
        self.u = [int(i) for i in solver.u]
        self.d = [int(i) for i in solver.di]
        self.su = solver.scale[solver.u].tolist()
        self.sd = solver.scale[solver.di].tolist()

    def newton(self, x: list[float], tol: float, max_iter: int, max_step: float):
        sv = self.solver
        xn, res, jac = _batch_newton(sv.fn, np.array([x]), sv.linear, tol=tol,
                                     max_iter=max_iter)
        return xn[0].tolist(), float(res[0]), jac

    def orientation_and_gains(self, jac: np.ndarray) -> tuple[float, list[list[float]]]:
        sv = self.solver
        return float(sv.linear.orientation(jac)[0]), sv.linear.gains(jac)[0].tolist()

    def at(self, x: list[float]) -> np.ndarray:
        return self.solver.fn(np.array([x]))[1]

    def false_root(self, x: list[float]) -> bool:
        sv = self.solver
        return bool(sv.lk.false_roots(np.array([x]), sv.p)[0])


class _Solver:
    """State of one motion solve (the linkage, its system and the frame targets)."""

    def __init__(self, linkage: Linkage, drivers: np.ndarray, seg: np.ndarray) -> None:
        self.lk = linkage
        self.p = linkage.reference.p
        self.u = linkage.unknown_index
        self.di = linkage.driving_index
        self.scale = linkage.col_scale
        self.drivers = drivers
        self.seg = seg
        n_frames = drivers.shape[0]
        self.x = np.tile(linkage.reference.x, (n_frames, 1))
        self.x[:, self.di] = drivers
        self.solved = np.zeros(n_frames, dtype=bool)
        self.polished = np.zeros(n_frames, dtype=bool)
        self.gain = np.zeros((n_frames, self.u.size, self.di.size))
        #: frames whose gains are computed (the last level's are computed when needed)
        self.has_gain = np.zeros(n_frames, dtype=bool)
        #: sign(det J_u) of each solved frame: frames of one branch share it
        self.orient = np.zeros(n_frames)
        #: the march on floats (small square systems), else None
        self.single = single.for_linkage(linkage) if single.usable(linkage) else None
        #: batched levels over coordinate columns (small square systems), else None
        self.columns = columns.for_linkage(linkage) if columns.usable(linkage) else None

    @cached_property
    def _system(self):
        return motion_system(self.lk, self.p)

    @property
    def fn(self):
        """The motion system ``fn(x) -> (F, J)`` (:func:`~linkc.numeric.blocks.motion_system`;
        built when first needed: the float and column paths do without)."""
        return self._system[0]

    @property
    def linear(self):
        """The linear algebra of :attr:`fn`'s Jacobians."""
        return self._system[1]

    def dd(self, f: int) -> np.ndarray:
        """Driver change per frame on the interval starting at frame ``f``."""
        g = min(f, self.drivers.shape[0] - 2)
        return self.drivers[g + 1] - self.drivers[g]

    def speed(self, f: int) -> float:
        """Largest scaled change per frame of a driver or (predicted) loop variable on
        the interval starting at frame ``f``."""
        if self.single is None:
            return float(self.speeds(np.array([f]))[0])
        if not self.has_gain[f]:
            self.ensure_gains(np.array([f]))
        n = self.drivers.shape[0]
        g = min(f, n - 2)
        dd = (self.drivers[g + 1] - self.drivers[g]).tolist() if n > 1 else [0.0] * self.di.size
        out = max((abs(v / s) for v, s in zip(dd, self.single.sd, strict=True)), default=0.0)
        for row, s in zip(self.gain[f].tolist(), self.single.su, strict=True):
            out = max(out, abs(sum(a * v for a, v in zip(row, dd, strict=True)) / s))
        return max(out, 1e-12)

    def speeds(self, frames: np.ndarray) -> np.ndarray:
        self.ensure_gains(frames)
        g = np.minimum(frames, self.drivers.shape[0] - 2)
        dd = self.drivers[g + 1] - self.drivers[g] if self.drivers.shape[0] > 1 else (
            np.zeros((frames.size, self.di.size)))
        dx = _apply(self.gain[frames], dd)
        out = np.max(np.abs(dd / self.scale[self.di]), axis=1, initial=0.0)
        out = np.maximum(out, np.max(np.abs(dx / self.scale[self.u]), axis=1, initial=0.0))
        return np.maximum(out, 1e-12)

    def accept(self, frames: np.ndarray, x: np.ndarray, jac: np.ndarray | None,
               polished: bool = True, orient: np.ndarray | None = None,
               gain: np.ndarray | None = None) -> None:
        """Store solved frames (their orientations and tangent gains at the Jacobians
        ``jac``, unless given; with neither ``jac`` nor ``gain`` the gains are computed
        when a prediction first needs them)."""
        self.x[frames] = x
        self.solved[frames] = True
        self.polished[frames] = polished
        if gain is not None or jac is not None:
            self.gain[frames] = self.linear.gains(jac) if gain is None else gain
        self.has_gain[frames] = gain is not None or jac is not None
        self.orient[frames] = self.linear.orientation(jac) if orient is None else orient

    def ensure_gains(self, frames: np.ndarray) -> None:
        """Compute the tangent gains of those solved ``frames`` accepted without them."""
        lazy = frames[~self.has_gain[frames] & self.solved[frames]]
        if lazy.size:
            lazy = np.unique(lazy)
            self.gain[lazy] = self.linear.gains(self.fn(self.x[lazy])[1])
            self.has_gain[lazy] = True

    def correct(self, guess: np.ndarray, quick: bool
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Newton from the predictions ``guess`` (N, n): ``(x, converged, J, exact)``, J at
        x where ``exact``. ``quick``: a frame whose first step is at most STEP_TOL (scaled)
        is accepted after it (J then the one at its prediction); the others iterate on."""
        if not quick:
            x, res, jac = _batch_newton(self.fn, guess, self.linear, max_iter=6)
            return x, res < TOL, jac, np.ones(x.shape[0], dtype=bool)
        f, jac = self.fn(guess)
        step = self.linear.newton_step(jac, f)
        x = guess.copy()
        x[:, self.u] += step * self.linear.su
        big = np.max(np.abs(step), axis=1, initial=0.0)
        exact = ~(big <= STEP_TOL)  # NaN steps iterate on (and fail there)
        converged = ~exact
        if exact.any():
            xr, res, jr = _batch_newton(self.fn, x[exact], self.linear, max_iter=6)
            x[exact], jac[exact], converged[exact] = xr, jr, res < TOL
        return x, converged, jac, exact

    # -- sequential march from frame a (solved) to frame b on the same segment
    def march(self, a: int, b: int, prev: int | None = None, tol: float = TOL) -> None:
        """Continue from solved frame ``a`` to frame ``b`` (same segment) by tangent
        prediction, Newton correction and step halving; ``prev`` (a solved frame before
        ``a`` on the same segment) adds a curvature term to the first prediction."""
        if self.single is not None and self._march_on(self.single, a, b, prev, tol):
            return
        self._march_on(_RowFrame(self), a, b, prev, tol)

    def _march_on(self, frame, a: int, b: int, prev: int | None, tol: float) -> bool:
        """:meth:`march` by :func:`linkc.numeric.single.march` on ``frame``; False when the
        float frame's J_u lost rank on the way (the numpy rows then take the step, with
        pseudo-inverse steps)."""
        for f in (a, prev):
            if f is not None and not self.has_gain[f]:
                self.ensure_gains(np.array([f]))
        d0, d1 = self.drivers[a].tolist(), self.drivers[b].tolist()
        delta = [q - p for p, q in zip(d0, d1, strict=True)]
        gain = self.gain[a].tolist()
        curve = [0.0] * len(gain)
        if prev is not None and prev < a:
            ratio = (b - a) / (a - prev)
            curve = [ratio * sum((gp - ga) * dv for ga, gp, dv in zip(ra, rp, delta, strict=True))
                     for ra, rp in zip(gain, self.gain[prev].tolist(), strict=True)]
        try:
            xb, sign, gain_b = single.march(frame, self.x[a].tolist(), d0, d1, gain, curve,
                                            float(self.orient[a]), tol, MAX_HALVINGS)
        except single.Stuck as stuck:
            raise _Stuck(b, stuck.reached, np.array(stuck.x),
                         self.drivers[a] + stuck.reached * (self.drivers[b] - self.drivers[a])
                         ) from None
        except single.Singular:
            return False
        self.x[b] = xb
        self.solved[b] = self.has_gain[b] = True
        self.polished[b] = tol <= TOL
        if gain_b:  # (k, d); nothing to store for k = 0
            self.gain[b] = gain_b
        self.orient[b] = sign
        return True

    def _round_columns(self, targets: np.ndarray, jump: float, quick: bool) -> np.ndarray:
        """A first round of :meth:`refine` over coordinate columns
        (:mod:`linkc.numeric.columns`); ``quick``: the last level (a frame is accepted after
        a first Newton step of at most STEP_TOL, gains computed only when a later prediction
        needs them). Returns the targets left unsolved."""
        cs = self.columns
        pred, before = self.hermite(targets)
        driving = [np.take(self.drivers[:, i], targets) for i in range(self.di.size)]
        r = cs.newton(pred, driving, TOL, 6, 0.5, STEP_TOL if quick else 0.0)
        ok = r.converged & (r.moved < jump) & keeps_branch(
            r.orientation, np.take(self.orient, before), r.moved)
        if self.lk.static_false_roots:
            ok &= not self.single.static_bad
        elif ok.any():
            rows = np.take(self.x, targets, axis=0)
            for c, v in zip(cs.u, r.x, strict=True):
                rows[:, c] = v
            ok[ok] = ~self.lk.false_roots(rows[ok], self.p)
        every = bool(ok.all())
        done = targets if every else targets[ok]
        for c, v in zip(cs.u, r.x, strict=True):
            self.x[done, c] = v if every else v[ok]
        self.solved[done] = self.polished[done] = True
        self.orient[done] = r.orientation if every else r.orientation[ok]
        if quick:
            self.has_gain[done] = False
        else:
            self.gain[done] = cs.gains(*([[e[ok] for e in row] for row in m]
                                         for m in (r.ju, r.jd)))
            self.has_gain[done] = True
        return targets[~ok]

    # -- batched level: predict frames by Hermite interpolation between solved nodes
    def predict(self, targets: np.ndarray) -> np.ndarray:
        """Cubic Hermite prediction of the unknowns (T, k) at unsolved ``targets`` from
        the nearest solved frames on both sides (tangent extrapolation past the last)."""
        cols, _ = self.hermite(targets)
        return np.stack(cols, axis=1) if cols else np.zeros((targets.size, 0))

    def hermite(self, targets: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """:meth:`predict` per unknown, (T,) each, and the solved frame before each target:
        the cubic of each interval between consecutive solved frames (their values and
        tangents) in Horner form, evaluated at the targets in it."""
        solved = np.flatnonzero(self.solved)
        self.ensure_gains(solved)
        last = self.drivers.shape[0] - 2
        ahead = np.minimum(solved, last)
        behind = np.maximum(solved, 1)
        fwd = self.drivers[ahead + 1] - self.drivers[ahead]  # driver change per frame
        bwd = self.drivers[behind] - self.drivers[behind - 1]
        gain = self.gain[solved]
        t_fwd = -_apply(gain, fwd)  # dx_u per frame leaving each solved frame (S, k)
        t_bwd = -_apply(gain, bwd)  # ... arriving at it
        # the interval of each target: solved frames up to it, less one
        j = np.maximum(np.take(np.cumsum(self.solved), targets) - 1, 0)
        before = np.take(solved, j)
        span = (targets - before).astype(float)
        inside = (j < solved.size - 1) & (targets > solved[0])
        if solved.size < 2 or not inside.any():  # extrapolation only
            return [np.take(self.x[:, c], before) + np.take(t_fwd[:, i], j) * span
                    for i, c in enumerate(self.u)], before
        ji = np.minimum(j, solved.size - 2)
        h = np.diff(solved).astype(float)
        s = span / np.where(inside, np.take(h, ji), 1.0)
        out = []
        for i, c in enumerate(self.u):
            xs = np.take(self.x[:, c], solved)
            ta, tb = t_fwd[:-1, i] * h, t_bwd[1:, i] * h
            dx = xs[1:] - xs[:-1]
            c2 = 3.0 * dx - 2.0 * ta - tb
            c3 = -2.0 * dx + ta + tb
            pred = np.take(xs, j) + s * (np.take(ta, ji) + s * (np.take(c2, ji)
                                                                 + s * np.take(c3, ji)))
            if not inside.all():
                pred = np.where(inside, pred, np.take(xs, j) + np.take(t_fwd[:, i], j) * span)
            out.append(pred)
        return out, before

    def _neighbour_orientation(self, idx: np.ndarray, n_targets: int) -> np.ndarray:
        """The orientation each of ``idx`` must keep: a target's nearest solved frame
        before it (after it when none), a re-polished node's own."""
        solved = np.nonzero(self.solved)[0]
        out = self.orient[idx].copy()
        if n_targets and solved.size:
            t = idx[:n_targets]
            pos = np.searchsorted(solved, t)
            out[:n_targets] = self.orient[solved[np.clip(pos - 1, 0, solved.size - 1)]]
        return out

    def _targets(self, nodes: np.ndarray, spacing: float) -> np.ndarray:
        """The frames between consecutive ``nodes`` (sorted) spaced so that nothing moves
        more than ``spacing`` (scaled) from one to the next; every frame for 0."""
        if spacing == 0.0:
            if nodes.size == 0:
                return nodes
            between = np.ones(int(nodes[-1] - nodes[0]) + 1, dtype=bool)
            between[nodes - nodes[0]] = False
            return np.flatnonzero(between) + nodes[0]
        gaps = np.diff(nodes)
        mask = gaps > 1
        a_n, b_n = nodes[:-1][mask], nodes[1:][mask]
        speed = np.maximum(self.speeds(a_n), self.speeds(np.maximum(b_n - 1, a_n)))
        stride = np.maximum(1, (spacing / speed).astype(int))
        counts = (b_n - a_n - 1) // stride
        keep = counts > 0
        a_n, counts, stride = a_n[keep], counts[keep], stride[keep]
        first = np.repeat(np.cumsum(counts) - counts, counts)
        return np.repeat(a_n, counts) + np.repeat(stride, counts) * (
            np.arange(int(counts.sum())) - first + 1)

    def refine(self, nodes: np.ndarray, spacing: float, jump: float,
               polish: bool = False, rounds: int = 3) -> np.ndarray:
        """Solve frames between consecutive ``nodes`` (spaced so that nothing moves more
        than ``spacing`` (scaled) between them; 0: every frame), all at once; frames that
        do not converge or move more than ``jump`` (scaled) from their prediction are
        predicted again from their solved neighbours (``rounds`` times), then marched to
        from their predecessor. ``polish`` corrects coarse-pass frames to TOL. Returns
        the solved frames."""
        u = self.u
        targets = self._targets(nodes, spacing)
        rough = nodes[~self.polished[nodes]] if polish else np.zeros(0, dtype=int)
        if self.columns is not None and rough.size == 0 and targets.size:
            targets = self._round_columns(targets, jump, polish)
            rounds -= 1
        for _ in range(rounds):
            if targets.size == 0 and rough.size == 0:
                break
            pred = self.predict(targets) if targets.size else np.zeros((0, u.size))
            idx = np.concatenate([targets, rough]).astype(int)
            guess = self.x[idx].copy()
            guess[:, u] = np.concatenate([pred, self.x[rough][:, u]])
            x, converged, jac, exact = self.correct(guess, polish)
            moved = np.max(np.abs((x[:, u] - guess[:, u]) / self.scale[u]), axis=1,
                           initial=0.0)
            orient = self.linear.orientation(jac)
            ok = converged & (moved < jump) & keeps_branch(
                orient, self._neighbour_orientation(idx, targets.size), moved)
            if ok.any():
                ok[ok] = ~self.lk.false_roots(x[ok], self.p)
            full = ok & exact
            self.accept(idx[full], x[full], jac[full], orient=orient[full])
            quick = ok & ~exact
            self.accept(idx[quick], x[quick], None, orient=orient[quick])
            rough = np.zeros(0, dtype=int)
            progress = bool(ok.any())
            targets = idx[~ok]
            if not progress:
                break
        # what is left: march from the previous solved frame, in order
        for f in np.sort(targets):
            prev = int(np.max(np.nonzero(self.solved[:f])[0]))
            self.march(prev, int(f))
        return np.nonzero(self.solved)[0]


@np.errstate(all="ignore")  # NaN/inf frames are detected and reported
@linalg_boundary(SolveError)
def solve_motion(
    linkage: Linkage,
    spec: MotionSpec,
    *,
    allow_partial: bool = False,
    progress: Progress | None = None,
) -> Motion:
    """Solve every frame of ``spec`` on the model's assembly branch (see the module
    docstring). Raises :class:`SolveError` at a frame that cannot close or a dead point,
    unless ``allow_partial`` (then the frames before it are returned, with a warning)."""
    with single_threaded_blas():
        return _solve_motion(linkage, spec, allow_partial, progress)


def _first_frame(linkage: Linkage, solver: _Solver, d0: np.ndarray) -> tuple[Diagnostic, ...]:
    """Solve the first frame (drivers ``d0``) by continuation from the reference state
    and return its limit warnings: by the march on floats where it applies, else (or when
    that march stops) by :func:`~linkc.numeric.pose.solve_pose`, whose errors then say
    why."""
    from linkc.numeric.pose import limit_violations, solve_pose

    ref = linkage.reference
    if solver.single is not None:
        one = solver.single
        try:
            x = ref.x.tolist()
            sign, gain = one.orientation_and_gains(one.at(x))
            xb, sign, gain = single.march(one, x, ref.x[solver.di].tolist(), d0.tolist(),
                                          gain, [0.0] * len(one.u), sign, TOL, MAX_HALVINGS)
        except (single.Stuck, single.Singular):
            pass
        else:
            x0 = np.array(xb)
            x0[solver.di] = d0
            solver.accept(np.array([0]), x0[None], None, True, np.array([sign]),
                          np.array([gain]))
            if not any(pair.limits for pair in linkage.pairs):
                return ()
            return tuple(limit_violations(linkage, linkage.variable_values(
                State(x0, solver.p))))
    first = dict(zip(linkage.driving_variables, map(float, d0), strict=True))
    pose0 = solve_pose(linkage, first)
    x0 = pose0.state.x.copy()
    x0[solver.di] = d0
    _, jac0 = solver.fn(x0[None])
    solver.accept(np.array([0]), x0[None], jac0)
    return pose0.warnings


def _solve_motion(linkage: Linkage, spec: MotionSpec, allow_partial: bool,
                  progress: Progress | None) -> Motion:
    drivers, seg = driver_frames(linkage, spec)
    n_frames = drivers.shape[0]
    solver = _Solver(linkage, drivers, seg)
    warnings0 = _first_frame(linkage, solver, drivers[0])
    report = progress or (lambda done, total: None)

    # coarse pass: from frame to frame on each segment, the next frame chosen so that the
    # drivers and the predicted loop variables move at most COARSE_STEP (scaled)
    coarse_tol = TOL if solver.single is not None else COARSE_TOL
    failure: _Stuck | None = None
    start = 0
    prev: int | None = None
    for res in spec.resolution:
        end = start + res
        a = start
        while a < end and failure is None:
            b = min(end, a + max(1, int(COARSE_STEP / solver.speed(a))))
            try:
                solver.march(a, b, prev, coarse_tol)
                prev, a = a, b
            except _Stuck:
                # locate the exact frame: march frame by frame from a
                try:
                    for g in range(a + 1, b + 1):
                        solver.march(g - 1, g, tol=coarse_tol)
                except _Stuck as stuck:
                    failure = stuck
                break
            report(a, n_frames)
        if failure is not None:
            break
        start, prev = end, None
    node_arr = np.nonzero(solver.solved)[0]
    levels = [(FINE_STEP, 0.25 * COARSE_STEP), (0.0, 0.02)]
    for stride, jump in levels:
        try:
            node_arr = solver.refine(node_arr, stride, jump, polish=stride == 0.0)
        except _Stuck as stuck:
            if failure is None or stuck.frame < failure.frame:
                failure = stuck
            solver.solved[stuck.frame:] = False
            node_arr = np.nonzero(solver.solved)[0]
            if stride == 0.0:  # every frame before the failure is solved
                break
    unsolved = np.nonzero(~solver.solved)[0]
    count = int(unsolved[0]) if unsolved.size else n_frames
    report(count, n_frames)
    warnings: list[Diagnostic] = list(warnings0)
    if failure is not None:
        error = _failure(linkage, solver, failure, n_frames)
        if not allow_partial:
            raise error
        warnings.append(Diagnostic(
            f"{error.message}; writing the {count} frames before it (--allow-partial)",
            error.location, "warning"))
    times = np.linspace(0.0, spec.cycle_time, n_frames)[:count] if n_frames > 1 else np.zeros(1)
    return Motion(linkage, spec, solver.x[:count].copy(), solver.p, drivers[:count].copy(),
                  times, failure is None, tuple(warnings))


def describe_drivers(linkage: Linkage, d: np.ndarray, changing: np.ndarray | None = None) -> str:
    """"theta1 = 123.4deg" for the driving variables (only the ``changing`` ones if given)."""
    parts = []
    for k, name in enumerate(linkage.driving_variables):
        if changing is not None and not changing[k]:
            continue
        v = float(d[k])
        if linkage.coordinate_kinds[linkage.index[name]] == "R":
            parts.append(f"{name} = {math.degrees(v):.6g}deg")
        else:
            parts.append(f"{name} = {v:.6g} {linkage.length_unit}")
    return ", ".join(parts) or "(no driving variables)"


def _failure(linkage: Linkage, solver: _Solver, stuck: _Stuck, n_frames: int) -> SolveError:
    """The error of a frame that cannot be reached: driver values, residual, closing pair."""
    f = stuck.frame
    target = solver.drivers[f]
    changing = np.ptp(solver.drivers, axis=0) > 0 if n_frames > 1 else None
    guess = stuck.x.copy()
    guess[solver.di] = target
    xn, _, _ = _batch_newton(solver.fn, guess[None], solver.linear, max_iter=30)
    rows = [generated_rows(lp.joint_type, 1.0) for lp in linkage.loops]
    fr, _, _ = linkage.kernel.closure(xn[:, : linkage.n_tree], solver.p, rows, jacobian=False)
    worst, which, r0 = -1.0, None, 0
    for lp, rr in zip(linkage.loops, rows, strict=True):
        v = float(np.max(np.abs(fr[0, r0: r0 + len(rr)]), initial=0.0))
        r0 += len(rr)
        if v > worst:
            worst, which = v, lp
    smin = sigma_min(linkage, stuck.x, solver.p)
    kind = ("a dead (toggle) point: the loop Jacobian is singular there"
            if smin < 1e-3 else "the edge of the reachable range")
    text = (f"cannot close at {describe_drivers(linkage, target, changing)} (frame {f + 1} of "
            f"{n_frames}): residual {worst:.3g}; the motion locks at "
            f"{describe_drivers(linkage, stuck.d, changing)} ({kind}, sigma_min {smin:.2g})")
    if which is None and linkage.implicit is not None:
        return SolveError(f"the implicit equations {text}", Location(linkage.path))
    if which is None:  # no finite closure residual (an overflow on the way)
        return SolveError(f"the loops {text}", Location(linkage.path))
    return SolveError(f"the loop closed by pair {which.pair!r} {text}", which.location)

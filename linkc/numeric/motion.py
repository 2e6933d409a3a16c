"""Motions: keyframes of driving variables, interpolated and solved frame after frame.

A motion is a list of keyframes (driving variable -> value; a keyframe that omits a
variable keeps its value from the previous keyframe, the first starts from the reference
values), linearly interpolated with ``resolution[k]`` intervals on segment ``k`` (so a
single segment of resolution 10 gives 11 frames, as AnimateLinkage does).

Solving keeps the assembly branch:

1. the first frame is reached from the reference state by continuation (``solve_pose``);
2. a coarse sequential pass marches over every ``stride``-th frame with a tangent predictor
   ``dx/ds = -J_x^-1 J_d dd/ds``, a Newton corrector and step halving when Newton fails or
   the corrected point jumps away from the prediction (a branch change);
3. finer levels are predicted by cubic Hermite interpolation between solved frames (using
   their tangents) and corrected by a batched square Newton over all their frames at once
   (stacked ``np.linalg.solve``);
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
from linkc.compiler.model import Linkage, State
from linkc.compiler.values import linalg_boundary
from linkc.errors import ArgumentError, Diagnostic, Location, SemanticError, SolveError
from linkc.numeric.blocks import motion_system
from linkc.numeric.core import keeps_branch, newton, single_threaded_blas

#: Newton tolerance on the scaled selected closure rows (as pose solving).
TOL = 1e-12
#: Largest scaled driver change of one step of the coarse pass (radians / length scales).
COARSE_STEP = 0.7
#: Newton tolerance of the coarse pass (its frames are polished to TOL in the last pass).
COARSE_TOL = 1e-8
#: Largest scaled driver spacing of the frames a final batched level is predicted from.
FINE_STEP = 0.03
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
    return list(linkage.motions)


def motion_from_document(
    linkage: Linkage,
    name: str,
    *,
    resolution: int | None = None,
    frames: int | None = None,
    cycle_time: float | None = None,
) -> MotionSpec:
    """The model's motion ``name`` (expressions evaluated with the linkage's values).
    ``resolution``/``frames``/``cycle_time`` override the file's. Unknown names are usage
    errors (:class:`ArgumentError`) with a did-you-mean hint."""
    from linkc.expr import evaluate

    motions = linkage.motions
    if name not in motions:
        close = difflib.get_close_matches(name, list(motions), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        known = ", ".join(motions) or "none"
        raise ArgumentError(f"{linkage.name} has no motion {name!r} (motions: {known}){hint}")
    m = motions[name]
    values = linkage.expression_values()
    keyframes = []
    for kf, keys, locs in zip(m.keyframes, m.key_locations, m.value_locations, strict=True):
        out = {}
        for var, expr in kf.items():
            out[var] = float(evaluate(expr, values, locs[var]))
            check_keyframe_names(linkage, {var: out[var]}, keys[var])
        keyframes.append(out)
    segments = len(keyframes) - 1
    if frames is not None:
        res = distribute_frames(linkage, keyframes, frames)
    elif resolution is not None:
        res = resolutions(resolution, segments, usage=True)
    else:
        res = resolutions(m.resolution, segments, m.resolution_location)
    traces = []
    for tr in m.trace:
        if tr.link not in linkage.link_index:
            raise SemanticError(unknown_link(linkage, tr.link), tr.location)
        point = tuple(float(evaluate(v, values, tr.location)) for v in tr.point)
        traces.append(TracePoint(tr.link, point, tr.location))  # type: ignore[arg-type]
    if cycle_time is None:
        cycle_time = DEFAULT_CYCLE_TIME
        if m.cycle_time is not None:
            cycle_time = budgets.check_cycle_time(
                float(evaluate(m.cycle_time, values, m.cycle_time_location)),
                m.cycle_time_location)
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
        """Every joint variable's value per frame."""
        return self.linkage.variable_values_batch(self.x, self.p)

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


class _Stuck(Exception):
    """The sequential march could not reach a frame."""

    def __init__(self, frame: int, reached: float, x: np.ndarray, d: np.ndarray) -> None:
        super().__init__(frame)
        self.frame, self.reached, self.x, self.d = frame, reached, x, d


class _Solver:
    """State of one motion solve (the linkage, its system and the frame targets)."""

    def __init__(self, linkage: Linkage, drivers: np.ndarray, seg: np.ndarray) -> None:
        self.lk = linkage
        self.p = linkage.reference.p
        self.fn, self.linear = motion_system(linkage, self.p)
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
        #: sign(det J_u) of each solved frame: frames of one branch share it
        self.orient = np.zeros(n_frames)

    def dd(self, f: int) -> np.ndarray:
        """Driver change per frame on the interval starting at frame ``f``."""
        g = min(f, self.drivers.shape[0] - 2)
        return self.drivers[g + 1] - self.drivers[g]

    def speed(self, f: int) -> float:
        """Largest scaled change per frame of a driver or (predicted) loop variable on
        the interval starting at frame ``f``."""
        return float(self.speeds(np.array([f]))[0])

    def speeds(self, frames: np.ndarray) -> np.ndarray:
        g = np.minimum(frames, self.drivers.shape[0] - 2)
        dd = self.drivers[g + 1] - self.drivers[g] if self.drivers.shape[0] > 1 else (
            np.zeros((frames.size, self.di.size)))
        dx = np.einsum("fkm,fm->fk", self.gain[frames], dd)
        out = np.max(np.abs(dd / self.scale[self.di]), axis=1, initial=0.0)
        out = np.maximum(out, np.max(np.abs(dx / self.scale[self.u]), axis=1, initial=0.0))
        return np.maximum(out, 1e-12)

    def accept(self, frames: np.ndarray, x: np.ndarray, jac: np.ndarray,
               polished: bool = True, orient: np.ndarray | None = None,
               gain: np.ndarray | None = None) -> None:
        """Store solved frames (their orientations and tangent gains at the Jacobians
        ``jac``, unless given)."""
        self.x[frames] = x
        self.solved[frames] = True
        self.polished[frames] = polished
        self.gain[frames] = self.linear.gains(jac) if gain is None else gain
        self.orient[frames] = self.linear.orientation(jac) if orient is None else orient

    # -- sequential march from frame a (solved) to frame b on the same segment
    def march(self, a: int, b: int, prev: int | None = None, tol: float = TOL) -> None:
        """Continue from solved frame ``a`` to frame ``b`` (same segment) by tangent
        prediction, Newton correction and step halving; ``prev`` (a solved frame before
        ``a`` on the same segment) adds a curvature term to the first prediction."""
        u, scale = self.u, self.scale[self.u]
        x = self.x[a].copy()
        d0, d1 = self.drivers[a], self.drivers[b]
        delta = d1 - d0
        dscale = float(np.max(np.abs(delta / self.scale[self.di]), initial=0.0))
        tangent = -self.gain[a] @ delta  # dx_u / ds over the whole step
        curve = np.zeros_like(tangent)  # d2x_u / ds2 estimate
        if prev is not None and prev < a:
            back = -self.gain[prev] @ delta
            curve = (tangent - back) * ((b - a) / (a - prev))
        s, h, halvings = 0.0, 1.0, 0
        jac_last = sign_last = gain_last = None
        sign = self.orient[a:a + 1].copy()
        while s < 1.0:
            s_new = min(1.0, s + h)
            guess = x.copy()
            guess[self.di] = d0 + s_new * delta
            hs = s_new - s
            pred_step = tangent * hs + 0.5 * curve * hs * hs
            guess[u] += pred_step
            xn, res, jac = _batch_newton(self.fn, guess[None], self.linear, tol=tol,
                                         max_iter=10)
            dist = float(np.max(np.abs((xn[0, u] - guess[u]) / scale), initial=0.0))
            size = max(float(np.max(np.abs(pred_step / scale), initial=0.0)),
                       dscale * (s_new - s))
            new_sign = None
            if res[0] < tol and dist <= min(0.5, 0.5 * size + 1e-9):
                new_sign = self.linear.orientation(jac)
            if new_sign is not None and keeps_branch(new_sign, sign, np.array([dist]))[0] \
                    and not self.lk.false_roots(xn, self.p)[0]:
                x, s, jac_last, sign_last = xn[0], s_new, jac, new_sign
                sign = new_sign if new_sign[0] != 0.0 else sign
                gain_last = self.linear.gains(jac)
                new_tangent = -gain_last[0] @ delta
                curve = (new_tangent - tangent) / hs if hs > 0 else curve
                tangent = new_tangent
                h = min(2.0 * h, 1.0)
                halvings = 0
                continue
            halvings += 1
            h *= 0.5
            if halvings > MAX_HALVINGS or h < 0.5**MAX_HALVINGS:
                raise _Stuck(b, s, x, d0 + s * delta)
        if jac_last is None:  # a == b or nothing to move
            _, jac_last = self.fn(x[None])
            self.accept(np.array([b]), x[None], jac_last, tol <= TOL)
            return
        self.accept(np.array([b]), x[None], jac_last, tol <= TOL, sign_last, gain_last)

    # -- batched level: predict frames by Hermite interpolation between solved nodes
    def predict(self, targets: np.ndarray) -> np.ndarray:
        """Cubic Hermite prediction of the unknowns (T, k) at unsolved ``targets`` from
        the nearest solved frames on both sides (tangent extrapolation past the last)."""
        u = self.u
        solved = np.nonzero(self.solved)[0]
        pos = np.searchsorted(solved, targets)
        a = solved[np.maximum(pos - 1, 0)]
        has_b = pos < solved.size
        b = np.where(has_b, solved[np.minimum(pos, solved.size - 1)], a)
        last = self.drivers.shape[0] - 2
        step_a = self.drivers[np.minimum(a, last) + 1] - self.drivers[np.minimum(a, last)]
        step_b = self.drivers[np.maximum(b, 1)] - self.drivers[np.maximum(b, 1) - 1]
        h = np.maximum(b - a, 1).astype(float)
        ta = -np.einsum("fkm,fm->fk", self.gain[a], step_a) * h[:, None]
        tb = -np.einsum("fkm,fm->fk", self.gain[b], step_b) * h[:, None]
        s = ((targets - a) / h)[:, None]
        s2, s3 = s**2, s**3
        h00, h10 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s
        h01, h11 = -2 * s3 + 3 * s2, s3 - s2
        xa = self.x[a[:, None], u]
        pred = h00 * xa + h10 * ta + h01 * self.x[b[:, None], u] + h11 * tb
        ext = ~has_b
        if ext.any():
            pred[ext] = xa[ext] + ta[ext] * s[ext]
        return pred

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

    def refine(self, nodes: np.ndarray, spacing: float, jump: float,
               polish: bool = False, rounds: int = 3) -> np.ndarray:
        """Solve frames between consecutive ``nodes`` (spaced so that nothing moves more
        than ``spacing`` (scaled) between them; 0: every frame), all at once; frames that
        do not converge or move more than ``jump`` (scaled) from their prediction are
        predicted again from their solved neighbours (``rounds`` times), then marched to
        from their predecessor. ``polish`` corrects coarse-pass frames to TOL. Returns
        the solved frames."""
        u = self.u
        gaps = np.diff(nodes)
        mask = gaps > 1
        a_n, b_n = nodes[:-1][mask], nodes[1:][mask]
        if spacing > 0:
            speed = np.maximum(self.speeds(a_n), self.speeds(np.maximum(b_n - 1, a_n)))
            stride = np.maximum(1, (spacing / speed).astype(int))
        else:
            stride = np.ones(a_n.size, dtype=int)
        counts = (b_n - a_n - 1) // stride
        keep = counts > 0
        a_n, counts, stride = a_n[keep], counts[keep], stride[keep]
        first = np.repeat(np.cumsum(counts) - counts, counts)
        targets = np.repeat(a_n, counts) + np.repeat(stride, counts) * (
            np.arange(int(counts.sum())) - first + 1)
        rough = nodes[~self.polished[nodes]] if polish else np.zeros(0, dtype=int)
        for _ in range(rounds):
            if targets.size == 0 and rough.size == 0:
                break
            pred = self.predict(targets) if targets.size else np.zeros((0, u.size))
            idx = np.concatenate([targets, rough]).astype(int)
            guess = self.x[idx].copy()
            guess[:, u] = np.concatenate([pred, self.x[rough][:, u]])
            x, res, jac = _batch_newton(self.fn, guess, self.linear, max_iter=6)
            moved = np.max(np.abs((x[:, u] - guess[:, u]) / self.scale[u]), axis=1,
                           initial=0.0)
            orient = self.linear.orientation(jac)
            ok = (res < TOL) & (moved < jump) & keeps_branch(
                orient, self._neighbour_orientation(idx, targets.size), moved)
            if ok.any():
                ok[ok] = ~self.lk.false_roots(x[ok], self.p)
            self.accept(idx[ok], x[ok], jac[ok], orient=orient[ok])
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


def _solve_motion(linkage: Linkage, spec: MotionSpec, allow_partial: bool,
                  progress: Progress | None) -> Motion:
    from linkc.numeric.pose import solve_pose

    drivers, seg = driver_frames(linkage, spec)
    n_frames = drivers.shape[0]
    solver = _Solver(linkage, drivers, seg)
    first = dict(zip(linkage.driving_variables, map(float, drivers[0]), strict=True))
    pose0 = solve_pose(linkage, first)
    x0 = pose0.state.x.copy()
    x0[solver.di] = drivers[0]
    _, jac0 = solver.fn(x0[None])
    solver.accept(np.array([0]), x0[None], jac0)
    report = progress or (lambda done, total: None)

    # coarse pass: from frame to frame on each segment, the next frame chosen so that the
    # drivers and the predicted loop variables move at most COARSE_STEP (scaled)
    failure: _Stuck | None = None
    start = 0
    prev: int | None = None
    for res in spec.resolution:
        end = start + res
        a = start
        while a < end and failure is None:
            b = min(end, a + max(1, int(COARSE_STEP / solver.speed(a))))
            try:
                solver.march(a, b, prev, COARSE_TOL)
                prev, a = a, b
            except _Stuck:
                # locate the exact frame: march frame by frame from a
                try:
                    for g in range(a + 1, b + 1):
                        solver.march(g - 1, g, tol=COARSE_TOL)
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
    warnings: list[Diagnostic] = list(pose0.warnings)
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
    if which is None:
        return SolveError(f"the implicit equations {text}", Location(linkage.path))
    return SolveError(f"the loop closed by pair {which.pair!r} {text}", which.location)

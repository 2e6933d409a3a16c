"""Path synthesis: parameter values whose traced point passes through target points.

Two stages, each a job any scheduler runs (:mod:`linkc.design.schedulers`):

1. global: seeded Latin-hypercube samples of the varied parameters within their bounds,
   each design's traced curve over the motion's frames (batched continuation on the
   model's branch, :mod:`linkc.design.frames`), scored by the RMS distance of the targets
   to the curve's polyline (with ``timing``: to the curve's points at the given driver
   values); the best distinct samples start
2. local refinement: ``scipy.optimize.least_squares`` over the varied parameters and (no
   timing) the driver value of each target, the residuals the traced point's offsets from
   the targets, every evaluation a march of the design from its reference through the
   targets' driver values (so all points lie on the reference's branch); finite-difference
   Jacobians are evaluated as one batch of perturbed designs.

Lengths in model units, angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from linkc.compiler.model import Linkage
from linkc.design.batch import Bound
from linkc.design.frames import FrameData, solve_frames, visit
from linkc.design.job import CHUNK, linkage_of
from linkc.design.march import assemble, march
from linkc.design.params import parameter_function
from linkc.design.space import Axis, DesignSpace
from linkc.numeric.core import single_threaded_blas
from linkc.numeric.motion import MotionSpec, driver_frames

#: Residual of a target whose point cannot be reached (a multiple of the length scale).
UNREACHED = 10.0


@dataclass(frozen=True)
class Problem:
    """A synthesis problem on the model at ``model`` (text digest ``digest``, ``fixed``
    overrides): vary ``vary`` within ``bounds`` so that the point ``trace`` (text
    ``LINK:x,y,z``) passes through ``targets`` (n, 3), at the driver values ``timing``
    (n,) of ``driver`` when given; ``motion`` is the motion of the global stage's curves."""

    model: str
    digest: str
    vary: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    trace: str
    targets: tuple[tuple[float, float, float], ...]
    driver: str
    motion: MotionSpec
    timing: tuple[float, ...] | None = None
    fixed: tuple[tuple[str, float], ...] = ()
    samples: int = 2000
    seed: int = 0
    starts: int = 8

    @property
    def linkage(self) -> Linkage:
        return linkage_of(self.model, self.digest, self.fixed)

    @property
    def space(self) -> DesignSpace:
        axes = tuple(Axis(n, lo, hi) for n, (lo, hi) in zip(self.vary, self.bounds,
                                                            strict=True))
        return DesignSpace(axes, self.samples, self.seed)

    def parameters(self, values: np.ndarray) -> np.ndarray:
        """Full parameter vectors (r, P) for values (r, k) of the varied parameters."""
        lk = self.linkage
        P = np.tile(lk.reference.p, (values.shape[0], 1))
        for j, name in enumerate(self.vary):
            P[:, lk.parameter_names.index(name)] = values[:, j]
        return P

    def point_function(self):
        from linkc.design.measures import parse_trace_point

        link, point = parse_trace_point(self.trace, self.linkage, "--trace")
        return self.linkage.link_index[link], parameter_function(self.linkage, point)


# ----------------------------------------------------------------------------- curves
def curve_points(problem: Problem, P: np.ndarray, theta: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The traced point (r, n, 3) of designs ``P`` (r, P) at driver values ``theta``
    (r, n), reached by continuation from each design's reference (NaN where the design does
    not assemble or its motion locks before a value); and (r, n) True where reached."""
    lk = problem.linkage
    rows, n = theta.shape
    k = lk.driving_variables.index(problem.driver)
    di = lk.driving_index
    x_ref, ok = assemble(lk, P)
    bound = Bound(lk, P)
    ref = lk.reference.x[di]
    t0 = ref[k]
    order = np.argsort(theta, axis=1, kind="stable")
    sorted_t = np.take_along_axis(theta, order, axis=1)
    up = sorted_t >= t0
    n_up = up.sum(axis=1)
    nodes = np.tile(ref, (2 * rows, n + 1, 1))
    counts = np.zeros(2 * rows, dtype=int)
    for r in range(rows):
        fw = sorted_t[r, up[r]]
        bw = sorted_t[r, ~up[r]][::-1]
        for j, path in ((r, fw), (rows + r, bw)):
            nodes[j, 1: 1 + path.size, k] = path
            nodes[j, 1 + path.size:, k] = path[-1] if path.size else t0
            counts[j] = path.size
    ids = np.tile(np.arange(rows), 2)
    sel = np.nonzero(np.tile(ok, 2))[0]
    points = np.full((rows, n, 3), np.nan)
    if sel.size == 0:
        return points, np.zeros((rows, n), dtype=bool)
    w = march(bound, x_ref[ids[sel]], ids[sel], nodes[sel], counts[sel])
    link, point_fn = problem.point_function()
    offsets = point_fn(P)
    xs = np.full((2 * rows, n + 1, x_ref.shape[1]), np.nan)
    xs[sel] = w.x
    for r in range(rows):
        picks = np.concatenate([xs[r, 1: 1 + n_up[r]], xs[rows + r, 1: 1 + n - n_up[r]]])
        good = np.isfinite(picks[:, 0])
        if not good.any():
            continue
        t, _ = bound.forward(picks[good], np.full(int(good.sum()), r))
        tl = t[:, link]
        pts = tl[:, :3, :3] @ offsets[r] + tl[:, :3, 3]
        where = np.concatenate([order[r, up[r]], order[r, ~up[r]][::-1]])[good]
        points[r, where] = pts
    return points, np.isfinite(points[:, :, 0])


def curve_frames(problem: Problem, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each design's traced point over the motion's frames (r, F, 3) (NaN where not
    reached) and the driver's value at each frame (F,)."""
    lk = problem.linkage
    drivers, _ = driver_frames(lk, problem.motion)
    x_ref, ok = assemble(lk, P)
    bound = Bound(lk, P)
    frames = solve_frames(bound, x_ref, ok, drivers)
    link, point_fn = problem.point_function()
    offsets = point_fn(P)
    out = np.full((P.shape[0], drivers.shape[0], 3), np.nan)

    def take(fd: FrameData) -> None:
        t = fd.t[:, link]
        out[fd.rows, fd.frame] = np.einsum("rij,rj->ri", t[:, :3, :3], offsets[fd.rows]) \
            + t[:, :3, 3]

    visit(bound, frames, take, need_variables=False)
    k = lk.driving_variables.index(problem.driver)
    return out, drivers[:, k]


def nearest_on_polyline(curve: np.ndarray, values: np.ndarray, targets: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Distance (r, n) of each target (n, 3) to each design's polyline ``curve`` (r, F, 3)
    (segments between consecutive reached frames) and the driver value there (linear along
    the segment; ``values`` (F,) at the frames). Inf / NaN where a design has no segment."""
    a, b = curve[:, :-1], curve[:, 1:]
    seg = b - a  # (r, S, 3)
    rel = targets[None, None] - a[:, :, None]  # (r, S, n, 3)
    length2 = np.einsum("rsi,rsi->rs", seg, seg)
    with np.errstate(all="ignore"):
        u = np.einsum("rsni,rsi->rsn", rel, seg) / length2[:, :, None]
    u = np.clip(np.nan_to_num(u, nan=0.0), 0.0, 1.0)
    near = a[:, :, None] + u[..., None] * seg[:, :, None]
    dist = np.linalg.norm(near - targets[None, None], axis=3)  # (r, S, n)
    dist = np.where(np.isfinite(dist), dist, np.inf)
    best = np.argmin(dist, axis=1)  # (r, n)
    d = np.take_along_axis(dist, best[:, None], axis=1)[:, 0]
    ub = np.take_along_axis(u, best[:, None], axis=1)[:, 0]
    theta = values[best] + ub * (values[best + 1] - values[best])
    return d, np.where(np.isfinite(d), theta, np.nan)


# ----------------------------------------------------------------------------- jobs
@dataclass(frozen=True)
class GlobalSearch:
    """The global stage as a job: chunk ``first .. stop - 1`` of the samples scored."""

    problem: Problem
    chunk: int = CHUNK
    key: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not self.key:
            import hashlib

            object.__setattr__(self, "key", hashlib.sha256(
                repr(("global", self.problem)).encode()).hexdigest())

    @property
    def size(self) -> int:
        return self.problem.samples

    def chunks(self) -> list[tuple[int, int]]:
        return [(i, min(self.size, i + self.chunk)) for i in range(0, self.size, self.chunk)]

    def evaluate(self, first: int, stop: int) -> dict[str, np.ndarray]:
        with single_threaded_blas():
            return score(self.problem, self.problem.space.values(first, stop))


def score(problem: Problem, values: np.ndarray) -> dict[str, np.ndarray]:
    """RMS distance of the targets to the curves of designs ``values`` (r, k) and the
    driver value of each target's nearest point (r, n)."""
    P = problem.parameters(values)
    targets = np.asarray(problem.targets, dtype=float)
    if problem.timing is not None:
        theta = np.tile(np.asarray(problem.timing, dtype=float), (values.shape[0], 1))
        pts, _ = curve_points(problem, P, theta)
        d = np.linalg.norm(pts - targets[None], axis=2)
        d = np.where(np.isfinite(d), d, np.inf)
    else:
        curve, at = curve_frames(problem, P)
        d, theta = nearest_on_polyline(curve, at, targets)
    rms = np.sqrt(np.mean(d * d, axis=1))
    return {"values": values, "rms": rms, "theta": theta}


@dataclass(frozen=True)
class LocalSearch:
    """The local stage as a job: each start (values (k,), driver values (n,)) refined."""

    problem: Problem
    starts: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...]
    chunk: int = 1
    key: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not self.key:
            import hashlib

            object.__setattr__(self, "key", hashlib.sha256(
                repr(("local", self.problem, self.starts)).encode()).hexdigest())

    @property
    def size(self) -> int:
        return len(self.starts)

    def chunks(self) -> list[tuple[int, int]]:
        return [(i, i + 1) for i in range(self.size)]

    def evaluate(self, first: int, stop: int) -> dict[str, np.ndarray]:
        out = [refine(self.problem, np.array(v), np.array(t)) for v, t in
               self.starts[first:stop]]
        return {k: np.stack([o[k] for o in out]) for k in out[0]}


def refine(problem: Problem, values: np.ndarray, theta: np.ndarray
           ) -> dict[str, np.ndarray]:
    """Least-squares refinement of one start: the varied values (k,), the targets' driver
    values (n,) (kept with timing), the largest distance and the cost."""
    from scipy.optimize import least_squares

    with single_threaded_blas():
        lk = problem.linkage
        scale = max(1.0, lk.length_scale)
        targets = np.asarray(problem.targets, dtype=float)
        k, n = len(problem.vary), targets.shape[0]
        timed = problem.timing is not None
        if timed:
            theta = np.asarray(problem.timing, dtype=float)

        def split(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            z = np.atleast_2d(z)
            th = np.tile(theta, (z.shape[0], 1)) if timed else z[:, k:]
            return z[:, :k], th

        def residuals(zs: np.ndarray) -> np.ndarray:
            v, th = split(zs)
            pts, _ = curve_points(problem, problem.parameters(v), th)
            res = ((pts - targets[None]) / scale).reshape(zs.shape[0], -1)
            return np.where(np.isfinite(res), res, UNREACHED)

        def fun(z: np.ndarray) -> np.ndarray:
            return residuals(z[None])[0]

        def jac(z: np.ndarray) -> np.ndarray:
            h = 1e-7 * np.maximum(1.0, np.abs(z))
            zs = np.tile(z, (z.size + 1, 1))
            zs[1:] += np.diag(h)
            r = residuals(zs)
            return ((r[1:] - r[0]) / h[:, None]).T

        lo = np.array([b[0] for b in problem.bounds] + ([] if timed else [-np.inf] * n))
        hi = np.array([b[1] for b in problem.bounds] + ([] if timed else [np.inf] * n))
        z0 = np.concatenate([values, [] if timed else theta])
        z0 = np.clip(z0, lo, hi)
        sol = least_squares(fun, z0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                            ftol=1e-15, xtol=1e-15, gtol=1e-15, max_nfev=200)
        v, th = split(sol.x)
        pts, _ = curve_points(problem, problem.parameters(v), th)
        d = np.linalg.norm(pts[0] - targets, axis=1)
        d = np.where(np.isfinite(d), d, np.inf)
        return {"values": v[0], "theta": th[0], "distances": d, "max": np.array(d.max()),
                "cost": np.array(float(np.sum(d * d)))}


# ----------------------------------------------------------------------------- driver
@dataclass
class Fit:
    """The best design: varied ``values`` (k,), each target's driver value ``theta``
    (n,) and distance ``distances`` (n,), the design's reference state ``x`` (n_coords,)
    and what the stages saw (``samples`` scored, ``starts`` refined)."""

    values: np.ndarray
    theta: np.ndarray
    distances: np.ndarray
    x: np.ndarray
    samples: int
    starts: int
    interrupted: bool = False


def synthesize(problem: Problem, scheduler, progress=None) -> Fit:
    """Run both stages on ``scheduler`` (:class:`linkc.design.schedulers.Scheduler`)."""
    from linkc.design.schedulers import run

    lk = problem.linkage
    own = np.array([lk.reference.p[lk.parameter_names.index(v)] for v in problem.vary])
    own = np.clip(own, [b[0] for b in problem.bounds], [b[1] for b in problem.bounds])
    found = run(GlobalSearch(problem), scheduler, progress)
    table = found.table(["values", "rms", "theta"])
    mine = score(problem, own[None])
    values = np.concatenate([mine["values"], table["values"].reshape(-1, len(problem.vary))])
    rms = np.concatenate([mine["rms"], table["rms"]])
    theta = np.concatenate([mine["theta"], table["theta"].reshape(values.shape[0] - 1, -1)])
    order = np.argsort(np.where(np.isfinite(rms), rms, np.inf), kind="stable")
    starts = []
    span = np.array([b[1] - b[0] for b in problem.bounds])
    for i in order:
        if not np.isfinite(rms[i]) or len(starts) >= problem.starts:
            break
        if any(np.max(np.abs(values[i] - values[j]) / np.maximum(span, 1e-300)) < 0.02
               for j in starts):
            continue
        starts.append(int(i))
    if not starts:
        from linkc.errors import SolveError

        raise SolveError("no sampled design assembles and reaches the targets: widen "
                         "--bounds or give more --samples")
    job = LocalSearch(problem, tuple((tuple(map(float, values[i])),
                                      tuple(map(float, theta[i]))) for i in starts))
    refined = run(job, scheduler)
    res = refined.table(["values", "theta", "distances", "max", "cost"])
    if res["max"].size == 0:
        raise KeyboardInterrupt
    best = int(np.lexsort((res["cost"], res["max"]))[0])
    v = res["values"][best]
    x, ok = assemble(lk, problem.parameters(v[None]))
    return Fit(v, res["theta"][best], res["distances"][best], x[0], int(rms.size),
               len(starts), found.interrupted or refined.interrupted)

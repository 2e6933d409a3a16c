"""Driving by a target: the inverse linkage (manual section 6.3, ReplaceDrivingVariables).

The placement of a link in the frame of a base link (``T_base_link``; a position only, or a
full placement) replaces the driving variables: they become unknowns together with the loop
variables, and the target's components are the new drivers. The target equations are
entries of ``E = inv(T_g_base · T_target) · T_g_link``: its origin (3 rows, over the length
scale) and, for a full placement, its rotation's skew part (3 rows,
``(E[2,1] - E[1,2]) / 2`` ...), whose Jacobian comes from the joint twists as the loop
closures' does. Solving follows a path from the start state's own placement to the target
(straight line for the position, the geodesic (slerp) for the rotation) with the core's
continuation, refusing false roots, so the result stays on the start's assembly mode and
branch; :func:`solve_target_motion` does the same along Cartesian keyframes.

Angles in radians, lengths in model units, transforms 4x4.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from linkc.compiler.kinematics import hat, rigid_inverse
from linkc.compiler.model import Linkage, State
from linkc.errors import ArgumentError, Diagnostic, Location, SolveError, did_you_mean
from linkc.numeric.core import continuation, newton
from linkc.numeric.pose import Pose, describe_values, finish_pose

TOL = 1e-12
#: largest forward-kinematics error of a reported target (relative to the length scale)
REPRODUCED = 1e-9


@dataclass(frozen=True)
class Target:
    """``T_base_link`` wanted for ``link``: ``matrix`` (4, 4); ``position_only`` when only
    its origin is prescribed (the rotation part is then ignored). ``location``: where the
    target was given (an option or the model's ``drive_by:``)."""

    link: str
    base: str
    matrix: np.ndarray
    position_only: bool = False
    location: Location = field(default_factory=Location)

    def moved(self, matrix: np.ndarray) -> Target:
        return Target(self.link, self.base, matrix, self.position_only, self.location)

    def describe(self) -> str:
        o = ", ".join(f"{v:.6g}" for v in self.matrix[:3, 3])
        what = "position" if self.position_only else "placement with origin"
        return f"{what} ({o}) of link {self.link!r} in the frame of {self.base!r}"


def check_target(linkage: Linkage, target: Target) -> None:
    """Both links must exist (an :class:`ArgumentError` with a did-you-mean)."""
    for key, name in (("link", target.link), ("base", target.base)):
        if name not in linkage.link_index:
            raise ArgumentError(f"`target` {key} {name!r} is not a link of {linkage.name}"
                                + did_you_mean(name, linkage.links))
    if target.link == target.base:
        raise ArgumentError(f"`target`: the link and the base are the same link ({target.link!r})")


# ----------------------------------------------------------------------------- rotations
def _log(r: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of a rotation matrix (3, 3)."""
    c = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(c))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return w / 2.0
    if np.pi - angle < 1e-6:  # half a turn: the axis from the symmetric part
        k = int(np.argmax(np.diag(r)))
        axis = (r[:, k] + np.eye(3)[k]) / np.sqrt(2.0 * (1.0 + r[k, k]))
        return axis * angle
    return w * (angle / (2.0 * np.sin(angle)))


def _exp(v: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(v))
    if angle < 1e-15:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


def interpolate(t0: np.ndarray, t1: np.ndarray, s: float) -> np.ndarray:
    """The placement a fraction ``s`` of the way from ``t0`` to ``t1``: origin on the
    straight line, rotation on the geodesic (slerp)."""
    out = np.eye(4)
    out[:3, 3] = t0[:3, 3] + s * (t1[:3, 3] - t0[:3, 3])
    r0 = t0[:3, :3]
    out[:3, :3] = r0 @ _exp(s * _log(r0.T @ t1[:3, :3]))
    return out


# ----------------------------------------------------------------------------- equations
def _coefficients(position_only: bool, length: float) -> np.ndarray:
    """Rows of the target equations as linear functionals of E: (m, 4, 4)."""
    rows = []
    for i in range(3):
        c = np.zeros((4, 4))
        c[i, 3] = 1.0 / length
        rows.append(c)
    if not position_only:
        for (a, b) in ((2, 1), (0, 2), (1, 0)):
            c = np.zeros((4, 4))
            c[a, b], c[b, a] = 0.5, -0.5
            rows.append(c)
    return np.array(rows)


def placement(linkage: Linkage, x: np.ndarray, p: np.ndarray, link: str, base: str
              ) -> np.ndarray:
    """``T_base_link`` at each row of ``x`` (N, n): (N, 4, 4)."""
    t, _ = linkage.kernel.forward(x[:, : linkage.n_tree], p)
    li, bi = linkage.link_index[link], linkage.link_index[base]
    return rigid_inverse(t[:, bi]) @ t[:, li]


def target_system(linkage: Linkage, p: np.ndarray, target: Target):
    """``fn(x (N, n)) -> (F, J)``: the linkage's pose system with the target equations
    appended (their Jacobian from the joint twists)."""
    k = linkage.kernel
    base_fn = linkage.system(p)
    coef = _coefficients(target.position_only, max(1.0, linkage.length_scale))
    li, bi = linkage.link_index[target.link], linkage.link_index[target.base]
    n = len(linkage.coordinates)
    affects = k.affects_slot if k.shared else k.affects
    cols = k.slot_coord if k.shared else np.arange(k.n_tree)
    sgn = affects[:, li].astype(float) - affects[:, bi]
    ms = np.nonzero(sgn)[0]

    def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f0, j0 = base_fn(x)
        t, xi = k.forward(x[:, : k.n_tree], p, twists=True, per_motion=k.shared)
        ia = rigid_inverse(t[:, bi] @ target.matrix)
        b = t[:, li]
        e = ia @ b
        f = np.einsum("mij,nij->nm", coef, e)
        jac = np.zeros((x.shape[0], coef.shape[0], n))
        if ms.size:
            d = ia[:, None] @ hat(xi[:, ms]) @ b[:, None]  # (N, M, 4, 4)
            part = np.einsum("mij,nkij->nmk", coef, d) * sgn[ms]
            for j, m in enumerate(ms):
                jac[:, :, cols[m]] += part[:, :, j]
        return np.concatenate([f0, f], axis=1), np.concatenate([j0, jac], axis=1)

    return fn


def _unknowns(linkage: Linkage) -> np.ndarray:
    return np.concatenate([linkage.driving_index, linkage.unknown_index]).astype(int)


def target_error(linkage: Linkage, x: np.ndarray, p: np.ndarray, target: Target) -> float:
    """Forward-kinematics error of ``x`` at the target: origin distance (over the length
    scale) and, for a full placement, the largest rotation-matrix entry difference."""
    got = placement(linkage, x[None], p, target.link, target.base)[0]
    err = float(np.linalg.norm(got[:3, 3] - target.matrix[:3, 3])) / max(1.0, linkage.length_scale)
    if not target.position_only:
        err = max(err, float(np.max(np.abs(got[:3, :3] - target.matrix[:3, :3]))))
    return err


# ----------------------------------------------------------------------------- solving
def reach(linkage: Linkage, start: State, target: Target) -> tuple[np.ndarray, float]:
    """Continue from ``start`` along the path from its placement to ``target``:
    ``(x, fraction of the way reached)``."""
    p = start.p
    u = _unknowns(linkage)
    t0 = placement(linkage, start.x[None], p, target.link, target.base)[0]
    if target.position_only:
        t0_goal = t0.copy()
        t0_goal[:3, 3] = target.matrix[:3, 3]
        goal = t0_goal
    else:
        goal = target.matrix

    def make(s: float):
        return target_system(linkage, p, target.moved(interpolate(t0, goal, s))), start.x

    def valid(x: np.ndarray, s: float) -> bool:
        return not linkage.false_roots(x[None], p)[0]

    x, reached, _ = continuation(make, start.x.copy(), u, tol=TOL, scale=linkage.col_scale,
                                 valid=valid, keep_branch=True)
    if reached >= 1.0:
        fn = target_system(linkage, p, target.moved(goal))
        res = newton(fn, x[None], u, tol=1e-15, max_iter=3, scale=linkage.col_scale,
                     dampings=(0.0,), line_search=1)
        if res.residual[0] <= float(np.max(np.abs(fn(x[None])[0]))):
            x = res.x[0]
    return x, reached


def solve_target(linkage: Linkage, target: Target, *, start: State | None = None,
                 strict: bool = False) -> Pose:
    """The pose whose ``T_base_link`` is the target, reached by continuation from
    ``start`` (default: the reference state). Raises a :class:`SolveError` located at the
    target when it is out of reach."""
    check_target(linkage, target)
    st0 = start or linkage.reference
    x, reached = reach(linkage, st0, target)
    err = target_error(linkage, x, st0.p, target) if reached >= 1.0 else np.inf
    if reached < 1.0 or err > REPRODUCED:
        got = placement(linkage, x[None], st0.p, target.link, target.base)[0]
        o = ", ".join(f"{v:.6g}" for v in got[:3, 3])
        raise SolveError(
            f"the target {target.describe()} is out of reach: continuation from the model's "
            f"pose stopped at {reached:.0%} of the way, with the link at ({o}) and "
            f"{describe_values(linkage, x)} (a workspace boundary, a singular pose, or a "
            "placement the linkage cannot take)", target.location)
    return finish_pose(linkage, State(x, st0.p), strict=strict)


def target_document(linkage: Linkage, target: Target, pose: Pose) -> dict:
    """JSON-ready ``{"link", "base", "position_only", "matrix", "drivers", "error"}``."""
    got = placement(linkage, pose.state.x[None], pose.state.p, target.link, target.base)[0]
    return {
        "link": target.link,
        "base": target.base,
        "position_only": target.position_only,
        "matrix": [[float(v) for v in row] for row in target.matrix],
        "achieved": [[float(v) for v in row] for row in got],
        "drivers": {n: pose.variables[n] for n in linkage.driving_variables},
        "error": target_error(linkage, pose.state.x, pose.state.p, target),
    }



# ----------------------------------------------------------------------------- motions
def target_resolutions(targets: Sequence[Target], resolution: int | None, frames: int | None,
                       length: float) -> tuple[int, ...]:
    """Intervals per Cartesian segment: ``resolution`` each (default 10), or ``frames - 1``
    shared out in proportion to each segment's length (origin distance over the length
    scale plus the rotation angle; at least one each, largest remainders)."""
    segments = len(targets) - 1
    if frames is None:
        return (resolution or 10,) * segments
    if frames - 1 < segments:
        raise ArgumentError(f"`frames` {frames} is too small for {segments} segments (needs at "
                            f"least {segments + 1})")
    dist = []
    for a, b in zip(targets, targets[1:], strict=False):
        d = float(np.linalg.norm(b.matrix[:3, 3] - a.matrix[:3, 3])) / max(1.0, length)
        if not a.position_only:
            d += float(np.linalg.norm(_log(a.matrix[:3, :3].T @ b.matrix[:3, :3])))
        dist.append(d)
    dist_arr = np.array(dist) if sum(dist) > 0 else np.ones(segments)
    spare = frames - 1 - segments
    share = dist_arr / dist_arr.sum() * spare
    base = np.floor(share).astype(int)
    for i in np.argsort(-(share - base), kind="stable")[: spare - int(base.sum())]:
        base[i] += 1
    return tuple(int(b) + 1 for b in base)


def frame_targets(targets: Sequence[Target], resolution: Sequence[int]) -> list[Target]:
    """The target of every frame: straight lines (and slerp) between the keyframes."""
    out = [targets[0]]
    for a, b, res in zip(targets, targets[1:], resolution, strict=False):
        for i in range(1, res + 1):
            out.append(b.moved(interpolate(a.matrix, b.matrix, i / res)))
    return out


def solve_target_motion(linkage: Linkage, targets: Sequence[Target], resolution: Sequence[int],
                        *, cycle_time: float = 10.0, start: State | None = None,
                        allow_partial: bool = False):
    """A :class:`~linkc.numeric.motion.Motion` whose frames put the targets' link on the
    Cartesian path through ``targets`` (at least 2, the same link and base), each frame
    continued from the one before (the first from ``start``, default the reference). An
    unreachable frame is a :class:`SolveError` naming it (with ``allow_partial``, the
    frames before it with a warning)."""
    from linkc.numeric.motion import Motion, MotionSpec

    if len(targets) < 2:
        raise ArgumentError("`target_keyframes`: give at least 2")
    for t in targets:
        check_target(linkage, t)
    if len({(t.link, t.base, t.position_only) for t in targets}) > 1:
        raise ArgumentError("`target_keyframes` must all name the same link and base, and "
                            "all be positions or all placements")
    frames = frame_targets(targets, resolution)
    st = start or linkage.reference
    xs: list[np.ndarray] = []
    warnings: list[Diagnostic] = []
    for f, tgt in enumerate(frames):
        try:
            pose = solve_target(linkage, tgt, start=st)
        except SolveError as error:
            text = f"frame {f + 1} of {len(frames)}: {error.message}"
            if not allow_partial or f == 0:
                raise SolveError(text, error.location) from None
            warnings.append(Diagnostic(f"{text}; writing the {f} frames before it "
                                       "(--allow-partial)", error.location, "warning"))
            break
        for w in pose.warnings:  # a limit warning once, not once per frame
            if w not in warnings:
                warnings.append(w)
        st = pose.state
        xs.append(st.x.copy())
    x = np.array(xs)
    drivers = x[:, linkage.driving_index]
    keys = tuple(dict(zip(linkage.driving_variables, map(float, drivers[k]), strict=True))
                 for k in np.cumsum([0, *resolution]) if k < x.shape[0])
    spec = MotionSpec("target", keys if len(keys) > 1 else keys * 2, tuple(resolution),
                      cycle_time=cycle_time, location=targets[0].location)
    times = np.linspace(0.0, cycle_time, len(frames))[: x.shape[0]]
    return Motion(linkage, spec, x, st.p, drivers, times, x.shape[0] == len(frames),
                  tuple(warnings))

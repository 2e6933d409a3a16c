"""Numeric kinematic kernels of a compiled linkage (batched numpy, generated once).

Coordinates ``x`` (shape (N, n)) are the joint variables of the spanning-tree pairs in
definition order, followed by the implicit derived parameters. ``p`` (shape (P,)) are the
simple parameter values. Link transforms ``T_ground_link`` have shape (N, L, 4, 4).

Jacobians are analytic: the twist of each elementary tree motion, in the Ground frame, is
``(v, w)`` with ``w`` the axis and ``v = p x w`` for a rotation through point ``p``,
``(0, axis)`` for a translation, the axis scaled by the motion's coefficient (a helical
joint's one variable drives a rotation and a translation by ``pitch`` per radian).
For a loop-closing pair with ``A = T_g_lower · M_lower`` and ``B = T_g_upper · M_upper``
the relative marker pose is ``E = inv(A) · B`` and
``dE/dx_k = s_k · inv(A) · hat(xi_k) · B`` with ``s_k = [k on upper path] - [k on lower path]``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from linkc.joint_types import Motion, numeric_motion


@dataclass(frozen=True)
class Factor:
    """One factor of a tree step's transform: a constant matrix or an elementary motion.

    A motion moves by ``motion.coefficient * sign * (x[coord] + offset)``; ``offset``
    indexes the scalar constants (``-1``: none). ``const`` indexes the matrix constants.
    """

    const: int = -1
    motion: Motion | None = None
    coord: int = -1
    sign: float = 1.0
    offset: int = -1


@dataclass(frozen=True)
class StepKernel:
    parent: int
    child: int
    factors: tuple[Factor, ...]


@dataclass(frozen=True)
class ClosureRow:
    """One scalar closure equation: entry ``E[i, j]`` of a loop's relative marker pose,
    times ``scale`` (1/length scale for position entries), minus ``target``."""

    i: int
    j: int
    scale: float = 1.0
    target: float = 0.0


@dataclass(frozen=True)
class LoopKernel:
    lower: int  # link index
    upper: int
    lower_marker: int  # matrix-constant index
    upper_marker: int


def rigid_inverse(t: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms (…, 4, 4)."""
    out = np.zeros_like(t)
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def hat(twist: np.ndarray) -> np.ndarray:
    """4x4 matrices of twists (…, 6) ordered (v, w)."""
    v, w = twist[..., :3], twist[..., 3:]
    out = np.zeros(twist.shape[:-1] + (4, 4))
    out[..., 0, 1], out[..., 0, 2] = -w[..., 2], w[..., 1]
    out[..., 1, 0], out[..., 1, 2] = w[..., 2], -w[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -w[..., 1], w[..., 0]
    out[..., :3, 3] = v
    return out


class Kernel:
    """Forward kinematics, twists and loop-closure residuals/Jacobians of one linkage.

    ``constants(p)`` evaluates the parameter-dependent matrices and scalar offsets once per
    parameter vector (cached).
    """

    def __init__(
        self,
        n_links: int,
        n_tree: int,
        steps: tuple[StepKernel, ...],
        loops: tuple[LoopKernel, ...],
        constants_fn: Callable[[np.ndarray], tuple[list[np.ndarray], list[float]]],
    ) -> None:
        self.n_links = n_links
        self.n_tree = n_tree
        self.steps = steps
        self.loops = loops
        self._constants_fn = constants_fn
        self._cache: dict[bytes, tuple[list[np.ndarray], np.ndarray]] = {}
        child_of: dict[int, list[int]] = {}
        for s in steps:
            child_of.setdefault(s.parent, []).append(s.child)
        # motion slots: one per elementary tree motion (a coordinate shared by several pairs,
        # a common variable of attached instances, has several slots)
        slots = [(si, fi) for si, s in enumerate(steps) for fi, f in enumerate(s.factors)
                 if f.motion is not None]
        self._slot_of = {key: m for m, key in enumerate(slots)}
        self.slot_coord = np.array([steps[si].factors[fi].coord for si, fi in slots], dtype=int)
        self.shared = len(set(self.slot_coord.tolist())) < len(slots)
        # affects_slot[m, L]: motion slot m moves link L (the links below its step)
        affects_slot = np.zeros((len(slots), n_links), dtype=bool)
        for si, s in enumerate(steps):
            ms = [self._slot_of[(si, fi)] for fi, f in enumerate(s.factors) if f.motion is not None]
            stack = [s.child]
            while stack:
                link = stack.pop()
                affects_slot[ms, link] = True
                stack.extend(child_of.get(link, []))
        self.affects_slot = affects_slot
        # affects[k, L]: tree coordinate k moves link L (through any of its slots)
        affects = np.zeros((n_tree, n_links), dtype=bool)
        for m, k in enumerate(self.slot_coord):
            affects[k] |= affects_slot[m]
        self.affects = affects

    def constants(self, p: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        key = np.asarray(p, dtype=float).tobytes()
        hit = self._cache.get(key)
        if hit is None:
            mats, scalars = self._constants_fn(np.asarray(p, dtype=float))
            hit = ([np.asarray(m, dtype=float) for m in mats], np.asarray(scalars, dtype=float))
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def constants_batch(self, ps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The constants of many parameter vectors ``ps`` (N, P) at once: matrices
        (N, M, 4, 4) and scalar offsets (N, S) (row ``i`` equals ``constants(ps[i])``)."""
        ps = np.asarray(ps, dtype=float).reshape(len(ps), -1)
        batch = getattr(self._constants_fn, "batch", None)
        if batch is not None:
            return batch(ps)
        rows = [self.constants(p) for p in ps]
        if not rows:
            return np.zeros((0, 0, 4, 4)), np.zeros((0, 0))
        mats = np.array([np.stack(m) if m else np.zeros((0, 4, 4)) for m, _ in rows])
        return mats, np.array([np.asarray(s, dtype=float) for _, s in rows])

    def forward(
        self, x: np.ndarray, p: np.ndarray, *, twists: bool = False, per_motion: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Link transforms (N, L, 4, 4) and, if asked, tree-coordinate twists (N, n_tree, 6).

        A coordinate shared by several pairs gets the twist of its last motion; with
        ``per_motion`` the twists are per motion slot instead (N, n_slots, 6), see
        ``slot_coord`` and ``affects_slot``."""
        mats, scalars = self.constants(p)
        n = x.shape[0]
        t = np.empty((n, self.n_links, 4, 4))
        t[:, 0] = np.eye(4)
        xi = None
        if twists:
            xi = np.zeros((n, self.slot_coord.size if per_motion else self.n_tree, 6))
        for si, s in enumerate(self.steps):
            cur = t[:, s.parent]
            for fi, f in enumerate(s.factors):
                if f.motion is None:
                    cur = cur @ mats[f.const]
                    continue
                value = x[:, f.coord]
                if f.offset >= 0:
                    value = value + scalars[f.offset]
                if xi is not None:
                    col = self._slot_of[(si, fi)] if per_motion else f.coord
                    axis = cur[:, :3, f.motion.axis] * (f.sign * f.motion.coefficient)
                    if f.motion.kind == "R":
                        xi[:, col, 3:] = axis
                        xi[:, col, :3] = np.cross(cur[:, :3, 3], axis)
                    else:
                        xi[:, col, :3] = axis
                cur = cur @ numeric_motion(f.motion, f.sign * value)
            t[:, s.child] = cur
        return t, xi

    def loop_poses(self, t: np.ndarray, p: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per loop: (inv(A), B) with A, B the lower/upper joint-marker frames in Ground."""
        mats, _ = self.constants(p)
        out = []
        for lp in self.loops:
            a = t[:, lp.lower] @ mats[lp.lower_marker]
            b = t[:, lp.upper] @ mats[lp.upper_marker]
            out.append((rigid_inverse(a), b))
        return out

    def relative_poses(self, x: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
        """Per loop: the relative marker pose E = inv(A) · B, (N, 4, 4)."""
        t, _ = self.forward(x, p)
        return [ia @ b for ia, b in self.loop_poses(t, p)]

    def closure(
        self,
        x: np.ndarray,
        p: np.ndarray,
        rows: list[list[ClosureRow]],
        *,
        jacobian: bool = True,
    ) -> tuple[np.ndarray, np.ndarray | None, list[np.ndarray]]:
        """Closure residuals (N, m) of the given rows per loop, their Jacobian
        (N, m, n_tree) with respect to the tree coordinates, and the E matrices."""
        t, xi = self.forward(x, p, twists=jacobian, per_motion=self.shared)
        n = x.shape[0]
        m = sum(len(r) for r in rows)
        f = np.empty((n, m))
        jac = np.zeros((n, m, self.n_tree)) if jacobian else None
        es: list[np.ndarray] = []
        r0 = 0
        for li, ((ia, b), loop_rows) in enumerate(zip(self.loop_poses(t, p), rows, strict=True)):
            e = ia @ b
            es.append(e)
            if not loop_rows:
                continue
            ii = np.array([r.i for r in loop_rows])
            jj = np.array([r.j for r in loop_rows])
            sc = np.array([r.scale for r in loop_rows])
            tg = np.array([r.target for r in loop_rows])
            f[:, r0 : r0 + len(loop_rows)] = (e[:, ii, jj] - tg) * sc
            if jac is not None and xi is not None and self.shared:
                lp = self.loops[li]
                sgn = self.affects_slot[:, lp.upper].astype(float) - self.affects_slot[:, lp.lower]
                ms = np.nonzero(sgn)[0]
                if ms.size:
                    d = ia[:, None] @ hat(xi[:, ms]) @ b[:, None]
                    part = np.swapaxes(d[:, :, ii, jj], 1, 2) * sgn[ms] * sc[:, None]
                    for j, m in enumerate(ms):
                        jac[:, r0 : r0 + len(loop_rows), self.slot_coord[m]] += part[:, :, j]
            elif jac is not None and xi is not None:
                lp = self.loops[li]
                sgn = self.affects[:, lp.upper].astype(float) - self.affects[:, lp.lower]
                ks = np.nonzero(sgn)[0]
                if ks.size:
                    # dE_k = s_k inv(A) hat(xi_k) B  -> (N, K, 4, 4)
                    d = ia[:, None] @ hat(xi[:, ks]) @ b[:, None]
                    jac[:, r0 : r0 + len(loop_rows), ks] = (
                        np.swapaxes(d[:, :, ii, jj], 1, 2) * sgn[ks] * sc[:, None]
                    )
            r0 += len(loop_rows)
        return f, jac, es

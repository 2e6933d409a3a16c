"""Batched continuation over designs: every row of a batch is one design, solved at once.

Two walks, each the batched form of a single-design solver of :mod:`linkc.numeric`:

- :func:`assemble`: the design's reference state, reached from the model's reference by
  continuation in the parameters at fixed driving values (as ``--param`` does, so the
  assembly mode is the model's);
- :func:`march`: from a solved state along a piecewise-linear path of driving values
  (nodes), each row with its own step: a tangent predictor ``dx_u/ds = -J_u^-1 J_d dd/ds``,
  a batched Newton corrector (:func:`linkc.numeric.core.newton`), steps limited so that no
  coordinate moves more than :data:`STEP` (scaled) and halved when Newton fails or the
  corrected point jumps away from the prediction (a branch change). A row whose driver step
  falls below :data:`LOCK_STEP` is locked: the loop cannot be continued there (a dead
  point when the loop Jacobian is singular there, see :func:`dead_point`).

Each row's result depends on that row only (no step is shared between rows), so a design
gives the same numbers in any batch. Angles in radians, lengths in model units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linkc.compiler.model import Linkage
from linkc.design.batch import Bound
from linkc.numeric.core import DenseLinear, keeps_branch, newton, orientation
from linkc.numeric.small import SmallLinear

#: Newton tolerance on the scaled selected closure rows (as pose and motion solving).
TOL = 1e-12
#: Largest scaled change of a coordinate in one predicted step (radians / length scales).
STEP = 0.25
#: A row is locked when its driver step falls below this (scaled: radians / length scales).
LOCK_STEP = 1e-6
#: Newton iterations per corrector step (a good prediction needs two or three).
NEWTON_ITER = 4
#: Largest scaled distance of a corrected point from its start in parameter continuation.
JUMP = 0.5


def _linear(lk: Linkage, scale: np.ndarray) -> SmallLinear:
    return SmallLinear(lk.unknown_index, lk.driving_index, scale)


def _with_ids(x: np.ndarray, ids: np.ndarray) -> np.ndarray:
    return np.concatenate([x, ids[:, None].astype(float)], axis=1)


# ----------------------------------------------------------------------------- assembly
def assemble(linkage: Linkage, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference states of the designs ``P`` (R, P): ``(x (R, n), ok (R,))``, reached from
    the model's reference by continuation from its parameters to each row's at the model's
    driving values (steps: all the way first, then halved on failure, at most 1/4 after a
    success; predicted by the secant of the last two states). ``ok`` is False where the
    loops cannot close on the way (the design does not assemble on the model's branch)."""
    lk = linkage
    rows = P.shape[0]
    p0, x0 = lk.reference.p, lk.reference.x
    x = np.tile(x0, (rows, 1))
    x_prev = x.copy()
    s = np.zeros(rows)
    s_prev = np.zeros(rows)
    has_prev = np.zeros(rows, dtype=bool)
    h = np.ones(rows)
    failed = np.zeros(rows, dtype=bool)
    u = lk.unknown_index
    su = lk.col_scale[u]
    same = np.all(P == p0, axis=1)
    s[same] = 1.0
    _, jac0 = Bound(lk, p0[None]).evaluate(x0[None], np.zeros(1, np.intp))
    sign = np.full(rows, orientation(jac0[:, :, u])[0])  # the model's branch: kept
    while True:
        act = np.nonzero((s < 1.0) & ~failed)[0]
        if act.size == 0:
            break
        s_new = np.minimum(1.0, s[act] + h[act])
        bound = Bound(lk, p0 + s_new[:, None] * (P[act] - p0))
        guess = x[act].copy()
        pr = has_prev[act]
        ratio = (s_new - s[act]) / np.maximum(s[act] - s_prev[act], 1e-300)
        guess[pr] += (x[act][pr] - x_prev[act][pr]) * ratio[pr, None]
        ids = np.arange(act.size)
        res = newton(bound.system, _with_ids(guess, ids), u, tol=TOL, max_iter=10,
                     max_step=0.5, line_search=0, linear=_linear(lk, bound.scale))
        xn = res.x[:, :-1]
        dist = np.max(np.abs((xn[:, u] - guess[:, u]) / su), axis=1, initial=0.0)
        new_sign = orientation(bound.evaluate(xn, ids)[1][:, :, u])
        ok = res.converged & (dist < JUMP) & keeps_branch(new_sign, sign[act], dist)
        if ok.any():
            t, es = bound.forward(xn[ok], ids[ok])
            ok[ok] = ~bound.invalid(xn[ok], ids[ok], es)
        good, bad = act[ok], act[~ok]
        sign[good] = np.where(new_sign[ok] != 0.0, new_sign[ok], sign[good])
        x_prev[good], s_prev[good], has_prev[good] = x[good], s[good], True
        x[good], s[good] = xn[ok], s_new[ok]
        h[good] = np.minimum(2.0 * h[good], 0.25)
        h[bad] *= 0.5
        failed[bad] |= h[bad] < 1e-7
    return x, ~failed


# ----------------------------------------------------------------------------- march
@dataclass
class Walk:
    """The result of :func:`march` for R rows over paths of K + 1 nodes: ``x`` (R, K + 1, n)
    the solved state at each node (NaN beyond ``reached``), ``reached`` (R,) the number of
    nodes reached (1: only the start), ``locked`` (R,) True where the path could not be
    continued, ``lock_x`` (R, n) the last state reached on the way (at the lock when
    locked), ``steps`` the number of batched steps taken."""

    x: np.ndarray
    reached: np.ndarray
    locked: np.ndarray
    lock_x: np.ndarray
    steps: int


def march(bound: Bound, x0: np.ndarray, ids: np.ndarray, nodes: np.ndarray,
          counts: np.ndarray) -> Walk:
    """March rows from ``x0`` (R, n) (solved at ``nodes[:, 0]``) of designs ``ids`` (R,)
    of ``bound`` along their driver paths ``nodes`` (R, K + 1, m), row ``r`` over its first
    ``counts[r]`` segments; see the module docstring. The predictor is the Hermite
    extrapolation of the last (up to :data:`HISTORY`) states and their tangents where they
    lie on one straight stretch of the path, else the tangent."""
    lk = bound.lk
    u, di = lk.unknown_index, lk.driving_index
    su, sd = lk.col_scale[u], lk.col_scale[di]
    linear = _linear(lk, bound.scale[:-1])
    rows, k_max = x0.shape[0], nodes.shape[1] - 1
    out = np.full((rows, k_max + 1, x0.shape[1]), np.nan)
    out[:, 0] = x0
    st = _MarchState(x0, u, di.size)
    done = counts <= 0
    _, jac = bound.evaluate(st.x, ids)
    st.start(linear.gains(jac))
    sign = orientation(jac[:, :, u])
    steps = 0
    while True:
        act = np.nonzero(~done)[0]
        if act.size == 0:
            break
        steps += 1
        seg = st.seg[act]
        a = nodes[act, seg]
        delta = nodes[act, seg + 1] - a
        tangent = -np.einsum("rkm,rm->rk", st.gains[act], delta)
        reach = np.max(np.abs(delta / sd), axis=1, initial=0.0)
        speed = np.maximum(np.max(np.abs(tangent / su), axis=1, initial=0.0), reach)
        s0 = st.s[act]
        step = np.minimum(np.minimum(st.h[act], 1.0 - s0), STEP / np.maximum(speed, 1e-300))
        s_new = s0 + step
        s_new = np.where(1.0 - s_new < 1e-12, 1.0, s_new)
        step = s_new - s0
        guess = st.x[act]
        guess[:, di] = a + s_new[:, None] * delta
        pred = _predict(st, act, nodes, delta, tangent, step)
        guess[:, u] += pred
        xn, converged, jac = correct(bound, guess, ids[act], linear)
        dist = np.max(np.abs((xn[:, u] - guess[:, u]) / su), axis=1, initial=0.0)
        size = np.maximum(np.max(np.abs(pred / su), axis=1, initial=0.0), step * reach)
        new_sign = orientation(jac[:, :, u])
        ok = converged & (dist <= np.minimum(0.5, 0.5 * size + 1e-9)) & keeps_branch(
            new_sign, sign[act], dist)
        good, bad = act[ok], act[~ok]
        sign[good] = np.where(new_sign[ok] != 0.0, new_sign[ok], sign[good])
        st.advance(good, xn[ok], linear.gains(jac[ok]), s_new[ok], step[ok])
        arrived = good[st.s[good] >= 1.0]
        st.seg[arrived] += 1
        st.s[arrived] = 0.0
        out[arrived, st.seg[arrived]] = st.x[arrived]
        done[arrived] = st.seg[arrived] >= counts[arrived]
        st.h[bad] = 0.5 * step[~ok]
        stuck = bad[st.h[bad] * reach[~ok] < LOCK_STEP]
        st.locked[stuck] = True
        done[stuck] = True
    return Walk(out, st.seg + 1, st.locked, st.x, steps)


def correct(bound: Bound, guess: np.ndarray, ids: np.ndarray, linear: DenseLinear,
            max_iter: int = NEWTON_ITER) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Batched Newton from ``guess`` (r, n) of designs ``ids``: ``(x, converged (r,),
    J at x (r, m, n))``. A row stops, unconverged, as soon as an iteration fails to halve
    its residual (a prediction past a dead point or onto another branch fails in one or two
    iterations instead of ``max_iter``); steps longer than 0.5 (scaled) are shortened."""
    u, su = linear.unknown, linear.su
    x = guess
    f, jac = bound.evaluate(x, ids)
    res = np.max(np.abs(f), axis=1, initial=0.0)
    res = np.where(np.isfinite(res), res, np.inf)
    failed = np.zeros(x.shape[0], dtype=bool)
    for _ in range(max_iter):
        todo = (res >= TOL) & ~failed
        act = np.nonzero(todo)[0]
        if act.size == 0:
            break
        every = act.size == x.shape[0]
        ja, fa = (jac, f) if every else (jac[act], f[act])
        dx = linear.newton_step(ja, fa)
        big = np.max(np.abs(dx), axis=1, initial=0.0)
        dx *= np.minimum(1.0, 0.5 / np.maximum(big, 1e-300))[:, None]
        xa = x.copy() if every else x[act]
        xa[:, u] += dx * su
        fa, ja = bound.evaluate(xa, ids if every else ids[act])
        ra = np.max(np.abs(fa), axis=1, initial=0.0)
        ra = np.where(np.isfinite(ra), ra, np.inf)
        if every:
            failed = ~(ra < 0.5 * res)
            x, f, jac, res = xa, fa, ja, ra
        else:
            failed[act] = ~(ra < 0.5 * res[act])
            x[act], f[act], jac[act], res[act] = xa, fa, ja, ra
    return x, res < TOL, jac


#: States the march's predictor extrapolates from.
HISTORY = 3


class _MarchState:
    """Per-row state of :func:`march`: the current state ``x`` at path position
    ``seg + s`` with its tangent gains, the unknowns, gains and positions of the last
    :data:`HISTORY` accepted states (newest last), the step ``h``."""

    def __init__(self, x0: np.ndarray, u: np.ndarray, m: int) -> None:
        rows = x0.shape[0]
        self.u = u
        self.x = x0.copy()
        self.seg = np.zeros(rows, dtype=np.intp)
        self.s = np.zeros(rows)
        self.h = np.ones(rows)
        self.gains = np.zeros((rows, u.size, m))
        self.locked = np.zeros(rows, dtype=bool)
        self.hx = np.zeros((rows, HISTORY, u.size))
        self.hg = np.zeros((rows, HISTORY, u.size, m))
        self.ht = np.zeros((rows, HISTORY))
        self.hseg = np.zeros((rows, HISTORY), dtype=np.intp)
        self.count = np.zeros(rows, dtype=np.intp)

    def start(self, gains: np.ndarray) -> None:
        self.gains[:] = gains
        self.hx[:, -1] = self.x[:, self.u]
        self.hg[:, -1] = gains
        self.count[:] = 1

    def advance(self, rows: np.ndarray, x: np.ndarray, gains: np.ndarray, s: np.ndarray,
                step: np.ndarray) -> None:
        """Accept the new states of ``rows``."""
        t = self.seg[rows] + s
        for name, new in (("hx", x[:, self.u]), ("hg", gains), ("ht", t),
                          ("hseg", self.seg[rows])):
            arr = getattr(self, name)
            arr[rows, :-1] = arr[rows, 1:]
            arr[rows, -1] = new
        self.count[rows] = np.minimum(self.count[rows] + 1, HISTORY)
        self.x[rows] = x
        self.gains[rows] = gains
        self.s[rows] = s
        self.h[rows] = np.minimum(2.0 * step, 1.0)


def _predict(st: _MarchState, act: np.ndarray, nodes: np.ndarray, delta: np.ndarray,
             tangent: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Predicted change of the unknowns (r, k) over ``step`` of the current segment: the
    Hermite polynomial through the remembered states on the current straight stretch."""
    pred = tangent * step[:, None]
    count = st.count[act]
    for q in range(HISTORY, 1, -1):
        usable = count >= q
        if not usable.any():
            continue
        w = np.nonzero(usable)[0]
        rows = act[w]
        segs = st.hseg[rows, HISTORY - q:]
        deltas = nodes[rows[:, None], segs + 1] - nodes[rows[:, None], segs]
        tol = 1e-9 * np.max(np.abs(delta[w]), axis=1, initial=0.0)[:, None, None]
        same = np.all(np.abs(deltas - delta[w][:, None]) <= tol, axis=(1, 2))
        ts = st.ht[rows, HISTORY - q:]
        same &= np.all(np.diff(ts, axis=1) > 0, axis=1)
        if not same.any():
            count[w] = np.minimum(count[w], q - 1)
            continue
        w, rows, ts = w[same], rows[same], ts[same]
        xs = st.hx[rows, HISTORY - q:]
        ms = -np.einsum("rqkm,rm->rqk", st.hg[rows, HISTORY - q:], delta[w])
        t_new = ts[:, -1] + step[w]
        pred[w] = _hermite(ts, xs, ms, t_new) - xs[:, -1]
        count[w] = 0  # done: no lower order for these rows
    return pred


def _hermite(ts: np.ndarray, xs: np.ndarray, ms: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Value at ``t`` (r,) of the polynomial matching values ``xs`` (r, q, k) and slopes
    ``ms`` at the nodes ``ts`` (r, q): confluent divided differences."""
    q = ts.shape[1]
    z = np.repeat(ts, 2, axis=1)  # (r, 2q)
    table = [np.repeat(xs, 2, axis=1)]  # order 0: (r, 2q, k)
    first = np.empty_like(table[0])
    first[:, 0::2] = ms
    first[:, 1::2] = ms
    diff = (xs[:, 1:] - xs[:, :-1]) / (ts[:, 1:] - ts[:, :-1])[:, :, None]
    first[:, 2::2] = diff
    table.append(first[:, 1:])
    for order in range(2, 2 * q):
        prev = table[-1]
        span = (z[:, order:] - z[:, :-order])[:, :, None]
        table.append((prev[:, 1:] - prev[:, :-1]) / span)
    out = table[0][:, 0].copy()
    basis = np.ones(t.shape)
    for order in range(1, 2 * q):
        basis = basis * (t - z[:, order - 1])
        out += table[order][:, 0] * basis[:, None]
    return out


def sigma_min(bound: Bound, x: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """(r,) smallest singular value of the scaled loop Jacobian ``J_u`` at rows ``x``."""
    lk = bound.lk
    u = lk.unknown_index
    if u.size == 0 or x.shape[0] == 0:
        return np.full(x.shape[0], np.inf)
    _, jac = bound.evaluate(x, ids)
    sv = np.linalg.svd(jac[:, :, u] * lk.col_scale[u], compute_uv=False)
    return sv[:, -1]


# ----------------------------------------------------------------------------- dead points
def _det(a: np.ndarray) -> np.ndarray:
    k = a.shape[1]
    if k == 1:
        return a[:, 0, 0]
    if k == 2:
        return a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
    return np.linalg.det(a)


def dead_point(bound: Bound, x: np.ndarray, ids: np.ndarray, direction: np.ndarray,
               max_iter: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Dead points near rows ``x`` (r, n), the last states before a lock of a march along
    driver ``direction`` (m,): Newton on the extended system ``F(x) = 0, det(J_u) = 0`` in
    the unknowns and the position along the direction (the determinant's derivatives by
    forward differences). Returns the solved states (r, n) and (r,) True where it
    converged (a dead point: the loop Jacobian is singular there)."""
    from linkc.numeric.small import small_solve

    lk = bound.lk
    u, di = lk.unknown_index, lk.driving_index
    su = lk.col_scale[u]
    e = np.asarray(direction, dtype=float)
    k = u.size
    y = x.copy()
    done = np.zeros(x.shape[0], dtype=bool)
    good = np.zeros(x.shape[0], dtype=bool)
    if k == 0 or x.shape[0] == 0:
        return y, good

    def delta(xs: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        f, jac = bound.evaluate(xs, ids[rows])
        return f, jac, _det(jac[:, :, u] * su)

    eps = 1e-7
    for _ in range(max_iter):
        act = np.nonzero(~done)[0]
        if act.size == 0:
            break
        xa = y[act]
        f, jac, d0 = delta(xa, act)
        a = np.zeros((act.size, k + 1, k + 1))
        a[:, :k, :k] = jac[:, :, u] * su
        a[:, :k, k] = jac[:, :, di] @ e
        for j in range(k + 1):
            xp = xa.copy()
            if j < k:
                xp[:, u[j]] += eps * su[j]
            else:
                xp[:, di] += eps * e
            a[:, k, j] = (delta(xp, act)[2] - d0) / eps
        rhs = -np.concatenate([f, d0[:, None]], axis=1)
        step = small_solve(a, rhs)
        big = np.max(np.abs(step), axis=1)
        step *= np.minimum(1.0, 0.1 / np.maximum(big, 1e-300))[:, None]
        xa = xa.copy()
        xa[:, u] += step[:, :k] * su
        xa[:, di] += step[:, k:] * e
        y[act] = xa
        res = np.max(np.abs(f), axis=1, initial=0.0)
        conv = (big < 1e-10) & (res < 1e-9)
        good[act[conv]] = True
        done[act[conv | ~np.isfinite(big)]] = True
    f, _, _ = delta(y, np.arange(y.shape[0]))
    good &= np.max(np.abs(f), axis=1, initial=0.0) < 1e-9
    return y, good

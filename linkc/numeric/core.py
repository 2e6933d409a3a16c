"""The one numeric core: batched Newton / Levenberg-Marquardt, the tangent predictor and
continuation, shared by compilation (assembly, generic samples, the reference state), pose
solving, motions and rates.

A *system* is a function ``fn(x) -> (F, J)`` with ``x`` of shape (N, n), ``F`` (N, m) and
``J`` (N, m, n) over all coordinates; callers name the unknown columns. Everything is
batched over N so whole motions are corrected at once. Columns are scaled by ``scale`` (n,)
(the model's length scale for translations) so that tolerances and step limits compare
radians with lengths.

This module depends on numpy only (and threadpoolctl, lazily): the compiler may use it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

System = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: default step regularisations of the damped solver (Levenberg-Marquardt factors of s_max)
DAMPINGS = (0.0, 1e-3, 1e-1, 1.0)


@dataclass
class NewtonResult:
    """``x`` (N, n), ``residual`` (N,) max abs, ``converged`` (N,) bool, the number of
    iterations and, from the undamped batched solver, the Jacobian at ``x`` (N, m, n)."""

    x: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    iterations: int
    jacobian: np.ndarray | None = None


def max_abs(f: np.ndarray) -> np.ndarray:
    """Row-wise max abs (N, m) -> (N,); zeros for m = 0."""
    return np.max(np.abs(f), axis=1) if f.shape[1] else np.zeros(f.shape[0])


# ------------------------------------------------------------------------- linear algebra
def stacked_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stacked solves ``a x = b`` (N, k, k), (N, k); pseudo-inverse where singular."""
    try:
        out = np.linalg.solve(a, b[..., None])[..., 0]
        if np.all(np.isfinite(out)):
            return out
    except np.linalg.LinAlgError:
        pass
    return (np.linalg.pinv(a, rcond=1e-12) @ b[..., None])[..., 0]


def step(a: np.ndarray, f: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """Newton/Gauss-Newton step ``a dx = -f`` for one row (minimum norm when
    underdetermined); a truncated pseudo-inverse when ``a`` is (near) singular,
    Levenberg-Marquardt damping ``damping * s_max`` when asked."""
    m, n = a.shape
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(f))):
        return np.zeros(n)  # an overflowed system: no step; the caller reports it
    if m == n and damping == 0.0:
        try:
            s = np.linalg.solve(a, -f)
            if np.all(np.isfinite(s)):
                return s
        except np.linalg.LinAlgError:
            pass
    try:
        u_, sv, vt = np.linalg.svd(a, full_matrices=False)
    except np.linalg.LinAlgError:  # pragma: no cover - LAPACK gave up on a finite matrix
        return np.zeros(n)
    if sv.size == 0:
        return np.zeros(n)
    if damping > 0.0:
        lam = damping * sv[0]
        coef = sv / (sv**2 + lam**2)
    else:
        keep = sv > 1e-10 * sv[0]
        coef = np.where(keep, 1.0 / np.where(keep, sv, 1.0), 0.0)
    return -(vt.T * coef) @ (u_.T @ f)


def tangent_gains(jac: np.ndarray, unknown: np.ndarray, driving: np.ndarray) -> np.ndarray:
    """``G = J_u^-1 J_d`` per row (N, k, m): the tangent is ``dx_u/ds = -G dd/ds``."""
    ju = jac[:, :, unknown]
    jd = jac[:, :, driving]
    if jd.shape[2] == 0 or ju.shape[2] == 0:
        return np.zeros((jac.shape[0], ju.shape[2], jd.shape[2]))
    try:
        out = np.linalg.solve(ju, jd)
        if np.all(np.isfinite(out)):
            return out
    except np.linalg.LinAlgError:
        pass
    return np.linalg.pinv(ju, rcond=1e-12) @ jd


def tangent_step(fn: System, x: np.ndarray, guess: np.ndarray, u: np.ndarray) -> np.ndarray:
    """First-order change of the unknowns when the fixed coordinates move from ``x`` to
    ``guess`` (both (n,)): ``dx_u = -J_u^-1 J d`` with d the fixed coordinates' change (zero
    when J_u is singular or not square)."""
    _, jac = fn(x[None])
    j = jac[0]
    d = guess - x
    d[u] = 0.0
    if not np.any(d) or j.shape[0] != u.size:
        return np.zeros(u.size)
    try:
        out = np.linalg.solve(j[:, u], -(j @ d))
    except np.linalg.LinAlgError:
        return np.zeros(u.size)
    return out if np.all(np.isfinite(out)) else np.zeros(u.size)


class DenseLinear:
    """Linear algebra of a system whose Jacobian is dense (N, m, n): the scaled Newton step
    and the tangent gains over the unknown and driving columns."""

    def __init__(self, unknown: np.ndarray, driving: np.ndarray, scale: np.ndarray) -> None:
        self.unknown = np.asarray(unknown, dtype=int)
        self.driving = np.asarray(driving, dtype=int)
        self.su = np.asarray(scale, dtype=float)[self.unknown]

    def newton_step(self, jac: np.ndarray, f: np.ndarray) -> np.ndarray:
        """The scaled step ``y`` (N, k): ``J_u (y * scale) = -f``."""
        return stacked_solve(jac[:, :, self.unknown] * self.su, -f)

    def gains(self, jac: np.ndarray) -> np.ndarray:
        return tangent_gains(jac, self.unknown, self.driving)

    def orientation(self, jac: np.ndarray) -> np.ndarray:
        """sign(det J_u) per row (N,): -1, 1, or 0 where J_u is not square or singular."""
        return orientation(jac[:, :, self.unknown])


#: A step whose corrected point is this close (scaled) to its prediction may change
#: sign(det J_u): it passes smoothly through a singular point rather than jumping branches.
CROSSING_TOL = 1e-7


def keeps_branch(new, old, moved):
    """(N,) (or scalar) True where a corrected point stays on its branch: sign(det J_u)
    ``new`` equals the ``old`` one (or either is unknown, 0), or the point moved less than
    :data:`CROSSING_TOL` (scaled) from its prediction (a smooth pass through a singular
    point). A change otherwise means the step jumped to another assembly branch."""
    return (new == old) | (new == 0.0) | (old == 0.0) | (moved < CROSSING_TOL)


def orientation(a: np.ndarray) -> np.ndarray:
    """sign(det a) of stacked square matrices a (N, k, k); 0 where not square or not
    finite. A continuous path of regular points keeps it: a change means the path crossed
    a singular configuration, or jumped to another assembly branch."""
    n = a.shape[0]
    if a.ndim != 3 or a.shape[1] != a.shape[2]:
        return np.zeros(n)
    if a.shape[1] == 0:
        return np.ones(n)
    with np.errstate(all="ignore"):
        sign, _ = np.linalg.slogdet(a)
    return np.where(np.isfinite(sign), sign, 0.0)


# ------------------------------------------------------------------------- Newton
def newton(
    fn: System,
    x0: np.ndarray,
    unknown: np.ndarray,
    *,
    tol: float = 1e-12,
    max_iter: int = 30,
    scale: np.ndarray | None = None,
    max_step: float = 1.0,
    dampings: tuple[float, ...] = DAMPINGS,
    line_search: int = 10,
    linear: DenseLinear | None = None,
) -> NewtonResult:
    """Solve ``F(x) = 0`` in the columns ``unknown`` for every row of ``x0`` (N, n).

    ``line_search > 0``: damped Newton (Gauss-Newton, minimum norm, for non-square systems)
    with a backtracking line search on ``|F|`` of that many halvings and, when a step does
    not decrease ``|F|``, Levenberg-Marquardt regularisation by ``dampings`` in turn.
    ``line_search == 0``: plain Newton on every row at once (stacked solves), each step
    accepted, for systems whose predictor is good (motion frames); the result then carries
    the Jacobian at ``x``, and ``linear`` (default :class:`DenseLinear`; a block solver of
    :mod:`linkc.numeric.blocks` for sparse Jacobians) does its linear algebra. Steps longer
    than ``max_step`` (scaled) are shortened. Converged where ``max|F| < tol``.
    """
    x = np.array(x0, dtype=float, copy=True)
    u = np.asarray(unknown, dtype=int)
    col = np.ones(x.shape[1]) if scale is None else np.asarray(scale, dtype=float)
    if line_search == 0:
        solver = linear if linear is not None else DenseLinear(u, np.zeros(0, int), col)
        return _newton_batched(fn, x, solver, tol, max_iter, max_step)
    f, jac = fn(x)
    res = max_abs(f)
    if u.size == 0:
        return NewtonResult(x, res, res < tol, 0)
    su = col[u]
    if x.shape[0] == 1 and f.shape[1] == u.size:
        fast = _newton_single(fn, x[0], f[0], jac[0], u, su, tol, max_iter, max_step)
        if fast is not None:
            return fast
    return _newton_damped(fn, x, f, jac, u, su, tol, max_iter, max_step, dampings, line_search)


def _newton_batched(fn: System, x: np.ndarray, linear: DenseLinear, tol: float,
                    max_iter: int, max_step: float) -> NewtonResult:
    u, su = linear.unknown, linear.su
    f, jac = fn(x)
    res = max_abs(f)
    it = 0
    while it < max_iter:
        todo = (res >= tol) & np.isfinite(res)
        if todo.all():  # every row moves: no gathering and scattering
            it += 1
            x[:, u] += _limited(linear.newton_step(jac, f), max_step) * su
            f, jac = fn(x)
            res = max_abs(f)
            continue
        act = np.nonzero(todo)[0]
        if act.size == 0:
            break
        it += 1
        xa = x[act]
        xa[:, u] += _limited(linear.newton_step(jac[act], f[act]), max_step) * su
        fa, ja = fn(xa)
        x[act], f[act], jac[act] = xa, fa, ja
        res[act] = max_abs(fa)
    res = np.where(np.isfinite(res), res, np.inf)
    return NewtonResult(x, res, res < tol, it, jac)


def _limited(dx: np.ndarray, max_step: float) -> np.ndarray:
    """Scaled steps ``dx`` (N, k) shortened to at most ``max_step`` (max norm) each."""
    big = np.max(np.abs(dx), axis=1)
    dx *= np.minimum(1.0, max_step / np.maximum(big, 1e-300))[:, None]
    return dx


def _newton_single(fn, x, f, jac, u, scale, tol, max_iter, max_step) -> NewtonResult | None:
    """Plain Newton for one pose of a square system with a short backtracking line search;
    ``None`` when it stalls (the caller then runs the damped, regularised loop)."""
    x = x.copy()
    norm = float(np.sqrt(f @ f))
    for it in range(max_iter + 1):
        res = float(np.max(np.abs(f)))
        if res < tol:
            return NewtonResult(x[None], np.array([res]), np.array([True]), it)
        if it == max_iter:
            return None
        try:
            dx = np.linalg.solve(jac[:, u] * scale, -f) * scale
        except np.linalg.LinAlgError:
            return None
        big = float(np.max(np.abs(dx / scale)))
        if not np.isfinite(big):
            return None
        if big > max_step:
            dx *= max_step / big
        alpha = 1.0
        for _ in range(4):
            xt = x.copy()
            xt[u] += alpha * dx
            ft, jt = fn(xt[None])
            nt = float(np.sqrt(ft[0] @ ft[0]))
            if nt < (1 - 1e-4 * alpha) * norm or float(np.max(np.abs(ft[0]))) < tol:
                x, f, jac, norm = xt, ft[0], jt[0], nt
                break
            alpha *= 0.5
        else:
            return None
    return None


def _newton_damped(fn, x, f, jac, u, scale, tol, max_iter, max_step, dampings,
                   line_search) -> NewtonResult:
    """Per-row damped Newton with backtracking and Levenberg-Marquardt fallbacks."""
    n = x.shape[0]
    res = max_abs(f)
    stuck = np.zeros(n, dtype=bool)
    it = 0
    for iteration in range(1, max_iter + 1):
        it = iteration
        active = (res >= tol) & ~stuck
        if not active.any():
            break
        a = jac[:, :, u] * scale
        norm0 = np.linalg.norm(f, axis=1)
        for k in np.nonzero(active)[0]:
            if not _damped_row(fn, x, f, jac, k, a[k], u, scale, norm0[k], tol, max_step,
                               dampings, line_search):
                stuck[k] = True
        res = max_abs(f)
    return NewtonResult(x, res, res < tol, it)


def _damped_row(fn, x, f, jac, k, a, u, scale, norm0, tol, max_step, dampings,
                line_search) -> bool:
    """One damped step of row ``k`` (updates x, f, jac in place); False when no damping
    gives a decrease."""
    for damping in dampings:
        dx = step(a, f[k], damping) * scale
        big = np.max(np.abs(dx / scale)) if dx.size else 0.0
        if big > max_step:
            dx *= max_step / big
        alpha = 1.0
        for _ in range(line_search):
            xt = x[k].copy()
            xt[u] += alpha * dx
            ft, jt = fn(xt[None])
            nt = float(np.linalg.norm(ft[0]))
            if nt < (1 - 1e-4 * alpha) * norm0 or max_abs(ft)[0] < tol:
                x[k], f[k], jac[k] = xt, ft[0], jt[0]
                return True
            alpha *= 0.5
    return False


# ------------------------------------------------------------------------- continuation
def continuation(
    make_fn: Callable[[float], tuple[System, np.ndarray]],
    x0: np.ndarray,
    unknown: np.ndarray,
    *,
    tol: float = 1e-12,
    scale: np.ndarray | None = None,
    max_halvings: int = 20,
    jump: float = 0.5,
    min_step: float = 1e-7,
    max_h: float = 0.25,
    valid: Callable[[np.ndarray, float], bool] | None = None,
    keep_branch: bool = False,
) -> tuple[np.ndarray, float, float]:
    """Follow a homotopy from s = 0 to s = 1.

    ``make_fn(s)`` returns the system at s and the values of the *fixed* coordinates there
    (a full-length x whose unknown entries are ignored). ``x0`` (n,) solves the system at
    s = 0. Steps are predicted by the secant of the last two points (the tangent on the
    first step), corrected by Newton, and halved when Newton fails or the corrected point
    jumps away from the prediction (a branch change), or when ``valid(x, s)`` refuses the
    corrected point (a false root of the system). With ``keep_branch`` a corrected point
    where sign(det J_u) differs from the last point's is refused too (the step jumped to
    another assembly branch across a narrow gap, or crossed a singular point), unless it
    lies within :data:`CROSSING_TOL` of a short step's prediction (a smooth pass through a
    singular point). Returns ``(x, s_reached, residual)``: ``s_reached < 1`` means the path
    could not be continued (no closure, or a dead point).
    """
    u = np.asarray(unknown, dtype=int)
    col = np.ones(x0.shape[0]) if scale is None else scale
    x_prev = None
    x = np.array(x0, dtype=float)
    s, h, s_prev = 0.0, 1.0, 0.0
    halvings = 0
    residual = 0.0
    sign = _sign_at(make_fn(0.0)[0], x, u) if keep_branch else 0.0
    while s < 1.0:
        s_new = min(1.0, s + h)
        fn, fixed = make_fn(s_new)
        guess = np.array(fixed, dtype=float)
        guess[u] = x[u]
        if x_prev is not None:
            guess[u] += (x[u] - x_prev[u]) * ((s_new - s) / max(s - s_prev, 1e-300))
        elif halvings > 0 or s_new < 1.0:
            # a first step that does not go all the way (or was refused): predict along the
            # tangent; a single full step is left to Newton (its first iterate is the same)
            guess[u] += tangent_step(fn, x, guess, u)
        res = newton(fn, guess[None], u, tol=tol, max_iter=10, scale=scale,
                     dampings=(0.0, 1e-2), line_search=4)
        dist = np.max(np.abs((res.x[0, u] - guess[u]) / col[u])) if u.size else 0.0
        new_sign = _sign_at(fn, res.x[0], u) if keep_branch and res.converged[0] else sign
        same_branch = bool(keeps_branch(new_sign, sign, dist))
        if res.converged[0] and dist < jump and same_branch and (
                valid is None or valid(res.x[0], s_new)):
            x_prev, s_prev = x, s
            x, s, residual = res.x[0], s_new, float(res.residual[0])
            sign = new_sign if new_sign != 0.0 else sign
            h = min(h * 2.0, max_h)
            halvings = 0
            continue
        halvings += 1
        h *= 0.5
        if halvings > max_halvings or h < min_step:
            return x, s, float(res.residual[0])
    return x, 1.0, residual


def _sign_at(fn: System, x: np.ndarray, u: np.ndarray) -> float:
    """sign(det J_u) of ``fn`` at ``x`` (n,) (0 when J_u is not square or singular)."""
    _, jac = fn(x[None])
    return float(orientation(jac[:, :, u])[0])


# ------------------------------------------------------------------------- BLAS threads
_CONTROLLER: list = []


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Limit BLAS to one thread for the enclosed small dense solves: on shared cores,
    OpenBLAS's default threading makes stacked (N, k, k) solves many times slower."""
    try:
        if not _CONTROLLER:
            from threadpoolctl import ThreadpoolController

            _CONTROLLER.append(ThreadpoolController())
        limiter = _CONTROLLER[0].limit(limits=1, user_api="blas")
    except ImportError:  # threadpoolctl missing: run as is
        yield
        return
    try:
        yield
    finally:
        limiter.restore_original_limits()

"""The Newton / least-squares core shared by assembly, pose solving and motions.

A *system* is a function ``fn(x) -> (F, J)`` with ``x`` of shape (N, n), ``F`` (N, m) and
``J`` (N, m, n) (all coordinates; callers pick the unknown columns). Everything is batched
over N so whole motions can be corrected at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

System = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass
class NewtonResult:
    x: np.ndarray  # (N, n)
    residual: np.ndarray  # (N,) max abs residual
    converged: np.ndarray  # (N,) bool
    iterations: int


def _maxabs(f: np.ndarray) -> np.ndarray:
    return np.max(np.abs(f), axis=1) if f.shape[1] else np.zeros(f.shape[0])


def newton(
    fn: System,
    x0: np.ndarray,
    unknown: np.ndarray,
    *,
    tol: float = 1e-12,
    max_iter: int = 30,
    col_scale: np.ndarray | None = None,
    max_step: float = 1.0,
    dampings: tuple[float, ...] = (0.0, 1e-3, 1e-1, 1.0),
    line_search: int = 10,
) -> NewtonResult:
    """Damped Newton on a square (or overdetermined: Gauss-Newton) system in the columns
    ``unknown``; backtracking line search on ``|F|``, Levenberg-Marquardt damping when the
    Jacobian is singular. Converged when ``max|F| < tol``."""
    x = np.array(x0, dtype=float, copy=True)
    n = x.shape[0]
    u = np.asarray(unknown, dtype=int)
    scale = np.ones(u.size) if col_scale is None else col_scale[u]
    f, jac = fn(x)
    res = _maxabs(f)
    it = 0
    if u.size == 0:
        return NewtonResult(x, res, res < tol, 0)
    if n == 1 and f.shape[1] == u.size:
        fast = _newton_single(fn, x[0], f[0], jac[0], u, scale, tol, max_iter, max_step)
        if fast is not None:
            return fast
        # fall back to the damped loop below from the start
    stuck = np.zeros(n, dtype=bool)
    for iteration in range(1, max_iter + 1):
        it = iteration
        active = (res >= tol) & ~stuck
        if not active.any():
            break
        a = jac[:, :, u] * scale
        norm0 = np.linalg.norm(f, axis=1)
        for k in np.nonzero(active)[0]:
            for damping in dampings:
                step = _step(a[k], f[k], damping) * scale
                big = np.max(np.abs(step / scale)) if step.size else 0.0
                if big > max_step:
                    step *= max_step / big
                alpha, done = 1.0, False
                for _ in range(line_search):
                    xt = x[k].copy()
                    xt[u] += alpha * step
                    ft, jt = fn(xt[None])
                    nt = float(np.linalg.norm(ft[0]))
                    if nt < (1 - 1e-4 * alpha) * norm0[k] or _maxabs(ft)[0] < tol:
                        x[k], f[k], jac[k] = xt, ft[0], jt[0]
                        done = True
                        break
                    alpha *= 0.5
                if done:
                    break
            else:
                stuck[k] = True
        res = _maxabs(f)
    return NewtonResult(x, res, res < tol, it)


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
            step = np.linalg.solve(jac[:, u] * scale, -f) * scale
        except np.linalg.LinAlgError:
            return None
        big = float(np.max(np.abs(step / scale)))
        if not np.isfinite(big):
            return None
        if big > max_step:
            step *= max_step / big
        alpha = 1.0
        for _ in range(4):
            xt = x.copy()
            xt[u] += alpha * step
            ft, jt = fn(xt[None])
            nt = float(np.sqrt(ft[0] @ ft[0]))
            if nt < (1 - 1e-4 * alpha) * norm or float(np.max(np.abs(ft[0]))) < tol:
                x, f, jac, norm = xt, ft[0], jt[0], nt
                break
            alpha *= 0.5
        else:
            return None
    return None


def _step(a: np.ndarray, f: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """Newton/Gauss-Newton step ``a dx = -f`` (minimum norm for underdetermined systems);
    a truncated pseudo-inverse when ``a`` is (near) singular, Levenberg-Marquardt damping
    ``damping * s_max`` when asked."""
    m, n = a.shape
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(f))):
        return np.zeros(n)  # an overflowed system: no step; the caller reports it (issue 15)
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


def least_squares(
    fn: System,
    x0: np.ndarray,
    free: np.ndarray,
    *,
    tol: float = 1e-12,
    max_iter: int = 200,
    col_scale: np.ndarray | None = None,
) -> NewtonResult:
    """Minimum-norm Gauss-Newton for underdetermined systems (assembly: move the linkage
    from a guess into a closed placement, changing every free coordinate a little)."""
    return newton(fn, x0, free, tol=tol, max_iter=max_iter, col_scale=col_scale)


def continuation(
    make_fn: Callable[[float], tuple[System, np.ndarray]],
    x0: np.ndarray,
    unknown: np.ndarray,
    *,
    tol: float = 1e-12,
    col_scale: np.ndarray | None = None,
    max_halvings: int = 20,
    jump: float = 0.5,
    min_step: float = 1e-7,
    max_h: float = 0.25,
) -> tuple[np.ndarray, float, float]:
    """Follow a homotopy from s = 0 to s = 1.

    ``make_fn(s)`` returns the system at s and the values of the *fixed* coordinates there
    (a full-length x whose unknown entries are ignored). ``x0`` solves the system at s = 0.
    Steps are predicted by the secant of the last two points, corrected by Newton, and
    halved when Newton fails or the corrected point jumps away from the prediction (a
    branch change). Returns ``(x, s_reached, residual)``: ``s_reached < 1`` means the path
    could not be continued (no closure, or a dead point) beyond it.
    """
    u = np.asarray(unknown, dtype=int)
    scale = np.ones(x0.shape[0]) if col_scale is None else col_scale
    x_prev = None
    x = np.array(x0, dtype=float)
    s, h, s_prev = 0.0, 1.0, 0.0
    halvings = 0
    residual = 0.0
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
            guess[u] += _tangent(fn, x, guess, u)
        res = newton(fn, guess[None], u, tol=tol, max_iter=10, col_scale=col_scale,
                     dampings=(0.0, 1e-2), line_search=4)
        dist = np.max(np.abs((res.x[0, u] - guess[u]) / scale[u])) if u.size else 0.0
        if res.converged[0] and dist < jump:
            x_prev, s_prev = x, s
            x, s, residual = res.x[0], s_new, float(res.residual[0])
            h = min(h * 2.0, max_h)
            halvings = 0
            continue
        halvings += 1
        h *= 0.5
        if halvings > max_halvings or h < min_step:
            return x, s, float(res.residual[0])
    return x, 1.0, residual


def _tangent(fn: System, x: np.ndarray, guess: np.ndarray, u: np.ndarray) -> np.ndarray:
    """First-order change of the unknowns when the fixed coordinates move from ``x`` to
    ``guess``: ``dx_u = -J_u^-1 J_fixed dx_fixed`` (zero when J_u is singular)."""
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

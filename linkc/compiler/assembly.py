"""Assembly without a guess and assembly modes (ALGORITHMS.md, "Assembly, modes and
structure").

- :func:`halton`: deterministic low-discrepancy start points (no random state).
- :func:`offset_homotopy`: close ``F(x) = 0`` from any ``x0`` by following
  ``F(x) - (1 - s) F(x0) = 0`` from s = 0 (solved by ``x0``) to s = 1 with the core's
  predictor-corrector (the virtual offset that makes every loop close at the start shrinks
  to nothing).
- :func:`search_assembly`: Newton/LM from the guess, then homotopy, then seeded restarts
  (batched Newton, damped Newton, homotopy) until one closes.
- :func:`find_modes`: every distinct assembly at fixed driving values found from the seeds
  and Halton starts, false roots (flipped axes, dropped equations that do not hold) removed,
  duplicates (the same link placements) merged, numbered by sorting on the loop variables'
  values (angles in (-pi, pi]).

Systems are the core's ``fn(x (N, n)) -> (F (N, m), J (N, m, n))``; angles in radians,
lengths in model units, columns scaled by ``scale``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from linkc.errors import Diagnostic
from linkc.numeric.core import continuation, newton

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage

System = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: Halton starts of an assembly search and of a mode search
ASSEMBLY_STARTS = 256
MODE_STARTS = 128
#: restarts also tried with damped Newton and with the offset homotopy (sequential, so
#: few: they matter when the batched Newton closes nothing)
DAMPED_STARTS = 4
HOMOTOPY_STARTS = 2
MODE_DAMPED_STARTS = 8
MODE_HOMOTOPY_STARTS = 4
#: two solutions are the same assembly when every link placement agrees to this (scaled)
SAME_POSE = 1e-6
#: a solution is singular when sigma_min / sigma_max of its loop Jacobian is below this
SINGULAR = 1e-9
#: rank tolerance (relative singular value) of a closed candidate's Jacobian: closed to a
#: residual tol near a singular point, Newton stops about sqrt(tol) away from it (the residual
#: is quadratic there), where the lost singular values are of that order (1e-6 at 1e-12)
CLOSED_RANK_TOL = 1e-5
#: how far an assembled variable may be from its drive: value before check/pose warn
FAR_ANGLE = math.radians(10.0)
FAR_LENGTH = 0.1  # of the model's length scale
_PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79,
           83, 89, 97, 101, 103, 107, 109, 113, 127, 131, 137, 139, 149, 151, 157, 163, 167, 173)


# ----------------------------------------------------------------------------- starts
def _primes(d: int) -> list[int]:
    out = list(_PRIMES[:d])
    k = out[-1] + 2 if out else 2
    while len(out) < d:
        if all(k % q for q in out if q * q <= k):
            out.append(k)
        k += 2
    return out


def halton(n: int, d: int) -> np.ndarray:
    """The first ``n`` points (after the origin) of the ``d``-dimensional Halton sequence,
    digits linearly scrambled (``digit * k_b mod b``, k_b about 0.618 b) so that high
    dimensions do not start correlated: (n, d) in [0, 1)."""
    out = np.zeros((n, d))
    idx = np.arange(1, n + 1)
    for j, b in enumerate(_primes(d)):
        k = max(1, round(b * 0.6180339887)) % b or 1
        i = idx.copy()
        f = 1.0 / b
        while np.any(i > 0):
            out[:, j] += f * ((i % b) * k % b)
            i //= b
            f /= b
    return out


def start_points(base: np.ndarray, unknown: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 n: int) -> np.ndarray:
    """``n`` copies of ``base`` (n_coords,) with the ``unknown`` columns at Halton points
    of the box [lo, hi] (one bound per unknown): (n, n_coords)."""
    x = np.tile(base, (n, 1))
    if n and unknown.size:
        x[:, unknown] = lo + (hi - lo) * halton(n, unknown.size)
    return x


# ----------------------------------------------------------------------------- homotopy
def offset_homotopy(fn: System, x0: np.ndarray, unknown: np.ndarray, *, scale: np.ndarray,
                    tol: float, valid: Callable[[np.ndarray], bool] | None = None
                    ) -> tuple[np.ndarray, bool, float]:
    """Follow ``F(x) - (1 - s) F(x0) = 0`` from s = 0 to 1: ``(x, closed, residual)``."""
    offset = fn(x0[None])[0][0].copy()

    def make(s: float):
        def shifted(x: np.ndarray):
            f, jac = fn(x)
            return f - (1.0 - s) * offset, jac

        return shifted, x0

    check = None if valid is None else (lambda x, s: s < 1.0 or valid(x))
    x, reached, res = continuation(make, x0, unknown, tol=tol, scale=scale, valid=check,
                                   max_halvings=10)
    return x, reached >= 1.0 and res < tol, res


# ----------------------------------------------------------------------------- assembly
@dataclass
class AssemblySearch:
    """The result of :func:`search_assembly`: the closed ``x`` (None when nothing closed),
    the coordinates with the smallest residual seen, how many starts were tried and which
    one closed (0: the guess itself, by least squares or homotopy)."""

    x: np.ndarray | None
    best: np.ndarray
    residual: float
    starts: int
    found_by: int = 0


def jacobian_rank(fn: System, x: np.ndarray, unknown: np.ndarray, scale: np.ndarray,
                  rtol: float = 1e-8) -> np.ndarray:
    """Numerical rank of the scaled Jacobian in the ``unknown`` columns at each row of
    ``x`` (N, n): (N,) ints (singular values above ``rtol`` of the largest)."""
    _, jac = fn(x)
    a = jac[:, :, unknown] * scale[unknown]
    if a.size == 0:
        return np.zeros(x.shape[0], dtype=int)
    finite = np.all(np.isfinite(a), axis=(1, 2))  # a non-finite point has no rank (0)
    out = np.zeros(x.shape[0], dtype=int)
    if finite.any():
        sv = np.linalg.svd(a[finite], compute_uv=False)
        out[finite] = np.sum(sv > rtol * np.maximum(sv[:, :1], 1.0), axis=1)
    return out


class _Candidates:
    """Closed configurations seen so far; the first one of full (generic) rank inside the
    joint limits wins, else the first of the best (inside the limits, then rank): a start
    may close on a degenerate branch (a folded rhombus: two links on top of each other)
    where the loops lose rank, or with a joint beyond its limits."""

    def __init__(self, fn: System, unknown: np.ndarray, scale: np.ndarray, generic: int,
                 acceptable: Callable[[np.ndarray], bool] | None) -> None:
        self.fn, self.unknown, self.scale, self.generic = fn, unknown, scale, generic
        self.acceptable = acceptable or (lambda x: True)
        self.found: list[tuple[tuple[bool, int], int, np.ndarray]] = []  # (key, start, x)

    def add(self, x: np.ndarray, start: int) -> bool:
        """Remember ``x``; True when it is generic and inside the limits (stop searching)."""
        r = int(jacobian_rank(self.fn, x[None], self.unknown, self.scale, CLOSED_RANK_TOL)[0])
        key = (bool(self.acceptable(x)), r)
        self.found.append((key, start, x.copy()))
        return key[0] and r >= self.generic

    def best(self) -> tuple[np.ndarray, int] | None:
        if not self.found:
            return None
        top = max(k for k, _, _ in self.found)
        _, start, x = next(f for f in self.found if f[0] == top)
        return x, start


def search_assembly(fn: System, guess: np.ndarray, unknown: np.ndarray, *, scale: np.ndarray,
                    tol: float, sample: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    starts: int = ASSEMBLY_STARTS,
                    acceptable: Callable[[np.ndarray], bool] | None = None) -> AssemblySearch:
    """Close ``fn`` (least squares in ``unknown``): from ``guess``, by homotopy from it,
    then from ``starts`` restarts, the ``sample`` columns at Halton points of [lo, hi] and
    the others at ``guess``: batched Newton on all, damped Newton and homotopy on the
    first ones. The first closed configuration inside the limits (``acceptable``) whose
    Jacobian has the rank seen at unclosed generic points is taken (else the first of the
    best)."""
    pts = start_points(guess, sample, lo, hi, starts)
    generic = int(np.max(jacobian_rank(fn, pts[:8], unknown, scale), initial=0))
    cands = _Candidates(fn, unknown, scale, generic, acceptable)
    best = [guess.copy(), math.inf]

    def done(x: np.ndarray, res: float, ok: bool, start: int) -> AssemblySearch | None:
        if res < best[1]:
            best[0], best[1] = x.copy(), res
        if ok and cands.add(x, start):
            return AssemblySearch(x, x, res, starts + 1, start)
        return None

    res = newton(fn, guess[None], unknown, tol=tol, max_iter=200, scale=scale)
    out = done(res.x[0], float(res.residual[0]), bool(res.converged[0]), 0)
    if out is None and not res.converged[0]:
        x, ok, r = offset_homotopy(fn, guess, unknown, scale=scale, tol=tol)
        out = done(x, r, ok, 0)
    if out is not None:
        return out
    batch = newton(fn, pts, unknown, tol=tol, max_iter=60, scale=scale, max_step=0.5,
                   line_search=0)
    for k in range(starts):
        out = out or done(batch.x[k], float(batch.residual[k]), bool(batch.converged[k]), k + 1)
    if out is None and not cands.found:
        for k in range(min(DAMPED_STARTS, starts)):
            res = newton(fn, pts[k][None], unknown, tol=tol, max_iter=50, scale=scale)
            out = out or done(res.x[0], float(res.residual[0]), bool(res.converged[0]), k + 1)
        for k in range(min(HOMOTOPY_STARTS, starts)):
            if out is None and not cands.found:
                x, ok, r = offset_homotopy(fn, pts[k], unknown, scale=scale, tol=tol)
                out = done(x, r, ok, k + 1)
    if out is not None:
        return out
    chosen = cands.best()
    if chosen is None:
        return AssemblySearch(None, best[0], float(best[1]), starts + 1)
    return AssemblySearch(chosen[0], chosen[0], 0.0, starts + 1, chosen[1])


def coordinate_box(kinds: Sequence[str], limits: dict[int, tuple[float, float]],
                   base: np.ndarray, cols: np.ndarray, length: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Bounds per column of ``cols`` for start points: the joint limits where given, else
    (-pi, pi] for angles and ``base`` +- 2 length scales for lengths and implicit values."""
    lo, hi = np.empty(cols.size), np.empty(cols.size)
    for k, c in enumerate(cols):
        if int(c) in limits:
            lo[k], hi[k] = limits[int(c)]
        elif kinds[c] == "R":
            lo[k], hi[k] = -math.pi, math.pi
        else:
            span = 2.0 * (length if kinds[c] == "T" else max(1.0, abs(float(base[c]))))
            lo[k], hi[k] = base[c] - span, base[c] + span
    return lo, hi


# ----------------------------------------------------------------------------- modes
@dataclass(frozen=True)
class ModeSearch:
    """Distinct isolated assemblies ``x`` (K, n) at fixed drivers, in mode order;
    ``outside``: how many more lie outside the joint limits (left out, ``excluded``);
    ``starts``: starts tried."""

    x: np.ndarray
    outside: int
    starts: int
    excluded: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    #: distinct singular solutions found (dead points, degenerate branches), left out
    singular: int = 0


def pose_features(linkage: Linkage, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Every link placement of each row of ``x`` (N, n), positions over the length scale:
    (N, 12 L), the identity of an assembly."""
    t, _ = linkage.forward(x, p)
    t = t[:, :, :3, :].copy()
    t[:, :, :, 3] /= max(1.0, linkage.length_scale)
    return t.reshape(x.shape[0], -1)


def within_limits(linkage: Linkage, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N,) True where every joint variable (closing pairs' included) is inside its limits."""
    limits = [(n, lo, hi) for pair in linkage.pairs for n, (lo, hi) in pair.limits.items()]
    ok = np.ones(x.shape[0], dtype=bool)
    if not limits:
        return ok
    for i, values in enumerate(linkage.variable_values_batch(x, p)):
        ok[i] = all(lo - 1e-9 <= values[n] <= hi + 1e-9 for n, lo, hi in limits)
    return ok


def periodic_columns(pairs: Sequence[tuple[str, Sequence[str]]], index: dict[str, int]
                     ) -> frozenset[int]:
    """The coordinates (``index``: tree coordinate name -> column) that are angles of period
    2 pi in every tree pair they drive (``pairs``: ``(type, variables)`` of the tree pairs;
    a helical freedom is not periodic)."""
    from linkc import joint_types

    seen: dict[int, bool] = {}
    for kind, variables in pairs:
        for v, per in zip(variables, joint_types.get(kind).periodic, strict=True):
            if v in index:
                seen[index[v]] = seen.get(index[v], True) and per
    return frozenset(c for c, per in seen.items() if per)


def into_limits(x: np.ndarray, limits: dict[int, tuple[float, float]],
                periodic: frozenset[int]) -> np.ndarray:
    """``x`` (..., n) with every periodic coordinate that has limits moved by a whole
    number of turns into its interval where one fits (the same placement of every link:
    Newton lands on an angle modulo 2 pi); other values unchanged. A copy."""
    from linkc.compiler.model import turns_into_limits

    out = np.array(x, dtype=float, copy=True)
    for c, (lo, hi) in limits.items():
        if c in periodic:
            out[..., c] = turns_into_limits(out[..., c], lo, hi)
    return out


def _wrap(v: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - v, 2.0 * np.pi)


def mode_order(linkage: Linkage, x: np.ndarray) -> np.ndarray:
    """Indices sorting the assemblies ``x`` (K, n) on their loop variables' values
    (angles wrapped into (-pi, pi], rounded to 1e-9)."""
    u = np.sort(linkage.unknown_index)  # definition order, whichever loop took them
    vals = x[:, u].copy()
    for k, c in enumerate(u):
        if linkage.coordinate_kinds[c] == "R":
            vals[:, k] = _wrap(vals[:, k])
    vals = np.round(vals / linkage.col_scale[u], 9)
    return np.array(sorted(range(x.shape[0]), key=lambda i: tuple(vals[i])), dtype=int)


def _solve_starts(linkage: Linkage, fn: System, pts: np.ndarray, p: np.ndarray,
                  tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Batched Newton from every start (then damped Newton and homotopy from the first
    starts that did not close): the closed rows that are no false roots, split into
    isolated solutions and singular ones (the loop Jacobian singular: a dead point, or a
    degenerate branch where the solutions form a continuum)."""
    u, scale = linkage.unknown_index, linkage.col_scale
    res = newton(fn, pts, u, tol=tol, max_iter=60, scale=scale, max_step=0.5, line_search=0)
    found = [res.x[k] for k in range(pts.shape[0]) if res.converged[k]]
    failed = [k for k in range(pts.shape[0]) if not res.converged[k]]
    for k in failed[:MODE_DAMPED_STARTS]:
        r = newton(fn, pts[k][None], u, tol=tol, max_iter=50, scale=scale)
        if r.converged[0]:
            found.append(r.x[0])
    for k in failed[:MODE_HOMOTOPY_STARTS]:
        x, ok, _ = offset_homotopy(fn, pts[k], u, scale=scale, tol=tol)
        if ok:
            found.append(x)
    if not found:
        return np.zeros((0, pts.shape[1])), np.zeros((0, pts.shape[1]))
    x = np.array(found)
    x = x[~linkage.false_roots(x, p)]
    _, jac = fn(x)
    sv = np.linalg.svd(jac[:, :, u] * scale[u], compute_uv=False)
    isolated = sv[:, -1] > SINGULAR * np.maximum(sv[:, 0], 1e-300)
    return x[isolated], x[~isolated]


def distinct(features: np.ndarray) -> list[int]:
    """Indices of the first row of each group of rows that agree to SAME_POSE."""
    keep: list[int] = []
    for i in range(features.shape[0]):
        if all(np.max(np.abs(features[i] - features[j])) > SAME_POSE for j in keep):
            keep.append(i)
    return keep


def find_modes(linkage: Linkage, x_fixed: np.ndarray, p: np.ndarray, *,
               seeds: Sequence[np.ndarray] = (), starts: int = MODE_STARTS,
               limits: bool = True, tol: float = 1e-12) -> ModeSearch:
    """The distinct assembly modes with the driving (and frozen) coordinates of
    ``x_fixed`` (n,): from the ``seeds`` (full coordinate vectors, tried first, so that
    their representation of a mode is kept) and ``starts`` Halton points over the loop
    variables' ranges. ``limits``: leave out assemblies outside the joint limits."""
    u = linkage.unknown_index
    if u.size == 0:
        return ModeSearch(x_fixed[None].copy(), 0, 1)
    fn = linkage.system(p)
    lim = {linkage.index[n]: b for pair in linkage.pairs for n, b in pair.limits.items()
           if n in linkage.index}
    lo, hi = coordinate_box(linkage.coordinate_kinds, lim, x_fixed, u, linkage.length_scale)
    pts = start_points(x_fixed, u, lo, hi, starts)
    if seeds:
        own = np.array([np.asarray(s, dtype=float) for s in seeds])
        own[:, linkage.driving_index] = x_fixed[linkage.driving_index]
        pts = np.concatenate([own, pts])
    x, singular = _solve_starts(linkage, fn, pts, p, tol)
    if x.shape[0]:
        x = x[distinct(pose_features(linkage, x, p))]
        tree = [(pr.type, pr.variables) for pr in linkage.pairs if not pr.loop_closing]
        periodic = periodic_columns(tree, linkage.index)
        x = into_limits(x, lim, periodic)
        x = _turns_wrapped(linkage, x, p, pts[: len(seeds)], sorted(periodic - set(lim)))
    inside = within_limits(linkage, x, p) if limits else np.ones(x.shape[0], dtype=bool)
    kept, out = x[inside], x[~inside]
    kept = kept[mode_order(linkage, kept)] if kept.shape[0] else kept
    return ModeSearch(kept, int(out.shape[0]), int(pts.shape[0]), out,
                      int(len(distinct(pose_features(linkage, singular, p))))
                      if singular.shape[0] else 0)


def _turns_wrapped(linkage: Linkage, x: np.ndarray, p: np.ndarray, seeds: np.ndarray,
                   cols: list[int]) -> np.ndarray:
    """``x`` (K, n) with the periodic angles ``cols`` (no limits) wrapped into (-pi, pi]
    (Newton from a start lands on any turn of them: 387deg is 27deg), except in the
    assemblies that are a seed's (their representation is kept: motions from them go on
    from the values the seed had). The same link placements either way."""
    if not cols or x.shape[0] == 0:
        return x
    other = np.ones(x.shape[0], dtype=bool)
    if seeds.shape[0]:
        feats = pose_features(linkage, np.concatenate([seeds, x]), p)
        own, rows = feats[: seeds.shape[0]], feats[seeds.shape[0]:]
        gap = np.max(np.abs(rows[:, None, :] - own[None, :, :]), axis=2)
        other = np.min(gap, axis=1) > SAME_POSE
    out = x.copy()
    pick = np.ix_(other, cols)
    out[pick] = _wrap(out[pick])
    return out


def mode_index(linkage: Linkage, search: ModeSearch, x: np.ndarray, p: np.ndarray
               ) -> int | None:
    """The index of the mode that ``x`` (n,) is in, or None."""
    if search.x.shape[0] == 0:
        return None
    feats = pose_features(linkage, np.concatenate([x[None], search.x]), p)
    diff = np.max(np.abs(feats[1:] - feats[0]), axis=1)
    k = int(np.argmin(diff))
    return k if diff[k] <= 1e3 * SAME_POSE else None


def reference_modes(linkage: Linkage) -> ModeSearch:
    """The modes at the reference state's driver values (the reference tried first)."""
    ref = linkage.reference
    return find_modes(linkage, ref.x.copy(), ref.p, seeds=[ref.x.copy()])


# ----------------------------------------------------------------------------- warnings
def far_from_guess(linkage: Linkage) -> list[str]:
    """The model's own ``drive:`` variables (tree coordinates; attached models' guesses
    are for their own placement) whose assembled value is more than 10 deg, or 10 % of the
    model's size, away from their ``drive:`` value."""
    from linkc.expr import as_expr, symbol

    m = linkage.resolved
    psub = {symbol(k): float(v) for k, v in zip(linkage.parameter_names, linkage.reference.p,
                                                strict=True)}
    out = []
    for name, expr in m.drive.items():
        own = linkage.location_of(f"drive.{name}").file == m.path  # not an attachment's
        if name not in linkage.index or name in m.time_drive or not own:
            continue
        c = linkage.index[name]
        d = float(linkage.reference.x[c]) - float(as_expr(expr).xreplace(psub))
        if linkage.coordinate_kinds[c] == "R":
            far = abs(float(_wrap(np.array(d)))) > FAR_ANGLE
        else:
            far = abs(d) > FAR_LENGTH * linkage.length_scale
        if far:
            out.append(name)
    return out


def with_guess_warnings(linkage: Linkage) -> Linkage:
    """``linkage`` with a warning when its assembled pose is far from the ``drive:``
    guess, naming those variables and how many assembly modes exist there."""
    far = far_from_guess(linkage)
    if not far:
        return linkage
    search = reference_modes(linkage)
    k = mode_index(linkage, search, linkage.reference.x, linkage.reference.p)
    n = search.x.shape[0]
    if k is not None:
        where = "the only mode found" if n == 1 else f"mode {k} of the {n} found"
    else:
        where = f"none of the {n} mode{'' if n == 1 else 's'} found"
    text = (f"the linkage assembled far from its drive: guess ({', '.join(far)} moved more "
            f"than 10deg or 10% of the model's size); it is in {where} at these driver values "
            "(linkc modes); pin the intended one with expect: {mode: K} or a closer guess")
    warning = Diagnostic(text, linkage.location_of(f"drive.{far[0]}"), "warning")
    return replace(linkage, warnings=(*linkage.warnings, warning))

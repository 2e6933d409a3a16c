"""Pose solving: driving variables (and parameters) in, loop variables out.

The model's reference state fixes the assembly mode. Requested values are reached by
continuation from it (drivers and parameters moved together along a straight path), so the
result stays on the model's branch; ``from_guess`` solves directly from the reference
values instead (Newton may then land on any branch).
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from linkc.compiler.constraints import generated_rows, spurious
from linkc.compiler.model import DROPPED_TOL, Linkage, State
from linkc.compiler.values import linalg_boundary
from linkc.errors import ArgumentError, Diagnostic, Location, SolveError
from linkc.numeric.core import continuation, newton

TOL = 1e-12


@dataclass(frozen=True)
class Pose:
    """A solved pose: ``state``, every joint variable's value, ``T_ground_link`` per link
    (L, 4, 4) and the max abs loop-closure error (model length units / radians)."""

    state: State
    variables: dict[str, float]
    links: np.ndarray
    residual: float
    warnings: tuple[Diagnostic, ...] = field(default_factory=tuple)


def describe_values(linkage: Linkage, x: np.ndarray) -> str:
    """"theta1 = 45deg (0.785398 rad), ..." for the driving variables at ``x``."""
    parts = []
    for name in linkage.driving_variables:
        v = float(x[linkage.index[name]])
        i = linkage.index[name]
        if linkage.coordinate_kinds[i] == "R":
            parts.append(f"{name} = {np.degrees(v):.6g}deg ({v:.6g} rad)")
        else:
            parts.append(f"{name} = {v:.6g}")
    return ", ".join(parts) if parts else "(no driving variables)"


def _finite(name: str, value):
    """``value`` (a number, or an array of them for batched callers) unchanged; an
    :class:`ArgumentError` naming ``name`` when it is or holds a NaN or an infinity (no pose
    has it)."""
    values = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(values)):
        bad = values if values.ndim == 0 else values[~np.isfinite(values)][0]
        raise ArgumentError(f"{name!r} must be a finite number, got {float(bad)}")
    return value


def check_values(linkage: Linkage, values: Mapping[str, float]) -> None:
    """Reject names that are not settable driving variables, with a reason, and values
    that are not finite numbers."""
    loop_of = {v: lp.pair for lp in linkage.loops for v in lp.loop_variables}
    closing_of = {v: lp.pair for lp in linkage.loops for v in lp.closing_variables}
    for name in values:
        if name in linkage.driving_variables:
            _finite(name, values[name])
            continue
        if name in loop_of:
            why = (f"{name!r} is a loop variable, determined by the loop closed by pair "
                   f"{loop_of[name]!r}; set a driving variable instead")
        elif name in closing_of:
            why = (f"{name!r} belongs to the loop-closing pair {closing_of[name]!r} and follows "
                   "from the loop; set a driving variable instead")
        elif name in linkage.frozen:
            why = f"{name!r} is frozen (freeze:) at its drive: value"
        elif linkage.implicit is not None and name in linkage.implicit.variables:
            why = f"{name!r} is an implicit derived parameter, solved with the loops"
        elif name == "t" and getattr(linkage.resolved, "time_drive", None):
            why = ("'t' is the time of this model's drive: functions, not a joint variable: "
                   "move the model over a time range A..B (animate --time, kinematics "
                   "--time) or pose it at one time (--set t=EXPR)")
        else:
            close = difflib.get_close_matches(name, linkage.driving_variables, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            why = (f"{name!r} is not a driving variable (driving variables: "
                   f"{', '.join(linkage.driving_variables) or 'none'}){hint}")
        raise ArgumentError(why)


def parameter_vector(linkage: Linkage, parameters: Mapping[str, float]) -> np.ndarray:
    p = linkage.reference.p.copy()
    for name, value in parameters.items():
        if name not in linkage.parameter_names:
            close = difflib.get_close_matches(name, linkage.parameter_names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ArgumentError(f"{name!r} is not a simple parameter of {linkage.name}{hint}")
        p[linkage.parameter_names.index(name)] = float(_finite(name, value))
    return p


@np.errstate(all="ignore")  # NaN/inf states are detected and reported
@linalg_boundary(SolveError)
def solve_pose(
    linkage: Linkage,
    values: Mapping[str, float] | None = None,
    parameters: Mapping[str, float] | None = None,
    *,
    from_guess: bool = False,
    strict: bool = False,
    start: State | None = None,
) -> Pose:
    """Solve the loops at the given driving values and parameters.

    ``values``: driving variable -> value (radians / model lengths); others keep the
    reference values. ``start`` (default: the reference state) is the state continuation
    starts from. Raises :class:`SolveError` when the loops cannot close.
    """
    values = dict(values or {})
    check_values(linkage, values)
    p1 = parameter_vector(linkage, parameters or {})
    st0 = start or linkage.reference
    x_target = st0.x.copy()
    for name, v in values.items():
        x_target[linkage.index[name]] = float(v)
    u = linkage.unknown_index
    if from_guess:
        fn = linkage.system(p1)
        res = newton(fn, x_target[None], u, tol=TOL, max_iter=100, scale=linkage.col_scale)
        x, reached = res.x[0], 1.0 if res.converged[0] else 0.0
        last = float(res.residual[0])
    else:
        x0, p0 = st0.x, st0.p

        same_p = bool(np.all(p0 == p1))
        fixed_fn = linkage.system(p1) if same_p else None

        def make(s: float):
            fn = fixed_fn if fixed_fn is not None else linkage.system(
                p1 if s >= 1.0 else p0 + s * (p1 - p0))
            # at s = 1 the driving values are exactly the ones asked for (x0 + (x - x0)
            # rounds: 0.1 from 0.785... came out as 0.09999999999999998)
            return fn, (x0 + s * (x_target - x0)) if s < 1.0 else x_target.copy()

        def valid(x: np.ndarray, s: float) -> bool:
            return not linkage.false_roots(x[None], p0 + s * (p1 - p0))[0]

        moving = not (np.allclose(x_target, x0) and np.allclose(p1, p0))
        if moving:
            x, reached, last = continuation(make, x0, u, tol=TOL, scale=linkage.col_scale,
                                            valid=valid, keep_branch=True)
        else:
            x, reached, last = x0.copy(), 1.0, np.inf
    if reached >= 1.0 and last * max(1.0, linkage.length_scale) > 1e-13:
        x = polish(linkage, x, p1)
    state = State(x, p1)
    if reached < 1.0:
        raise _failure(linkage, State(x, st0.p + reached * (p1 - st0.p)), x_target, reached,
                       st0, values)
    return finish_pose(linkage, state, strict=strict)


def polish(linkage: Linkage, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """One or two more Newton steps on a converged pose, kept only when they lower the
    residual: the closure tolerance is relative to the model's length scale, the residual
    reported to users is absolute."""
    u = linkage.unknown_index
    if u.size == 0:
        return x
    fn = linkage.system(p)
    f0 = fn(x[None])[0]
    before = float(np.max(np.abs(f0))) if f0.size else 0.0
    if before < 1e-15:
        return x
    res = newton(fn, x[None], u, tol=1e-15, max_iter=2, scale=linkage.col_scale,
                 dampings=(0.0,), line_search=1)
    return res.x[0] if res.residual[0] <= before else x


def finish_pose(linkage: Linkage, state: State, *, strict: bool = False) -> Pose:
    """Check a solved state (spurious roots, limits) and package it as a :class:`Pose`."""
    t, es = linkage.forward(state.x[None], state.p)
    for lp, e in zip(linkage.loops, es, strict=True):
        if spurious(lp.joint_type, e)[0]:
            raise SolveError(
                f"the loop closed by pair {lp.pair!r} closed on a flipped joint axis at "
                f"{describe_values(linkage, state.x)}; this is not a valid assembly",
                lp.location)
        dropped = _dropped_residual(linkage, lp, e)
        if dropped > DROPPED_TOL * max(1.0, linkage.length_scale):
            raise SolveError(
                f"the loop closed by pair {lp.pair!r} closed where an equation dropped as "
                f"redundant does not hold (residual {dropped:.3g}) at "
                f"{describe_values(linkage, state.x)}: another root of the selected "
                "equations, not a valid assembly", lp.location)
    variables = linkage.variable_values_batch(state.x[None], state.p, es)[0]
    warnings = tuple(limit_violations(linkage, variables))
    if strict and warnings:
        raise SolveError(diagnostics=[Diagnostic(w.message, w.location) for w in warnings])
    residual = float(linkage.residual_batch(state.x[None], state.p, es)[0])
    return Pose(state, variables, t[0], residual, warnings)


def _dropped_residual(linkage: Linkage, lp, e: np.ndarray) -> float:
    """Largest |E[i, j]| of the loop's equations dropped as redundant (one pose)."""
    if not lp.dropped:
        return 0.0
    eqs = [lp.equations_generated[i] for i in lp.dropped]
    return float(max(abs(e[0, q.i, q.j]) for q in eqs))


def limit_violations(linkage: Linkage, variables: Mapping[str, float]) -> list[Diagnostic]:
    out = []
    for pair in linkage.pairs:
        for name, (lo, hi) in pair.limits.items():
            v = variables.get(name)
            if v is not None and not (lo - 1e-12 <= v <= hi + 1e-12):
                out.append(Diagnostic(
                    f"{name} = {v:.6g} is outside its limits [{lo:.6g}, {hi:.6g}] "
                    f"(pair {pair.name!r})", pair.location, "warning"))
    return out


def _failure(linkage: Linkage, state: State, x_target: np.ndarray, reached: float,
             start: State, values: Mapping[str, float]) -> SolveError:
    rows = [generated_rows(lp.joint_type, 1.0) for lp in linkage.loops]
    # try to close at the target to report the real residual there
    fn = linkage.system(state.p)
    guess = x_target.copy()
    guess[linkage.unknown_index] = state.x[linkage.unknown_index]
    res = newton(fn, guess[None], linkage.unknown_index, tol=TOL, max_iter=40,
                 scale=linkage.col_scale, dampings=(0.0, 1e-2), line_search=6)
    f, _, _ = linkage.kernel.closure(res.x[:, : linkage.n_tree], state.p, rows, jacobian=False)
    worst, which, r0 = -1.0, None, 0
    for lp, rr in zip(linkage.loops, rows, strict=True):
        v = float(np.max(np.abs(f[0, r0 : r0 + len(rr)]))) if rr else 0.0
        r0 += len(rr)
        if v > worst:
            worst, which = v, lp
    where = describe_values(linkage, x_target)
    if which is None and linkage.implicit is not None:
        return SolveError(f"the implicit equations cannot be solved at {where}",
                          Location(linkage.path))
    if which is None:  # no finite residual anywhere (an overflow on the way)
        return SolveError(f"the loops cannot close at {where}: no finite closure residual "
                          "there", Location(linkage.path))
    return SolveError(
        f"the loop closed by pair {which.pair!r} cannot close at {where}: residual "
        f"{worst:.3g} (continuation from the model's pose stopped at {reached:.0%} of the way, "
        f"at {describe_values(linkage, state.x)}: a dead point or the edge of the reachable "
        "range)", which.location)

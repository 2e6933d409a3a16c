"""Velocities, accelerations and higher time derivatives of a linkage (numeric; issue 6).

The manual's ``NToTimeDependentLinkage`` and ``GetLinkageDerivative``, exact to machine
precision. Time derivatives are computed by a *jet* (truncated Taylor series) evaluation of
the kinematic kernels: every coordinate is a series ``x(t) = sum_k c_k t^k`` (``c_k`` =
k-th derivative / k!), link transforms are products of series, and the loop-closure rows
``F(x(t)) = 0`` are solved order by order. At order k the series coefficient ``F_k`` is
linear in ``c_k``: ``J_loop c_k,loop = -(F_k with c_k,loop = 0)``, with J the pose system's
Jacobian at the pose (``J_loop q'_loop = -J_drive q'_drive`` at order 1, ``J q'' = -J' q'``
at order 2, ...). No finite differences anywhere.

Shapes: ``x`` (N, n) coordinates (``linkage.coordinates``), derivative stacks
``(order + 1, N, n)`` with index 0 the positions; link quantities are 3-vectors in the
Ground frame unless a frame link is given (then components along that link's LLRF axes).
Angles in radians, lengths in model units, time in seconds (rates per second).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from linkc import joint_types
from linkc.compiler.model import Linkage, State, turns_into_limits
from linkc.errors import ArgumentError, Location, SolveError
from linkc.joint_types import Motion

#: a closed-form derivative provider: ``provider(linkage, order)`` returns an object whose
#: ``evaluate(xd, p)`` fills in the loop variables' derivatives (for instance
#: :func:`linkc.symbolic.derivatives.closed_form_rates`); injected by the caller, so this
#: module never imports the symbolic package
DerivativeProvider = Callable[[Linkage, int], Any]

#: names of the derivative orders, as used in JSON keys (``linear_<name>``)
ORDER_NAMES = {1: "velocity", 2: "acceleration", 3: "jerk", 4: "snap"}
MAX_ORDER = 6
TOL = 1e-12


def order_name(k: int) -> str:
    """``velocity`` for 1, ``acceleration`` for 2, ..., ``derivative_7`` beyond."""
    return ORDER_NAMES.get(k, f"derivative_{k}")


# ----------------------------------------------------------------------------- jets
def jet_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of two matrix series (K+1, ..., r, s) @ (K+1, ..., s, c) (Cauchy product)."""
    k1 = a.shape[0]
    out = np.zeros((k1, *np.broadcast_shapes(a.shape[1:-2], b.shape[1:-2]),
                    a.shape[-2], b.shape[-1]))
    for k in range(k1):
        for i in range(k + 1):
            out[k] += a[i] @ b[k - i]
    return out


def jet_sincos(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Series of sin(u) and cos(u) from the series u (K+1, ...)."""
    s = np.zeros_like(u)
    c = np.zeros_like(u)
    s[0], c[0] = np.sin(u[0]), np.cos(u[0])
    for k in range(1, u.shape[0]):
        js = np.arange(1, k + 1)
        s[k] = sum(j * u[j] * c[k - j] for j in js) / k
        c[k] = -sum(j * u[j] * s[k - j] for j in js) / k
    return s, c


def motion_jet(motion: Motion, u: np.ndarray) -> np.ndarray:
    """Series of an elementary motion's 4x4 matrix by ``coefficient`` times the series
    ``u`` (K+1, N)."""
    if motion.coefficient != 1.0:
        u = motion.coefficient * u
    out = np.zeros(u.shape + (4, 4))
    out[0, :, 0, 0] = out[0, :, 1, 1] = out[0, :, 2, 2] = out[0, :, 3, 3] = 1.0
    if motion.kind == "T":
        out[:, :, motion.axis, 3] = u
        return out
    s, c = jet_sincos(u)
    i, j = [(1, 2), (2, 0), (0, 1)][motion.axis]
    out[:, :, i, i] = c
    out[:, :, j, j] = c
    out[:, :, i, j] = -s
    out[:, :, j, i] = s
    return out


def rigid_inverse_jet(a: np.ndarray) -> np.ndarray:
    """Series of the inverse of a rigid-transform series (K+1, ..., 4, 4)."""
    out = np.zeros_like(a)
    rt = np.swapaxes(a[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    p = a[..., :3, 3:]
    for k in range(a.shape[0]):
        for i in range(k + 1):
            out[k, ..., :3, 3:] -= rt[i] @ p[k - i]
    out[0, ..., 3, 3] = 1.0
    return out


def forward_jet(linkage: Linkage, c: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Series of ``T_ground_link`` (K+1, N, L, 4, 4) from coordinate series c (K+1, N, n)."""
    kernel = linkage.kernel
    mats, scalars = kernel.constants(p)
    k1, n = c.shape[:2]
    t = np.zeros((k1, n, kernel.n_links, 4, 4))
    t[0, :, 0] = np.eye(4)
    for s in kernel.steps:
        cur = t[:, :, s.parent]
        for f in s.factors:
            if f.motion is None:
                cur = cur @ mats[f.const]
                continue
            u = c[:, :, f.coord] * f.sign
            if f.offset >= 0:
                u = u.copy()
                u[0] = u[0] + f.sign * scalars[f.offset]
            cur = jet_matmul(cur, motion_jet(f.motion, u))
        t[:, :, s.child] = cur
    return t


def relative_pose_jets(linkage: Linkage, t: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
    """Per loop: the series of its relative marker pose E = inv(A) · B (K+1, N, 4, 4)."""
    mats, _ = linkage.kernel.constants(p)
    out = []
    for lp in linkage.kernel.loops:
        a = t[:, :, lp.lower] @ mats[lp.lower_marker]
        b = t[:, :, lp.upper] @ mats[lp.upper_marker]
        out.append(jet_matmul(rigid_inverse_jet(a), b))
    return out


# ----------------------------------------------------------------------------- implicit rows
def _implicit_coefficient(linkage: Linkage, order: int, c: np.ndarray, p: np.ndarray
                          ) -> np.ndarray:
    """Series coefficient ``order`` of the implicit equations (N, m_implicit), from the
    symbolic total time derivative of the equations (built once, lambdified)."""
    assert linkage.implicit is not None
    fn = linkage.implicit.derivative_function(order)
    n_x = c.shape[2]
    cols = []
    for k in range(order + 1):
        cols += [c[k, :, i] * math.factorial(k) for i in range(n_x)]
    vals = fn(*cols, *p)
    shape = c.shape[1:2]
    return np.stack([np.broadcast_to(np.asarray(v, float), shape) for v in vals], axis=1) / \
        math.factorial(order)


# ----------------------------------------------------------------------------- coordinates
def _closure_coefficient(linkage: Linkage, c: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Highest series coefficient of the pose system's rows (N, m) (targets drop out)."""
    k = c.shape[0] - 1
    t = forward_jet(linkage, c[:, :, : linkage.n_tree], p)
    parts = []
    for e, rows in zip(relative_pose_jets(linkage, t, p), linkage.rows, strict=True):
        for r in rows:
            parts.append(e[k, :, r.i, r.j] * r.scale)
    f = np.stack(parts, axis=1) if parts else np.zeros((c.shape[1], 0))
    if linkage.implicit is not None:
        f = np.concatenate([f, _implicit_coefficient(linkage, k, c, p)], axis=1)
    return f


def coordinate_derivatives(linkage: Linkage, xd: np.ndarray, p: np.ndarray, *,
                           method: DerivativeProvider | None = None) -> np.ndarray:
    """Fill in the loop (and implicit) variables' time derivatives.

    ``xd`` (order+1, N, n): ``xd[0]`` solved poses, ``xd[k]`` the k-th time derivatives of
    the driving (and frozen: 0) coordinates; the unknown columns are ignored. Returns a new
    array with every column filled. ``method``: ``None`` for the numeric jets (the
    default), or a closed-form provider such as
    :func:`linkc.symbolic.derivatives.closed_form_rates`.
    """
    xd = np.array(xd, dtype=float)
    order = xd.shape[0] - 1
    if order < 1:
        return xd
    if method is not None:
        return method(linkage, order).evaluate(xd, p)
    u = linkage.unknown_index
    c = np.empty_like(xd)
    for k in range(order + 1):
        c[k] = xd[k] / math.factorial(k)
    if u.size == 0:
        return xd
    _, jac = linkage.system(p)(xd[0])
    ju = jac[:, :, u]
    _check_regular(linkage, ju, xd[0])
    for k in range(1, order + 1):
        c[k][:, u] = 0.0
        fk = _closure_coefficient(linkage, c[: k + 1], p)
        c[k][:, u] = -np.linalg.solve(ju, fk[:, :, None])[:, :, 0]
    out = np.empty_like(c)
    for k in range(order + 1):
        out[k] = c[k] * math.factorial(k)
    return out


def _check_regular(linkage: Linkage, ju: np.ndarray, x: np.ndarray) -> None:
    """A singular loop Jacobian means a dead point: the rates are not determined."""
    from linkc.numeric.pose import describe_values

    sv = np.linalg.svd(ju, compute_uv=False)
    bad = sv[:, -1] <= 1e-10 * np.maximum(sv[:, 0], 1e-300)
    if np.any(bad):
        i = int(np.nonzero(bad)[0][0])
        lp = linkage.loops[0] if linkage.loops else None
        raise SolveError(
            f"the loop Jacobian is singular at {describe_values(linkage, x[i])} (a dead point "
            "or a change of branch): the loop variables' rates are not determined there",
            lp.location if lp is not None else Location(linkage.path))


def closing_derivatives(linkage: Linkage, xd: np.ndarray, p: np.ndarray
                        ) -> dict[str, np.ndarray]:
    """Time derivatives of the loop-closing pairs' own joint variables: name ->
    (order+1, N), from the series of each loop's relative marker pose ``E = J(q_closing)``
    solved order by order (least squares on the 12 entries, exact on a closed loop)."""
    order = xd.shape[0] - 1
    c = np.stack([xd[k] / math.factorial(k) for k in range(order + 1)])
    t = forward_jet(linkage, c[:, :, : linkage.n_tree], p)
    out: dict[str, np.ndarray] = {}
    for lp, e in zip(linkage.loops, relative_pose_jets(linkage, t, p), strict=True):
        joint = joint_types.get(lp.joint_type, lp.location)
        motions = joint.motions
        q0 = joint.values_from_transform(e[0])  # (N, m)
        m = q0.shape[1]
        qc = np.zeros((order + 1, q0.shape[0], m))
        qc[0] = q0
        # dJ/dq_j at the pose, from first-order series with unit rates
        basis = []
        for j in range(m):
            s = np.zeros((2, q0.shape[0], m))
            s[0], s[1, :, j] = q0, 1.0
            basis.append(_joint_jet(motions, s)[1, :, :3, :].reshape(q0.shape[0], 12))
        a = np.stack(basis, axis=2)  # (N, 12, m)
        ata = np.einsum("nij,nik->njk", a, a)  # normal equations: J(q) has full rank m
        for k in range(1, order + 1):
            qc[k] = 0.0
            jk = _joint_jet(motions, qc[: k + 1])[k, :, :3, :].reshape(q0.shape[0], 12)
            r = e[k, :, :3, :].reshape(q0.shape[0], 12) - jk
            qc[k] = np.linalg.solve(ata, np.einsum("nij,ni->nj", a, r)[:, :, None])[:, :, 0]
        pair = linkage.pairs[lp.pair_index]
        for j, name in enumerate(lp.closing_variables):
            vals = np.stack([qc[k, :, j] * math.factorial(k) for k in range(order + 1)])
            vals[0] = vals[0] - pair.pose.get(name, 0.0)
            out[name] = vals
    return out


def _joint_jet(motions: Sequence[tuple[int, Motion]], q: np.ndarray) -> np.ndarray:
    """Series of the joint transform J(q) (K+1, N, 4, 4) from joint-value series (K+1, N, m);
    ``motions`` are the joint type's ``(freedom, Motion)``."""
    k1, n = q.shape[:2]
    out = np.zeros((k1, n, 4, 4))
    out[0] = np.eye(4)
    for j, mo in motions:
        out = jet_matmul(out, motion_jet(mo, q[:, :, j]))
    return out


# ----------------------------------------------------------------------------- links
@dataclass(frozen=True)
class LinkDerivatives:
    """Derivatives of a link's motion: ``linear[k-1]`` the k-th derivative of the point's
    position (N, 3), ``angular[k-1]`` the (k-1)-th derivative of the link's angular
    velocity (k = 1: angular velocity, 2: angular acceleration), for k = 1..order.
    Components in the Ground frame, or along the axes of ``frame``'s LLRF."""

    link: str
    point: np.ndarray  # (3,) in the link's LLRF
    frame: str
    linear: np.ndarray  # (order, N, 3)
    angular: np.ndarray  # (order, N, 3)


def link_derivatives(linkage: Linkage, xd: np.ndarray, p: np.ndarray, link: str,
                     point: Sequence[float] = (0.0, 0.0, 0.0), frame: str | None = None
                     ) -> LinkDerivatives:
    """Linear derivatives of ``point`` (in ``link``'s LLRF) and angular velocity and its
    derivatives of ``link``, from the coordinates' derivative stack ``xd`` (order+1, N, n)
    (see :func:`coordinate_derivatives`)."""
    li = link_number(linkage, link)
    order = xd.shape[0] - 1
    c = np.stack([xd[k] / math.factorial(k) for k in range(order + 1)])
    t = forward_jet(linkage, c[:, :, : linkage.n_tree], p)
    tl = t[:, :, li]  # (K+1, N, 4, 4)
    pt = np.asarray(point, dtype=float)
    pos = tl[..., :3, :3] @ pt + tl[..., :3, 3]  # (K+1, N, 3)
    linear = np.stack([pos[k] * math.factorial(k) for k in range(1, order + 1)])
    r = tl[..., :3, :3]
    rdot = np.stack([r[k + 1] * (k + 1) for k in range(order)])  # series of dR/dt
    omega_hat = jet_matmul(rdot, np.swapaxes(r[:order], -1, -2))  # series of w^
    w = np.stack([omega_hat[..., 2, 1], omega_hat[..., 0, 2], omega_hat[..., 1, 0]], axis=-1)
    angular = np.stack([w[k] * math.factorial(k) for k in range(order)])
    name = linkage.ground
    if frame is not None and frame != linkage.ground:
        rf = t[0, :, link_number(linkage, frame), :3, :3]  # (N, 3, 3)
        linear = np.einsum("nji,knj->kni", rf, linear)
        angular = np.einsum("nji,knj->kni", rf, angular)
        name = frame
    return LinkDerivatives(link, pt, name, linear, angular)


def link_number(linkage: Linkage, name: str) -> int:
    """Index of link ``name`` in ``linkage.links`` (an unknown name is an ArgumentError)."""
    import difflib

    if name not in linkage.link_index:
        close = difflib.get_close_matches(name, linkage.links, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ArgumentError(f"{name!r} is not a link of {linkage.name} (links: "
                            f"{', '.join(linkage.links)}){hint}")
    return linkage.link_index[name]


def pairs_of_link(linkage: Linkage, link: str) -> list[str]:
    """Names of the pairs that join ``link`` to another link, in definition order."""
    return [p.name for p in linkage.resolved.pairs if link in (p.lower, p.upper)]


def marker_point(linkage: Linkage, link: str, pair_name: str, state: State | None = None
                 ) -> np.ndarray:
    """Origin of ``pair_name``'s joint marker on ``link``, in the link's LLRF (3,)."""
    from linkc.expr import evaluate

    pairs = {p.name: p for p in linkage.resolved.pairs}
    pr = pairs.get(pair_name)
    if pr is None or link not in (pr.lower, pr.upper):
        raise ArgumentError(f"`pair_name` {pair_name!r} is not a pair of link {link!r} "
                            f"(its pairs: {', '.join(pairs_of_link(linkage, link)) or 'none'})")
    marker = pr.lower_marker if pr.lower == link else pr.upper_marker
    values = linkage.expression_values(state)
    return np.array([evaluate(marker[i, 3], values) for i in range(3)])


# ----------------------------------------------------------------------------- drivers
@dataclass(frozen=True)
class DriverLaw:
    """How the driving variables move: constant ``rates`` (driving velocities, per second),
    or functions of the time ``t`` (``time_functions``, sympy expressions of t with the
    parameters substituted). Frozen and held variables have rate 0."""

    rates: dict[str, float]
    time_functions: dict[str, Any]

    @property
    def timed(self) -> bool:
        return bool(self.time_functions)


def driver_law(linkage: Linkage, overrides: Mapping[str, float] | None = None,
               state: State | None = None) -> DriverLaw:
    """The driving velocities of ``linkage`` (``rates:`` of the model, default 1, then
    ``overrides``), or its time functions when ``drive:`` uses ``t``."""
    import sympy

    from linkc.expr import evaluate, symbol

    model = linkage.resolved
    values = linkage.expression_values(state)
    timed = {v: e for v, e in getattr(model, "time_drive", {}).items()}
    for name in timed:
        if name not in linkage.driving_variables:
            raise SolveError(
                f"{name!r} is given as a function of the time t in drive:, but it is not a "
                f"driving variable (driving variables: {', '.join(linkage.driving_variables)})",
                model.location_of(f"drive.{name}"))
    overrides = dict(overrides or {})
    for name in overrides:
        if name in timed:
            raise ArgumentError(f"`overrides` {name}: {name!r} is driven by a function of t; "
                                "its rate is that function's derivative")
        if name not in linkage.driving_variables:
            raise ArgumentError(f"`overrides` {name}: {name!r} is not a driving variable "
                                "(driving variables: "
                                f"{', '.join(linkage.driving_variables) or 'none'})")
    rates: dict[str, float] = {}
    for name in linkage.driving_variables:
        if name in timed:
            continue
        if name in overrides:
            rates[name] = float(overrides[name])
        elif name in getattr(model, "rates", {}):
            rates[name] = evaluate(model.rates[name], values, model.location_of(f"rates.{name}"))
        else:
            rates[name] = 0.0 if timed else 1.0
    from linkc.expr import as_expr

    subs = {symbol(k): sympy.Float(v) for k, v in linkage.parameter_values(state).items()}
    functions = {v: as_expr(e).xreplace(subs) for v, e in timed.items()}
    return DriverLaw(rates, functions)


def driver_derivatives(linkage: Linkage, law: DriverLaw, x: np.ndarray, order: int,
                       time: np.ndarray | None = None) -> np.ndarray:
    """The derivative stack (order+1, N, n) with positions ``x`` (N, n) and the driving
    coordinates' derivatives (constant rates, or the time functions' derivatives at
    ``time`` (N,)); loop columns are zero (to be filled by :func:`coordinate_derivatives`)."""
    import sympy

    from linkc.expr import symbol

    n_frames = x.shape[0]
    xd = np.zeros((order + 1, n_frames, x.shape[1]))
    xd[0] = x
    if order >= 1:
        for name, rate in law.rates.items():
            xd[1, :, linkage.index[name]] = rate
    if law.time_functions:
        if time is None:
            raise ArgumentError("`time` is needed: this model is driven by the time t")
        ts = symbol("t")
        for name, f in law.time_functions.items():
            expr = f
            for k in range(1, order + 1):
                expr = sympy.diff(expr, ts)
                fn = sympy.lambdify([ts], expr, modules="numpy")
                xd[k, :, linkage.index[name]] = np.broadcast_to(
                    np.asarray(fn(time), dtype=float), (n_frames,))
    return xd


def time_values(law: DriverLaw, time: np.ndarray) -> list[dict[str, float]]:
    """Driving values of the time functions at each time (N dicts)."""
    import sympy

    from linkc.expr import symbol

    ts = symbol("t")
    cols = {}
    for name, f in law.time_functions.items():
        fn = sympy.lambdify([ts], f, modules="numpy")
        cols[name] = np.broadcast_to(np.asarray(fn(time), dtype=float), time.shape)
    return [{k: float(v[i]) for k, v in cols.items()} for i in range(time.shape[0])]


# ----------------------------------------------------------------------------- frames
def solve_frames(linkage: Linkage, values: Sequence[Mapping[str, float]]) -> list[State]:
    """Poses at a sequence of driving values (a path: each frame continues from the one
    before, on the model's assembly branch), solved by :mod:`linkc.numeric.motion` with one
    keyframe per frame. Raises :class:`SolveError` at a frame that cannot close."""
    from linkc.numeric.motion import motion_from_keyframes, solve_motion
    from linkc.numeric.pose import solve_pose

    if not values:
        return []
    if len(values) == 1:
        return [solve_pose(linkage, values[0]).state]
    spec = motion_from_keyframes(linkage, list(values), resolution=1, name="frames")
    return solve_motion(linkage, spec).frames


def solve_time_frames(linkage: Linkage, law: DriverLaw, time: np.ndarray) -> list[State]:
    """Poses of a time-driven linkage at the times ``time`` (N,), in order (see
    :func:`time_motion`)."""
    if time.size < 2:
        return solve_frames(linkage, time_values(law, time))
    from linkc.numeric.motion import solve_motion

    return solve_motion(linkage, time_motion(linkage, law, time)).frames


def time_motion(linkage: Linkage, law: DriverLaw, time: np.ndarray,
                cycle_time: float | None = None):
    """The motion (a ``MotionSpec``) through the driving values of the time functions at
    the times ``time`` (N >= 2, increasing): drivers linear in t on an even time grid are
    one straight motion of N frames, otherwise one keyframe per time. ``cycle_time``:
    the animation length (default: the time span, seconds)."""
    import sympy

    from linkc.expr import symbol
    from linkc.numeric.motion import motion_from_keyframes

    values = time_values(law, time)
    ts = symbol("t")
    linear = all(sympy.Poly(f, ts).degree() <= 1 if f.is_polynomial(ts) else False
                 for f in law.time_functions.values())
    even = time.size > 2 and np.allclose(np.diff(time), time[1] - time[0], rtol=1e-12, atol=0)
    span = float(time[-1] - time[0])
    ct = cycle_time if cycle_time is not None else (span if span > 0 else None)
    if linear and even:
        return motion_from_keyframes(linkage, [values[0], values[-1]], frames=time.size,
                                     name="time", cycle_time=ct)
    return motion_from_keyframes(linkage, list(values), resolution=1, name="time",
                                 cycle_time=ct)


# ----------------------------------------------------------------------------- analysis
@dataclass(frozen=True)
class Kinematics:
    """A kinematic analysis along frames: ``states``, the driver ``time`` (N,) or None,
    the coordinates' derivative stack ``xd`` (order+1, N, n), every joint variable's
    derivatives ``variables`` (name -> (order+1, N); closing pairs' variables included)."""

    linkage: Linkage
    states: tuple[State, ...]
    time: np.ndarray | None
    xd: np.ndarray
    variables: dict[str, np.ndarray]
    law: DriverLaw

    @property
    def order(self) -> int:
        return self.xd.shape[0] - 1

    def link(self, link: str, point: Sequence[float] = (0.0, 0.0, 0.0),
             frame: str | None = None) -> LinkDerivatives:
        return link_derivatives(self.linkage, self.xd, self.states[0].p, link, point, frame)


def analyse(linkage: Linkage, states: Sequence[State], order: int, *,
            law: DriverLaw | None = None, time: np.ndarray | None = None,
            method: DerivativeProvider | None = None) -> Kinematics:
    """Derivatives up to ``order`` at solved ``states`` (one parameter vector)."""
    if not 1 <= order <= MAX_ORDER:
        raise ArgumentError(f"`order` must be between 1 and {MAX_ORDER}, got {order}")
    if not states:
        raise ArgumentError("no frames to analyse")
    law = law or driver_law(linkage, state=states[0])
    x = np.stack([s.x for s in states])
    p = states[0].p
    xd = driver_derivatives(linkage, law, x, order, time)
    xd = coordinate_derivatives(linkage, xd, p, method=method)
    variables: dict[str, np.ndarray] = {}
    closing = closing_derivatives(linkage, xd, p) if linkage.loops else {}
    for pair in linkage.pairs:  # closing angles as in poses and motions: limits, unwrapped
        for name in set(pair.variables) & set(linkage.closing_angles) & set(closing):
            if name in pair.limits:
                closing[name][0] = turns_into_limits(closing[name][0], *pair.limits[name])
            closing[name][0] = np.unwrap(closing[name][0])
    for pair in linkage.pairs:
        for v in pair.variables:
            variables[v] = closing[v] if v in closing else xd[:, :, linkage.index[v]]
    if linkage.implicit is not None:
        for v in linkage.implicit.variables:
            variables[v] = xd[:, :, linkage.index[v]]
    return Kinematics(linkage, tuple(states), time, xd, variables, law)


# ----------------------------------------------------------------------------- records
def _clean(v: float) -> float:
    v = float(v)
    return 0.0 if v == 0.0 else v


def vector_quantities(order: int) -> list[str]:
    """Names of the link quantities up to ``order``: ``linear_velocity``,
    ``angular_velocity``, ``linear_acceleration``, ..."""
    return [f"{kind}_{order_name(k)}" for k in range(1, order + 1)
            for kind in ("linear", "angular")]


def frame_records(kin: Kinematics, motion: LinkDerivatives) -> list[dict[str, Any]]:
    """One JSON-ready record per frame (the ``kinematics --json`` contract): ``variables``
    (every joint variable), ``rates`` (their first derivatives), ``time`` (or None),
    ``linear_<order>`` / ``angular_<order>`` 3-vectors and their ``_magnitude``; from order
    2 on also ``variable_derivatives`` (``"2"`` -> name -> second derivative, ...)."""
    out = []
    names = list(kin.variables)
    for i in range(len(kin.states)):
        rec: dict[str, Any] = {
            "variables": {n: _clean(kin.variables[n][0, i]) for n in names},
            "rates": {n: _clean(kin.variables[n][1, i]) for n in names},
            "time": None if kin.time is None else _clean(kin.time[i]),
        }
        if kin.order >= 2:
            rec["variable_derivatives"] = {
                str(k): {n: _clean(kin.variables[n][k, i]) for n in names}
                for k in range(2, kin.order + 1)}
        for k in range(1, kin.order + 1):
            for kind, arr in (("linear", motion.linear), ("angular", motion.angular)):
                vec = arr[k - 1, i]
                key = f"{kind}_{order_name(k)}"
                rec[key] = [_clean(v) for v in vec]
                rec[f"{key}_magnitude"] = _clean(np.linalg.norm(vec))
        out.append(rec)
    return out


def quantity_unit(name: str, length_unit: str) -> str:
    """Unit of a link quantity: ``mm/s``, ``rad/s^2``, ..."""
    kind, _, rest = name.partition("_")
    k = next((o for o, n in ORDER_NAMES.items() if n == rest), None)
    if k is None:
        k = int(rest.rsplit("_", 1)[-1])
    base = length_unit if kind == "linear" else "rad"
    return f"{base}/s" if k == 1 else f"{base}/s^{k}"

"""Serial arms as joint screws (product of exponentials) and their structure, for the
subproblem solver (:mod:`linkc.symbolic.arm_ik`).

A chain ``A1(q) .. An(q) = T_base_end`` whose joint variables enter as rotations about, or
translations along, fixed axes is written ``T = exp(S1 q1) .. exp(Sn qn) M``: each unknown
joint has a unit axis ``h`` and (revolute) a point ``r`` on it, both in the base frame with
every unknown at zero, and ``M`` is ``T_base_end`` there. Entries stay symbolic in the
model's parameters and in known joint variables (free joints). Structure (parallel axes,
intersecting axes, axes through one point) is then recognised *numerically* at the model's
values, with a tolerance relative to the arm's size, so names and the order pairs are written
in do not matter; the solver checks afterwards that each fact it relies on holds
symbolically.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from .subproblems import Vec, cross, dot, matvec, scale, sub, tidy, tidy_vec, tmatvec

#: deterministic sample values (radians / lengths) for known joint variables (free joints)
_VARYING_SAMPLES = (0.5377, -1.3077, 2.2194)
#: unknown values at which each joint's screw is checked against its transform
_CHECK_VALUES = (0.7231, -1.9113)
RELATIVE_TOLERANCE = 1e-9


class NotAnArm(ValueError):
    """The chain is not a serial arm of unit screw joints (the reason says why)."""


@dataclass(frozen=True)
class ArmJoint:
    """One unknown joint: ``kind`` "R" (revolute) or "P" (prismatic), unit ``axis`` and, for
    a revolute, a ``point`` on the axis (base frame, unknowns at zero)."""

    unknown: sp.Symbol
    kind: str
    axis: Vec
    point: Vec


@dataclass(frozen=True)
class Arm:
    """``T = exp(S1 q1) .. exp(Sn qn) tool``; ``reversed``: described from the end link
    (then the target is ``inv(T)``)."""

    joints: tuple[ArmJoint, ...]
    tool: sp.Matrix
    reversed: bool = False

    def reverse(self) -> Arm:
        """The same arm seen from its end: ``inv(T) = exp(S'n qn) .. exp(S'1 q1) inv(M)``."""
        m = self.tool
        p_m = (m[0, 3], m[1, 3], m[2, 3])
        joints = []
        for j in reversed(self.joints):
            axis = tidy_vec(scale(-1, tmatvec(m, j.axis)))
            point = tidy_vec(tmatvec(m, sub(j.point, p_m)))
            joints.append(ArmJoint(j.unknown, j.kind, axis, point))
        return Arm(tuple(joints), rigid_inverse(m), not self.reversed)

    def with_points(self, points: Mapping[int, Vec]) -> Arm:
        """The arm with other points on some revolute axes (joint index -> point)."""
        joints = list(self.joints)
        for i, p in points.items():
            joints[i] = replace(joints[i], point=tidy_vec(p))
        return Arm(tuple(joints), self.tool, self.reversed)


def rigid_inverse(m: sp.MatrixBase) -> sp.Matrix:
    """``[R^T, -R^T p]`` of a homogeneous rigid transform (entries expanded)."""
    out = sp.eye(4)
    for i in range(3):
        for j in range(3):
            out[i, j] = m[j, i]
    p = tmatvec(m, (m[0, 3], m[1, 3], m[2, 3]))
    for i in range(3):
        out[i, 3] = tidy(-p[i])
    return out


# --- numeric evaluation -------------------------------------------------------------------


def _number(expr: sp.Expr, env: Mapping[sp.Symbol, float]) -> float:
    from .program import evaluate_expression

    return float(evaluate_expression(expr, env)) if not expr.is_Number else float(expr)


def _numbers(m: sp.MatrixBase, env: Mapping[sp.Symbol, float]) -> np.ndarray:
    return np.array([[_number(m[i, j], env) for j in range(m.cols)] for i in range(m.rows)])


def sample_environments(values: Mapping[str, float], varying: Sequence[str] = ()
                        ) -> list[dict[sp.Symbol, float]]:
    """Numeric environments: the model's values, and for each name in ``varying`` (free
    joints) a few fixed sample values (structure must hold at all of them)."""
    base = {sp.Symbol(k, real=True): float(v) for k, v in values.items()}
    if not varying:
        return [base]
    envs = []
    for k in range(len(_VARYING_SAMPLES)):
        env = dict(base)
        for n, name in enumerate(sorted(varying)):
            env[sp.Symbol(name, real=True)] = _VARYING_SAMPLES[(k + n) % len(_VARYING_SAMPLES)]
        envs.append(env)
    return envs


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _screw_motion(kind: str, axis: np.ndarray, point: np.ndarray, value: float) -> np.ndarray:
    """4x4 of ``exp(S q)`` for a unit revolute (axis through point) or prismatic screw."""
    out = np.eye(4)
    if kind == "P":
        out[:3, 3] = axis * value
        return out
    r = _rotation(axis, value)
    out[:3, :3] = r
    out[:3, 3] = point - r @ point
    return out


# --- describing the chain ----------------------------------------------------------------


def _body_screw(t0: sp.Matrix, t: sp.Matrix, u: sp.Symbol, zeros: dict) -> tuple[str, Vec, Vec]:
    """(kind, axis, point) of unknown ``u`` in the frame of ``t0 = t(0)`` (body screw)."""
    d = t.diff(u).xreplace(zeros)
    b = rigid_inverse(t0) * d
    omega = tidy_vec((b[2, 1], b[0, 2], b[1, 0]))
    v = tidy_vec((b[0, 3], b[1, 3], b[2, 3]))
    if all(w == 0 for w in omega):
        return "P", v, (sp.Integer(0),) * 3
    return "R", omega, tidy_vec(cross(omega, v))


def _check_step(t: sp.Matrix, t0: sp.Matrix, screws, order, envs, size: float) -> bool:
    """Whether ``t0 . exp(B1 u1) . exp(B2 u2) ..`` (in ``order``) reproduces ``t``."""
    for env in envs[:1]:
        base = _numbers(t0, env)
        for values in itertools.product(_CHECK_VALUES, repeat=len(order)):
            want_env = dict(env)
            got = base.copy()
            for u, value in zip(order, values, strict=True):
                kind, axis, point = screws[u]
                a = np.array([_number(x, env) for x in axis])
                p = np.array([_number(x, env) for x in point])
                got = got @ _screw_motion(kind, a, p, value)
                want_env[u] = value
            want = _numbers(t, want_env)
            if np.abs(got - want).max() > 1e-9 * (1.0 + size):
                return False
    return True


def _unit_screws(screws: Mapping, envs, size: float) -> str | None:
    """Why a screw is not a unit rotation or translation (None when all are)."""
    for u, (_, axis, _) in screws.items():
        for env in envs:
            a = np.array([_number(x, env) for x in axis])
            if abs(np.linalg.norm(a) - 1.0) > 1e-9:
                return f"joint variable {u.name} is not a unit rotation or translation"
    return None


def describe_arm(
    chain: Sequence[sp.Matrix],
    unknowns: Sequence[sp.Symbol],
    values: Mapping[str, float],
    varying: Sequence[str] = (),
) -> Arm:
    """The unknown joints of ``chain`` as unit screws in the base frame (chain order).

    ``values``: numbers for every other symbol (parameters, known joint variables);
    ``varying``: known joint variables whose value is an input (free joints). Raises
    :class:`NotAnArm` when a joint variable does not enter as a unit screw.
    """
    unknown_set = set(unknowns)
    zeros = {u: sp.Integer(0) for u in unknowns}
    envs = sample_environments(values, varying)
    frame = sp.eye(4)
    size = 1.0
    joints: list[ArmJoint] = []
    seen: set[sp.Symbol] = set()
    for t in chain:
        t = sp.Matrix(t)
        here = sorted(t.free_symbols & unknown_set, key=lambda s: s.name)
        t0 = t.xreplace(zeros)
        size = max(size, float(np.abs(_numbers(t0, envs[0])[:3, 3]).sum()))
        if not here:
            frame = (frame * t0).applyfunc(tidy)
            continue
        if seen & set(here):
            raise NotAnArm(f"joint variable {here[0].name} occurs in two steps of the chain")
        seen |= set(here)
        screws = {u: _body_screw(t0, t, u, zeros) for u in here}
        why = _unit_screws(screws, envs, size)
        if why:
            raise NotAnArm(why)
        order = next((o for o in itertools.permutations(here)
                      if _check_step(t, t0, screws, o, envs, size)), None)
        if order is None:
            raise NotAnArm(f"joint variable(s) {', '.join(u.name for u in here)} do not enter "
                           "as rotations about or translations along fixed axes")
        frame = (frame * t0).applyfunc(tidy)
        for u in order:
            kind, axis, point = screws[u]
            h = tidy_vec(matvec(frame, axis))
            r = tidy_vec(tuple(x + frame[i, 3] for i, x in enumerate(matvec(frame, point))))
            joints.append(ArmJoint(u, kind, h, r))
    missing = [u.name for u in unknowns if u not in seen]
    if missing:
        raise NotAnArm(f"{', '.join(missing)} do not occur in the chain")
    return Arm(tuple(joints), frame)


# --- numeric structure ---------------------------------------------------------------------


@dataclass(frozen=True)
class Geometry:
    """The arm's axes and points at one set of numeric values."""

    kinds: tuple[str, ...]
    axes: np.ndarray  # (n, 3) unit directions
    points: np.ndarray  # (n, 3)
    size: float  # characteristic length (tolerances are relative to it)

    @property
    def tol(self) -> float:
        return RELATIVE_TOLERANCE * self.size

    def parallel(self, i: int, j: int) -> bool:
        return float(np.linalg.norm(np.cross(self.axes[i], self.axes[j]))) < RELATIVE_TOLERANCE

    def intersect(self, i: int, j: int) -> bool:
        """Two revolute axes meet in one point (not parallel)."""
        if "P" in (self.kinds[i], self.kinds[j]) or self.parallel(i, j):
            return False
        n = np.cross(self.axes[i], self.axes[j])
        distance = abs(float(np.dot(self.points[j] - self.points[i], n))) / np.linalg.norm(n)
        return distance < self.tol

    def meeting_point(self, i: int, j: int) -> np.ndarray:
        a, b = self.axes[i], self.axes[j]
        n = np.cross(a, b)
        s = float(np.dot(np.cross(self.points[j] - self.points[i], b), n) / np.dot(n, n))
        return self.points[i] + s * a

    def concurrent(self, i: int, j: int, k: int) -> bool:
        """Three revolute axes through one point."""
        if not (self.intersect(i, j) and self.intersect(j, k)):
            return False
        return float(np.linalg.norm(self.meeting_point(i, j) - self.meeting_point(j, k))) \
            < self.tol


def geometries(arm: Arm, envs: Sequence[Mapping[sp.Symbol, float]]) -> list[Geometry]:
    """:class:`Geometry` of ``arm`` at each environment."""
    out = []
    for env in envs:
        axes = np.array([[_number(x, env) for x in j.axis] for j in arm.joints])
        points = np.array([[_number(x, env) for x in j.point] for j in arm.joints])
        tool = _numbers(arm.tool, env)
        size = max([1e-300, float(np.linalg.norm(tool[:3, 3])),
                    *(float(np.linalg.norm(p)) for p in points)])
        out.append(Geometry(tuple(j.kind for j in arm.joints), axes, points, size))
    return out


def holds(geoms: Sequence[Geometry], test: str, *indices: int) -> bool:
    """``test`` ("parallel", "intersect", "concurrent") at every sample geometry."""
    return all(getattr(g, test)(*indices) for g in geoms)


# --- symbolic facts --------------------------------------------------------------------------


def meeting_point(arm: Arm, i: int, j: int) -> tuple[Vec, list[sp.Expr]]:
    """The point where axes ``i`` and ``j`` meet and the expressions that must vanish for
    them to meet (the distance between the lines times ``|h_i x h_j|``)."""
    a, b = arm.joints[i], arm.joints[j]
    n = tidy_vec(cross(a.axis, b.axis))
    nn = tidy(dot(n, n))
    s = tidy(dot(cross(sub(b.point, a.point), b.axis), n) / nn)
    point = tidy_vec(tuple(a.point[k] + s * a.axis[k] for k in range(3)))
    return point, [tidy(dot(sub(b.point, a.point), n))]


def on_axis(arm: Arm, i: int, point: Vec) -> list[sp.Expr]:
    """Expressions that vanish when ``point`` lies on axis ``i``."""
    j = arm.joints[i]
    return list(tidy_vec(cross(sub(point, j.point), j.axis)))


def parallel_facts(arm: Arm, i: int, j: int) -> list[sp.Expr]:
    """Expressions that vanish when axes ``i`` and ``j`` are parallel."""
    return list(tidy_vec(cross(arm.joints[i].axis, arm.joints[j].axis)))


def vanishes(expr: sp.Expr, scale_: float = 1.0) -> bool:
    """Whether ``expr`` is identically zero (floats: to a relative tolerance)."""
    e = tidy(expr)
    if e == 0:
        return True
    if not e.free_symbols:
        return abs(complex(e)) <= RELATIVE_TOLERANCE * max(1.0, scale_)
    floats = {f: sp.Integer(0) for f in e.atoms(sp.Float)
              if abs(float(f)) <= 1e-14 * max(1.0, scale_)}
    if floats and tidy(e.xreplace(floats)) == 0:
        return True
    if e.has(sp.sin, sp.cos) and sp.count_ops(e) < 400:
        return sp.trigsimp(e) == 0
    return False


def zero_parameters(facts: Sequence[sp.Expr], values: Mapping[str, float],
                    protected: set[str]) -> list[str]:
    """Names of parameters with the value zero occurring in the facts that do not vanish
    symbolically (setting them to 0 may make the facts hold)."""
    names: set[str] = set()
    for f in facts:
        if vanishes(f):
            continue
        for s in f.free_symbols:
            if s.name not in protected and abs(float(values.get(s.name, math.nan))) == 0.0:
                names.add(s.name)
    return sorted(names)

"""Closed-form inverse kinematics of serial arms by subproblem decomposition.

The arm (:mod:`linkc.symbolic.arm_structure`) is matched against a catalog of structures,
first as written and then seen from its end link (``inv(T)``), each recognised numerically at
the model's values and then checked symbolically (ALGORITHMS.md "Closed forms by
structure"):

- ``spherical_wrist_2_parallel``: axes 4-6 meet in the wrist centre, axes 2 and 3 parallel
  (PUMA 560 with its offsets, KUKA- and ABB-like arms): q1 SP4, q3 SP3, q2 SP1, then the
  wrist q5 SP4, q4 SP1, q6 SP1 (8 branches);
- ``spherical_wrist_2_intersecting``: axes 4-6 meet, axes 1 and 2 meet (q3 SP3, q1 SP4,
  q2 SP1, wrist; 8 branches; the Panda with a free q7, an iiwa with a free q3);
- ``spherical_wrist_1_parallel``: axes 4-6 meet, axes 1 and 2 parallel (q3 SP4, q2 SP3,
  q1 SP1, wrist);
- ``spherical_wrist_rrp``: axes 1 and 2 meet, joint 3 prismatic, spherical wrist (the
  Stanford arm: d3 from the distance to the wrist centre, q1 SP4, q2 SP1, wrist);
- ``three_parallel_2_intersecting``: axes 2-4 parallel, axes 5 and 6 meet (UR5/UR10: q1 SP4,
  q5 SP4, q2+q3+q4 SP1, q6 SP1, q3 SP3, q2 SP1, q4 by subtraction; 8 branches);
- ``three_parallel_5``: five joints, axes 2-4 parallel, axis 5 not (5-axis arms, a UR5 with
  a free q6): q1 SP4, q2+q3+q4 SP1, q5 SP1, q3 SP3, q2 SP1, q4 by subtraction;
- ``three_parallel_4``: four joints, axes 2-4 parallel, axis 1 not (4-axis pitch arms):
  q1 SP4, q2+q3+q4 SP1, then as above;
- ``planar_parallel``: three revolute axes parallel and at most one prismatic joint along them
  (SCARA, planar 3R arms: rotation angle SP1, the prismatic joint linearly, elbow SP3, q1 SP1,
  the last angle by subtraction).

Everything is symbolic in the target entries, the model's parameters and known joint
variables; a parameter is replaced by 0 only when its zero value is what makes a needed fact
hold (reported in :class:`ArmStructure`). The derivation is a fixed sequence of small
symbolic operations: deterministic, no time budget.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import sympy as sp

from .arm_structure import (
    Arm,
    Geometry,
    NotAnArm,
    describe_arm,
    geometries,
    holds,
    meeting_point,
    on_axis,
    parallel_facts,
    rigid_inverse,
    sample_environments,
    vanishes,
    zero_parameters,
)
from .pattern_solve import Step
from .subproblems import (
    DegenerateStep,
    Derivation,
    Vec,
    add,
    cross,
    dot,
    matvec,
    rotate,
    scale,
    sub,
    tidy,
    tidy_vec,
    tmatvec,
)


@dataclass(frozen=True)
class Target:
    """The target rotation (3x3 expressions) and position the arm view must reach."""

    rotation: sp.Matrix
    position: Vec


@dataclass
class ArmStructure:
    """The structure a solution used: catalog ``name``, a sentence ``title``, the ``facts``
    relied on (in the model's joint names), whether the arm was solved from its end link,
    parameters taken as zero, free joints, the joints by position (``t1`` -> name, in the
    order the catalog equations number them) and the subproblem sequence."""

    name: str
    title: str
    facts: list[str]
    reversed: bool
    zero_parameters: list[str]
    free: list[str]
    joints: dict[str, str] = field(default_factory=dict)
    subproblems: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"method": "subproblems", "name": self.name, "title": self.title,
                "facts": list(self.facts), "reversed": self.reversed,
                "zero_parameters": list(self.zero_parameters), "free": list(self.free),
                "joints": dict(self.joints), "subproblems": list(self.subproblems)}


@dataclass
class ArmSolution:
    """Steps of the closed form (intermediates and one step per unknown) and its structure."""

    steps: list[Step]
    structure: ArmStructure


@dataclass(frozen=True)
class Plan:
    """A matched structure: the arm with the points the derivation uses, the symbolic facts
    that must vanish, the facts in words and the derivation itself."""

    name: str
    title: str
    arm: Arm
    facts: list[sp.Expr]
    words: list[str]
    derive: Callable[[Derivation, Arm, Target], None]


# --- shared pieces ---------------------------------------------------------------------------


def _names(arm: Arm, *idx: int) -> str:
    return ", ".join(arm.joints[i].unknown.name for i in idx)


def _rot_apply(der: Derivation, arm: Arm, idx: Sequence[int], v: Vec, transpose: bool,
               note: str) -> Vec:
    """``R_i R_j .. v`` (or its transpose ``.. R_j^T R_i^T v``) over revolute joints ``idx``
    (in chain order), each partial product an intermediate vector."""
    order = list(idx) if transpose else list(reversed(idx))
    for i in order:
        j = arm.joints[i]
        if j.kind != "R":
            continue
        c, s = der.trig(j.unknown, -1 if transpose else 1)
        v = der.let_vec(rotate(j.axis, c, s, v), note)
    return v


def _end_rotation(der: Derivation, arm: Arm, target: Target) -> sp.Matrix:
    """``R_0n = R_target R_tool^T`` (the product of the joint rotations), as intermediates."""
    m = target.rotation * arm.tool[:3, :3].T
    return sp.Matrix(3, 3, lambda i, j: der.let(m[i, j], "R_0n = R_target R_tool^T"))


def _point_target(der: Derivation, arm: Arm, target: Target, r0n: sp.Matrix, point: Vec
                  ) -> Vec:
    """Where ``point`` (on the last axes, zero configuration) goes: ``p - R_0n (p_tool -
    point)``."""
    p_tool = (arm.tool[0, 3], arm.tool[1, 3], arm.tool[2, 3])
    offset = tidy_vec(sub(p_tool, point))
    return der.let_vec(sub(target.position, matvec(r0n, offset)), "wrist centre target")


def _wrist(der: Derivation, arm: Arm, r0n: sp.Matrix, first: Sequence[int]) -> None:
    """Spherical wrist (joints 3, 4, 5 of the view, after the ``first`` joints):
    ``R_36 = R_03^T R_0n``; q5 SP4, q4 SP1, q6 SP1."""
    j4, j5, j6 = arm.joints[3], arm.joints[4], arm.joints[5]
    h4, h5, h6 = j4.axis, j5.axis, j6.axis
    v4 = _rot_apply(der, arm, first, h4, False, "R_03 h4")
    w6 = der.let_vec(matvec(r0n, h6), "R_06 h6")
    der.sp4(j5.unknown, h4, h6, h5, dot(v4, w6),
            f"{j5.unknown.name}: h4 . R(h5, q5) h6 = (R_03 h4) . (R_06 h6)")
    c5, s5 = der.trig(j5.unknown)
    u6 = _rot_apply(der, arm, first, w6, True, "R_03^T R_06 h6")
    der.sp1(j4.unknown, h4, rotate(h5, c5, s5, h6), u6,
            f"{j4.unknown.name}: R(h4, q4) R(h5, q5) h6 = R_36 h6")
    u4 = der.let_vec(tmatvec(r0n, v4), "R_06^T R_03 h4")
    der.sp1(j6.unknown, tidy_vec(scale(-1, h6)), rotate(h5, c5, -s5, h4), u4,
            f"{j6.unknown.name}: R(h6, -q6) R(h5, -q5) h4 = R_36^T h4")


def _wrist_centre(arm: Arm) -> tuple[Arm, Vec, list[sp.Expr]]:
    """The point where axes 4, 5, 6 of the view meet, the arm with it as their point and the
    facts (lines 4 and 5 meet, the point is on axis 6)."""
    w, facts = meeting_point(arm, 3, 4)
    facts += on_axis(arm, 5, w)
    return arm.with_points({3: w, 4: w, 5: w}), w, facts


def _is_spherical_wrist(arm: Arm, geoms: Sequence[Geometry]) -> bool:
    return (len(arm.joints) == 6 and all(j.kind == "R" for j in arm.joints[3:])
            and holds(geoms, "concurrent", 3, 4, 5))


def _revolute(arm: Arm, *idx: int) -> bool:
    return all(arm.joints[i].kind == "R" for i in idx)


# --- spherical wrist: position solvers --------------------------------------------------------


def _place_2_parallel(der: Derivation, arm: Arm, e: Vec, w: Vec) -> None:
    """Axes 2 and 3 parallel: the point ``w`` (zero configuration) to ``e``: q1 SP4, q3 SP3,
    q2 SP1."""
    j1, j2, j3 = arm.joints[:3]
    p1 = der.let_vec(sub(e, j1.point), "wrist centre from axis 1")
    p12, p23, p34 = sub(j2.point, j1.point), sub(j3.point, j2.point), sub(w, j3.point)
    der.sp4(j1.unknown, j2.axis, p1, tidy_vec(scale(-1, j1.axis)), dot(j2.axis, sub(w, j1.point)),
            f"{j1.unknown.name}: h2 . R(h1, -q1) p = h2 . (p12 + p23 + p34)")
    c1, s1 = der.trig(j1.unknown, -1)
    u = der.let_vec(sub(rotate(j1.axis, c1, s1, p1), p12), "R_01^T p - p12")
    der.sp3(j3.unknown, p34, p23, j3.axis, dot(u, u),
            f"{j3.unknown.name}: |R(h3, q3) p34 + p23| = |R_01^T p - p12|")
    c3, s3 = der.trig(j3.unknown)
    der.sp1(j2.unknown, j2.axis, add(p23, rotate(j3.axis, c3, s3, p34)), u,
            f"{j2.unknown.name}: R(h2, q2) (p23 + R(h3, q3) p34) = R_01^T p - p12")


def _place_2_intersecting(der: Derivation, arm: Arm, e: Vec, w: Vec) -> None:
    """Axes 1 and 2 meet (at their points): q3 SP3, then q1 SP4 and q2 SP1."""
    j3 = arm.joints[2]
    s = arm.joints[0].point
    d = der.let_vec(sub(e, s), "wrist centre from the shoulder")
    p23, p34 = sub(j3.point, s), sub(w, j3.point)
    der.sp3(j3.unknown, p34, p23, j3.axis, dot(d, d),
            f"{j3.unknown.name}: |R(h3, q3) p34 + p23| = |wrist centre - shoulder|")
    c3, s3 = der.trig(j3.unknown)
    x = der.let_vec(add(p23, rotate(j3.axis, c3, s3, p34)), "p23 + R(h3, q3) p34")
    _shoulder_sp2(der, arm, d, x)


def _shoulder_sp2(der: Derivation, arm: Arm, d: Vec, x: Vec) -> None:
    """SP2 ``R(h1, q1) R(h2, q2) x = d``: q1 by SP4, q2 by SP1."""
    j1, j2 = arm.joints[:2]
    der.sp4(j1.unknown, j2.axis, d, tidy_vec(scale(-1, j1.axis)), dot(j2.axis, x),
            f"{j1.unknown.name}: h2 . R(h1, -q1) d = h2 . x")
    c1, s1 = der.trig(j1.unknown, -1)
    y = der.let_vec(rotate(j1.axis, c1, s1, d), "R(h1, -q1) d")
    der.sp1(j2.unknown, j2.axis, x, y, f"{j2.unknown.name}: R(h2, q2) x = R(h1, -q1) d")


def _place_1_parallel(der: Derivation, arm: Arm, e: Vec, w: Vec) -> None:
    """Axes 1 and 2 parallel: q3 SP4, q2 SP3, q1 SP1."""
    j1, j2, j3 = arm.joints[:3]
    p1 = der.let_vec(sub(e, j1.point), "wrist centre from axis 1")
    p12, p23, p34 = sub(j2.point, j1.point), sub(j3.point, j2.point), sub(w, j3.point)
    der.sp4(j3.unknown, j1.axis, p34, j3.axis, dot(j1.axis, p1) - dot(j1.axis, add(p12, p23)),
            f"{j3.unknown.name}: h1 . R(h3, q3) p34 = h1 . (p - p12 - p23)")
    c3, s3 = der.trig(j3.unknown)
    x = der.let_vec(add(p23, rotate(j3.axis, c3, s3, p34)), "p23 + R(h3, q3) p34")
    der.sp3(j2.unknown, x, p12, j2.axis, dot(p1, p1),
            f"{j2.unknown.name}: |R(h2, q2) x + p12| = |p|")
    c2, s2 = der.trig(j2.unknown)
    y = der.let_vec(add(p12, rotate(j2.axis, c2, s2, x)), "p12 + R(h2, q2) x")
    der.sp1(j1.unknown, j1.axis, y, p1, f"{j1.unknown.name}: R(h1, q1) y = p")


def _place_rrp(der: Derivation, arm: Arm, e: Vec, w: Vec) -> None:
    """Axes 1 and 2 meet, joint 3 prismatic: d3 from the distance, then SP2."""
    j3 = arm.joints[2]
    s = arm.joints[0].point
    d = der.let_vec(sub(e, s), "wrist centre from the shoulder")
    v = tidy_vec(sub(w, s))
    der.line_distance(j3.unknown, v, j3.axis, dot(d, d),
                      f"{j3.unknown.name}: |p_sw + d3 h3| = |wrist centre - shoulder|")
    x = der.let_vec(add(v, scale(j3.unknown, j3.axis)), "p_sw + d3 h3")
    _shoulder_sp2(der, arm, d, x)


Placer = Callable[[Derivation, Arm, Vec, Vec], None]


def _with_wrist(place: Placer, first: Sequence[int]) -> Callable[[Derivation, Arm, Target], None]:
    """A spherical-wrist derivation: the wrist centre placed by ``place``, then the wrist."""
    def derive(der: Derivation, arm: Arm, target: Target) -> None:
        w = arm.joints[3].point
        r0n = _end_rotation(der, arm, target)
        place(der, arm, _point_target(der, arm, target, r0n, w), w)
        _wrist(der, arm, r0n, first)
    return derive


def _point_only(place: Placer) -> Callable[[Derivation, Arm, Target], None]:
    """A position-only derivation: the end point (the tool origin) placed by ``place``."""
    def derive(der: Derivation, arm: Arm, target: Target) -> None:
        w = (arm.tool[0, 3], arm.tool[1, 3], arm.tool[2, 3])
        place(der, arm, der.let_vec(target.position, "target point"), w)
    return derive


_position_2_parallel = _with_wrist(_place_2_parallel, (0, 1, 2))
_position_2_intersecting = _with_wrist(_place_2_intersecting, (0, 1, 2))
_position_1_parallel = _with_wrist(_place_1_parallel, (0, 1, 2))
_position_rrp = _with_wrist(_place_rrp, (0, 1))


def _match_point(arm: Arm, geoms: Sequence[Geometry]) -> list[Plan]:
    """Position-only plans of a three-joint arm (the end point, IKFast's Translation3D)."""
    if len(arm.joints) != 3:
        return []
    plans = []
    if _revolute(arm, 0, 1, 2) and holds(geoms, "parallel", 1, 2):
        plans.append(Plan("point_2_parallel", "end point, axes 2 and 3 parallel", arm,
                          parallel_facts(arm, 1, 2), [f"axes {_names(arm, 1, 2)} parallel"],
                          _point_only(_place_2_parallel)))
    if holds(geoms, "intersect", 0, 1):
        s, facts = meeting_point(arm, 0, 1)
        view = arm.with_points({0: s, 1: s})
        words = [f"axes {_names(arm, 0, 1)} meet"]
        if _revolute(arm, 2):
            plans.append(Plan("point_2_intersecting", "end point, axes 1 and 2 meet", view,
                              facts, words, _point_only(_place_2_intersecting)))
        else:
            plans.append(Plan("point_rrp", "end point, axes 1 and 2 meet, joint 3 prismatic",
                              view, facts, words, _point_only(_place_rrp)))
    if _revolute(arm, 0, 1, 2) and holds(geoms, "parallel", 0, 1):
        plans.append(Plan("point_1_parallel", "end point, axes 1 and 2 parallel", arm,
                          parallel_facts(arm, 0, 1), [f"axes {_names(arm, 0, 1)} parallel"],
                          _point_only(_place_1_parallel)))
    return plans


# --- matchers ---------------------------------------------------------------------------------


def _match_spherical(arm: Arm, geoms: Sequence[Geometry]) -> list[Plan]:
    """The spherical-wrist plans whose position structure holds."""
    if not _is_spherical_wrist(arm, geoms):
        return []
    base, w, wrist_facts = _wrist_centre(arm)
    wrist_words = [f"axes {_names(arm, 3, 4, 5)} meet at one point (spherical wrist)"]
    plans = []
    if _revolute(arm, 0, 1, 2) and holds(geoms, "parallel", 1, 2):
        plans.append(Plan("spherical_wrist_2_parallel",
                          "spherical wrist, axes 2 and 3 parallel", base,
                          wrist_facts + parallel_facts(arm, 1, 2),
                          [*wrist_words, f"axes {_names(arm, 1, 2)} parallel"],
                          _position_2_parallel))
    if holds(geoms, "intersect", 0, 1):
        s, facts = meeting_point(base, 0, 1)
        view = base.with_points({0: s, 1: s})
        words = [*wrist_words, f"axes {_names(arm, 0, 1)} meet"]
        if _revolute(arm, 2):
            plans.append(Plan("spherical_wrist_2_intersecting",
                              "spherical wrist, axes 1 and 2 meet", view,
                              wrist_facts + facts, words, _position_2_intersecting))
        else:
            plans.append(Plan("spherical_wrist_rrp",
                              "spherical wrist, axes 1 and 2 meet, joint 3 prismatic", view,
                              wrist_facts + facts, words, _position_rrp))
    if _revolute(arm, 0, 1, 2) and holds(geoms, "parallel", 0, 1):
        plans.append(Plan("spherical_wrist_1_parallel",
                          "spherical wrist, axes 1 and 2 parallel", base,
                          wrist_facts + parallel_facts(arm, 0, 1),
                          [*wrist_words, f"axes {_names(arm, 0, 1)} parallel"],
                          _position_1_parallel))
    return plans


def _tool_origin(arm: Arm) -> Vec:
    return (arm.tool[0, 3], arm.tool[1, 3], arm.tool[2, 3])


def _plane_point(arm: Arm) -> Vec:
    """The point the joints after the parallel axes 2-4 leave fixed: on axis 5, or the end
    point of a four-joint arm."""
    return arm.joints[4].point if len(arm.joints) > 4 else _tool_origin(arm)


def _three_parallel_waist(der: Derivation, arm: Arm, target: Target
                          ) -> tuple[sp.Matrix, Vec, tuple[sp.Expr, sp.Expr]]:
    """Axes 2-4 parallel, ``w`` a point of axis 5 (which joints 5 and 6 leave fixed) or the
    end point: q1 by SP4 from ``h2 . R(h1, -q1) (p_w - p1) = h2 . (w - p1)``. Returns
    ``R_0n``, ``p_w - p1`` and ``(cos, sin)`` of ``-q1``."""
    j = arm.joints
    h2, w = j[1].axis, _plane_point(arm)
    r0n = _end_rotation(der, arm, target)
    e = _point_target(der, arm, target, r0n, w)
    p1 = der.let_vec(sub(e, j[0].point), "p_05 - p_01")
    minus_h1 = tidy_vec(scale(-1, j[0].axis))
    tail = " + p45" if len(j) > 4 else ""
    der.sp4(j[0].unknown, h2, p1, minus_h1, dot(h2, sub(w, j[0].point)),
            f"{j[0].unknown.name}: h2 . R(h1, -q1) p = h2 . (p12 + p23 + p34{tail})")
    return r0n, p1, der.trig(j[0].unknown, -1)


def _three_parallel_plane(der: Derivation, arm: Arm, p1: Vec, c1s1: tuple, theta: sp.Symbol
                          ) -> None:
    """Joints 2-4 (parallel axes) once ``theta = q2 + q3 + q4`` (signed along h2) is known:
    q3 SP3, q2 SP1, q4 by subtraction."""
    j = arm.joints
    h2, w = j[1].axis, _plane_point(arm)
    c1, s1 = c1s1
    s3, s4 = tidy(dot(j[2].axis, h2)), tidy(dot(j[3].axis, h2))
    ct, st = der.trig(theta)
    p12, p23 = sub(j[1].point, j[0].point), sub(j[2].point, j[1].point)
    p34, p45 = sub(j[3].point, j[2].point), sub(w, j[3].point)
    dvec = der.let_vec(sub(sub(rotate(j[0].axis, c1, s1, p1), p12), rotate(h2, ct, st, p45)),
                       "R_01^T p - p12 - R(h2, theta) p45")
    der.sp3(j[2].unknown, p34, p23, j[2].axis, dot(dvec, dvec),
            f"{j[2].unknown.name}: |R(h3, q3) p34 + p23| = |d|")
    c3, s3_ = der.trig(j[2].unknown)
    der.sp1(j[1].unknown, h2, add(p23, rotate(j[2].axis, c3, s3_, p34)), dvec,
            f"{j[1].unknown.name}: R(h2, q2) (p23 + R(h3, q3) p34) = d")
    der.assign(j[3].unknown, s4 * (theta - j[1].unknown - s3 * j[2].unknown),
               f"{j[3].unknown.name} = {theta.name} - q2 - q3")


def _three_parallel(der: Derivation, arm: Arm, target: Target) -> None:
    j = arm.joints
    h2 = j[1].axis
    r0n, p1, (c1, s1) = _three_parallel_waist(der, arm, target)
    w6 = der.let_vec(matvec(r0n, j[5].axis), "R_06 h6")
    g = der.let_vec(rotate(j[0].axis, c1, s1, w6), "R_01^T R_06 h6")
    der.sp4(j[4].unknown, h2, j[5].axis, j[4].axis, dot(h2, g),
            f"{j[4].unknown.name}: h2 . R(h5, q5) h6 = h2 . R_01^T R_06 h6")
    c5, s5 = der.trig(j[4].unknown)
    theta = der.fresh()
    der.sp1(theta, h2, rotate(j[4].axis, c5, s5, j[5].axis), g,
            f"{theta.name} = q2 + q3 + q4: R(h2, {theta.name}) R(h5, q5) h6 = R_01^T R_06 h6")
    r1h2 = rotate(j[0].axis, c1, -s1, h2)
    u = der.let_vec(tmatvec(r0n, r1h2), "R_06^T R_01 h2")
    der.sp1(j[5].unknown, tidy_vec(scale(-1, j[5].axis)), rotate(j[4].axis, c5, -s5, h2), u,
            f"{j[5].unknown.name}: R(h6, -q6) R(h5, -q5) h2 = R_06^T R_01 h2")
    _three_parallel_plane(der, arm, p1, (c1, s1), theta)


def _three_parallel_five(der: Derivation, arm: Arm, target: Target) -> None:
    """Five joints, axes 2-4 parallel, axis 5 not: ``R_01^T R_05 = R(h2, theta) R(h5, q5)``
    gives theta by SP1 on h5 and q5 by SP1 on h2 (a five-joint arm reaches a five-dimensional
    set of targets: the other q1 root fits other targets, the verification says so)."""
    j = arm.joints
    h2, h5 = j[1].axis, j[4].axis
    r0n, p1, (c1, s1) = _three_parallel_waist(der, arm, target)
    w5 = der.let_vec(matvec(r0n, h5), "R_05 h5")
    g = der.let_vec(rotate(j[0].axis, c1, s1, w5), "R_01^T R_05 h5")
    theta = der.fresh()
    der.sp1(theta, h2, h5, g,
            f"{theta.name} = q2 + q3 + q4: R(h2, {theta.name}) h5 = R_01^T R_05 h5")
    u = der.let_vec(tmatvec(r0n, rotate(j[0].axis, c1, -s1, h2)), "R_05^T R_01 h2")
    der.sp1(j[4].unknown, tidy_vec(scale(-1, h5)), h2, u,
            f"{j[4].unknown.name}: R(h5, -q5) h2 = R_05^T R_01 h2")
    _three_parallel_plane(der, arm, p1, (c1, s1), theta)


def _three_parallel_four(der: Derivation, arm: Arm, target: Target) -> None:
    """Four joints, axes 2-4 parallel, axis 1 not: ``R_01^T R_04 = R(h2, theta)`` gives
    theta by SP1 on a vector perpendicular to h2 (the other q1 root fits other targets)."""
    j = arm.joints
    h2 = j[1].axis
    r0n, p1, (c1, s1) = _three_parallel_waist(der, arm, target)
    x = _perpendicular(h2)
    g = der.let_vec(rotate(j[0].axis, c1, s1, matvec(r0n, x)), "R_01^T R_04 x")
    theta = der.fresh()
    der.sp1(theta, h2, x, g, f"{theta.name} = q2 + q3 + q4: R(h2, {theta.name}) x = R_01^T R_04 x")
    _three_parallel_plane(der, arm, p1, (c1, s1), theta)


def _match_three_parallel(arm: Arm, geoms: Sequence[Geometry]) -> list[Plan]:
    n = len(arm.joints)
    if n not in (4, 5, 6) or not _revolute(arm, *range(n)):
        return []
    if not (holds(geoms, "parallel", 1, 2) and holds(geoms, "parallel", 2, 3)):
        return []
    facts = parallel_facts(arm, 1, 2) + parallel_facts(arm, 2, 3)
    words = [f"axes {_names(arm, 1, 2, 3)} parallel"]
    if n == 4:
        if holds(geoms, "parallel", 0, 1):
            return []
        return [Plan("three_parallel_4", "four joints, three parallel axes (2, 3, 4)", arm,
                     facts, [*words, f"axis {_names(arm, 0)} not parallel to them"],
                     _three_parallel_four)]
    if n == 5:
        if holds(geoms, "parallel", 1, 4) or holds(geoms, "parallel", 0, 1):
            return []
        return [Plan("three_parallel_5", "five joints, three parallel axes (2, 3, 4)", arm,
                     facts, [*words, f"axis {_names(arm, 4)} not parallel to them"],
                     _three_parallel_five)]
    if not holds(geoms, "intersect", 4, 5):
        return []
    w, meet = meeting_point(arm, 4, 5)
    view = arm.with_points({4: w, 5: w})
    return [Plan("three_parallel_2_intersecting", "three parallel axes (2, 3, 4), axes 5 and 6 "
                 "meet", view, meet + facts, [*words, f"axes {_names(arm, 4, 5)} meet"],
                 _three_parallel)]


def _planar(der: Derivation, arm: Arm, target: Target) -> None:
    revolute = [i for i, j in enumerate(arm.joints) if j.kind == "R"]
    prismatic = [i for i, j in enumerate(arm.joints) if j.kind == "P"]
    a, b, c = (arm.joints[i] for i in revolute)
    h = a.axis
    signs = [tidy(dot(arm.joints[i].axis, h)) for i in revolute]
    r0n = _end_rotation(der, arm, target)
    x = _perpendicular(h)
    theta = der.fresh()
    der.sp1(theta, h, x, der.let_vec(matvec(r0n, x), "R_0n x"),
            f"{theta.name} = sum of the angles: R(h, {theta.name}) x = R_0n x")
    p_tool = (arm.tool[0, 3], arm.tool[1, 3], arm.tool[2, 3])
    position = target.position
    if prismatic:
        jp = arm.joints[prismatic[0]]
        der.linear(jp.unknown, dot(h, jp.axis), dot(h, sub(target.position, p_tool)),
                   f"{jp.unknown.name}: h . p = h . p_tool + (h . hp) {jp.unknown.name}")
        position = sub(position, scale(jp.unknown, jp.axis))
    e = der.let_vec(sub(sub(position, matvec(r0n, sub(p_tool, c.point))), a.point),
                    "axis 3 point from axis 1")
    p12, p23 = sub(b.point, a.point), sub(c.point, b.point)
    der.sp3(b.unknown, p23, p12, b.axis, dot(e, e),
            f"{b.unknown.name}: |R(h2, q2) p23 + p12| = |e|")
    cb, sb = der.trig(b.unknown)
    y = der.let_vec(add(p12, rotate(b.axis, cb, sb, p23)), "p12 + R(h2, q2) p23")
    der.sp1(a.unknown, a.axis, y, e, f"{a.unknown.name}: R(h1, q1) y = e")
    der.assign(c.unknown, signs[2] * (theta - signs[0] * a.unknown - signs[1] * b.unknown),
               f"{c.unknown.name} = {theta.name} - q1 - q2")


def _perpendicular(h: Vec) -> Vec:
    """A vector perpendicular to ``h``: ``h x e`` for the coordinate axis ``e`` least along
    ``h`` (ties: the first)."""
    import numpy as np

    values = [abs(complex(x).real) if not x.free_symbols else 1.0 for x in h]
    k = int(np.argmin(values))
    e = tuple(sp.Integer(1 if i == k else 0) for i in range(3))
    return tidy_vec(cross(h, e))


def _match_planar(arm: Arm, geoms: Sequence[Geometry]) -> list[Plan]:
    revolute = [i for i, j in enumerate(arm.joints) if j.kind == "R"]
    prismatic = [i for i, j in enumerate(arm.joints) if j.kind == "P"]
    if len(revolute) != 3 or len(prismatic) > 1:
        return []
    first = revolute[0]
    if not all(holds(geoms, "parallel", first, i) for i in revolute[1:] + prismatic):
        return []
    facts = [f for i in revolute[1:] + prismatic for f in parallel_facts(arm, first, i)]
    words = [f"axes {_names(arm, *revolute)} parallel"]
    if prismatic:
        words.append(f"joint {_names(arm, *prismatic)} slides along them")
    return [Plan("planar_parallel", "parallel revolute axes" + (
        " and a prismatic joint along them (SCARA)" if prismatic else " (planar arm)"),
        arm, facts, words, _planar)]


CATALOG: tuple[Callable[[Arm, Sequence[Geometry]], list[Plan]], ...] = (
    _match_spherical, _match_three_parallel, _match_planar)


# --- driver -----------------------------------------------------------------------------------


def _positional(note: str) -> str:
    """A step's note with the joints named by position (``t1 .. tn``, axes ``h1 .. hn``) after
    its leading name: the equations are those of the catalog entry, whatever the model calls
    its joints (``ArmStructure.joints`` maps the positions to names)."""
    head, sep, tail = note.partition(" ")
    return head + sep + re.sub(r"\bq(\d)\b", r"t\1", tail)


def _target_view(target: sp.Matrix, reversed_: bool, der: Derivation) -> Target:
    rot = sp.Matrix(target[:3, :3])
    pos = (target[0, 3], target[1, 3], target[2, 3])
    if not reversed_:
        return Target(rot, pos)
    return Target(rot.T, der.let_vec(tuple(-x for x in tmatvec(rot, pos)),
                                     "inverse target: -R^T p"))


def _substitute(plan: Plan, zeros: Sequence[str]) -> Plan:
    rep = {sp.Symbol(n, real=True): sp.Integer(0) for n in zeros}
    joints = tuple(type(j)(j.unknown, j.kind, tidy_vec(tuple(x.xreplace(rep) for x in j.axis)),
                           tidy_vec(tuple(x.xreplace(rep) for x in j.point)))
                   for j in plan.arm.joints)
    arm = Arm(joints, plan.arm.tool.xreplace(rep).applyfunc(tidy), plan.arm.reversed)
    return Plan(plan.name, plan.title, arm, [tidy(f.xreplace(rep)) for f in plan.facts],
                plan.words, plan.derive)


def _accepted(plan: Plan, values: Mapping[str, float], protected: set[str]
              ) -> tuple[Plan | None, list[str], str]:
    """The plan with the facts holding symbolically (zero parameters substituted where that
    makes them hold), the zeros used, or None and why not."""
    bad = [f for f in plan.facts if not vanishes(f)]
    if not bad:
        return plan, [], ""
    zeros = zero_parameters(bad, values, protected)
    if zeros:
        fixed = _substitute(plan, zeros)
        if all(vanishes(f) for f in fixed.facts):
            return fixed, zeros, ""
    names = sorted({s.name for f in bad for s in f.free_symbols})
    return None, [], (f"{plan.title}: holds at the model's values but not for all values of "
                      f"{', '.join(names) or 'the parameters'}")


def _without_known_ends(chain: Sequence[sp.Matrix], unknowns: Sequence[sp.Symbol],
                        target: sp.Matrix, position_only: bool = False
                        ) -> tuple[list[sp.Matrix], sp.Matrix]:
    """The chain from its first to its last unknown joint and the target seen from there:
    steps free of unknowns before them (``P``: free joints, a placement) and after them
    (``S``) move to the target side, ``inv(P) T inv(S)``, so the arm's screws, in either
    view, do not carry them (its facts stay small and hold identically). ``position_only``:
    the steps after the last unknown stay (they carry the end point)."""
    chain = list(chain)
    unknown_set = set(unknowns)
    prefix, suffix = sp.eye(4), sp.eye(4)
    while len(chain) > 1 and not (chain[0].free_symbols & unknown_set):
        prefix = prefix * chain.pop(0)
    while not position_only and len(chain) > 1 and not (chain[-1].free_symbols & unknown_set):
        suffix = chain.pop() * suffix
    if prefix == sp.eye(4) and suffix == sp.eye(4):
        return chain, target
    seen = rigid_inverse(prefix.applyfunc(tidy)) * sp.Matrix(target) \
        * rigid_inverse(suffix.applyfunc(tidy))
    return chain, seen.applyfunc(tidy)


def solve_arm(
    chain: Sequence[sp.Matrix],
    unknowns: Sequence[sp.Symbol],
    target: sp.Matrix,
    values: Mapping[str, float],
    *,
    free: Sequence[str] = (),
    reserved: Sequence[str] = (),
    position_only: bool = False,
) -> tuple[ArmSolution | None, str]:
    """Closed-form IK of ``chain = target`` by subproblems, or None and the reason.

    ``values``: numbers for every non-unknown symbol of the chain (structure is recognised
    at them); ``free``: known joint variables that are inputs (sampled for the structure);
    ``reserved``: names the intermediates must avoid; ``position_only``: the end marker's
    origin alone (three joints, :func:`_match_point`).
    """
    chain, target = _without_known_ends(chain, unknowns, target, position_only)
    try:
        arm = describe_arm(chain, unknowns, values, free)
    except NotAnArm as exc:
        return None, str(exc)
    except KeyError as exc:
        return None, f"no value for {exc.args[0]}"
    envs = sample_environments(values, free)
    protected = {u.name for u in unknowns} | set(free)
    reasons: list[str] = []
    views = (arm,) if position_only else (arm, arm.reverse())
    for view in views:
        geoms = geometries(view, envs)
        for matcher in (_match_point,) if position_only else CATALOG:
            for plan in matcher(view, geoms):
                accepted, zeros, why = _accepted(plan, values, protected)
                if accepted is None:
                    reasons.append(why)
                    continue
                der = Derivation(reserved)
                goal = _target_view(target, view.reversed, der)
                try:
                    accepted.derive(der, accepted.arm, goal)
                except DegenerateStep as exc:
                    reasons.append(f"{plan.title}: degenerate ({exc})")
                    continue
                steps = [replace(s, note=_positional(s.note)) for s in der.steps]
                joints = {f"t{i + 1}": j.unknown.name for i, j in enumerate(view.joints)}
                structure = ArmStructure(plan.name, plan.title, plan.words, view.reversed,
                                         zeros, list(free), joints,
                                         [s.note for s in steps if s.template != "let"])
                return ArmSolution(steps, structure), ""
    kinds = "".join(j.kind for j in arm.joints)
    if position_only:
        reason = (f"no subproblem decomposition places the end point of this "
                  f"{len(arm.joints)}-joint {kinds} arm (known, for three joints: axes 2, 3 "
                  "parallel, axes 1, 2 meeting (RRR or RRP), axes 1, 2 parallel)")
        return None, "; ".join([reason, *reasons])
    reason = (f"no subproblem decomposition matches this {len(arm.joints)}-joint {kinds} arm "
              "(known: spherical wrist with axes 2, 3 parallel or 1, 2 meeting or 1, 2 "
              "parallel, RRP with a spherical wrist, three parallel axes with the last two "
              "meeting, four or five joints with axes 2-4 parallel, SCARA/planar)")
    if len(arm.joints) > 6:
        reason += "; a redundant arm needs --free for the extra joints"
    if reasons:
        reason += "; " + "; ".join(reasons)
    return None, reason

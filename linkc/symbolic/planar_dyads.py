"""The planar dyads (Assur groups of class II) in closed form, and the joint variables.

Each solver finds the two unknown composites of one dyad from the known ones (points ``A``,
``C`` of the known pair ends; squared link lengths; slide lines ``M + t v``), written as
named intermediates in the unit's plane (see :mod:`linkc.symbolic.planar`):

- RRR: ``B = A + (k d - h d_perp) / |d|^2``, ``k = (a^2 - c^2 + |d|^2) / 2``,
  ``h = +-sqrt(a^2 |d|^2 - k^2)``, ``d = C - A``; real iff ``|a - c| <= |d| <= a + c``.
- RRP (PRR): the joint on the slide line ``L0 + t v`` at distance ``a`` from ``A``:
  ``t = -v.(L0 - A) +- sqrt(a^2 - (v x (L0 - A))^2)``.
- RPR: the slide line of one link through the other's pin: ``t = +-sqrt(|d|^2 - e^2)``
  (``e`` the line's offset), the link's angle from ``t u + e u_perp`` against ``d``.
- PRP, RPP (PPR): two lines meet (linear, one branch; parallel lines are degenerate).

A link's angle follows from a body vector ``w`` and its world image ``v`` (``|w| = |v|``):
``cos = w.v / |w|^2``, ``sin = (w x v) / |w|^2``, ``theta = atan2(sin, cos)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import sympy as sp

from .derivation import Derivation, tidy
from .planar_transforms import PT, Vec, View, _add, _cross, _dot, _scale, _sub
from .structure import Dyad, NotSolvable

if TYPE_CHECKING:
    from .planar import PlanarPlan

SIGNS = ("+", "-")


def dyad_type(plan: PlanarPlan, dy: Dyad) -> str:
    """``"RRR"``, ``"RPR"``, ...: the kinds of the dyad's pairs from its first known end."""
    return "".join("R" if plan.views[k].kind == "R" else "P" for k in dy.pairs)


def _link(plan: PlanarPlan, comp: int) -> str:
    names = plan.st.linkage.links
    return "+".join(names[m] for m in plan.st.composites[comp].members)


def _world(d: Derivation, poses: dict[int, PT], comp: int, p: Vec, what: str) -> Vec:
    w = poses[comp].apply(p)
    return (d.let(w[0], f"x of {what}"), d.let(w[1], f"y of {what}"))


def _orient(d: Derivation, poses: dict[int, PT], comp: int, label: str, body: Vec,
            world: Vec, norm2: sp.Expr, anchor_world: Vec, anchor_body: Vec) -> None:
    """Pose of ``comp`` whose body vector ``body`` (|body|^2 = norm2) appears as ``world``
    and whose point ``anchor_body`` sits at ``anchor_world``."""
    c = d.let(_dot(body, world) / norm2, f"cos of the angle of link {label}")
    s = d.let(_cross(body, world) / norm2, f"sin of the angle of link {label}")
    th = d.let(sp.atan2(s, c), f"angle of link {label}")
    rot = PT(th, c, s, sp.Integer(0), sp.Integer(0), False)
    x, y = _sub(anchor_world, rot.rotate(anchor_body))
    poses[comp] = PT(th, c, s, d.let(x, f"x of the origin of link {label}"),
                     d.let(y, f"y of the origin of link {label}"), False)


def _slide_rotation(d: Derivation, poses: dict[int, PT], view: View, known: int,
                    label: str) -> PT:
    """The rotation of the composite a slide ``view`` joins to the ``known`` composite."""
    base = poses[known]
    angle = view.kappa if known == view.I else -view.kappa
    rot = PT(base.theta, base.c, base.s, 0, 0, base.exact).then(PT.rotation(angle))
    c = d.let(rot.c, f"cos of the angle of link {label}")
    s = d.let(rot.s, f"sin of the angle of link {label}")
    return PT(tidy(rot.theta), c, s, sp.Integer(0), sp.Integer(0), rot.exact and
              c == rot.c and s == rot.s)


def _slide_line(d: Derivation, poses: dict[int, PT], view: View, known: int, rot: PT,
                label: str) -> tuple[Vec, Vec]:
    """``(M, v)``: the origin of the composite sliding on ``known`` is ``M + t v``."""
    k = poses[known]
    if known == view.I:
        m = _sub(k.apply(view.PI), rot.rotate(view.PJ))
        v = k.rotate(view.u)
    else:
        m = _sub(k.apply(view.PJ), rot.rotate(view.PI))
        v = rot.rotate(view.u)
    what = f"the origin of link {label} at zero slide of pair {view.name!r}"
    return ((d.let(m[0], f"x of {what}"), d.let(m[1], f"y of {what}")),
            (d.let(v[0], f"x of the slide direction of pair {view.name!r}"),
             d.let(v[1], f"y of the slide direction of pair {view.name!r}")))


def _sign(d: Derivation, what: str) -> int:
    return 1 if d.choose(what, SIGNS) == 0 else -1


def solve_dyad(plan: PlanarPlan, d: Derivation, poses: dict[int, PT], dy: Dyad, n: int) -> None:
    """Poses of the dyad's two composites into ``poses``."""
    kind = dyad_type(plan, dy)
    v1, v12, v2 = (plan.views[k] for k in dy.pairs)
    k1, k2 = dy.known
    u1, u2 = dy.first, dy.second
    forward = (k1, u1, v1, v12, u2, v2, k2)
    mirrored = (k2, u2, v2, v12, u1, v1, k1)
    if kind == "RRR":
        _rrr(plan, d, poses, n, *forward)
    elif kind in ("RRP", "PRR"):
        _rrp(plan, d, poses, n, *(forward if kind == "RRP" else mirrored))
    elif kind == "RPR":
        _rpr(plan, d, poses, n, *forward)
    elif kind == "PRP":
        _prp(plan, d, poses, n, *forward)
    elif kind in ("RPP", "PPR"):
        _rpp(plan, d, poses, n, *(forward if kind == "RPP" else mirrored))
    else:
        raise NotSolvable(f"dyad {n} is {kind}: three slides leave its position free")


def _rrr(plan, d, poses, n, k1, u1, v1, v12, u2, v2, k2) -> None:
    la, lb = _link(plan, u1), _link(plan, u2)
    a = _world(d, poses, k1, v1.point(k1), f"the joint of pair {v1.name!r}")
    c = _world(d, poses, k2, v2.point(k2), f"the joint of pair {v2.name!r}")
    a1, b1 = v1.point(u1), v12.point(u1)
    b2, c2 = v12.point(u2), v2.point(u2)
    r1 = d.let(_dot(_sub(b1, a1), _sub(b1, a1)), f"squared length of link {la} between "
               f"pairs {v1.name!r} and {v12.name!r}")
    r2 = d.let(_dot(_sub(b2, c2), _sub(b2, c2)), f"squared length of link {lb} between "
               f"pairs {v12.name!r} and {v2.name!r}")
    dx = d.let(c[0] - a[0], f"x from the joint of pair {v1.name!r} to that of {v2.name!r}")
    dy = d.let(c[1] - a[1], f"y from the joint of pair {v1.name!r} to that of {v2.name!r}")
    dd = d.let(dx**2 + dy**2, f"squared distance of the joints of pairs {v1.name!r} and "
               f"{v2.name!r}")
    d.require("nonzero", dd, f"the joints of pairs {v1.name!r} and {v2.name!r} coincide")
    d.require("nonzero", r1, f"link {la} has its two joints at one point")
    d.require("nonzero", r2, f"link {lb} has its two joints at one point")
    k = d.let((r1 - r2 + dd) / 2, f"dyad {n}: (a^2 - c^2 + |AC|^2)/2")
    disc = d.let(r1 * dd - k**2, f"dyad {n}: discriminant of the circle intersection")
    d.require("real", disc, f"dyad {n} cannot close: the distance of the joints of pairs "
              f"{v1.name!r} and {v2.name!r} is outside [|a - c|, a + c]")
    sg = _sign(d, f"dyad {n} (RRR): the joint of pair {v12.name!r} left (+) or right (-) "
               f"of the line from the joint of pair {v1.name!r} to that of pair {v2.name!r}, "
               "seen with the plane normal towards the viewer")
    h = d.let(sg * sp.sqrt(disc), f"dyad {n}: signed height of the joint of pair "
              f"{v12.name!r} above that line, times |AC|")
    bx = d.let(a[0] + (k * dx - h * dy) / dd, f"x of the joint of pair {v12.name!r}")
    by = d.let(a[1] + (k * dy + h * dx) / dd, f"y of the joint of pair {v12.name!r}")
    _orient(d, poses, u1, la, _sub(b1, a1), (bx - a[0], by - a[1]), r1, a, a1)
    _orient(d, poses, u2, lb, _sub(b2, c2), (bx - c[0], by - c[1]), r2, c, c2)


def _rrp(plan, d, poses, n, k1, u1, v1, v12, u2, v2, k2) -> None:
    """``u1`` pinned to ``k1`` (v1), pinned to ``u2`` (v12); ``u2`` slides on ``k2`` (v2)."""
    la, lb = _link(plan, u1), _link(plan, u2)
    rot = _slide_rotation(d, poses, v2, k2, lb)
    m, v = _slide_line(d, poses, v2, k2, rot, lb)
    a = _world(d, poses, k1, v1.point(k1), f"the joint of pair {v1.name!r}")
    a1, b1 = v1.point(u1), v12.point(u1)
    l0 = _add(m, rot.rotate(v12.point(u2)))
    w = (d.let(l0[0] - a[0], f"x from the joint of pair {v1.name!r} to the slide line"),
         d.let(l0[1] - a[1], f"y from the joint of pair {v1.name!r} to the slide line"))
    r1 = d.let(_dot(_sub(b1, a1), _sub(b1, a1)), f"squared length of link {la} between "
               f"pairs {v1.name!r} and {v12.name!r}")
    along = d.let(_dot(v, w), f"dyad {n}: offset along the slide of pair {v2.name!r}")
    across = d.let(_cross(v, w), f"dyad {n}: distance of the joint of pair {v1.name!r} from "
                   "the slide line")
    disc = d.let(r1 - across**2, f"dyad {n}: discriminant of the line-circle intersection")
    d.require("real", disc, f"dyad {n} cannot close: link {la} is shorter than the distance "
              f"of the joint of pair {v1.name!r} from the slide line of pair {v2.name!r}")
    d.require("nonzero", r1, f"link {la} has its two joints at one point")
    sg = _sign(d, f"dyad {n} ({dyad_type(plan, _as_dyad(u1, u2, v1, v12, v2, k1, k2))}): the "
               f"joint of pair {v12.name!r} at the farther (+) or nearer (-) intersection "
               f"along the slide direction of pair {v2.name!r}")
    t = d.let(-along + sg * sp.sqrt(disc), f"dyad {n}: position of the joint of pair "
              f"{v12.name!r} on the slide line")
    bx = d.let(w[0] + a[0] + t * v[0], f"x of the joint of pair {v12.name!r}")
    by = d.let(w[1] + a[1] + t * v[1], f"y of the joint of pair {v12.name!r}")
    poses[u2] = PT(rot.theta, rot.c, rot.s, d.let(m[0] + t * v[0], f"x of the origin of link "
                                                     f"{lb}"),
                   d.let(m[1] + t * v[1], f"y of the origin of link {lb}"), rot.exact)
    _orient(d, poses, u1, la, _sub(b1, a1), (bx - a[0], by - a[1]), r1, a, a1)


def _as_dyad(u1, u2, v1, v12, v2, k1, k2) -> Dyad:
    return Dyad(u1, u2, (v1.pair, v12.pair, v2.pair), (k1, k2))


def _rpr(plan, d, poses, n, k1, u1, v1, v12, u2, v2, k2) -> None:
    """Pins ``v1`` (k1-u1) and ``v2`` (u2-k2); ``u1``, ``u2`` slide on each other (v12)."""
    lower, upper = v12.I, v12.J
    pin_l, pin_u = (v1, v2) if lower == u1 else (v2, v1)
    kl, ku = pin_l.other(lower), pin_u.other(upper)
    ll, lu = _link(plan, lower), _link(plan, upper)
    a = _world(d, poses, kl, pin_l.point(kl), f"the joint of pair {pin_l.name!r}")
    c = _world(d, poses, ku, pin_u.point(ku), f"the joint of pair {pin_u.name!r}")
    kap = PT.rotation(v12.kappa)
    w0 = _add(_sub(v12.PI, pin_l.point(lower)), kap.rotate(_sub(pin_u.point(upper), v12.PJ)))
    w0 = (d.let(w0[0], f"dyad {n}: x of the pin of pair {pin_u.name!r} in link {ll} at zero "
                "slide"), d.let(w0[1], f"dyad {n}: y of that pin at zero slide"))
    u = v12.u
    t0 = d.let(_dot(u, w0), f"dyad {n}: that pin's position along the slide")
    e = d.let(_cross(u, w0), f"dyad {n}: offset of the slide line of pair {v12.name!r} from "
              f"the joint of pair {pin_l.name!r}")
    dx = d.let(c[0] - a[0], f"x from the joint of pair {pin_l.name!r} to that of "
               f"{pin_u.name!r}")
    dy = d.let(c[1] - a[1], f"y from the joint of pair {pin_l.name!r} to that of "
               f"{pin_u.name!r}")
    dd = d.let(dx**2 + dy**2, f"squared distance of the joints of pairs {pin_l.name!r} and "
               f"{pin_u.name!r}")
    d.require("nonzero", dd, f"the joints of pairs {pin_l.name!r} and {pin_u.name!r} coincide")
    disc = d.let(dd - e**2, f"dyad {n}: squared length along the slide")
    d.require("real", disc, f"dyad {n} cannot close: the joints of pairs {pin_l.name!r} and "
              f"{pin_u.name!r} are nearer than the slide line's offset")
    sg = _sign(d, f"dyad {n} (RPR): the joint of pair {pin_u.name!r} ahead (+) of or behind "
               f"(-) the joint of pair {pin_l.name!r} along the slide direction of pair "
               f"{v12.name!r}")
    t = d.let(sg * sp.sqrt(disc), f"dyad {n}: position of the pin of pair {pin_u.name!r} "
              "along the slide")
    mv = _add(w0, _scale(t - t0, u))
    _orient(d, poses, lower, ll, mv, (dx, dy), dd, a, pin_l.point(lower))
    base = poses[lower]
    rot = PT(base.theta, base.c, base.s, 0, 0, False).then(PT.rotation(v12.kappa))
    cu, su = (d.let(rot.c, f"cos of the angle of link {lu}"),
              d.let(rot.s, f"sin of the angle of link {lu}"))
    rot = PT(d.let(rot.theta, f"angle of link {lu}"), cu, su, 0, 0, False)
    x, y = _sub(c, rot.rotate(pin_u.point(upper)))
    poses[upper] = PT(rot.theta, cu, su, d.let(x, f"x of the origin of link {lu}"),
                      d.let(y, f"y of the origin of link {lu}"), False)


def _meet(d: Derivation, n: int, m1: Vec, w1: Vec, m2: Vec, w2: Vec, what: str) -> sp.Expr:
    """``t1`` with ``m1 + t1 w1 = m2 + t2 w2`` (two lines)."""
    den = d.let(_cross(w1, w2), f"dyad {n}: cross product of the two slide directions")
    d.require("nonzero", den, f"dyad {n} is degenerate: {what} are parallel")
    g = _sub(m2, m1)
    return d.let(_cross(g, w2) / den, f"dyad {n}: position on the first line")


def _prp(plan, d, poses, n, k1, u1, v1, v12, u2, v2, k2) -> None:
    la, lb = _link(plan, u1), _link(plan, u2)
    r1 = _slide_rotation(d, poses, v1, k1, la)
    r2 = _slide_rotation(d, poses, v2, k2, lb)
    m1, w1 = _slide_line(d, poses, v1, k1, r1, la)
    m2, w2 = _slide_line(d, poses, v2, k2, r2, lb)
    l1 = _add(m1, r1.rotate(v12.point(u1)))
    l2 = _add(m2, r2.rotate(v12.point(u2)))
    t1 = _meet(d, n, l1, w1, l2, w2, f"the slides of pairs {v1.name!r} and {v2.name!r}")
    bx = d.let(l1[0] + t1 * w1[0], f"x of the joint of pair {v12.name!r}")
    by = d.let(l1[1] + t1 * w1[1], f"y of the joint of pair {v12.name!r}")
    for comp, rot, label, p in ((u1, r1, la, v12.point(u1)), (u2, r2, lb, v12.point(u2))):
        x, y = _sub((bx, by), rot.rotate(p))
        poses[comp] = PT(rot.theta, rot.c, rot.s, d.let(x, f"x of the origin of link {label}"),
                         d.let(y, f"y of the origin of link {label}"), rot.exact)


def _rpp(plan, d, poses, n, k1, u1, v1, v12, u2, v2, k2) -> None:
    """``u1`` pinned to ``k1`` (v1); ``u2`` slides on ``k2`` (v2) and on ``u1`` (v12)."""
    la, lb = _link(plan, u1), _link(plan, u2)
    r2 = _slide_rotation(d, poses, v2, k2, lb)
    angle = -v12.kappa if v12.I == u1 else v12.kappa
    rot = PT(r2.theta, r2.c, r2.s, 0, 0, r2.exact).then(PT.rotation(angle))
    c1, s1 = d.let(rot.c, f"cos of the angle of link {la}"), d.let(rot.s, f"sin of the angle "
                                                                       f"of link {la}")
    rot = PT(tidy(rot.theta), c1, s1, 0, 0, rot.exact and c1 == rot.c and s1 == rot.s)
    a = _world(d, poses, k1, v1.point(k1), f"the joint of pair {v1.name!r}")
    x, y = _sub(a, rot.rotate(v1.point(u1)))
    poses[u1] = PT(rot.theta, rot.c, rot.s, d.let(x, f"x of the origin of link {la}"),
                   d.let(y, f"y of the origin of link {la}"), rot.exact)
    m2, w2 = _slide_line(d, poses, v2, k2, r2, lb)
    m12, w12 = _slide_line(d, poses, v12, u1, r2, lb)
    t = _meet(d, n, m2, w2, m12, w12, f"the slides of pairs {v2.name!r} and {v12.name!r}")
    poses[u2] = PT(r2.theta, r2.c, r2.s, d.let(m2[0] + t * w2[0], f"x of the origin of link "
                                                   f"{lb}"),
                   d.let(m2[1] + t * w2[1], f"y of the origin of link {lb}"), r2.exact)


def recover(plan: PlanarPlan, d: Derivation, poses: dict[int, PT]) -> None:
    """Every variable of the unit's pairs from the composites' poses, into ``d.outputs``."""
    for k in plan.unit.pairs:
        v = plan.views[k]
        pi, pj = poses[v.I], poses[v.J]
        if v.kind == "R":
            q = v.sigma * (pj.theta - pi.theta - v.kappa) - v.offset
        else:
            q = _dot(pi.rotate(v.u), _sub(pj.apply(v.PJ), pi.apply(v.PI))) - v.offset
        d.outputs[v.variable] = tidy(q)

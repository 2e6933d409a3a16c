"""Measures over a motion, accumulated frame by frame (see :func:`linkc.design.frames.visit`)
so that no design's whole motion is kept: ranges, traced-point summaries, transmission
angles and aggregates of user expressions. Each accumulator fills its measure's columns.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from linkc.design.batch import Bound
from linkc.design.frames import FrameData
from linkc.design.measures import Measure
from linkc.design.params import expression_function, parameter_function


class Accumulator:
    """Base: ``update`` with each visited frame, then ``columns``."""

    needs_variables = False

    def update(self, fd: FrameData) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def columns(self, rows: int) -> dict[str, np.ndarray]:  # pragma: no cover - interface
        raise NotImplementedError


class _MinMax:
    """Running min and max per design row (NaN where nothing was seen)."""

    def __init__(self, rows: int) -> None:
        self.lo = np.full(rows, np.inf)
        self.hi = np.full(rows, -np.inf)

    def add(self, rows: np.ndarray, v: np.ndarray) -> None:
        self.lo[rows] = np.minimum(self.lo[rows], v)
        self.hi[rows] = np.maximum(self.hi[rows], v)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        seen = np.isfinite(self.lo)
        return np.where(seen, self.lo, np.nan), np.where(seen, self.hi, np.nan)


class RangeAccumulator(Accumulator):
    """``range:VAR``: min and max of a variable over the motion."""

    needs_variables = True

    def __init__(self, measure: Measure, rows: int) -> None:
        self.m = measure
        self.mm = _MinMax(rows)

    def update(self, fd: FrameData) -> None:
        self.mm.add(fd.rows, fd.variables[self.m.arg])

    def columns(self, rows: int) -> dict[str, np.ndarray]:
        lo, hi = self.mm.result()
        a, b = self.m.columns
        return {a: lo, b: hi}


class TraceAccumulator(Accumulator):
    """``trace:LINK:x,y,z``: bounding box of the traced point's path and its length."""

    def __init__(self, bound: Bound, measure: Measure, P: np.ndarray) -> None:
        self.m = measure
        rows = P.shape[0]
        self.link = bound.lk.link_index[measure.arg]
        self.point = parameter_function(bound.lk, measure.point)(P)  # (R, 3)
        self.boxes = [_MinMax(rows) for _ in range(3)]
        self.length = np.zeros(rows)
        self.prev = {1: np.full((rows, 3), np.nan), -1: np.full((rows, 3), np.nan)}
        self.start = np.full((rows, 3), np.nan)

    def update(self, fd: FrameData) -> None:
        t = fd.t[:, self.link]
        p = np.einsum("rij,rj->ri", t[:, :3, :3], self.point[fd.rows]) + t[:, :3, 3]
        for k in range(3):
            self.boxes[k].add(fd.rows, p[:, k])
        prev = self.prev[fd.direction][fd.rows]
        if fd.direction == -1:  # the backward visit continues from the start frame
            first = np.isnan(prev[:, 0])
            prev[first] = self.start[fd.rows][first]
        step = np.linalg.norm(p - prev, axis=1)
        self.length[fd.rows] += np.where(np.isfinite(step), step, 0.0)
        self.prev[fd.direction][fd.rows] = p
        fresh = np.isnan(self.start[fd.rows, 0])
        self.start[fd.rows[fresh]] = p[fresh]

    def columns(self, rows: int) -> dict[str, np.ndarray]:
        out = {}
        names = self.m.columns
        for k in range(3):
            out[names[2 * k]], out[names[2 * k + 1]] = self.boxes[k].result()
        seen = np.isfinite(self.boxes[0].lo)
        out[names[6]] = np.where(seen, self.length, np.nan)
        return out


class TransmissionAccumulator(Accumulator):
    """``transmission:PAIR``: the angle between the two links at a pair (radians, 0..pi),
    each link drawn from the pair's joint to its next joint (the first other pair of the
    link in definition order; its axis when that joint coincides with the pair's and
    slides). At a pair that turns about one axis (rotational, cylindrical) both links are
    seen along that axis (projected onto the plane normal to it), so links stacked at other
    heights along the axis give the angle of the mechanism's plane."""

    def __init__(self, bound: Bound, measure: Measure, P: np.ndarray) -> None:
        self.m = measure
        self.mm = _MinMax(P.shape[0])
        lk = bound.lk
        pairs = list(lk.resolved.pairs)
        pr = next(p for p in pairs if p.name == measure.arg)
        exprs = []
        self.sides = []
        for link, marker in ((pr.lower, pr.lower_marker), (pr.upper, pr.upper_marker)):
            other = next((q for q in pairs if q is not pr and link in (q.lower, q.upper)),
                         None)
            if other is None:
                from linkc.errors import ArgumentError

                raise ArgumentError(f"`measure` {measure.text!r}: link {link!r} has no other "
                                    "pair to draw it from")
            om = other.lower_marker if other.lower == link else other.upper_marker
            exprs += [marker[i, 3] for i in range(3)] + [om[i, 3] for i in range(3)] + [
                om[i, 2] for i in range(3)]
            self.sides.append((lk.link_index[link], other.type in ("translational",
                                                                   "cylindrical")))
        from linkc import joint_types

        turns = [mo for _, mo in joint_types.get(pr.type).motions if mo.kind == "R"]
        self.project = len(turns) == 1 and turns[0].axis == 2
        exprs += [pr.lower_marker[i, 2] for i in range(3)]  # the joint axis (lower link)
        self.values = parameter_function(lk, exprs)(P)  # (R, 2 * 9 + 3)

    def update(self, fd: FrameData) -> None:
        v = self.values[fd.rows]
        dirs = []
        for s, (link, slides) in enumerate(self.sides):
            t = fd.t[:, link]
            base = 9 * s
            here = np.einsum("rij,rj->ri", t[:, :3, :3], v[:, base: base + 3])
            there = np.einsum("rij,rj->ri", t[:, :3, :3], v[:, base + 3: base + 6])
            d = there - here
            if slides:
                axis = np.einsum("rij,rj->ri", t[:, :3, :3], v[:, base + 6: base + 9])
                small = np.linalg.norm(d, axis=1) < 1e-12 * max(1.0, fd_scale(d))
                d[small] = axis[small]
            dirs.append(d)
        a, b = dirs
        if self.project:
            n = np.einsum("rij,rj->ri", fd.t[:, self.sides[0][0], :3, :3], v[:, 18:21])
            n = n / np.linalg.norm(n, axis=1)[:, None]
            pa = a - np.einsum("ri,ri->r", a, n)[:, None] * n
            pb = b - np.einsum("ri,ri->r", b, n)[:, None] * n
            seen = ((np.linalg.norm(pa, axis=1) > 1e-9 * np.linalg.norm(a, axis=1))
                    & (np.linalg.norm(pb, axis=1) > 1e-9 * np.linalg.norm(b, axis=1)))
            a = np.where(seen[:, None], pa, a)  # a link along the axis: its own direction
            b = np.where(seen[:, None], pb, b)
        na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
        with np.errstate(all="ignore"):
            c = np.clip(np.einsum("ri,ri->r", a, b) / (na * nb), -1.0, 1.0)
        angle = np.arccos(c)
        ok = np.isfinite(angle)
        self.mm.add(fd.rows[ok], angle[ok])

    def columns(self, rows: int) -> dict[str, np.ndarray]:
        lo, hi = self.mm.result()
        a, b = self.m.columns
        return {a: lo, b: hi}


def fd_scale(d: np.ndarray) -> float:
    return float(np.max(np.abs(d), initial=0.0))


class ExpressionAccumulator(Accumulator):
    """A user measure: aggregates (min, max, mean, first, last) of per-frame expressions,
    combined by the outer expression of the parameters."""

    needs_variables = True

    def __init__(self, bound: Bound, measure: Measure, P: np.ndarray) -> None:
        from linkc.expr import free_names

        lk = bound.lk
        self.m = measure
        self.P = P
        rows = P.shape[0]
        self.param_names = list(lk.parameter_names) + list(lk.derived)
        self.params = np.concatenate([P, parameter_function(
            lk, [lk.derived[k] for k in lk.derived])(P)], axis=1)
        self.inner = []
        for name, (agg, expr) in measure.aggregates.items():
            names = sorted(free_names(expr))
            self.inner.append((name, agg, names, expression_function(names, expr)))
        self.mm = {name: _MinMax(rows) for name, *_ in self.inner}
        self.sum = {name: np.zeros(rows) for name, *_ in self.inner}
        self.count = np.zeros(rows)
        self.first = {name: np.full(rows, np.nan) for name, *_ in self.inner}
        self.last = {name: np.full(rows, np.nan) for name, *_ in self.inner}
        self.first_frame = np.full(rows, np.inf)
        self.last_frame = np.full(rows, -np.inf)

    def _value(self, fd: FrameData, names: list[str]) -> list[np.ndarray]:
        out = []
        for n in names:
            if n in fd.variables:
                out.append(fd.variables[n])
            else:
                out.append(self.params[fd.rows, self.param_names.index(n)])
        return out

    def update(self, fd: FrameData) -> None:
        rows = fd.rows
        earlier = fd.frame < self.first_frame[rows]
        later = fd.frame > self.last_frame[rows]
        for name, _agg, names, fn in self.inner:
            v = fn(*self._value(fd, names)) if names else np.broadcast_to(fn(), rows.shape)
            v = np.broadcast_to(v, rows.shape)
            ok = np.isfinite(v)
            self.mm[name].add(rows[ok], v[ok])
            self.sum[name][rows[ok]] += v[ok]
            self.first[name][rows[earlier]] = v[earlier]
            self.last[name][rows[later]] = v[later]
        self.count[rows] += 1
        self.first_frame[rows[earlier]] = fd.frame
        self.last_frame[rows[later]] = fd.frame

    def columns(self, rows: int) -> dict[str, np.ndarray]:
        values: dict[str, np.ndarray] = {}
        for name, agg, _names, _fn in self.inner:
            lo, hi = self.mm[name].result()
            with np.errstate(all="ignore"):
                mean = np.where(self.count > 0, self.sum[name] / self.count, np.nan)
            values[name] = {"min": lo, "max": hi, "mean": mean, "first": self.first[name],
                            "last": self.last[name]}[agg]
        from linkc.expr import free_names

        names = sorted(free_names(self.m.outer))
        args = [values[n] if n in values else self.params[:, self.param_names.index(n)]
                for n in names]
        out = expression_function(names, self.m.outer)(*args) if names else np.full(
            rows, float(self.m.outer))
        return {self.m.text: np.where(self.count > 0, np.broadcast_to(out, (rows,)), np.nan)}


def accumulators(bound: Bound, measures: Sequence[Measure], P: np.ndarray
                 ) -> list[Accumulator]:
    """One accumulator per motion measure."""
    out: list[Accumulator] = []
    rows = P.shape[0]
    for m in measures:
        if m.kind == "range":
            out.append(RangeAccumulator(m, rows))
        elif m.kind == "trace":
            out.append(TraceAccumulator(bound, m, P))
        elif m.kind == "transmission":
            out.append(TransmissionAccumulator(bound, m, P))
        elif m.kind == "expression":
            out.append(ExpressionAccumulator(bound, m, P))
    return out

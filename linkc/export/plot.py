"""Velocity and acceleration diagrams (matplotlib, Agg backend, imported lazily).

The manual's ``TwoAxisListPlot``: quantities drawn against the driver or the time, with a
second y axis when their units or magnitudes differ; labelled axes with units, title,
legend and grid. Written atomically as PNG or SVG (by the file's suffix).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from linkc.errors import ArgumentError

FORMATS = {".png": "png", ".svg": "svg"}
#: same-unit curves whose largest absolute values differ by more than this share no axis
MAGNITUDE_RATIO = 10.0
COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2")


@dataclass(frozen=True)
class Series:
    """One curve: ``values`` (N,) in ``unit`` (e.g. ``"rad/s"``), named ``label``."""

    label: str
    unit: str
    values: np.ndarray


def plot_format(path: str | Path) -> str:
    """``"png"`` or ``"svg"`` from the suffix of ``path``; an ArgumentError otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ArgumentError(f"`path` {str(path)!r}: the file must end in .png or .svg")
    return FORMATS[suffix]


def axis_groups(series: Sequence[Series]) -> list[list[int]]:
    """Split curves into at most two axis groups: by unit, and within one unit by
    magnitude (a curve more than ``MAGNITUDE_RATIO`` times smaller or larger than the
    first goes to the second axis). Indices into ``series``."""
    if not series:
        return []
    first = [0]
    second: list[int] = []
    ref_unit = series[0].unit
    ref_size = _size(series[0].values)
    for i, s in enumerate(series[1:], start=1):
        size = _size(s.values)
        same_unit = s.unit == ref_unit
        ratio = max(size, ref_size) / max(min(size, ref_size), 1e-300)
        if same_unit and (ratio <= MAGNITUDE_RATIO or min(size, ref_size) == 0.0):
            first.append(i)
        else:
            second.append(i)
    return [first, second] if second else [first]


def _size(values: np.ndarray) -> float:
    v = np.asarray(values, dtype=float)
    return float(np.max(np.abs(v))) if v.size and np.all(np.isfinite(v)) else 0.0


def _axis_label(series: Sequence[Series], group: list[int]) -> str:
    units = list(dict.fromkeys(series[i].unit for i in group))
    names = "; ".join(series[i].label for i in group)
    if len(names) > 60:
        names = names[:57] + "..."
    return f"{names} ({', '.join(units)})"


def plot_series(path: str | Path, x: np.ndarray, x_label: str, series: Sequence[Series],
                title: str) -> None:
    """Draw ``series`` against ``x`` (N,) and write the figure to ``path`` atomically."""
    fmt = plot_format(path)
    if not series:
        raise ArgumentError("`path`: no quantity to draw")
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    from linkc.export.atomic import write_bytes_atomic

    fig = Figure(figsize=(8.0, 4.8), dpi=100, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    groups = axis_groups(series)
    axes = [ax] if len(groups) == 1 else [ax, ax.twinx()]
    lines = []
    single = len(x) == 1
    for g, (group, axis) in enumerate(zip(groups, axes, strict=True)):
        for i in group:
            s = series[i]
            color = COLORS[i % len(COLORS)]
            style = "-" if g == 0 else "--"
            (line,) = axis.plot(x, np.asarray(s.values, dtype=float), style, color=color,
                                linewidth=2.0, marker="o" if single else None,
                                label=f"{s.label} ({s.unit})")
            lines.append(line)
        axis.set_ylabel(_axis_label(series, group))
        if len(groups) == 2:
            color = COLORS[group[0] % len(COLORS)]
            axis.yaxis.label.set_color(color)
            axis.tick_params(axis="y", colors=color)
    ax.set_xlabel(x_label)
    ax.set_title(title)
    ax.grid(True, which="major", alpha=0.5)
    ax.minorticks_on()
    ax.grid(True, which="minor", alpha=0.15)
    if len(x) > 1:
        ax.set_xlim(float(np.min(x)), float(np.max(x)))
    ax.legend(lines, [ln.get_label() for ln in lines], loc="best", fontsize="small",
              framealpha=0.85)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, metadata={"Software": None} if fmt == "png" else
                {"Date": None, "Creator": "linkc"})
    write_bytes_atomic(path, buffer.getvalue())


# ----------------------------------------------------------------------------- traces
#: Relative thickness below which the traced points lie in one plane (drawn in it).
PLANAR_TOL = 1e-9
_AXES = "xyz"


def motion_plane(points: np.ndarray) -> tuple[np.ndarray, tuple[str, str]] | None:
    """For points (N, 3) in one plane: the (2, 3) basis to draw them in and the axis
    labels (``x``, ``y`` when the plane is a coordinate plane, else ``u``, ``v``); None
    when they span space."""
    pts = np.asarray(points, dtype=float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.shape[0] < 3:
        return np.eye(3)[:2], ("x", "y")
    centred = pts - pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    extent = max(float(sv[0]), 1e-300)
    if sv[-1] > PLANAR_TOL * extent * max(1.0, np.sqrt(pts.shape[0])):
        return None
    normal = vt[-1]
    k = int(np.argmax(np.abs(normal)))
    if abs(abs(normal[k]) - 1.0) < 1e-9:
        a, b = [i for i in range(3) if i != k]
        return np.eye(3)[[a, b]], (_AXES[a], _AXES[b])
    return vt[:2], ("u", "v")


def plot_traces(path: str | Path, paths: dict[str, np.ndarray], dead: list[int],
                title: str, unit: str) -> None:
    """:func:`render_traces` written atomically to ``path``."""
    from linkc.export.atomic import write_bytes_atomic

    write_bytes_atomic(path, render_traces(path, paths, dead, title, unit))


def render_traces(path: str | Path, paths: dict[str, np.ndarray], dead: list[int],
                  title: str, unit: str) -> bytes:
    """Traced curves (label -> (F, 3), Ground frame) drawn in their plane of motion, or as
    three projections (xy, xz, yz) when they span space; frames ``dead`` marked. PNG or SVG
    by the suffix of ``path`` (deterministic bytes)."""
    fmt = plot_format(path)
    if not paths:
        raise ArgumentError("`traces`: no traced point to draw")
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    every = np.concatenate(list(paths.values()))
    plane = motion_plane(every)
    if plane is not None:
        views = [(plane[0], plane[1])]
        fig = Figure(figsize=(7.0, 6.0), dpi=100, layout="constrained")
    else:
        views = [(np.eye(3)[[a, b]], (_AXES[a], _AXES[b])) for a, b in ((0, 1), (0, 2), (1, 2))]
        fig = Figure(figsize=(15.0, 5.2), dpi=100, layout="constrained")
    for v, (basis, labels) in enumerate(views):
        ax = fig.add_subplot(1, len(views), v + 1)
        for i, (label, pts) in enumerate(paths.items()):
            uv = np.asarray(pts, dtype=float) @ basis.T
            color = COLORS[i % len(COLORS)]
            ax.plot(uv[:, 0], uv[:, 1], "-", color=color, linewidth=1.8, label=label)
            ax.plot(uv[:1, 0], uv[:1, 1], "o", color=color, markersize=5)
            if dead:
                ax.plot(uv[dead, 0], uv[dead, 1], "x", color="black", markersize=9,
                        markeredgewidth=2, label="dead point" if i == 0 else None)
        ax.set_xlabel(f"{labels[0]} ({unit})")
        ax.set_ylabel(f"{labels[1]} ({unit})")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.4)
        ax.set_title(title if len(views) == 1 else f"{title}: {labels[0]}{labels[1]}")
        ax.legend(loc="best", fontsize="small", framealpha=0.85)
    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "linkc"}):
        fig.savefig(buffer, format=fmt, metadata={"Software": None} if fmt == "png" else
                    {"Date": None, "Creator": "linkc"})
    return buffer.getvalue()

"""The numeric scene the exporters read: link visuals, world poses per frame, traces.

A :class:`Scene` is built by the command line (or any caller) from a compiled linkage and
solved poses; the exporters (VRML97, glTF) depend only on this module, never on the solver.
Lengths are model length units (``Scene.length_unit``), angles radians, times seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from linkc.geometry.shapes import AXIS_COLORS, SHAPE_KINDS, Shape

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

__all__ = ["AXIS_COLORS", "METRES_PER_UNIT", "SHAPE_KINDS", "LinkVisual", "Scene", "Shape",
           "Trace", "has_geometry"]

#: Metres per model length unit (``units: {length: ...}``).
METRES_PER_UNIT: dict[str, float] = {
    "mm": 1e-3,
    "cm": 1e-2,
    "m": 1.0,
    "in": 0.0254,
    "ft": 0.3048,
}

@dataclass(frozen=True, eq=False)
class LinkVisual:
    """The shapes of one link; an empty ``shapes`` gets the exporter's default."""

    name: str
    shapes: tuple[Shape, ...] = ()


@dataclass(frozen=True, eq=False)
class Trace:
    """The curve a link-attached point follows: ``points`` (F, 3) in the Ground frame."""

    name: str
    points: ndarray
    color: tuple[float, float, float] = (1.0, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything an exporter writes.

    ``poses`` (F, L, 4, 4) holds ``T_ground_link`` of every link (in ``links`` order) for
    every frame, F >= 1; ``times`` (F,) runs from 0 to ``cycle_time`` seconds.
    """

    name: str
    length_unit: str
    links: tuple[LinkVisual, ...]
    poses: ndarray
    times: ndarray
    traces: tuple[Trace, ...] = field(default=())
    cycle_time: float = 10.0
    loop: bool = True

    @property
    def frame_count(self) -> int:
        """F, the number of frames."""
        return int(self.poses.shape[0])

    @property
    def metres_per_unit(self) -> float:
        """The factor that turns model lengths into metres."""
        return METRES_PER_UNIT[self.length_unit]

    def check(self) -> None:
        """Raise ``ValueError`` when the arrays do not have the documented shapes.

        A scene is built by linkc itself, so a bad one is a programming error.
        """
        import numpy as np

        if self.length_unit not in METRES_PER_UNIT:
            raise ValueError(f"unknown length unit {self.length_unit!r}")
        poses = np.asarray(self.poses)
        n_links = len(self.links)
        if poses.ndim != 4 or poses.shape[1:] != (n_links, 4, 4) or poses.shape[0] < 1:
            raise ValueError(f"poses must be (F, {n_links}, 4, 4), got {poses.shape}")
        if not np.all(np.isfinite(poses)):
            raise ValueError("poses contain non-finite values")
        times = np.asarray(self.times, dtype=float)
        if times.shape != (poses.shape[0],):
            raise ValueError(f"times must be ({poses.shape[0]},), got {times.shape}")
        if np.any(np.diff(times) < 0):
            raise ValueError("times must not decrease")
        if poses.shape[0] > 1 and not self.cycle_time > 0:
            raise ValueError("cycle_time must be positive for an animation")
        for trace in self.traces:
            pts = np.asarray(trace.points)
            if pts.shape != (poses.shape[0], 3):
                raise ValueError(f"trace {trace.name!r} must be ({poses.shape[0]}, 3)")
        for link in self.links:
            for shape in link.shapes:
                if shape.kind not in SHAPE_KINDS:
                    raise ValueError(f"unknown shape kind {shape.kind!r}")
                if shape.kind == "mesh" and shape.mesh is None:
                    raise ValueError(f"mesh shape of {link.name!r} has no mesh")
                if shape.kind != "mesh" and shape.points is None:
                    raise ValueError(f"{shape.kind} shape of {link.name!r} has no points")

    def moving_links(self, tolerance: float = 1e-12) -> list[int]:
        """Indices of the links whose pose changes over the frames (max abs difference)."""
        import numpy as np

        poses = np.asarray(self.poses, dtype=float)
        if poses.shape[0] < 2:
            return []
        spread = np.abs(poses - poses[:1]).max(axis=(0, 2, 3))
        return [i for i in range(len(self.links)) if spread[i] > tolerance]


def has_geometry(link: LinkVisual) -> bool:
    """True when the link has a shape other than marker triads."""
    return any(s.kind != "marker" for s in link.shapes)

"""Resolved geometry: one :class:`Shape` per geometry item, in its link's LLRF.

Built by :mod:`linkc.geometry` from a model's ``geometry:`` items; read by the exporters
through :class:`linkc.export.scene.Scene`. Lengths are model length units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray

    from linkc.geometry.mesh import Mesh

SHAPE_KINDS = ("mesh", "polyline", "marker", "text")

#: Colours of the x, y and z axes of a marker triad (red, green, blue).
AXIS_COLORS: tuple[tuple[float, float, float], ...] = (
    (1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0),
)


@dataclass(frozen=True, eq=False)
class Shape:
    """One geometry item resolved to numbers, in the link's LLRF (model length units).

    - ``mesh``: ``mesh`` is a :class:`~linkc.geometry.mesh.Mesh` (vertices in the LLRF).
    - ``polyline``: ``points`` (K, 3), K >= 2, drawn as one open curve.
    - ``marker``: an axis triad; ``points`` (4, 3) are the origin and the tips of the
      x, y and z axes (drawn red, green, blue); ``color`` is not used.
    - ``text``: ``text`` drawn at ``points[0]`` (``points`` (1, 3)), font size ``size``.

    ``size`` <= 0 means "automatic" (the exporter picks a size from the scene extent).
    ``opacity`` is 1 for opaque, 0 for invisible.
    """

    kind: str
    mesh: Mesh | None = None
    points: ndarray | None = None
    text: str | None = None
    color: tuple[float, float, float] = (0.8, 0.8, 0.8)
    opacity: float = 1.0
    size: float = 0.0



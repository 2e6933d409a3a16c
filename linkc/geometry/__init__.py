"""linkc.geometry: link geometry items (primitives, meshes) resolved into exporter shapes."""

from linkc.geometry.items import build_shape, build_shapes, default_shapes, marker_shape

__all__ = ["build_shape", "build_shapes", "default_shapes", "marker_shape"]

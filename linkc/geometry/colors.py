"""Colours of geometry items: CSS/X11 names, ``#rrggbb`` / ``#rgb``, or ``[r, g, b]`` in 0..1."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from linkc.colors import RGB, rgb_of_text
from linkc.errors import Location, SchemaError, SemanticError
from linkc.geometry.numbers import evaluate_number


def parse_color(value: Any, values: Mapping[str, float], location: Location) -> RGB:
    """An (r, g, b) triple in 0..1 from a colour name, a hex code or a list of 3 numbers."""
    if isinstance(value, str):
        rgb = rgb_of_text(value)
        if rgb is None:
            if value.strip().startswith("#"):
                raise SchemaError(f"colour {value!r} is not #rrggbb or #rgb", location)
            raise SchemaError(f"unknown colour name {value!r}", location)
        return rgb
    if isinstance(value, list | tuple) and len(value) == 3:
        rgb = tuple(evaluate_number(v, values, location, "colour component") for v in value)
        if any(c < 0.0 or c > 1.0 for c in rgb):
            raise SemanticError(f"colour components must lie in 0..1, got {list(rgb)}", location)
        return (rgb[0], rgb[1], rgb[2])
    raise SchemaError(
        f"colour must be a name, '#rrggbb' or [r, g, b], got {value!r}", location
    )

"""Colours of geometry items: CSS/X11 names, ``#rrggbb`` / ``#rgb``, or ``[r, g, b]`` in 0..1."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from linkc.errors import Location, SchemaError, SemanticError
from linkc.geometry.numbers import evaluate_number

RGB = tuple[float, float, float]


def _named_colors() -> dict[str, str]:
    """The CSS/X11 colour names (lower case) mapped to ``#rrggbb`` (the schema's table)."""
    from linkc.schema.colors import CSS_COLORS

    return CSS_COLORS


def _hex_to_rgb(text: str, location: Location) -> RGB:
    digits = text[1:]
    if len(digits) == 3:
        digits = "".join(c * 2 for c in digits)
    if len(digits) != 6 or any(c not in "0123456789abcdefABCDEF" for c in digits):
        raise SchemaError(f"colour {text!r} is not #rrggbb or #rgb", location)
    r, g, b = (int(digits[i : i + 2], 16) / 255.0 for i in (0, 2, 4))
    return (r, g, b)


def parse_color(value: Any, values: Mapping[str, float], location: Location) -> RGB:
    """An (r, g, b) triple in 0..1 from a colour name, a hex code or a list of 3 numbers."""
    if isinstance(value, str):
        text = value.strip()
        if text.startswith("#"):
            return _hex_to_rgb(text, location)
        key = text.lower().replace(" ", "").replace("_", "").replace("-", "")
        named = _named_colors().get(key)
        if named is None:
            raise SchemaError(f"unknown colour name {value!r}", location)
        return _hex_to_rgb(named, location)
    if isinstance(value, list | tuple) and len(value) == 3:
        rgb = tuple(evaluate_number(v, values, location, "colour component") for v in value)
        if any(c < 0.0 or c > 1.0 for c in rgb):
            raise SemanticError(f"colour components must lie in 0..1, got {list(rgb)}", location)
        return (rgb[0], rgb[1], rgb[2])
    raise SchemaError(
        f"colour must be a name, '#rrggbb' or [r, g, b], got {value!r}", location
    )

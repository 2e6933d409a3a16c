"""Option values converted without pydantic, as typer's own adapters convert them.

typer 0.29 converts every parameter of a command through a pydantic ``TypeAdapter`` built on
the parameter's first use, also for options left out: a command imports pydantic (about
65 ms) and builds an adapter per option before it starts. For the annotations linkc's commands
use (``str``, ``int``, ``float``, ``bool``, ``X | None`` of those, ``list[str]``) the
runtime parameters here convert the same values to the same results and refuse the others with
the same messages; any other annotation, an option with ``parser``, ``min``/``max``/``clamp``
or a file type, and a value of an unexpected kind go to typer's own. :func:`install` is a no-op
on a typer without that machinery (older typers convert through click types).
"""

from __future__ import annotations

import re
from typing import Any

#: typer's (pydantic's) messages for values that are not numbers
NOT_INT = "Input should be a valid integer, unable to parse string as an integer"
NOT_FLOAT = "Input should be a valid number, unable to parse string as a number"

_INT = re.compile(r"[+-]?[0-9]+(?:_[0-9]+)*(?:\.0+)?")


def parse_int(text: str) -> int:
    """``text`` as pydantic reads an int from a string: ASCII digits with optional sign,
    underscores between digits, surrounding whitespace and a zero fraction (``"1.0"``)."""
    s = text.strip()
    if not _INT.fullmatch(s):
        raise ValueError(NOT_INT)
    return int(s.split(".", 1)[0])


def parse_float(text: str) -> float:
    """``text`` as pydantic reads a float from a string (ASCII only: ``"1e3"``, ``"1_000"``,
    ``"inf"``, ``"nan"``)."""
    s = text.strip()
    if not s.isascii():
        raise ValueError(NOT_FLOAT)
    try:
        return float(s)
    except ValueError:
        raise ValueError(NOT_FLOAT) from None


def _kind(annotation: Any) -> str | None:
    """``str``, ``int``, ``float``, ``bool``, ``list`` (of str) for the annotations handled
    here."""
    import types
    import typing

    args = typing.get_args(annotation)
    if isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union:
        rest = [a for a in args if a is not type(None)]
        if len(rest) != 1 or len(args) != 2:
            return None
        annotation, args = rest[0], typing.get_args(rest[0])
    if annotation in (str, int, float, bool):
        return annotation.__name__
    if typing.get_origin(annotation) is list and args == (str,):
        return "list"
    return None


def install() -> None:
    """Give typer these runtime parameters (once; nothing on a typer without them)."""
    try:
        from typer import _coercion, core
        from typer._click.exceptions import BadParameter
    except ImportError:  # pragma: no cover - another typer
        return
    original = getattr(_coercion, "build_runtime_param", None)
    base = getattr(_coercion, "RuntimeParam", None)
    if original is None or base is None or getattr(original, "linkc", False) \
            or getattr(core, "build_runtime_param", None) is not original:
        return

    class Plain(base):  # type: ignore[misc, valid-type]
        """str / int / float / bool / list[str] values, converted as typer's adapters do."""

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            kind = self.kind
            try:
                if kind == "list" and isinstance(value, list | tuple) and all(
                        isinstance(v, str) for v in value):
                    return list(value)
                if kind == "str" and isinstance(value, str) or kind == "bool" and isinstance(
                        value, bool):
                    return value
                if kind == "int" and isinstance(value, str):
                    return parse_int(value)
                if kind == "int" and isinstance(value, int) and not isinstance(value, bool):
                    return value
                if kind == "float" and isinstance(value, str):
                    return parse_float(value)
                if kind == "float" and isinstance(value, int | float) \
                        and not isinstance(value, bool):
                    return float(value)
            except ValueError as exc:
                raise BadParameter(str(exc), ctx=ctx, param=param) from None
            return original(self.descriptor)._coerce_value(value, param=param, ctx=ctx)

    def build(descriptor: Any) -> Any:
        info = descriptor.parameter_info
        kind = _kind(descriptor.annotation)
        simple = (descriptor.file_annotation is None and kind
                  and getattr(info, "parser", None) is None
                  and getattr(info, "click_type", None) is None
                  and not getattr(info, "clamp", False)
                  and getattr(info, "min", None) is None and getattr(info, "max", None) is None)
        if not simple:
            return original(descriptor)
        out = Plain(annotation=descriptor.annotation, parameter_info=info)
        object.__setattr__(out, "descriptor", descriptor)  # a frozen dataclass
        object.__setattr__(out, "kind", kind)
        return out

    build.linkc = True  # type: ignore[attr-defined]
    build.original = original  # type: ignore[attr-defined]  # typer's own (tests compare)
    _coercion.build_runtime_param = build
    core.build_runtime_param = build

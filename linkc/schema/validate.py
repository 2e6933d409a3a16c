"""Validate loaded source data against format v1 and turn pydantic errors into located,
plain-language diagnostics (all errors of a file, each at the offending node)."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from linkc import joint_types
from linkc.errors import Diagnostic, Location, SchemaError
from linkc.schema.models import LENGTH_UNITS, Document

_TYPE_MESSAGES: dict[str, str] = {
    "string_type": "expected a string",
    "int_type": "expected an integer",
    "int_from_float": "expected an integer",
    "bool_type": "expected true or false",
    "float_type": "expected a number",
    "list_type": "expected a list",
    "dict_type": "expected a mapping",
    "model_type": "expected a mapping",
    "model_attributes_type": "expected a mapping",
}

#: messages for type errors in the branches of a union (tag -> message)
_TAG_MESSAGES: dict[str, str] = {
    "transform-step": "expected a transform: a mapping such as {translate: [x, y, z]}, "
    "or a list of them",
    "endpoint-mapping": "expected a link name or a mapping {link: name, marker: transform}",
    "color-name": "expected a colour name, #rrggbb or [r, g, b]",
    "color-list": "expected a colour [r, g, b] with components in 0..1",
    "scale-expr": "expected a scale: a number, an expression or [sx, sy, sz]",
    "resolution-int": "expected a positive integer or a list of positive integers",
    "resolution-list": "expected a list of positive integers",
    "axis-name": "expected an axis x, y, z or a vector [x, y, z]",
}

_CHOICES: dict[str, tuple[str, ...]] = {
    "length": LENGTH_UNITS,
    "axis": ("x", "y", "z", "a vector [x, y, z]"),
}


def _walk(data: Any, loc: tuple[Any, ...]) -> tuple[tuple[str | int, ...], list[str], bool]:
    """Follow pydantic's ``loc`` through ``data``.

    Returns the path of real nodes, the union tags met on the way, and whether the location
    names a mapping key (``[key]`` errors) rather than a value.
    """
    path: list[str | int] = []
    tags: list[str] = []
    node = data
    is_key = False
    for item in loc:
        if item == "[key]":
            is_key = True
            continue
        if isinstance(node, dict) and item in node:
            path.append(item)
            node = node[item]
        elif isinstance(node, list) and isinstance(item, int) and 0 <= item < len(node):
            path.append(item)
            node = node[item]
        elif isinstance(node, dict) and isinstance(item, str) and item not in node:
            # a missing key or a union tag; a dict key given as another type
            matched = [k for k in node if str(k) == item]
            if matched:
                path.append(matched[0])
                node = node[matched[0]]
            else:
                tags.append(str(item))
        else:
            tags.append(str(item))
    return tuple(path), tags, is_key


def _field_name(loc: tuple[Any, ...]) -> str | None:
    for item in reversed(loc):
        if isinstance(item, str) and item != "[key]" and "-" not in item:
            return item
    return None


def _message(err: dict[str, Any], tags: list[str]) -> str:
    kind = err["type"]
    loc = err["loc"]
    if kind == "missing":
        return f"missing required key {loc[-1]!r}"
    if kind == "literal_error":
        field = _field_name(loc)
        if field == "linkc":
            return "'linkc' must be 1 (the format version)"
        choices = joint_types.names() if field == "type" else _CHOICES.get(field or "")
        if choices:
            return f"{field!r} must be one of {', '.join(choices[:-1])} or {choices[-1]}"
        return "value not allowed: " + err["msg"].replace("Input should be ", "expected ")
    if kind in ("too_short", "too_long"):
        ctx = err.get("ctx", {})
        if kind == "too_short":
            return f"expected at least {ctx.get('min_length')} items"
        return f"expected at most {ctx.get('max_length')} items"
    if kind in ("greater_than_equal", "greater_than", "less_than_equal", "less_than"):
        ctx = err.get("ctx", {})
        bound = next(iter(ctx.values()), "?")
        if isinstance(bound, float) and bound.is_integer():
            bound = int(bound)
        op = {"greater_than_equal": ">=", "greater_than": ">", "less_than_equal": "<=",
              "less_than": "<"}[kind]
        return f"must be {op} {bound}"
    if kind in _TYPE_MESSAGES:
        for tag in reversed(tags):
            if tag in _TAG_MESSAGES:
                return _TAG_MESSAGES[tag]
        return _TYPE_MESSAGES[kind]
    return str(err["msg"]).removeprefix("Value error, ")


def diagnostics_from(error: ValidationError, source: Any) -> list[Diagnostic]:
    """Located diagnostics of a pydantic ``error`` raised on ``source.data``."""
    found: list[tuple[tuple[int, int], str, Diagnostic]] = []
    seen: set[tuple[Location, str]] = set()
    for err in error.errors():
        path, tags, is_key = _walk(source.data, tuple(err["loc"]))
        kind = err["type"]
        if kind in ("unknown_key", "extra_forbidden") or is_key:
            location = _locate(source, path, key=True)
        else:
            location = _locate(source, path, key=False)
        message = _message(err, tags)
        if (location, message) in seen:
            continue
        seen.add((location, message))
        found.append(((location.line, location.column), message, Diagnostic(message, location)))
    found.sort(key=lambda item: (item[0], item[1]))
    return [d for _, _, d in found]


def _locate(source: Any, path: tuple[str | int, ...], *, key: bool) -> Location:
    try:
        if key and path:
            return source.locate_key(path)
        return source.locate(path)
    except Exception:  # a path the source cannot place: fall back to the file
        return Location(str(source.path))


def validate_document(source: Any) -> Document:
    """Validate ``source.data`` (a :class:`linkc.source.SourceDocument`) as format v1.

    Raises :class:`SchemaError` carrying one diagnostic per problem, in file order.
    """
    data = source.data
    if not isinstance(data, dict):
        raise SchemaError("a linkc model must be a mapping with a 'linkc: 1' key",
                          _locate(source, (), key=False))
    try:
        return Document.model_validate(data)
    except ValidationError as error:
        raise SchemaError(diagnostics=diagnostics_from(error, source)) from None
    except RecursionError:
        raise SchemaError("document nested too deeply", Location(str(source.path))) from None


def validate_keeping_expect(source: Any) -> tuple[Document, list[Diagnostic]]:
    """:func:`validate_document`, except that problems inside the ``expect:`` block alone
    (a misspelt key, a value of the wrong type) do not stop it: the entries with a problem
    are left out, the rest of the block is kept, and the problems are returned (``linkc
    check`` reports them with the expectations that can still be compared)."""
    data = source.data
    if not isinstance(data, dict) or not isinstance(data.get("expect"), dict):
        return validate_document(source), []
    try:
        return Document.model_validate(data), []
    except ValidationError as error:
        locs = [tuple(e["loc"]) for e in error.errors()]
        problems = diagnostics_from(error, source)
        if any(len(loc) < 2 or loc[0] != "expect" for loc in locs):
            raise SchemaError(diagnostics=problems) from None
    except RecursionError:
        raise SchemaError("document nested too deeply", Location(str(source.path))) from None
    bad = {loc[1] for loc in locs}
    kept = {k: v for k, v in data["expect"].items() if k not in bad}
    try:
        return Document.model_validate({**data, "expect": kept}), problems
    except ValidationError:  # pragma: no cover - the other keys validated before
        raise SchemaError(diagnostics=problems) from None


"""Scalar and small compound types of format v1 (expressions, names, vectors, matrices).

Every type validates strictly (no coercion of ``"3"`` to 3 or of ``1`` to ``true``) and
fails with a plain message. Expressions stay strings or numbers here; the resolver parses
them with :mod:`linkc.expr`.
"""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, PlainValidator, WithJsonSchema
from pydantic_core import PydanticCustomError

from linkc.errors import quote

IDENTIFIER_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
LINK_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")
MAX_NAME_LENGTH = 100

#: JSON Schema pieces shared by the generated schema
EXPR_SCHEMA: dict[str, Any] = {
    "type": ["number", "string"],
    "description": "A number or an expression such as \"l1/2\", \"30deg\" or \"-pi/2\".",
}
IDENTIFIER_SCHEMA: dict[str, Any] = {
    "type": "string",
    "pattern": r"^[A-Za-z_][A-Za-z0-9_]*$",
    "maxLength": MAX_NAME_LENGTH,
    "description": "A name: letters, digits and _, starting with a letter or _, no '__'.",
}
LINK_NAME_SCHEMA: dict[str, Any] = {
    "type": "string",
    "pattern": r"^[A-Za-z_][A-Za-z0-9_.\-]*$",
    "maxLength": MAX_NAME_LENGTH,
    "description": "A link or pair name: letters, digits, _ . and -, starting with a letter or _.",
}


def _check_expr(value: Any) -> str | int | float:
    """Accept a string, integer or float (not a bool) as an expression."""
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        raise PydanticCustomError("expr", "expected a number or an expression string")
    if isinstance(value, str) and not value.strip():
        raise PydanticCustomError("expr", "expected a number or an expression, got an empty string")
    return value


def _check_identifier(value: Any) -> str:
    """Accept a name usable in expressions (parameter, variable)."""
    if not isinstance(value, str):
        raise PydanticCustomError("identifier", "expected a name (a string)")
    if len(value) > MAX_NAME_LENGTH:
        raise PydanticCustomError("identifier", "name longer than {n} characters", {"n": 100})
    if not IDENTIFIER_RE.fullmatch(value) or "__" in value:
        raise PydanticCustomError(
            "identifier",
            "{name} is not a valid name (letters, digits and _, starting with a letter or _,"
            " without '__')",
            {"name": quote(value)},
        )
    return value


def _check_link_name(value: Any) -> str:
    """Accept a link or pair name."""
    if not isinstance(value, str):
        raise PydanticCustomError("link_name", "expected a name (a string)")
    if len(value) > MAX_NAME_LENGTH or not LINK_NAME_RE.fullmatch(value):
        raise PydanticCustomError(
            "link_name",
            "{name} is not a valid name (letters, digits, _ . and -, starting with a letter or _)",
            {"name": quote(value, 60)},
        )
    return value


def _check_color_name(value: Any) -> str:
    """Accept a CSS/X11 colour name (any case) or ``#rrggbb``."""
    import difflib

    from linkc.colors import CSS_COLORS, HEX_COLOR_RE

    if not isinstance(value, str):
        raise PydanticCustomError("color", "expected a colour name, #rrggbb or [r, g, b]")
    if HEX_COLOR_RE.fullmatch(value) or value.lower() in CSS_COLORS:
        return value
    match = difflib.get_close_matches(value.lower()[:40], list(CSS_COLORS), n=1)
    hint = f"; did you mean {match[0]!r}?" if match else " (a CSS colour name or #rrggbb)"
    raise PydanticCustomError("color", "unknown colour {name}" + hint, {"name": quote(value, 40)})


def _check_joint_type(value: Any) -> str:
    """Accept the name of a registered joint type or alias (:mod:`linkc.joint_types`)."""
    from linkc import joint_types

    choices = joint_types.names()
    if isinstance(value, str) and value in choices:
        return value
    raise PydanticCustomError("literal_error", "Input should be {expected}",
                              {"expected": " or ".join(repr(c) for c in choices)})


class _JointTypeJsonSchema:
    """The JSON Schema of a joint type name, read from the registry when the schema is
    generated (so it lists exactly the registered types)."""

    def __get_pydantic_json_schema__(self, core: Any, handler: Any) -> dict[str, Any]:
        from linkc import joint_types

        return {"type": "string", "enum": list(joint_types.names()),
                "description": f"Joint type ({joint_types.alias_note()})."}


def _check_vector3(value: Any) -> Any:
    if not isinstance(value, list) or len(value) != 3:
        raise PydanticCustomError("vector3", "expected a list of 3 numbers or expressions")
    return value


def _check_matrix4(value: Any) -> Any:
    if (
        not isinstance(value, list)
        or len(value) != 4
        or not all(isinstance(row, list) and len(row) == 4 for row in value)
    ):
        raise PydanticCustomError(
            "matrix4", "expected a 4x4 matrix (a list of 4 rows of 4 numbers or expressions)"
        )
    return value


def _check_pair_of_exprs(value: Any) -> Any:
    if not isinstance(value, list) or len(value) != 2:
        raise PydanticCustomError("limit", "expected a list [min, max] of 2 numbers or expressions")
    return value


Expr = Annotated[str | int | float, PlainValidator(_check_expr), WithJsonSchema(EXPR_SCHEMA)]
Identifier = Annotated[str, PlainValidator(_check_identifier), WithJsonSchema(IDENTIFIER_SCHEMA)]
LinkName = Annotated[str, PlainValidator(_check_link_name), WithJsonSchema(LINK_NAME_SCHEMA)]
COLOR_NAME_SCHEMA: dict[str, Any] = {
    "type": "string",
    "description": "A CSS/X11 colour name (e.g. yellow) or #rrggbb.",
    "anyOf": [{"pattern": "^#[0-9A-Fa-f]{6}$"}, {"pattern": "^[A-Za-z]+$"}],
}
ColorName = Annotated[str, PlainValidator(_check_color_name), WithJsonSchema(COLOR_NAME_SCHEMA)]
JointTypeName = Annotated[str, PlainValidator(_check_joint_type), _JointTypeJsonSchema()]
Vector3 = Annotated[
    list[Expr],
    BeforeValidator(_check_vector3),
    Field(min_length=3, max_length=3, description="A vector [x, y, z] of numbers or expressions."),
]
Matrix4 = Annotated[
    list[Annotated[list[Expr], Field(min_length=4, max_length=4)]],
    BeforeValidator(_check_matrix4),
    Field(min_length=4, max_length=4, description="A 4x4 homogeneous matrix, row by row."),
]
Limit = Annotated[
    list[Expr],
    BeforeValidator(_check_pair_of_exprs),
    Field(min_length=2, max_length=2, description="[min, max] of a joint variable."),
]

"""Angles written where a length belongs (``l1: 2deg`` used in a ``translate:``).

linkc's only units are ``deg`` and ``rad``; lengths are plain numbers in the model's length
unit. An expression whose value is an angle by its writing (a unit suffix, or an angle
parameter, not cancelled by a product with a length or taken inside ``sin``) is a mistake
in a length slot. The analysis is syntactic: a name of unknown kind makes a product
"unknown" (``r*30deg`` is an arc length, fine).
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from lark import Token

from linkc.expr import syntax_tree

NUMBER, ANGLE, OTHER = "number", "angle", "other"
#: functions whose value is a plain number for a number or angle argument
_PLAIN = frozenset({"sin", "cos", "tan", "sqrt", "exp", "log"})
#: functions whose value has their arguments' kind
_SAME = frozenset({"abs", "min", "max"})


def angle_at(text: Any, angles: Collection[str]) -> int | None:
    """0-based index in ``text`` of the unit suffix (or angle name) that makes the value of
    ``text`` an angle, or None (a number, a length, an unknown kind, or not text).
    ``angles``: names whose values are angles."""
    tree = syntax_tree(text) if isinstance(text, str) else None
    if tree is None:
        return None
    kind, where = _kind(tree, angles)
    return where if kind == ANGLE else None


def _kind(tree: Any, angles: Collection[str]) -> tuple[str, int | None]:
    """(kind, index of the angle's unit) of a parse tree, by a post-order walk without
    recursion (chains of ``+`` may be long)."""
    results: dict[int, tuple[str, int | None]] = {}
    stack: list[tuple[Any, bool]] = [(tree, False)]
    while stack:
        node, done = stack.pop()
        if isinstance(node, Token) or node is None:
            continue
        children = [c for c in node.children if c is not None and not isinstance(c, Token)]
        if not done:
            stack.append((node, True))
            stack.extend((c, False) for c in children)
            continue
        results[id(node)] = _combine(node, [results.pop(id(c)) for c in children], angles)
    return results[id(tree)]


def _combine(node: Any, kids: list[tuple[str, int | None]],
             angles: Collection[str]) -> tuple[str, int | None]:
    rule = node.data
    tokens = [c for c in node.children if isinstance(c, Token)]
    if rule in ("number_unit", "group_unit"):
        unit = tokens[-1]
        return ANGLE, unit.start_pos
    if rule == "name":
        token = tokens[0]
        return (ANGLE, token.start_pos) if str(token) in angles else (OTHER, None)
    if rule in ("number", "pi"):
        return NUMBER, None
    if rule in ("group", "neg", "pos", "args"):
        return _sum(kids) if rule == "args" else kids[0]
    if rule in ("add", "sub"):
        return _sum(kids)
    if rule in ("mul", "div"):
        if any(k == OTHER for k, _ in kids):
            return OTHER, None
        count = sum(k == ANGLE for k, _ in kids)
        first = next((w for k, w in kids if k == ANGLE), None)
        return (ANGLE, first) if count % 2 else (NUMBER, None)
    if rule == "call":
        name = str(tokens[0])
        inner = kids[0] if kids else (NUMBER, None)
        if name in _SAME:
            return inner
        if name in _PLAIN:
            return (OTHER, None) if inner[0] == OTHER else (NUMBER, None)
        return OTHER, None
    return (NUMBER, None) if all(k == NUMBER for k, _ in kids) else (OTHER, None)


def _sum(kids: list[tuple[str, int | None]]) -> tuple[str, int | None]:
    """Terms (or arguments): an angle if any term is one, else unknown if any is."""
    for kind, where in kids:
        if kind == ANGLE:
            return kind, where
    return (OTHER, None) if any(k == OTHER for k, _ in kids) else (NUMBER, None)

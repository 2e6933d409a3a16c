"""Homogeneous 4x4 transforms as sympy matrices, and the transforms of format v1.

All matrices map coordinates of the moved frame to the reference frame
(``T_ref_frame``); angles in radians, lengths in model units.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from linkc.expr import as_expr

if TYPE_CHECKING:
    import sympy

#: parses one scalar entry (a number or an expression string) found at a document path
ValueParser = Callable[[Any, tuple[str | int, ...]], "sympy.Expr"]

AXES: dict[str, tuple[int, int, int]] = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def identity() -> sympy.ImmutableMatrix:
    """The 4x4 identity."""
    import sympy

    return sympy.ImmutableMatrix(sympy.eye(4))


def homogeneous(rotation3: Any, offset: Sequence[Any]) -> sympy.ImmutableMatrix:
    """[[R, t], [0, 1]] from a 3x3 rotation ``rotation3`` and a 3-vector ``offset``."""
    import sympy

    m = sympy.eye(4)
    m[:3, :3] = sympy.Matrix(rotation3)
    for i in range(3):
        m[i, 3] = as_expr(offset[i]) if isinstance(offset[i], int | float) else offset[i]
    return sympy.ImmutableMatrix(m)


def _axis_vector(axis: str | Sequence[Any]) -> sympy.Matrix:
    import sympy

    if isinstance(axis, str):
        return sympy.Matrix(AXES[axis])
    return _normalized(sympy.Matrix([sympy.S(c) for c in axis]))


def _normalized(v: sympy.Matrix) -> sympy.Matrix:
    """``v / |v|``; ``v`` itself when |v|^2 expands to exactly 1 (``[cos(15deg),
    sin(15deg), 0]``: no division by a square root that is one)."""
    import sympy

    norm2 = sum(c**2 for c in v)
    if sympy.expand(norm2) == 1:
        return v
    return v / sympy.sqrt(norm2)


def rotation3(axis: str | Sequence[Any], angle: Any) -> sympy.Matrix:
    """3x3 rotation by ``angle`` (radians) about ``axis`` ('x', 'y', 'z' or a vector)."""
    import sympy

    angle = sympy.S(angle)
    c, s = sympy.cos(angle), sympy.sin(angle)
    if isinstance(axis, str):
        if axis == "x":
            return sympy.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
        if axis == "y":
            return sympy.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        return sympy.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    k = _axis_vector(axis)
    kx, ky, kz = k
    cross = sympy.Matrix([[0, -kz, ky], [kz, 0, -kx], [-ky, kx, 0]])
    return sympy.eye(3) * c + (1 - c) * (k * k.T) + s * cross


def rotation(axis: str | Sequence[Any], angle: Any) -> sympy.ImmutableMatrix:
    """4x4 rotation by ``angle`` (radians) about ``axis`` through the origin."""
    return homogeneous(rotation3(axis, angle), (0, 0, 0))


def translation(v: Sequence[Any]) -> sympy.ImmutableMatrix:
    """4x4 translation by the 3-vector ``v``."""
    import sympy

    return homogeneous(sympy.eye(3), [sympy.S(c) for c in v])


def from_origin_z(origin: Sequence[Any], z: Sequence[Any]) -> sympy.ImmutableMatrix:
    """MakeHomogenousMatrix[o, z]: frame at ``origin`` whose z-axis is ``z/|z|``.

    x-axis = normalize(e_z x z), or e_x when z is parallel to e_z; y = z x x.
    ``{origin: [2, 0, 0], z: [1, 1, 0]}`` gives x = (-1, 1, 0)/sqrt(2), y = e_z.
    """
    import sympy

    zv = _normalized(sympy.Matrix([sympy.S(c) for c in z]))
    ez = sympy.Matrix([0, 0, 1])
    cross = ez.cross(zv)
    if all(sympy.simplify(c) == 0 for c in cross):
        xv = sympy.Matrix([1, 0, 0])
    else:
        xv = cross / sympy.sqrt(sum(c**2 for c in cross))
    xv = xv.applyfunc(sympy.simplify)
    yv = zv.cross(xv).applyfunc(sympy.simplify)
    r = sympy.Matrix.hstack(xv, yv, zv)
    return homogeneous(r, [sympy.S(c) for c in origin])


def _step_matrix(step: Any, parse: ValueParser, path: tuple[str | int, ...]) -> Any:
    import sympy

    if step.matrix is not None:
        rows = [
            [parse(v, (*path, "matrix", i, j)) for j, v in enumerate(row)]
            for i, row in enumerate(step.matrix)
        ]
        return sympy.ImmutableMatrix(rows)
    if step.origin is not None and step.z is not None:
        o = [parse(v, (*path, "origin", i)) for i, v in enumerate(step.origin)]
        z = [parse(v, (*path, "z", i)) for i, v in enumerate(step.z)]
        return from_origin_z(o, z)
    r = sympy.eye(3)
    t: list[Any] = [sympy.S.Zero] * 3
    if step.rotate is not None:
        axis = step.rotate.axis
        if not isinstance(axis, str):
            axis = [parse(v, (*path, "rotate", "axis", i)) for i, v in enumerate(axis)]
        r = rotation3(axis, parse(step.rotate.angle, (*path, "rotate", "angle")))
    if step.translate is not None:
        t = [parse(v, (*path, "translate", i)) for i, v in enumerate(step.translate)]
    return homogeneous(r, t)


def _numbers_only(value: Any, path: tuple[str | int, ...]) -> Any:
    import sympy

    from linkc.errors import Location
    from linkc.expr import parse_expression

    del path
    return sympy.S(parse_expression(value, Location()))


def transform_matrix(
    spec: Any, parse: ValueParser | None = None, path: tuple[str | int, ...] = ()
) -> sympy.ImmutableMatrix:
    """The 4x4 matrix of a format v1 transform (a step or a list composed left to right).

    ``parse`` turns each scalar entry (given with its document path below ``path``) into
    sympy; by default entries are parsed with :func:`linkc.expr.parse_expression`.
    ``None`` gives the identity.
    """
    import sympy

    parse = parse or _numbers_only
    if spec is None:
        return identity()
    if isinstance(spec, list):
        from linkc.budgets import EXPRESSION_NODES, tree_size

        m = sympy.eye(4)
        for i, step in enumerate(spec):
            m = m * _step_matrix(step, parse, (*path, i))
            # composing steps can grow the entries geometrically (issue 15): stop in time
            largest = max(tree_size(e) for e in m)
            if largest > EXPRESSION_NODES.value:
                raise ValueError(EXPRESSION_NODES.exceeded(
                    largest, f"composing {i + 1} steps gives entries that are too large"))
        return sympy.ImmutableMatrix(m)
    return sympy.ImmutableMatrix(_step_matrix(spec, parse, path))


def rigid_inverse(m: Any) -> sympy.ImmutableMatrix:
    """Inverse of a rigid homogeneous transform: [[R^T, -R^T t], [0, 1]]."""
    import sympy

    m = sympy.Matrix(m)
    r = m[:3, :3]
    t = m[:3, 3]
    return homogeneous(r.T, list(-(r.T * t)))

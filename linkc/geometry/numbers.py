"""Numbers, vectors and transforms of geometry items, evaluated from parameter values.

Expressions arrive parsed (sympy, from the resolver) and are evaluated by
:func:`linkc.expr.evaluate`; plain numbers are taken as they are. Every failure is a
located :class:`~linkc.errors.LinkcError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from linkc.errors import ExpressionError, LinkcError, Location, SchemaError, SemanticError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy import ndarray


def evaluate_number(
    value: Any, values: Mapping[str, float], location: Location, what: str = "value"
) -> float:
    """The finite float of ``value``: a number or a parsed (sympy) expression of
    ``values``. Text is never parsed here: the resolver parses every expression."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        raise SchemaError(f"{what} must be a number or an expression, got {value!r}", location)
    if isinstance(value, int | float):
        result = float(value)
    elif getattr(value, "is_Atom", None) is not None:  # a sympy expression
        from linkc.expr import evaluate

        try:
            result = float(evaluate(value, values, location))
        except LinkcError:
            raise
        except (TypeError, ValueError, ArithmeticError) as exc:
            raise ExpressionError(f"cannot evaluate {what}: {exc}", location) from exc
    else:
        raise SchemaError(f"{what} must be a number or an expression, got {value!r}", location)
    if not math.isfinite(result):
        raise ExpressionError(f"{what} is not a finite number", location)
    return result


def evaluate_vector(
    value: Any,
    values: Mapping[str, float],
    location: Location,
    what: str = "vector",
    sizes: tuple[int, ...] = (3,),
) -> list[float]:
    """A list of floats of one of the lengths in ``sizes``, each element evaluated."""
    if not isinstance(value, list | tuple) or len(value) not in sizes:
        want = " or ".join(str(n) for n in sizes)
        raise SchemaError(f"{what} must be a list of {want} numbers, got {value!r}", location)
    return [evaluate_number(v, values, location, what) for v in value]


def evaluate_points(
    value: Any, values: Mapping[str, float], location: Location, what: str, minimum: int
) -> ndarray:
    """(K, 3) points from a list of [x, y, z] (or [x, y], z = 0), K >= ``minimum``."""
    import numpy as np

    if not isinstance(value, list | tuple) or len(value) < minimum:
        raise SchemaError(f"{what} must be a list of at least {minimum} points", location)
    rows = []
    for point in value:
        xyz = evaluate_vector(point, values, location, f"{what} point", (2, 3))
        rows.append(xyz + [0.0] * (3 - len(xyz)))
    return np.asarray(rows, dtype=float)


def rotation_matrix(axis: list[float], angle: float) -> ndarray:
    """The 3x3 rotation by ``angle`` radians about ``axis`` (need not be unit length)."""
    import numpy as np

    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    x, y, z = a
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array(
        [
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
        ]
    )


def frame_from_z(origin: list[float], z_axis: list[float], location: Location) -> ndarray:
    """MakeHomogenousMatrix[o, z]: z = v/|v|, x = normalize(e_z x z) (e_x if parallel)."""
    import numpy as np

    z = np.asarray(z_axis, dtype=float)
    norm = float(np.linalg.norm(z))
    if norm < 1e-12:
        raise SemanticError("z axis must not be the zero vector", location)
    z = z / norm
    x = np.cross([0.0, 0.0, 1.0], z)
    if np.linalg.norm(x) < 1e-12:
        x = np.array([1.0, 0.0, 0.0])
    else:
        x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, origin
    return m


_AXES = {"x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 0.0], "z": [0.0, 0.0, 1.0]}
_SINGLE_KEYS = {"translate", "rotate", "origin", "z", "matrix"}


def evaluate_transform(spec: Any, values: Mapping[str, float], location: Location) -> ndarray:
    """The 4x4 homogeneous matrix of a transform (DESIGN.md section 3, "Transforms").

    Forms: ``{translate}``, ``{rotate: {axis, angle}}``, both (rotation then translation in
    one matrix), ``{origin, z}``, ``{matrix: 4x4}``, or a list of these composed left to
    right (``T = T1 @ T2 @ ...``).
    """
    import numpy as np

    if isinstance(spec, list | tuple):
        result = np.eye(4)
        for part in spec:
            result = result @ evaluate_transform(part, values, location)
        return result
    if not isinstance(spec, Mapping):
        raise SchemaError(f"a transform must be a mapping or a list, got {spec!r}", location)
    keys = set(spec)
    unknown = sorted(str(k) for k in keys - _SINGLE_KEYS)
    if unknown:
        raise SchemaError(f"unknown transform key {unknown[0]!r}", location)
    if not keys:
        return np.eye(4)
    if "matrix" in keys:
        if len(keys) > 1:
            raise SchemaError("'matrix' cannot be combined with other transform keys", location)
        return _matrix(spec["matrix"], values, location)
    if keys & {"origin", "z"}:
        if keys & {"translate", "rotate"}:
            raise SchemaError("'origin'/'z' cannot be combined with translate/rotate", location)
        if "z" not in keys:
            raise SchemaError("'origin' needs a 'z' axis", location)
        origin = evaluate_vector(spec.get("origin", [0, 0, 0]), values, location, "origin")
        z_axis = evaluate_vector(spec["z"], values, location, "z axis")
        return frame_from_z(origin, z_axis, location)
    m = np.eye(4)
    if "rotate" in keys:
        m[:3, :3] = _rotation(spec["rotate"], values, location)
    if "translate" in keys:
        m[:3, 3] = evaluate_vector(spec["translate"], values, location, "translate")
    return m


def _rotation(spec: Any, values: Mapping[str, float], location: Location) -> ndarray:
    import numpy as np

    if not isinstance(spec, Mapping) or set(spec) != {"axis", "angle"}:
        raise SchemaError("rotate must be a mapping with exactly 'axis' and 'angle'", location)
    axis_spec = spec["axis"]
    if isinstance(axis_spec, str):
        if axis_spec.strip().lower() not in _AXES:
            raise SchemaError(f"rotation axis must be x, y, z or [x, y, z], got {axis_spec!r}",
                              location)
        axis = _AXES[axis_spec.strip().lower()]
    else:
        axis = evaluate_vector(axis_spec, values, location, "rotation axis")
        if float(np.linalg.norm(axis)) < 1e-12:
            raise SemanticError("rotation axis must not be the zero vector", location)
    angle = evaluate_number(spec["angle"], values, location, "rotation angle")
    return rotation_matrix(axis, angle)


def _matrix(spec: Any, values: Mapping[str, float], location: Location) -> ndarray:
    import numpy as np

    if not isinstance(spec, list | tuple) or len(spec) != 4:
        raise SchemaError("matrix must be a list of 4 rows of 4 numbers", location)
    m = np.array([evaluate_vector(row, values, location, "matrix row", (4,)) for row in spec])
    if np.abs(m[3] - [0.0, 0.0, 0.0, 1.0]).max() > 1e-9:
        raise SemanticError("the last row of a matrix must be [0, 0, 0, 1]", location)
    return m

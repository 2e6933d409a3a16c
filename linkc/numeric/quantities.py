"""Selections of quantities on a kinematic analysis: the columns of tables and plots.

A :class:`Quantity` names a vector quantity of :func:`~linkc.numeric.rates.frame_records`
(``linear_velocity``, ``angular_acceleration``, ... and a component) or a time derivative of
a joint variable; :func:`quantity_columns` checks a selection against an analysis and gives
each its label and unit, :meth:`Column.value` reads it from one frame record.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from linkc.compiler.model import Linkage
from linkc.errors import ArgumentError
from linkc.numeric import rates

#: Components of a vector quantity.
COMPONENTS = ("x", "y", "z", "magnitude")


@dataclass(frozen=True)
class Quantity:
    """A vector quantity ``name`` (e.g. ``"angular_velocity"``) and its ``component``
    (x, y, z or magnitude), or, when ``derivative >= 1``, that time derivative of the joint
    variable ``name``. ``text`` is how it was written (for messages; default: the name)."""

    name: str
    component: str = "magnitude"
    derivative: int = 0
    text: str = ""

    @property
    def spelling(self) -> str:
        return self.text or self.name + "'" * self.derivative


@dataclass(frozen=True)
class Column:
    """A checked quantity with its ``label`` and ``unit`` (e.g. ``"rad/s"``)."""

    quantity: Quantity
    label: str
    unit: str

    def value(self, record: Mapping[str, Any]) -> float:
        """The quantity in one frame record (a NaN component of a vector reads 0)."""
        q = self.quantity
        if q.derivative:
            if q.derivative == 1:
                return record["rates"][q.name]
            return record["variable_derivatives"][str(q.derivative)][q.name]
        if q.component == "magnitude":
            return record[f"{q.name}_magnitude"]
        value = record[q.name]["xyz".index(q.component)]
        return 0.0 if math.isnan(value) else value


def default_quantities(order: int) -> list[Quantity]:
    """Linear and angular velocity magnitudes, and those of the highest derivative from
    ``order`` 2."""
    names = [f"linear_{rates.order_name(1)}", f"angular_{rates.order_name(1)}"]
    if order >= 2:
        names += [f"linear_{rates.order_name(order)}", f"angular_{rates.order_name(order)}"]
    return [Quantity(n) for n in names]


def quantity_columns(linkage: Linkage, result: rates.Kinematics,
                     quantities: Sequence[Quantity] | None = None) -> list[Column]:
    """Label and unit of every selected quantity (default: :func:`default_quantities`),
    checked against ``result``: ArgumentErrors name ``quantities`` and the quantity."""
    names = rates.vector_quantities(result.order)
    out = []
    for q in quantities or default_quantities(result.order):
        if q.derivative:
            out.append(_variable_column(linkage, result, q))
            continue
        if q.name not in names:
            _refuse_unknown(result, q, names)
        if q.component not in COMPONENTS:
            raise ArgumentError(f"`quantities` {q.spelling!r}: component must be x, y, z or "
                                "magnitude")
        label = q.name.replace("_", " ") + (
            f" {q.component}" if q.component != "magnitude" else " |.|")
        out.append(Column(q, label, rates.quantity_unit(q.name, linkage.length_unit)))
    return out


def _refuse_unknown(result: rates.Kinematics, q: Quantity, names: Sequence[str]) -> None:
    """The ArgumentError for a vector quantity ``q`` not in ``names``: a higher order's
    quantity names the order it needs, a joint variable its rate's spelling."""
    for k in range(result.order + 1, 8):
        if q.name in rates.vector_quantities(k):
            raise ArgumentError(f"`quantities` {q.spelling!r} needs `order` {k}")
    if q.name in result.variables:
        raise ArgumentError(f"`quantities` {q.spelling!r} is a joint variable: its time "
                            f"derivatives are written {q.name}', {q.name}'', ...")
    close = difflib.get_close_matches(q.name, names, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ArgumentError(f"`quantities` {q.spelling!r}: unknown quantity (with `order` "
                        f"{result.order}: {', '.join(names)}){hint}")


def _variable_column(linkage: Linkage, result: rates.Kinematics, q: Quantity) -> Column:
    """The column of a joint variable's ``q.derivative``-th time derivative."""
    if q.name not in result.variables:
        raise ArgumentError(f"`quantities` {q.spelling!r}: {q.name!r} is not a joint variable")
    if q.derivative > result.order:
        raise ArgumentError(f"`quantities` {q.spelling!r} needs `order` {q.derivative}")
    i = linkage.index.get(q.name)
    angle = i is None or linkage.coordinate_kinds[i] == "R"
    unit = ("rad" if angle else linkage.length_unit) + (
        "/s" if q.derivative == 1 else f"/s^{q.derivative}")
    return Column(q, q.name + "'" * q.derivative, unit)

"""Lengths on the command line: a translational joint variable's value written as an angle
(``--set x=13deg``) is a usage error, as ``l1: 2deg`` used as a length is in a model file."""

from __future__ import annotations

from collections.abc import Collection
from typing import TYPE_CHECKING

from linkc.errors import LinkcError, Location, UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage


def length_variables(linkage: Linkage) -> frozenset[str]:
    """The joint variables of ``linkage`` that are lengths (translational freedoms)."""
    return frozenset(c for c, kind in zip(linkage.coordinates, linkage.coordinate_kinds,
                                          strict=True) if kind == "T")


#: how the messages name a length variable and a length parameter
VARIABLE = "is a translation (a length)"
PARAMETER = "is used as a length in the model"


def length_parameters(linkage: Linkage) -> frozenset[str]:
    """The simple parameters of ``linkage`` that its model uses as lengths."""
    return frozenset(getattr(linkage.resolved, "length_parameters", ()))


def check_length_text(name: str, text: str, lengths: Collection[str], what: str,
                      where: Location, role: str = VARIABLE,
                      error: type[LinkcError] = UsageError) -> None:
    """An ``error`` (a usage error of an option; a file's cell: a ``SourceError``) when
    ``name`` is a length (in ``lengths``) and ``text`` is an angle by its writing
    (``13deg``): lengths are plain numbers in the model's length unit."""
    if name not in lengths:
        return
    from linkc.literals import literal_unit

    unit = literal_unit(text)
    if unit is None:
        from linkc.compiler.units import angle_at

        angle = angle_at(text, ())
    else:
        angle = 0 if unit else None
    if angle is not None:
        raise error(f"{what} {name}: {name!r} {role}, but "
                         f"{text.strip()!r} is an angle: lengths are plain numbers in the model's "
                         "length unit, without deg or rad", where)

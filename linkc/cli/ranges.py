"""Range grammars of the command line: ``VAR=A..B`` (``--drive``), ``A..B`` (``--time``) and
``NAME=A..B[:N]`` / ``NAME=EXPR`` (``sweep --param``). A unit written on one end only is
refused (``60..300deg`` would run from 60 radians to 300 degrees).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import TYPE_CHECKING, Any

from linkc.cli.grammar import evaluate_text, is_variable_name
from linkc.cli.lengths import PARAMETER, check_length_text
from linkc.errors import Location, UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.numeric.frames import Drive


def parse_range(text: str, offset: int, file: str, values: Mapping[str, float]
           ) -> tuple[float, float] | None:
    """``"A..B"`` -> (A, B) (None when it is not A..B); ``offset``: column of A - 1."""
    lo, dots, hi = text.partition("..")
    if not dots or not lo.strip() or not hi.strip():
        return None
    start = evaluate_text(lo, values, Location(file, 1, offset + 1))
    end = evaluate_text(hi, values, Location(file, 1, offset + len(lo) + 3))
    _check_range_units(lo, hi, start, end, file)
    return start, end


def _check_range_units(lo: str, hi: str, start: float, end: float, file: str) -> None:
    """A range whose unit is written on one end only (``60..300deg``: 60 radians to 300
    degrees) is refused: almost surely both ends were meant in the unit written (a bare 0 is
    the same in both units)."""
    from linkc.literals import literal_unit

    for bare, value, other in ((lo, start, hi), (hi, end, lo)):
        if literal_unit(other) == "deg" and literal_unit(bare) == "" and value != 0.0:
            raise UsageError(f"{file.strip('<>')}: {lo.strip()}..{hi.strip()} has a unit on one "
                             f"end only ({bare.strip()} would be radians); write "
                             f"{_with_unit(lo)}..{_with_unit(hi)}")


def _with_unit(text: str) -> str:
    from linkc.literals import literal_unit

    return text.strip() if literal_unit(text) else f"{text.strip()}deg"


def parse_drive(text: str, values: Mapping[str, float],
                lengths: Collection[str] = ()) -> Drive:
    """``"theta1=0..360deg"`` -> Drive("theta1", 0.0, 6.2832); an end written as an angle
    for a variable in ``lengths`` (a translation) is a usage error."""
    from linkc.numeric.frames import Drive

    name, sep, rng = text.partition("=")
    name = name.strip()
    lo, dots, hi = rng.partition("..")
    if not sep or not is_variable_name(name) or not dots or not lo.strip() or not hi.strip():
        raise UsageError(f"--drive expects VAR=A..B (for example theta1=0..360deg), "
                         f"got {text!r}")
    for k, end_text in enumerate((lo, hi)):
        column = len(name) + 2 + (len(lo) + 2 if k else 0)
        check_length_text(name, end_text, lengths, "--drive",
                          Location(f"<--drive {name}>", 1, column))
    start, end = parse_range(rng, len(name) + 1, f"<--drive {name}>", values)  # type: ignore[misc]
    return Drive(name, start, end)


def parse_time_range(text: str, values: Mapping[str, float]) -> tuple[float, float]:
    """``--time "0..1"`` -> (0.0, 1.0) seconds."""
    got = parse_range(text, 0, "<--time>", values)
    if got is None:
        raise UsageError(f"--time expects A..B (seconds, for example 0..1), got {text!r}")
    return got


def parse_sweep_param(text: str, values: Mapping[str, float],
                      lengths: Collection[str] = ()) -> tuple[str, Any]:
    """``sweep --param``: ``NAME=A..B:N`` (a grid axis of N values) -> (NAME, Axis),
    ``NAME=A..B`` (an interval to sample) -> (NAME, Axis with count 0), ``NAME=EXPR`` (a
    fixed value) -> (NAME, float); an angle for a parameter in ``lengths`` is refused."""
    from linkc.design.space import Axis

    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name or not rest.strip():
        raise UsageError(f"--param expects NAME=A..B:N, NAME=A..B or NAME=EXPR, got {text!r}")
    where = Location(f"<--param {name}>", 1, len(name) + 2)
    for end in (rest.rpartition(":")[0] if ":" in rest else rest).split(".."):  # A..B:N
        check_length_text(name, end, lengths, "--param", where, role=PARAMETER)
    if ".." not in rest:
        return name, evaluate_text(rest, values, where)
    body, colon, count_text = rest.rpartition(":")
    if not colon:
        body, count_text = rest, ""
    count = 0
    if count_text.strip():
        try:
            count = int(count_text.strip())
        except ValueError:
            raise UsageError(f"--param {name}: the number of values after ':' must be a "
                             f"whole number, got {count_text.strip()!r}") from None
        if count < 1:
            raise UsageError(f"--param {name}: the number of values must be at least 1, "
                             f"got {count}")
    got = parse_range(body, len(name) + 1, f"<--param {name}>", values)
    if got is None:
        raise UsageError(f"--param expects NAME=A..B:N (for example l1=2..8:13), got {text!r}")
    return name, Axis(name, got[0], got[1], count)


def check_fixed_params(items: list[str], values: Mapping[str, float]) -> None:
    """``sweep --param NAME=EXPR`` is evaluated once, at the model's values: refuse an EXPR
    naming a parameter that another ``--param`` sweeps or fixes (``d=a+4`` with ``a``
    swept would silently keep d at the model's a + 4 in every design)."""
    from linkc.expr import free_names, parse_expression

    given = {t.partition("=")[0].strip() for t in items}
    for text in items:
        name, _, rest = text.partition("=")
        name = name.strip()
        if ".." in rest:
            continue
        where = Location(f"<--param {name}>", 1, len(name) + 2)
        used = sorted(free_names(parse_expression(rest, where)) & (given - {name}))
        if used:
            raise UsageError(
                f"--param {text.strip()}: {used[0]!r} is given by --param too, but a fixed "
                f"--param is evaluated once, at the model's {used[0]} = "
                f"{values[used[0]]:g}; make {name} a derived: parameter of the model to "
                "follow each design")

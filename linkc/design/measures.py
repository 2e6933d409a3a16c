"""What a sweep measures of each design, and the table columns each measure fills.

Grammar of one measure (the text of ``--measure``):

- ``assembles``: 1 where the design assembles on the model's branch at its drive values;
- ``mobility``: coordinates less the rank of the full closure Jacobian at that pose;
- ``full_rotation:VAR``: 1 where the driving variable VAR turns a full 360 deg from its
  drive value without locking (the motion solver's continuation, not a formula);
- ``dead_points:VAR``: the number of dead points of a turn of VAR either way from its
  drive value, and ``:min`` / ``:max``, VAR's values there (the ends of its feasible range);
- ``range:VAR``: ``:min`` / ``:max`` of a variable over the motion;
- ``trace:LINK:x,y,z``: bounding box (``:xmin`` ... ``:zmax``) and ``:length`` of the path
  of a point of a link over the motion (x, y, z may be expressions of the parameters);
- ``transmission:PAIR``: ``:min`` / ``:max`` over the motion of the angle between the two
  links at a pair, each link drawn from the pair's joint to its next joint;
- anything else: an expression of the parameters and of aggregates over the motion's frames
  ``min(E)``, ``max(E)``, ``mean(E)``, ``first(E)``, ``last(E)`` of expressions E of the
  variables and parameters (``max(theta3) - min(theta3)``), parsed by :mod:`linkc.expr`.

Values are radians and model lengths; a measure that does not apply (the design does not
assemble, no frame of the motion was reached) is empty (NaN).
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from typing import Any

from linkc.compiler.model import Linkage
from linkc.errors import ArgumentError, Location

#: Aggregates of user measures over the motion's frames.
AGGREGATES = ("min", "max", "mean", "first", "last")
KINDS = ("assembles", "mobility", "full_rotation", "dead_points", "range", "trace",
         "transmission")


@dataclass(frozen=True)
class Measure:
    """One parsed measure: its ``kind`` (one of :data:`KINDS` or ``"expression"``), the
    ``text`` as given, its argument (a variable, pair or link name), a traced point's
    ``point`` (three sympy expressions of the parameters) and, for expressions, the
    ``outer`` sympy expression whose symbols ``aggregates`` maps to ``(aggregate, inner
    sympy expression)``."""

    kind: str
    text: str
    arg: str = ""
    point: tuple[Any, ...] = ()
    outer: Any = None
    aggregates: dict[str, tuple[str, Any]] = field(default_factory=dict)

    @property
    def columns(self) -> tuple[str, ...]:
        """The table columns of this measure, in order."""
        if self.kind in ("range", "transmission"):
            return (f"{self.text}:min", f"{self.text}:max")
        if self.kind == "dead_points":
            return (self.text, f"{self.text}:min", f"{self.text}:max")
        if self.kind == "trace":
            return tuple(f"{self.text}:{c}" for c in
                         ("xmin", "xmax", "ymin", "ymax", "zmin", "zmax", "length"))
        return (self.text,)

    @property
    def needs_motion(self) -> bool:
        return self.kind in ("range", "trace", "transmission", "expression") and (
            self.kind != "expression" or bool(self.aggregates))

    @property
    def integer(self) -> bool:
        """Columns of whole numbers (flags and counts)."""
        return self.kind in ("assembles", "mobility", "full_rotation")


def _where(text: str) -> Location:
    return Location(f"<--measure {text}>", 1, 1)


def parse_measure(text: str, linkage: Linkage) -> Measure:
    """The measure of ``text`` (see the module docstring); bad text is an ArgumentError
    (expression errors located in ``<--measure TEXT>``)."""
    from linkc.errors import ExpressionError

    try:
        return _parse_measure(text, linkage)
    except ExpressionError as error:
        raise ArgumentError(diagnostics=error.diagnostics) from None


def _parse_measure(text: str, linkage: Linkage) -> Measure:
    text = text.strip()
    if not text:
        raise ArgumentError("`measure`: empty measure")
    head, sep, rest = text.partition(":")
    head = head.strip()
    if head in ("assembles", "mobility") and not sep:
        return Measure(head, text)
    if head in ("full_rotation", "dead_points") and sep:
        return Measure(head, text, _driver(linkage, rest.strip(), text))
    if head == "range" and sep:
        return Measure(head, text, _variable(linkage, rest.strip(), text))
    if head == "transmission" and sep:
        return Measure(head, text, _pair(linkage, rest.strip(), text))
    if head == "trace" and sep:
        link, point = parse_trace_point(rest, linkage, f"--measure {text}")
        return Measure(head, text, link, point)
    if head in KINDS:
        wanted = {"assembles": "assembles", "mobility": "mobility"}.get(
            head, f"{head}:{'PAIR' if head == 'transmission' else 'VAR'}")
        if head == "trace":
            wanted = "trace:LINK:x,y,z"
        raise ArgumentError(f"`measure` {text!r}: expected {wanted}")
    return parse_expression_measure(text, linkage)


def parse_trace_point(text: str, linkage: Linkage, what: str) -> tuple[str, tuple[Any, ...]]:
    """``"LINK:x,y,z"`` -> (LINK, three sympy expressions of the parameters)."""
    from linkc.expr import free_names, parse_expression

    link, sep, rest = text.partition(":")
    link = link.strip()
    comps = [c.strip() for c in rest.split(",")]
    if not sep or not link or len(comps) != 3 or not all(comps):
        raise ArgumentError(f"`{what.split()[0].lstrip('-')}` expects LINK:x,y,z, got "
                            f"{text!r}")
    if link not in linkage.link_index:
        from linkc.numeric.motion import unknown_link

        raise ArgumentError(unknown_link(linkage, link))
    known = set(linkage.parameter_names) | set(linkage.derived)
    point = []
    for c in comps:
        expr = parse_expression(c, Location(f"<{what}>", 1, 1))
        bad = sorted(free_names(expr) - known)
        if bad:
            raise ArgumentError(f"`{what.split()[0].lstrip('-')}` {text!r}: a traced point "
                                f"may use parameters only, not {', '.join(bad)}")
        point.append(expr)
    return link, tuple(point)


def _suggest(name: str, names: list[str] | tuple[str, ...]) -> str:
    close = difflib.get_close_matches(name, names, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _driver(linkage: Linkage, name: str, text: str) -> str:
    if name not in linkage.driving_variables:
        raise ArgumentError(f"`measure` {text!r}: {name!r} is not a driving variable of "
                            f"{linkage.name} (driving variables: "
                            f"{', '.join(linkage.driving_variables) or 'none'})"
                            f"{_suggest(name, linkage.driving_variables)}")
    if linkage.coordinate_kinds[linkage.index[name]] != "R":
        raise ArgumentError(f"`measure` {text!r}: {name!r} is not an angle (a full turn "
                            "needs a rotational driving variable)")
    return name


def variable_names(linkage: Linkage) -> list[str]:
    """Every joint and implicit variable of ``linkage``."""
    names = list(linkage.variables)
    if linkage.implicit is not None:
        names += list(linkage.implicit.variables)
    return names


def _variable(linkage: Linkage, name: str, text: str) -> str:
    names = variable_names(linkage)
    if name not in names:
        raise ArgumentError(f"`measure` {text!r}: {name!r} is not a variable of "
                            f"{linkage.name}{_suggest(name, names)}")
    return name


def _pair(linkage: Linkage, name: str, text: str) -> str:
    names = [p.name for p in linkage.resolved.pairs]
    if name not in names:
        raise ArgumentError(f"`measure` {text!r}: {name!r} is not a pair of {linkage.name} "
                            f"(pairs: {', '.join(names)}){_suggest(name, names)}")
    return name


# ----------------------------------------------------------------------------- expressions
def _aggregate_calls(text: str) -> list[tuple[int, int, str, int]]:
    """``(start, end, aggregate, inner start)`` of every call of an aggregate with one
    argument at top level of ``text`` (``end`` just past its closing parenthesis)."""
    from linkc.expr import NAME_PATTERN

    out = []
    i = 0
    while i < len(text):
        m = NAME_PATTERN.match(text, i)
        if m is None:
            i += 1
            continue
        j = m.end()
        while j < len(text) and text[j] in " \t":
            j += 1
        name = m.group(0)
        if name in AGGREGATES and j < len(text) and text[j] == "(":
            depth, k, commas = 0, j, 0
            while k < len(text):
                if text[k] == "(":
                    depth += 1
                elif text[k] == ")":
                    depth -= 1
                    if depth == 0:
                        break
                elif text[k] == "," and depth == 1:
                    commas += 1
                k += 1
            if depth == 0 and commas == 0 and k < len(text):
                out.append((m.start(), k + 1, name, j + 1))
                i = k + 1
                continue
        i = m.end()
    return out


def parse_expression_measure(text: str, linkage: Linkage) -> Measure:
    """A user measure: aggregates of per-frame expressions, combined by an expression.
    Variables and parameters of attached parts are named as everywhere (``qa.w``)."""
    from linkc.expr import free_names, parse_expression_naming

    names = set(variable_names(linkage))
    params = set(linkage.parameter_names) | set(linkage.derived)
    label = text
    known = {n for n in names | params if "." in n}
    for stray in re.finditer(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+", text):
        if stray.group() not in known:
            raise ArgumentError(f"`measure` {label!r}: {stray.group()!r} is neither a "
                                f"variable nor a parameter of {linkage.name}"
                                f"{_suggest(stray.group(), sorted(names | params))}")

    def parse_expression(source: str, where: Location):
        return parse_expression_naming(source, where, known)

    calls = _aggregate_calls(text)
    taken = names | params
    aggregates: dict[str, tuple[str, Any]] = {}
    pieces, last = [], 0
    for k, (start, end, agg, inner_start) in enumerate(calls):
        placeholder = f"_m{k}"
        while placeholder in taken:
            placeholder += "_"
        inner_text = text[inner_start: end - 1]
        where = Location(f"<--measure {label}>", 1, inner_start + 1)
        if _aggregate_calls(inner_text):
            raise ArgumentError(f"`measure` {label!r}: aggregates ({', '.join(AGGREGATES)}) "
                                "cannot be nested")
        inner = parse_expression(inner_text, where)
        unknown = sorted(free_names(inner) - names - params)
        if unknown:
            raise ArgumentError(f"`measure` {label!r}: {unknown[0]!r} is neither a variable "
                                f"nor a parameter of {linkage.name}"
                                f"{_suggest(unknown[0], sorted(names | params))}")
        aggregates[placeholder] = (agg, inner)
        pieces += [text[last:start], placeholder]
        last = end
    pieces.append(text[last:])
    if not calls and text.partition(":")[1]:
        raise ArgumentError(f"`measure` {label!r}: unknown measure (measures: "
                            f"{', '.join(KINDS)}, or an expression such as min(theta3))")
    outer = parse_expression("".join(pieces), _where(label))
    loose = sorted(free_names(outer) & names)
    if loose:
        raise ArgumentError(f"`measure` {label!r}: {loose[0]!r} varies over the motion; "
                            f"wrap it in an aggregate ({', '.join(f'{a}()' for a in AGGREGATES)})")
    unknown = sorted(free_names(outer) - params - set(aggregates))
    if unknown:
        raise ArgumentError(f"`measure` {label!r}: {unknown[0]!r} is not a name of "
                            f"{linkage.name}{_suggest(unknown[0], sorted(names | params))}")
    return Measure("expression", label, outer=outer, aggregates=aggregates)

"""Every argument grammar of the command line: the text of an option becomes the typed value
the library takes. Bad text is a :class:`UsageError` (exit 2); expressions inside it are
located in ``<--option ...>``.

Heavy modules (sympy through ``linkc.expr``, numpy) are imported inside the parsers (fast help).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import TYPE_CHECKING, Any

from linkc.cli.lengths import VARIABLE, check_length_text
from linkc.errors import LinkcError, Location, UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    import numpy as np

    from linkc.compiler.model import Linkage
    from linkc.export.vrml import Viewpoint
    from linkc.numeric.motion import TracePoint
    from linkc.numeric.quantities import Quantity


def evaluate_text(text: str, values: Mapping[str, float], where: Location) -> float:
    """An option's linkc expression evaluated with ``values``; errors: usage errors at ``where``."""
    from linkc.literals import value_of_text

    try:
        return value_of_text(text, values, where)
    except LinkcError as error:  # a bad option value is a usage error (exit 2)
        raise UsageError(diagnostics=error.diagnostics) from None


def split_top_level(text: str) -> list[tuple[str, int]]:
    """Comma-separated items outside parentheses, with their start columns (0-based)."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append((text[start:i], start))
            start = i + 1
    items.append((text[start:], start))
    return items


def parse_names(text: str | None) -> list[str]:
    """``"a, b,,c"`` -> ["a", "b", "c"]."""
    return [n.strip() for n in (text or "").split(",") if n.strip()]


def parse_markers(text: str | None) -> str | list[str] | None:
    """``--markers``: ``"all"`` (every link but Ground) or ``LINK,LINK,...``."""
    if text is None:
        return None
    return "all" if text.strip() == "all" else parse_names(text)


def parse_assignments(
    items: list[str] | None, what: str, values: Mapping[str, float] | None = None,
    lengths: Collection[str] = (), role: str = VARIABLE,
) -> dict[str, float]:
    """``["a=30deg", "b=l1/2"]`` -> {"a": 0.5236, "b": ...} (in the order given).

    The assignments are one set, not a sequence: an expression may use ``values`` and the
    other assignments whatever their order (``b=a+1 a=4`` gives b = 5); a name naming
    itself reads its old value in ``values`` (``a=a*2``). A name given twice, or
    assignments that refer to each other in a cycle, are usage errors, as is an angle
    assigned to a name in ``lengths`` (see :func:`check_length_text`)."""
    texts: dict[str, tuple[str, Location]] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name or not text.strip():
            raise UsageError(f"{what} expects NAME=EXPR, got {item!r}")
        where = Location(f"<{what} {name}>", 1, len(name) + 2)
        check_length_text(name, text, lengths, what, where, role)
        if name in texts:
            raise UsageError(f"{what} {name} is given twice ({texts[name][0].strip()!r} and "
                             f"{text.strip()!r}): give it once", where)
        texts[name] = (text, where)
    out: dict[str, float] = {}
    for name in texts:
        _assign(name, texts, dict(values or {}), out, what, ())
    return {name: out[name] for name in texts}


def _assign(name: str, texts: Mapping[str, tuple[str, Location]], values: dict[str, float],
            out: dict[str, float], what: str, chain: tuple[str, ...]) -> None:
    """``out[name]``: the assignment's expression evaluated after the assignments it names
    (depth-first along ``chain``, which detects cycles)."""
    from linkc.literals import literal_value

    if name in out:
        return
    text, where = texts[name]
    if name in chain:
        cycle = " -> ".join((*chain[chain.index(name):], name))
        raise UsageError(f"{what} assignments refer to each other in a cycle ({cycle}): "
                         "give one of them a value", where)
    if literal_value(text) is None:
        from linkc.expr import free_names, parse_expression_naming

        names = set(values) | set(texts)
        try:
            used = free_names(parse_expression_naming(text, where, names))
        except LinkcError as error:  # a bad option value is a usage error (exit 2)
            raise UsageError(diagnostics=error.diagnostics) from None
        for other in sorted(used):
            if other != name and other in texts:
                _assign(other, texts, values, out, what, (*chain, name))
    scope = {**values, **{k: v for k, v in out.items() if k != name}}
    out[name] = evaluate_text(text, scope, where)


def is_variable_name(name: str) -> bool:
    """An identifier, or identifiers joined by dots (an attached instance's ``left.q``)."""
    return all(part.isidentifier() for part in name.split("."))


def parse_keyframe(text: str, values: Mapping[str, float], what: str = "--keyframe",
                   lengths: Collection[str] = ()) -> dict[str, float]:
    """``"q1=0,q2=-70deg"`` -> {"q1": 0.0, "q2": -1.2217}; commas inside parentheses
    belong to the expression; an angle for a name in ``lengths`` is a usage error."""
    out: dict[str, float] = {}
    for part, _ in split_top_level(text):
        name, sep, expr = part.partition("=")
        name = name.strip()
        if not sep or not is_variable_name(name) or not expr.strip():
            raise UsageError(f"{what} expects VAR=EXPR[,VAR=EXPR...], got {text!r}")
        where = Location(f"<{what} {name}>", 1, len(name) + 2)
        check_length_text(name, expr, lengths, what, where)
        out[name] = evaluate_text(expr, values, where)
    return out


def parse_trace(text: str, linkage: Linkage, values: Mapping[str, float]) -> TracePoint:
    """``"link2:0,5,0"`` -> TracePoint("link2", (0, 5, 0))."""
    from linkc.numeric.motion import TracePoint, unknown_link

    link, sep, rest = text.partition(":")
    link = link.strip()
    comps = [c.strip() for c in rest.split(",")]
    if not sep or not link or len(comps) != 3 or not all(comps):
        raise UsageError(f"--trace expects LINK:x,y,z, got {text!r}")
    if link not in linkage.link_index:
        raise UsageError(unknown_link(linkage, link))
    where = Location(f"<--trace {link}>", 1, 1)
    x, y, z = (evaluate_text(c, values, where) for c in comps)
    return TracePoint(link, (x, y, z), Location(f"<--trace {link}>"))


def parse_viewpoint(text: str, values: Mapping[str, float], k: int = 0) -> Viewpoint:
    """``x,y,z[:tx,ty,tz[:ux,uy,uz]]`` (position, target, up) -> the ``k``-th user
    viewpoint (described ``"User {k+1}"``)."""
    from linkc.export.vrml import Viewpoint

    groups = text.split(":")
    vectors = []
    for group in groups:
        comps = [c.strip() for c in group.split(",")]
        if len(groups) > 3 or len(comps) != 3 or not all(comps):
            raise UsageError(f"--viewpoint expects x,y,z[:tx,ty,tz[:ux,uy,uz]], got {text!r}")
        where = Location("<--viewpoint>", 1, 1)
        vectors.append(tuple(evaluate_text(c, values, where) for c in comps))
    kwargs: dict[str, Any] = {"description": f"User {k + 1}"}
    if len(vectors) > 1:
        kwargs["target"] = vectors[1]
    if len(vectors) > 2:
        kwargs["up"] = vectors[2]
    return Viewpoint(vectors[0], **kwargs)


def transform_from_text(text: str, values: Mapping[str, float], what: str) -> np.ndarray:
    """A 4x4 from ``"x,y,z"``, ``"x,y,z,rx,ry,rz"`` (angles radians unless ``deg``; rotation
    ``Rz(rz) Ry(ry) Rx(rx)``) or 16 numbers row-major. Items are linkc expressions of the
    model's names (``"0,0,d4+100,0,90deg,0"``), located in ``<what>``."""
    import numpy as np

    from linkc.symbolic.ik_summary import rpy_matrix

    items = split_top_level(text)
    if len(items) not in (3, 6, 16):
        raise UsageError(f"{what} expects x,y,z[,rx,ry,rz] or 16 numbers (a 4x4 matrix, row "
                         f"by row), got {len(items)} items")
    numbers = []
    for item, col in items:
        where = Location(f"<{what}>", 1, col + 1 + len(item) - len(item.lstrip()))
        numbers.append(evaluate_text(item.strip(), values, where))
    if len(numbers) == 16:
        m = np.array(numbers, dtype=float).reshape(4, 4)
        if not np.allclose(m[3], [0, 0, 0, 1]):
            raise UsageError(f"{what}: the last row of a homogeneous matrix is 0, 0, 0, 1")
        r = m[:3, :3]
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise UsageError(f"{what}: the rotation part is not a proper rotation matrix")
        return m
    if len(numbers) == 3:
        numbers += [0.0, 0.0, 0.0]
    return rpy_matrix(*numbers)


def parse_point(text: str | None, linkage: Linkage, link: str, values: Mapping[str, float]
                ) -> np.ndarray:
    """``--point``: ``x,y,z`` in the LLRF of ``link``, or the name of a pair (or of one of
    its joint variables) whose joint marker origin on ``link`` is the point; the origin when
    not given. (3,)"""
    import numpy as np

    from linkc.numeric import rates

    if text is None:
        return np.zeros(3)
    parts = text.split(",")
    name = parts[0].strip()
    on_link = rates.pairs_of_link(linkage, link)
    by_variable = {v: p.name for p in linkage.pairs if p.name in on_link for v in p.variables}
    if len(parts) == 1 and name in by_variable and name not in on_link:
        name = by_variable[name]  # a joint variable names its pair
    if len(parts) == 1 and name and not name[0].isdigit() and name not in values:
        if name not in on_link:
            on = rates.pairs_of_link(linkage, link)
            raise UsageError(f"--point {name!r} is neither x,y,z nor a pair of link {link!r} "
                             f"(its pairs: {', '.join(on) or 'none'}; or one of their joint "
                             "variables)")
        return rates.marker_point(linkage, link, name)
    if len(parts) != 3:
        raise UsageError(f"--point expects x,y,z or a pair name, got {text!r}")
    return np.array(list(parse_assignments([f"{a}={t}" for a, t in zip("xyz", parts,
                                            strict=True)], "--point", values).values()))


def parse_quantity(text: str) -> Quantity:
    """``--quantity``: ``NAME[:x|y|z|magnitude]`` (a vector quantity, magnitude by default)
    or ``VAR'`` / ``VAR''`` ... (a time derivative of a joint variable)."""
    from linkc.numeric.quantities import Quantity

    base, _, comp = text.partition(":")
    base = base.strip()
    name = base.rstrip("'")
    primes = len(base) - len(name)
    if primes:
        return Quantity(name, derivative=primes, text=text)
    return Quantity(base, comp.strip() or "magnitude", text=text)


def free_from_text(text: str | None, values: Mapping[str, float]) -> dict[str, float | None]:
    """``--free a,b=EXPR``: name -> value (None: the model's value); EXPR is a linkc
    expression of the model's names (``30deg``). Raises :class:`UsageError`, for a bad
    value located in ``<--free>``."""
    out: dict[str, float | None] = {}
    for item, col in split_top_level(text or ""):
        if not item.strip():
            continue
        name, _, expr = item.partition("=")
        name = name.strip()
        if not is_variable_name(name):
            raise UsageError(f"--free expects NAME or NAME=EXPR items, got {item.strip()!r}")
        if name in out:
            raise UsageError(f"--free names {name!r} twice")
        if expr.strip():
            where = Location("<--free>", 1, col + len(item) - len(expr) + 1)
            out[name] = evaluate_text(expr.strip(), values, where)
        else:
            out[name] = None
    return out

"""Resource budgets: limits on the *size* of the work a model asks for (never on time).

A small file can ask for a lot: attachments that fan out, derived parameters that double at
every line, a resolution of ten million, a mesh of five million triangles. Each budget bounds
one such size; breaking it is a located error that names the budget, its value and how to
raise it. Every budget can be raised (or lowered) for one run with an environment variable
``LINKC_MAX_<NAME>`` (``LINKC_MAX_MOTION_FRAMES=500000 linkc animate ...``); the values are
documented in README.md ("Limits").

=====================  ===========  ===============================================
budget                 default      what it counts
=====================  ===========  ===============================================
``attach_instances``   10,000       attached model instances in one model (nested)
``expression_nodes``   10,000       nodes of one expression with its derived
                                    parameters substituted (as a tree)
``motion_frames``      100,000      frames of one motion (``resolution``, ``--frames``)
``output_samples``     200,000      frames x links written to one output file
``scene_faces``        200,000      triangles of all geometry of one scene
``mesh_bytes``         64 MiB       size of one mesh file
=====================  ===========  ===============================================
"""

from __future__ import annotations

import contextlib
import contextvars
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from linkc.errors import ArgumentError, Location, SemanticError, UsageError


@dataclass(frozen=True)
class Budget:
    """One budget: ``name`` (the ``LINKC_MAX_<NAME>`` suffix), its ``default`` value and
    the ``unit`` its counts are in (for messages)."""

    name: str
    default: int
    unit: str

    @property
    def variable(self) -> str:
        """The environment variable that overrides the default."""
        return "LINKC_MAX_" + self.name.upper()

    @property
    def value(self) -> int:
        """The budget in force: ``LINKC_MAX_<NAME>`` if set (a positive integer), else the
        default. A malformed variable is a :class:`UsageError`."""
        text = os.environ.get(self.variable)
        if text is None or not text.strip():
            return self.default
        cleaned = text.strip().replace("_", "")
        if not (cleaned.isascii() and cleaned.isdigit()) or int(cleaned) < 1 or len(cleaned) > 18:
            raise UsageError(f"{self.variable} must be a positive integer, got {text!r}")
        return int(cleaned)

    def exceeded(self, count: int | None, what: str) -> str:
        """The message for ``count`` (over the budget; None: not counted to the end) of
        ``what``."""
        amount = f"{count:,} {self.unit}, more" if count is not None else f"more {self.unit}"
        return (f"{what}: {amount} than the budget of {self.value:,} "
                f"(raise it with the environment variable {self.variable}=N)")

    def check(self, count: int, what: str, where: Location | None = None, *,
              usage: bool = False) -> None:
        """Raise a located :class:`SemanticError` (a :class:`UsageError` for command-line
        values, ``usage``) when ``count`` is over the budget."""
        if count > self.value:
            kind = ArgumentError if usage else SemanticError
            raise kind(self.exceeded(count, what), where)


ATTACH_INSTANCES = Budget("attach_instances", 10_000, "instances")
EXPRESSION_NODES = Budget("expression_nodes", 10_000, "nodes")
MOTION_FRAMES = Budget("motion_frames", 100_000, "frames")
OUTPUT_SAMPLES = Budget("output_samples", 200_000, "frame-links")
SCENE_FACES = Budget("scene_faces", 200_000, "triangles")
MESH_BYTES = Budget("mesh_bytes", 64 * 1024 * 1024, "bytes")

ALL: tuple[Budget, ...] = (ATTACH_INSTANCES, EXPRESSION_NODES, MOTION_FRAMES, OUTPUT_SAMPLES,
                           SCENE_FACES, MESH_BYTES)


def check_environment() -> None:
    """A :class:`UsageError` when a ``LINKC_MAX_*`` variable is malformed (checked once at
    the start of a command, so that it is not reported as a problem of a model file)."""
    for budget in ALL:
        budget.value  # noqa: B018 - parsing it is the check


# -- expression size -----------------------------------------------------------------------
def tree_size(expr: Any, sizes: Mapping[Any, int] | None = None) -> int:
    """Nodes of the sympy expression ``expr`` counted as a tree (a shared subexpression
    counts every time it appears), with each symbol in ``sizes`` counted as that many nodes
    (the size of what it stands for). Linear in the size of ``expr`` as a graph, so it is
    cheap even when the tree is astronomically large."""
    known = sizes or {}
    seen: dict[int, int] = {}  # id -> size; every node stays alive inside ``expr``
    stack: list[tuple[Any, bool]] = [(expr, False)]
    while stack:
        node, expanded = stack.pop()
        key = id(node)
        if key in seen:
            continue
        args = getattr(node, "args", ())
        if not args:
            seen[key] = int(known.get(node, 1))
        elif not expanded:
            stack.append((node, True))
            stack.extend((arg, False) for arg in args if id(arg) not in seen)
        else:
            seen[key] = 1 + sum(seen[id(arg)] for arg in args)
    return seen[id(expr)]


def largest_contribution(expr: Any, sizes: Mapping[Any, int]) -> Any | None:
    """The symbol of ``sizes`` in ``expr`` that stands for the most nodes (None if none)."""
    used = [s for s in getattr(expr, "free_symbols", ()) if s in sizes]
    return max(used, key=lambda s: (sizes[s], str(s))) if used else None


def check_expression(expr: Any, sizes: Mapping[Any, int], where: Location, what: str) -> int:
    """The tree size of ``expr`` with derived parameters substituted (``sizes``: derived
    symbol -> its expanded size); a located :class:`SemanticError` naming the derived
    parameter that contributes most when it is over :data:`EXPRESSION_NODES`."""
    count = tree_size(expr, sizes)
    if count > EXPRESSION_NODES.value:
        culprit = largest_contribution(expr, sizes)
        via = f" (through the derived parameter {str(culprit)!r})" if culprit is not None else ""
        raise SemanticError(EXPRESSION_NODES.exceeded(
            count, f"{what} is too large with its derived parameters substituted{via}"), where)
    return count


# -- attachments ------------------------------------------------------------------------------
@dataclass
class _AttachSession:
    """One top-level resolution: its instance count (nested attachments included) and the
    attached files resolved so far (each file is read and resolved once per nesting depth,
    however often it is attached)."""

    instances: int = 0
    models: dict[Any, Any] = field(default_factory=dict)


_SESSION: contextvars.ContextVar[_AttachSession | None] = contextvars.ContextVar(
    "linkc_attach_session", default=None)


@contextlib.contextmanager
def attach_session() -> Iterator[_AttachSession]:
    """The attach count of the resolution in progress (a new one at the top level)."""
    current = _SESSION.get()
    if current is not None:
        yield current
        return
    session = _AttachSession()
    token = _SESSION.set(session)
    try:
        yield session
    finally:
        _SESSION.reset(token)


def current_attach_session() -> _AttachSession | None:
    """The session of the resolution in progress, if any."""
    return _SESSION.get()


def count_attach_instances(count: int, where: Location) -> None:
    """Add ``count`` instances to the resolution in progress; a located error past
    :data:`ATTACH_INSTANCES`."""
    session = _SESSION.get()
    if session is None:
        return
    session.instances += count
    ATTACH_INSTANCES.check(session.instances, "too many attached model instances", where)


# -- geometry ---------------------------------------------------------------------------------
class SceneBudget:
    """The triangles of one scene's geometry so far (every item counts, repeats included),
    and the meshes already read for it (a file referenced many times is read once)."""

    def __init__(self) -> None:
        self.faces = 0
        self.meshes: dict[str, Any] = {}

    def remaining(self) -> int:
        """Triangles the scene may still add."""
        return SCENE_FACES.value - self.faces

    def add(self, faces: int, where: Location | None = None) -> None:
        """Count ``faces`` more triangles; a located error past :data:`SCENE_FACES`."""
        self.faces += int(faces)
        SCENE_FACES.check(self.faces, "the geometry has too many triangles", where)


# -- motions and outputs ------------------------------------------------------------------------
#: longest animation (seconds); glTF stores times as 32-bit floats
MAX_CYCLE_TIME = 1e9


def check_cycle_time(seconds: float, where: Location | None = None, *, usage: bool = False,
                     what: str = "cycle_time") -> float:
    """``seconds`` if it is a usable cycle time (finite, positive, at most
    :data:`MAX_CYCLE_TIME`), else a located error."""
    if not 0 < seconds <= MAX_CYCLE_TIME:  # False for NaN and infinities too
        kind = ArgumentError if usage else SemanticError
        raise kind(f"{what} must be a positive number of seconds, at most {MAX_CYCLE_TIME:g}, "
                   f"got {seconds:g}", where)
    return float(seconds)


def check_frames(frames: int, where: Location | None = None, *, usage: bool = False,
                 what: str = "the motion has too many frames") -> None:
    """A motion of ``frames`` frames must fit :data:`MOTION_FRAMES`."""
    MOTION_FRAMES.check(int(frames), what, where, usage=usage)


def check_output(frames: int, links: int, what: str = "the output",
                 where: Location | None = None, *, usage: bool = True) -> None:
    """``frames`` poses of ``links`` links written to one output must fit
    :data:`OUTPUT_SAMPLES` (checked before anything is solved)."""
    OUTPUT_SAMPLES.check(int(frames) * max(int(links), 1),
                         f"{what}: {frames:,} frames of {links} links is too large",
                         where, usage=usage)

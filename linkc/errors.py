"""Errors of linkc, each carrying the place in the source it is about.

Every user-facing failure is a :class:`LinkcError` (or a subclass). The command line
prints ``file:line:column: error: message`` and exits with status 1; nothing else in
linkc should escape to the user as a traceback.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """A place in a source file. ``line`` and ``column`` are 1-based; 0 means unknown."""

    file: str = "<input>"
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        if self.line <= 0:
            return self.file
        if self.column <= 0:
            return f"{self.file}:{self.line}"
        return f"{self.file}:{self.line}:{self.column}"

    def shifted(self, columns: int) -> Location:
        """The location ``columns`` characters further along the same line."""
        if self.line <= 0:
            return self
        return Location(self.file, self.line, max(1, self.column) + columns)


@dataclass(frozen=True)
class Diagnostic:
    """One message about one place: ``severity`` is ``"error"`` or ``"warning"``."""

    message: str
    location: Location = Location()
    severity: str = "error"

    def __str__(self) -> str:
        return f"{self.location}: {self.severity}: {self.message}"


class LinkcError(Exception):
    """A user error (bad model, unsolvable pose, ...) with one or more located diagnostics."""

    def __init__(
        self,
        message: str | None = None,
        location: Location | None = None,
        *,
        diagnostics: Iterable[Diagnostic] | None = None,
    ) -> None:
        diags = list(diagnostics or [])
        if message is not None:
            diags.insert(0, Diagnostic(message, location or Location()))
        if not diags:
            diags = [Diagnostic("unknown error")]
        self.diagnostics: list[Diagnostic] = diags
        super().__init__(str(diags[0]) if len(diags) == 1 else "\n".join(map(str, diags)))

    @property
    def message(self) -> str:
        return self.diagnostics[0].message

    @property
    def location(self) -> Location:
        return self.diagnostics[0].location


class SourceError(LinkcError):
    """The file cannot be read or parsed as YAML/JSON, or breaks a size limit."""


class ExpressionError(LinkcError):
    """An expression is not valid linkc expression syntax, or breaks a limit."""


class SchemaError(LinkcError):
    """The document does not follow format v1."""


class SemanticError(LinkcError):
    """The document is well formed but inconsistent (unknown names, wrong arity, ...)."""


class CompileError(LinkcError):
    """The linkage cannot be compiled (mobility 0 or negative, inconsistent loops, ...)."""


class SolveError(LinkcError):
    """A pose or motion cannot be solved (loop does not close, dead point, ...)."""


class ArgumentError(LinkcError):
    """A value passed to a library function is outside what it accepts (an unknown link
    name, fewer than 2 frames, ...): the caller's mistake, not the model's. Parameters are
    named in backquotes (``"`frames` must be at least 2, got 1"``) so that a command line
    can name its own option instead; it reports the error as a usage error (exit 2)."""


class UsageError(ArgumentError):
    """Wrong command-line usage (exit status 2)."""


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``"; did you mean 'l1'?"`` for the candidate closest to ``name`` (a difference of
    letter case first, then difflib's closest match), or ``""``."""
    import difflib

    options = sorted(set(candidates))
    folded = [c for c in options if c != name and c.lower() == name.lower()]
    match = folded[:1] or difflib.get_close_matches(name, options, n=1)
    return f"; did you mean {match[0]!r}?" if match else ""

"""Errors of linkc, each carrying the place in the source it is about.

Every user-facing failure is a :class:`LinkcError` (or a subclass). The command line
prints ``file:line:column: error: message`` and exits with status 1; nothing else in
linkc should escape to the user as a traceback.

Text that comes from a model file or a file name goes into messages through :func:`quote`
(repr-style quoting, every control character escaped) and is escaped once more when a
message or a location is rendered (:func:`escape`): no message can start a new line, carry
a terminal escape sequence or a bidirectional override, in any output format.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

#: longest piece of user text a message quotes (longer text is cut, with "...")
QUOTE_LIMIT = 200

#: characters escaped although Python may count them printable in some Unicode version:
#: bidirectional embeddings/overrides/isolates and the line and paragraph separators
_ALWAYS_ESCAPED = frozenset(
    [*map(chr, range(0x202A, 0x202F)), *map(chr, range(0x2066, 0x206A)), "\u2028", "\u2029",
     "\u200e", "\u200f", "\u061c"]
)


def _unsafe(char: str) -> bool:
    return not char.isprintable() or char in _ALWAYS_ESCAPED


def _escaped(char: str) -> str:
    """``\\n``, ``\\x1b``, ``\\u202e``: the escape ``repr`` writes for one character."""
    if char in "\n\r\t":
        return {"\n": "\\n", "\r": "\\r", "\t": "\\t"}[char]
    code = ord(char)
    if code < 0x100:
        return f"\\x{code:02x}"
    if code < 0x10000:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def escape(text: object) -> str:
    """``text`` with every control or invisible formatting character escaped as ``repr``
    would write it (C0, DEL, C1, ESC, bidi overrides and isolates, U+2028/U+2029, ...);
    printable text, backslashes included, is unchanged. Idempotent."""
    value = str(text)
    if value.isprintable() and not _ALWAYS_ESCAPED.intersection(value):
        return value
    return "".join(_escaped(c) if _unsafe(c) else c for c in value)


def quote(text: object, limit: int = QUOTE_LIMIT) -> str:
    """User-derived ``text`` for a message: ``repr``-style quoted with every control and
    formatting character escaped; cut to ``limit`` characters (then ``'...'...``)."""
    value = str(text)
    if len(value) > limit:
        return escape(repr(value[:limit])) + "..."
    return escape(repr(value))


def display_path(path: object) -> str:
    """A file name as messages show it: escaped, and never starting with ``:`` or blank
    (a name such as ``::error::x.yaml`` is shown ``./::error::x.yaml``)."""
    text = escape(path)
    if text[:1] == ":" or (text[:1].isspace()):
        return "./" + text
    return text


@dataclass(frozen=True)
class Location:
    """A place in a source file. ``line`` and ``column`` are 1-based; 0 means unknown."""

    file: str = "<input>"
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        file = display_path(self.file)
        if self.line <= 0:
            return file
        if self.column <= 0:
            return f"{file}:{self.line}"
        return f"{file}:{self.line}:{self.column}"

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

    def __post_init__(self) -> None:
        # the one guard every message passes: whatever text a message embeds, it holds no
        # control or formatting character (see the module docstring)
        object.__setattr__(self, "message", escape(self.message))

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

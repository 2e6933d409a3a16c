"""Running a command's action: a :class:`LinkcError` becomes located messages and an exit
status (1, or 2 for usage errors); a library :class:`ArgumentError` is a usage error naming
the command's options instead of the library's parameters. Writing outputs.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import typer

from linkc.errors import ArgumentError, Diagnostic, LinkcError, Location, UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.export.registry import ExportRequest

#: global options of the command line (set by the app's callback)
settings: dict[str, Any] = {"debug": False, "no_cache": False}

_PARAMETER = re.compile(r"`(\w+)`")


def report(error: LinkcError) -> None:
    """Print every diagnostic of ``error`` as ``file:line:column: error: message``
    (``linkc: error: message`` when it is about the command line, not a file)."""
    for diag in error.diagnostics:
        if diag.location.file == "<input>" and diag.location.line <= 0:
            print(f"linkc: {diag.severity}: {diag.message}", file=sys.stderr)
        else:
            print(str(diag), file=sys.stderr)


def usage_error(error: ArgumentError, options: Mapping[str, str]) -> UsageError:
    """``error`` with every backquoted library parameter that ``options`` maps
    (``{"frames": "--frames"}``) replaced by its option."""

    def name(match: re.Match[str]) -> str:
        return options.get(match.group(1), match.group(0))

    return UsageError(diagnostics=[replace(d, message=_PARAMETER.sub(name, d.message))
                                   for d in error.diagnostics])


def run(action: Callable[[], int | None], options: Mapping[str, str] | None = None,
        force: bool = False) -> None:
    """Run ``action``; turn a :class:`LinkcError` into located messages and an exit status.
    ``options``: the command's option of each library parameter its errors may name;
    ``force``: outputs may replace read-only files (``--force``)."""
    import warnings

    from linkc.budgets import check_environment
    from linkc.export.atomic import allow_replace_read_only

    try:
        # non-finite numbers are located errors, so numpy's floating RuntimeWarnings are
        # expected and handled, never printed
        with allow_replace_read_only(force), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            check_environment()  # a malformed LINKC_MAX_* variable: exit 2
            status = action() or 0
    except LinkcError as error:
        if settings["debug"]:
            raise
        if isinstance(error, ArgumentError) and not isinstance(error, UsageError):
            error = usage_error(error, options or {})
        report(error)
        raise typer.Exit(2 if isinstance(error, ArgumentError) else 1) from None
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
    if status:
        raise typer.Exit(status)


def warn(diagnostics: Iterable[Diagnostic]) -> None:
    """Print warnings (or notes) to standard error, one a line."""
    for w in diagnostics:
        print(str(w), file=sys.stderr)


def write_output(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (``-`` is standard output)."""
    if path == "-":
        sys.stdout.write(text)
        return
    from linkc.export.atomic import write_text_atomic

    write_text_atomic(path, text)


def check_distinct_outputs(named: Sequence[tuple[str, str | None]]) -> None:
    """``(option, path)`` pairs of one command: two options may not write to one file (also
    by another spelling or a symbolic link), nor both to standard output ``-`` (the texts
    would run together; a file would keep only the last)."""
    import os

    seen: dict[str, str] = {}
    for option, path in named:
        if not path:
            continue
        key = "-" if path == "-" else os.path.realpath(path)
        if key in seen:
            raise UsageError(f"{seen[key]} and {option} both write to {path!r}; "
                             f"give each its own file")
        seen[key] = option


def check_gltf_path(path: str, *, located: bool) -> None:
    """``--gltf`` must end in .glb or .gltf (``located``: the error names the file)."""
    from pathlib import Path

    if Path(path).suffix.lower() not in (".glb", ".gltf"):
        raise UsageError(f"--gltf output must end in .glb or .gltf, got {path!r}",
                         Location(path) if located else None)


def write_exports(request: ExportRequest, outputs: Sequence[tuple[str, str | None]],
                  extra: Sequence[tuple[str, bytes]] = ()) -> None:
    """Write every ``(format, path)`` of ``outputs`` whose path is given, through the
    export registry, and the ``extra`` rendered files: all rendered first, then written as
    one transaction."""
    from linkc.export.registry import exporter_for, write_all

    write_all(request, [(exporter_for(path, fmt), path) for fmt, path in outputs if path],
              extra)

"""The library side of ``linkc check``: find model files, check each, format the results.

``check_file`` runs load -> validate -> resolve and then an optional compile step (the
compiler supplies it; it returns diagnostics such as failed ``expect:`` assertions).
"""

from __future__ import annotations

import json
import os
import re
import stat
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from linkc.errors import (
    Diagnostic,
    LinkcError,
    Location,
    SemanticError,
    UsageError,
    escape,
    quote,
)

#: the compile step: diagnostics for a resolved model (an empty list when it is fine)
CompileStep = Callable[[Any], list[Diagnostic]]

MODEL_SUFFIXES = (".yaml", ".yml", ".json")
FORMATS = ("text", "json", "github")
_LINKC_KEY = re.compile(r'^(?:linkc|"linkc"|\'linkc\')[ \t]*:|"linkc"\s*:', re.MULTILINE)
#: a top-level ``pairs:`` key: a model that forgot its ``linkc: 1`` line (reported, not skipped)
_PAIRS_KEY = re.compile(r'^(?:pairs|"pairs"|\'pairs\')[ \t]*:|^\{?\s*"pairs"\s*:', re.MULTILINE)
_SKIP_DIRS = {".git", ".venv", "venv", "node_modules", "__pycache__", ".hypothesis"}


@dataclass
class FileResult:
    """The outcome of checking one file."""

    path: str
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when no diagnostic is an error (warnings are fine)."""
        return not any(d.severity == "error" for d in self.diagnostics)


def default_compile_step() -> CompileStep | None:
    """The compile step ``linkc check`` uses: compile, warn about joint values of the
    assembled ``drive:`` pose outside their ``limits:``, then evaluate ``expect:``."""
    return _compile_and_check


def _compile_and_check(model: Any) -> list[Diagnostic]:
    from linkc.compiler.compile import compile_linkage
    from linkc.compiler.expect import expect_problems

    try:
        linkage = compile_linkage(model)
    except LinkcError as error:
        return list(error.diagnostics) + expect_problems(model)
    return _linkage_diagnostics(linkage)


def _linkage_diagnostics(linkage: Any) -> list[Diagnostic]:
    """The compile's warnings, ``drive:`` poses outside ``limits:``, geometry the writers
    would refuse and failed ``expect:`` assertions of a compiled linkage."""
    from linkc.compiler.expect import expectation_failures
    from linkc.numeric.pose import limit_violations

    values = linkage.variable_values(linkage.reference)
    return (list(linkage.warnings) + limit_violations(linkage, values)
            + _geometry_problems(linkage) + expectation_failures(linkage))


def _geometry_problems(linkage: Any) -> list[Diagnostic]:
    """What ``pose --gltf``, ``view`` and ``export`` would refuse in the ``geometry:`` items
    (sizes, colours, transforms at the model's parameters); mesh files are only checked to
    exist (by the resolver), not parsed."""
    from linkc.compiler.attach import attached_geometry
    from linkc.geometry import build_shape

    geometry = linkage.geometry_values()
    if geometry is None:
        geometry = attached_geometry(linkage.resolved)
    values = linkage.expression_values(None)
    out: list[Diagnostic] = []
    for items in geometry.values():
        for item in items:
            if item.kind == "mesh":
                continue
            try:
                build_shape(item, values)
            except LinkcError as error:
                out += error.diagnostics
    return out


def looks_like_model(path: str) -> bool:
    """True when the *regular* file at ``path`` has a top-level ``linkc:`` key, or a
    top-level ``pairs:`` key (a model without its version line; cheap text tests). FIFOs,
    devices and directories are never opened, so this cannot block."""
    from linkc.source import read_regular_file

    try:
        raw = read_regular_file(path, 4 * 1024 * 1024)
    except LinkcError:
        return False
    text = raw.decode("utf-8", errors="replace")
    return bool(_LINKC_KEY.search(text) or _PAIRS_KEY.search(text))


def _is_regular(path: str) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def find_model_files(paths: Iterable[str | os.PathLike[str]]) -> list[str]:
    """Files to check: each named file, and every model file under each named folder.

    Folders are searched recursively, in sorted order, for ``*.yaml``/``*.yml``/``*.json``
    files with a top-level ``linkc:`` key; others are skipped, except that a model-named
    entry that is not a readable regular file (a FIFO, a device, a dangling link) is kept,
    so that checking it reports a located error. A path that does not exist is a
    :class:`UsageError`.
    """
    found: list[str] = []
    for raw in paths:
        path = os.fspath(raw)
        if os.path.isdir(path):
            for root, dirs, files in os.walk(path):
                dirs[:] = sorted(d for d in dirs if d not in _SKIP_DIRS)
                for name in sorted(files):
                    full = os.path.join(root, name)
                    if name.lower().endswith(MODEL_SUFFIXES) and (
                            not _is_regular(full) or looks_like_model(full)):
                        found.append(full)
        elif os.path.exists(path):
            found.append(path)
        else:
            raise UsageError(f"no such file or folder: {quote(path)}", Location(path))
    return list(dict.fromkeys(found))


def check_file(
    path: str | os.PathLike[str], compile_step: CompileStep | None = None, *,
    cache: bool = False,
) -> list[Diagnostic]:
    """Diagnostics of the model file at ``path`` (empty when it is valid). ``cache`` with
    the default compile step (and ``LINKC_NO_CACHE`` unset): the compiled linkage and the
    diagnostics through the compile cache (:mod:`linkc.compiler.cache`; the linkage is the
    one ``linkc pose`` of the file compiles, so a check warms the cache for the other
    commands and a second check of an unchanged file, its attachments and meshes reads its
    diagnostics back)."""
    from linkc.compiler.cache import enabled_by_environment

    name = os.fspath(path)
    if cache and compile_step is _compile_and_check and enabled_by_environment():
        return _cached_check(name)
    try:
        model = _resolved(name, keep_expect_problems=compile_step is not None)
        if compile_step is not None:
            return list(compile_step(model))
    except LinkcError as error:
        return list(error.diagnostics)
    except RecursionError:
        return [Diagnostic("model nested too deeply", Location(name))]
    return []


def _resolved(name: str, keep_expect_problems: bool = False) -> Any:
    """The resolved model of the file ``name`` (a :class:`SemanticError` when it has no
    top-level ``linkc:`` key); ``keep_expect_problems``: problems of its ``expect:`` block are
    kept on the model for the check to report, not raised."""
    from linkc.compiler.load import resolve_source
    from linkc.source import load_source

    source = load_source(name)
    if isinstance(source.data, dict) and "linkc" not in source.data:
        raise SemanticError("not a linkc model: no top-level 'linkc: 1' key",
                            source.locate(()))
    return resolve_source(source, keep_expect_problems=keep_expect_problems)


def _cached_check(name: str) -> list[Diagnostic]:
    """:func:`check_file` with the default compile step through the compile cache (a file
    that fails to load or compile is not stored: it is checked again next time)."""
    from linkc.compiler.cache import command_options, compile_cached, derived_cached

    def diagnostics() -> list[Diagnostic]:
        try:  # the linkage every other command compiles (an expect: problem refuses it)
            linkage = compile_cached(name, command_options(), lambda: _compile(name))
        except LinkcError:  # checked again without the cache: every problem reported
            return check_file(name, _compile_and_check)
        except RecursionError:
            return [Diagnostic("model nested too deeply", Location(name))]
        return _linkage_diagnostics(linkage)

    return list(derived_cached(name, command_options(), ("check",), diagnostics))


def _compile(name: str) -> Any:
    from linkc.compiler.compile import compile_linkage

    return compile_linkage(_resolved(name))


def check_paths(
    paths: Sequence[str | os.PathLike[str]], compile_step: CompileStep | None = None, *,
    cache: bool = False,
) -> list[FileResult]:
    """Check every model file found under ``paths`` (see :func:`find_model_files`;
    ``cache``: see :func:`check_file`)."""
    return [FileResult(p, check_file(p, compile_step, cache=cache))
            for p in find_model_files(paths)]


def summary(results: Sequence[FileResult]) -> dict[str, int]:
    """Counts: ``files``, ``invalid``, ``errors``, ``warnings``."""
    diags = [d for r in results for d in r.diagnostics]
    return {
        "files": len(results),
        "invalid": sum(not r.ok for r in results),
        "errors": sum(d.severity == "error" for d in diags),
        "warnings": sum(d.severity != "error" for d in diags),
    }


def summary_line(results: Sequence[FileResult]) -> str:
    """``3 files checked, 1 with errors``."""
    counts = summary(results)
    files = counts["files"]
    return f"{files} file{'' if files == 1 else 's'} checked, {counts['invalid']} with errors"


def format_text(results: Sequence[FileResult]) -> tuple[str, str]:
    """(diagnostic lines for stderr, summary line for stdout), each ending in a newline."""
    lines = [str(d) for r in results for d in r.diagnostics]
    return ("".join(line + "\n" for line in lines), summary_line(results) + "\n")


def _diagnostic_json(diag: Diagnostic, path: str) -> dict[str, Any]:
    loc = diag.location
    return {
        "file": escape(loc.file or path),
        "line": loc.line,
        "column": loc.column,
        "severity": diag.severity,
        "message": diag.message,
    }


def format_json(results: Sequence[FileResult]) -> str:
    """``{"files": [{"path", "ok", "diagnostics": [...]}], "summary": {...}}`` as text."""
    payload = {
        "files": [
            {
                "path": escape(r.path),
                "ok": r.ok,
                "diagnostics": [_diagnostic_json(d, r.path) for d in r.diagnostics],
            }
            for r in results
        ],
        "summary": summary(results),
    }
    return json.dumps(payload, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def _escape_data(text: str) -> str:
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def _escape_property(text: str) -> str:
    return _escape_data(text).replace(":", "%3A").replace(",", "%2C")


def format_github(results: Sequence[FileResult]) -> str:
    """GitHub Actions annotations (``::error file=..,line=..,col=..::message``) + summary."""
    lines = []
    for r in results:
        for d in r.diagnostics:
            level = "error" if d.severity == "error" else "warning"
            props = [f"file={_escape_property(escape(d.location.file or r.path))}"]
            if d.location.line > 0:
                props.append(f"line={d.location.line}")
                if d.location.column > 0:
                    props.append(f"col={d.location.column}")
            lines.append(f"::{level} {','.join(props)}::{_escape_data(escape(d.message))}")
    lines.append(summary_line(results))
    return "\n".join(lines) + "\n"


def choose_format(requested: str | None, environ: dict[str, str] | None = None) -> str:
    """The output format: ``requested``, else github under GitHub Actions, else text."""
    env = os.environ if environ is None else environ
    if requested is None:
        return "github" if env.get("GITHUB_ACTIONS", "").lower() == "true" else "text"
    if requested not in FORMATS:
        raise UsageError(
            f"unknown format {quote(requested)} (choose text, json or github)", Location("--format")
        )
    return requested

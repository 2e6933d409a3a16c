"""Shared fixtures: compiled bundled models (compiled once per session), the in-process
command line (``run_cli``) and the isolation that makes in-process runs safe.

Import helpers from here as ``from conftest import ...`` (never ``tests.conftest``: that
would be a second module with a second model cache).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"

#: environment variables that change what the command line prints (GitHub annotations,
#: colours, terminal width) or where it looks; unset in every test so that a run inside CI
#: or a coloured terminal gives the same output as anywhere else
OUTPUT_ENVIRONMENT = ("GITHUB_ACTIONS", "FORCE_COLOR", "NO_COLOR", "CLICOLOR_FORCE", "COLUMNS",
                      "LINES", "TERM", "TTY_COMPATIBLE", "TTY_INTERACTIVE", "JUPYTER_COLUMNS",
                      "JUPYTER_LINES", "DASK_SCHEDULER_ADDRESS")

# Property tests: by default reproducible (the same examples on every run and every machine);
# HYPOTHESIS_PROFILE=thorough draws fresh random examples, ten times as many in the fuzzers
# (see examples()), to look for new failures.
settings.register_profile("linkc", derandomize=True, database=None, print_blob=True, deadline=None)
settings.register_profile("thorough", derandomize=False, database=None, print_blob=True,
                          deadline=None)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "linkc")
settings.load_profile(PROFILE)


def examples(routine: int) -> int:
    """A fuzzer's example count: ``routine`` by default, ten times that when thorough."""
    return routine * (10 if PROFILE == "thorough" else 1)


@functools.cache
def compiled(name: str):
    """The bundled model ``models/<name>`` compiled once per session (a Linkage is
    immutable, so tests share it)."""
    import linkc

    return linkc.compile_file(MODELS / name)


@functools.cache
def closed_form(name: str):
    """The closed form (``ClosedFormLinkage``) of the bundled model ``models/<name>``,
    resolved once per session: sympy's resolution takes up to seconds per model and tests
    only read it."""
    from linkc.symbolic.closed_form import ClosedFormLinkage

    return ClosedFormLinkage(compiled(name))


@pytest.fixture
def models_dir() -> Path:
    return MODELS


@pytest.fixture(scope="session", autouse=True)
def _private_compile_cache(tmp_path_factory: pytest.TempPathFactory):
    """No test reads or writes the user's compile cache: ``XDG_CACHE_HOME`` is a fresh
    folder for the session, and the cache is off (``LINKC_NO_CACHE=1``) except where a test
    turns it on (tests/test_compile_cache.py), so tests stay independent of each other.
    ``LINKC_TEST_CACHE=1`` leaves it on (in the session's folder): the whole suite then runs
    through the cache, every model compiled again served from it."""
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
    if os.environ.get("LINKC_TEST_CACHE") == "1":
        mp.delenv("LINKC_NO_CACHE", raising=False)
    else:
        mp.setenv("LINKC_NO_CACHE", "1")
    mp.delenv("LINKC_CACHE_DEBUG", raising=False)
    yield
    mp.undo()


@pytest.fixture(autouse=True)
def _isolated(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test starts in the repository root with a neutral environment and the command
    line's module state at its defaults; monkeypatch restores all of it afterwards (also the
    working directory, should a test or the command line change it)."""
    for name in OUTPUT_ENVIRONMENT:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.chdir(ROOT)
    _reset_cli_state(monkeypatch)
    import sys

    rich_utils = sys.modules.get("typer.rich_utils")
    if rich_utils is not None:  # typer reads $FORCE_COLOR/$GITHUB_ACTIONS once, on import
        monkeypatch.setattr(rich_utils, "FORCE_TERMINAL", None)


#: the command line's global options kept in module state, and their defaults
CLI_STATE_DEFAULTS = {"debug": False, "no_cache": False}


def cli_states() -> list[dict]:
    """The command line's module-level state dicts (``settings`` or ``_state``, holding
    ``debug``), wherever they live: ``linkc.cli`` or modules of the ``linkc/cli/``
    package."""
    import sys

    out = []
    for name, module in list(sys.modules.items()):
        if name == "linkc.cli" or name.startswith("linkc.cli."):
            for attribute in ("settings", "_state"):
                state = getattr(module, attribute, None)
                if isinstance(state, dict) and "debug" in state and state not in out:
                    out.append(state)
    return out


def _reset_cli_state(monkeypatch: pytest.MonkeyPatch) -> None:
    """Put the command line's module-level state (``--debug``, ``--no-cache``) back to its
    defaults."""
    for state in cli_states():
        for key, default in CLI_STATE_DEFAULTS.items():
            if key in state:
                monkeypatch.setitem(state, key, default)


def as_a_foreground_job() -> None:
    """``preexec_fn`` of a subprocess that a test interrupts with SIGINT: in the child before
    exec, SIGINT at its default, as a shell starts a foreground job (a test run started in
    the background, ``pytest &`` or under ``nohup``, ignores SIGINT, and an ignored signal
    stays ignored across exec: the child would never see the Ctrl-C)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_cli(args: list[str], env: dict[str, str] | None = None, input: str | None = None):
    """Run the ``linkc`` command line in this process (typer's CliRunner); the result has
    ``exit_code``, ``stdout`` and ``stderr``. Exceptions other than the command line's own
    exits propagate (a traceback is a bug). Subprocess tests are kept for start-up and
    exit-status behaviour only (tests/test_cli_process.py)."""
    from typer.testing import CliRunner

    from linkc.cli import app

    return CliRunner(env=env).invoke(app, [str(a) for a in args], input=input,
                                     catch_exceptions=False)


def parsed(value, key=None):
    """``value`` (a geometry item or transform as written) with its string expressions
    parsed, as the resolver hands them on (mesh paths, colours, axis names kept)."""
    from linkc.expr import parse_expression

    if isinstance(value, dict):
        return {k: parsed(v, k) for k, v in value.items()}
    if isinstance(value, list):
        return [parsed(v) for v in value]
    if isinstance(value, str) and key not in ("mesh", "color", "axis"):
        return parse_expression(value)
    return value


def geometry_items(items, base_dir=".", location_of=None):
    """Raw geometry dicts (as written in a model file) as resolved items, for tests of the
    geometry module: string expressions parsed, the primitive found, each item located."""
    from linkc.compiler.resolved import GeometryItem, frozen
    from linkc.errors import Location
    from linkc.schema.models import PRIMITIVE_KEYS

    out = []
    for i, item in enumerate(items):
        kinds = [k for k in item if k in PRIMITIVE_KEYS]
        where = location_of(i) if location_of else Location()
        out.append(GeometryItem(kinds[0] if kinds else "", frozen(parsed(item)), where,
                                str(base_dir)))
    return out

"""Shared fixtures: compiled bundled models (compiled once per session)."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"


@functools.cache
def compiled(name: str):
    import linkc

    return linkc.compile_file(MODELS / name)


@pytest.fixture
def models_dir() -> Path:
    return MODELS


def run_cli(args: list[str], env: dict[str, str] | None = None):
    """Run the ``linkc`` command line in this process (typer's CliRunner); the result has
    ``exit_code``, ``stdout`` and ``stderr``. Subprocess tests are kept for start-up and
    exit-status behaviour only."""
    from typer.testing import CliRunner

    from linkc.cli import app

    return CliRunner(env=env).invoke(app, [str(a) for a in args], catch_exceptions=False)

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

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

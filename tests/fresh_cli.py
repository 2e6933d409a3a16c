"""Helpers of the fresh-mechanism tests: write a model, run the command line for JSON, a
motion's frames, angles wrapped into [-pi, pi), the compile document with its closed form."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from conftest import run_cli

TAU = 2.0 * math.pi


def model_file(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(text)
    return path


def cli_json(args: list) -> dict:
    res = run_cli([str(a) for a in args])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def motion_frames(path: Path, motion: str, *extra) -> list[dict]:
    out = path.with_suffix(f".{len(extra)}.json")
    res = run_cli(["animate", path, "--motion", motion, "--json", out, "--force", *extra])
    assert res.exit_code == 0, res.stderr
    return json.loads(out.read_text())["frames"]


def wrap(a):
    return (np.asarray(a) + math.pi) % TAU - math.pi


def compiled(path: Path) -> dict:
    doc = cli_json(["compile", path, "--closed-form"])
    assert doc["closed_form"]["available"], doc["closed_form"]["reason"]
    return doc

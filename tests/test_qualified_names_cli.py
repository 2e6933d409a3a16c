"""Driving variables of attached instances are qualified (``inst.q``): the command line's
``--drive``, ``--keyframe`` and ``ik --free`` take such names as the model spells them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from conftest import run_cli

CRANK = """linkc: 1
name: Crank
workbench: frame
parameters: {r: 2}
pairs:
  - {type: revolute, variables: [q], lower: frame,
     upper: {link: arm, marker: {translate: [r, 0, 0]}}}
drive: {q: 0}
"""

HOST = """linkc: 1
name: Pair
attach:
  - {model: crank.yaml, as: left}
  - {model: crank.yaml, as: right, placement: {translate: [10, 0, 0]}, parameters: {r: 3}}
pairs: []
"""


def host(tmp_path: Path) -> Path:
    (tmp_path / "crank.yaml").write_text(CRANK, encoding="utf-8")
    path = tmp_path / "pair.yaml"
    path.write_text(HOST, encoding="utf-8")
    return path


def frames(result) -> list[dict]:
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)["frames"]


def test_drive_takes_a_qualified_variable(tmp_path: Path) -> None:
    got = frames(run_cli(["animate", host(tmp_path), "--drive", "right.q=0..90deg",
                          "--frames", "4", "--json", "-"]))
    assert [f["variables"]["right.q"] for f in got] == [k * math.pi / 6 for k in range(4)]
    assert all(f["variables"]["left.q"] == 0.0 for f in got)


def test_keyframes_take_qualified_variables(tmp_path: Path) -> None:
    got = frames(run_cli(["animate", host(tmp_path), "--keyframe", "left.q=0,right.q=0",
                          "--keyframe", "left.q=1,right.q=-1", "--frames", "3",
                          "--json", "-"]))
    assert [(f["variables"]["left.q"], f["variables"]["right.q"]) for f in got] == [
        (0.0, 0.0), (0.5, -0.5), (1.0, -1.0)]


def test_malformed_names_are_still_usage_errors(tmp_path: Path) -> None:
    for bad in ("right.=0..1", ".q=0..1", "right..q=0..1", "1x=0..1"):
        result = run_cli(["animate", host(tmp_path), "--drive", bad, "--json", "-"])
        assert result.exit_code == 2, (bad, result.stdout)
        assert "--drive expects VAR=A..B" in result.stderr


def test_sweep_measures_name_qualified_variables_and_parameters(tmp_path: Path) -> None:
    """User measures use the same qualified names: ``max(right.q) - min(right.q)`` over a
    drive of right.q is the drive's span, and a qualified parameter is a number per design."""
    import csv

    out = tmp_path / "s.csv"
    result = run_cli(["sweep", host(tmp_path), "--param", "right.r=1..3:3", "--drive",
                      "right.q=0..90deg", "--frames", "7", "--measure",
                      "max(right.q)-min(right.q)", "--measure", "mean(left.q) + right.r",
                      "-o", out])
    assert result.exit_code == 0, result.stderr
    rows = list(csv.DictReader(out.open()))
    assert [float(r["right.r"]) for r in rows] == [1.0, 2.0, 3.0]
    for row in rows:
        assert float(row["max(right.q)-min(right.q)"]) == pytest.approx(math.pi / 2, abs=1e-12)
        assert float(row["mean(left.q) + right.r"]) == pytest.approx(float(row["right.r"]))
    wrong = run_cli(["sweep", host(tmp_path), "--param", "right.r=1..3:3", "--drive",
                     "right.q=0..90deg", "--measure", "mean(right.qq)", "-o", out])
    assert wrong.exit_code == 2
    assert "'right.qq' is neither a variable nor a parameter" in wrong.stderr
    assert "did you mean 'right.q'?" in wrong.stderr


def test_option_values_are_expressions_of_qualified_names(tmp_path: Path) -> None:
    """``--param right.r=2*left.r`` and ``--set right.q=left.r*10deg``: option values may
    name an instance's parameters as the model does."""
    result = run_cli(["pose", host(tmp_path), "--param", "right.r=2*left.r", "--set",
                      "right.q=left.r*10deg", "--json"])
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["variables"]["right.q"] == pytest.approx(math.radians(20.0), abs=1e-15)
    arm = doc["links"]["right.arm"]
    q = math.radians(20.0)
    # the joint marker sits r along the arm's x axis: its origin is r behind the joint
    assert arm[0][3] == pytest.approx(10 - 4 * math.cos(q), abs=1e-12)  # r = 2 * 2
    assert arm[1][3] == pytest.approx(-4 * math.sin(q), abs=1e-12)

"""Two outputs of one command may not name the same file, nor both be standard output: the
later replaced the earlier without a word, or ``--json - --csv -`` ran a JSON document and a
CSV table together on standard output (neither parseable)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import run_cli

SLIDER = """linkc: 1
name: Slide
workbench: rail
pairs:
  - {type: prismatic, variables: [s], lower: rail, upper: carriage}
drive: {s: 0}
motions:
  go: {keyframes: [{s: 0}, {s: 2}], resolution: 2}
"""


@pytest.fixture
def model(tmp_path: Path) -> Path:
    path = tmp_path / "slide.yaml"
    path.write_text(SLIDER, encoding="utf-8")
    return path


def test_json_and_csv_on_standard_output_is_a_usage_error(model: Path) -> None:
    result = run_cli(["animate", model, "--motion", "go", "--json", "-", "--csv", "-"])
    assert result.exit_code == 2
    assert result.stdout == ""
    assert "--json and --csv both write to '-'" in result.stderr


def test_one_file_named_twice_is_a_usage_error_and_nothing_is_written(
        model: Path, tmp_path: Path) -> None:
    out = tmp_path / "out.txt"
    result = run_cli(["animate", model, "--motion", "go", "--json", out, "--csv", out])
    assert result.exit_code == 2
    assert "--json and --csv both write to" in result.stderr
    assert not out.exists()


def test_the_same_file_by_another_name_is_caught(model: Path, tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    os.symlink(tmp_path / "a.wrl", tmp_path / "link.wrl")
    result = run_cli(["animate", model, "--motion", "go", "--vrml", tmp_path / "sub/../a.wrl",
                      "--json", tmp_path / "link.wrl"])
    assert result.exit_code == 2
    assert "--vrml and --json both write to" in result.stderr


def test_pose_json_and_vrml_on_standard_output_is_a_usage_error(model: Path) -> None:
    result = run_cli(["pose", model, "--json", "--vrml", "-"])
    assert result.exit_code == 2
    assert "--vrml and --json both write to '-'" in result.stderr


def test_distinct_outputs_are_still_written(model: Path, tmp_path: Path) -> None:
    result = run_cli(["animate", model, "--motion", "go", "--json", "-",
                      "--csv", tmp_path / "a.csv"])
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith("{")
    assert (tmp_path / "a.csv").read_text().splitlines()[1:] == ["0,0.0,0.0", "1,5.0,1.0",
                                                                 "2,10.0,2.0"]

"""Motions of ``motions:`` evaluated to numbers (``Linkage.motion_values``): the same
MotionSpec from the expressions and from a pickled linkage (a warm compile-cache load, no
sympy), parameters overridden on the command line re-evaluated, and an expression that does
not evaluate reported at its location."""

from __future__ import annotations

import json
import math

from conftest import run_cli

import linkc
from linkc.compiler import serial
from linkc.numeric.motion import motion_from_document, motion_names

MODEL = """\
linkc: 1
name: SpanRocker
workbench: ground
parameters: {l0: 15, l1: 5, l2: 10, l3: 15, span: 180deg, T: 1.5, w: 2}
pairs:
  - {type: rotational, variables: [a], lower: ground, upper: crank}
  - type: rotational
    variables: [b]
    lower: {link: crank, marker: {translate: [l1, 0, 0]}}
    upper: coupler
  - type: rotational
    variables: [c]
    lower: {link: coupler, marker: {translate: [l2, 0, 0]}}
    upper: rocker
  - type: rotational
    variables: [d]
    lower: {link: ground, marker: {translate: [l0, 0, 0]}}
    upper: {link: rocker, marker: {translate: [l3, 0, 0]}}
drive: {a: 45deg, b: 0.40727, c: -2.21875}
motions:
  sweep:
    keyframes: [{a: 0deg}, {a: span}, {a: span / 2}]
    resolution: [6, 3]
    cycle_time: 2 * T
    trace: [{link: coupler, point: [0, w, 0]}]
  broken:
    keyframes: [{a: 0deg}, {a: 1 / (l1 - 5)}]
"""


def model_file(tmp_path):
    path = tmp_path / "span_rocker.yaml"
    path.write_text(MODEL)
    return path


def test_motion_values_match_the_expressions_and_survive_pickling(tmp_path) -> None:
    lk = linkc.compile_file(model_file(tmp_path))
    spec = motion_from_document(lk, "sweep")
    assert [kf["a"] for kf in spec.keyframes] == [0.0, math.pi, math.pi / 2]
    assert spec.resolution == (6, 3) and spec.cycle_time == 3.0
    assert spec.traces[0].point == (0.0, 2.0, 0.0)
    loaded = serial.loads(serial.dumps(lk))
    assert "resolved" not in loaded.__dict__  # still deferred: the numbers come pickled
    assert motion_from_document(loaded, "sweep") == spec
    assert motion_names(loaded) == ["sweep", "broken"]
    assert "resolved" not in loaded.__dict__
    assert loaded.expression_values() == lk.expression_values()


def test_overridden_parameters_move_the_keyframes(tmp_path) -> None:
    res = run_cli(["animate", model_file(tmp_path), "--motion", "sweep", "--param",
                   "span=90deg", "--json", "-"])
    assert res.exit_code == 0, res.stderr
    frames = json.loads(res.stdout)["frames"]
    assert len(frames) == 10
    assert abs(frames[6]["variables"]["a"] - math.pi / 2) < 1e-12
    assert abs(frames[-1]["variables"]["a"] - math.pi / 4) < 1e-12


def test_a_keyframe_that_does_not_evaluate_is_located(tmp_path) -> None:
    path = model_file(tmp_path)
    res = run_cli(["animate", path, "--motion", "broken", "--json", "-"])
    assert res.exit_code == 1
    line = MODEL.splitlines().index("    keyframes: [{a: 0deg}, {a: 1 / (l1 - 5)}]") + 1
    assert f"{path.name}:{line}:" in res.stderr and "error" in res.stderr
    assert "Traceback" not in res.stderr

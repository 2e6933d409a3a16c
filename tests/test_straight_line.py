"""Closed-form programs as generated code (linkc/numeric/straight_line.py): the same bits as
the interpreter they replace, on arms written fresh here (another joint order, rotated
markers, a prismatic joint) and the PUMA; pickled as their text; what `linkc ik` keeps of a
derivation (IKSummary) answers targets without sympy, the same bytes as the solution."""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS

import linkc
from linkc.symbolic.ik import solve_model_ik
from linkc.symbolic.ik_report import summarize, target_values
from linkc.symbolic.program import evaluate_expression, evaluate_program, straight_line

WRIST_ARM = """\
linkc: 1
name: Gantry_wrist
workbench: frame
parameters: {h: 0.35, off: 0.12, t: 0.08}
pairs:
  - {type: prismatic, name: lift, variables: [z0], lower: frame, upper: carriage}
  - type: rotational
    name: turn
    variables: [a1]
    lower: {link: carriage, marker: {translate: [off, 0, h], rotate: {axis: y, angle: 90deg}}}
    upper: arm
  - type: rotational
    name: bend
    variables: [a2]
    lower: {link: arm, marker: {translate: [0, 0.3, 0], rotate: {axis: x, angle: -90deg}}}
    upper: hand
drive: {z0: 0.2, a1: 0.3, a2: -0.4}
"""


def _arm(tmp_path: Path) -> linkc.Linkage:
    path = tmp_path / "gantry.yaml"
    path.write_text(WRIST_ARM)
    return linkc.compile_file(path)


def _solutions(tmp_path: Path):
    puma = linkc.compile_file(MODELS / "puma560.yaml")
    yield "puma", solve_model_ik(puma, "link0", "link6", samples=60)
    arm = _arm(tmp_path)
    yield "gantry", solve_model_ik(arm, "frame", "hand", end_marker=np.array(
        [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0.05], [0, 0, 0, 1.0]]), position_only=True,
        samples=60)


def test_generated_code_gives_the_interpreters_bits(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    for name, found in _solutions(tmp_path):
        sol = found.solution
        assert not sol.unsolved, name
        values = dict(sol.parameters)
        for u in sol.unknowns:
            values[u.name] = rng.uniform(-2.5, 2.5, 300)
        free, repl, reduced = sol._fk_program
        env = {s: np.asarray(values[s.name], dtype=float) for s in free}
        for sym, expr in repl:  # the interpreter, written out here
            env[sym] = evaluate_expression(expr, env)
        want = np.stack([np.broadcast_to(evaluate_expression(e, env), (300,)) for e in reduced])
        got = sol.compiled_forward(values)
        assert np.array_equal(got[:, :3, :].reshape(300, 12).T, want), name
        targets = got
        a = sol.compiled_program.evaluate(targets, sol._inputs(None))
        b = evaluate_program(sol.program, targets, sol._inputs(None))
        assert np.array_equal(a, b, equal_nan=True), name
        assert np.isfinite(a).any(axis=(1, 2)).all()  # every target has a real branch
        # one of the branches gives back the joint values that made the target
        joints = np.stack([values[u.name] for u in sol.unknowns], axis=1)
        wrapped = [np.angle(np.exp(1j * joints[:, k])) if angle else joints[:, k]
                   for k, angle in enumerate(sol.angle_unknowns)]
        gap = np.nanmin(np.abs(a - np.stack(wrapped, axis=1)[:, None, :]).max(axis=2), axis=1)
        assert gap.max() < 1e-7, name


def test_code_is_pickled_as_its_text_and_runs_again() -> None:
    import sympy as sp

    x, y = sp.symbols("x y", real=True)
    t = sp.Symbol("t", real=True)
    code = straight_line([x, y], [(t, sp.sqrt(x**2 + y**2))],
                         [sp.atan2(y, x) + t / 2, t**3, sp.nan, sp.pi * x])
    xs, ys = np.array([1.0, -2.0]), np.array([0.5, 3.0])
    first = code(xs, ys)
    again = pickle.loads(pickle.dumps(code))
    assert again._run is None and "def run(" in again.source
    for a, b in zip(first, again(xs, ys), strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)
    r = np.hypot(xs, ys)
    assert np.allclose(first[0], np.arctan2(ys, xs) + r / 2, rtol=1e-15)
    assert np.allclose(first[1], r**3) and np.isnan(first[2]) and np.allclose(first[3],
                                                                             np.pi * xs)


def test_unwritable_expressions_fall_back_to_the_interpreter() -> None:
    import sympy as sp

    x = sp.Symbol("x", real=True)
    assert straight_line([x], [], [sp.gamma(x)]) is None  # no numpy function for it
    assert straight_line([], [], [x]) is None  # a symbol that is not an argument


def test_summary_answers_targets_as_the_solution_does(tmp_path: Path) -> None:
    for name, found in _solutions(tmp_path):
        summary = pickle.loads(pickle.dumps(summarize(found)))
        ref = found.solution
        rng = np.random.default_rng(3)
        values = dict(ref.parameters)
        for u in ref.unknowns:
            values[u.name] = rng.uniform(-2, 2, 4)
        for target in ref.forward(values):
            mine = summary.target_values(target)
            theirs = target_values(found, target)
            assert mine is not None, name
            assert np.array_equal(mine.q, theirs.q, equal_nan=True)
            assert np.array_equal(mine.errors, theirs.errors, equal_nan=True)
        far = np.eye(4)
        far[:3, 3] = 1e3  # out of reach: no branch is real, the solution says why
        assert summary.target_values(far) is None


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX paths")
def test_warm_ik_answers_and_errors_as_cold(tmp_path: Path, monkeypatch) -> None:
    from conftest import run_cli

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("LINKC_NO_CACHE", raising=False)
    model = tmp_path / "gantry.yaml"
    model.write_text(WRIST_ARM)
    args = ["ik", str(model), "--base", "frame", "--end", "hand", "--end-marker", "0.1,0,0.05",
            "--position-only", "--samples", "100"]
    found = dict(_solutions(tmp_path))["gantry"].solution
    reach = found.forward({**found.parameters, "z0": 0.1, "a1": 0.7, "a2": -1.1})[0, :3, 3]
    point = ",".join(repr(float(v)) for v in reach)
    runs = [run_cli([*args, "--target", point, "--json"]) for _ in range(2)]
    assert runs[0].exit_code == runs[1].exit_code == 0, runs[0].stderr
    assert runs[0].stdout == runs[1].stdout
    far = [run_cli([*args, "--target", "30,20,50"]) for _ in range(2)]
    assert far[0].exit_code == far[1].exit_code == 1
    assert "out of reach" in far[0].stderr and far[0].stderr == far[1].stderr
    out = tmp_path / "gantry_ik.py"
    emitted = run_cli([*args, "--emit", "python", "-o", str(out)])
    assert emitted.exit_code == 0, emitted.stderr
    assert "def solve(" in out.read_text()

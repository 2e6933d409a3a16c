"""``linkc ik``: PUMA 560 (8 branches, verified, --target, --emit python), the five-axis mill,
unreachable targets, unsolvable chains and the target syntax."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import MODELS, compiled, run_cli

from linkc.cli.grammar import transform_from_text
from linkc.errors import UsageError
from linkc.expr import evaluate, parse_expression
from linkc.symbolic.closed_form import wrap_angles
from linkc.symbolic.ik_summary import rpy_matrix

PUMA = str(MODELS / "puma560.yaml")
MILL = str(MODELS / "five_axis_mill.yaml")
Q_GEN = {"q1": 0.3, "q2": -0.5, "q3": 0.8, "q4": 0.4, "q5": 1.1, "q6": -0.6}


def _linkc(*args: str):
    """``linkc ARGS`` in-process."""
    return run_cli(list(args))


def _relative(linkage, values, base: str, end: str) -> np.ndarray:
    """``T_base_end`` at the given driving values (numeric forward kinematics)."""
    x = linkage.reference.x.copy()
    for name, v in values.items():
        x[linkage.index[name]] = v
    t = linkage.link_transforms(linkage.reference.with_x(x))
    b, e = t[linkage.link_index[base]], t[linkage.link_index[end]]
    return np.linalg.inv(b) @ e


def _numbers(m: np.ndarray) -> str:
    return ",".join(repr(float(v)) for v in m.ravel())


@pytest.fixture(scope="module")
def puma_run(tmp_path_factory):
    """One CLI run: JSON, a target and the generated module."""
    target = _relative(compiled("puma560.yaml"), Q_GEN, "link0", "link6")
    out = tmp_path_factory.mktemp("ik") / "puma_ik.py"
    proc = _linkc("ik", PUMA, "--end", "link6", "--base", "link0", "--json",
                  "--target", _numbers(target), "--emit", "python", "-o", str(out))
    assert proc.exit_code == 0, proc.stderr
    return json.loads(proc.stdout), target, out


def test_puma_cli_finds_all_eight_verified_branches(puma_run):
    doc, _, _ = puma_run
    assert doc["solved"] and doc["unsolved"] == {}
    assert doc["unknowns"] == ["q1", "q2", "q3", "q4", "q5", "q6"]
    assert len(doc["branches"]) == 8
    assert [s["template"] for s in doc["steps"]][:2] == ["T3", "T9"]
    ver = doc["verification"]
    assert ver["samples"] == 1000 and ver["tolerance"] == 1e-9
    assert ver["ok"] and ver["failing_branches"] == [] and ver["generating_found"] == 1000
    for br in doc["branches"]:
        assert br["verified"]
        assert br["verification"]["failures"] == 0
        assert br["verification"]["max_error"] < 1e-9


def test_puma_json_expressions_parse_back_and_evaluate(puma_run):
    doc, target, _ = puma_run
    names = ("x1", "x2", "x3", "y1", "y2", "y3", "z1", "z2", "z3", "O1", "O2", "O3")
    cols = {n: (i % 3, i // 3) for i, n in enumerate(names)}
    base = {**doc["parameters"], **{n: float(target[i, j]) for n, (i, j) in cols.items()}}
    found = doc["target"]["branches"]
    for br, numeric in zip(doc["branches"], found, strict=True):
        if numeric is None:
            continue
        values = dict(base)
        for name, text in br["values"].items():
            values[name] = evaluate(parse_expression(text), values)
        got = np.array([values[u] for u in doc["unknowns"]])
        want = np.array([numeric["values"][u] for u in doc["unknowns"]])
        assert np.abs(wrap_angles(got - want)).max() < 1e-9


def test_puma_target_contains_the_generating_values(puma_run):
    doc, _, _ = puma_run
    real = [b for b in doc["target"]["branches"] if b is not None]
    assert len(real) == 8  # a generic target reachable in all eight configurations
    assert max(b["fk_error"] for b in real) < 1e-9
    gen = np.array([Q_GEN[u] for u in doc["unknowns"]])
    dist = [np.abs(wrap_angles(np.array([b["values"][u] for u in doc["unknowns"]]) - gen)).max()
            for b in real]
    assert min(dist) < 1e-9
    assert all(-math.pi < v <= math.pi for b in real for v in b["values"].values())


RUNNER = r"""
import sys, json
sys.modules["sympy"] = None  # any import of sympy fails
import numpy as np
sys.path.insert(0, sys.argv[1])
import puma_ik
T = np.array(json.loads(sys.argv[2]))
print(json.dumps({"q": np.where(np.isnan(puma_ik.solve(T)), 99.0, puma_ik.solve(T)).tolist(),
                  "branches": len(puma_ik.BRANCHES)}))
"""


def test_generated_module_imports_with_numpy_alone_and_agrees_with_target(puma_run):
    doc, target, module = puma_run
    proc = subprocess.run([sys.executable, "-c", RUNNER, str(module.parent),
                           json.dumps(target.tolist())], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["branches"] == 8
    q = np.array(out["q"])[0]
    for b, numeric in enumerate(doc["target"]["branches"]):
        want = np.array([numeric["values"][u] for u in doc["unknowns"]])
        assert np.abs(q[b] - want).max() < 1e-9


def test_unreachable_target_exits_1_with_the_failing_condition():
    proc = _linkc("ik", PUMA, "--end", "link6", "--base", "link0", "--samples", "10",
                  "--target", "5000,0,0,0,0,0")
    assert proc.exit_code == 1
    assert "Traceback" not in proc.stderr
    assert "out of reach" in proc.stderr
    line = proc.stderr.strip().splitlines()[0]
    assert line.startswith(f"{PUMA}:")
    assert ">= 0 fails" in line and "q2, q3 (T9)" in line
    loc = line.split(": error:")[0].split(":")
    assert int(loc[1]) > 0 and int(loc[2]) > 0  # the pair of q2


def test_five_axis_mill_inverse_kinematics_in_closed_form(tmp_path):
    proc = _linkc("ik", MILL, "--end", "tool", "--base", "Table", "--json")
    assert proc.exit_code == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["solved"] and doc["unknowns"] == ["x", "y", "z", "a", "c"]
    assert doc["verification"]["ok"] and doc["verification"]["generating_found"] == 1000
    assert all(b["verified"] for b in doc["branches"])
    assert {u for s in doc["steps"] for u in s["unknowns"]} == {"x", "y", "z", "a", "c"}
    gen = {"x": 120.0, "y": -80.0, "z": -150.0, "a": math.radians(-30), "c": math.radians(90)}
    target = _relative(compiled("five_axis_mill.yaml"), gen, "Table", "tool")
    again = _linkc("ik", MILL, "--end", "tool", "--base", "Table", "--json", "--samples",
                   "50", "--target", _numbers(target))
    assert again.exit_code == 0, again.stderr
    (hit,) = [b for b in json.loads(again.stdout)["target"]["branches"] if b is not None]
    assert hit["fk_error"] < 1e-12
    for name, v in gen.items():
        assert hit["values"][name] == pytest.approx(v, abs=1e-9)


def test_table_output_names_templates_and_branches():
    proc = _linkc("ik", MILL, "--end", "tool", "--base", "Table", "--samples", "20")
    assert proc.exit_code == 0, proc.stderr
    assert "T12" in proc.stdout and "verified on 20 random reachable targets" in proc.stdout


def test_unsolvable_chain_reports_the_remaining_unknowns():
    proc = _linkc("ik", MILL, "--end", "tool", "--base", "Table", "--no-base-templates")
    assert proc.exit_code == 1
    assert "Traceback" not in proc.stderr
    assert "cannot solve x, y, z, a, c in closed form: no template matches" in proc.stderr
    assert proc.stderr.startswith(f"{MILL}:")


def test_usage_errors_exit_2():
    bad_link = _linkc("ik", PUMA, "--end", "link7", "--base", "link0")
    assert bad_link.exit_code == 2 and "did you mean 'link6'" in bad_link.stderr
    no_out = _linkc("ik", PUMA, "--end", "link6", "--base", "link0", "--emit", "python")
    assert no_out.exit_code == 2 and "needs -o" in no_out.stderr
    bad_unknown = _linkc("ik", PUMA, "--end", "link3", "--base", "link0", "--unknowns", "q5")
    assert bad_unknown.exit_code == 2 and "does not occur in the chain" in bad_unknown.stderr


def test_transform_text_forms():
    m = transform_from_text("1, 2, d, 90deg, 0, pi/2", {"d": 3.0}, "--target")
    assert np.allclose(m, rpy_matrix(1, 2, 3, math.pi / 2, 0, math.pi / 2))
    assert np.allclose(m[:3, :3] @ [0, 1, 0], [0, 0, 1])  # Rz(90) Rx(90): y -> z
    assert np.allclose(transform_from_text("1,2,3", {}, "--target"), rpy_matrix(1, 2, 3, 0, 0, 0))
    flat = transform_from_text(",".join(map(str, np.eye(4).ravel())), {}, "--target")
    assert np.array_equal(flat, np.eye(4))
    assert transform_from_text("atan2(1, 1), 0, 0", {}, "--t")[0, 3] == pytest.approx(math.pi / 4)
    with pytest.raises(UsageError, match="16 numbers"):
        transform_from_text("1,2", {}, "--target")
    with pytest.raises(UsageError, match="proper rotation"):
        transform_from_text(",".join(["2"] * 12 + ["0", "0", "0", "1"]), {}, "--target")
    with pytest.raises(UsageError) as err:  # a malformed option: exit 2
        transform_from_text("1, 2, 3 +", {}, "--target")
    assert err.value.location.file == "<--target>" and err.value.location.column >= 6

"""``linkc ik`` on serial arms: the JSON (structure, branches as ordered intermediates and
unknowns, conditions, verification), ``--free``, ``--method``, ``--budget``, ``--param``,
the generated module, and byte-identical output across processes."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from arms import check_branches, forward
from conftest import MODELS, ROOT, run_cli
from test_arm_ik import PANDA, PUMA, UR5

from linkc.expr import evaluate, parse_expression

REAL_PUMA = str(MODELS / "puma560_rtb.yaml")
UR5_MODEL = str(MODELS / "ur5.yaml")
PANDA_MODEL = str(MODELS / "panda.yaml")
TARGET_NAMES = ("x1", "x2", "x3", "y1", "y2", "y3", "z1", "z2", "z3", "O1", "O2", "O3")


def _numbers(m: np.ndarray) -> str:
    return ",".join(repr(float(v)) for v in m.ravel())


def _target_values(t: np.ndarray) -> dict[str, float]:
    return {n: float(t[i % 3, i // 3]) for i, n in enumerate(TARGET_NAMES)}


@pytest.fixture(scope="module")
def puma_doc():
    q = np.array([[0.3, -0.5, 0.8, 0.4, 1.1, -0.6]])
    target = forward(PUMA, q)[0]
    res = run_cli(["ik", REAL_PUMA, "--base", "link0", "--end", "link6", "--json",
                   "--samples", "300", "--target", _numbers(target)])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout), target, q[0]


def test_real_puma_json_structure_and_verification(puma_doc):
    doc, _, _ = puma_doc
    assert doc["solved"] and doc["method"] == "subproblems"
    st = doc["structure"]
    assert st["name"] == "spherical_wrist_2_parallel" and st["zero_parameters"] == []
    assert st["joints"] == {f"t{i}": f"q{i}" for i in range(1, 7)}
    assert [s.split(":")[0] for s in st["subproblems"]] == ["q1", "q3", "q2", "q5", "q4", "q6"]
    kinds = {s["kind"] for s in doc["steps"]}
    assert kinds == {"intermediate", "subproblem"}
    assert [s["template"] for s in doc["steps"] if s["kind"] == "subproblem"] == \
        ["SP4", "SP3", "SP1", "SP4", "SP1", "SP1"]
    assert len(doc["branches"]) == 8
    assert doc["verification"]["ok"] and doc["verification"]["generating_found"] == 300
    for br in doc["branches"]:
        assert br["verified"] and br["templates"] == ["SP4", "SP3", "SP1", "SP4", "SP1", "SP1"]
        assert len(br["choices"]) == 3  # the branching steps: q1, q3, q5
        assert any(">= 0" in c for c in br["conditions"])
        assert br["degenerate"] and all(c.endswith("!= 0") for c in br["degenerate"])
    assert sorted(tuple(b["choices"]) for b in doc["branches"]) == \
        [(i, j, k) for i in (0, 1) for j in (0, 1) for k in (0, 1)]


def test_branch_sequences_parse_back_and_give_the_target_values(puma_doc):
    """Each branch is an ordered list of named intermediates and unknowns; evaluated in order
    from the printed text by linkc's own parser, it gives the ``--target`` values."""
    doc, target, q = puma_doc
    base = {**doc["parameters"], **_target_values(target)}
    hits = 0
    for br, numeric in zip(doc["branches"], doc["target"]["branches"], strict=True):
        assert numeric is not None  # a generic target: all eight configurations reach it
        values = dict(base)
        names = [e["name"] for e in br["sequence"]]
        assert len(names) == len(set(names))
        assert [e["name"] for e in br["sequence"] if e["kind"] == "unknown"] == \
            ["q1", "q3", "q2", "q5", "q4", "q6"]
        for entry in br["sequence"]:
            values[entry["name"]] = evaluate(parse_expression(entry["value"]), values)
        got = np.array([values[u] for u in doc["unknowns"]])
        want = np.array([numeric["values"][u] for u in doc["unknowns"]])
        assert np.abs(np.angle(np.exp(1j * (got - want)))).max() < 1e-9
        assert numeric["fk_error"] < 1e-9
        hits += np.abs(np.angle(np.exp(1j * (want - q)))).max() < 1e-9
    assert hits == 1


def test_param_a3_zero_keeps_the_structure_and_symbols():
    res = run_cli(["ik", REAL_PUMA, "--base", "link0", "--end", "link6", "--json",
                   "--samples", "100", "--param", "a3=0"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["parameters"]["a3"] == 0.0
    assert doc["structure"]["name"] == "spherical_wrist_2_parallel"
    assert doc["structure"]["zero_parameters"] == []  # a3 = 0 does not change the structure
    assert doc["verification"]["ok"]


def test_ur5_cli_eight_verified_branches_and_method_option():
    res = run_cli(["ik", UR5_MODEL, "--base", "base", "--end", "tool0", "--json",
                   "--samples", "200", "--method", "subproblems"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["structure"]["name"] == "three_parallel_2_intersecting"
    assert [b["verified"] for b in doc["branches"]] == [True] * 8
    table = run_cli(["ik", UR5_MODEL, "--base", "base", "--end", "tool0", "--samples", "20"])
    assert table.exit_code == 0
    assert "subproblems: three parallel axes" in " ".join(table.stdout.split())


def test_panda_free_joint_with_a_value_and_a_target():
    q = np.array([[0.2, -0.4, 0.3, -1.9, 0.5, 1.6, 0.4]])
    target = forward(PANDA, q)[0]
    res = run_cli(["ik", PANDA_MODEL, "--base", "link0", "--end", "hand", "--free", "q7=0.4",
                   "--json", "--samples", "100", "--target", _numbers(target)])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["free"] == ["q7"] and doc["parameters"]["q7"] == 0.4
    assert doc["unknowns"] == ["q1", "q2", "q3", "q4", "q5", "q6"]
    assert doc["structure"]["reversed"] and doc["structure"]["free"] == ["q7"]
    real = [b for b in doc["target"]["branches"] if b is not None]
    assert real
    best = min(np.abs(np.angle(np.exp(1j * (np.array([b["values"][u] for u in doc["unknowns"]])
                                            - q[0, :6])))).max() for b in real)
    assert best < 1e-9
    for b in real:
        joints = np.array([[*(b["values"][u] for u in doc["unknowns"]), 0.4]])
        assert np.abs(forward(PANDA, joints)[0] - target).max() < 1e-9


def test_cli_errors():
    free_q3 = run_cli(["ik", PANDA_MODEL, "--base", "link0", "--end", "hand", "--free", "q3",
                       "--samples", "10", "--method", "subproblems"])
    assert free_q3.exit_code == 1 and "no subproblem decomposition" in free_q3.stderr
    bad_free = run_cli(["ik", PANDA_MODEL, "--base", "link0", "--end", "hand", "--free", "q9"])
    assert bad_free.exit_code == 2 and "--free: 'q9'" in bad_free.stderr
    bad_method = run_cli(["ik", UR5_MODEL, "--base", "base", "--end", "tool0", "--method", "x"])
    assert bad_method.exit_code == 2 and "--method" in bad_method.stderr
    spent = run_cli(["ik", str(MODELS / "puma560.yaml"), "--base", "link0", "--end", "link6",
                     "--method", "templates", "--budget", "0"])
    assert spent.exit_code == 1 and "step budget of 0" in spent.stderr
    both = run_cli(["ik", str(MODELS / "five_axis_mill.yaml"), "--end", "tool", "--base", "Table",
                    "--no-base-templates"])
    assert both.exit_code == 1
    assert "no template matches" in both.stderr and "subproblems:" in both.stderr


RUNNER = r"""
import sys, json
sys.modules["sympy"] = None
import numpy as np
sys.path.insert(0, sys.argv[1])
import arm_ik
T = np.array(json.loads(sys.argv[2]))
q7 = np.array(json.loads(sys.argv[3]))
out = arm_ik.solve(T, q7=q7) if arm_ik.FREE else arm_ik.solve(T)
print(json.dumps({"q": np.where(np.isnan(out), 99.0, out).tolist(), "free": arm_ik.FREE,
                  "structure": arm_ik.STRUCTURE["name"]}))
"""


@pytest.mark.parametrize(("model", "table", "args"), [
    (UR5_MODEL, UR5, ["--base", "base", "--end", "tool0"]),
    (PANDA_MODEL, PANDA, ["--base", "link0", "--end", "hand", "--free", "q7"]),
], ids=["ur5", "panda-free-q7"])
def test_generated_module_needs_numpy_only_and_solves_batches(tmp_path, model, table, args):
    out = tmp_path / "arm_ik.py"
    res = run_cli(["ik", model, *args, "--samples", "0", "--emit", "python", "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    rng = np.random.default_rng(12)
    q = rng.uniform(-math.pi, math.pi, (50, len(table.rows)))
    targets = forward(table, q)
    proc = subprocess.run([sys.executable, "-c", RUNNER, str(tmp_path),
                           json.dumps(targets.tolist()), json.dumps(q[:, -1].tolist())],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    got = np.array(data["q"])
    assert got.shape == (50, 8, 6)
    dof = 6
    found = 0
    for k in range(50):
        for b in range(8):
            if got[k, b, 0] == 99.0:
                continue
            joints = np.concatenate([got[k, b], q[k, dof:]])[None]
            assert np.abs(forward(table, joints)[0] - targets[k]).max() < 1e-9
        found += bool((np.abs(np.angle(np.exp(1j * (got[k] - q[k, :dof])))).max(axis=1)
                       < 1e-9).any())
    assert found == 50


def _ik_subprocess(seed: str, *args: str) -> bytes:
    env = dict(os.environ, PYTHONHASHSEED=seed)
    proc = subprocess.run([sys.executable, "-m", "linkc", "ik", *args], capture_output=True,
                          timeout=600, check=False, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr.decode()
    return proc.stdout


def test_same_derivation_twice_is_byte_identical(tmp_path):
    """Two processes with different string hashing give the same JSON and the same module."""
    outs = []
    for seed in ("1", "2"):
        module = tmp_path / f"ur5_{seed}.py"
        doc = _ik_subprocess(seed, UR5_MODEL, "--base", "base", "--end", "tool0", "--json",
                             "--samples", "50", "--emit", "python", "-o", str(module))
        outs.append((doc, module.read_bytes()))
    assert outs[0][0] == outs[1][0]
    assert outs[0][1] == outs[1][1]
    assert b'"elapsed"' not in outs[0][0]  # no wall-clock numbers in the document


def test_solution_evaluates_the_same_as_the_check(tmp_path):
    """The library object behind the CLI reproduces targets for every branch (through the
    independent DH forward kinematics)."""
    from linkc.api import compile_file
    from linkc.symbolic.ik import solve_model_ik

    sol = solve_model_ik(compile_file(UR5_MODEL), "base", "tool0", samples=0).solution
    assert check_branches(sol, UR5, 200, seed=21).generating_found == 200

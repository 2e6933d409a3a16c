"""Generated numpy IK modules: standalone (no sympy) and equal to IKSolution.evaluate.

Their speed is measured in bench/bench_ik.py, never here.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from test_ik_puma import PARAMS, Q, puma_solution

from linkc.export.python_module import emit_python


@pytest.fixture(scope="module")
def puma():
    return puma_solution()


@pytest.fixture(scope="module")
def module_path(puma, tmp_path_factory):
    path = tmp_path_factory.mktemp("gen") / "puma_ik.py"
    path.write_text(emit_python(puma, name="puma560"))
    return path


def _targets(puma, n, seed=5):
    rng = np.random.default_rng(seed)
    joints = {q.name: rng.uniform(-np.pi, np.pi, n) for q in Q}
    return joints, puma.forward({**PARAMS, **joints})


RUNNER = r"""
import sys, json
sys.modules["sympy"] = None  # any import of sympy now fails
import numpy as np
sys.path.insert(0, sys.argv[1])
import puma_ik
T = np.load(sys.argv[2])
out = puma_ik.solve(T)
np.save(sys.argv[3], out)
print(json.dumps({"branches": len(puma_ik.BRANCHES), "unknowns": list(puma_ik.UNKNOWNS),
                  "single": list(puma_ik.solve(T[0]).shape),
                  "sympy": "sympy" in sys.modules and sys.modules["sympy"] is not None}))
"""


def test_generated_module_imports_with_numpy_alone_and_agrees(puma, module_path, tmp_path):
    _, targets = _targets(puma, 200)
    np.save(tmp_path / "T.npy", targets)
    proc = subprocess.run(
        [sys.executable, "-c", RUNNER, str(module_path.parent), str(tmp_path / "T.npy"),
         str(tmp_path / "out.npy")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert info == {"branches": 8, "unknowns": ["q1", "q2", "q3", "q4", "q5", "q6"],
                    "single": [1, 8, 6], "sympy": False}
    generated = np.load(tmp_path / "out.npy")
    reference = puma.evaluate(targets)
    assert generated.shape == reference.shape == (200, 8, 6)
    assert np.array_equal(np.isnan(generated), np.isnan(reference))
    assert np.nanmax(np.abs(generated - reference)) < 1e-8


def test_generated_module_branches_metadata_and_nan(puma, module_path):
    text = module_path.read_text()
    assert "import sympy" not in text and "from sympy" not in text
    namespace: dict = {}
    code = compile(text, str(module_path), "exec")
    exec(code, namespace)  # our own generated file, not user text
    assert [b["index"] for b in namespace["BRANCHES"]] == list(range(8))
    assert all(len(b["templates"]) == 5 for b in namespace["BRANCHES"])
    far = np.eye(4)
    far[:3, 3] = [0.0, 0.0, 9000.0]
    assert np.isnan(namespace["solve"](far)).all()


"""Closed-form benchmarks (issue 5): PUMA 560 derivation, batched IK evaluation over 100,000
targets, the resolved four-bar's 3,600-frame turn; side by side, when installed in a
throw-away virtualenv (``LINKC_BENCH_VENV``, default ``/tmp/benchvenv``; never a project
dependency), Robotics Toolbox for Python's analytic ``ikine_a`` on ``DH.Puma560()`` and
pylinkage 1.3's ``step_fast`` on the same four-bar.

Run: ``.venv/bin/python bench/bench_ik.py`` prints the results; ``--write`` also replaces the
"## Closed form (issue 5)" section of ``bench/RESULTS.md`` (other sections are left as they
are). The generated module's batched time per target is measured here (it used to be printed
by a test); its ratio to the interpreted program is measured in the same run.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "RESULTS.md"
SECTION = "## Closed form (issue 5)"
VENV_PYTHON = Path(os.environ.get("LINKC_BENCH_VENV", "/tmp/benchvenv")) / "bin" / "python"


def best_of(func, repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls (s)."""
    out = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        out = min(out, time.perf_counter() - start)
    return out


def puma_targets(solution, n: int, seed: int = 9) -> np.ndarray:
    rng = np.random.default_rng(seed)
    joints = {u.name: rng.uniform(-math.pi, math.pi, n) for u in solution.unknowns}
    return solution.forward({**solution.parameters, **joints})


def bench_puma() -> dict:
    from linkc.api import compile_file
    from linkc.export.python_module import emit_python
    from linkc.symbolic.ik import solve_model_ik

    linkage = compile_file(ROOT / "models" / "puma560.yaml")
    derivations = []
    for _ in range(2):
        start = time.perf_counter()
        model = solve_model_ik(linkage, "link0", "link6", samples=0)
        derivations.append(time.perf_counter() - start)
    sol = model.solution
    start = time.perf_counter()
    ver = sol.verify(n_samples=1000, seed=1)
    verify_time = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "puma_ik.py"
        path.write_text(emit_python(sol, name="puma560"))
        spec = importlib.util.spec_from_file_location("puma_ik", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)  # our generated module
        targets = np.ascontiguousarray(puma_targets(sol, 100_000))
        module.solve(targets[:10])
        generated = best_of(lambda: module.solve(targets), 3)
    interpreted = best_of(lambda: sol.evaluate(targets), 2)
    return {"derivation_s": derivations[0], "derivation_again_s": derivations[1],
            "branches": len(sol.branches),
            "verify_1000_s": verify_time, "verified": ver.ok,
            "generated_us": generated / 1e5 * 1e6, "interpreted_us": interpreted / 1e5 * 1e6}


def bench_fourbar() -> dict:
    from linkc.api import compile_file
    from linkc.numeric.motion import MotionSpec  # noqa: F401  (the numeric path, for contrast)
    from linkc.symbolic.closed_form import ClosedFormLinkage

    linkage = compile_file(ROOT / "models" / "fourbar.yaml")
    start = time.perf_counter()
    cf = ClosedFormLinkage(linkage)
    resolve_time = time.perf_counter() - start
    theta1 = math.pi / 4 + np.arange(3600) * (2 * math.pi / 3600)
    drivers = {"theta1": theta1}
    cf.solve(drivers)
    joints = best_of(lambda: cf.solve(drivers), 20)

    def with_transforms():
        x, p = cf.solve(drivers)
        cf.link_transforms(x, p)

    transforms = best_of(with_transforms, 10)
    x, p = cf.solve(drivers)
    return {"resolve_s": resolve_time, "joints_ms": joints * 1e3,
            "with_transforms_ms": transforms * 1e3,
            "max_residual": float(cf.residuals(x, p).max())}


RTB_SCRIPT = r"""
import json, time, warnings
warnings.filterwarnings("ignore")
start = time.perf_counter()
import numpy as np
import roboticstoolbox as rtb
from spatialmath import SE3
robot = rtb.models.DH.Puma560()
rng = np.random.default_rng(9)
qs = rng.uniform(-np.pi, np.pi, (2000, 6))
targets = [robot.fkine(q) for q in qs]
robot.ikine_a(targets[0])
setup = time.perf_counter() - start
best = float("inf")
for _ in range(2):
    t0 = time.perf_counter()
    for T in targets:
        robot.ikine_a(T)
    best = min(best, time.perf_counter() - t0)
print(json.dumps({"version": rtb.__version__, "setup_s": setup,
                  "per_target_us": best / len(targets) * 1e6, "targets": len(targets)}))
"""

PYLINKAGE_SCRIPT = r"""
import json, math, time
import numpy as np
import pylinkage
from pylinkage import Crank, Ground, Linkage, RRRDyad
try:
    import numba
    nb = numba.__version__
except ImportError:
    nb = None
a = Ground(0.0, 0.0, name="A")
d = Ground(15.0, 0.0, name="D")
crank = Crank(anchor=a, radius=5.0, angular_velocity=2 * math.pi / 3600,
              initial_angle=math.pi / 4, name="B")
rocker = RRRDyad(anchor1=crank.output, anchor2=d, distance1=10.0, distance2=15.0, name="C")
linkage = Linkage([a, d, crank, rocker], name="fourbar")
t0 = time.perf_counter()
traj = linkage.step_fast(iterations=3600)
first = time.perf_counter() - t0
best = float("inf")
for _ in range(20):
    t0 = time.perf_counter()
    linkage.step_fast(iterations=3600)
    best = min(best, time.perf_counter() - t0)
print(json.dumps({"version": pylinkage.__version__, "numba": nb, "first_s": first,
                  "warm_ms": best * 1e3, "nan": bool(np.isnan(traj).any())}))
"""


def external(script: str) -> dict | None:
    """Run ``script`` in the throw-away venv; None when it is missing or fails."""
    if not VENV_PYTHON.exists():
        return None
    proc = subprocess.run([str(VENV_PYTHON), "-c", script], capture_output=True, text=True,
                          timeout=900, check=False)
    if proc.returncode != 0:
        print(proc.stderr[-2000:], file=sys.stderr)
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])


def write_section(text: str) -> None:
    """Replace (or append) this benchmark's section of RESULTS.md."""
    old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
    start = old.find(SECTION)
    if start < 0:
        new = old.rstrip("\n") + "\n\n" + text
    else:
        nxt = old.find("\n## ", start + len(SECTION))
        new = old[:start] + text.rstrip("\n") + "\n" + ("\n" + old[nxt + 1:] if nxt >= 0 else "")
    RESULTS.write_text(new)


def main() -> None:
    load_before = os.getloadavg()
    rtb = external(RTB_SCRIPT)
    pyl = external(PYLINKAGE_SCRIPT)
    puma = bench_puma()
    four = bench_fourbar()
    load_after = os.getloadavg()
    lines = [
        SECTION,
        "",
        f"Run {time.strftime('%Y-%m-%d %H:%M')} on {platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}; "
        f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after (the machine is "
        "shared with other work: treat times as upper bounds). `bench/bench_ik.py`.",
        "",
        "| measurement | linkc | reference |",
        "|---|---|---|",
        f"| PUMA 560 IK derivation (8 branches, T3/T9/T2/T5/T6) | "
        f"{puma['derivation_s']:.2f} s first in the process, {puma['derivation_again_s']:.2f} s "
        "repeated (sympy caches warm) | "
        + (f"RTB {rtb['version']}: no derivation (hand-written `ikine_a`); import + model + "
           f"first call {rtb['setup_s']:.2f} s" if rtb else "RTB not installed") + " |",
        f"| verification of all branches, 1,000 reachable targets | "
        f"{puma['verify_1000_s']:.2f} s (ok: {puma['verified']}) | |",
        f"| PUMA IK, all 8 branches, per target (batch of 100,000), generated module | "
        f"{puma['generated_us']:.2f} us | "
        + (f"RTB `ikine_a` (one branch per call, {rtb['targets']} targets): "
           f"{rtb['per_target_us']:.0f} us" if rtb else "-") + " |",
        f"| same, `IKSolution.evaluate` (interpreted program) | "
        f"{puma['interpreted_us']:.2f} us "
        f"(generated module {puma['interpreted_us'] / puma['generated_us']:.1f}x faster) | |",
        f"| four-bar closed form: resolve (solve loop + verify branches) | "
        f"{four['resolve_s']:.2f} s | |",
        f"| four-bar 3,600-frame turn, joint values (`ClosedFormLinkage.solve`) | "
        f"{four['joints_ms']:.3f} ms | "
        + (f"pylinkage {pyl['version']} `step_fast` "
           f"({'numba ' + pyl['numba'] if pyl['numba'] else 'no numba'}): "
           f"{pyl['warm_ms']:.3f} ms warm, first call {pyl['first_s']:.2f} s"
           if pyl else "pylinkage not installed") + " |",
        f"| same plus every link's T_ground_link (3,600 x 5 4x4) | "
        f"{four['with_transforms_ms']:.3f} ms | |",
        "",
        f"Four-bar max closure residual over the turn: {four['max_residual']:.1e}. "
        "pylinkage computes 2-D joint positions only; linkc's times include all loop variables "
        "(and, in the second row, 3-D link frames).",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if "--write" in sys.argv[1:]:
        write_section(text)


if __name__ == "__main__":
    main()

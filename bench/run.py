"""Benchmarks of start-up, checking, compiling and posing (issues 2 and 3).

Run with ``make bench`` (or ``.venv/bin/python bench/run.py``). Prints a Markdown section;
``--write`` replaces the section "## Start-up, compile and pose" in ``bench/RESULTS.md``.
Wall times include the machine's load at the time: RESULTS.md records it (``os.getloadavg``).
Then runs the other ``bench/bench_*.py`` scripts, if any (with ``--write`` too when given:
each replaces its own section; without it nothing is written).
"""

from __future__ import annotations

import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINKC = [sys.executable, "-m", "linkc"]
HEADING = "## Start-up, compile and pose (issues 2 and 3)"
NOTE = """
Goals (issue 3): the Delta robot's `linkc compile` under 3 s including start-up
(LinkageDesigner took 4-14 s per loop-closing pair of it) and one Delta pose solve under 1 ms
after compilation (compile: met; pose: missed narrowly, about 7 kernel evaluations of 0.13 ms
each plus Newton bookkeeping). `linkc compile` wall time is mostly start-up (Python, sympy,
pydantic and numpy imports: about 1.1 s, see the crank-slider row) and, for the Delta, building
and printing its 15 symbolic closure equations (about 100 KB of text); the compilation itself
(assembly, ranks at sampled poses, loop-variable choice, redundancy check, kernel generation)
is the in-process column. A pose solve is continuation from the model's pose with the
generated straight-line kernel (`linkc/compiler/codegen.py`).
"""


def wall(cmd: list[str], repeat: int = 3) -> float:
    """Best wall time of ``cmd`` over ``repeat`` runs, in seconds."""
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       check=True, env={**os.environ, "LINKC_NO_CACHE": "1"})
        best = min(best, time.perf_counter() - t)
    return best


def pose_time(name: str) -> tuple[float, float, int]:
    """(compile seconds in-process, best single pose-solve seconds, mobility)."""
    import numpy as np

    import linkc
    from linkc.numeric.pose import solve_pose

    t = time.perf_counter()
    lk = linkc.compile_file(ROOT / "models" / name)
    compile_s = time.perf_counter() - t
    rng = np.random.default_rng(1)
    best = math.inf
    for _ in range(20):
        values = {v: float(lk.reference.x[lk.index[v]] + rng.normal(scale=0.02))
                  for v in lk.driving_variables}
        t = time.perf_counter()
        solve_pose(lk, values)
        best = min(best, time.perf_counter() - t)
    return compile_s, best, lk.mobility


def main() -> None:
    models = sorted(p.name for p in (ROOT / "models").glob("*.yaml"))
    lines = [HEADING, "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; load average at start {os.getloadavg()[0]:.1f}.", "",
             "| command | best wall time |", "| --- | --- |"]
    lines.append(f"| `linkc --help` | {wall(LINKC + ['--help'], 5) * 1e3:.0f} ms |")
    lines.append(f"| `linkc check models/` | {wall(LINKC + ['check', 'models/'], 2):.2f} s |")
    lines += ["", "| model | `linkc compile` wall (incl. start-up) | compile in-process | "
              "one pose solve | mobility |", "| --- | --- | --- | --- | --- |"]
    with tempfile.TemporaryDirectory() as out:  # the JSON into a private file, never a device
        for name in models:
            w = wall(LINKC + ["compile", f"models/{name}", "-o", str(Path(out) / "m.json"),
                              "--force"], 2)
            c, p, mob = pose_time(name)
            lines.append(f"| {name} | {w:.2f} s | {c:.2f} s | {p * 1e3:.2f} ms | {mob} |")
    lines += ["", f"Load average at end {os.getloadavg()[0]:.1f}.", "", " ".join(NOTE.split()), ""]
    text = "\n".join(lines)
    print(text)
    if "--write" in sys.argv[1:]:
        path = ROOT / "bench" / "RESULTS.md"
        old = path.read_text() if path.exists() else "# Benchmark results\n\n"
        pattern = re.compile(re.escape(HEADING) + r".*?(?=^## |\Z)", re.S | re.M)
        new = pattern.sub(text + "\n", old) if pattern.search(old) else old.rstrip() + \
            "\n\n" + text + "\n"
        path.write_text(new)
    for script in sorted((ROOT / "bench").glob("bench_*.py")):
        print(f"\n### {script.name}\n", flush=True)
        write = ["--write"] if "--write" in sys.argv[1:] else []
        subprocess.run([sys.executable, str(script), *write], cwd=ROOT, check=False)


if __name__ == "__main__":
    main()

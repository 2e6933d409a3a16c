"""Start-up and writer overheads of the command line against bare peers (issue 11).

Run with ``.venv/bin/python bench/bench_startup.py`` (``--write`` replaces the section
"## Start-up and writers against peers (issue 11)" of ``bench/RESULTS.md``). Every figure is
the best wall time of several runs of a whole process, measured side by side in one run,
and reported as a ratio to its peer: ``linkc --help`` to ``python -c "import typer"``,
``linkc pose`` to ``python -c "import numpy, yaml"``, a 3,600-frame ``animate --json`` to a
2-frame one (the writer's cost per frame).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Start-up and writers against peers (issue 11)"
PY = [sys.executable]
LINKC = [sys.executable, "-m", "linkc"]


def best(cmd: list[str], repeat: int = 5) -> float:
    out = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True, cwd=ROOT)
        out = min(out, time.perf_counter() - t)
    return out


def best_pair(first: list[str], second: list[str], repeat: int = 15) -> tuple[float, float]:
    """Best wall times of two commands run alternately (the load changes by the second)."""
    a = b = math.inf
    for _ in range(repeat):
        a, b = min(a, best(first, 1)), min(b, best(second, 1))
    return a, b


def help_prose() -> str:
    """``linkc --version`` and ``linkc CMD --help``, each against ``import typer`` run
    alternately with it."""
    typer_cmd = PY + ["-c", "import typer"]
    times = []
    for args in (["--version"], ["schema", "--help"], ["pose", "--help"],
                 ["sweep", "--help"]):
        peer, t = best_pair(typer_cmd, LINKC + args, 9)
        times.append(f"`linkc {' '.join(args)}` {t:.3f} s ({t / peer:.1f}x)")
    return ("`--help` lists the commands from a table without importing any command module "
            "or rich, and every command's `--help` is drawn in typer's rich layout without "
            "rich (`linkc/cli/plain_help.py`; what it cannot draw exactly is left to typer: "
            "`sweep --help`, whose `trace:LINK:x,y,z` rich turns into an emoji); a command's "
            "module is imported when it runs or shows its help. Against `import typer` run "
            "alternately: " + ", ".join(times) + ".")


def main() -> str:
    load0 = os.getloadavg()[0]
    rows = []
    typer_s, help_s = best_pair(PY + ["-c", "import typer"], LINKC + ["--help"])
    rows.append(("`linkc --help`", help_s, "`python -c \"import typer\"`", typer_s, 1.5))
    help_note = help_prose()
    peer = best(PY + ["-c", "import numpy, yaml"])
    for model in ("fourbar", "delta_robot"):
        t = best(LINKC + ["pose", f"models/{model}.yaml", "--json"])
        rows.append((f"`linkc pose {model}` (no cache)", t, "`python -c \"import numpy, "
                     "yaml\"`", peer, 3.0))
    with tempfile.TemporaryDirectory() as tmp:
        def animate(frames: int) -> float:
            return best(LINKC + ["animate", "models/fourbar.yaml", "--drive",
                                 "theta1=0..360deg", "--frames", str(frames), "--json",
                                 str(Path(tmp) / f"m{frames}.json")], 3)
        two, many = animate(2), animate(3600)
    lines = [HEADING, "",
             "`bench/bench_startup.py`: best wall time of whole processes, side by side. "
             f"Load average {load0:.1f} at start, {os.getloadavg()[0]:.1f} at end "
             "(2 shared cores).", "",
             "| command | time | peer | peer time | ratio | goal |", "|---|---|---|---|---|---|"]
    for what, t, peer_name, peer_t, goal in rows:
        ratio = t / peer_t
        verdict = "met" if ratio <= goal else "missed"
        lines.append(f"| {what} | {t:.3f} s | {peer_name} | {peer_t:.3f} s | {ratio:.1f} | "
                     f"<= {goal:g} ({verdict}) |")
    lines += ["", help_note]
    extra = many - two
    lines += ["", f"`animate --json` of the four-bar: 3,600 frames {many:.3f} s, 2 frames "
              f"{two:.3f} s: the 3,598 more frames add {extra:.3f} s (goal <= 0.25 s: "
              f"{'met' if extra <= 0.25 else 'missed'}; JSON written by orjson from numpy "
              "arrays).", "",
              "Open: there is no compile cache yet, so every `pose` pays the imports (sympy, "
              "pydantic, numpy: most of its time) and the compile; the 3x goal needs a cached "
              "numeric-only linkage that loads without sympy.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    section = main()
    print(section)
    if "--write" in sys.argv[1:]:
        from results import write_section

        write_section(HEADING, section)

"""How compile and motion costs grow with the number of loops (issue 11).

Run with ``.venv/bin/python bench/bench_scaling.py`` (``--write`` replaces the section
"## Scaling with the number of loops (issue 11)" of ``bench/RESULTS.md``; ``--sizes 10,25``
for a quick run). Models from ``bench/scaling_models.py``: a ladder of N coupled four-bar
loops, N four-bars attached to one crank (independent loops), and the same-run baseline, a
serial chain of N links (no loop). Each (model, N) runs in a fresh process, which reports
compile time (load, validate, resolve, compile), the ``linkc compile`` JSON document (with
every loop's equation text), a 1,000-frame motion and its peak resident memory; each number
is the best of ``REPEAT`` processes. Exponents are fitted between N = 25 and N = 100
(cost ~ N^k).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Scaling with the number of loops (issue 11)"
SIZES = (10, 25, 50, 100, 200)
KINDS = ("ladder", "attached", "serial")
#: fresh processes per (model, N); each number is the best of them
REPEAT = 2

PROBE = r"""
import json, resource, sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[4])
import scaling_models as sm
kind, n, folder = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
path = getattr(sm, "write_" + kind)(folder, n)
import linkc
from linkc.export.json_out import compile_document
from linkc.numeric.motion import motion_from_document, solve_motion
t = time.perf_counter(); lk = linkc.compile_file(path); comp = time.perf_counter() - t
t = time.perf_counter(); compile_document(lk); js = time.perf_counter() - t
spec = motion_from_document(lk, "turn")
t = time.perf_counter(); m = solve_motion(lk, spec); mot = time.perf_counter() - t
assert m.frame_count == 1000 and float(m.residuals.max()) < 1e-9
print(json.dumps({"compile": comp, "json": js, "motion": mot,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def probe(kind: str, n: int, folder: Path, repeat: int = REPEAT) -> dict[str, float]:
    """The probe's numbers, each the best of ``repeat`` fresh processes (shared cores)."""
    best: dict[str, float] = {}
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", PROBE, kind, str(n), str(folder),
                              str(ROOT / "bench")], capture_output=True, text=True,
                             check=True, env={**os.environ, "PYTHONHASHSEED": "0"})
        got = json.loads(out.stdout.strip().splitlines()[-1])
        best = {k: min(v, best.get(k, math.inf)) for k, v in got.items()}
    return best


def exponent(results: dict[int, dict[str, float]], key: str, a: int = 25, b: int = 100) -> str:
    if a not in results or b not in results:
        return "-"
    return f"{math.log(results[b][key] / results[a][key]) / math.log(b / a):.2f}"


def cli_ratio(folder: Path, n: int) -> tuple[float, float]:
    """Whole-process ``linkc check`` and ``linkc compile`` of the N-ladder (best of 2)."""
    sys.path.insert(0, str(ROOT / "bench"))
    import scaling_models as sm

    path = sm.write_ladder(folder, n)
    linkc = [sys.executable, "-m", "linkc"]
    times = []
    for command in (["check", str(path)], ["compile", str(path)]):
        best = math.inf
        for _ in range(2):
            t = time.perf_counter()
            subprocess.run(linkc + command, capture_output=True, check=True,
                           env={**os.environ, "LINKC_NO_CACHE": "1"})  # the compile itself
            best = min(best, time.perf_counter() - t)
        times.append(best)
    return times[0], times[1]


def main(sizes: tuple[int, ...]) -> str:
    load0 = os.getloadavg()[0]
    table: dict[str, dict[int, dict[str, float]]] = {k: {} for k in KINDS}
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            for kind in KINDS:
                folder = Path(tmp) / f"{kind}{n}"
                folder.mkdir()
                table[kind][n] = probe(kind, n, folder)
                print(kind, n, table[kind][n], file=sys.stderr)
        ladder_n = 100 if 100 in sizes else max(sizes)
        check_s, compile_s = cli_ratio(Path(tmp), ladder_n)
    lines = [HEADING, "",
             f"`bench/bench_scaling.py`: fresh processes per model and size (best of {REPEAT}); "
             "times in seconds (in-process, after imports), peak RSS of the whole process. "
             "Load average "
             f"{load0:.1f} at start, {os.getloadavg()[0]:.1f} at end (2 shared cores).", "",
             "| model | N | compile | compile JSON | 1,000-frame motion | peak MB | "
             "compile / serial | motion / serial |", "|---|---|---|---|---|---|---|---|"]
    for kind in KINDS:
        for n in sizes:
            r, s = table[kind][n], table["serial"][n]
            lines.append(f"| {kind} | {n} | {r['compile']:.3f} | {r['json']:.3f} | "
                         f"{r['motion']:.3f} | {r['peak_mb']:.0f} | "
                         f"{r['compile'] / s['compile']:.2f} | {r['motion'] / s['motion']:.2f} |")
    lines += ["", "Exponents k (cost ~ N^k) between N = 25 and N = 100 (goal: <= 1.2):", "",
              "| model | compile | compile JSON | motion |", "|---|---|---|---|"]
    for kind in KINDS:
        lines.append(f"| {kind} | {exponent(table[kind], 'compile')} | "
                     f"{exponent(table[kind], 'json')} | {exponent(table[kind], 'motion')} |")
    lines += ["", "Motions of more than 32 unknowns use the sparse generated system and the "
              "block solver of `linkc/numeric/blocks.py`: the diagonal blocks of one dependency "
              "level and size (the attached four-bars: one level of N 2x2 blocks; the ladder: "
              "N levels of one block) are solved as one stacked batch, in closed form for "
              "blocks up to 3x3, and the false-root check reads the loops' poses without "
              "packing every link's transform. What still grows a little faster than N is "
              "the generated kernels' own evaluation (their temporaries outgrow the caches).",
              "", f"Whole process, the {ladder_n}-loop ladder: `linkc check` {check_s:.2f} s, "
              f"`linkc compile` {compile_s:.2f} s (ratio {compile_s / check_s:.2f}; goal <= 2).",
              ""]
    return "\n".join(lines)


if __name__ == "__main__":
    args = sys.argv[1:]
    sizes = SIZES
    if "--sizes" in args:
        sizes = tuple(int(v) for v in args[args.index("--sizes") + 1].split(","))
    from results import publish

    publish(HEADING, main(sizes))

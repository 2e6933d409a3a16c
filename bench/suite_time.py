"""Wall time of the whole test suite against older commits' suites, in the same run
(issue 10: "test suite wall time at most half of today's on the same machine").

Each peer suite runs from a clone of its commit with its own options: ``--old`` (default
42cea4b, "today" of issue 10) serial as it was run then, ``--base`` (default ``main``)
with ``-n 2``; this checkout's with ``-n 2`` (pytest-xdist, ``--dist loadgroup`` as in
pyproject.toml). All use this interpreter, each with its own folder first on
``PYTHONPATH``. They run alternately, ``--rounds`` times each (the load of a shared machine
changes by the minute): the load average is noted before and after each run.

Takes many minutes, so ``bench/run.py`` does not run it:
``.venv/bin/python bench/suite_time.py [--rounds N] [--old COMMIT] [--base COMMIT]
[--write]`` (``--write`` replaces the section "## Test suite wall time (issue 10)" of
``bench/RESULTS.md``).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Test suite wall time (issue 10)"


def load_average() -> float:
    return os.getloadavg()[0]


def run_suite(folder: Path, options: list[str]) -> dict:
    """One run of the suite in ``folder``: wall time (s), load before/after, pytest's summary
    counts (``passed``, ``failed``, ``skipped``, ...)."""
    env = {**os.environ, "PYTHONPATH": str(folder)}
    before, start = load_average(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-o",
                           "addopts=", *options], cwd=folder, env=env, capture_output=True,
                          text=True)
    wall = time.perf_counter() - start
    summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    counts = {word: int(n) for n, word in re.findall(r"(\d+) (\w+)", summary)}
    return {"wall": wall, "load": (before, load_average()), "counts": counts,
            "status": proc.returncode}


def describe(counts: dict) -> str:
    return ", ".join(f"{n} {word}" for word, n in counts.items() if word != "in")


def section(rows: list[tuple[str, int, dict]], names: dict[str, str]) -> str:
    lines = [HEADING, "",
             "`bench/suite_time.py`: " + ", ".join(f"{w} = {d}" for w, d in names.items())
             + "; run alternately on the same 2 shared cores.", "",
             "| round | suite | wall time | load before / after | tests |",
             "| --- | --- | --- | --- | --- |"]
    for which, k, r in rows:
        lines.append(f"| {k} | {which} | {r['wall']:.1f} s | {r['load'][0]:.1f} / "
                     f"{r['load'][1]:.1f} | {describe(r['counts'])} (exit {r['status']}) |")
    best = {w: min(r["wall"] for x, _, r in rows if x == w) for w in names}
    count = {w: sum(v for k, v in next(r for x, _, r in rows if x == w)["counts"].items()
                    if k in ("passed", "failed", "skipped", "xfailed")) for w in names}
    parts = [f"{w} {best[w]:.1f} s ({count[w]} tests, "
             f"{1000 * best[w] / max(count[w], 1):.0f} ms of wall time per test)" for w in names]
    ratios = [f"new/{w} {best['new'] / best[w]:.2f}" for w in names if w != "new"]
    lines += ["", f"Best of each: {'; '.join(parts)}. Ratios: {', '.join(ratios)}."]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--old", default="42cea4b")
    parser.add_argument("--base", default="main")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        suites = {}
        for which, commit, options in (("old", args.old, ["-q"]),
                                       ("base", args.base, ["-q", "-n", "2"])):
            folder = Path(tmp) / which
            subprocess.run(["git", "clone", "-q", str(ROOT), str(folder)], check=True)
            subprocess.run(["git", "checkout", "-q", commit], cwd=folder, check=True)
            suites[which] = (folder, options)
        suites["new"] = (ROOT, ["-q", "-n", "2", "--dist", "loadgroup"])
        for k in range(1, args.rounds + 1):
            for which, (folder, options) in suites.items():
                rows.append((which, k, run_suite(folder, options)))
                print(which, k, rows[-1][2], file=sys.stderr, flush=True)
    names = {"old": f"{args.old} (serial, its own options)",
             "base": f"{args.base} (`-n 2`)", "new": "this checkout (`-n 2`)"}
    from results import publish

    publish(HEADING, section(rows, names))


if __name__ == "__main__":
    main()

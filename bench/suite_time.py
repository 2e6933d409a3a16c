"""Wall time of the whole test suite against an older commit's suite, in the same run
(issue 10: "test suite wall time at most half of today's on the same machine").

The old suite runs from a clone of ``--old`` (default 42cea4b, "today" of issue 10) with its
own options (serial); the new one from this checkout with ``-n 2`` (pytest-xdist,
``--dist loadgroup`` as in pyproject.toml). Both use this interpreter, with their own
folder first on ``PYTHONPATH``. They run alternately, ``--rounds`` times each (the load of
a shared machine changes by the minute): the load average is noted before and after each.

Takes many minutes, so ``bench/run.py`` does not run it:
``.venv/bin/python bench/suite_time.py [--rounds N] [--old COMMIT] [--write]`` (``--write``
replaces the section "## Test suite wall time (issue 10)" of ``bench/RESULTS.md``).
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


def section(rows: list[tuple[str, int, dict]], old: str) -> str:
    lines = [HEADING, "",
             f"`bench/suite_time.py`: the suite of {old} (serial, its own options) and this "
             "one (`-n 2`), alternately, on the same 2 shared cores.", "",
             "| round | suite | wall time | load before / after | tests |",
             "| --- | --- | --- | --- | --- |"]
    for which, k, r in rows:
        lines.append(f"| {k} | {which} | {r['wall']:.1f} s | {r['load'][0]:.1f} / "
                     f"{r['load'][1]:.1f} | {describe(r['counts'])} (exit {r['status']}) |")
    best = {w: min(r["wall"] for x, _, r in rows if x == w) for w in ("old", "new")}
    count = {w: sum(v for k, v in next(r for x, _, r in rows if x == w)["counts"].items()
                    if k in ("passed", "failed", "skipped", "xfailed"))
             for w in ("old", "new")}
    lines += ["", f"Best of each: old {best['old']:.1f} s ({count['old']} tests, "
              f"{1000 * best['old'] / max(count['old'], 1):.0f} ms per test), new "
              f"{best['new']:.1f} s ({count['new']} tests, "
              f"{1000 * best['new'] / max(count['new'], 1):.0f} ms per test): ratio new/old "
              f"{best['new'] / best['old']:.2f}."]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--old", default="42cea4b")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(old)], check=True)
        subprocess.run(["git", "checkout", "-q", args.old], cwd=old, check=True)
        for k in range(1, args.rounds + 1):
            rows.append(("old", k, run_suite(old, ["-q"])))
            rows.append(("new", k, run_suite(ROOT, ["-q", "-n", "2", "--dist", "loadgroup"])))
            print(rows[-2][2], rows[-1][2], file=sys.stderr)
    from results import publish

    publish(HEADING, section(rows, args.old))


if __name__ == "__main__":
    main()

"""Benchmark of ``linkc sweep`` (issue 14): throughput on 100,000 four-bar designs against a
hand-vectorised numpy evaluation of the same measures, in the same run.

Designs: Latin-hypercube samples (seed 1) of the crank l1 in [1, 14] and the coupler l2 in
[5, 21] of ``models/fourbar.yaml``; measures ``full_rotation:theta1`` and ``range:theta3``
over the model's ``crank`` motion (73 frames of a crank turn).

The baseline is the four-bar's closed form written out in numpy for all designs and frames
at once: the crank turns fully when the distance of the crank pin to the rocker pivot stays
strictly between ``|l2 - l3|`` and ``l2 + l3``; theta3 = acos((l2^2 + l3^2 - BD^2) /
(2 l2 l3)) - pi on the model's branch, over the frames between the dead points (crank
angles where BD = l2 + l3 or |l2 - l3|) nearest the drive value (45 deg) either way.
The sweep evaluates the model's resolved closed form over designs x frames (the default
``--method auto``), and once more by batched continuation (``--method numeric``), knowing
nothing of four-bars either way; the bench checks that all give the same table.

Run ``.venv/bin/python bench/bench_sweep.py [--designs N] [--write]`` (``--write`` replaces
the section "## Sweep (issue 14)" of ``bench/RESULTS.md``).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Sweep (issue 14)"
MEASURES = ("full_rotation:theta1", "range:theta3")
NOTE = (
    "Since this change `linkc sweep` evaluates a model that has a resolved closed form from "
    "it (`--method auto`, the default; `linkc/design/closed*.py`): the units of the branch "
    "of the model's reference assembly, as numpy functions of whole arrays (parameters as "
    "per-design columns, driver values as per-frame rows, so every expression node is one "
    "operation over designs x frames, per-design factors computed once per design, blocks of "
    "128 designs so that the intermediates stay in cache). Its cost against the numpy "
    "baseline: the closed form is generic (the four-bar's dyad: two atan2, a sqrt and about "
    "30 array operations per frame and design where the baseline needs one acos and about "
    "25), plus what the numeric path's definitions need: the parameter path from the "
    "model's parameters (8 samples per design, for the continuation's angle unwrapping), "
    "the check for a lock between frames (a sampled margin's local minimum near zero is "
    "refined by a golden-section search), unwrapping along the motion and the masked "
    "reductions. The numeric path (`--method numeric`, batched Newton continuation per "
    "design: about 2.3 kernel evaluations, a 2x2 solve, a Hermite predictor and a branch "
    "check per frame and design) is kept for models without a closed form. The processes "
    "row is now dominated by the two workers' start-up (importing linkc, numpy and sympy, "
    "compiling the model and resolving its closed form in each): the evaluation itself is "
    "about as long as the serial row's.")


def baseline(l1: np.ndarray, l2: np.ndarray, l0: float = 15.0, l3: float = 15.0,
             frames: int = 73, start: int = 9) -> dict[str, np.ndarray]:
    """The measures by the four-bar's closed form, all designs and frames at once."""
    th = np.linspace(0.0, 2.0 * np.pi, frames)
    bd2 = l0 * l0 + l1[:, None] ** 2 - 2.0 * l0 * l1[:, None] * np.cos(th)[None]
    c = (l2[:, None] ** 2 + l3 * l3 - bd2) / (2.0 * l2[:, None] * l3)
    theta3 = np.arccos(np.clip(c, -1.0, 1.0)) - np.pi
    # dead points (coupler and rocker in line): the crank angles where |BD| = l2 + l3 or
    # |l2 - l3|; the branch reaches the frames between the nearest one either way
    t0 = th[start]
    folds = []
    for d in (l2 + l3, np.abs(l2 - l3)):
        cf = (l0 * l0 + l1 * l1 - d * d) / (2.0 * l0 * l1)
        a = np.where(np.abs(cf) <= 1.0, np.arccos(np.clip(cf, -1.0, 1.0)), np.nan)
        folds += [a, 2.0 * np.pi - a]
    folds = np.stack(folds, axis=1)  # (N, 4) in [0, 2 pi]
    ahead = np.where(folds > t0, folds, folds + 2.0 * np.pi)
    behind = np.where(folds < t0, folds, folds - 2.0 * np.pi)
    hi = np.nanmin(np.where(np.isnan(folds), np.inf, ahead), axis=1)
    lo = np.nanmax(np.where(np.isnan(folds), -np.inf, behind), axis=1)
    reach = (th[None] < hi[:, None]) & (th[None] > lo[:, None])
    lo = np.where(reach, theta3, np.inf).min(axis=1)
    hi = np.where(reach, theta3, -np.inf).max(axis=1)
    band_lo, band_hi = np.abs(l0 - l1), l0 + l1
    full = (band_lo > np.abs(l2 - l3)) & (band_hi < l2 + l3)
    return {"full_rotation:theta1": full.astype(float), "range:theta3:min": lo,
            "range:theta3:max": hi}


def sweep_job(designs: int, chunk: int, method: str):
    from linkc.design.job import Job, file_digest
    from linkc.design.space import Axis, DesignSpace

    model = str(ROOT / "models" / "fourbar.yaml")
    import linkc
    from linkc.numeric.motion import motion_from_document

    lk = linkc.compile_file(model)
    space = DesignSpace((Axis("l1", 1.0, 14.0), Axis("l2", 5.0, 21.0)), designs, 1)
    return Job(model, file_digest(model), space, MEASURES, (),
               motion_from_document(lk, "crank"), chunk, method)


def run_sweep(job, kind: str, repeat: int = 1) -> tuple[float, dict[str, np.ndarray]]:
    from linkc.design.job import columns
    from linkc.design.schedulers import Scheduler, run

    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        outcome = run(job, Scheduler(kind))
        best = min(best, time.perf_counter() - t)
        assert not outcome.interrupted
    return best, outcome.table(columns(job))


def _range_error(got: dict[str, np.ndarray], want: dict[str, np.ndarray]) -> float:
    return max(float(np.max(np.abs(got[k] - want[k]))) for k in ("range:theta3:min",
                                                                   "range:theta3:max"))


def main(designs: int) -> str:
    from linkc.design.job import plan_of

    closed = sweep_job(designs, 4096, "closed-form")
    numeric = sweep_job(designs, 4096, "numeric")
    plan_of(closed)  # compile (and resolve the closed form) in this process first
    plan_of(numeric)
    load0 = os.getloadavg()[0]
    values = closed.space.values(0, designs)
    l1, l2 = values[:, 0], values[:, 1]
    base_runs = []
    for _ in range(3):
        t = time.perf_counter()
        want = baseline(l1, l2)
        base_runs.append(time.perf_counter() - t)
    t_base = min(base_runs)
    t_closed, got = run_sweep(closed, "serial", 3)
    t_closed_p, got_p = run_sweep(closed, "processes")
    t_num, got_n = run_sweep(numeric, "serial")
    same = all(np.array_equal(got[k], got_p[k], equal_nan=True) for k in got)
    full_ok = np.array_equal(got["full_rotation:theta1"], want["full_rotation:theta1"])
    full_n = np.array_equal(got["full_rotation:theta1"], got_n["full_rotation:theta1"])
    err, err_n = _range_error(got, want), _range_error(got, got_n)
    load1 = os.getloadavg()[0]
    turning = int(got["full_rotation:theta1"].sum())

    def row(what: str, seconds: float) -> str:
        return (f"| {what} | {seconds:.2f} s | {designs / seconds:,.0f} | "
                f"{seconds / t_base:.1f} |")

    lines = [
        HEADING, "",
        f"`bench/bench_sweep.py`: {designs:,} four-bar designs (Latin hypercube, seed 1, "
        "l1 in [1, 14], l2 in [5, 21]; "
        f"{turning:,} turn fully), measures `{'`, `'.join(MEASURES)}` over the 73-frame crank "
        f"motion. Load average {load0:.1f} before, {load1:.1f} after (2 shared cores).", "",
        "| evaluation | wall time | designs/s | ratio to numpy |",
        "|---|---|---|---|",
        row("hand-vectorised numpy closed form (best of 3)", t_base),
        row("`linkc sweep` (closed form, the default), serial, batches of 4096 (best of 3)",
            t_closed),
        row("`linkc sweep` (closed form), processes (2 workers, incl. their start-up, "
            "compile and closed-form resolution)", t_closed_p),
        row("`linkc sweep --method numeric` (batched continuation), serial", t_num),
        "",
        f"Same table from serial and processes: {same}. Closed-form path against the numpy "
        f"baseline: `full_rotation` identical for every design: {full_ok}; largest difference "
        f"of `range:theta3` {err:.1e} rad. Against the numeric path: `full_rotation` "
        f"identical: {full_n}; largest difference of `range:theta3` {err_n:.1e} rad. Goal "
        f"(within 5x of numpy): {'met' if t_closed <= 5 * t_base else 'missed'} "
        f"({t_closed / t_base:.1f}x; the numeric path {t_num / t_base:.0f}x).",
        "",
        NOTE,
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    args = sys.argv[1:]
    n = int(args[args.index("--designs") + 1]) if "--designs" in args else 100_000
    from results import publish

    publish(HEADING, main(n))

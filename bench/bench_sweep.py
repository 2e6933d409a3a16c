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
The sweep solves every design by batched continuation (``linkc.design``), knowing nothing
of four-bars; the bench checks that both give the same table.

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
    "The sweep is generic (no four-bar formula): per frame and design about 2.3 evaluations "
    "of the generated kernel (6 sin/cos each) plus a 2x2 solve, a Hermite predictor, a "
    "false-root check and the branch check (sign of det J_u), against about 25 numpy "
    "operations of the closed form; designs are batched (one design per row, per-row "
    "parameter constants), about 50x faster than looping `solve_motion` per design. Designs "
    "next to their change point (l1 = l2 within 1e-3) used to jump to the other branch at "
    "crank angles 0 and 180 deg (3.2 rad differences on 2 of 100,000 designs); continuation "
    "now keeps the sign of det J_u. A closed-form path (evaluating the resolved closed form "
    "over designs x frames) is the way to the 5x goal; not built yet.")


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


def sweep_job(designs: int, chunk: int):
    from linkc.design.job import Job, file_digest
    from linkc.design.space import Axis, DesignSpace

    model = str(ROOT / "models" / "fourbar.yaml")
    import linkc
    from linkc.numeric.motion import motion_from_document

    lk = linkc.compile_file(model)
    space = DesignSpace((Axis("l1", 1.0, 14.0), Axis("l2", 5.0, 21.0)), designs, 1)
    return Job(model, file_digest(model), space, MEASURES, (),
               motion_from_document(lk, "crank"), chunk)


def run_sweep(job, kind: str) -> tuple[float, dict[str, np.ndarray]]:
    from linkc.design.job import columns
    from linkc.design.schedulers import Scheduler, run

    t = time.perf_counter()
    outcome = run(job, Scheduler(kind))
    seconds = time.perf_counter() - t
    assert not outcome.interrupted
    return seconds, outcome.table(columns(job))


def main(designs: int) -> str:
    from linkc.design.job import plan_of

    job = sweep_job(designs, 4096)
    plan_of(job)  # compile in this process first (not timed)
    load0 = os.getloadavg()[0]
    values = job.space.values(0, designs)
    l1, l2 = values[:, 0], values[:, 1]
    base_runs = []
    for _ in range(3):
        t = time.perf_counter()
        want = baseline(l1, l2)
        base_runs.append(time.perf_counter() - t)
    t_base = min(base_runs)
    t_serial, got = run_sweep(job, "serial")
    t_proc, got_p = run_sweep(job, "processes")
    same = all(np.array_equal(got[k], got_p[k], equal_nan=True) for k in got)
    full_ok = np.array_equal(got["full_rotation:theta1"], want["full_rotation:theta1"])
    err = max(float(np.max(np.abs(got[k] - want[k]))) for k in ("range:theta3:min",
                                                                  "range:theta3:max"))
    load1 = os.getloadavg()[0]
    turning = int(got["full_rotation:theta1"].sum())
    rate = designs / t_serial
    lines = [
        HEADING, "",
        f"`bench/bench_sweep.py`: {designs:,} four-bar designs (Latin hypercube, seed 1, "
        "l1 in [1, 14], l2 in [5, 21]; "
        f"{turning:,} turn fully), measures `{'`, `'.join(MEASURES)}` over the 73-frame crank "
        f"motion. Load average {load0:.1f} before, {load1:.1f} after (2 shared cores).", "",
        "| evaluation | wall time | designs/s | ratio to numpy |",
        "|---|---|---|---|",
        f"| hand-vectorised numpy closed form (best of 3) | {t_base:.2f} s | "
        f"{designs / t_base:,.0f} | 1 |",
        f"| `linkc sweep`, serial (batches of 4096) | {t_serial:.2f} s | {rate:,.0f} | "
        f"{t_serial / t_base:.1f} |",
        f"| `linkc sweep`, processes (2 workers, incl. their start-up and compile) | "
        f"{t_proc:.2f} s | {designs / t_proc:,.0f} | {t_proc / t_base:.1f} |",
        "",
        f"Same table from both schedulers: {same}. Agreement with the closed form: "
        f"`full_rotation` identical for every design: {full_ok}; largest difference of "
        f"`range:theta3` {err:.1e} rad. Goal: within 5x of numpy: "
        f"{'met' if t_serial <= 5 * t_base else 'missed'}.",
        "",
        NOTE,
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    args = sys.argv[1:]
    n = int(args[args.index("--designs") + 1]) if "--designs" in args else 100_000
    section = main(n)
    print(section)
    if "--write" in args:
        from results import write_section

        write_section(HEADING, section)

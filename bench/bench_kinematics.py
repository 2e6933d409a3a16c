"""Benchmark (issue 6): velocities and accelerations of the cardan shaft over 50 frames.

Goal: under 0.2 s after compilation (LinkageDesigner: 30.6 s for the poses alone, 5 s to
build the derivatives). Run: ``.venv/bin/python bench/bench_kinematics.py``.
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path

import numpy as np

from linkc.api import compile_file
from linkc.numeric import rates as R
from linkc.numeric.motion import motion_from_keyframes, solve_motion
from linkc.symbolic.derivatives import closed_form_rates

ROOT = Path(__file__).resolve().parent.parent


def best(fn, repeat: int = 7) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main() -> None:
    t0 = time.perf_counter()
    lk = compile_file(ROOT / "models" / "cardan_shaft.yaml",
                      {"phi2": math.radians(30), "psi1": math.radians(-31)})
    compile_s = time.perf_counter() - t0
    values = [{"q1": a} for a in np.linspace(0.0, 2 * math.pi, 50)]
    states = R.solve_frames(lk, values)

    def rates_only() -> None:
        kin = R.analyse(lk, states, 2)
        kin.link("link3", frame="link3")

    def poses_and_rates() -> None:
        # as `linkc kinematics --drive q1=0..360deg --frames 50 --order 2`
        spec = motion_from_keyframes(lk, [{"q1": 0.0}, {"q1": 2 * math.pi}], frames=50)
        kin = R.analyse(lk, solve_motion(lk, spec).frames, 2)
        kin.link("link3", frame="link3")

    def symbolic_rates() -> None:
        R.analyse(lk, states, 1, method=closed_form_rates)

    print(f"compile (with the 1 deg misalignment): {compile_s:.3f} s")
    for name, fn, rep in (("velocities + accelerations, 50 given poses", rates_only, 7),
                          ("50 poses + velocities + accelerations", poses_and_rates, 7)):
        lo, med = best(fn, rep)
        print(f"{name}: best {lo * 1e3:.1f} ms, median {med * 1e3:.1f} ms")
    t0 = time.perf_counter()
    symbolic_rates()
    print(f"closed-form velocities (build + 50 poses, first call): "
          f"{time.perf_counter() - t0:.2f} s")
    lo, med = best(symbolic_rates, 3)
    print(f"closed-form velocities, 50 poses (built): best {lo * 1e3:.1f} ms")


if __name__ == "__main__":
    main()

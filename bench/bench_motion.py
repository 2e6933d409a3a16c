"""Benchmarks of motions and export (issues 4 and 11).

Run with ``.venv/bin/python bench/bench_motion.py`` (``--write`` replaces the section
"## Motions and export (issue 4)" of ``bench/RESULTS.md``, appending it when missing).
Times are best / median wall times of several runs and include the machine's load, which is
recorded (``os.getloadavg``). The four-bar's full turn is also compared with its closed form
written out in numpy for all 3,600 frames at once (the floor of a vectorised solver),
measured alternately with it in the same run (issue 11: at most 10x).
"""

from __future__ import annotations

import math
import os
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Motions and export (issue 4)"


def timed(fn, repeat: int) -> tuple[float, float]:
    """(best, median) wall time of ``fn()`` in seconds."""
    fn()  # warm caches (constants, lazily built kernels)
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t)
    return min(runs), statistics.median(runs)


FOURBAR = dict(l0=15.0, l1=5.0, l2=10.0, l3=15.0)  # models/fourbar.yaml


def fourbar_closed_form(theta1, l0: float, l1: float, l2: float, l3: float):
    """(theta2, theta3) of the bundled four-bar's reference branch for crank angles
    ``theta1`` (F,), by triangle B-C-D of the crank pin B and the rocker pivot D."""
    import numpy as np

    dx, dy = l0 - l1 * np.cos(theta1), -l1 * np.sin(theta1)
    bd2 = dx * dx + dy * dy
    theta3 = np.arccos((l2 * l2 + l3 * l3 - bd2) / (2.0 * l2 * l3)) - np.pi
    at_b = np.arccos((l2 * l2 + bd2 - l3 * l3) / (2.0 * l2 * np.sqrt(bd2)))
    return np.arctan2(dy, dx) + at_b - theta1, theta3


def side_by_side(fns, repeat: int, clock=time.perf_counter) -> list[tuple[float, float]]:
    """(best, median) of each of ``fns``, run alternately so both see the same load."""
    for fn in fns:
        fn()
    runs: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, out in zip(fns, runs, strict=True):
            t = clock()
            fn()
            out.append(clock() - t)
    return [(min(r), statistics.median(r)) for r in runs]


def ms(pair: tuple[float, float]) -> str:
    return f"best {pair[0] * 1e3:.1f} ms, median {pair[1] * 1e3:.1f} ms"


def phase_times(fourbar, turn, runs: int = 30) -> dict[str, float]:
    """Best time of each phase of ``solve_motion(fourbar, turn)`` over ``runs`` solves,
    measured by timing the solver's own methods while it runs (seconds)."""
    from linkc.numeric import motion

    names = {"first frame (march from the reference)": (motion, "_first_frame"),
             "coarse pass (sequential march on floats)": (motion._Solver, "march"),
             "batched levels (Hermite predictions, column Newton)": (motion._Solver,
                                                                    "refine")}
    originals = {k: getattr(owner, attr) for k, (owner, attr) in names.items()}
    spent: dict[str, float] = {}

    def timed_call(key, fn):
        def call(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[key] = spent.get(key, 0.0) + time.perf_counter() - t
        return call

    best = {k: math.inf for k in names}
    best["whole solve"] = math.inf
    try:
        for key, (owner, attr) in names.items():
            setattr(owner, attr, timed_call(key, originals[key]))
        for _ in range(runs):
            spent.clear()
            t = time.perf_counter()
            motion.solve_motion(fourbar, turn)
            best["whole solve"] = min(best["whole solve"], time.perf_counter() - t)
            for key in names:
                best[key] = min(best[key], spent.get(key, 0.0))
    finally:
        for key, (owner, attr) in names.items():
            setattr(owner, attr, originals[key])
    return best


def floor_lines(fourbar, turn, closed: float) -> list[str]:
    """Where the numeric four-bar's time goes: the solver's phases (best of 30 solves, the
    methods timed while it runs) and one evaluation of the generated kernel over every
    frame, each as a multiple of the closed form's time ``closed``."""
    import numpy as np

    from linkc.numeric import columns
    from linkc.numeric.motion import solve_motion

    solved = solve_motion(fourbar, turn)
    cs = columns.for_linkage(fourbar)
    cols = [np.ascontiguousarray(solved.x[:, i]) for i in range(solved.x.shape[1])]
    kernel = timed(lambda: cs.evaluate(cols, solved.x.shape[0]), 20)[0]
    phases = phase_times(fourbar, turn)
    lines = ["Where the numeric four-bar's time goes (best of 30 solves; the phases timed "
             "while the solver runs):", "", "| piece | time | / closed form |", "|---|---|---|"]
    lines += [f"| {a} | {t * 1e3:.3f} ms | {t / closed:.1f} |" for a, t in phases.items()]
    lines += [f"| one evaluation of the generated residual + Jacobian kernel, 3,600 frames "
              f"(the last level needs one) | {kernel * 1e3:.3f} ms | {kernel / closed:.1f} |"]
    return lines


def main() -> str:
    import linkc
    from linkc.export.build_scene import motion_scene
    from linkc.export.gltf import write_gltf
    from linkc.export.vrml import write_vrml
    from linkc.numeric.motion import motion_from_document, motion_from_keyframes, solve_motion

    fourbar = linkc.compile_file(ROOT / "models" / "fourbar.yaml")
    delta = linkc.compile_file(ROOT / "models" / "delta_robot.yaml")
    turn = motion_from_keyframes(fourbar, [{"theta1": 0.0}, {"theta1": 2 * math.pi}],
                                 frames=3600)
    crank = motion_from_document(fourbar, "crank")
    tilt = motion_from_document(delta, "tilt", frames=1000)
    import numpy as np

    theta1 = np.linspace(0.0, 2 * math.pi, 3600)
    pair = [lambda: solve_motion(fourbar, turn), lambda: fourbar_closed_form(theta1, **FOURBAR)]
    numeric, closed = side_by_side(pair, 15)
    cpu_numeric, cpu_closed = side_by_side(pair, 15, time.process_time)
    solved = solve_motion(fourbar, turn)
    t2, t3 = fourbar_closed_form(theta1, **FOURBAR)
    gap = max(float(np.max(np.abs(np.angle(np.exp(1j * (a - solved.x[:, fourbar.index[n]]))))))
              for a, n in ((t2, "theta2"), (t3, "theta3")))
    ratio, cpu_ratio = numeric[0] / closed[0], cpu_numeric[0] / cpu_closed[0]
    rows = []
    rows.append(("four-bar full turn, 3,600 frames (`solve_motion`)", ms(numeric), "< 0.1 s"))
    rows.append(("the same frames by the numpy closed form (theta2, theta3)",
                 f"best {closed[0] * 1e3:.3f} ms, median {closed[1] * 1e3:.3f} ms",
                 f"ratio {ratio:.0f} (goal <= 10{': met' if ratio <= 10 else ': missed'})"))
    rows.append(("the same two in CPU time (`time.process_time`, best of 15 each)",
                 f"{cpu_numeric[0] * 1e3:.2f} ms / {cpu_closed[0] * 1e3:.3f} ms",
                 f"ratio {cpu_ratio:.0f}"))
    rows.append(("four-bar `crank`, 73 frames", ms(timed(
        lambda: solve_motion(fourbar, crank), 7)), ""))
    rows.append(("Delta robot `tilt`, 1,000 frames", ms(timed(
        lambda: solve_motion(delta, tilt), 2)), "< 1 s"))
    motion = solve_motion(fourbar, crank)
    scene = motion_scene(motion)
    with tempfile.TemporaryDirectory() as tmp:
        rows.append(("scene of the 73-frame crank (geometry + poses)", ms(timed(
            lambda: motion_scene(solve_motion(fourbar, crank)), 3)), ""))
        rows.append(("write VRML97, 73 frames", ms(timed(
            lambda: write_vrml(scene, Path(tmp) / "f.wrl"), 5)), "< 0.5 s"))
        rows.append(("write glTF (.glb), 73 frames", ms(timed(
            lambda: write_gltf(scene, Path(tmp) / "f.glb"), 5)), "< 0.5 s"))
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    lines = [
        HEADING,
        "",
        "`bench/bench_motion.py`: motions solved by `linkc.numeric.motion.solve_motion`",
        "(coarse tangent-predicted continuation, then batched Hermite-predicted Newton levels),",
        f"exports by `linkc.export`. Load average at the time: {load} (2 shared cores).",
        "",
        "| step | time | goal |",
        "|---|---|---|",
        *[f"| {a} | {b} | {c} |" for a, b, c in rows],
        "",
        f"Numeric and closed-form four-bar frames agree to {gap:.1e} rad.",
        "",
        "Issue 11: the full turn took 16.6 ms, then 7.4 ms (66x) with the batched levels' "
        "closed-form small solves; now the sequential march runs on Python floats "
        "(`linkc/numeric/single.py`: the generated kernel's float path, Gaussian "
        "elimination, sign(det J_u) from its pivots), the first frame is marched to from the "
        "reference state instead of solved by `solve_pose`, the batched levels work on "
        "coordinate columns (`linkc/numeric/columns.py`: the kernel's outputs as they come, "
        "Cramer's rule; numpy gathers and scatters rows of 2-D arrays ~10x slower than it "
        "takes from 1-D ones), the last level accepts a frame after one Newton step of at "
        "most 1e-8 (scaled) from its prediction, a planar loop's false-root check is "
        "decided once (every entry it reads is structurally constant), the kernels of these "
        "paths have the solve's constants folded in (`linkc/compiler/folding.py`: the "
        "four-bar's identity marker rotations and zero offsets vanish, 48 -> 32 lines, the "
        "same values bit for bit) and the two-unknown gains are written out (18x -> 15x). "
        "What is left is numpy's per-call overhead on the batched levels (about 250 calls on "
        "248 frames, then a kernel evaluation, a Hermite prediction, a Newton step and the "
        "checks on 3,340) and the coarse pass's 11 marches. Dropping the first batched level "
        "was tried (the last level predicted from the coarse pass's 12 frames, largest "
        "prediction error 3.3e-4, so two Newton rounds over all 3,588 frames and a third on "
        "1,199 of them): 1.5-1.65 ms against 1.44-1.53 ms, slower, since one round over every "
        "frame (the kernel 0.18 ms, Cramer's rule 0.03 ms) costs as much as the first level's "
        "248 frames. Below 10x every piece would have to be near its floor at once.",
        "",
        *floor_lines(fourbar, turn, closed[0]),
        "",
        "LinkageDesigner: 3.6 s for an 11-frame four-bar animation, 6.9 s for a 20-frame VRML",
        "export.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    from results import publish

    publish(HEADING, main())

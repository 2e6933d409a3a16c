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


def floor_lines(fourbar, turn, closed: float) -> list[str]:
    """Where the numeric four-bar's time goes: the pieces it cannot do without, each timed
    alone (best of 20) and as a multiple of the closed form's time ``closed``."""
    import numpy as np

    from linkc.numeric import motion
    from linkc.numeric.pose import solve_pose

    solved = motion.solve_motion(fourbar, turn)
    x, p = solved.x, solved.p
    fn = fourbar.system(p)
    drivers, seg = motion.driver_frames(fourbar, turn)
    solver = motion._Solver(fourbar, drivers, seg)
    solver.accept(np.arange(x.shape[0]), x, fn(x)[1])
    stride = int(motion.COARSE_STEP / solver.speed(0))
    marches = []
    march = motion._Solver.march
    motion._Solver.march = lambda self, *a, **k: (marches.append(a), march(self, *a, **k))[1]
    try:
        motion.solve_motion(fourbar, turn)
    finally:
        motion._Solver.march = march
    coarse = len(marches)
    pieces = [
        ("one evaluation of the generated residual + Jacobian kernel, 3,600 frames "
         "(the last level needs two)", timed(lambda: fn(x), 20)[0]),
        ("the false-root check (generated loop poses), 3,600 frames",
         timed(lambda: fourbar.false_roots(x, p), 20)[0]),
        (f"one step of the sequential coarse pass ({coarse} per turn: tangent predictor, "
         "Newton on one frame, branch checks)",
         timed(lambda: solver.march(0, stride, tol=motion.COARSE_TOL), 20)[0]),
        ("the first frame from the model's pose (`solve_pose`)",
         timed(lambda: solve_pose(fourbar, {"theta1": 0.0}), 20)[0]),
    ]
    lines = ["Where the numeric four-bar's time goes (pieces timed alone, best of 20):", "",
             "| piece | time | / closed form |", "|---|---|---|"]
    lines += [f"| {a} | {t * 1e3:.3f} ms | {t / closed:.1f} |" for a, t in pieces]
    floor = 2 * pieces[0][1] + pieces[1][1] + coarse * pieces[2][1] + pieces[3][1]
    lines += ["", f"Their sum (two kernel evaluations, one check, {coarse} coarse steps, the first "
              f"frame) is {floor * 1e3:.2f} ms, {floor / closed:.0f}x the closed form: the 10x "
              "goal is out of reach while every frame goes through the generated kernels and "
              "the branch-keeping sequential pass stays as it is. The rest is the batched "
              "levels' predictions, steps and bookkeeping."]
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
        "Issue 11 (the full turn was 16.6 ms, the Delta's tilt 342 ms in the previous run of "
        "this table): the batched levels solve small loop systems (up to 3x3, 16 frames or "
        "more) in closed form, Cramer's rule with the determinant's sign from the pivots "
        "LAPACK's LU takes (single frames, such as the sequential pass's, keep LAPACK's "
        "solves operation for operation); an accepted frame's orientation and tangent gains "
        "are computed once; batched Newton skips gathering when every frame moves; the "
        "false-root check builds the loops' poses without packing every link transform.",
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

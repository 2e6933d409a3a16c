"""Benchmarks of motions and export (issue 4).

Run with ``.venv/bin/python bench/bench_motion.py`` (``--write`` replaces the section
"## Motions and export (issue 4)" of ``bench/RESULTS.md``, appending it when missing).
Times are best / median wall times of several runs and include the machine's load, which is
recorded (``os.getloadavg``).
"""

from __future__ import annotations

import math
import os
import statistics
import sys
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


def ms(pair: tuple[float, float]) -> str:
    return f"best {pair[0] * 1e3:.1f} ms, median {pair[1] * 1e3:.1f} ms"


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
    rows = []
    rows.append(("four-bar full turn, 3,600 frames (`solve_motion`)", ms(timed(
        lambda: solve_motion(fourbar, turn), 7)), "< 0.1 s"))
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
        "LinkageDesigner: 3.6 s for an 11-frame four-bar animation, 6.9 s for a 20-frame VRML",
        "export.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    section = main()
    print(section)
    if "--write" in sys.argv[1:]:
        from results import write_section

        write_section(HEADING, section)

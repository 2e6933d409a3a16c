"""Batched forward kinematics (``linkc.forward``) against a Python loop over Pinocchio's
``forwardKinematics`` on the same arm (issue 11).

The PUMA 560 (``models/puma560_rtb.yaml``, Robotics Toolbox's table, metres) is exported by
``linkc export`` to URDF and loaded by Pinocchio; both compute every link's placement for the
same random configurations (checked equal to 1e-9 on a sample). linkc: one call for all N
configurations into a preallocated (N, L, 4, 4) array; Pinocchio: one ``forwardKinematics``
per configuration (kinematics only), placements left in ``data.oMi``. Best of several runs,
same process, side by side. Run ``.venv/bin/python bench/bench_forward.py [--write]``
(``--write`` replaces the section "## Batched forward kinematics (issue 11)" of
``bench/RESULTS.md``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Batched forward kinematics (issue 11)"
N = 20_000


def best(fn, repeat: int = 5) -> float:
    out = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t)
    return out


def main() -> str:
    import pinocchio as pin

    import linkc

    model_path = ROOT / "models" / "puma560_rtb.yaml"
    lk = linkc.compile_file(model_path)
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "puma.urdf"
        subprocess.run([sys.executable, "-m", "linkc", "export", str(model_path), "-o",
                        str(urdf)], check=True, capture_output=True)
        model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, size=(N, len(lk.coordinates)))
    # Pinocchio's joint order by name (the URDF joints are named after linkc's variables)
    order = [lk.coordinates.index(model.names[j]) for j in range(1, model.njoints)]
    qp = np.ascontiguousarray(q[:, order])
    out = np.empty((N, len(lk.links), 4, 4))
    t_linkc = best(lambda: linkc.forward(lk, q, out=out))

    def loop() -> None:
        for row in qp:
            pin.forwardKinematics(model, data, row)

    t_pin = best(loop, 3)
    # same placements: every link's frame relative to link0, in both
    worst = 0.0
    names = [n for n in lk.links if model.existFrame(n)]
    base = lk.link_index["link0"]
    for r in range(0, N, N // 50):
        pin.framesForwardKinematics(model, data, qp[r])
        b_pin = data.oMf[model.getFrameId("link0")].homogeneous
        for name in names:
            mine = np.linalg.inv(out[r, base]) @ out[r, lk.link_index[name]]
            theirs = np.linalg.inv(b_pin) @ data.oMf[model.getFrameId(name)].homogeneous
            worst = max(worst, float(np.abs(mine - theirs).max()))
    ratio = t_pin / t_linkc
    lines = [HEADING, "",
             f"`bench/bench_forward.py`: PUMA 560 (RTB table), {N:,} random configurations. "
             f"Load average {os.getloadavg()[0]:.1f} (2 shared cores). Largest difference of a "
             f"link frame (relative to link0, {len(names)} links) between the two: {worst:.1e}.",
             "",
             "| evaluation | per configuration | ratio to linkc |", "|---|---|---|",
             f"| `linkc.forward`, one batched call into a preallocated array | "
             f"{t_linkc / N * 1e6:.2f} us | 1 |",
             f"| Python loop over `pinocchio.forwardKinematics` (kinematics only) | "
             f"{t_pin / N * 1e6:.2f} us | {ratio:.2f} |", "",
             "Goal (issue 11): at least as fast per configuration as the Pinocchio loop: "
             f"{'met' if ratio >= 1.0 else 'missed'}.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    section = main()
    print(section)
    if "--write" in sys.argv[1:]:
        from results import write_section

        write_section(HEADING, section)

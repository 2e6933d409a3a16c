"""Batched forward kinematics (``linkc.forward``) against a Python loop over Pinocchio's
``forwardKinematics`` on the same arm (issue 11).

The PUMA 560 (``models/puma560_rtb.yaml``, Robotics Toolbox's table, metres) is exported by
``linkc export`` to URDF and loaded by Pinocchio; both compute every link's placement for the
same random configurations (checked equal to 1e-9 on a sample). linkc: one call for all N
configurations into a preallocated (N, L, 4, 4) array; Pinocchio: one ``forwardKinematics``
per configuration (kinematics only), placements left in ``data.oMi``. Best of several runs,
same process, the two interleaved. The rows below them split linkc's time into its parts,
measured in the same run: the generated kernel alone, the transposing copy into ``out``, and
the pure numpy cost of the kernel's trigonometry and arithmetic (the same number of ufunc
calls on arrays of the chunk's size) and of merely filling ``out``. Run
``.venv/bin/python bench/bench_forward.py [--write]`` (``--write`` replaces the section
"## Batched forward kinematics (issue 11)" of ``bench/RESULTS.md``).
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


def interleaved(fns: dict, rounds: int = 25) -> dict:
    """Best (wall, CPU) seconds of each function, the functions run in turn ``rounds`` times
    (so that a change of the machine's load hits every one alike). The CPU time (this
    thread's) leaves out the waits for a core on a loaded machine."""
    out = {name: [float("inf"), float("inf")] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            t, c = time.perf_counter(), time.thread_time()
            fn()
            t, c = time.perf_counter() - t, time.thread_time() - c
            out[name] = [min(out[name][0], t), min(out[name][1], c)]
    return out


def us(t: float) -> str:
    return f"{t / N * 1e6:.3f} us"


def parts(lk, q: np.ndarray, out: np.ndarray) -> dict:
    """Seconds for all N configurations of each part of ``linkc.forward`` (see the module
    docstring)."""
    from linkc.compiler.codegen import Generated

    kernel = lk.pose_system.links
    consts = Generated.bind(*lk.kernel.constants(lk.reference.p))
    chunk = kernel.chunk(N)
    n_chunks = -(-N // chunk)
    buf, scratch = np.empty((16 * len(lk.links), chunk)), np.empty((kernel.n_scratch, chunk))
    kernel._init(*consts, buf)
    rows = (list(buf), list(scratch))
    cols = list(q[:chunk, : lk.n_tree].T.copy())
    src = kernel.links_src
    n_trig = src.count("    cos(") + src.count("    sin(")
    n_ops = sum(src.count(f"    {f}(") for f in ("add", "subtract", "multiply", "negative"))
    a, b, o = np.random.default_rng(0).uniform(-3, 3, (3, chunk))

    def run_kernel() -> None:
        for _ in range(n_chunks):
            kernel._links(cols, *consts, *rows)

    def transpose() -> None:
        for start in range(0, N, chunk):
            m = min(N, start + chunk) - start
            out[start:start + m] = buf[:, :m].T.reshape(m, len(lk.links), 4, 4)

    def trig() -> None:
        for _ in range(n_chunks):
            for k in range(n_trig):
                (np.sin if k % 2 else np.cos)(a, o)

    def arith() -> None:
        for _ in range(n_chunks):
            for _ in range(n_ops):
                np.multiply(a, b, o)

    times = interleaved({"kernel": run_kernel, "transpose": transpose, "trig": trig,
                         "arith": arith, "fill": lambda: out.fill(0.0)})
    return {**times, "chunk": chunk, "n_trig": n_trig, "n_ops": n_ops}


def main() -> str:
    import pinocchio as pin

    import linkc

    model_path = ROOT / "models" / "puma560_rtb.yaml"
    lk = linkc.compile_file(model_path)
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "puma.urdf"
        subprocess.run([sys.executable, "-m", "linkc", "export", str(model_path), "-o",
                        str(urdf)], check=True, capture_output=True,
                       env={**os.environ, "LINKC_NO_CACHE": "1"})
        model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, size=(N, len(lk.coordinates)))
    # Pinocchio's joint order by name (the URDF joints are named after linkc's variables)
    order = [lk.coordinates.index(model.names[j]) for j in range(1, model.njoints)]
    qp = np.ascontiguousarray(q[:, order])
    out = np.empty((N, len(lk.links), 4, 4))

    def loop() -> None:
        for row in qp:
            pin.forwardKinematics(model, data, row)

    times = interleaved({"linkc": lambda: linkc.forward(lk, q, out=out), "pin": loop})
    (t_linkc, c_linkc), (t_pin, c_pin) = times["linkc"], times["pin"]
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
    split = parts(lk, q, out)  # overwrites out
    ratio = t_pin / t_linkc
    lines = [HEADING, "",
             f"`bench/bench_forward.py`: PUMA 560 (RTB table), {N:,} random configurations. "
             f"Load average {os.getloadavg()[0]:.1f} (2 shared cores). Largest difference of a "
             f"link frame (relative to link0, {len(names)} links) between the two: {worst:.1e}.",
             "",
             "| evaluation | per configuration (wall) | ratio to linkc | CPU time | ratio |",
             "|---|---|---|---|---|",
             f"| `linkc.forward`, one batched call into a preallocated array | {us(t_linkc)} | 1 "
             f"| {us(c_linkc)} | 1 |",
             f"| Python loop over `pinocchio.forwardKinematics` (kinematics only) | {us(t_pin)} "
             f"| {ratio:.2f} | {us(c_pin)} | {c_pin / c_linkc:.2f} |", "",
             f"Where linkc's time goes (same run; chunks of {split['chunk']:,} configurations, "
             f"{split['n_trig']} sin/cos and {split['n_ops']} arithmetic ufunc calls per chunk):",
             "", "| part | per configuration (wall) | CPU time |", "|---|---|---|",
             *[f"| {label} | {us(split[key][0])} | {us(split[key][1])} |" for key, label in [
                 ("kernel", "generated kernel (every entry into a (16 L, chunk) buffer)"),
                 ("transpose", "transposing copy of the buffer into `out`"),
                 ("trig", "numpy floor: the same sin/cos calls on arrays of the chunk's size"),
                 ("arith", "numpy floor: as many multiply calls on arrays of that size"),
                 ("fill", f"memory floor: `out.fill(0)` ({out.nbytes / 1e6:.1f} MB)")]], "",
             "The kernel is the unrolled product of the joint transforms (structural zeros and "
             "ones folded away, negations folded into the operations, constant entries written "
             "once per call), one numpy ufunc call per scalar operation writing straight into "
             "its row of a buffer that stays in cache. Its time is the trigonometry and "
             "arithmetic at numpy's speed (the two floor rows) plus the calls' own overhead "
             "(about half a microsecond each, shared by the chunk's configurations) and cache "
             "traffic; the transposing copy into the (N, L, 4, 4) result costs one to two "
             "times the memory floor of writing it. Pinocchio does the same arithmetic in "
             "compiled code and writes only its placements in `data.oMi`, which stay in cache. "
             "So a kernel of numpy calls "
             "ends up about level with the Pinocchio loop on this machine, not clearly ahead: "
             "going further would need compiled code (a C extension or a JIT), which linkc does "
             "not depend on.", "",
             "Goal (issue 11): at least as fast per configuration as the Pinocchio loop: "
             f"{'met' if ratio >= 1.0 else 'missed'} by wall time ({ratio:.2f}), "
             f"{'met' if c_pin >= c_linkc else 'missed'} by CPU time ({c_pin / c_linkc:.2f}; "
             "on a loaded machine the CPU time is the steadier of the two).", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    from results import publish

    publish(HEADING, main())

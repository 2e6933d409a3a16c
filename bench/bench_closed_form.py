"""Resolved linkages (issue 16): derivation time of the closed forms, and their evaluation
against the numeric motion solve of the same frames, side by side in one run.

    .venv/bin/python bench/bench_closed_form.py

Per model: the in-process compile (the baseline), the closed-form derivation with its
verification (``ClosedFormLinkage``), the whole ``linkc compile --closed-form`` in-process
(the Delta's goal: under 10 s with a per-loop reason), and a 3,600-frame turn of the driver
evaluated in closed form on the reference branch against the numeric continuation of the same
frames (ratio numeric / closed form).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MODELS = ["fourbar", "crank_slider", "v_engine", "cardan_shaft", "jansen_leg", "watt_sixbar",
          "stephenson_sixbar", "spherical_fourbar", "offset_slider_crank", "delta_robot"]


def _time(fn) -> tuple[float, object]:
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def bench_model(name: str) -> dict:
    from typer.testing import CliRunner

    from linkc.api import compile_file
    from linkc.cli import app
    from linkc.symbolic.closed_form import ClosedFormLinkage

    path = ROOT / "models" / f"{name}.yaml"
    compile_s, lk = _time(lambda: compile_file(path))
    derive_s, cf = _time(lambda: ClosedFormLinkage(lk))
    cli_s, res = _time(lambda: CliRunner().invoke(app, ["compile", str(path), "--closed-form"]))
    assert res.exit_code == 0, res.output
    row = {"model": name, "compile_s": compile_s, "derive_s": derive_s, "cli_s": cli_s,
           "loops": len(lk.loops), "solved": sum(lc.solved for lc in cf.loops),
           "branches": len(cf.branches)}
    if cf.available and lk.mobility == 1:
        row.update(_turn(lk, cf))
    return row


def _turn(lk, cf) -> dict:
    from linkc.numeric.motion import motion_from_keyframes, solve_motion

    driver = lk.driving_variables[0]
    start = float(lk.reference.x[lk.index[driver]])
    n = 3600
    values = start + np.arange(n) * (2 * math.pi / n)
    closed_s, _ = _time(lambda: cf.solve({driver: values}))
    closed_s = min(closed_s, _time(lambda: cf.solve({driver: values}))[0])
    spec = motion_from_keyframes(lk, [{driver: start}, {driver: start + 2 * math.pi}],
                                 frames=n)
    numeric_s, _ = _time(lambda: solve_motion(lk, spec))
    return {"closed_ms": closed_s * 1e3, "numeric_ms": numeric_s * 1e3,
            "ratio": numeric_s / closed_s}


def main() -> None:
    sys.path.insert(0, str(ROOT))
    load = os.getloadavg()[0]
    print(f"load average {load:.1f}")
    print("| model | loops solved | branches | compile (baseline) | closed form derived and "
          "verified | `compile --closed-form` in-process | 3,600-frame turn: closed form | "
          "numeric continuation | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in MODELS:
        r = bench_model(name)
        turn = (f"{r['closed_ms']:.1f} ms | {r['numeric_ms']:.0f} ms | {r['ratio']:.0f}x"
                if "ratio" in r else "- | - | -")
        print(f"| {name} | {r['solved']}/{r['loops']} | {r['branches']} | "
              f"{r['compile_s']:.2f} s | {r['derive_s']:.2f} s | {r['cli_s']:.2f} s | {turn} |")
    print(f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()

"""Shared pieces of the robot-format tests: the mechanisms (bundled loop models and fresh
ones written for these tests), exporting through the command line, and linkc's own poses
at several driver values (the reference the real clients are compared with)."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from conftest import MODELS, run_cli

FRESH = Path(__file__).resolve().parent / "robot_models"
#: the loop mechanisms of the acceptance list, plus fresh ones not in the repository: a
#: spatial four-bar closed by a spherical pair, a slider-crank closed by its slider (other
#: names, marker frames and a placement), a planar chain closed by a weld
LOOPS = {
    "fourbar": MODELS / "fourbar.yaml",
    "crank_slider": MODELS / "crank_slider.yaml",
    "delta_robot": MODELS / "delta_robot.yaml",
    "v_engine": MODELS / "v_engine.yaml",
    "cardan_shaft": MODELS / "cardan_shaft.yaml",
    "quad": FRESH / "quad.yaml",
    "press": FRESH / "press.yaml",
    "welded": FRESH / "welded.yaml",
}
METRES = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254, "ft": 0.3048}


@functools.cache
def linkage(name: str):
    import linkc

    return linkc.compile_file(LOOPS[name])


def scale_of(lk) -> float:
    """Output lengths per model unit: metres when the model states units:, else 1
    (read from the model file itself, independently of the exporter)."""
    import yaml

    doc = yaml.safe_load(Path(lk.path).read_text())
    return METRES[doc["units"]["length"]] if "units" in doc else 1.0


def export(model: Path, out: Path) -> Path:
    result = run_cli(["export", model, "-o", out])
    assert result.exit_code == 0, result.stderr
    return out


def driver_poses(lk, count: int = 5) -> list:
    """linkc's poses at ``count`` values of the driving variables around the reference
    (angles +-0.4 rad, lengths +-5 % of the length scale), reached by continuation."""
    from linkc.numeric.pose import solve_pose

    ref = lk.variable_values(lk.reference)
    out = []
    for k in range(count):
        values = {}
        for i, name in enumerate(lk.driving_variables):
            kind = lk.coordinate_kinds[lk.index[name]]
            amp = 0.4 if kind == "R" else 0.05 * lk.length_scale
            values[name] = ref[name] + amp * np.sin(1.3 * k + 0.7 * i)
        out.append(solve_pose(lk, values))
    return out


def variable_of(joint_name: str) -> str:
    """The linkc variable of an exported joint: its name, or ``<pair>__<variable>``."""
    return joint_name.rsplit("__", 1)[-1]


def scaled(t: np.ndarray, scale: float) -> np.ndarray:
    out = np.array(t, dtype=float)
    out[:3, 3] *= scale
    return out

"""Marker axes given as vectors (``z: [...]``, ``axis: [...]``) are normalised without a
square root that is one: a fresh slider-crank whose tilted guide is given as
``z: [cos(15deg), sin(15deg), 0]`` resolves to equations without ``sqrt(...)`` normalisation,
poses exactly as the same guide given as a longer vector, and matches the triangle geometry
of the crank pin, the guide and the rod."""

from __future__ import annotations

import json
import math
from pathlib import Path

from conftest import run_cli

R, L, E, TILT = 2.0, 7.0, 1.0, math.radians(15.0)

MODEL = """
linkc: 1
name: SliderFirst
workbench: ground
parameters: {{r: {r}, l: {l}, e: {e}}}
pairs:
  - type: translational
    name: guide
    variables: [s]
    lower: {{link: ground, marker: {{origin: [0, e, 0], z: {z}}}}}
    upper: {{link: slider, marker: {{origin: [0, 0, 0], z: [1, 0, 0]}}}}
  - {{type: rotational, name: crank, variables: [th], lower: ground, upper: crank}}
  - type: rotational
    name: crankpin
    variables: [a]
    lower: {{link: crank, marker: {{translate: [r, 0, 0]}}}}
    upper: rod
  - type: rotational
    name: wristpin
    variables: [b]
    lower: {{link: rod, marker: {{translate: [l, 0, 0]}}}}
    upper: slider
drive: {{th: 30deg}}
"""


def _write(tmp_path: Path, name: str, z: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(MODEL.format(r=R, l=L, e=E, z=z))
    return path


def _pose(path: Path, th_deg: float) -> dict:
    res = run_cli(["pose", str(path), "--set", f"th={th_deg}deg", "--json"])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def test_unit_axis_needs_no_normalisation(tmp_path: Path) -> None:
    unit = _write(tmp_path, "unit", "[cos(15deg), sin(15deg), 0]")
    res = run_cli(["compile", str(unit)])
    assert res.exit_code == 0, res.stderr
    loop = json.loads(res.stdout)["loops"][0]
    texts = [i["expr"] for i in loop["intermediates"]] + loop["equations"]
    slider = [t for t in texts if "s*" in t]
    assert slider and not any("sqrt((" in t for t in slider), slider


def test_tilted_guide_pose_matches_geometry_and_a_longer_axis(tmp_path: Path) -> None:
    unit = _write(tmp_path, "unit", "[cos(15deg), sin(15deg), 0]")
    longer = _write(tmp_path, "longer", "[3*cos(15deg), 3*sin(15deg), 0]")
    for th_deg in (0.0, 100.0, 250.0):
        got = _pose(unit, th_deg)["variables"]
        other = _pose(longer, th_deg)["variables"]
        for name in ("s", "a", "b"):
            assert abs(got[name] - other[name]) < 1e-12
        th = math.radians(th_deg)
        bx, by = R * math.cos(th), R * math.sin(th)
        # slider point o + s*u on the guide at distance L from the crank pin
        ux, uy = math.cos(TILT), math.sin(TILT)
        px, py = 0.0 - bx, E - by
        half = px * ux + py * uy
        s_roots = [-half + sg * math.sqrt(half**2 - (px**2 + py**2 - L**2)) for sg in (1, -1)]
        assert min(abs(got["s"] - s) for s in s_roots) < 1e-9
        sx, sy = got["s"] * ux, E + got["s"] * uy
        assert abs(math.hypot(sx - bx, sy - by) - L) < 1e-9
        rod_angle = math.atan2(sy - by, sx - bx)
        assert abs(math.remainder(th + got["a"] - rod_angle, 2 * math.pi)) < 1e-9

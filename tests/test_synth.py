"""``linkc synth``: path synthesis checked by independent four-bar geometry written here
(the targets and the check of the result), the model text edited in place."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import MODELS, run_cli

FOURBAR = MODELS / "fourbar.yaml"
L0 = 15.0


def coupler_point(l1: float, l2: float, l3: float, point: tuple[float, float],
                  theta: float) -> np.ndarray | None:
    """The coupler point of the four-bar (ground A=(0,0), D=(L0,0)) at crank angle theta
    on the model's branch (coupler direction = direction of BD plus the angle at B), or
    None where the loop cannot close."""
    b = np.array([l1 * math.cos(theta), l1 * math.sin(theta)])
    bd = np.array([L0, 0.0]) - b
    d = float(np.hypot(*bd))
    c = (l2 * l2 + d * d - l3 * l3) / (2 * l2 * d)
    if abs(c) > 1:
        return None
    a2 = math.atan2(bd[1], bd[0]) + math.acos(c)
    u = np.array([math.cos(a2), math.sin(a2)])
    v = np.array([-math.sin(a2), math.cos(a2)])
    return b + point[0] * u + point[1] * v


def distance_to_curve(l1, l2, l3, point, target) -> float:
    """Distance of ``target`` to the coupler curve: dense samples, then golden-section
    refinement around the nearest one."""
    from scipy.optimize import minimize_scalar

    def dist(th: float) -> float:
        p = coupler_point(l1, l2, l3, point, th)
        return math.inf if p is None else float(np.hypot(*(p - target)))

    grid = np.linspace(0, 2 * math.pi, 3601)
    k = int(np.argmin([dist(t) for t in grid]))
    h = grid[1] - grid[0]
    res = minimize_scalar(dist, bracket=(grid[k] - h, grid[k], grid[k] + h),
                          options={"xtol": 1e-14})
    return min(res.fun, dist(grid[k]))


def write_points(path: Path, rows: list[tuple[float, ...]], header: str) -> None:
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(v)) for v in r)
                                              for r in rows) + "\n")


@pytest.fixture(scope="module")
def synthesized(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("synth")
    true = (4.0, 11.0, 13.0)
    point = (3.0, 4.0)
    targets = [tuple(coupler_point(*true, point, math.radians(30 * k))) for k in range(12)]
    pts = tmp / "targets.csv"
    write_points(pts, targets, "x,y")
    out, report = tmp / "best.yaml", tmp / "fit.json"
    result = run_cli(["synth", FOURBAR, "--points", pts, "--trace", "link2:3,4,0",
                      "--vary", "l1,l2,l3", "--bounds", "l1=2..8", "--bounds", "l2=6..16",
                      "--bounds", "l3=8..20", "--seed", "3", "--samples", "600",
                      "--scheduler", "serial", "-o", out, "--json", report])
    assert result.exit_code == 0, result.stderr
    return tmp, targets, point, out, report, result


def test_synthesis_passes_through_every_target(synthesized):
    _, targets, point, out, report, result = synthesized
    params = yaml.safe_load(out.read_text())["parameters"]
    l1, l2, l3 = (float(params[k]) for k in ("l1", "l2", "l3"))
    assert float(params["l0"]) == L0
    for t in targets:
        assert distance_to_curve(l1, l2, l3, point, np.array(t)) < 1e-4 * L0
    doc = json.loads(report.read_text())
    assert doc["max_distance"] < 1e-4 * L0
    assert len(doc["distances"]) == 12
    assert doc["grashof"].startswith("crank-rocker")
    assert "Grashof class: crank-rocker" in result.stdout


def test_written_model_keeps_its_text(synthesized):
    _, _, _, out, _, _ = synthesized
    old = FOURBAR.read_text().splitlines()
    new = out.read_text().splitlines()
    assert len(old) == len(new)
    changed = [i for i, (a, b) in enumerate(zip(old, new, strict=True)) if a != b]
    keys = [old[i].split(":")[0].strip() for i in changed]
    assert set(keys) <= {"l1", "l2", "l3", "theta2", "theta3"}
    assert {"l1", "l2", "l3"} <= set(keys)
    for i in changed:  # the comment after the value stays
        if "#" in old[i]:
            assert new[i].endswith(old[i][old[i].index("#"):])


def test_written_model_assembles_on_the_fitted_branch(synthesized):
    _, _, point, out, _, _ = synthesized
    result = run_cli(["pose", out, "--set", "theta1=30deg", "--json"])
    assert result.exit_code == 0, result.stderr
    params = yaml.safe_load(out.read_text())["parameters"]
    l1, l2, l3 = (float(params[k]) for k in ("l1", "l2", "l3"))
    pose = json.loads(result.stdout)
    link2 = np.array(pose["links"]["link2"])
    got = link2[:2, :2] @ np.array(point) + link2[:2, 3]
    want = coupler_point(l1, l2, l3, point, math.radians(30))
    assert np.allclose(got, want, atol=1e-9)


def test_timing_fixes_the_driver_values(tmp_path: Path):
    true = (5.5, 9.0, 14.0)
    point = (2.0, -1.0)
    angles = [math.radians(a) for a in (10, 50, 95, 140, 200, 260, 320)]
    rows = [(*coupler_point(*true, point, a), a) for a in angles]
    pts = tmp_path / "timed.csv"
    write_points(pts, rows, "x,y,theta1")
    out, report = tmp_path / "t.yaml", tmp_path / "t.json"
    result = run_cli(["synth", FOURBAR, "--points", pts, "--trace", "link2:2,-1,0",
                      "--vary", "l1,l2,l3", "--bounds", "l1=3..8", "--bounds", "l2=6..14",
                      "--bounds", "l3=10..20", "--timing", "--samples", "400",
                      "--scheduler", "serial", "-o", out, "--json", report])
    assert result.exit_code == 0, result.stderr
    doc = json.loads(report.read_text())
    assert doc["driver_values"] == pytest.approx(angles, abs=1e-15)
    params = yaml.safe_load(out.read_text())["parameters"]
    l1, l2, l3 = (float(params[k]) for k in ("l1", "l2", "l3"))
    for (x, y, a) in rows:
        got = coupler_point(l1, l2, l3, point, a)
        assert float(np.hypot(got[0] - x, got[1] - y)) < 1e-6


def test_synthesis_is_the_same_on_processes(synthesized):
    tmp, _, _, out, _, _ = synthesized
    again = tmp / "again.yaml"
    result = run_cli(["synth", FOURBAR, "--points", tmp / "targets.csv", "--trace",
                      "link2:3,4,0", "--vary", "l1,l2,l3", "--bounds", "l1=2..8", "--bounds",
                      "l2=6..16", "--bounds", "l3=8..20", "--seed", "3", "--samples", "600",
                      "--scheduler", "processes", "-o", again])
    assert result.exit_code == 0, result.stderr
    assert again.read_text() == out.read_text()


@pytest.mark.parametrize(("args", "message", "code"), [
    (["--vary", "l9"], "not a simple parameter", 2),
    (["--vary", "l1", "--bounds", "l2=1..3"], "not in --vary", 2),
    (["--vary", "l1", "--trace", "link9:0,0,0"], "not a link", 2),
])
def test_bad_arguments(tmp_path: Path, args, message, code):
    pts = tmp_path / "p.csv"
    pts.write_text("x,y\n1,2\n3,4\n")
    base = {"--trace": "link2:3,4,0"}
    rest = list(args)
    if "--trace" not in rest:
        rest += ["--trace", base["--trace"]]
    out = tmp_path / "o.yaml"
    result = run_cli(["synth", FOURBAR, "--points", pts, *rest, "-o", out])
    assert result.exit_code == code, result.stderr
    assert message in result.stderr
    assert not out.exists()


def test_bad_points_file_is_located(tmp_path: Path):
    pts = tmp_path / "p.csv"
    pts.write_text("x,y\n1,2\n3,oops(\n")
    result = run_cli(["synth", FOURBAR, "--points", pts, "--trace", "link2:3,4,0",
                      "--vary", "l1", "-o", tmp_path / "o.yaml"])
    assert result.exit_code == 1
    assert f"{pts}:3:" in result.stderr


SLIDER = """\
linkc: 1
name: TiltedSlider
workbench: ground
parameters: {r: 2.0, l: 7.0, e: 1.0}   # one flow mapping: every edit on this line
pairs:
  - type: translational
    name: guide
    variables: [s]
    lower: {link: ground, marker: {origin: [0, e, 0], z: [cos(15deg), sin(15deg), 0]}}
    upper: {link: slider, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - {type: rotational, name: crank, variables: [th], lower: ground, upper: crank}
  - type: rotational
    name: crankpin
    variables: [a]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: rod
  - type: rotational
    name: wristpin
    variables: [b]
    lower: {link: rod, marker: {translate: [l, 0, 0]}}
    upper: slider
drive: {th: 30deg}
"""


def _slider_targets(r: float, rod: float, e: float) -> list[tuple[float, float]]:
    """Path of the rod point (3, 0.5) of a slider-crank on the guide through (0, e) at 15
    deg, crank angles 0, 30, ..., 330 deg (the slider ahead of the crank pin)."""
    ux, uy = math.cos(math.radians(15)), math.sin(math.radians(15))
    out = []
    for k in range(0, 360, 30):
        th = math.radians(k)
        bx, by = r * math.cos(th), r * math.sin(th)
        wx, wy = bx, by - e
        along = wx * ux + wy * uy
        s = along + math.sqrt(rod * rod - (wx * wx + wy * wy - along * along))
        px, py = s * ux, e + s * uy
        ang = math.atan2(py - by, px - bx)
        out.append((bx + 3 * math.cos(ang) - 0.5 * math.sin(ang),
                    by + 3 * math.sin(ang) + 0.5 * math.cos(ang)))
    return out


def test_flow_mapping_parameters_are_written_in_their_own_places(tmp_path: Path):
    """A fresh slider-crank whose parameters share one flow mapping: the fit recovers the
    design the targets were made from and the written file holds each value at its own key
    (an edit that lengthened an earlier value used to shift the later ones onto the wrong
    key)."""
    model = tmp_path / "slider.yaml"
    model.write_text(SLIDER)
    points = tmp_path / "points.csv"
    points.write_text("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in
                                        _slider_targets(2.5, 6.5, 1.2)))
    best = tmp_path / "best.yaml"
    res = run_cli(["synth", str(model), "--points", str(points), "--trace", "rod:3,0.5,0",
                   "--vary", "r,l,e", "--bounds", "r=1..4", "--bounds", "l=4..9",
                   "--bounds", "e=0..2", "--samples", "400", "--seed", "1", "-o", str(best)])
    assert res.exit_code == 0, res.stderr
    assert "warning" not in res.stderr
    written = yaml.safe_load(best.read_text())["parameters"]
    assert written == pytest.approx({"r": 2.5, "l": 6.5, "e": 1.2}, abs=1e-9)
    text = best.read_text()
    assert "# one flow mapping: every edit on this line" in text
    others = [[line for i, line in enumerate(t.splitlines()) if i != 3] for t in (text, SLIDER)]
    assert others[0] == others[1]  # only the parameters line changed

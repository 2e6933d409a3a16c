"""Traced points as data: ``animate --trace`` adds ``traces`` to the JSON, columns to the CSV
and curves to ``--plot``; checked against the four-bar's coupler point by independent
geometry."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
from conftest import MODELS, run_cli

FOURBAR = MODELS / "fourbar.yaml"


def coupler(theta: float, point=(0.0, 5.0), l0=15.0, l1=5.0, l2=10.0, l3=15.0):
    b = np.array([l1 * math.cos(theta), l1 * math.sin(theta)])
    bd = np.array([l0, 0.0]) - b
    d = float(np.hypot(*bd))
    a2 = math.atan2(bd[1], bd[0]) + math.acos((l2 * l2 + d * d - l3 * l3) / (2 * l2 * d))
    u = np.array([math.cos(a2), math.sin(a2)])
    v = np.array([-math.sin(a2), math.cos(a2)])
    return b + point[0] * u + point[1] * v


def test_json_and_csv_traces(tmp_path: Path):
    doc, table = tmp_path / "m.json", tmp_path / "m.csv"
    result = run_cli(["animate", FOURBAR, "--motion", "crank", "--trace", "link2:0,5,0",
                      "--trace", "link3:7.5,0,0", "--json", doc, "--csv", table])
    assert result.exit_code == 0, result.stderr
    traces = json.loads(doc.read_text())["traces"]
    assert list(traces) == ["link2:0,5,0", "link3:7.5,0,0"]
    pts = np.array(traces["link2:0,5,0"])
    assert pts.shape == (73, 3)
    for k in range(73):
        assert np.allclose(pts[k, :2], coupler(math.radians(5 * k)), atol=1e-9)
        assert pts[k, 2] == 0.0
    with open(table, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 73
    assert {"frame", "time", "theta1", "theta4", "link2:0,5,0:x", "link3:7.5,0,0:z"} <= set(
        rows[0])
    for k, row in enumerate(rows):
        assert float(row["link2:0,5,0:x"]) == pts[k, 0]
        assert float(row["link2:0,5,0:y"]) == pts[k, 1]
        assert float(row["theta1"]) == json.loads(doc.read_text())["frames"][k][
            "variables"]["theta1"]


def test_motion_trace_points_are_in_the_json(tmp_path: Path):
    doc = tmp_path / "q.json"
    result = run_cli(["animate", FOURBAR, "--motion", "quick_tour", "--json", doc])
    assert result.exit_code == 0, result.stderr
    traces = json.loads(doc.read_text())["traces"]
    assert list(traces) == ["link2:0,5,0"] and len(traces["link2:0,5,0"]) == 21


def test_plot_is_deterministic_and_marks_dead_points(tmp_path: Path):
    import linkc
    from linkc.export.traces import dead_frames
    from linkc.numeric.motion import motion_from_keyframes, solve_motion

    args = ["animate", FOURBAR, "--drive", "theta1=45deg..360deg", "--frames", "181",
            "--param", "l1=9", "--param", "l2=6", "--trace", "link2:0,5,0", "--allow-partial"]
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    assert run_cli([*args, "--plot", a]).exit_code == 0
    assert run_cli([*args, "--plot", b]).exit_code == 0
    assert a.read_bytes() == b.read_bytes()
    assert b"dead point" in a.read_bytes()
    lk = linkc.compile_file(FOURBAR, {"l1": 9, "l2": 6})
    spec = motion_from_keyframes(lk, [{"theta1": math.radians(45)}, {"theta1": 2 * math.pi}],
                                 frames=181)
    motion = solve_motion(lk, spec, allow_partial=True)
    assert not motion.complete
    assert dead_frames(motion)[-1] == motion.frame_count - 1
    png = tmp_path / "c.png"
    assert run_cli([*args, "--plot", png]).exit_code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_spatial_traces_get_three_projections(tmp_path: Path):
    from linkc.export.plot import motion_plane

    t = np.linspace(0, 2 * np.pi, 50)
    flat = np.stack([np.cos(t), np.sin(t), np.full(50, 2.0)], axis=1)
    basis, labels = motion_plane(flat)
    assert labels == ("x", "y")
    tilted = flat @ np.array([[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]])
    assert motion_plane(tilted)[1] == ("u", "v")
    helix = np.stack([np.cos(t), np.sin(t), t], axis=1)
    assert motion_plane(helix) is None
    out = tmp_path / "s.svg"
    result = run_cli(["animate", MODELS / "spherical_fourbar.yaml", "--drive",
                      "theta=0..60deg", "--frames", "13", "--trace", _link(MODELS), "--plot",
                      out])
    assert result.exit_code == 0, result.stderr
    assert out.read_bytes().count(b"<g id=\"axes_") == 3


def _link(models: Path) -> str:
    import linkc

    lk = linkc.compile_file(models / "spherical_fourbar.yaml")
    return f"{lk.links[-2]}:1,2,3"


def test_plot_needs_a_trace(tmp_path: Path):
    result = run_cli(["animate", FOURBAR, "--motion", "crank", "--plot", tmp_path / "x.svg"])
    assert result.exit_code == 2
    assert "--trace" in result.stderr
    assert not (tmp_path / "x.svg").exists()

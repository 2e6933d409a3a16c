"""``linkc sweep --method closed-form`` (the fast path) against ``--method numeric`` (batched
continuation): the same table (feasibility flags identical, values within 1e-9), on the
bundled four-bar and six-bars and on mechanisms written here; Grashof's rule on both paths;
designs next to their change point; designs that lock part-way, also between two sampled
frames (checked against the geometry of the lock, computed here)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, run_cli
from test_sweep import FOURBAR_Y, OFFSET_SLIDER, grashof_crank, number, read_csv

FOURBAR = MODELS / "fourbar.yaml"
FLAGS = ("assembles", "full_rotation", "dead_points", "mobility")


def sweep_both(tmp_path: Path, model: Path, *args: str) -> tuple[list[dict], list[dict]]:
    tables = []
    for method in ("numeric", "closed-form"):
        out = tmp_path / f"{method}.csv"
        res = run_cli(["sweep", model, *args, "--scheduler", "serial", "--method", method,
                       "-o", out])
        assert res.exit_code == 0, res.stderr
        tables.append(read_csv(out)[1])
    return tables[0], tables[1]


def assert_same(numeric: list[dict], closed: list[dict], tol: float = 1e-9) -> None:
    assert len(numeric) == len(closed) and numeric
    assert list(numeric[0]) == list(closed[0])
    for a, b in zip(numeric, closed, strict=True):
        for key in a:
            flag = key.split(":")[0] in FLAGS and key.count(":") <= 1
            if flag or a[key] == "" or b[key] == "":
                assert a[key] == b[key], (key, a, b)
            else:
                assert number(b[key]) == pytest.approx(number(a[key]), abs=tol), (key, a, b)


def test_bundled_four_bar_same_table_and_grashof(tmp_path: Path):
    numeric, closed = sweep_both(
        tmp_path, FOURBAR, "--param", "l1=1.5..13.5:13", "--param", "l2=5..21:9",
        "--measure", "assembles", "--measure", "full_rotation:theta1",
        "--measure", "range:theta3", "--measure", "range:theta4",
        "--measure", "dead_points:theta1", "--measure", "transmission:RotationalJoint-3",
        "--measure", "trace:link2:0,5,0", "--measure", "mean(theta2)+l3",
        "--measure", "max(theta4)-first(theta2)", "--measure", "mobility")
    assert_same(numeric, closed)
    for table in (numeric, closed):
        for r in table:
            want = grashof_crank(15.0, float(r["l1"]), float(r["l2"]), 15.0)
            assert r["full_rotation:theta1"] == ("1" if want else "0")
    assert 10 < sum(r["full_rotation:theta1"] == "1" for r in closed) < 100


@pytest.mark.parametrize("gap", [1e-3, -1e-3, 1e-5, -1e-5])
def test_next_to_the_change_point(tmp_path: Path, gap: float):
    """Crank l1 = coupler l2 + gap (ground = rocker): the branches nearly touch at crank
    angles 0 and 180 deg; l1 < l2 turns fully (Grashof), l1 > l2 locks near 0 deg."""
    args = []
    for l2 in (7.25, 10.5, 12.75):
        args = ["--param", f"l1={l2 + gap!r}..{l2 + gap!r}:1", "--param", f"l2={l2!r}"]
        numeric, closed = sweep_both(tmp_path, FOURBAR, *args,
                                     "--measure", "full_rotation:theta1",
                                     "--measure", "range:theta3", "--measure", "range:theta2",
                                     "--measure", "dead_points:theta1")
        assert_same(numeric, closed, 1e-8)
        r = closed[0]
        assert r["full_rotation:theta1"] == ("1" if gap < 0 else "0")
        assert grashof_crank(15.0, l2 + gap, l2, 15.0) == (gap < 0)
        th = np.radians(np.arange(73) * 5.0)
        if gap < 0:  # the whole turn on the branch theta3 = acos(c) - pi
            l1 = l2 + gap
            bd2 = 225 + l1 * l1 - 30 * l1 * np.cos(th)
            c = np.clip((l2 * l2 + 225 - bd2) / (30 * l2), -1, 1)
            want = np.arccos(c) - math.pi
            assert number(r["range:theta3:min"]) == pytest.approx(want.min(), abs=1e-8)
            assert number(r["range:theta3:max"]) == pytest.approx(want.max(), abs=1e-8)


SLIDER_COARSE = OFFSET_SLIDER.replace(
    "  turn: {keyframes: [{phi: 0deg}, {phi: 360deg}], resolution: 360}",
    "  turn: {keyframes: [{phi: 0deg}, {phi: 360deg}], resolution: 360}\n"
    "  coarse: {keyframes: [{phi: 3deg}, {phi: 363deg}], resolution: 30}")


def test_offset_slider_locks_between_frames(tmp_path: Path):
    """Rod c just shorter than r + e: the crank locks in a window around phi = 270 deg that
    is narrower than the 12 deg between the coarse motion's frames (267 and 279 deg are
    both reachable); both paths stop there, and reach the frames before it."""
    model = tmp_path / "slider.yaml"
    model.write_text(SLIDER_COARSE)
    r, e = 3.0, 1.5
    deficits = (1e-6, 1e-4, 2e-3)
    frames = np.radians(3.0 + 12.0 * np.arange(31))
    for d in deficits:
        c = r + e - d
        # no frame is out of reach: |r sin(phi) - e| <= c at every frame
        assert np.all(np.abs(r * np.sin(frames) - e) <= c)
    for d in deficits:
        c = r + e - d
        numeric, closed = sweep_both(tmp_path, model, "--param", f"c={c!r}..{c!r}:1",
                                     "--motion", "coarse", "--measure", "full_rotation:phi",
                                     "--measure", "range:u", "--measure", "dead_points:phi")
        assert_same(numeric, closed)
        row = closed[0]
        assert row["full_rotation:phi"] == "0"
        # the dead points: r sin(phi) - e = -c, either side of 270 deg
        half = math.asin((c - e) / r)
        lo, hi = number(row["dead_points:phi:min"]), number(row["dead_points:phi:max"])
        want = sorted([math.pi + half, 2 * math.pi - half])  # sin(phi) = -(c - e) / r
        assert math.sin(hi) == pytest.approx(-(c - e) / r, abs=1e-9)
        assert math.remainder(hi - want[0], 2 * math.pi) == pytest.approx(0.0, abs=1e-7)
        assert math.remainder(lo - want[1], 2 * math.pi) == pytest.approx(0.0, abs=1e-7)
        # frames reached: from 63 deg (nearest the drive value 60 deg) up to 267 deg (the
        # lock is next) and down to the first frame, 3 deg
        sel = frames[frames <= math.radians(267.5)]
        u = r * np.cos(sel) + np.sqrt(c * c - (r * np.sin(sel) - e) ** 2)
        assert number(row["range:u:max"]) == pytest.approx(u.max(), abs=1e-9)
        assert number(row["range:u:min"]) == pytest.approx(u.min(), abs=1e-9)


def test_offset_slider_grid_same_table(tmp_path: Path):
    model = tmp_path / "slider.yaml"
    model.write_text(SLIDER_COARSE)
    numeric, closed = sweep_both(
        tmp_path, model, "--param", "r=2..5:7", "--param", "c=4.1..10:9",
        "--measure", "assembles", "--measure", "full_rotation:phi", "--measure", "range:u",
        "--measure", "max(u)-min(u)", "--measure", "mobility", "--measure", "dead_points:phi",
        "--measure", "range:gamma", "--measure", "transmission:WristPin")
    assert_same(numeric, closed)
    for row in closed:
        rr, c = float(row["r"]), float(row["c"])
        assert row["full_rotation:phi"] == ("1" if c > rr + 1.5 else "0")


CENTRED_SLIDER = """\
linkc: 1
name: CentredSlider
workbench: ground
parameters: {crank: 2, rod: 7}
pairs:
  - {type: revolute, name: Main, variables: [a], lower: ground, upper: arm}
  - type: prismatic
    name: Bore
    variables: [s]
    lower: {link: ground, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: piston, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - type: revolute
    name: Pin
    variables: [p]
    lower: {link: piston}
    upper: {link: rod, marker: {translate: [rod, 0, 0]}}
  - type: revolute
    name: Big
    variables: [q]
    lower: {link: arm, marker: {translate: [crank, 0, 0]}}
    upper: rod
    loop_variables: [s, p]
drive: {a: 30deg, s: 8.5, p: 3.0}
motions:
  spin: {keyframes: [{a: 0deg}, {a: 360deg}], resolution: 48}
"""


def test_crank_slider_closed_at_the_big_end(tmp_path: Path):
    """A crank-slider written here, the loop closed at the crank pin, the slider on the
    tree: the stroke is 2 crank; the crank turns fully iff rod > crank."""
    model = tmp_path / "cs.yaml"
    model.write_text(CENTRED_SLIDER)
    numeric, closed = sweep_both(
        tmp_path, model, "--param", "crank=1..9:9", "--param", "rod=4.7..8.7:3",
        "--measure", "assembles", "--measure", "full_rotation:a", "--measure", "range:s",
        "--measure", "range:q", "--measure", "dead_points:a")
    assert_same(numeric, closed)
    for row in closed:
        k, rod = float(row["crank"]), float(row["rod"])
        if row["assembles"] != "1":
            continue
        assert row["full_rotation:a"] == ("1" if rod > k else "0")
        if rod > k:
            span = number(row["range:s:max"]) - number(row["range:s:min"])
            assert span == pytest.approx(2 * k, abs=1e-9)


def test_four_bar_closed_at_the_output_pair(tmp_path: Path):
    """Pivots along y, rotated markers, no motions (the turn walk decides)."""
    model = tmp_path / "fb.yaml"
    model.write_text(FOURBAR_Y)
    numeric, closed = sweep_both(
        tmp_path, model, "--param", "a=1.5..10.5:7", "--param", "b=6.5..16:5",
        "--measure", "assembles", "--measure", "full_rotation:q1",
        "--measure", "dead_points:q1")
    assert_same(numeric, closed)
    for row in closed:
        if row["assembles"] == "1":
            want = grashof_crank(12, float(row["a"]), float(row["b"]), 9)
            assert row["full_rotation:q1"] == ("1" if want else "0")


def test_coarse_frames_do_not_hide_a_lock(tmp_path: Path):
    """Nine 40 deg frames per turn, the first at 3 deg: locks fall between frames, and for
    some designs the frame nearest the drive value (20 deg) is out of reach; both paths
    agree, and with Grashof's rule."""
    model = tmp_path / "fb.yaml"
    model.write_text(FOURBAR_Y + "motions:\n  coarse: {keyframes: [{q1: 3deg}, {q1: 363deg}], "
                     "resolution: 9}\n")
    numeric, closed = sweep_both(tmp_path, model, "--param", "a=1.5..10.5:7",
                                 "--param", "b=6.25..16:6", "--measure", "assembles",
                                 "--measure", "full_rotation:q1", "--measure", "range:q4")
    assert_same(numeric, closed)
    checked = 0
    for row in closed:
        if row["assembles"] == "1":
            want = grashof_crank(12, float(row["a"]), float(row["b"]), 9)
            assert row["full_rotation:q1"] == ("1" if want else "0"), row
            checked += 1
    assert checked > 20


@pytest.mark.parametrize(("model", "params", "measures"), [
    ("watt_sixbar.yaml", ["crank=1..2:3", "coupler=3.5..4.5:3"],
     ["assembles", "full_rotation:theta", "range:q_g", "range:q_e"]),
    ("jansen_leg.yaml", ["a=36..40:3", "b=40..43:2"],
     ["assembles", "full_rotation:theta", "range:q_f", "mean(q_d)"]),
    # a loop solved by a template: its closing variables come from the loop pose
    ("cardan_shaft.yaml", ["l1=120..180:2"],
     ["assembles", "full_rotation:q1", "range:theta4", "range:theta6"]),
])
def test_bundled_models_same_table(tmp_path: Path, model: str, params: list[str],
                             measures: list[str]):
    args = [a for p in params for a in ("--param", p)]
    args += [a for m in measures for a in ("--measure", m)]
    numeric, closed = sweep_both(tmp_path, MODELS / model, *args)
    assert_same(numeric, closed)


def test_closed_form_demanded_without_one(tmp_path: Path):
    res = run_cli(["sweep", MODELS / "rrr3.yaml", "--param", "proximal=4..5:2", "--measure",
                   "assembles", "--method", "closed-form", "-o", tmp_path / "x.csv"])
    assert res.exit_code != 0
    assert "no usable closed form" in res.stderr and "--method numeric" in res.stderr
    res = run_cli(["sweep", FOURBAR, "--param", "l1=1..2:2", "--measure", "assembles",
                   "--method", "fast", "-o", tmp_path / "y.csv"])
    assert res.exit_code == 2 and "method" in res.stderr


@pytest.mark.parametrize("frames", ["2", "3", "5"])
def test_angles_carried_across_far_apart_frames(tmp_path: Path, frames: str):
    """A drive of 3 rad in 1, 2 or 4 steps: the coupler angle theta2 turns by more than half
    a turn between frames; the closed form follows it through sub-steps, as the
    continuation carries it (the ranges and last value agree, not 2 pi apart)."""
    numeric, closed = sweep_both(
        tmp_path, FOURBAR, "--param", "l1=3..13:4", "--drive", "theta1=0..3",
        "--frames", frames, "--measure", "range:theta2", "--measure", "range:theta3",
        "--measure", "range:theta4", "--measure", "last(theta2)",
        "--measure", "full_rotation:theta1")
    assert_same(numeric, closed)
    assert any(number(r["range:theta2:max"]) - number(r["range:theta2:min"]) > math.pi
               for r in closed)

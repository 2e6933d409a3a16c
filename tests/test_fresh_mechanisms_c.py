"""Mechanisms written fresh (not bundled) for the analysis commands: a crank-rocker on a
rotated, offset ground frame closed at its crank pin (not at a ground pivot), and an offset
slider-crank whose guide frame is turned about y. ``kinematics`` (point, pair point, frame,
time drives, quantity grammar), ``sweep`` (Grashof and triangle geometry, numeric against
closed form, Latin hypercube), ``synth``, ``pose --sets`` and ``modes`` are checked against
numpy positions computed here from the link lengths, differentiated by central differences."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import run_cli

DEG = math.pi / 180
PHI0 = 30 * DEG  # the ground frame's turn (placement)
ORIGIN = np.array([1.0, 2.0])  # ... and offset

ROCKER = """\
linkc: 1
name: Rocker
workbench: frame
placement: {rotate: {axis: z, angle: 30deg}, translate: [1, 2, 0]}
parameters: {a: 2, b: 7, c: 5, d: 6, w: 3, q0: 40deg}
pairs:
  - type: rotational
    name: Pa
    variables: [qa]
    lower: {link: frame, marker: {rotate: {axis: z, angle: 90deg}}}
    upper: crank
  - type: rotational
    name: Pd
    variables: [qd]
    lower: {link: frame, marker: {translate: [d, 0, 0]}}
    upper: rocker
  - type: rotational
    name: Pc
    variables: [qc]
    lower: {link: rocker, marker: {translate: [c, 0, 0]}}
    upper: {link: coupler, marker: {rotate: {axis: z, angle: 180deg}, translate: [b, 0, 0]}}
  - type: rotational
    name: Pb
    variables: [qb]
    lower: {link: crank, marker: {translate: [a, 0, 0]}}
    upper: coupler
drive: {qa: DRIVE, qd: 1.4, qc: 0.8}
motions:
  turn: {keyframes: [{qa: 0deg}, {qa: 360deg}], resolution: 72}
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def rocker(tmp_path: Path, drive: str = "10deg") -> Path:
    text = ROCKER.replace("DRIVE", drive)
    if "t" in drive:
        text = text.split("motions:")[0]
    return write(tmp_path, "rocker.yaml", text)


def rocker_points(qa: float, a=2.0, b=7.0, c=5.0, d=6.0, p=(3.0, 1.0)):
    """Crank pin B, rocker pin C (the branch with C left of D -> B... as the model's drive)
    and the coupler point ``p`` (coupler frame: origin B, x towards C) in Ground."""
    pivot_d = ORIGIN + d * np.array([math.cos(PHI0), math.sin(PHI0)])
    ang = PHI0 + math.pi / 2 + qa
    pin_b = ORIGIN + a * np.array([math.cos(ang), math.sin(ang)])
    v = pivot_d - pin_b
    dist = np.linalg.norm(v)
    x = (b * b - c * c + dist * dist) / (2 * dist)
    u = v / dist
    pin_c = pin_b + x * u + math.sqrt(b * b - x * x) * np.array([-u[1], u[0]])
    ex = (pin_c - pin_b) / b
    point = pin_b + p[0] * ex + p[1] * np.array([-ex[1], ex[0]])
    return pin_b, pin_c, point, pivot_d


def central(f, t0: float, h: float = 1e-3):
    """First, second and third central differences of f at t0."""
    v = [np.asarray(f(t0 + k * h)) for k in (-2, -1, 0, 1, 2)]
    return ((v[3] - v[1]) / (2 * h), (v[3] - 2 * v[2] + v[1]) / h**2,
            (v[4] - 2 * v[3] + 2 * v[1] - v[0]) / (2 * h**3))


def kin_json(args: list) -> dict:
    res = run_cli(["kinematics", *args, "--json"])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def test_rocker_point_rates_match_finite_differences(tmp_path):
    path = rocker(tmp_path)
    q0, w = 40 * DEG, 2.0
    frame = kin_json([path, "--link", "coupler", "--point", "3,1,0", "--set", "qa=40deg",
                      "--rate", "qa=2", "--order", "3"])["frames"][0]
    v, acc, jerk = central(lambda t: rocker_points(q0 + w * t)[2], 0.0)
    assert np.allclose(frame["linear_velocity"][:2], v, atol=1e-5)
    assert np.allclose(frame["linear_acceleration"][:2], acc, atol=1e-5)
    assert np.allclose(frame["linear_jerk"][:2], jerk, atol=1e-4)
    heading = lambda t: math.atan2(*(rocker_points(q0 + w * t)[1]  # noqa: E731
                                     - rocker_points(q0 + w * t)[0])[::-1])
    om, al, _ = central(heading, 0.0)
    assert frame["angular_velocity"][2] == pytest.approx(om, abs=1e-6)
    assert frame["angular_acceleration"][2] == pytest.approx(al, abs=1e-5)
    assert frame["rates"]["qa"] + frame["rates"]["qb"] == pytest.approx(om, abs=1e-6)


def test_rocker_pair_point_and_link_frame(tmp_path):
    path = rocker(tmp_path)
    base = [path, "--link", "coupler", "--set", "qa=40deg", "--rate", "qa=2"]
    q0, w = 40 * DEG, 2.0
    at_c = kin_json([*base, "--point", "Pc"])
    assert at_c["point"] == [7.0, 0.0, 0.0]  # the coupler's marker of Pc
    v_c, _, _ = central(lambda t: rocker_points(q0 + w * t)[1], 0.0)
    assert np.allclose(at_c["frames"][0]["linear_velocity"][:2], v_c, atol=1e-5)
    b, c, _, _ = rocker_points(q0)
    ex = (c - b) / 7.0
    seen = kin_json([*base, "--point", "3,1,0", "--frame", "coupler"])["frames"][0]
    ground = kin_json([*base, "--point", "3,1,0"])["frames"][0]["linear_velocity"]
    along = [float(np.dot(ground[:2], ex)), float(np.dot(ground[:2], [-ex[1], ex[0]]))]
    assert np.allclose(seen["linear_velocity"][:2], along, atol=1e-12)


def test_time_drive_with_a_quadratic_term(tmp_path):
    """drive qa = q0 + w t + t^2/2: qa'' = 1 enters the accelerations; --set t= and --time
    give the same frames; --csv rows match the JSON."""
    path = rocker(tmp_path, "q0 + w*t + 0.5*t^2")
    qa = lambda t: 40 * DEG + 3 * t + 0.5 * t * t  # noqa: E731
    doc = kin_json([path, "--link", "coupler", "--point", "3,1,0", "--time", "0..1",
                    "--frames", "3", "--order", "2"])
    for frame in doc["frames"]:
        t = frame["time"]
        v, acc, _ = central(lambda s: rocker_points(qa(s))[2], t, h=2e-4)
        assert frame["variable_derivatives"]["2"]["qa"] == pytest.approx(1.0)
        assert np.allclose(frame["linear_velocity"][:2], v, atol=1e-5)
        assert np.allclose(frame["linear_acceleration"][:2], acc, atol=1e-5)
    single = kin_json([path, "--link", "coupler", "--point", "3,1,0", "--set", "t=1/2",
                       "--order", "2"])["frames"][0]
    assert single["linear_acceleration"] == pytest.approx(
        doc["frames"][1]["linear_acceleration"], abs=1e-12)
    res = run_cli(["kinematics", path, "--link", "coupler", "--point", "3,1,0", "--time",
                   "0..1", "--frames", "3", "--csv"])
    rows = list(csv.DictReader(io.StringIO(res.stdout)))
    assert [float(r["linear_velocity_x"]) for r in rows] == pytest.approx(
        [f["linear_velocity"][0] for f in doc["frames"]], abs=1e-12)
    refused = run_cli(["kinematics", path, "--link", "coupler", "--set", "t=0", "--rate",
                       "qa=2"])
    assert refused.exit_code == 2 and "function of t" in refused.stderr


@pytest.mark.parametrize(("spelling", "message"), [
    ("angular_jerk:z", "needs --order 3"),
    ("linear_acceleration", "needs --order 2"),
    ("qd", "is a joint variable: its time derivatives are written qd'"),
    ("qd''", "needs --order 2"),
    ("velocity", "did you mean 'linear_velocity'"),
])
def test_quantity_refusals_name_the_fix(tmp_path, spelling, message):
    res = run_cli(["kinematics", rocker(tmp_path), "--link", "coupler", "--drive",
                   "qa=0..90deg", "--frames", "3", "--quantity", spelling])
    assert res.exit_code == 2 and message in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


def test_quantity_plot_is_written(tmp_path):
    out = tmp_path / "k.png"
    res = run_cli(["kinematics", rocker(tmp_path), "--link", "coupler", "--drive",
                   "qa=0..90deg", "--frames", "5", "--order", "2", "--quantity",
                   "linear_velocity:x", "--quantity", "qd''", "--plot", out])
    assert res.exit_code == 0, res.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def sweep_rows(args: list) -> list[dict]:
    res = run_cli(["sweep", *args, "-o", "-"])
    assert res.exit_code == 0, res.stderr
    lines = [ln for ln in res.stdout.splitlines() if not ln.startswith("wrote ")]
    return list(csv.DictReader(io.StringIO("\n".join(lines))))


def test_rocker_sweep_against_grashof_and_triangles(tmp_path):
    path = rocker(tmp_path)
    args = [path, "--param", "a=1..5:5", "--frames", "361", "--measure", "full_rotation:qa",
            "--measure", "dead_points:qa", "--measure", "range:qd", "--measure",
            "transmission:Pc", "--measure", "trace:coupler:3,1,0"]
    numeric = sweep_rows([*args, "--method", "numeric"])
    closed = sweep_rows([*args, "--method", "closed-form"])
    b, c, d = 7.0, 5.0, 6.0
    for row, other in zip(numeric, closed, strict=True):
        a = float(row["a"])
        for key, value in row.items():
            if value and a != 4.0:  # a = 4: s + l = p + q, a change point
                assert float(value) == pytest.approx(float(other[key]), abs=1e-8), key
        s, *mid, long = sorted([a, b, c, d])
        assert int(row["full_rotation:qa"]) == (s + long <= sum(mid) and s == a)
        if a > 4.0:  # dead points where |BD| = b - c (the coupler folds on the rocker)
            turn = math.acos((a * a + d * d - (b - c) ** 2) / (2 * a * d))
            assert float(row["dead_points:qa:min"]) == pytest.approx(turn - math.pi / 2)
            assert float(row["dead_points:qa:max"]) == pytest.approx(1.5 * math.pi - turn)
            continue
        if a == 4.0:
            continue
        # the rocker's extremes: crank and coupler in line, A C = b - a and b + a
        ends = [math.pi - math.acos((d * d + c * c - ac**2) / (2 * d * c)) for ac in
                (b + a, b - a)]
        assert float(row["range:qd:min"]) == pytest.approx(ends[0], abs=2e-4)
        assert float(row["range:qd:max"]) == pytest.approx(ends[1], abs=2e-4)
        mu = [math.acos((b * b + c * c - bd**2) / (2 * b * c)) for bd in (d - a, d + a)]
        assert float(row["transmission:Pc:min"]) == pytest.approx(mu[0], abs=2e-4)
        assert float(row["transmission:Pc:max"]) == pytest.approx(mu[1], abs=2e-4)
        path_xy = np.array([rocker_points(q, a=a)[2] for q in
                            np.linspace(10 * DEG, 10 * DEG + 2 * math.pi, 4001)])
        key = "trace:coupler:3,1,0"
        assert float(row[f"{key}:xmin"]) == pytest.approx(path_xy[:, 0].min(), abs=1e-3)
        assert float(row[f"{key}:ymax"]) == pytest.approx(path_xy[:, 1].max(), abs=1e-3)
        length = np.linalg.norm(np.diff(path_xy, axis=0), axis=1).sum()
        assert float(row[f"{key}:length"]) == pytest.approx(length, rel=1e-3)


def test_rocker_latin_hypercube_follows_grashof(tmp_path):
    rows = sweep_rows([rocker(tmp_path), "--param", "a=1..5", "--param", "c=4..6",
                       "--samples", "12", "--seed", "3", "--measure", "full_rotation:qa"])
    assert len(rows) == 12
    for row in rows:
        a, c = float(row["a"]), float(row["c"])
        s, *mid, long = sorted([a, 7.0, c, 6.0])
        assert int(row["full_rotation:qa"]) == (s + long <= sum(mid))


SLIDER = """\
linkc: 1
name: Shaker
workbench: bed
parameters: {r: 1.5, l: 4, e: 0.5}
pairs:
  - type: revolute
    name: Crankpin
    variables: [ph]
    lower: {link: bed, marker: {translate: [0, e, 0]}}
    upper: arm
  - type: prismatic
    name: Guide
    variables: [s]
    lower: {link: bed, marker: {rotate: {axis: y, angle: 90deg}}}
    upper: block
  - type: revolute
    name: Wrist
    variables: [ps]
    lower: {link: block, marker: {rotate: {axis: y, angle: -90deg}}}
    upper: {link: rod, marker: {translate: [l, 0, 0]}}
  - type: revolute
    name: Knuckle
    variables: [pk]
    lower: {link: arm, marker: {translate: [r, 0, 0]}}
    upper: rod
drive: {ph: 0.3, s: 5, ps: 0}
"""


def test_offset_slider_crank_sweep(tmp_path):
    path = write(tmp_path, "shaker.yaml", SLIDER)
    args = [path, "--param", "r=1..5:5", "--param", "e=0..1:2", "--drive", "ph=0..360deg",
            "--frames", "181", "--measure", "full_rotation:ph", "--measure", "dead_points:ph",
            "--measure", "range:s"]
    numeric = sweep_rows([*args, "--method", "numeric"])
    closed = sweep_rows([*args, "--method", "closed-form"])
    length = 4.0
    for row, other in zip(numeric, closed, strict=True):
        r, e = float(row["r"]), float(row["e"])
        full = r + e <= length
        assert int(row["full_rotation:ph"]) == full
        assert int(other["full_rotation:ph"]) == full
        if full:
            top = math.sqrt((length + r) ** 2 - e * e)
            assert float(row["range:s:max"]) == pytest.approx(top, abs=1e-3)
            continue
        # dead points: e + r sin(ph) = +-l on either side of the drive value 0.3
        hi = math.asin((length - e) / r)
        # below: e + r sin(ph) = -l if reachable, else back up to +l past -pi/2
        lo = -math.asin((length + e) / r) if length + e < r else -math.pi - hi
        assert float(row["dead_points:ph:max"]) == pytest.approx(hi, abs=1e-9)
        assert float(other["dead_points:ph:max"]) == pytest.approx(hi, abs=1e-9)
        assert float(row["dead_points:ph:min"]) == pytest.approx(lo, abs=1e-9)


def test_rocker_synthesis_recovers_its_lengths(tmp_path):
    path = rocker(tmp_path)
    targets = ["x,y"]
    for q in np.linspace(0, 2 * math.pi, 8, endpoint=False) + 0.3:
        p = rocker_points(q, a=2.5, b=7.5)[2]
        targets.append(f"{float(p[0])!r},{float(p[1])!r}")
    points = write(tmp_path, "targets.csv", "\n".join(targets) + "\n")
    out, fit = tmp_path / "best.yaml", tmp_path / "fit.json"
    res = run_cli(["synth", path, "--points", points, "--trace", "coupler:3,1,0", "--vary",
                   "a,b", "--bounds", "a=1..4", "--bounds", "b=5..9", "--seed", "2",
                   "--samples", "200", "-o", out, "--json", fit])
    assert res.exit_code == 0, res.stderr
    doc = run_cli(["pose", out, "--json"])
    assert doc.exit_code == 0, doc.stderr
    params = yaml.safe_load(out.read_text())["parameters"]
    assert params["a"] == pytest.approx(2.5, abs=1e-8)
    assert params["b"] == pytest.approx(7.5, abs=1e-8)
    assert json.loads(fit.read_text())["max_distance"] < 1e-8
    assert "crank-rocker" in res.stdout


def test_rocker_pose_sets_follow_the_branch(tmp_path):
    path = rocker(tmp_path)
    sets = write(tmp_path, "sets.csv", "a,qa\n2,40deg\n# note\n3,200deg\n2.5,pi/2\n")
    out = tmp_path / "poses.csv"
    res = run_cli(["pose", path, "--sets", sets, "-o", out])
    assert res.exit_code == 0, res.stderr
    rows = list(csv.DictReader(out.open()))
    assert [r["set"] for r in rows] == ["1", "2", "3"]
    for row in rows:
        a, qa = float(row["a"]), float(row["qa"])
        _, pin_c, _, pivot_d = rocker_points(qa, a=a)
        qd = math.atan2(*(pin_c - pivot_d)[::-1]) - PHI0
        assert float(row["qd"]) == pytest.approx(qd, abs=1e-9)
    bad = write(tmp_path, "bad.csv", "qa,a\n40deg,2\n100deg\n")
    res = run_cli(["pose", path, "--sets", bad, "-o", tmp_path / "x.csv"])
    assert res.exit_code == 1 and "bad.csv:3:1: error" in res.stderr
    assert not (tmp_path / "x.csv").exists()


def test_rocker_modes_are_the_two_circle_intersections(tmp_path):
    res = run_cli(["modes", rocker(tmp_path), "--set", "qa=40deg", "--json"])
    assert res.exit_code == 0, res.stderr
    modes = json.loads(res.stdout)["modes"]
    assert len(modes) == 2
    pin_b, pin_c, _, pivot_d = rocker_points(40 * DEG)
    # the other intersection: C mirrored in the line B D
    u = (pivot_d - pin_b) / np.linalg.norm(pivot_d - pin_b)
    rel = pin_c - pin_b
    mirror = pin_b + 2 * np.dot(rel, u) * u - rel
    expected = sorted(math.remainder(math.atan2(*(p - pivot_d)[::-1]) - PHI0, 2 * math.pi)
                      for p in (pin_c, mirror))
    got = sorted(math.remainder(m["variables"]["qd"], 2 * math.pi) for m in modes)
    assert got == pytest.approx(expected, abs=1e-9)


def test_pose_sets_at_times_use_each_rows_parameters(tmp_path):
    """A time-driven model posed by --sets: the time (--set t= or a t column) gives each
    row's driving values from the time function with that row's parameters (w)."""
    path = rocker(tmp_path, "q0 + w*t + 0.5*t^2")
    sets = write(tmp_path, "sets.csv", "w\n3\n4\n")
    out = tmp_path / "p.csv"
    res = run_cli(["pose", path, "--sets", sets, "--set", "t=1/2", "-o", out])
    assert res.exit_code == 0, res.stderr
    timed = write(tmp_path, "timed.csv", "t,w\n0.5,3\n0.5,4\n")
    out2 = tmp_path / "p2.csv"
    assert run_cli(["pose", path, "--sets", timed, "-o", out2]).exit_code == 0
    assert out2.read_text() == out.read_text()
    for row in csv.DictReader(out.open()):
        w = float(row["w"])
        qa = 40 * DEG + w * 0.5 + 0.125
        assert float(row["qa"]) == pytest.approx(qa, abs=1e-12)
        _, pin_c, _, pivot_d = rocker_points(qa)
        qd = math.atan2(*(pin_c - pivot_d)[::-1]) - PHI0
        assert float(row["qd"]) == pytest.approx(qd, abs=1e-9)
        single = run_cli(["pose", path, "--param", f"w={w}", "--set", "t=0.5", "--json"])
        assert json.loads(single.stdout)["variables"]["qa"] == pytest.approx(qa, abs=1e-12)
    both = write(tmp_path, "both.csv", "qa\n40deg\n")
    res = run_cli(["pose", path, "--sets", both, "--set", "t=0", "-o", tmp_path / "x.csv"])
    assert res.exit_code == 1 and "both.csv:2:1: error: 'qa' is a function of the time t" \
        in res.stderr
    assert not (tmp_path / "x.csv").exists()


def test_modes_of_a_time_driven_model_at_a_time(tmp_path):
    """modes --set t=EXPR, as pose: the modes at the time function's driving values."""
    path = rocker(tmp_path, "q0 + w*t + 0.5*t^2")
    res = run_cli(["modes", path, "--set", "t=0.5", "--json"])
    assert res.exit_code == 0, res.stderr
    modes = json.loads(res.stdout)["modes"]
    qa = 40 * DEG + 1.5 + 0.125
    assert all(m["variables"]["qa"] == pytest.approx(qa, abs=1e-12) for m in modes)
    _, pin_c, _, pivot_d = rocker_points(qa)
    qd = math.remainder(math.atan2(*(pin_c - pivot_d)[::-1]) - PHI0, 2 * math.pi)
    assert min(abs(math.remainder(m["variables"]["qd"] - qd, 2 * math.pi))
               for m in modes) < 1e-9
    res = run_cli(["modes", path, "--set", "t=0.5", "--set", "qa=1"])
    assert res.exit_code == 2 and "set t instead" in res.stderr


GLOBE = """\
linkc: 1
name: Globe
workbench: plate
parameters: {g: 75deg, k: 25deg, m: 65deg, n: 55deg}
pairs:
  - {type: revolute, name: Ja, variables: [u], lower: plate, upper: arm}
  - type: revolute
    name: Jd
    variables: [v]
    lower: {link: plate, marker: {rotate: {axis: y, angle: g}}}
    upper: lever
  - type: revolute
    name: Jc
    variables: [w]
    lower: {link: lever, marker: {rotate: {axis: y, angle: -n}}}
    upper: link
  - type: revolute
    name: Jb
    variables: [s]
    lower: {link: arm, marker: {rotate: {axis: y, angle: k}}}
    upper: {link: link, marker: {rotate: {axis: y, angle: m}}}
drive: {u: 30deg, v: 67deg, w: 62deg}
"""


def test_grashof_class_of_stacked_and_spherical_four_bars(tmp_path):
    """Lengths are seen along the joint axes: a crank pin and a rocker pivot raised by 2
    (links in layers) keep the planar class (3.9 + 7 < 5 + 6: crank-rocker; measured in 3-D
    the crank is 4.38 and the frame 6.32, a triple-rocker). A spherical four-bar (axes
    meeting at a point) has no Grashof class."""
    import linkc
    from linkc.design.fourbar import four_bar_class

    text = ROCKER.replace("DRIVE", "10deg").replace("a: 2,", "a: 3.9,").replace(
        "marker: {translate: [a, 0, 0]}", "marker: {translate: [a, 0, 2]}").replace(
        "marker: {translate: [d, 0, 0]}", "marker: {translate: [d, 0, 2]}")
    stacked = linkc.compile_file(write(tmp_path, "stacked.yaml", text))
    kind = four_bar_class(stacked, stacked.reference)
    assert kind.startswith("crank-rocker (Grashof; ") and "crank 3.9," in kind, kind
    assert "frame 6," in kind
    globe = linkc.compile_file(write(tmp_path, "globe.yaml", GLOBE))
    assert four_bar_class(globe, globe.reference) == ""


@pytest.mark.parametrize(("header", "where", "message"), [
    ("a, qd", "1:4", "column 'qd' is neither a driving variable nor a simple parameter"),
    ("qa,a,qa", "1:6", "column 'qa' appears twice in the header"),
])
def test_pose_sets_header_errors_point_at_the_column(tmp_path, header, where, message):
    sets = write(tmp_path, "h.csv", f"# header below\n{header}\n1,2,3\n".replace("\n1,2,3",
                 "\n" + ",".join(["1"] * len(header.split(",")))))
    res = run_cli(["pose", rocker(tmp_path), "--sets", sets])
    assert res.exit_code == 1
    assert f"h.csv:{int(where[0]) + 1}{where[1:]}: error: {message}" in res.stderr, res.stderr


@pytest.mark.parametrize("params", [["a=1..3:3", "d=a+4"], ["c=4", "d=c+1", "a=1..3:3"],
                                    ["d=2*a", "a=1..3"]])
def test_sweep_fixed_param_naming_another_given_param_is_refused(tmp_path, params):
    """A fixed --param is evaluated once at the model's values: d=a+4 with a swept was d = 6
    in every design, silently; it is refused naming the parameter and the fix."""
    args = ["sweep", rocker(tmp_path), "--measure", "first(d)", "-o", "-"]
    for p in params:
        args += ["--param", p]
    if "a=1..3" in params:
        args += ["--samples", "3"]
    res = run_cli(args)
    assert res.exit_code == 2, res.stdout
    assert "is given by --param too" in res.stderr and "derived:" in res.stderr
    rows = sweep_rows([rocker(tmp_path), "--param", "a=1..3:3", "--param", "d=c+1",
                       "--measure", "first(d)"])
    assert [float(r["first(d)"]) for r in rows] == [6.0, 6.0, 6.0]  # c is the model's 5

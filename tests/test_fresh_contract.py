"""The command-line contract (DESIGN.md section 4) on three models written here: a planar
slider-crank on a turned frame whose guide marker is a turned frame (closed at the crank
pin, not at the slider), a spatial arm with a spherical wrist between rotated markers, and a
four-bar driven by the time t. Every pose is checked against forward kinematics written
out in numpy (tests/frames.py), not against linkc's own code.

Also the fixes of this audit: ``--param``/``--set`` assignments are a set (order does not
matter), ``sweep --seed`` without ``--samples`` is refused, ``expect:`` problems do not hide
the other mismatches and ``driving_variables`` is compared as a set, angles written where a
length belongs are located errors, ``compile`` gives ``closing_variables``, a placed model's
URDF export imports back, and ``animate --time A..B`` moves a time-driven model.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.conftest import run_cli
from tests.frames import rot, trans

SLIDER = """\
linkc: 1
name: TurnedSlider
workbench: Frame
placement: {rotate: {axis: z, angle: 20deg}}
parameters:
  a: 4
  b: 11
  off: 1.5
pairs:
  - type: prismatic
    name: Guide
    variables: [x]
    lower: {link: Frame, marker: {rotate: {axis: y, angle: 90deg}, translate: [0, off, 0]}}
    upper: {link: Block, marker: {rotate: {axis: y, angle: 90deg}}}
  - type: revolute
    name: Wrist
    variables: [u]
    lower: Block
    upper: {link: Rod, marker: {translate: [b, 0, 0]}}
  - type: revolute
    name: Crank
    variables: [c]
    lower: Frame
    upper: Arm
  - type: revolute
    name: Pin
    variables: [v]
    lower: {link: Arm, marker: {translate: [a, 0, 0]}}
    upper: Rod
drive: {x: 13, c: 60deg}
expect: {mobility: 1, loops: 1}
"""

ARM = """\
linkc: 1
name: WristArm
parameters:
  h: 0.4
  l1: 0.5
  l2: 0.45
pairs:
  - type: revolute
    variables: [q1]
    lower: Workbench
    upper: Column
  - type: revolute
    variables: [q2]
    lower: {link: Column, marker: {translate: [0, 0, h], rotate: {axis: x, angle: 90deg}}}
    upper: Upper
  - type: revolute
    variables: [q3]
    lower: {link: Upper, marker: {translate: [l1, 0, 0]}}
    upper: Fore
  - type: spherical
    name: Wrist
    variables: [w1, w2, w3]
    lower: {link: Fore, marker: {translate: [l2, 0, 0], rotate: {axis: y, angle: 90deg}}}
    upper: {link: Hand, marker: {rotate: {axis: [1, 1, 0], angle: 30deg}}}
drive: {q1: 10deg, q2: 30deg, q3: -45deg, w1: 5deg, w2: 20deg, w3: -10deg}
expect: {mobility: 6, loops: 0}
"""

TIMED = """\
linkc: 1
name: TimedRocker
parameters:
  r: 2
  k: 7
  g: 8
  s: 6
  w: 2
pairs:
  - type: revolute
    variables: [alpha]
    lower: Workbench
    upper: Input
  - type: revolute
    variables: [beta]
    lower: {link: Input, marker: {translate: [r, 0, 0]}}
    upper: Coupler
  - type: revolute
    variables: [gamma]
    lower: {link: Workbench, marker: {translate: [g, 0, 0]}}
    upper: Output
  - type: revolute
    variables: [delta]
    lower: {link: Output, marker: {translate: [s, 0, 0]}}
    upper: {link: Coupler, marker: {translate: [k, 0, 0]}}
drive: {alpha: 0.3 + w*t}
expect: {mobility: 1}
"""

DEG = math.pi / 180


def _write(tmp_path, name: str, text: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


@pytest.fixture
def models(tmp_path):
    return {"slider": _write(tmp_path, "slider", SLIDER), "arm": _write(tmp_path, "arm", ARM),
            "timed": _write(tmp_path, "timed", TIMED)}


def _json(result):
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)


def _axis_rot(axis, angle: float) -> np.ndarray:
    """Rodrigues rotation about ``axis`` (4x4)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    return m


# ----------------------------------------------------------------------- forward kinematics
def slider_links(v: dict, a=4.0, b=11.0, off=1.5) -> dict[str, np.ndarray]:
    frame = rot("z", 20 * DEG)
    guide = trans(0, off, 0) @ rot("y", 90 * DEG)
    block = frame @ guide @ trans(0, 0, v["x"]) @ np.linalg.inv(rot("y", 90 * DEG))
    rod = block @ rot("z", v["u"]) @ trans(-b, 0, 0)
    arm = frame @ rot("z", v["c"])
    return {"Frame": frame, "Block": block, "Rod": rod, "Arm": arm,
            "_pin": arm @ trans(a, 0, 0) @ rot("z", v["v"])}


def arm_links(v: dict, h=0.4, l1=0.5, l2=0.45) -> dict[str, np.ndarray]:
    column = rot("z", v["q1"])
    upper = column @ trans(0, 0, h) @ rot("x", 90 * DEG) @ rot("z", v["q2"])
    fore = upper @ trans(l1, 0, 0) @ rot("z", v["q3"])
    wrist = rot("z", v["w1"]) @ rot("x", v["w2"]) @ rot("z", v["w3"])
    hand = (fore @ trans(l2, 0, 0) @ rot("y", 90 * DEG) @ wrist
            @ np.linalg.inv(_axis_rot([1, 1, 0], 30 * DEG)))
    return {"Column": column, "Upper": upper, "Fore": fore, "Hand": hand}


def timed_links(v: dict, r=2.0, k=7.0, g=8.0, s=6.0) -> dict[str, np.ndarray]:
    inp = rot("z", v["alpha"])
    coupler = inp @ trans(r, 0, 0) @ rot("z", v["beta"])
    output = trans(g, 0, 0) @ rot("z", v["gamma"])
    return {"Input": inp, "Coupler": coupler, "Output": output,
            "_closed": output @ trans(s, 0, 0) @ rot("z", v["delta"]) @ trans(-k, 0, 0)}


def _assert_links(doc: dict, fk: dict[str, np.ndarray]) -> None:
    for name, want in fk.items():
        if not name.startswith("_"):
            np.testing.assert_allclose(doc["links"][name], want, atol=1e-9, err_msg=name)


# --------------------------------------------------------------------------- pose / compile
def test_pose_json_keys_and_forward_kinematics(models):
    s = _json(run_cli(["pose", models["slider"], "--json"]))
    assert list(s) == ["variables", "links", "residual"]
    assert set(s["variables"]) == {"x", "u", "c", "v"} and s["residual"] < 1e-10
    assert s["variables"]["x"] == 13.0
    fk = slider_links(s["variables"])
    _assert_links(s, fk)
    np.testing.assert_allclose(fk["_pin"], fk["Rod"], atol=1e-9)  # the loop closes
    pin = fk["Arm"] @ np.array([4, 0, 0, 1.0])
    block = fk["Block"][:, 3]
    assert math.dist(pin[:3], block[:3]) == pytest.approx(11, abs=1e-9)

    a = _json(run_cli(["pose", models["arm"], "--json"]))
    assert a["variables"]["w2"] == pytest.approx(20 * DEG) and a["residual"] == 0.0
    _assert_links(a, arm_links(a["variables"]))

    t = _json(run_cli(["pose", models["timed"], "--set", "t=0.4", "--json"]))
    assert t["variables"]["alpha"] == pytest.approx(0.3 + 2 * 0.4, abs=1e-12)
    fk = timed_links(t["variables"])
    _assert_links(t, fk)
    np.testing.assert_allclose(fk["_closed"], fk["Coupler"], atol=1e-9)


def test_compile_json_contract_keys(models):
    doc = _json(run_cli(["compile", models["slider"]]))
    for key in ("name", "mobility", "driving_variables", "parameters", "links", "pairs",
                "loops", "variables", "frozen", "closing_variables", "loop_variables"):
        assert key in doc, key
    assert doc["mobility"] == 1 and doc["parameters"] == {"a": 4.0, "b": 11.0, "off": 1.5}
    assert isinstance(doc["driving_variables"], dict)
    for pair in doc["pairs"]:
        assert set(pair) >= {"name", "type", "lower", "upper", "variables", "loop_closing"}
    (loop,) = doc["loops"]
    for key in ("pair", "loop_variables", "equations", "equations_generated",
                "equations_non_redundant", "non_redundant", "redundant", "redundancy_residual"):
        assert key in loop, key
    closing = [p for p in doc["pairs"] if p["loop_closing"]]
    assert [p["name"] for p in closing] == [loop["pair"]] == ["Pin"]
    # the closing pair's variables, at top level as DESIGN.md lists them (was missing)
    assert doc["closing_variables"] == loop["closing_variables"] == closing[0]["variables"]
    assert doc["loop_variables"] == loop["loop_variables"]
    arm = _json(run_cli(["compile", models["arm"]]))
    assert arm["closing_variables"] == [] and arm["loops"] == []
    assert list(arm["driving_variables"]) == ["q1", "q2", "q3", "w1", "w2", "w3"]


def test_stdout_is_only_the_document_warnings_on_stderr(models):
    result = run_cli(["pose", models["slider"], "--set", "x=12", "--json"])
    assert result.exit_code == 0
    json.loads(result.stdout)  # nothing else on stdout
    doc = _json(result)
    _assert_links(doc, slider_links(doc["variables"]))


# ----------------------------------------------------------- the other commands' JSON keys
def test_animate_kinematics_modes_json(models, tmp_path):
    out = tmp_path / "a.json"
    result = run_cli(["animate", models["slider"], "--drive", "x=12..14", "--frames", "5",
                      "--json", out, "--trace", "Rod:1,0,0"])
    assert result.exit_code == 0, result.stderr
    doc = json.loads(out.read_text())
    assert len(doc["frames"]) == 5 and list(doc["traces"]) == ["Rod:1,0,0"]
    for frame, point in zip(doc["frames"], doc["traces"]["Rod:1,0,0"], strict=True):
        assert list(frame) == ["variables", "links", "residual"] and frame["residual"] < 1e-10
        fk = slider_links(frame["variables"])
        _assert_links(frame, fk)
        np.testing.assert_allclose(point, (fk["Rod"] @ np.array([1, 0, 0, 1.0]))[:3], atol=1e-9)

    kin = _json(run_cli(["kinematics", models["timed"], "--link", "Coupler", "--order", "3",
                         "--time", "0..1", "--frames", "3", "--json"]))
    frame = kin["frames"][1]
    for key in ("variables", "rates", "time", "linear_velocity", "angular_velocity",
                "linear_acceleration", "angular_acceleration", "linear_velocity_magnitude",
                "variable_derivatives", "linear_jerk", "angular_jerk"):
        assert key in frame, key
    assert frame["time"] == 0.5 and frame["rates"]["alpha"] == pytest.approx(2.0)
    assert set(frame["variables"]) == set(frame["rates"]) == {"alpha", "beta", "gamma", "delta"}
    assert len(frame["angular_velocity"]) == 3
    # the coupler's angular velocity is d(alpha + beta)/dt (a planar chain)
    assert frame["angular_velocity"][2] == pytest.approx(
        frame["rates"]["alpha"] + frame["rates"]["beta"], abs=1e-9)

    modes = _json(run_cli(["modes", models["slider"], "--json"]))
    assert [m["index"] for m in modes["modes"]] == [0, 1]
    for m in modes["modes"]:
        assert set(m) >= {"index", "variables", "residual", "links"} and m["residual"] < 1e-10
        fk = slider_links(m["variables"])
        np.testing.assert_allclose(fk["_pin"], fk["Rod"], atol=1e-9)


def test_ik_branches_reproduce_the_target(models):
    pose = _json(run_cli(["pose", models["arm"], "--json"]))
    target = ",".join(repr(v) for row in pose["links"]["Hand"] for v in row)
    doc = _json(run_cli(["ik", models["arm"], "--end", "Hand", "--base", "Workbench",
                         "--target", target, "--json"]))
    assert doc["solved"] is True and doc["unknowns"] == ["q1", "q2", "q3", "w1", "w2", "w3"]
    branches = doc["target"]["branches"]
    assert len(branches) == 8  # shoulder x elbow x wrist flip
    want = np.array(pose["links"]["Hand"])
    for branch in branches:
        np.testing.assert_allclose(arm_links(branch["values"])["Hand"], want, atol=1e-9)
    drive = pose["variables"]
    assert any(all(math.isclose(math.remainder(b["values"][n] - drive[n], 2 * math.pi), 0,
                                abs_tol=1e-9) for n in drive) for b in branches)


def test_other_commands_exit_zero_and_are_deterministic(models, tmp_path):
    runs = []
    for k in range(2):
        folder = tmp_path / f"run{k}"
        folder.mkdir()
        for args in (["export", models["slider"], "-o", folder / "s.urdf"],
                     ["export", models["arm"], "-o", folder / "a.xml"],
                     ["view", models["timed"], "-o", folder / "t.html"],
                     ["pose", models["arm"], "--gltf", folder / "a.glb", "--vrml",
                      folder / "a.wrl"],
                     ["compile", models["timed"], "-o", folder / "c.json"]):
            result = run_cli(args)
            assert result.exit_code == 0, (args, result.stderr)
        graph = run_cli(["graph", models["slider"], "--format", "dot"])
        check = run_cli(["check", "--format", "json", *models.values()])
        assert check.exit_code == 0, check.stdout
        assert json.loads(check.stdout)["summary"]["invalid"] == 0
        runs.append(({p.name: p.read_bytes() for p in sorted(folder.iterdir())},
                     graph.stdout, check.stdout))
    assert runs[0] == runs[1]
    assert '"Pin"' in runs[0][1] or "Pin" in runs[0][1]


def test_exit_codes_and_no_partial_output(models, tmp_path):
    bad = _write(tmp_path, "bad", SLIDER.replace("a: 4", "a: 4 +"))
    keep = tmp_path / "keep.json"
    keep.write_text("old")
    result = run_cli(["compile", bad, "-o", keep])
    assert result.exit_code == 1 and keep.read_text() == "old"
    assert f"{bad}:6:" in result.stderr and ": error: " in result.stderr
    assert "Traceback" not in result.stderr
    fresh = tmp_path / "new.json"
    result = run_cli(["animate", models["slider"], "--drive", "x=13..40", "--frames", "20",
                      "--json", fresh])
    assert result.exit_code == 1 and not fresh.exists()  # the slider locks on the way
    assert "slider.yaml:" in result.stderr
    assert run_cli(["pose", models["slider"], "--no-such-option"]).exit_code == 2
    assert run_cli(["compile", models["slider"], "--param", "a=4 +"]).exit_code == 2


# ------------------------------------------------------------ --param / --set as one set
def test_param_assignments_do_not_depend_on_their_order(models):
    def pose(*params):
        args = ["pose", models["timed"], "--json"]
        for p in params:
            args += ["--param", p]
        return _json(run_cli(args))["variables"]

    want = pose("r=3", "k=8")
    # k=r+5 names r, which is overridden too: r's new value, whatever the order (was: 2+5)
    assert pose("k=r+5", "r=3") == want == pose("r=3", "k=r+5")
    assert pose("k=k+1", "r=k-6") == pose("k=8", "r=2")  # k names itself: the model's k
    fk = timed_links(want, r=3, k=8)
    np.testing.assert_allclose(fk["_closed"], fk["Coupler"], atol=1e-9)


def test_param_cycles_and_repeats_are_usage_errors(models):
    cycle = run_cli(["pose", models["timed"], "--param", "k=r+5", "--param", "r=k-5"])
    assert cycle.exit_code == 2 and "cycle (k -> r -> k)" in cycle.stderr
    twice = run_cli(["pose", models["timed"], "--param", "k=3", "--param", "k=4"])
    assert twice.exit_code == 2 and "given twice" in twice.stderr


def test_set_assignments_are_one_set(models):
    a = _json(run_cli(["pose", models["arm"], "--set", "q2=q1*2", "--set", "q1=15deg",
                       "--json"]))["variables"]
    assert a["q1"] == pytest.approx(15 * DEG) and a["q2"] == pytest.approx(30 * DEG)


# ---------------------------------------------------------------------------- sweep --seed
def test_sweep_seed_needs_samples(models, tmp_path):
    grid = run_cli(["sweep", models["slider"], "--param", "a=3..5:3", "--measure", "assembles",
                    "--seed", "4", "-o", tmp_path / "g.csv"])
    assert grid.exit_code == 2 and "--samples" in grid.stderr
    assert not (tmp_path / "g.csv").exists()
    ok = run_cli(["sweep", models["slider"], "--param", "a=3..5", "--samples", "4",
                  "--seed", "4", "--measure", "assembles", "-o", tmp_path / "s.csv"])
    assert ok.exit_code == 0, ok.stderr
    rows = (tmp_path / "s.csv").read_text().splitlines()
    assert rows[0].split(",")[0] == "a" and len(rows) == 5
    assert all(3 <= float(r.split(",")[0]) <= 5 for r in rows[1:])


# --------------------------------------------------------------------------------- expect:
def _check(path):
    result = run_cli(["check", path])
    return result.exit_code, [line for line in result.stderr.splitlines() if ": error: " in line]


def test_expect_unknown_name_does_not_hide_other_mismatches(tmp_path):
    path = _write(tmp_path, "e", SLIDER.replace(
        "expect: {mobility: 1, loops: 1}",
        "expect: {mobility: 2, loops: 3, variables: {nosuch: 1}}"))
    code, errors = _check(path)
    assert code == 1
    text = "\n".join(errors)
    assert "'nosuch' is not a joint variable" in text
    assert "expected mobility 2" in text and "expected 3 loop(s)" in text  # were hidden
    line = SLIDER.splitlines().index("expect: {mobility: 1, loops: 1}") + 1
    assert all(f"e.yaml:{line}:" in e for e in errors)
    # other commands still refuse the model (a typo in the file is an error of the file)
    pose = run_cli(["pose", path])
    assert pose.exit_code == 1 and "'nosuch' is not a joint variable" in pose.stderr


def test_expect_driving_variables_is_a_set(tmp_path):
    order = _write(tmp_path, "o", ARM.replace(
        "expect: {mobility: 6, loops: 0}",
        "expect: {mobility: 6, driving_variables: [w3, q2, q1, q3, w1, w2]}"))
    assert _check(order) == (0, [])
    wrong = _write(tmp_path, "w", SLIDER.replace(
        "expect: {mobility: 1, loops: 1}", "expect: {driving_variables: [c]}"))
    code, errors = _check(wrong)
    assert code == 1 and "not driving: c; also driving: x" in errors[0]
    twice = _write(tmp_path, "t", ARM.replace(
        "expect: {mobility: 6, loops: 0}",
        "expect: {mobility: 5, driving_variables: [q1, q1, q2, q3, w1, w2]}"))
    code, errors = _check(twice)
    assert code == 1 and any("'q1' is named twice" in e for e in errors)
    assert any("expected mobility 5" in e for e in errors)


# --------------------------------------------------------------- angles written as lengths
@pytest.mark.parametrize(("old", "new", "where", "what"), [
    ("  a: 4\n", "  a: 4deg\n", (6, 6), "'a' is an angle (4deg) but is used as a length"),
    ("translate: [a, 0, 0]", "translate: [2rad, 0, 0]", (28, 46), "'2rad' is an angle"),
    ("drive: {x: 13,", "drive: {x: 13deg,", (30, 14), "drive: 'x' (a translation)"),
])
def test_angle_in_a_length_slot_is_a_located_error(tmp_path, old, new, where, what):
    assert old in SLIDER
    path = _write(tmp_path, "u", SLIDER.replace(old, new))
    code, errors = _check(path)
    assert code == 1 and len(errors) == 1
    assert errors[0].startswith(f"{path}:{where[0]}:{where[1]}: error: ")
    assert what in errors[0]


def test_angles_that_are_lengths_by_their_writing_are_fine(tmp_path):
    text = """\
linkc: 1
name: Arc
parameters: {r: 2, th: 30deg}
derived: {arc: r*th, half: th/2}
pairs:
  - type: revolute
    variables: [q]
    lower:
      link: Workbench
      marker: {translate: [arc, r*sin(th), 0], rotate: {axis: z, angle: half}}
    upper: {link: A, marker: {translate: [r*cos(30deg), 0, 0]}}
  - type: prismatic
    variables: [d]
    lower: A
    upper: B
    limits: {d: [0, 2*r]}
geometry:
  A:
    - cylinder: {radius: r/10, height: 1}
drive: {q: th, d: r}
"""
    path = _write(tmp_path, "arc", text)
    assert _check(path) == (0, [])
    doc = _json(run_cli(["pose", path, "--json"]))
    # the marker of pair 1: translate [r*th, r*sin(th)] with Rz(th/2), then Rz(q) and the
    # upper marker's inverse translation
    want = (trans(2 * 30 * DEG, 2 * math.sin(30 * DEG), 0) @ rot("z", 15 * DEG)
            @ rot("z", 30 * DEG) @ trans(-2 * math.cos(30 * DEG), 0, 0))
    np.testing.assert_allclose(doc["links"]["A"], want, atol=1e-12)
    bad = _write(tmp_path, "bad", text.replace("r/10", "th/10").replace("2*r]", "2*th]"))
    code, errors = _check(bad)
    assert code == 1 and len(errors) == 1  # th reported once, at its definition
    assert errors[0].startswith(f"{bad}:3:") and "'th' is an angle (30deg)" in errors[0]


# ------------------------------------------------------------- URDF round trip of a placed model
def test_urdf_of_a_placed_model_imports_back(models, tmp_path):
    urdf = tmp_path / "s.urdf"
    assert run_cli(["export", models["slider"], "-o", urdf]).exit_code == 0
    back = tmp_path / "back.yaml"
    result = run_cli(["import", urdf, "-o", back])
    assert result.exit_code == 0, result.stderr  # was: the pair name 'Base-0' is reserved
    doc = _json(run_cli(["pose", back, "--set", "x=13", "--set", "c=0.5", "--set", "u=0.2",
                         "--json"]))
    fk = slider_links({"x": 13, "c": 0.5, "u": 0.2, "v": 0.0})
    for link in ("Frame", "Block", "Arm", "Rod"):  # the loop is open in URDF: tree links
        np.testing.assert_allclose(doc["links"][link], fk[link], atol=1e-9, err_msg=link)


def test_reserved_pair_names_match_the_compiler():
    from linkc.compiler.resolve import PLACEMENT_PAIR
    from linkc.interop.document import RESERVED_PAIR_NAMES

    assert RESERVED_PAIR_NAMES == {PLACEMENT_PAIR}


# ---------------------------------------------------------------------- animate --time
def test_animate_time_range_of_a_time_driven_model(models, tmp_path):
    out, csv = tmp_path / "t.json", tmp_path / "t.csv"
    result = run_cli(["animate", models["timed"], "--time", "0..1", "--frames", "5", "--json",
                      out, "--csv", csv])
    assert result.exit_code == 0, result.stderr
    frames = json.loads(out.read_text())["frames"]
    times = [k / 4 for k in range(5)]
    for t, frame in zip(times, frames, strict=True):
        assert frame["variables"]["alpha"] == pytest.approx(0.3 + 2 * t, abs=1e-12)
        fk = timed_links(frame["variables"])
        _assert_links(frame, fk)
        np.testing.assert_allclose(fk["_closed"], fk["Coupler"], atol=1e-9)
    rows = csv.read_text().splitlines()[1:]
    assert [float(r.split(",")[1]) for r in rows] == times  # cycle time = the time span
    # the same frames as pose --set t=
    for t, frame in zip(times, frames, strict=True):
        one = _json(run_cli(["pose", models["timed"], "--set", f"t={t}", "--json"]))
        for name, value in one["variables"].items():
            assert frame["variables"][name] == pytest.approx(value, abs=1e-9)


def test_animate_time_with_a_nonlinear_time_function(tmp_path):
    path = _write(tmp_path, "sine", TIMED.replace("0.3 + w*t", "0.3 + 0.5*sin(w*t)"))
    out = tmp_path / "s.json"
    result = run_cli(["animate", path, "--time", "0..2", "--frames", "7", "--json", out,
                      "--param", "w=3"])
    assert result.exit_code == 0, result.stderr
    frames = json.loads(out.read_text())["frames"]
    for k, frame in enumerate(frames):
        t = 2 * k / 6
        assert frame["variables"]["alpha"] == pytest.approx(0.3 + 0.5 * math.sin(3 * t),
                                                            abs=1e-12)
        fk = timed_links(frame["variables"])
        np.testing.assert_allclose(fk["_closed"], fk["Coupler"], atol=1e-9)


def test_animate_time_usage_errors(models):
    drive_t = run_cli(["animate", models["timed"], "--drive", "t=0..1"])
    assert drive_t.exit_code == 2 and "--time" in drive_t.stderr
    untimed = run_cli(["animate", models["slider"], "--time", "0..1"])
    assert untimed.exit_code == 2 and "drive: values use the time t" in untimed.stderr
    backwards = run_cli(["animate", models["timed"], "--time", "1..0"])
    assert backwards.exit_code == 2 and "B > A" in backwards.stderr
    both = run_cli(["animate", models["timed"], "--time", "0..1", "--drive", "alpha=0..1"])
    assert both.exit_code == 2 and "cannot be combined" in both.stderr
    huge = run_cli(["animate", models["timed"], "--time", "0..1", "--frames", "1000000000"])
    assert huge.exit_code == 2 and "budget" in huge.stderr  # refused before any work

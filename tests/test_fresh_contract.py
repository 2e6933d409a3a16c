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


# ----------------------------------------------- the manual's worked examples, re-formulated
#: the Quick Tour four-bar (l0 15, l1 5, l2 10, l3 15) with other names, the coupler's
#: markers turned 90deg, the rocker's frame at D, and the loop closed at the crank pin B
FOURBAR = """\
linkc: 1
name: FreshFourBar
ground: Earth
workbench: Base
parameters: {g: 15, c: 5, k: 10, r: 15}
pairs:
  - type: revolute
    name: A
    variables: [a1]
    lower: Base
    upper: Crank
  - type: revolute
    name: D
    variables: [d4]
    lower: {link: Base, marker: {origin: [g, 0, 0], z: [0, 0, 1]}}
    upper: Rocker
  - type: revolute
    name: C
    variables: [c3]
    lower: {link: Coupler, marker: {rotate: {axis: z, angle: 90deg}, translate: [0, k, 0]}}
    upper: {link: Rocker, marker: {translate: [-r, 0, 0]}}
  - type: revolute
    name: B
    variables: [b2]
    lower: {link: Crank, marker: {translate: [c, 0, 0]}}
    upper: {link: Coupler, marker: {rotate: {axis: z, angle: 90deg}}}
drive: {a1: 45deg, c3: -2.2, d4: -1.0}
expect: {mobility: 1, loops: 1, driving_variables: [a1], mode: 0}
"""

#: the same chain cut at D: the RRR arm of the manual's PatternSolve example
CUT = """\
linkc: 1
name: CutFourBar
parameters: {g: 15, c: 5, k: 10, r: 15}
pairs:
  - type: revolute
    variables: [a1]
    lower: Workbench
    upper: Crank
  - type: revolute
    variables: [b2]
    lower: {link: Crank, marker: {translate: [c, 0, 0]}}
    upper: {link: Coupler, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: revolute
    variables: [c3]
    lower: {link: Coupler, marker: {rotate: {axis: z, angle: 90deg}, translate: [0, k, 0]}}
    upper: Rocker
drive: {a1: 45deg}
"""


def _fourbar_angles(a1: float, g=15.0, c=5.0, k=10.0, r=15.0) -> list[tuple[float, float]]:
    """(b2, c3) of both assemblies, by intersecting circles (numpy, not linkc)."""
    b = np.array([c * math.cos(a1), c * math.sin(a1)])
    d = np.array([g, 0.0])
    dist = np.linalg.norm(d - b)
    along = (k * k - r * r + dist * dist) / (2 * dist)
    h = math.sqrt(k * k - along * along)
    u = (d - b) / dist
    out = []
    for sign in (1, -1):
        p = b + along * u + sign * h * np.array([-u[1], u[0]])
        coupler = math.atan2(*(p - b)[::-1])
        rocker = math.atan2(*(d - p)[::-1])
        out.append((math.remainder(coupler - a1, 2 * math.pi),
                    math.remainder(rocker - coupler, 2 * math.pi)))
    return out


def _same_angle(a: float, b: float) -> bool:
    return abs(math.remainder(a - b, 2 * math.pi)) < 1e-9


def test_manual_fourbar_closed_at_another_pair(tmp_path):
    path = _write(tmp_path, "fourbar", FOURBAR)
    assert _check(path) == (0, [])
    v = _json(run_cli(["pose", path, "--json"]))["variables"]
    # the manual's $DerivedParametersB: {theta2 -> 0.40727, theta3 -> -2.21875}
    assert v["b2"] == pytest.approx(0.40727, abs=5e-6)
    assert v["c3"] == pytest.approx(-2.21875, abs=5e-6)
    assert _same_angle(v["d4"], v["a1"] + v["b2"] + v["c3"])  # the rocker's frame sits at D
    modes = _json(run_cli(["modes", path, "--json"]))["modes"]
    got = sorted((m["variables"]["b2"], math.remainder(m["variables"]["c3"], 2 * math.pi))
                 for m in modes)
    want = sorted(_fourbar_angles(45 * DEG))
    np.testing.assert_allclose(got, want, atol=1e-9)
    for a1 in (100, 200, 330):
        one = _json(run_cli(["pose", path, "--set", f"a1={a1}deg", "--json"]))["variables"]
        assert any(_same_angle(one["b2"], b) and _same_angle(one["c3"], c)
                   for b, c in _fourbar_angles(a1 * DEG))


def test_manual_fourbar_closed_form_branches(tmp_path):
    path = _write(tmp_path, "fourbar", FOURBAR)
    doc = _json(run_cli(["compile", path, "--closed-form"]))
    cf = doc["loops"][0]["closed_form"]
    assert cf["solved"] is True and set(cf["unknowns"]) == {"c3", "d4"}
    for a1, params in ((45, {}), (160, {"g": 14, "c": 4})):
        want = _fourbar_angles(a1 * DEG, **{k: float(v) for k, v in params.items()})
        args = [x for k, v in params.items() for x in ("--param", f"{k}={v}")]
        seen = []
        for branch in (0, 1):
            v = _json(run_cli(["pose", path, "--branch", str(branch), "--set", f"a1={a1}deg",
                               "--json", *args]))["variables"]
            seen.append((v["b2"], v["c3"]))
        for b, c in want:
            assert any(_same_angle(b, sb) and _same_angle(c, sc) for sb, sc in seen)


def test_manual_pattern_solve_of_the_cut_fourbar(tmp_path):
    """The manual's GenerateInvKinEquations + PatternSolve: the four-bar cut at D is an RRR
    arm; the TCP {l3, 0, 0} of link3 must reach the base point {l0, 0, 0} with theta1 known.
    The manual finds template T7 and two solutions, cos(theta3) = (l0^2 + l1^2 - l2^2 - l3^2 -
    2 l0 l1 cos(theta1)) / (2 l2 l3)."""
    path = _write(tmp_path, "cut", CUT)
    for a1, (g, c, k, r) in ((45, (15, 5, 10, 15)), (100, (14, 4, 10, 15))):
        doc = _json(run_cli(["ik", path, "--end", "Rocker", "--base", "Workbench",
                             "--end-marker", f"{r},0,0", "--position-only", "--free",
                             f"a1={a1}deg", "--target", f"{g},0,0", "--json",
                             "--param", f"g={g}", "--param", f"c={c}", "--param", f"k={k}"]))
        assert doc["method"] == "templates" and doc["structure"]["templates"] == ["T7"]
        branches = doc["target"]["branches"]
        assert len(branches) == 2
        cos3 = (g * g + c * c - k * k - r * r - 2 * g * c * math.cos(a1 * DEG)) / (2 * k * r)
        assert sorted(math.cos(b["values"]["c3"]) for b in branches) == pytest.approx(
            [cos3, cos3], abs=1e-12)
        want = _fourbar_angles(a1 * DEG, g, c, k, r)
        for b in branches:
            assert any(_same_angle(b["values"]["b2"], wb) and _same_angle(b["values"]["c3"], wc)
                       for wb, wc in want)


#: the manual's time-dependent crank slider (section 2.6, crank 11, rod 12) closed at the
#: crank pin instead of the slider, the guide written as a turned marker, driven by t
CRANK_SLIDER_T = """\
linkc: 1
name: FreshCrankSlider
parameters: {l1: 11, l2: 12, l0: 15, w: 3}
pairs:
  - type: prismatic
    name: Guide
    variables: [s]
    lower: {link: Workbench, marker: {rotate: {axis: y, angle: 90deg}, translate: [l0, 0, 0]}}
    upper: {link: Slider, marker: {rotate: {axis: y, angle: 90deg}}}
  - type: revolute
    name: Wrist
    variables: [th3]
    lower: {link: Rod, marker: {translate: [l2, 0, 0]}}
    upper: Slider
  - type: revolute
    name: Main
    variables: [th1]
    lower: Workbench
    upper: Crank
  - type: revolute
    name: CrankPin
    variables: [th2]
    lower: {link: Crank, marker: {translate: [l1, 0, 0]}}
    upper: Rod
drive: {th1: 0.2 + w*t, th3: 0.1}
expect: {mobility: 1, loops: 1}
"""


def _manual_rates(v: dict, rate: float) -> tuple[float, float]:
    """The manual's $TimeDependentVariables: D[theta2] = -(12 + 11 Cos[theta2 + theta3]
    Sec[theta3]) / 12 theta1', D[theta3] = 11 Cos[theta2 + theta3] Sec[theta3] / 12 theta1'."""
    q = 11 * math.cos(v["th2"] + v["th3"]) / math.cos(v["th3"])
    return -(12 + q) / 12 * rate, q / 12 * rate


def test_manual_time_dependent_crank_slider(tmp_path):
    path = _write(tmp_path, "cs", CRANK_SLIDER_T)
    # th1 carries the time function: it stays the driver although pairs defined before it
    # could drive (the compiler used to take th3 and the model could not move in time)
    assert _check(path) == (0, [])
    assert list(_json(run_cli(["compile", path]))["driving_variables"]) == ["th1"]
    doc = _json(run_cli(["kinematics", path, "--link", "Rod", "--time", "0..0.5", "--frames",
                         "5", "--json"]))
    for k, frame in enumerate(doc["frames"]):
        v, r = frame["variables"], frame["rates"]
        assert frame["time"] == pytest.approx(k / 8)
        assert v["th1"] == pytest.approx(0.2 + 3 * k / 8, abs=1e-12) and r["th1"] == 3.0
        d2, d3 = _manual_rates(v, 3.0)
        assert r["th2"] == pytest.approx(d2, abs=1e-9)
        assert r["th3"] == pytest.approx(d3, abs=1e-9)
        slider = 11 * math.cos(v["th1"]) + 12 * math.cos(v["th1"] + v["th2"])
        assert 15 + v["s"] == pytest.approx(slider, abs=1e-9)
    # ToTimeDependentLinkage's default driving velocity is 1 (no t in drive:)
    plain = _write(tmp_path, "plain", CRANK_SLIDER_T.replace(
        "drive: {th1: 0.2 + w*t,", "actuated: [th1]\ndrive: {th1: 30deg,"))
    doc = _json(run_cli(["kinematics", plain, "--link", "Rod", "--set", "th1=30deg",
                         "--json"]))
    (frame,) = doc["frames"]
    d2, d3 = _manual_rates(frame["variables"], 1.0)
    assert frame["rates"]["th1"] == 1.0 and frame["time"] is None
    assert frame["rates"]["th2"] == pytest.approx(d2, abs=1e-9)
    assert frame["rates"]["th3"] == pytest.approx(d3, abs=1e-9)


def test_time_function_on_a_loop_variable_is_a_compile_error(tmp_path):
    text = CRANK_SLIDER_T.replace("    upper: Rod\n", "    upper: Rod\n    loop_variables: "
                                  "[s, th1]\n")
    path = _write(tmp_path, "lv", text)
    code, errors = _check(path)
    line = text.splitlines().index("drive: {th1: 0.2 + w*t, th3: 0.1}") + 1
    assert code == 1 and errors[0].startswith(f"{path}:{line}:9: error: ")
    assert "'th1' is given as a function of the time t" in errors[0]
    assert "actuated: [th1]" in errors[0]


CYLINDER = """\
linkc: 1
name: Cylinder
parameters: {r: 45, rod: 100, off: 0deg, tilt: 30deg, gap: 80}
placement: {rotate: {axis: x, angle: tilt}}
pairs:
  - type: revolute
    name: Journal
    variables: [q]
    lower: Workbench
    upper: Crank
    pose: {q: off}
  - type: prismatic
    name: Bore
    variables: [z]
    lower: {link: Workbench, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    upper: {link: Head, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
  - type: revolute
    name: Gudgeon
    variables: [g]
    lower: Head
    upper: {link: Rod, marker: {translate: [0, rod, 0]}}
  - type: revolute
    name: Big
    variables: [b]
    lower: {link: Crank, marker: {translate: [0, r, 0]}}
    upper: Rod
drive: {q: 0deg, z: 145, g: 0}
expect: {mobility: 1, loops: 1, driving_variables: [q]}
"""

TRIPLE = """\
linkc: 1
name: Triple
parameters: {r: 45, rod: 100, gap: 80, lean: 30deg}
attach:
  - model: cyl.yaml
    as: c1
    common: [r, rod, q, gap]
    parameters: {tilt: lean, off: 0deg}
  - model: cyl.yaml
    as: c2
    placement: {translate: [gap, 0, 0]}
    common: [r, rod, q, gap]
    parameters: {tilt: -lean, off: 120deg}
  - model: cyl.yaml
    as: c3
    placement: {translate: [2*gap, 0, 0]}
    common: [r, rod, q, gap]
    parameters: {tilt: lean, off: 240deg}
drive: {q: 10deg}
expect: {mobility: 1, loops: 3, driving_variables: [q]}
"""


def _head(q: float, off: float, tilt: float, x: float, r=45.0, rod=100.0) -> np.ndarray:
    """The piston head of one cylinder (numpy): the crank pin at Rz(q + off) (0, r), the
    head on the bore's y-axis at rod from it, the bore turned by tilt about x, moved by x."""
    phi = q + off
    z = r * math.cos(phi) + math.sqrt(rod * rod - (r * math.sin(phi)) ** 2)
    return (trans(x, 0, 0) @ rot("x", tilt) @ np.array([0, z, 0, 1.0]))[:3]


def test_manual_attach_linkage_three_cylinders(tmp_path):
    (tmp_path / "cyl.yaml").write_text(CYLINDER)
    path = _write(tmp_path, "triple", TRIPLE)
    assert _check(path) == (0, [])
    doc = _json(run_cli(["compile", path]))
    # non-common names are qualified by the instance (AttachLinkage's p1, p1$1, ...)
    assert doc["parameters"] == {"gap": 80.0, "lean": pytest.approx(30 * DEG),
                                 "c1.off": 0.0, "c2.off": pytest.approx(120 * DEG),
                                 "c3.off": pytest.approx(240 * DEG), "r": 45.0, "rod": 100.0}
    assert list(doc["driving_variables"]) == ["q"]
    assert doc["closing_variables"] == ["c1.b", "c2.b", "c3.b"]
    cases = [((), (30, 0, 120, 240)), (("lean=45deg", "c2.off=0"), (45, 0, 0, 240))]
    for params, (lean, *offs) in cases:
        args = [x for p in params for x in ("--param", p)]
        for q in (10, 95, 250):
            pose = _json(run_cli(["pose", path, "--set", f"q={q}deg", "--json", *args]))
            for i, off in enumerate(offs):
                tilt = lean if i != 1 else -lean
                want = _head(q * DEG, off * DEG, tilt * DEG, 80.0 * i)
                got = np.array(pose["links"][f"c{i + 1}.Head"])[:3, 3]
                np.testing.assert_allclose(got, want, atol=1e-9, err_msg=f"c{i + 1} q={q}")


@pytest.mark.parametrize("args", [
    ["pose", "--set", "x=13deg"],
    ["modes", "--set", "x=2*6deg"],
    ["animate", "--drive", "x=12..13deg"],
    ["animate", "--keyframe", "x=12", "--keyframe", "x=(13)rad"],
    ["kinematics", "--link", "Rod", "--set", "x=13deg"],
    ["export", "--set", "x=13deg"],
])
def test_angle_for_a_translational_variable_on_the_command_line(models, tmp_path, args):
    command, *rest = args
    extra = ["-o", tmp_path / "out.urdf"] if command == "export" else []
    result = run_cli([command, models["slider"], *rest, *extra])
    assert result.exit_code == 2, result.stderr
    assert "'x' is a translation (a length)" in result.stderr
    assert not (tmp_path / "out.urdf").exists()
    # the same numbers without the unit are fine, and angles stay angles
    v = _json(run_cli(["pose", models["slider"], "--set", "x=12.5", "--json"]))["variables"]
    assert v["x"] == 12.5
    q = _json(run_cli(["pose", models["arm"], "--set", "q1=13deg", "--json"]))["variables"]
    assert q["q1"] == pytest.approx(13 * DEG)


def test_angle_for_a_length_parameter_on_the_command_line(models, tmp_path):
    for args in (["pose", models["slider"], "--param", "a=4deg"],
                 ["compile", models["slider"], "--param", "off=0.5rad"],
                 ["sweep", models["slider"], "--param", "a=3deg..5deg:3", "--measure",
                  "assembles", "-o", tmp_path / "s.csv"],
                 ["sweep", models["slider"], "--param", "a=3..5:3", "--param", "b=11deg",
                  "--measure", "assembles", "-o", tmp_path / "s.csv"]):
        result = run_cli(args)
        assert result.exit_code == 2, (args, result.stderr)
        assert "is used as a length in the model" in result.stderr
    assert not (tmp_path / "s.csv").exists()
    # through a derived parameter, and through an attached instance's common parameter
    derived = _write(tmp_path, "derived", SLIDER.replace(
        "  off: 1.5\n", "  off: 1.5\nderived: {half: a/2}\n").replace(
        "translate: [a, 0, 0]", "translate: [2*half, 0, 0]"))
    assert run_cli(["pose", derived, "--param", "a=4deg"]).exit_code == 2
    (tmp_path / "cyl.yaml").write_text(CYLINDER)
    triple = _write(tmp_path, "triple", TRIPLE)
    bad = run_cli(["pose", triple, "--param", "rod=100deg"])
    assert bad.exit_code == 2 and "'rod' is used as a length" in bad.stderr
    # angles stay angles, lengths plain numbers
    ok = _json(run_cli(["pose", triple, "--param", "lean=40deg", "--param", "c2.off=10deg",
                        "--param", "rod=110", "--json"]))
    want = _head(10 * DEG, 10 * DEG, -40 * DEG, 80.0, rod=110.0)
    np.testing.assert_allclose(np.array(ok["links"]["c2.Head"])[:3, 3], want, atol=1e-9)


def test_misspelt_expect_key_does_not_hide_other_mismatches(tmp_path):
    path = _write(tmp_path, "k", SLIDER.replace(
        "expect: {mobility: 1, loops: 1}", "expect: {mobilty: 2, loops: 3, tolerance: -1}"))
    code, errors = _check(path)
    text = "\n".join(errors)
    assert code == 1 and "unknown key 'mobilty'; did you mean 'mobility'?" in text
    assert "must be > 0" in text and "expected 3 loop(s)" in text  # loops was hidden
    assert run_cli(["pose", path]).exit_code == 1  # the file is still invalid elsewhere
    both = _write(tmp_path, "b", SLIDER.replace(
        "expect: {mobility: 1, loops: 1}", "expect: {mobilty: 2, loops: 3}\nbogus: 1"))
    code, errors = _check(both)  # a problem outside expect: stops as before
    assert code == 1 and len(errors) == 2 and not any("loop(s)" in e for e in errors)


@pytest.mark.parametrize(("old", "new", "what"), [
    ("drive: {x: 13, c: 60deg}", "drive: {x: 13, c: 60deg}\nrates: {x: 2deg}",
     "rates: 'x' (a translation's speed)"),
    ("expect: {mobility: 1, loops: 1}", "expect: {variables: {x: 13deg}}",
     "expected 'x' (a translation)"),
    ("expect: {mobility: 1, loops: 1}", "motions: {m: {keyframes: [{x: 12}, {x: 13deg}]}}",
     "keyframe 'x' (a translation)"),
    ("    variables: [x]\n", "    variables: [x]\n    pose: {x: 1deg}\n",
     "pose: 'x' (a translation offset)"),
])
def test_angle_in_other_translation_slots(tmp_path, old, new, what):
    assert old in SLIDER
    code, errors = _check(_write(tmp_path, "s", SLIDER.replace(old, new)))
    assert code == 1 and len(errors) == 1 and what in errors[0]


def test_angle_in_a_sets_file_length_column(models, tmp_path):
    out = tmp_path / "out.csv"
    for header, row, column in (("x", "13deg", 1), ("x,a", "12.5,4deg", 6)):
        sets = tmp_path / "sets.csv"
        sets.write_text(f"{header}\n12\n{row}\n" if header == "x" else
                        f"{header}\n12,4\n{row}\n")
        result = run_cli(["pose", models["slider"], "--sets", sets, "-o", out])
        assert result.exit_code == 1 and not out.exists()
        assert f"{sets}:3:{column}: error: column " in result.stderr
    sets.write_text("x,a\n12,4\n12.5,4.25\n")
    assert run_cli(["pose", models["slider"], "--sets", sets, "-o", out]).exit_code == 0
    rows = out.read_text().splitlines()
    assert len(rows) == 3


def test_time_motion_refuses_a_huge_frame_count_before_building_anything(models, monkeypatch):
    """--time with --frames 1e9 was refused only after a list of 1e9 resolutions had been
    built (32 s and gigabytes); the budget is now checked on the count itself."""
    import linkc
    from linkc.errors import ArgumentError
    from linkc.numeric import frames, motion

    def no_lists(*args, **kwargs):
        raise AssertionError("resolutions() must not be asked for a billion segments")

    linkage = linkc.compile_file(models["timed"])
    monkeypatch.setattr(motion, "resolutions", no_lists)
    with pytest.raises(ArgumentError, match="`frames` 1000000000"):
        frames.time_motion(linkage, (0.0, 1.0), frames=10**9)

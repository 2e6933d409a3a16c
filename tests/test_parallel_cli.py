"""The command line of issue 17: ``linkc modes``, ``pose/animate --mode K``, ``pose
--target`` (the inverse linkage, numeric and closed form), ``animate --target-keyframe``,
``drive_by:`` and ``expect: {mode}``; bad input as located errors with exit 1 (2 for a
malformed option). Forward kinematics of the PUMA is recomputed here from its DH table."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, run_cli

FOURBAR = str(MODELS / "fourbar.yaml")
PUMA = str(MODELS / "puma560.yaml")
DELTA = str(MODELS / "delta_robot.yaml")
RRR3 = str(MODELS / "rrr3.yaml")

#: PUMA 560 Denavit-Hartenberg table (a, d, alpha) of models/puma560.yaml, theta = q_k
PUMA_DH = [(0, 500, -math.pi / 2), (400, 200, 0), (0, -25, math.pi / 2), (0, 325, -math.pi / 2),
           (0, 0, math.pi / 2), (0, 0, 0)]


def _puma_fk(q: list[float]) -> np.ndarray:
    """T_link0_link6 = prod Rz(theta) Tz(d) Tx(a) Rx(alpha), written out here."""
    t = np.eye(4)
    for (a, d, alpha), theta in zip(PUMA_DH, q, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        t = t @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                          [0, sa, ca, d], [0, 0, 0, 1]])
    return t


def _json(result) -> dict:
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)


def test_modes_json_lists_the_two_fourbar_modes():
    doc = _json(run_cli(["modes", FOURBAR, "--set", "theta1=45deg", "--json"]))
    assert [m["index"] for m in doc["modes"]] == [0, 1]
    assert set(doc["modes"][0]) == {"index", "variables", "residual", "links"}
    got = [(m["variables"]["theta2"], m["variables"]["theta3"]) for m in doc["modes"]]
    np.testing.assert_allclose(got, [(-2.5763394, 2.2187466), (0.4072696, -2.2187466)],
                               atol=5e-7)
    assert doc["model_mode"] == 1 and all(m["residual"] < 1e-10 for m in doc["modes"])
    table = run_cli(["modes", FOURBAR])
    assert table.exit_code == 0 and "2 assembly modes" in table.stdout


def test_pose_mode_is_the_listed_mode_and_a_missing_mode_is_a_usage_error():
    modes = _json(run_cli(["modes", FOURBAR, "--set", "theta1=100deg", "--json"]))["modes"]
    for m in modes:
        pose = _json(run_cli(["pose", FOURBAR, "--set", "theta1=100deg", "--mode",
                              str(m["index"]), "--json"]))
        for name, value in m["variables"].items():
            assert pose["variables"][name] == pytest.approx(value, abs=1e-12)
    bad = run_cli(["pose", FOURBAR, "--mode", "2"])
    assert bad.exit_code == 2 and "--mode 2: 2 assembly modes found" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_animate_from_mode_zero_stays_in_it():
    doc = _json(run_cli(["animate", FOURBAR, "--drive", "theta1=45deg..60deg", "--frames", "4",
                         "--mode", "0", "--json", "-"]))
    first = doc["frames"][0]["variables"]
    assert first["theta2"] == pytest.approx(-2.5763394, abs=5e-7)
    assert all(f["variables"]["theta2"] < -1.5 for f in doc["frames"])


@pytest.mark.parametrize("branch", [None, "0"])
def test_pose_target_reproduces_a_puma_placement(branch):
    q_gen = [0.3, -0.4, 0.5, 0.2, 0.6, -0.3]
    target = _puma_fk(q_gen)
    spec = ",".join(repr(float(v)) for v in target.ravel())
    args = ["pose", PUMA, "--target", f"link6={spec}", "--target-base", "link0", "--json"]
    if branch is not None:
        args += ["--branch", branch]
    doc = _json(run_cli(args))
    drivers = doc["target"]["drivers"]
    q = [drivers[f"q{k}"] for k in range(1, 7)]
    np.testing.assert_allclose(_puma_fk(q), target, atol=1e-9)
    if branch is None:  # continued from the model's pose: the generating actuators
        np.testing.assert_allclose(q, q_gen, atol=1e-9)
    else:
        assert doc["closed_form"] == {"branch": 0, "used": True}
    assert doc["target"]["error"] < 1e-9


def test_pose_target_position_of_the_delta_platform_and_back():
    want = [1.5, -2.0, -21.0]
    doc = _json(run_cli(["pose", DELTA, "--target", f"movingPlatform={','.join(map(str, want))}",
                         "--target-base", "basePlatform", "--json"]))
    np.testing.assert_allclose([row[3] for row in doc["links"]["movingPlatform"][:3]], want,
                               atol=1e-9)
    drivers = doc["target"]["drivers"]
    # forward kinematics from the returned actuators gives the target back
    sets = [f"--set={n}={drivers[n]!r}" for n in ("q1", "q2", "q3")]
    back = _json(run_cli(["pose", DELTA, *sets, "--json"]))
    np.testing.assert_allclose([row[3] for row in back["links"]["movingPlatform"][:3]], want,
                               atol=1e-9)


@pytest.mark.parametrize("target, status, text", [
    ("movingplatform=1,2,3", 2, "did you mean 'movingPlatform'"),
    ("movingPlatform=1,2", 2, "expects x,y,z[,rx,ry,rz] or 16 numbers"),
    ("movingPlatform=1,2,foo", 2, "foo"),
    ("1,2,3", 2, "LINK=x,y,z"),
    ("movingPlatform=0,0,-60", 1, "out of reach"),
])
def test_bad_targets(target, status, text):
    result = run_cli(["pose", DELTA, "--target", target])
    assert result.exit_code == status, result.stderr
    assert text in result.stderr and "Traceback" not in result.stderr
    if status == 1:
        assert result.stderr.startswith("<--target movingPlatform>")


DRIVE_BY = """
linkc: 1
name: FiveBarByTip
workbench: ground
parameters: {d: 4, l1: 5, l2: 7}
pairs:
  - {type: rotational, variables: [q1], lower: ground, upper: left_arm}
  - {type: rotational, variables: [q2],
     lower: {link: ground, marker: {translate: [d, 0, 0]}},
     upper: right_arm}
  - {type: rotational, variables: [e1],
     lower: {link: left_arm, marker: {translate: [l1, 0, 0]}},
     upper: left_bar}
  - {type: rotational, variables: [e2],
     lower: {link: right_arm, marker: {translate: [l1, 0, 0]}},
     upper: right_bar}
  - {type: rotational, variables: [tip],
     lower: {link: left_bar, marker: {translate: [l2, 0, 0]}},
     upper: {link: right_bar, marker: {translate: [l2, 0, 0]}}}
  - {type: fixed, lower: {link: left_bar, marker: {translate: [l2, 0, 0]}}, upper: pen}
actuated: [q1, q2]
drive: {q1: 120deg, q2: 60deg, e1: -70deg, e2: 70deg}   # the pen above the base
drive_by: {link: pen, base: ground}
"""


def test_drive_by_makes_the_target_the_drivers(tmp_path: Path):
    path = tmp_path / "fivebar.yaml"
    path.write_text(DRIVE_BY)
    doc = _json(run_cli(["pose", str(path), "--target", "2.5,9,0", "--json"]))
    assert doc["target"]["link"] == "pen" and doc["target"]["base"] == "ground"
    np.testing.assert_allclose([row[3] for row in doc["links"]["pen"][:3]], [2.5, 9, 0],
                               atol=1e-9)
    q1, q2 = doc["target"]["drivers"]["q1"], doc["target"]["drivers"]["q2"]
    # independently: the elbows are l2 = 7 from the tip
    for base, q in (((0, 0), q1), ((4, 0), q2)):
        elbow = np.array(base) + 5 * np.array([math.cos(q), math.sin(q)])
        assert float(np.linalg.norm(elbow - [2.5, 9])) == pytest.approx(7, abs=1e-9)
    # a Cartesian path: straight line, every frame on it
    anim = _json(run_cli(["animate", str(path), "--target-keyframe", "2.5,9,0",
                          "--target-keyframe", "0.5,8,0", "--resolution", "4", "--json", "-"]))
    pts = np.array([[row[3] for row in f["links"]["pen"][:2]] for f in anim["frames"]])
    np.testing.assert_allclose(pts, np.linspace([2.5, 9], [0.5, 8], 5), atol=1e-9)
    bad = tmp_path / "bad.yaml"
    bad.write_text(DRIVE_BY.replace("drive_by: {link: pen", "drive_by: {link: Pen"))
    result = run_cli(["check", str(bad)])
    assert result.exit_code == 1 and "drive_by link 'Pen' is not a link" in result.stderr
    assert "did you mean 'pen'?" in result.stderr
    line = next(k for k, text in enumerate(DRIVE_BY.splitlines(), 1) if text.startswith("drive_by"))
    assert f"{bad}:{line}:" in result.stderr


def test_target_keyframes_out_of_reach_and_allow_partial(tmp_path: Path):
    path = tmp_path / "fivebar.yaml"
    path.write_text(DRIVE_BY)
    args = ["animate", str(path), "--target-keyframe", "2,9,0", "--target-keyframe", "2,20,0",
            "--resolution", "10"]
    failed = run_cli(args)
    assert failed.exit_code == 1 and "frame " in failed.stderr and "out of reach" in failed.stderr
    partial = run_cli([*args, "--allow-partial", "--json", "-"])
    assert partial.exit_code == 0
    frames = json.loads(partial.stdout)["frames"]
    assert 1 < len(frames) < 11
    one = run_cli(["animate", str(path), "--target-keyframe", "2,9,0"])
    assert one.exit_code == 2 and "at least 2" in one.stderr


def test_check_expect_mode_of_the_bundled_rrr3(tmp_path: Path):
    assert run_cli(["check", RRR3]).exit_code == 0
    wrong = tmp_path / "rrr3.yaml"
    wrong.write_text(Path(RRR3).read_text().replace("  mode: 1\n", "  mode: 0\n"))
    result = run_cli(["check", str(wrong)])
    assert result.exit_code == 1 and "expected assembly mode 0" in result.stderr

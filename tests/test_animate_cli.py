"""``linkc animate`` and the export options of ``linkc pose``: exit codes, messages,
JSON frames, atomic outputs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, compiled, run_cli

from linkc.numeric.pose import solve_pose

FOURBAR = str(MODELS / "fourbar.yaml")
LOCKING = ["--drive", "theta1=45deg..405deg", "--frames", "361", "--param", "l1=12"]


def invoke(*args: str):
    return run_cli(list(args))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), "choose a motion: --motion NAME"),
        (("--motion", "crnk"), "has no motion 'crnk' (motions: crank, quick_tour); "
                               "did you mean 'crank'?"),
        (("--drive", "theta1=0-360deg"), "--drive expects VAR=A..B"),
        (("--motion", "crank", "--drive", "theta1=0..1"), "cannot be combined"),
        (("--keyframe", "theta1=0"), "at least 2 keyframes"),
        (("--drive", "theta2=0..1"), "'theta2' is a loop variable"),
        (("--motion", "crank", "--gltf", "x.obj"), "must end in .glb or .gltf"),
        (("--motion", "crank", "--markers", "link9"), "'link9' is not a link"),
    ],
)
def test_usage_errors_exit_2(args: tuple[str, ...], message: str, tmp_path: Path) -> None:
    extra = ("--vrml", str(tmp_path / "a.wrl")) if "--markers" in args else ()
    result = invoke("animate", FOURBAR, *args, *extra)
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output


def test_locking_motion_exits_1_naming_the_driver_value(tmp_path: Path) -> None:
    old = tmp_path / "out.wrl"
    old.write_text("old contents\n")
    result = invoke("animate", FOURBAR, *LOCKING, "--vrml", str(old),
                    "--gltf", str(tmp_path / "new.glb"))
    assert result.exit_code == 1
    assert f"{FOURBAR}:29:5: error: the loop closed by pair 'RotationalJoint-4' cannot close " \
           "at theta1 = 136deg (frame 92 of 361): residual" in result.output
    assert "the motion locks at theta1 = 135.3" in result.output
    # a failing run leaves the existing file untouched and writes nothing else
    assert old.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.wrl"]


def test_allow_partial_writes_the_frames_before_the_lock(tmp_path: Path) -> None:
    out = tmp_path / "part.json"
    result = invoke("animate", FOURBAR, *LOCKING, "--allow-partial", "--json", str(out))
    assert result.exit_code == 0, result.output
    assert "warning: the loop closed by pair 'RotationalJoint-4'" in result.output
    frames = json.loads(out.read_text())["frames"]
    assert len(frames) == 91
    assert frames[-1]["variables"]["theta1"] == pytest.approx(math.radians(45 + 90))


def test_json_frames_match_solve_pose(tmp_path: Path) -> None:
    out = tmp_path / "crank.json"
    result = invoke("animate", FOURBAR, "--motion", "crank", "--json", str(out))
    assert result.exit_code == 0, result.output
    frames = json.loads(out.read_text())["frames"]
    assert len(frames) == 73
    assert set(frames[0]) == {"variables", "links", "residual"}
    lk = compiled("fourbar.yaml")
    for f in range(0, 73, 9):
        pose = solve_pose(lk, {"theta1": math.radians(5 * f)})
        got = frames[f]
        assert got["residual"] < 1e-10
        for name, value in pose.variables.items():
            assert got["variables"][name] == pytest.approx(value, abs=1e-9)
        for i, link in enumerate(lk.links):
            assert np.asarray(got["links"][link]) == pytest.approx(pose.links[i], abs=1e-9)


def test_summary_table_without_outputs() -> None:
    result = invoke("animate", FOURBAR, "--keyframe", "theta1=0", "--keyframe",
                    "theta1=90deg", "--resolution", "9")
    assert result.exit_code == 0, result.output
    assert "motion 'motion' (10 frames" in result.output
    assert "theta1" in result.output and "90deg" in result.output
    assert "max residual" in result.output


def test_pose_exports_vrml_and_gltf_with_markers_and_viewpoint(tmp_path: Path) -> None:
    wrl, glb = tmp_path / "cs.wrl", tmp_path / "cs.glb"
    result = invoke("pose", str(MODELS / "crank_slider.yaml"), "--set", "theta1=40deg",
                    "--markers", "all", "--marker-size", "4", "--trace", "Crank:1,0,0",
                    "--viewpoint", "0,-50,30:0,0,0", "--vrml", str(wrl), "--gltf", str(glb))
    assert result.exit_code == 0, result.output
    text = wrl.read_text()
    assert "PositionInterpolator" not in text  # a static pose
    assert 'description "User 1"' in text and "position 0 -50 30" in text
    assert text.count("coordIndex [ 0 1 -1 0 2 -1 0 3 -1 ]") == 5  # 4 links + trace point
    assert glb.read_bytes()[:4] == b"glTF"
    bad = invoke("pose", str(MODELS / "crank_slider.yaml"), "--viewpoint", "1,2",
                 "--vrml", str(wrl))
    assert bad.exit_code == 2 and "--viewpoint expects" in bad.output

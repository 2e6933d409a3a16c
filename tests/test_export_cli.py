"""linkc export: formats by suffix or --format, --set poses, determinism, all-or-nothing
writes of a description and its STL meshes, usage errors and located errors."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import MODELS, run_cli
from robot_helpers import linkage


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize("suffix", [".xml", ".mjcf", ".urdf", ".sdf"])
def test_export_is_deterministic_and_writes_its_meshes(tmp_path, suffix):
    first, second = tmp_path / "a", tmp_path / "b"
    first.mkdir()
    second.mkdir()
    for folder in (first, second):
        result = run_cli(["export", MODELS / "delta_robot.yaml", "-o", folder / f"d{suffix}"])
        assert result.exit_code == 0, result.stderr
    assert _files(first) == _files(second)
    stls = [n for n in _files(first) if n.endswith(".stl")]
    assert stls and all(n.startswith("d_") for n in stls)
    for name in _files(first):
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    text = (first / f"d{suffix}").read_text()
    assert all(n in text for n in stls)  # referenced by relative paths


def test_format_option_and_suffixes(tmp_path):
    out = tmp_path / "robot.xml"
    assert run_cli(["export", MODELS / "fourbar.yaml", "-o", out, "--format", "urdf"]
                   ).exit_code == 0
    assert ET.parse(out).getroot().tag == "robot"
    bad = run_cli(["export", MODELS / "fourbar.yaml", "-o", tmp_path / "x.wrl"])
    assert bad.exit_code == 2 and "robot descriptions" in bad.stderr
    bad = run_cli(["export", MODELS / "fourbar.yaml", "-o", tmp_path / "x.xml", "--format",
                   "vrml"])
    assert bad.exit_code == 2 and "--format must be one of mjcf, urdf, sdf" in bad.stderr
    assert _files(tmp_path) == ["robot.xml", "robot_link0_0.stl", "robot_link1_0.stl",
                                "robot_link2_0.stl", "robot_link3_0.stl"]


def test_set_exports_that_pose(tmp_path):
    """--set theta1=100deg: the MJCF bodies are written at linkc's pose there (continued
    on the model's branch), each joint's ref its value."""
    from linkc.numeric.pose import solve_pose

    out = tmp_path / "f.xml"
    assert run_cli(["export", MODELS / "fourbar.yaml", "-o", out, "--set", "theta1=100deg"]
                   ).exit_code == 0
    pose = solve_pose(linkage("fourbar"), {"theta1": np.radians(100)})
    refs = {j.get("name"): float(j.get("ref", 0)) for j in ET.parse(out).getroot().iter("joint")}
    for name in ("theta1", "theta2", "theta3"):
        assert refs[name] == pytest.approx(pose.variables[name], abs=1e-12)


def test_failed_write_leaves_nothing(tmp_path):
    missing = tmp_path / "no" / "such" / "folder" / "d.urdf"
    result = run_cli(["export", MODELS / "delta_robot.yaml", "-o", missing])
    assert result.exit_code == 1 and "cannot write" in result.stderr
    assert "Traceback" not in result.stderr
    assert _files(tmp_path) == []


def test_all_or_nothing_when_one_file_fails(tmp_path):
    """A companion that cannot be written (a folder in its place) fails the export before
    any file appears, the description included."""
    (tmp_path / "d_basePlatform_0.stl").mkdir()
    result = run_cli(["export", MODELS / "delta_robot.yaml", "-o", tmp_path / "d.urdf"])
    assert result.exit_code == 1, result.stderr
    assert _files(tmp_path) == ["d_basePlatform_0.stl"]


def test_a_loop_no_pair_can_close_is_a_located_error():
    from linkc.errors import LinkcError
    from linkc.export.robot_tree import choose_cuts

    lk = linkage("fourbar")
    with pytest.raises(LinkcError) as info:
        choose_cuts(lk, lambda pair: False, ("spherical",), "a format")
    assert "RotationalJoint-4" in info.value.message
    assert info.value.location == lk.pairs[lk.loops[0].pair_index].location


def test_mjcf_cut_avoids_driving_variables():
    """The press's loop is closed by its slider; of the loop's rotational pairs MJCF cuts
    one without the driver phi."""
    from linkc.export.mjcf import closable
    from linkc.export.robot_tree import choose_cuts

    lk = linkage("press")
    cuts = choose_cuts(lk, closable, ("spherical", "rotational", "fixed"), "MJCF")
    assert [lk.pairs[k].name for k in cuts] == ["wrist"]


def test_a_link_named_like_an_intermediate_body_is_a_model_error(tmp_path):
    model = tmp_path / "clash.yaml"
    model.write_text(
        "linkc: 1\nname: Clash\npairs:\n"
        "  - {type: universal, name: U, variables: [a, b], lower: Workbench, upper: L1}\n"
        "  - {type: rotational, variables: [c], lower: L1, upper: U__a}\n")
    result = run_cli(["export", model, "-o", tmp_path / "clash.urdf"])
    assert result.exit_code == 1 and "'U__a' is used twice" in result.stderr
    assert _files(tmp_path) == ["clash.yaml"]

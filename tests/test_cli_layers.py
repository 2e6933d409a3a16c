"""The seams of the command line: the export registry, library ArgumentErrors renamed to the
command's options, and the domain logic the CLI delegates (motion specs, analysis frames,
quantity columns, IK target diagnosis), on a planar 2R arm written here (not bundled)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

import linkc
from linkc.cli.grammar import parse_markers, parse_quantity, transform_from_text
from linkc.cli.ranges import parse_drive
from linkc.cli.run import usage_error
from linkc.errors import ArgumentError, SolveError, UsageError
from linkc.export import registry
from linkc.export.registry import EXPORTERS, Exporter, ExportRequest, exporter_for, write_all
from linkc.numeric import frames as fr
from linkc.numeric import rates
from linkc.numeric.quantities import Quantity, quantity_columns

ARM = """\
linkc: 1
name: PlanarArm
units: {length: mm}
parameters:
  a: 4
  b: 3
pairs:
  - type: rotational
    variables: [qs]
    lower: Workbench
    upper: UpperArm
  - type: rotational
    variables: [qe]
    lower: {link: UpperArm, marker: {translate: [a, 0, 0]}}
    upper: Forearm
drive:
  qs: 30deg
  qe: 60deg
motions:
  reach:
    keyframes: [{qs: 0deg, qe: 0deg}, {qs: 90deg}, {qe: 90deg}]
    resolution: [4, 2]
"""
A, B = 4.0, 3.0


@pytest.fixture(scope="module")
def arm_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("arm") / "arm.yaml"
    path.write_text(ARM)
    return path


@pytest.fixture(scope="module")
def arm(arm_path: Path):
    return linkc.compile_file(arm_path)


def _elbow_and_tip(qs: float, qe: float) -> tuple[np.ndarray, np.ndarray]:
    elbow = A * np.array([math.cos(qs), math.sin(qs), 0.0])
    return elbow, elbow + B * np.array([math.cos(qs + qe), math.sin(qs + qe), 0.0])


# --- the export registry ------------------------------------------------------------------


def test_exporters_are_found_by_suffix_or_name() -> None:
    found = {s: exporter_for(f"out/x{s}").name for s in registry.known_suffixes()}
    assert found == {".wrl": "vrml", ".glb": "gltf", ".gltf": "gltf", ".json": "json",
                     ".py": "python", ".dot": "dot", ".gv": "dot", ".mmd": "mermaid",
                     ".mermaid": "mermaid", ".xml": "mjcf", ".mjcf": "mjcf", ".urdf": "urdf",
                     ".sdf": "sdf", ".html": "html", ".htm": "html", ".csv": "csv"}
    assert exporter_for("X.GLB").name == "gltf"
    assert exporter_for("world.txt", "vrml").name == "vrml"  # the format wins
    with pytest.raises(ArgumentError) as info:
        exporter_for("robot.stl")
    assert info.value.message == (
        "`path` 'robot.stl': no export format has suffix '.stl' (known suffixes: .csv, .dot, "
        ".glb, .gltf, .gv, .htm, .html, .json, .mermaid, .mjcf, .mmd, .py, .sdf, .urdf, .wrl, "
        ".xml)")
    with pytest.raises(ArgumentError, match="no suffix"):
        exporter_for("README")
    with pytest.raises(ArgumentError, match=r"'obj' is not an export format \(formats: vrml, "):
        exporter_for("x.obj", "obj")


def test_registry_renders_what_the_emitters_render(arm) -> None:
    from linkc.export.build_scene import pose_scene
    from linkc.export.gltf import gltf_bytes
    from linkc.export.json_out import dumps, pose_document
    from linkc.export.vrml import vrml_text
    from linkc.numeric.pose import solve_pose

    pose = solve_pose(arm, {"qs": math.radians(10)})
    request = ExportRequest(arm, pose=pose, markers="all", extra={"note": 1})
    scene = pose_scene(arm, pose, markers="all")
    assert exporter_for("a.wrl").render(request, Path("a.wrl")) == vrml_text(scene)
    assert exporter_for("a.glb").render(request, Path("a.glb")) == gltf_bytes(scene)
    text = exporter_for("a.json").render(request, Path("a.json"))
    assert text == dumps({**pose_document(arm, pose), "note": 1})
    forearm = np.array(json.loads(text)["links"]["Forearm"])
    np.testing.assert_allclose(forearm[:3, 3], _elbow_and_tip(math.radians(10),
                                                              math.radians(60))[0], atol=1e-9)
    with pytest.raises(ArgumentError, match="glTF output must end in .glb or .gltf"):
        exporter_for("a.obj", "gltf").render(request, Path("a.obj"))
    with pytest.raises(ArgumentError, match="exporter needs a pose or a motion"):
        exporter_for("a.json").render(ExportRequest(arm), Path("a.json"))


def render_shout(request: ExportRequest, path: Path) -> str:
    """A test-only format: the linkage name in capitals."""
    return request.linkage.name.upper() + "\n"


def render_broken(request: ExportRequest, path: Path) -> str:
    raise ArgumentError("`request` cannot be rendered")


def test_a_new_format_is_one_renderer_and_one_line(arm, tmp_path: Path) -> None:
    shout = Exporter("shout", "shouted name", (".shout",), ("linkage",),
                     f"{__name__}:render_shout")
    formats = (*EXPORTERS, shout)
    target = tmp_path / "name.SHOUT"
    exporter_for(target, exporters=formats).write(ExportRequest(arm), target)
    assert target.read_text() == "PLANARARM\n"
    # every output is rendered before any is written: a failure leaves all targets untouched
    first, second = tmp_path / "first.shout", tmp_path / "second.x"
    first.write_text("old")
    broken = Exporter("broken", "broken", (".x",), (), f"{__name__}:render_broken")
    with pytest.raises(ArgumentError, match="cannot be rendered"):
        write_all(ExportRequest(arm), [(shout, first), (broken, second)])
    assert first.read_text() == "old" and not second.exists()


# --- library ArgumentErrors name the command's options ----------------------------------


def test_usage_errors_rename_backquoted_parameters() -> None:
    error = ArgumentError("`base` and `end` name the same link; `other` stays")
    renamed = usage_error(error, {"base": "--base", "end": "--end"})
    assert isinstance(renamed, UsageError)
    assert renamed.message == "--base and --end name the same link; `other` stays"


def test_cli_messages_of_library_checks(arm_path: Path) -> None:
    res = run_cli(["animate", arm_path, "--keyframe", "qs=0", "--keyframe", "qs=1",
                   "--keyframe", "qs=2", "--frames", "2"])
    assert res.exit_code == 2
    assert res.stderr.strip() == ("linkc: error: --frames 2 is too small for 2 segments "
                                  "(needs at least 3)")
    res = run_cli(["animate", arm_path, "--motion", "reach", "--cycle-time", "0"])
    assert (res.exit_code, res.stderr.strip()) == (
        2, "linkc: error: --cycle-time must be positive, got 0")
    res = run_cli(["kinematics", arm_path, "--link", "Forearm", "--quantity", "qe''"])
    assert (res.exit_code, res.stderr.strip()) == (
        2, "linkc: error: --quantity \"qe''\" needs --order 2")
    res = run_cli(["kinematics", arm_path, "--link", "Forearm", "--rate", "qx=1"])
    assert res.exit_code == 2 and res.stderr.startswith(
        "linkc: error: --rate qx: 'qx' is not a driving variable")
    res = run_cli(["ik", arm_path, "--base", "Forearm", "--end", "Forearm"])
    assert (res.exit_code, res.stderr.strip()) == (
        2, "linkc: error: --base and --end name the same link")
    res = run_cli(["pose", arm_path, "--vrml", arm_path.parent / "x.wrl", "--markers",
                   "UpperArm,Fourarm"])
    assert res.exit_code == 2 and res.stderr.strip() == (
        "linkc: error: --markers: 'Fourarm' is not a link of PlanarArm; did you mean "
        "'Forearm'?")
    assert not (arm_path.parent / "x.wrl").exists()


# --- domain logic behind the options ------------------------------------------------------


def test_motion_spec_of_drives_moves_every_variable_together(arm) -> None:
    drives = [parse_drive("qs=0..90deg", {}), parse_drive("qe = -b*10deg..0", {"b": B})]
    assert drives[1] == ("qe", pytest.approx(-math.radians(30)), 0.0)
    spec = fr.motion_spec(arm, drives=drives, frames=7)
    assert spec.keyframes == ({"qs": 0.0, "qe": pytest.approx(-math.radians(30))},
                              {"qs": pytest.approx(math.pi / 2), "qe": 0.0})
    assert spec.frame_count == 7
    with pytest.raises(ArgumentError, match="give one of `motion`, `drives` or `keyframes`"):
        fr.motion_spec(arm)
    with pytest.raises(ArgumentError, match="`frames` and `resolution` cannot be combined"):
        fr.motion_spec(arm, motion="reach", frames=5, resolution=2)


def test_analysis_frames_of_a_drive_and_of_a_motion(arm) -> None:
    law = rates.driver_law(arm)
    got = fr.analysis_frames(arm, law, drive=fr.Drive("qe", 0.0, math.pi / 2), frames=5)
    assert got.axis_label == "qe (deg)" and got.times is None
    np.testing.assert_allclose(got.axis, [0, 22.5, 45, 67.5, 90], atol=1e-12)
    qe = [s.x[arm.index["qe"]] for s in got.states]
    np.testing.assert_allclose(qe, np.radians([0, 22.5, 45, 67.5, 90]), atol=1e-12)
    motion = fr.analysis_frames(arm, law, motion="reach")
    assert len(motion.states) == 7 and motion.axis_label == "qs (deg)"
    np.testing.assert_allclose(motion.axis, [0, 22.5, 45, 67.5, 90, 90, 90], atol=1e-9)
    one = fr.analysis_frames(arm, law, values={"qe": math.radians(-45)})
    assert one.axis_label == "qe (deg)" and one.axis == pytest.approx([-45.0])
    with pytest.raises(ArgumentError, match="`time` needs a model whose drive"):
        fr.analysis_frames(arm, law, time=(0.0, 1.0))


def test_quantity_columns_read_the_records(arm) -> None:
    law = rates.driver_law(arm, {"qs": 2.0, "qe": -1.0})
    result = rates.analyse(arm, fr.analysis_frames(arm, law).states, 2, law=law)
    records = rates.frame_records(result, result.link("Forearm", (B, 0.0, 0.0)))
    cols = quantity_columns(arm, result, [parse_quantity(q) for q in (
        "linear_velocity:x", "linear_velocity", "angular_acceleration:z", "qe'", "qs''")])
    assert [(c.label, c.unit) for c in cols] == [
        ("linear velocity x", "mm/s"), ("linear velocity |.|", "mm/s"),
        ("angular acceleration z", "rad/s^2"), ("qe'", "rad/s"), ("qs''", "rad/s^2")]
    qs, qe, ws, we = math.radians(30), math.radians(60), 2.0, -1.0
    vx = -A * ws * math.sin(qs) - B * (ws + we) * math.sin(qs + qe)
    vy = A * ws * math.cos(qs) + B * (ws + we) * math.cos(qs + qe)
    got = [c.value(records[0]) for c in cols]
    assert got == pytest.approx([vx, math.hypot(vx, vy), 0.0, we, 0.0], abs=1e-9)
    for bad, message in (("linear_velocty", "did you mean 'linear_velocity'"),
                         ("linear_velocity:w", "component must be x, y, z or magnitude"),
                         ("qx'", "'qx' is not a joint variable"),
                         ("qe'''", "needs `order` 3")):
        with pytest.raises(ArgumentError, match=message):
            quantity_columns(arm, result, [parse_quantity(bad)])
    assert quantity_columns(arm, result, [Quantity("qe", derivative=1)])[0].label == "qe'"


def test_ik_target_values_and_out_of_reach_diagnosis(arm) -> None:
    from linkc.symbolic.ik import solve_model_ik
    from linkc.symbolic.ik_report import target_values, unsolved_error

    tool = transform_from_text("b,0,0", {"b": B}, "--end-marker")
    model = solve_model_ik(arm, "Workbench", "Forearm", end_marker=tool, samples=0)
    assert unsolved_error(model) is None
    # tip at (5, 0): the elbow-up branch qs = -atan2(3, 4), qe = 90deg (3-4-5 triangle)
    target = transform_from_text("5, 0, 0, 0, 0, atan2(4, 3)", {}, "--target")
    got = target_values(model, target)
    real = [b for b in range(got.q.shape[0]) if not np.isnan(got.q[b]).any()]
    exact = [b for b in real if got.errors[b] < 1e-9]
    assert len(exact) == 1
    qs, qe = got.q[exact[0]]
    assert (qs, qe) == pytest.approx((-math.atan2(3, 4), math.pi / 2), abs=1e-12)
    assert _elbow_and_tip(qs, qe)[1] == pytest.approx([5.0, 0.0, 0.0], abs=1e-12)
    doc = got.document(tuple(u.name for u in model.solution.unknowns))
    assert doc["branches"][exact[0]]["values"] == pytest.approx({"qs": qs, "qe": qe})
    with pytest.raises(SolveError, match="the target is out of reach: no branch is real; "
                                         r"qs, qe \(T7\): .* fails \(value "):
        target_values(model, transform_from_text("8,0,0", {}, "--target"))  # 8 > a + b


def test_markers_option_grammar() -> None:
    assert parse_markers(" all ") == "all"
    assert parse_markers("UpperArm, Forearm,,") == ["UpperArm", "Forearm"]
    assert parse_markers(None) is None


def test_a_range_with_its_unit_on_one_end_only_is_refused() -> None:
    """``60..300deg`` would run from 60 radians to 300 degrees: refused with the fix; a bare
    0, units on both ends, radians on both ends and expressions stay as they are."""
    from linkc.cli.ranges import parse_sweep_param

    with pytest.raises(UsageError, match=r"--drive p: 60\.\.300deg has a unit on one end only "
                                         r"\(60 would be radians\); write 60deg\.\.300deg"):
        parse_drive("p=60..300deg", {})
    with pytest.raises(UsageError, match=r"write 10deg\.\.-30deg"):
        parse_drive("p=10deg..-30", {})
    with pytest.raises(UsageError, match=r"--param phi: 5\.\.30deg"):
        parse_sweep_param("phi=5..30deg:3", {})
    assert parse_drive("p=0..300deg", {}).end == pytest.approx(math.radians(300))
    assert parse_drive("p=60deg..300deg", {}).start == pytest.approx(math.radians(60))
    assert parse_drive("p=1..2rad", {}).start == 1.0
    assert parse_drive("p=1..2", {}).end == 2.0
    assert parse_drive("p=b..30deg", {"b": 0.1}).start == 0.1  # an expression: as written

"""URDF and SDFormat export checked by their real clients: urdfdom's check_urdf accepts
every URDF; yourdfpy loads it as a tree whose links sit where linkc puts them and whose
closing frames coincide (position and axis, as the cut pair's type demands) at linkc's
poses; Gazebo's SDFormat checker says Valid for every bundled model and the fresh ones."""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import MODELS
from robot_clients import requires_check_urdf, requires_sdf_checker, requires_yourdfpy, sdf_checker
from robot_helpers import (
    FRESH,
    LOOPS,
    driver_poses,
    export,
    linkage,
    scale_of,
    scaled,
    variable_of,
)

BUNDLED = sorted(p for p in MODELS.glob("*.yaml"))
ALL = BUNDLED + sorted(FRESH.glob("*.yaml"))
#: cut types whose marker origins coincide, and those whose marker z-axes coincide
SAME_ORIGIN = {"rotational", "spherical", "universal", "fixed"}
SAME_AXIS = {"rotational", "translational", "cylindrical", "planar", "fixed"}


@requires_check_urdf
@pytest.mark.parametrize("model", ALL, ids=lambda p: p.stem)
def test_check_urdf_accepts_every_model(tmp_path, model):
    out = export(model, tmp_path / f"{model.stem}.urdf")
    proc = subprocess.run(["check_urdf", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Successfully Parsed XML" in proc.stdout


@requires_sdf_checker
@pytest.mark.parametrize("model", ALL, ids=lambda p: p.stem)
def test_sdformat_checker_says_valid(tmp_path, model):
    out = export(model, tmp_path / f"{model.stem}.sdf")
    proc = subprocess.run([*sdf_checker(), str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Valid." in proc.stdout


def _urdf(tmp_path, name):
    import yourdfpy

    out = export(LOOPS[name], tmp_path / f"{name}.urdf")
    return out, yourdfpy.URDF.load(str(out), load_meshes=False, build_collision_scene_graph=False)


@requires_yourdfpy
@pytest.mark.parametrize("name", sorted(LOOPS))
def test_yourdfpy_tree_links_and_closing_frames(tmp_path, name):
    out, robot = _urdf(tmp_path, name)
    joints = robot.robot.joints
    children = [j.child for j in joints]
    assert len(children) == len(set(children)), "a link with two parents"
    assert len(robot.robot.links) == len(joints) + 1
    lk = linkage(name)
    scale = scale_of(lk)
    kinds = {j.name: j.type for j in joints}
    actuated = [n for n in robot.actuated_joint_names]
    root = robot.base_link
    cuts = {lk.pairs[lp.pair_index].name: lk.pairs[lp.pair_index].type for lp in lk.loops}
    assert {f"closing_{p}_{k}" for p in cuts for k in (1, 2)} <= set(robot.link_map)
    for pose in driver_poses(lk):
        cfg = [pose.variables[variable_of(n)] * (scale if kinds[n] == "prismatic" else 1.0)
               for n in actuated]
        robot.update_cfg(np.array(cfg))
        for i, link in enumerate(lk.links):
            if link in robot.link_map:
                got = robot.get_transform(link, root)
                expected = scaled(pose.links[i], scale)
                origin = np.linalg.inv(scaled(pose.links[lk.link_index[root]], scale)) \
                    if root in lk.link_index else np.eye(4)
                assert np.abs(got - origin @ expected).max() < 1e-9, link
        for pair, kind in cuts.items():
            f1 = robot.get_transform(f"closing_{pair}_1", root)
            f2 = robot.get_transform(f"closing_{pair}_2", root)
            if kind in SAME_ORIGIN:
                assert np.abs(f1[:3, 3] - f2[:3, 3]).max() < 1e-9, pair
            if kind in SAME_AXIS:
                assert np.abs(f1[:3, 2] - f2[:3, 2]).max() < 1e-9, pair
            if kind == "translational":  # the upper origin slides on the lower z-axis
                d = f2[:3, 3] - f1[:3, 3]
                assert np.abs(d - (d @ f1[:3, 2]) * f1[:3, 2]).max() < 1e-9


def test_urdf_offset_axis_and_mimic(tmp_path):
    """The press's rod hangs on a pin off its origin: a massless pin__psi link at the axis
    carries it by a fixed joint; the V-engine's four cranks share theta1 (mimic)."""
    root = ET.parse(export(LOOPS["press"], tmp_path / "press.urdf")).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert joints["psi"].find("child").get("link") == "pin__psi"
    assert joints["pin__psi__offset"].get("type") == "fixed"
    assert joints["pin__psi__offset"].find("child").get("link") == "rod"
    engine = ET.parse(export(MODELS / "v_engine.yaml", tmp_path / "v.urdf")).getroot()
    mimics = [j for j in engine.iter("joint") if j.find("mimic") is not None]
    assert len(mimics) == 3
    assert {j.find("mimic").get("joint") for j in mimics} == {"theta1"}
    assert all(j.get("name").endswith("__theta1") for j in mimics)


def test_sdf_closes_loops_with_their_joints(tmp_path):
    """SDFormat is a graph: the closing pair is a joint (a spherical one three revolute
    joints through massless links), between the lower and upper links."""
    root = ET.parse(export(LOOPS["quad"], tmp_path / "quad.sdf")).getroot()
    joints = {j.get("name"): (j.get("type"), j.findtext("parent"), j.findtext("child"))
              for j in root.iter("joint")}
    assert joints["t1"] == ("revolute", "coupler", "BallB__t1")
    assert joints["t2"] == ("revolute", "BallB__t1", "BallB__t2")
    assert joints["t3"] == ("revolute", "BallB__t2", "rocker")
    welded = ET.parse(export(LOOPS["welded"], tmp_path / "w.sdf")).getroot()
    weld = next(j for j in welded.iter("joint") if j.get("name") == "weld")
    assert (weld.get("type"), weld.findtext("parent"), weld.findtext("child")) == (
        "fixed", "L4", "Workbench")


def test_a_tube_is_exported_as_a_mesh_and_a_line_is_left_out(tmp_path):
    """A polyline with a radius (a solid) becomes an STL mesh visual; without one (a line)
    it has no solid to export."""
    from conftest import run_cli

    model = tmp_path / "wand.yaml"
    model.write_text(
        "linkc: 1\nname: Wand\nworkbench: base\nparameters: {r: 0.25}\npairs:\n"
        "  - {type: revolute, variables: [q], lower: base, upper: wand}\n"
        "geometry:\n  wand:\n"
        "    - polyline: {points: [[0, 0, 0], [4, 0, 0], [4, 3, 0]], radius: r}\n"
        "    - polyline: {points: [[0, 0, 0], [0, 0, 5]]}\n")
    out = tmp_path / "wand.urdf"
    result = run_cli(["export", str(model), "-o", str(out)])
    assert result.exit_code == 0, result.stderr
    visuals = ET.parse(out).getroot().findall("./link[@name='wand']/visual")
    assert len(visuals) == 1
    stl = tmp_path / visuals[0].find("geometry/mesh").get("filename")
    raw = np.frombuffer(stl.read_bytes()[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                      ("a", "<u2")])
    corners = raw["v"].reshape(-1, 3).astype(float)
    scale = float(visuals[0].find("geometry/mesh").get("scale", "1 1 1").split()[0])
    np.testing.assert_allclose(corners.min(axis=0) * scale, [0, -0.25, -0.25], atol=1e-6)
    np.testing.assert_allclose(corners.max(axis=0) * scale, [4.25, 3, 0.25], atol=1e-6)

"""linkc meeting the tools around it, on mechanisms written here (not in models/): a placed
arm of revolute and prismatic pairs whose joint markers are rotated and offset from the link
frames, a Stephenson six-bar and a spatial RSSR closed by tilted revolute pairs, names that
robot formats allow and linkc does not, a time-driven six-bar animated to glTF. Checked by
the real clients (MuJoCo, Pinocchio, yourdfpy, check_urdf, Gazebo's SDFormat checker,
pygltflib) against linkc's own poses, and by round trips export -> import -> pose."""

from __future__ import annotations

import json
import math
import subprocess
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from robot_clients import (
    pinocchio,
    requires_check_urdf,
    requires_mujoco,
    requires_pinocchio,
    requires_sdf_checker,
    requires_yourdfpy,
    sdf_checker,
)
from robot_helpers import driver_poses, scale_of, scaled, variable_of

ARM = """\
linkc: 1
name: SkewArm
units: {length: cm}
workbench: plinth
placement: {rotate: {axis: [1, 2, 0.5], angle: 25deg}, translate: [3, -4, 7]}
parameters: {a2: 25, a3: 18}
pairs:
  - type: revolute
    name: yaw
    variables: [q1]
    lower: {link: plinth, marker: {rotate: {axis: x, angle: 12deg}, translate: [2, 1, 5]}}
    upper: {link: column, marker: [{rotate: {axis: [1, 1, 0], angle: 30deg}},
                                   {translate: [0.5, -1, 0]}]}
  - type: prismatic
    name: lift
    variables: [s2]
    lower: {link: column, marker: {origin: [3, 0, 2], z: [0.2, 0.3, 1]}}
    upper: {link: carriage, marker: {rotate: {axis: y, angle: -40deg}, translate: [1, 2, -3]}}
    limits: {s2: [-10, 30]}
  - type: revolute
    name: shoulder
    variables: [q3]
    lower: {link: carriage, marker: {origin: [4, 1, 0], z: [0, 1, 0.1]}}
    upper: {link: boom, marker: {rotate: {axis: z, angle: 70deg}, translate: [-2, 0, 1]}}
    pose: {q3: 15deg}
  - type: prismatic
    name: extend
    variables: [s4]
    lower: {link: boom, marker: {origin: [a2, 0, 0], z: [1, 0, 0.3]}}
    upper: {link: ram, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
    limits: {s4: [0, 20]}
  - type: revolute
    name: wrist
    variables: [q5]
    lower: {link: ram, marker: {rotate: {axis: x, angle: 90deg}, translate: [0, a3, 0]}}
    upper: {link: tool, marker: {rotate: {axis: [0, 1, 1], angle: -50deg}}}
drive: {q1: 10deg, s2: 5, q3: -20deg, s4: 4, q5: 33deg}
geometry:
  boom: [{box: {size: [a2, 3, 2]}, transform: {translate: [12, 0, 0]}}]
  tool: [{cylinder: {radius: 1, height: 6}, transform: {rotate: {axis: x, angle: 20deg}}},
         {sphere: {radius: 1.5}}]
"""

#: a Stephenson six-bar in mm, placed, every upper marker rotated off its link frame
SIXBAR = """\
linkc: 1
name: TiltedStephenson
units: {length: mm}
ground: Earth
workbench: frame
placement: {rotate: {axis: [0, 1, 0], angle: 20deg}, translate: [10, 0, 5]}
parameters: {a: 30, b: 80, c: 70, d: 90, e: 60, f: 55}
pairs:
  - type: revolute
    name: O2
    variables: [qa]
    lower: {link: frame, marker: {rotate: {axis: z, angle: 15deg}, translate: [1, 2, 0]}}
    upper: {link: crank, marker: {rotate: {axis: z, angle: -30deg}}}
  - type: revolute
    name: A
    variables: [qb]
    lower: {link: crank, marker: {translate: [a, 0, 0]}}
    upper: {link: coupler, marker: {rotate: {axis: z, angle: 40deg}, translate: [0, 3, 0]}}
  - type: revolute
    name: B
    variables: [qc]
    lower: {link: coupler, marker: {translate: [b, 0, 0]}}
    upper: {link: rocker, marker: {rotate: {axis: z, angle: 180deg}, translate: [c, 0, 0]}}
  - type: revolute
    name: O4
    variables: [qd]
    lower: {link: frame, marker: {translate: [d, 10, 0]}}
    upper: {link: rocker, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: revolute
    name: C
    variables: [qe]
    lower: {link: coupler, marker: {translate: [b/2, 25, 0]}}
    upper: {link: link5, marker: {rotate: {axis: z, angle: -70deg}, translate: [2, 0, 0]}}
  - type: revolute
    name: D
    variables: [qf]
    lower: {link: link5, marker: {translate: [e, 0, 0]}}
    upper: link6
  - type: revolute
    name: O6
    variables: [qg]
    lower: {link: frame, marker: {translate: [40, 90, 0]}}
    upper: {link: link6, marker: {rotate: {axis: z, angle: 45deg}, translate: [f, 0, 0]}}
drive: {qa: 60deg}
"""

#: a spatial RSSR whose output pair (closing the loop) has a tilted, offset axis on both
#: sides: MJCF needs the second connect on its axis
RSSR = """\
linkc: 1
name: SkewRSSR
workbench: base
parameters: {r: 2, l: 9, s: 5, d: 7, h: 3}
pairs:
  - type: revolute
    name: input
    variables: [phi]
    lower: {link: base, marker: {rotate: {axis: [1, 0, 1], angle: 10deg}}}
    upper: {link: crank, marker: {rotate: {axis: z, angle: 25deg}, translate: [0, 0, -1]}}
  - type: spherical
    name: S1
    variables: [a1, a2, a3]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: rod, marker: {rotate: {axis: y, angle: 30deg}}}
  - type: spherical
    name: S2
    variables: [b1, b2, b3]
    lower: {link: rod, marker: {rotate: {axis: y, angle: 30deg}, translate: [0, 0, l]}}
    upper: {link: follower, marker: {rotate: {axis: x, angle: 50deg}, translate: [s, 0, 0]}}
  - type: revolute
    name: output
    variables: [psi]
    lower: {link: base, marker: {origin: [d, 0, h], z: [1, 0.3, 0.2]}}
    upper: {link: follower, marker: {rotate: {axis: [0, 1, 1], angle: 35deg},
                                     translate: [0, 0.5, 0]}}
drive: {phi: 40deg, a1: 2.25, a2: 0.49, a3: 0.1, b1: -3.08, b2: -1.4, b3: -1.56}
freeze: [a3]
"""

MODELS = {"arm": ARM, "sixbar": SIXBAR, "rssr": RSSR}


def _model(tmp_path: Path, name: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    if not path.exists():
        path.write_text(MODELS[name])
    return path


def _compile(path: Path):
    import linkc

    return linkc.compile_file(path)


def _export(model: Path, out: Path) -> Path:
    result = run_cli(["export", model, "-o", out])
    assert result.exit_code == 0, result.stderr
    return out


def _import(source: Path, out: Path):
    result = run_cli(["import", source, "-o", out])
    assert result.exit_code == 0, result.stderr
    return result


def _relative(pose, lk, link: str, root: str | None, scale: float) -> np.ndarray:
    """T_root_link of linkc's ``pose`` in output lengths (root None: the Ground frame)."""
    t = scaled(pose.links[lk.link_index[link]], scale)
    if root is None:
        return t
    return np.linalg.inv(scaled(pose.links[lk.link_index[root]], scale)) @ t


# ----------------------------------------------------------------------------- validators
@requires_check_urdf
@pytest.mark.parametrize("name", sorted(MODELS))
def test_check_urdf_accepts_the_fresh_models(tmp_path, name):
    out = _export(_model(tmp_path, name), tmp_path / f"{name}.urdf")
    proc = subprocess.run(["check_urdf", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "Successfully Parsed XML" in proc.stdout, proc.stderr


@requires_sdf_checker
@pytest.mark.parametrize("name", sorted(MODELS))
def test_sdformat_checker_says_valid_for_the_fresh_models(tmp_path, name):
    out = _export(_model(tmp_path, name), tmp_path / f"{name}.sdf")
    proc = subprocess.run([*sdf_checker(), str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "Valid." in proc.stdout, proc.stdout + proc.stderr


# ----------------------------------------------------------------------------- MuJoCo
def _mujoco(path: Path):
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(path))
    return model, mujoco.MjData(model)


def _set_qpos(model, data, values: dict[str, float], scale: float) -> None:
    import mujoco

    for j in range(model.njnt):
        factor = scale if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else 1.0
        data.qpos[model.jnt_qposadr[j]] = factor * values[variable_of(model.joint(j).name)]
    mujoco.mj_forward(model, data)


@requires_mujoco
@pytest.mark.parametrize("name", sorted(MODELS))
def test_mujoco_bodies_and_equalities_at_linkc_poses(tmp_path, name):
    """At five driver values MuJoCo's bodies are linkc's links (1e-9, metres for the arm
    in cm and the six-bar in mm) and its loop equalities hold."""
    import mujoco

    model_path = _model(tmp_path, name)
    lk = _compile(model_path)
    model, data = _mujoco(_export(model_path, tmp_path / f"{name}.xml"))
    scale = scale_of(lk)
    assert scale == {"arm": 1e-2, "sixbar": 1e-3, "rssr": 1.0}[name]
    assert model.neq == {"arm": 0, "sixbar": 2, "rssr": 2}[name]
    for pose in driver_poses(lk):
        _set_qpos(model, data, pose.variables, scale)
        rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() == 3 * model.neq
        if model.neq:
            assert np.abs(data.efc_pos[: data.nefc][rows]).max() < 1e-9
        for link in lk.links:
            if link == lk.ground:
                continue
            body = model.body(link).id
            expected = _relative(pose, lk, link, None, scale)
            assert np.abs(data.xpos[body] - expected[:3, 3]).max() < 1e-9, link
            assert np.abs(data.xmat[body].reshape(3, 3) - expected[:3, :3]).max() < 1e-9


@requires_mujoco
@pytest.mark.parametrize("name", ["sixbar", "rssr"])
def test_mujoco_simulation_holds_the_loops_closed(tmp_path, name):
    """3 s of simulation, the input's position actuator following a sine of 0.5 rad: the
    equalities stay within 1e-4 length scales and every body within 5e-4 length scales
    of linkc's pose at the simulated input angle (the branch is kept)."""
    import mujoco

    from linkc.numeric.pose import solve_pose

    model_path = _model(tmp_path, name)
    lk = _compile(model_path)
    model, data = _mujoco(_export(model_path, tmp_path / f"{name}.xml"))
    scale = scale_of(lk)
    ref = lk.variable_values(lk.reference)
    _set_qpos(model, data, ref, scale)
    (driver,) = lk.driving_variables
    assert model.nu == 1 and model.actuator(0).name == driver
    length = lk.length_scale * scale
    steps = int(round(3.0 / model.opt.timestep))
    worst_gap = worst_body = 0.0
    for step in range(1, steps + 1):
        data.ctrl[0] = ref[driver] + 0.5 * np.sin(2 * np.pi * step / steps)
        mujoco.mj_step(model, data)
        if step % 100:
            continue
        rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        worst_gap = max(worst_gap, np.abs(data.efc_pos[: data.nefc][rows]).max())
        pose = solve_pose(lk, {driver: data.qpos[model.jnt_qposadr[model.joint(driver).id]]})
        for link in lk.links:
            if link != lk.ground:
                expected = _relative(pose, lk, link, None, scale)
                worst_body = max(worst_body, np.abs(data.xpos[model.body(link).id]
                                                    - expected[:3, 3]).max())
    assert worst_gap < 1e-4 * length
    assert worst_body < 5e-4 * length


# ----------------------------------------------------------------------------- Pinocchio
def _urdf_configs(root: ET.Element, poses, scale: float) -> list[dict[str, float]]:
    joints = {j.get("name"): j.get("type") for j in root.iter("joint")
              if j.get("type") != "fixed"}
    return [{n: p.variables[variable_of(n)] * (scale if t == "prismatic" else 1.0)
             for n, t in joints.items()} for p in poses]


@requires_pinocchio
@pytest.mark.parametrize("name", sorted(MODELS))
def test_pinocchio_urdf_kinematics_equal_linkc_poses(tmp_path, name):
    """Pinocchio's forward kinematics of the exported URDF (root: the URDF's root link)
    put every link and both closing frames of each loop where linkc does, to 1e-9."""
    model_path = _model(tmp_path, name)
    lk = _compile(model_path)
    out = _export(model_path, tmp_path / f"{name}.urdf")
    root = ET.parse(out).getroot()
    scale = scale_of(lk)
    poses = driver_poses(lk)
    children = {j.find("child").get("link") for j in root.iter("joint")}
    (base,) = [el.get("name") for el in root.iter("link") if el.get("name") not in children]
    assert base == (lk.workbench if name == "rssr" else lk.ground)  # no placement: no Ground
    links = [n for n in lk.links if n not in (lk.ground, base)]
    cuts = [lk.pairs[lp.pair_index] for lp in lk.loops]
    closing = [f"closing_{p.name}_{k}" for p in cuts for k in (1, 2)]
    answer = pinocchio({"file": str(out), "format": "urdf", "frames": links + closing,
                        "configs": _urdf_configs(root, poses, scale)})
    for pose, frames in zip(poses, answer["placements"], strict=True):
        for link in links:
            got = np.array(frames[link])
            assert np.abs(got - _relative(pose, lk, link, base, scale)).max() < 1e-9, link
        for pair in cuts:  # rotational cuts: the markers' origins and z-axes coincide
            one = np.array(frames[f"closing_{pair.name}_1"])
            two = np.array(frames[f"closing_{pair.name}_2"])
            assert np.abs(one[:3, 3] - two[:3, 3]).max() < 1e-9
            assert np.abs(one[:3, 2] - two[:3, 2]).max() < 1e-9


@requires_pinocchio
@pytest.mark.parametrize("name", ["sixbar", "rssr"])
def test_pinocchio_reads_the_mjcf_loop_constraints(tmp_path, name):
    """Pinocchio's MJCF reader: one point constraint per connect, closed at linkc's poses
    where both sides move."""
    model_path = _model(tmp_path, name)
    lk = _compile(model_path)
    out = _export(model_path, tmp_path / f"{name}.xml")
    root = ET.parse(out).getroot()
    scale = scale_of(lk)
    joints = {j.get("name"): j.get("type") for j in root.iter("joint") if j.get("type")}
    configs = [{n: p.variables[variable_of(n)] * (scale if t == "slide" else 1.0)
                for n, t in joints.items()} for p in driver_poses(lk, 3)]
    answer = pinocchio({"file": str(out), "format": "mjcf", "configs": configs})
    assert answer["points"] == len(root.find("equality"))
    gaps = [g for g in answer["residuals"] if g is not None]
    for gap in gaps:
        assert gap < 1e-9


@requires_yourdfpy
def test_yourdfpy_places_the_arm_like_linkc(tmp_path):
    import yourdfpy

    model_path = _model(tmp_path, "arm")
    lk = _compile(model_path)
    out = _export(model_path, tmp_path / "arm.urdf")
    robot = yourdfpy.URDF.load(str(out), load_meshes=False, build_collision_scene_graph=False)
    kinds = {j.name: j.type for j in robot.robot.joints}
    scale = scale_of(lk)
    for pose in driver_poses(lk):
        robot.update_cfg(np.array([pose.variables[variable_of(n)]
                                   * (scale if kinds[n] == "prismatic" else 1.0)
                                   for n in robot.actuated_joint_names]))
        for link in lk.links[1:]:
            got = robot.get_transform(link, robot.base_link)
            assert np.abs(got - _relative(pose, lk, link, None, scale)).max() < 1e-9, link


# ----------------------------------------------------------------------------- round trips
def _same_poses(lk, back, scale: float, root: str) -> float:
    """Largest difference of T_root_link between linkc's poses of ``lk`` and those of the
    imported model ``back`` at the same driver values (imported lengths in metres)."""
    from linkc.numeric.pose import solve_pose

    worst = 0.0
    for pose in driver_poses(lk):
        values = {v: pose.variables[variable_of(v)]
                  * (scale if back.coordinate_kinds[back.index[v]] != "R" else 1.0)
                  for v in back.driving_variables}
        again = solve_pose(back, values)
        for link in lk.links:
            if link in back.link_index and link != root:
                ours = _relative(pose, lk, link, root, 1.0)
                ours[:3, 3] *= scale
                t = again.links[back.link_index[link]]
                theirs = np.linalg.inv(again.links[back.link_index[root]]) @ t
                worst = max(worst, np.abs(theirs - ours).max())
    return worst


@pytest.mark.parametrize("suffix", [".urdf", ".xml"])
@pytest.mark.parametrize("name", sorted(MODELS))
def test_export_import_gives_linkc_poses_back(tmp_path, name, suffix):
    """Export, import the file back, pose both at the same driver values: every link sits
    in the same place relative to the workbench (1e-9 m). A URDF keeps a placed model's
    Ground as its root link and its placement as the fixed joint Base-0 (imported as the
    pair Base-0_2: Base-0 is the compiler's placement pair); a URDF of a loop is a tree,
    so its cut pair's variables become drivers."""
    model_path = _model(tmp_path, name)
    lk = _compile(model_path)
    out = _export(model_path, tmp_path / f"{name}{suffix}")
    back_path = tmp_path / f"{name}_back.yaml"
    _import(out, back_path)
    assert run_cli(["check", back_path]).exit_code == 0
    back = _compile(back_path)
    assert _same_poses(lk, back, scale_of(lk), lk.workbench) < 1e-9
    if suffix == ".xml":
        assert len(back.loops) == len(lk.loops)


def test_imported_names_avoid_the_expression_language_and_the_placement_pair(tmp_path):
    """URDF and MJCF joints named pi and sin (functions and constants of linkc's
    expressions) get variables pi_2 and sin_2, with a warning; a fixed joint named
    Base-0 becomes the pair Base-0_2; the model compiles."""
    import yaml

    urdf = tmp_path / "odd.urdf"
    urdf.write_text(textwrap.dedent("""\
        <robot name="odd bot">
          <link name="base link"/><link name="arm"/><link name="hand"/><link name="tip"/>
          <joint name="pi" type="revolute"><parent link="base link"/><child link="arm"/>
            <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="sin" type="continuous"><parent link="arm"/><child link="hand"/>
            <origin xyz="0.1 0 0" rpy="0.3 0.2 0.1"/></joint>
          <joint name="Base-0" type="fixed"><parent link="hand"/><child link="tip"/>
            <origin xyz="0 0 0.2"/></joint>
        </robot>"""))
    mjcf = tmp_path / "odd.xml"
    mjcf.write_text(textwrap.dedent("""\
        <mujoco model="odd">
          <worldbody><body name="arm" pos="0 0 0.1"><joint name="pi" axis="0 1 0"/>
            <body name="hand" pos="0.2 0 0"><joint name="deg" type="slide"/></body>
          </body></worldbody>
        </mujoco>"""))
    for source, names, fixed in ((urdf, ["pi_2", "sin_2"], "Base-0_2"),
                                 (mjcf, ["pi_2", "deg_2"], None)):
        out = tmp_path / f"{source.stem}_{source.suffix[1:]}.yaml"
        result = _import(source, out)
        assert "its variable is named 'pi_2'" in result.stderr
        doc = yaml.safe_load(out.read_text())
        variables = [v for p in doc["pairs"] for v in p.get("variables", [])]
        assert variables == names
        if fixed:
            assert [p["name"] for p in doc["pairs"] if p["type"] == "fixed"] == [fixed]
        lk = _compile(out)
        assert lk.driving_variables == tuple(names)


def test_the_importers_reserve_the_compilers_placement_pair():
    from linkc.compiler.resolve import PLACEMENT_PAIR
    from linkc.interop.document import RESERVED_PAIR_NAMES

    assert RESERVED_PAIR_NAMES == {PLACEMENT_PAIR}


# ----------------------------------------------------------------------------- VRML names
#: links named like the animation's own DEF names: the clock, a link's interpolator
CLASH = """\
linkc: 1
name: Clash
workbench: Clock
pairs:
  - {type: revolute, name: p1, variables: [q1], lower: Clock, upper: a}
  - {type: revolute, name: p2, variables: [q2], lower: {link: a, marker: {translate: [3, 0, 0]}},
     upper: a_Position}
  - {type: revolute, name: p3, variables: [q3],
     lower: {link: a_Position, marker: {translate: [3, 0, 0]}}, upper: Trace_a}
drive: {q1: 10deg, q2: 20deg, q3: 30deg}
motions:
  m: {keyframes: [{q1: 0}, {q1: 1, q2: 1, q3: 1}], resolution: 3}
"""


def _routes(toks: list[str]) -> dict[str, str]:
    """ROUTE destination node.field -> source node."""
    out = {}
    for k, tok in enumerate(toks):
        if tok == "ROUTE":
            out[toks[k + 3]] = toks[k + 1].split(".")[0]
    return out


def test_vrml_def_names_of_links_never_clash_with_the_animation(tmp_path):
    """Links named Clock and a_Position (the names of the TimeSensor and of link a's
    position interpolator) get DEF names of their own; every moving link's Transform is
    routed from interpolators whose key values are its poses (before: link a_Position's
    routes went to the interpolator of the same name, and it never moved)."""
    from test_vrml import field_numbers, node_body, tokens

    from linkc.numeric.motion import motion_from_document, solve_motion

    model = tmp_path / "clash.yaml"
    model.write_text(CLASH)
    out = tmp_path / "clash.wrl"
    assert run_cli(["animate", model, "--motion", "m", "--vrml", out,
                    "--trace", "a:1,0,0"]).exit_code == 0
    toks = tokens(out.read_text())
    defs = [toks[k + 1] for k, t in enumerate(toks) if t == "DEF"]
    assert len(defs) == len(set(defs)), sorted(d for d in defs if defs.count(d) > 1)
    lk = _compile(model)
    motion = solve_motion(lk, motion_from_document(lk, "m"))
    routes = _routes(toks)
    text = out.read_text()
    assert "DEF Clock TimeSensor" in text
    for link in ("Clock", "a", "a_Position", "Trace_a"):
        (def_name,) = [d for d in defs if f"# link {link}\nDEF {d} Transform" in text]
        if link == "Clock":  # the workbench does not move
            assert f"{def_name}.set_translation" not in routes
            continue
        source = routes[f"{def_name}.set_translation"]
        assert toks[node_body(toks, source) - 2] == "PositionInterpolator"
        values = field_numbers(toks, node_body(toks, source), "keyValue").reshape(-1, 3)
        expected = motion.link_transforms[:, lk.link_index[link], :3, 3]
        assert values.shape == expected.shape
        assert np.abs(values - expected).max() < 1e-4 * lk.length_scale, link


@pytest.mark.skipif(__import__("shutil").which("tovrmlx3d") is None,
                    reason="tovrmlx3d (Debian package view3dscene) not found: run "
                           "tools/install-validators.sh")
def test_tovrmlx3d_accepts_the_clashing_names(tmp_path):
    from validators import vrml_problems

    model = tmp_path / "clash.yaml"
    model.write_text(CLASH)
    out = tmp_path / "clash.wrl"
    assert run_cli(["animate", model, "--motion", "m", "--vrml", out]).exit_code == 0
    assert vrml_problems(out) == []


# ----------------------------------------------------------------------------- glTF, time
#: the six-bar driven by the time t, with geometry (a box, a cylinder) to draw
TIMED = (SIXBAR.replace("drive: {qa: 60deg}", "drive: {qa: 60deg + omega*t}")
         .replace("parameters: {a: 30,", "parameters: {omega: 1.5, a: 30,")
         + "geometry:\n"
           "  crank: [{box: {size: [30, 4, 2]}, transform: {translate: [15, 0, 0]}}]\n"
           "  link5: [{cylinder: {radius: 2, height: 5}}]\n")


def _node_matrix(node) -> np.ndarray:
    from test_gltf import quat_matrix

    out = np.eye(4)
    if node.rotation is not None:
        out[:3, :3] = quat_matrix(np.array(node.rotation))
    if node.translation is not None:
        out[:3, 3] = node.translation
    return out


def test_animate_time_range_gltf_samplers_are_linkc_poses_at_each_time(tmp_path):
    """``animate --time 0..2 --frames 9`` of a model driven by qa = 60deg + 1.5 t: the
    glTF's samplers run over t = 0..2 s (one key per frame, the animation's time is the
    model's) and at every key the node (under the root's z-up -> y-up turn, so in the
    Ground frame) is linkc's pose at qa(t), in metres (the model is in mm), to float32
    precision."""
    import pygltflib
    from test_gltf import accessor_data

    from linkc.numeric.pose import solve_pose

    model = tmp_path / "timed.yaml"
    model.write_text(TIMED)
    out = tmp_path / "timed.glb"
    result = run_cli(["animate", model, "--time", "0..2", "--frames", "9", "--gltf", out])
    assert result.exit_code == 0, result.stderr
    lk = _compile(model)
    times = np.linspace(0.0, 2.0, 9)
    poses = [solve_pose(lk, {"qa": np.radians(60) + 1.5 * t}) for t in times]
    gltf = pygltflib.GLTF2().load(str(out))
    root = gltf.nodes[gltf.scenes[gltf.scene].nodes[0]]
    turn = _node_matrix(root)
    assert np.abs(turn[:3, :3] - [[1, 0, 0], [0, 0, 1], [0, -1, 0]]).max() < 1e-12
    (anim,) = gltf.animations
    channels = {(gltf.nodes[c.target.node].name, c.target.path): anim.samplers[c.sampler]
                for c in anim.channels}
    moving = [n for n in lk.links if n not in (lk.ground, lk.workbench)]
    assert {n for n, _ in channels} == set(moving)
    for link in moving:
        t_s = channels[(link, "translation")]
        r_s = channels[(link, "rotation")]
        assert t_s.interpolation == r_s.interpolation == "LINEAR"
        keys = accessor_data(gltf, t_s.input)[:, 0]
        assert np.abs(keys - times).max() < 1e-6
        assert np.array_equal(accessor_data(gltf, r_s.input)[:, 0], keys)
        translations = accessor_data(gltf, t_s.output)
        quaternions = accessor_data(gltf, r_s.output)
        for k, pose in enumerate(poses):
            node = np.eye(4)
            node[:3, 3] = translations[k]
            node[:3, :3] = _node_matrix(pygltflib.Node(rotation=list(quaternions[k])))[:3, :3]
            expected = _relative(pose, lk, link, None, 1e-3)  # Ground frame, metres
            assert np.abs(node - expected).max() < 1e-6, (link, k)


def test_animate_time_range_vrml_keys_and_refusals(tmp_path):
    """The VRML of the same motion: its clock lasts 2 s, the interpolators' keys are the
    frames' fractions t / 2 and their values linkc's link origins at qa(t) (mm); --time on
    a model not driven by t, backwards, with --resolution or with --drive is a usage error
    (exit 2)."""
    from test_vrml import field_numbers, node_body, tokens

    from linkc.numeric.pose import solve_pose

    model = tmp_path / "timed.yaml"
    model.write_text(TIMED)
    out = tmp_path / "timed.wrl"
    assert run_cli(["animate", model, "--time", "0..2", "--frames", "5", "--vrml",
                    out]).exit_code == 0
    toks = tokens(out.read_text())
    assert "cycleInterval 2 " in out.read_text()
    lk = _compile(model)
    body = node_body(toks, "link6_Position")
    assert np.abs(field_numbers(toks, body, "key") - np.linspace(0, 1, 5)).max() < 1e-12
    values = field_numbers(toks, body, "keyValue").reshape(-1, 3)
    for k, t in enumerate(np.linspace(0, 2, 5)):
        pose = solve_pose(lk, {"qa": np.radians(60) + 1.5 * t})
        assert np.abs(values[k] - pose.links[lk.link_index["link6"]][:3, 3]).max() < 1e-4
    plain = _model(tmp_path, "sixbar")
    for args, words in (([plain, "--time", "0..1"], "drive: values use the time t"),
                        ([model, "--time", "1..0"], "must run forwards"),
                        ([model, "--time", "0..1", "--resolution", "3"], "give --frames"),
                        ([model, "--time", "0..1", "--drive", "qa=0..1"], "cannot be combined")):
        result = run_cli(["animate", *args])
        assert result.exit_code == 2 and words in result.stderr, result.stderr


# ----------------------------------------------------------------------------- SDFormat
def _rpy_matrix(xyz_rpy: list[float]) -> np.ndarray:
    """SDFormat's ``<pose>x y z roll pitch yaw</pose>``: Trans(xyz) Rz(yaw) Ry(pitch)
    Rx(roll)."""
    x, y, z, roll, pitch, yaw = xyz_rpy
    cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))
    out = np.eye(4)
    out[:3, :3] = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array(
        [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr],
                                                            [0, sr, cr]])
    out[:3, 3] = (x, y, z)
    return out


def _pose_of(element) -> np.ndarray:
    text = element.findtext("pose")
    assert element.find("pose") is None or not element.find("pose").attrib, "relative_to"
    return _rpy_matrix([float(v) for v in text.split()]) if text else np.eye(4)


def _joint_motion(kind: str, axis: np.ndarray, q: float) -> np.ndarray:
    """The motion of a joint's child in the joint frame at position ``q``."""
    out = np.eye(4)
    if kind == "prismatic":
        out[:3, 3] = q * axis
    elif kind == "revolute":
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        out[:3, :3] = np.eye(3) + np.sin(q) * k + (1 - np.cos(q)) * k @ k  # Rodrigues
    return out


def _sdf_forward(root: ET.Element, position: dict[str, float]):
    """Independent forward kinematics of an SDFormat 1.9 model (links' poses in the model
    frame at joint positions 0; a joint's pose in its child's frame, its axis in the joint
    frame): every link placed through a spanning tree of the joints from ``world``, and
    the gaps between a link's placement and the one each other joint gives it."""
    model = root.find("model")
    zero = {link.get("name"): _pose_of(link) for link in model.findall("link")}
    zero["world"] = np.eye(4)
    joints = model.findall("joint")

    def through(joint, placed):
        parent, child = joint.findtext("parent"), joint.findtext("child")
        frame = _pose_of(joint)
        axis = np.array([float(v) for v in (joint.findtext("axis/xyz") or "0 0 1").split()])
        moved = frame @ _joint_motion(joint.get("type"), axis,
                                      position.get(joint.get("name"), 0.0)) @ np.linalg.inv(
            frame)
        return placed[parent] @ np.linalg.inv(zero[parent]) @ zero[child] @ moved

    placed, used = {"world": np.eye(4)}, set()
    while len(used) < len(joints):
        step = [j for j in joints if j.findtext("parent") in placed
                and j.findtext("child") not in placed and id(j) not in used]
        if not step:
            break
        placed[step[0].findtext("child")] = through(step[0], placed)
        used.add(id(step[0]))
    gaps = [float(np.abs(through(j, placed) - placed[j.findtext("child")]).max())
            for j in joints if id(j) not in used]
    return placed, gaps


@pytest.mark.parametrize("name", sorted(MODELS))
def test_sdformat_kinematics_put_links_where_linkc_does(tmp_path, name):
    """Read by the SDFormat 1.9 rules (recomputed here): joint positions count from the
    exported pose, so at linkc's poses (positions = variable - exported value) every link
    sits where linkc puts it (1e-9 m) and each loop's closing joint agrees with the tree."""
    model_path = _model(tmp_path, name)
    lk = _compile(model_path)
    root = ET.parse(_export(model_path, tmp_path / f"{name}.sdf")).getroot()
    scale = scale_of(lk)
    at_export = lk.variable_values(lk.reference)
    kinds = {j.get("name"): j.get("type") for j in root.iter("joint")}
    for pose in driver_poses(lk):
        position = {n: (pose.variables[variable_of(n)] - at_export[variable_of(n)])
                    * (scale if kind == "prismatic" else 1.0)
                    for n, kind in kinds.items() if kind != "fixed"}
        placed, gaps = _sdf_forward(root, position)
        assert len(gaps) == len(lk.loops)  # one revolute joint closes each loop
        assert all(gap < 1e-9 for gap in gaps), gaps
        for link in lk.links:
            if link == lk.ground and link not in placed:  # no placement: no Ground link
                continue
            expected = _relative(pose, lk, link, None, scale)
            assert np.abs(placed[link] - expected).max() < 1e-9, link


# ----------------------------------------------------------------------------- browser
@pytest.fixture(scope="module")
def browser():
    from browser import chromium, missing

    if (why := missing()) is not None:
        pytest.skip(why)
    with chromium() as b:
        yield b


def _linkc_pose(model: Path, values: dict[str, float], params: dict[str, float] | None = None
                ) -> dict[str, np.ndarray]:
    import json

    args = [a for k, v in values.items() for a in ("--set", f"{k}={v!r}")]
    args += [a for k, v in (params or {}).items() for a in ("--param", f"{k}={v!r}")]
    result = run_cli(["pose", model, "--json", *args])
    assert result.exit_code == 0, result.stderr
    return {k: np.array(v) for k, v in json.loads(result.stdout)["links"].items()}


def _page_difference(page, expected: dict[str, np.ndarray]) -> float:
    got = page.evaluate("window.linkc.pose()")["links"]
    assert set(got) == set(expected)
    return max(float(np.abs(np.array(got[k]) - v).max()) for k, v in expected.items())


PAGE_VALUES = {"arm": {"q1": 0.3, "s2": 7.5, "q3": -0.2, "s4": 3.0, "q5": 1.0},
               "sixbar": {"qa": 1.3}, "rssr": {"phi": 0.9}}


@pytest.mark.parametrize("numeric", [False, True], ids=["closed-form", "numeric"])
@pytest.mark.parametrize("name", sorted(PAGE_VALUES))
def test_view_page_poses_the_fresh_models_as_linkc_pose(browser, tmp_path, name, numeric):
    """``linkc view`` pages (written into a folder and file named with a space and an
    accent) pose the fresh models as ``linkc pose`` does (1e-9 length scales), by the
    emitted closed form where there is one, else by Newton's method, making no request."""
    from browser import open_page

    model = _model(tmp_path, name)
    folder = tmp_path / "pages é"
    folder.mkdir()
    out = folder / f"{name} view.html"
    result = run_cli(["view", model, "-o", out, *(["--numeric"] if numeric else [])])
    assert result.exit_code == 0, result.stderr
    page, log = open_page(browser, out.as_uri())
    solver = page.evaluate("window.linkc.data.solver")
    assert solver == ("tree" if name == "arm" else "numeric" if numeric else "closed-form")
    assert page.evaluate(f"window.linkc.set({PAGE_VALUES[name]!r})".replace("'", '"')) == {
        "ok": True}
    lk = _compile(model)
    assert _page_difference(page, _linkc_pose(model, PAGE_VALUES[name])) < \
        1e-9 * lk.length_scale
    assert log.requests == [out.as_uri()] and log.errors == []
    page.close()


def test_served_six_bar_reassembles_with_a_new_crank(browser, tmp_path):
    """``linkc serve`` of the six-bar: a parameter slider's value (crank a = 26 mm) and
    then a driver value give linkc's pose with those (--param a=26 --set qa=1.2)."""
    from browser import open_page
    from test_serve import Served

    model = _model(tmp_path, "sixbar")
    served = Served(model)
    try:
        page, log = open_page(browser, served.url)
        assert page.evaluate("window.linkc.data.solver") == "server"
        assert page.evaluate("window.linkc.setParameters({a: 26})") == {"ok": True}
        assert page.evaluate("window.linkc.set({qa: 1.2})") == {"ok": True}
        expected = _linkc_pose(model, {"qa": 1.2}, {"a": 26})
        assert _page_difference(page, expected) < 1e-9
        assert log.errors == []
        page.close()
    finally:
        served.close()


# ----------------------------------------------------------------------------- attach
TWIN = """\
linkc: 1
name: TwinSixbars
units: {length: mm}
workbench: deck
parameters: {gap: 150}
pairs:
  - type: revolute
    name: turntable
    variables: [yaw]
    lower: deck
    upper: {link: table, marker: {rotate: {axis: x, angle: 10deg}, translate: [5, 0, 0]}}
attach:
  - {model: sixbar.yaml, as: left, base_link: table, placement: {translate: [0, 0, 20]}}
  - model: sixbar.yaml
    as: right
    base_link: table
    placement: {rotate: {axis: z, angle: 90deg}, translate: [gap, 0, 0]}
    parameters: {a: 25}
drive: {yaw: 15deg}
"""


@requires_mujoco
@requires_pinocchio
def test_attached_six_bars_in_mujoco_pinocchio_and_back(tmp_path):
    """Two six-bars attached to a turntable (qualified names left.crank, left.qa): MuJoCo
    closes the four loops and puts the bodies where linkc does, Pinocchio's URDF
    kinematics agree to 1e-9, and the MJCF imports back (variables left_qa ..., a linkc
    name has no dot) with the same poses and loops."""
    import mujoco

    _model(tmp_path, "sixbar")
    model_path = tmp_path / "twin.yaml"
    model_path.write_text(TWIN)
    lk = _compile(model_path)
    assert lk.driving_variables == ("yaw", "left.qa", "right.qa") and len(lk.loops) == 4
    scale = scale_of(lk)
    model, data = _mujoco(_export(model_path, tmp_path / "twin.xml"))
    assert model.neq == 4
    for pose in driver_poses(lk, 3):
        _set_qpos(model, data, pose.variables, scale)
        rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert np.abs(data.efc_pos[: data.nefc][rows]).max() < 1e-9
        for link in lk.links[1:]:
            expected = _relative(pose, lk, link, None, scale)
            assert np.abs(data.xpos[model.body(link).id] - expected[:3, 3]).max() < 1e-9
    urdf = _export(model_path, tmp_path / "twin.urdf")
    root = ET.parse(urdf).getroot()
    poses = driver_poses(lk, 3)
    links = [n for n in lk.links if n not in (lk.ground, lk.workbench)]
    answer = pinocchio({"file": str(urdf), "format": "urdf", "frames": links,
                        "configs": _urdf_configs(root, poses, scale)})
    for pose, frames in zip(poses, answer["placements"], strict=True):
        for link in links:
            expected = _relative(pose, lk, link, lk.workbench, scale)
            assert np.abs(np.array(frames[link]) - expected).max() < 1e-9, link
    back_path = tmp_path / "twin_back.yaml"
    _import(tmp_path / "twin.xml", back_path)
    back = _compile(back_path)
    assert back.driving_variables == ("yaw", "left_qa", "right_qa")
    assert len(back.loops) == 4
    renamed = {v.replace(".", "_"): v for v in lk.variables}
    from linkc.numeric.pose import solve_pose

    for pose in driver_poses(lk, 3):
        again = solve_pose(back, {v: pose.variables[renamed[v]] for v in back.driving_variables})
        for link in lk.links[1:]:
            ours = _relative(pose, lk, link, lk.workbench, scale)
            t = again.links[back.link_index[link]]
            theirs = np.linalg.inv(again.links[back.link_index[lk.workbench]]) @ t
            assert np.abs(theirs - ours).max() < 1e-9, link


def test_urdf_placeholder_limits_are_read_back_as_no_limits(tmp_path):
    """URDF needs limits on a prismatic joint: linkc's export writes +-1e6 where a pair has
    none, and its import reads those back as none (before: limits [-1e6, 1e6] appeared in
    the imported model); real limits are kept, in metres."""
    import yaml

    from linkc.export.urdf import UNBOUNDED as WRITTEN
    from linkc.interop.urdf import UNBOUNDED as READ

    assert READ == WRITTEN
    model = tmp_path / "slide.yaml"
    model.write_text(textwrap.dedent("""\
        linkc: 1
        name: Slides
        units: {length: cm}
        workbench: rail
        pairs:
          - {type: prismatic, name: free, variables: [u], lower: rail, upper: cart}
          - {type: prismatic, name: held, variables: [w], lower: cart, upper: top,
             limits: {w: [-2, 3]}}
        drive: {u: 1, w: 0.5}
        """))
    out = _export(model, tmp_path / "slide.urdf")
    limits = {j.get("name"): j.find("limit").get("lower") for j in ET.parse(out).iter("joint")
              if j.find("limit") is not None}
    assert float(limits["u"]) == -WRITTEN and float(limits["w"]) == pytest.approx(-0.02)
    back = tmp_path / "back.yaml"
    _import(out, back)
    pairs = {p["name"]: p for p in yaml.safe_load(back.read_text())["pairs"]}
    assert "limits" not in pairs["u"]
    assert pairs["w"]["limits"] == {"w": [pytest.approx(-0.02), pytest.approx(0.03)]}


def test_export_at_a_time_of_a_time_driven_model(tmp_path):
    """``export --set t=0.5`` of the six-bar driven by qa = 60deg + 1.5 t writes the pose
    at qa(0.5) (as ``pose --set t=0.5``): the SDFormat links sit there at joint positions
    0; setting qa as well is a usage error (before: 't' is not a driving variable)."""
    from linkc.numeric.pose import solve_pose

    model = tmp_path / "timed.yaml"
    model.write_text(TIMED)
    out = tmp_path / "timed.sdf"
    result = run_cli(["export", model, "-o", out, "--set", "t=0.5"])
    assert result.exit_code == 0, result.stderr
    lk = _compile(model)
    pose = solve_pose(lk, {"qa": np.radians(60) + 1.5 * 0.5})
    placed, gaps = _sdf_forward(ET.parse(out).getroot(), {})
    assert len(gaps) == 2 and max(gaps) < 1e-9
    for link in lk.links:
        assert np.abs(placed[link] - _relative(pose, lk, link, None, 1e-3)).max() < 1e-9
    clash = run_cli(["export", model, "-o", tmp_path / "x.sdf", "--set", "t=0.5",
                     "--set", "qa=1"])
    assert clash.exit_code == 2 and "set t instead" in clash.stderr
    assert not (tmp_path / "x.sdf").exists()


def test_view_plays_a_time_driven_model_by_its_time_law(browser, tmp_path):
    """``view --time 0..2`` of the six-bar driven by qa = 60deg + 1.5 t: the page plays
    t = 0..2 in 2 s, its play table's driver is qa(t) at each frame time, and a pose set
    on the page is linkc's."""
    from browser import open_page

    model = tmp_path / "timed.yaml"
    model.write_text(TIMED)
    out = tmp_path / "timed.html"
    result = run_cli(["view", model, "-o", out, "--time", "0..2"])
    assert result.exit_code == 0, result.stderr
    page, log = open_page(browser, out.as_uri())
    motion = page.evaluate("window.linkc.data.motion")
    assert motion["cycleTime"] == 2.0
    times = np.array(motion["times"])
    assert times[0] == 0.0 and times[-1] == pytest.approx(2.0) and times.size >= 361
    drivers = np.array(motion["drivers"])[:, 0]
    assert np.abs(drivers - (np.radians(60) + 1.5 * times)).max() < 1e-12
    assert page.evaluate("window.linkc.set({qa: 2.5})") == {"ok": True}
    lk = _compile(model)
    assert _page_difference(page, _linkc_pose(model, {"qa": 2.5})) < 1e-9 * lk.length_scale
    assert log.errors == []
    page.close()


# ----------------------------------------------------------------------------- names
#: names robot formats reserve or share: a link named world (not the workbench), a fixed
#: pair named like its upper link, a variable named like a link, a link __hand__, a link
#: named like the joint suffix would make
CROWDED = """\
linkc: 1
name: Crowded
workbench: base
pairs:
  - {type: revolute, name: q, variables: [q], lower: base, upper: world}
  - {type: revolute, name: hand, variables: [r], upper: __hand__,
     lower: {link: world, marker: {translate: [2, 0, 0]}}}
  - {type: prismatic, name: k, variables: [base], upper: tool_joint,
     lower: {link: __hand__, marker: {origin: [1, 0, 0], z: [1, 1, 0]}}}
  - {type: fixed, name: tool, lower: {link: tool_joint, marker: {translate: [0, 0, 1]}},
     upper: tool}
drive: {q: 0.3, r: 0.2, base: 0.5}
"""
#: their SDFormat names: links keep theirs but world and __hand__ (reserved); a joint
#: named like a link gets _joint (tool_joint is a link: tool_joint_2)
SDF_LINKS = {"world": "world_link", "__hand__": "__hand___link"}


def test_sdformat_names_are_one_namespace_without_reserved_names(tmp_path):
    """SDFormat 1.9 wants a model's links and joints named apart and reserves world and
    __names__: the joints base and tool (named like links) become base_joint and
    tool_joint_2, the links world and __hand__ world_link and __hand___link, and the
    kinematics (recomputed) still put every link where linkc does (before: Gazebo's
    checker refused the file: 'Joint with non-unique name [tool]')."""
    model = tmp_path / "crowded.yaml"
    model.write_text(CROWDED)
    lk = _compile(model)
    root = ET.parse(_export(model, tmp_path / "crowded.sdf")).getroot()
    links = [e.get("name") for e in root.iter("link")]
    joints = [e.get("name") for e in root.iter("joint")]
    assert links == ["base", "world_link", "__hand___link", "tool_joint", "tool"]
    assert joints == ["base__world", "q", "r", "base_joint", "tool_joint_2"]
    at_export = lk.variable_values(lk.reference)
    variable = {"q": "q", "r": "r", "base_joint": "base"}
    for pose in driver_poses(lk):
        position = {n: pose.variables[v] - at_export[v] for n, v in variable.items()}
        placed, gaps = _sdf_forward(root, position)
        assert gaps == []
        for link in lk.links[1:]:
            expected = _relative(pose, lk, link, None, 1.0)
            assert np.abs(placed[SDF_LINKS.get(link, link)] - expected).max() < 1e-9, link


@requires_sdf_checker
def test_sdformat_checker_accepts_the_crowded_names(tmp_path):
    model = tmp_path / "crowded.yaml"
    model.write_text(CROWDED)
    out = _export(model, tmp_path / "crowded.sdf")
    proc = subprocess.run([*sdf_checker(), str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "Valid." in proc.stdout, proc.stdout + proc.stderr


@requires_mujoco
def test_mjcf_renames_a_link_named_world(tmp_path):
    """A link named world that is not the workbench is the MJCF body world_link (MuJoCo
    names its world body so; before: 'repeated name world in body'), at linkc's poses."""
    model = tmp_path / "crowded.yaml"
    model.write_text(CROWDED)
    lk = _compile(model)
    mj, data = _mujoco(_export(model, tmp_path / "crowded.xml"))
    assert [mj.body(i).name for i in range(mj.nbody)] == [
        "world", "base", "world_link", "__hand__", "tool_joint", "tool"]
    for pose in driver_poses(lk):
        _set_qpos(mj, data, pose.variables, 1.0)
        for link in lk.links[1:]:
            body = mj.body("world_link" if link == "world" else link).id
            expected = _relative(pose, lk, link, None, 1.0)
            assert np.abs(data.xpos[body] - expected[:3, 3]).max() < 1e-9, link
            assert np.abs(data.xmat[body].reshape(3, 3) - expected[:3, :3]).max() < 1e-9


def test_urdf_names_clashing_with_the_added_frames_are_a_model_error(tmp_path):
    """A link named like a closing frame (closing_O6_1 of the six-bar's cut O6) would be a
    second URDF link of that name (check_urdf refused the file): a located error, and
    nothing is written."""
    text = MODELS["sixbar"].replace("upper: link6\n", "upper: closing_O6_1\n").replace(
        "{link: link6,", "{link: closing_O6_1,")
    model = tmp_path / "clash.yaml"
    model.write_text(text)
    lk = _compile(model)
    assert "closing_O6_1" in lk.links and lk.pairs[lk.loops[-1].pair_index].name == "O6"
    result = run_cli(["export", model, "-o", tmp_path / "clash.urdf"])
    assert result.exit_code == 1
    assert "URDF link name 'closing_O6_1' is used twice" in result.stderr
    assert result.stderr.startswith(f"{model}:2:")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clash.yaml"]


AXIS_CLASH = """\
linkc: 1
name: AxisClash
workbench: base
attach:
  - {model: rssr.yaml, as: x, base_link: base}
pairs:
  - {type: revolute, name: hub, variables: [e1], upper: wheel,
     lower: {link: base, marker: {translate: [0, 20, 0]}}}
  - type: revolute
    name: x.output_axis
    variables: [e2]
    lower: {link: base, marker: {translate: [0, 20, 0]}}
    upper: {link: wheel, marker: {rotate: {axis: z, angle: 10deg}}}
drive: {e1: 0.1}
"""


def test_mjcf_names_clashing_with_derived_names_are_a_model_error(tmp_path):
    """The attached RSSR's cut x.output needs a second connect, x.output_axis; a pair of
    that name closing another loop gave MuJoCo two equalities of one name (it refused the
    file): a located error, and nothing is written."""
    _model(tmp_path, "rssr")
    model = tmp_path / "clash.yaml"
    model.write_text(AXIS_CLASH)
    assert len(_compile(model).loops) == 2
    result = run_cli(["export", model, "-o", tmp_path / "clash.xml"])
    assert result.exit_code == 1, result.stderr
    assert "MJCF equality name 'x.output_axis' is used twice" in result.stderr
    assert not (tmp_path / "clash.xml").exists()


def test_half_turns_between_frames_are_flagged_for_the_viewers(tmp_path: Path) -> None:
    """A crank stepping 180deg from frame to frame plays backwards (or either way) in VRML
    and glTF viewers (they turn the shorter way between keys): animate says so, naming the
    joint, the frames and the fix; enough frames, or a JSON-only export, say nothing."""
    from conftest import run_cli

    model = tmp_path / "quick.yaml"
    model.write_text(
        "linkc: 1\nname: Quick\nworkbench: ground_plate\nparameters: {a: 12, b: 4, c: 11, d: 9}\n"
        "pairs:\n"
        "  - {type: rotational, name: hub, variables: [spin], lower: ground_plate, upper: disc}\n"
        "  - type: rotational\n    variables: [u]\n"
        "    lower: {link: disc, marker: {translate: [b, 0, 0]}}\n    upper: bar\n"
        "  - type: rotational\n    variables: [v]\n"
        "    lower: {link: bar, marker: {translate: [c, 0, 0]}}\n    upper: lever\n"
        "  - type: rotational\n    variables: [w]\n"
        "    lower: {link: ground_plate, marker: {translate: [a, 0, 0]}}\n"
        "    upper: {link: lever, marker: {translate: [d, 0, 0]}}\n"
        "drive: {spin: 60deg, u: 0.3, v: -2.0}\n")
    out = tmp_path / "q.glb"
    coarse = run_cli(["animate", str(model), "--drive", "spin=0deg..360deg", "--frames", "3",
                      "--gltf", str(out), "--vrml", str(tmp_path / "q.wrl")])
    assert coarse.exit_code == 0, coarse.stderr
    lines = [ln for ln in coarse.stderr.splitlines() if "shorter way" in ln]
    spin = [ln for ln in lines if ": spin turns" in ln]
    assert len(spin) == 1 and "spin turns 180deg between frames 1 and 2 (and 1 more steps)" \
        in spin[0] and "--frames" in spin[0]
    assert spin[0].startswith(f"{model}: warning:")
    # the coupler's angle on the crank (u) turns by more than half a turn too: checked here
    motion = json.loads(run_cli(["animate", str(model), "--drive", "spin=0deg..360deg",
                                 "--frames", "3", "--json", "-"]).stdout)["frames"]
    u = np.array([f["variables"]["u"] for f in motion])
    assert (np.abs(np.diff(u)) >= math.pi).any() == any(": u turns" in ln for ln in lines)
    fine = run_cli(["animate", str(model), "--drive", "spin=0deg..360deg", "--frames", "5",
                    "--gltf", str(out), "--force"])
    assert fine.exit_code == 0 and "shorter way" not in fine.stderr
    json_only = run_cli(["animate", str(model), "--drive", "spin=0deg..360deg", "--frames",
                         "3", "--json", str(tmp_path / "q.json")])
    assert json_only.exit_code == 0 and "shorter way" not in json_only.stderr

"""MJCF export checked by MuJoCo and Pinocchio: every loop mechanism loads, MuJoCo's
equality residuals vanish and its bodies sit where linkc puts the links at five driver
values, a driven 5-second simulation stays on linkc's branch, Pinocchio reads as many
loop constraints as the file has (and they close where both sides move)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from robot_clients import pinocchio, requires_mujoco, requires_pinocchio
from robot_helpers import LOOPS, driver_poses, export, linkage, scale_of, scaled, variable_of

NAMES = sorted(LOOPS)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mjcf")
    return {name: export(LOOPS[name], folder / f"{name}.xml") for name in NAMES}


def _load(path):
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(path))
    return model, mujoco.MjData(model)


def _set_pose(model, data, values, scale):
    """qpos from linkc's variable values (slides in output lengths)."""
    import mujoco

    for j in range(model.njnt):
        factor = scale if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else 1.0
        data.qpos[model.jnt_qposadr[j]] = factor * values[variable_of(model.joint(j).name)]
    mujoco.mj_forward(model, data)


@requires_mujoco
@pytest.mark.parametrize("name", NAMES)
def test_mujoco_closes_loops_at_linkc_poses(exported, name):
    import mujoco

    lk = linkage(name)
    model, data = _load(exported[name])
    scale = scale_of(lk)
    assert model.neq >= len(lk.loops)
    for pose in driver_poses(lk):
        _set_pose(model, data, pose.variables, scale)
        rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() >= 3 * len(lk.loops)
        assert np.abs(data.efc_pos[: data.nefc][rows]).max() < 1e-9
        for i, link in enumerate(lk.links):
            if link == lk.ground:
                continue
            body = 0 if link == "world" else model.body(link).id
            expected = scaled(pose.links[i], scale)
            assert np.abs(data.xpos[body] - expected[:3, 3]).max() < 1e-9, link
            assert np.abs(data.xmat[body].reshape(3, 3) - expected[:3, :3]).max() < 1e-9


@requires_mujoco
@pytest.mark.parametrize("name", NAMES)
def test_driven_simulation_stays_on_linkc_branch(exported, name):
    """5 s with the position actuator of the first driver following a sine (the others
    held at their values): every link's origin stays within 5e-3 length scales of where
    linkc puts it at the simulated driver values, on the model's branch (linkc continues
    from its assembled pose). Origins, not axes: the spin of a rod between two spherical
    pairs (the Delta's idle freedoms) is no branch and drifts a little in the dynamics."""
    import mujoco

    from linkc.numeric.pose import solve_pose

    lk = linkage(name)
    model, data = _load(exported[name])
    scale = scale_of(lk)
    ref = lk.variable_values(lk.reference)
    _set_pose(model, data, ref, scale)
    target = {model.actuator(a).name: a for a in range(model.nu)}
    assert set(target) == set(lk.driving_variables)
    factor = {d: scale if _slide(model, d) else 1.0 for d in target}
    for act, a in target.items():
        data.ctrl[a] = ref[act] * factor[act]
    driver = lk.driving_variables[0]
    amp = 0.03 * lk.length_scale * scale if _slide(model, driver) else 0.3
    joints = {d: model.joint(d).id for d in lk.driving_variables}
    bodies = {i: model.body(n).id for i, n in enumerate(lk.links)
              if n not in (lk.ground, "world")}
    steps = int(round(5.0 / model.opt.timestep))
    worst = 0.0
    for step in range(1, steps + 1):
        t = step * model.opt.timestep
        data.ctrl[target[driver]] = (ref[driver] * factor[driver]
                                     + amp * np.sin(2 * np.pi * t / 5.0))
        mujoco.mj_step(model, data)
        if step % (steps // 20):
            continue
        pose = solve_pose(lk, {d: data.qpos[model.jnt_qposadr[j]] / factor[d]
                               for d, j in joints.items()})
        for i, b in bodies.items():
            expected = scaled(pose.links[i], scale)
            worst = max(worst, np.abs(data.xpos[b] - expected[:3, 3]).max()
                        / (5e-3 * lk.length_scale * scale))
    assert worst < 1.0


def _slide(model, variable: str) -> bool:
    import mujoco

    for j in range(model.njnt):
        if variable_of(model.joint(j).name) == variable:
            return model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
    return False


@requires_mujoco
def test_cut_moves_off_a_prismatic_closing_pair(exported):
    """The crank-slider and the fresh press close their loop with the slider: MJCF cannot
    close a prismatic pair, so another pair of the loop (a rotational one, free of the
    driver) is cut and the slider is a slide joint of the tree."""
    for name, slider in (("crank_slider", "s"), ("press", "u")):
        root = ET.parse(exported[name]).getroot()
        joints = {j.get("name"): j.get("type") for j in root.iter("joint")
                  if j.get("type") is not None}
        assert joints[slider] == "slide"
        lk = linkage(name)
        connects = [c.get("name") for c in root.find("equality")]
        closing = lk.pairs[lk.loops[0].pair_index].name
        assert closing not in connects and len(connects) == 1
        cut = next(p for p in lk.pairs if p.name == connects[0])
        assert cut.type == "rotational" and not set(cut.variables) & set(lk.driving_variables)
        assert cut.variables[0] not in joints


def test_connect_count_follows_the_non_redundant_equations(exported):
    """A planar loop closed by a rotational pair needs one connect (its axis rows are
    redundant); the cardan shaft's closing pair has rotation rows among its 4 and needs
    the second connect on its axis; a spherical pair one each; a weld one."""
    def kinds(name):
        return sorted((e.tag, e.get("name")) for e in ET.parse(exported[name]).getroot()
                      .find("equality"))

    assert kinds("fourbar") == [("connect", "RotationalJoint-4")]
    assert kinds("cardan_shaft") == [("connect", "RotationalJoint-4"),
                                     ("connect", "RotationalJoint-4_axis")]
    assert kinds("quad") == [("connect", "BallB")]
    assert kinds("welded") == [("weld", "weld")]
    assert [t for t, _ in kinds("delta_robot")] == ["connect"] * 5
    v = kinds("v_engine")
    assert [t for t, _ in v].count("joint") == 3  # the shared crank angle, coupled
    assert [t for t, _ in v].count("connect") == 4


@requires_pinocchio
@pytest.mark.parametrize("name", NAMES)
def test_pinocchio_reads_the_loop_constraints(exported, name):
    """Pinocchio's buildModelAndConstraintsFromMJCF: as many joints as the file, one point
    constraint per connect and one frame constraint per weld; where both sides move, the
    point constraints close at linkc's poses (Pinocchio 4.1 drops sites on bodies fixed
    to the world, so those are not compared; it does not read joint equalities)."""
    root = ET.parse(exported[name]).getroot()
    tags = [e.tag for e in root.find("equality")]
    lk = linkage(name)
    scale = scale_of(lk)
    joints = {j.get("name"): j.get("type") for j in root.iter("joint") if j.get("type")}
    configs = [{n: pose.variables[variable_of(n)] * (scale if t == "slide" else 1.0)
                for n, t in joints.items()} for pose in driver_poses(lk, 2)]
    answer = pinocchio({"file": str(exported[name]), "format": "mjcf", "configs": configs})
    assert sorted(answer["joints"]) == sorted(joints)
    assert answer["points"] == tags.count("connect")
    assert answer["frames_constraints"] == tags.count("weld")
    for gap in answer["residuals"]:
        assert gap is None or gap < 1e-9
    if name in JOINING_MOVING_BODIES:  # not vacuous: these loops were compared
        assert any(gap is not None for gap in answer["residuals"]), answer["residuals"]


#: models whose loops join two moving bodies: Pinocchio's kinematics must close their
#: connects (a check in the test above, not in a second test that would depend on test
#: order and on running in the same process)
JOINING_MOVING_BODIES = ("fourbar", "cardan_shaft")


SERIAL = ["puma560", "five_axis_mill", "rotary_test_dh", "rotary_test_in_place",
          "rotary_test_out_of_place"]


@requires_mujoco
@pytest.mark.parametrize("name", SERIAL)
def test_serial_models_bodies_at_linkc_links(tmp_path, name):
    """Tree models (DH pairs, in-place pairs, prismatic axes, fixed pairs): at 5 driver
    values MuJoCo's bodies are linkc's links."""
    from conftest import MODELS

    import linkc

    lk = linkc.compile_file(MODELS / f"{name}.yaml")
    model, data = _load(export(MODELS / f"{name}.yaml", tmp_path / f"{name}.xml"))
    scale = scale_of(lk)
    for pose in driver_poses(lk):
        _set_pose(model, data, pose.variables, scale)
        for i, link in enumerate(lk.links):
            if link == lk.ground:
                continue
            expected = scaled(pose.links[i], scale)
            body = model.body(link).id
            assert np.abs(data.xpos[body] - expected[:3, 3]).max() < 1e-9, link
            assert np.abs(data.xmat[body].reshape(3, 3) - expected[:3, :3]).max() < 1e-9


def test_placeholder_inertia_is_the_bounding_box_at_density_1(exported):
    """The crank-slider's Slider is one 8 x 8 x 1 box (no units: the model's numbers):
    mass 64, the solid box's moments; the cardan shaft states mm, so its masses are in
    metres cubed (link1's bounding box, from linkc's own shapes, in m^3, at least 5 % of
    the length scale thick)."""
    from linkc.geometry import build_shapes

    root = ET.parse(exported["crank_slider"]).getroot()
    slider = next(b for b in root.iter("body") if b.get("name") == "Slider")
    inertial = slider.find("inertial")
    assert float(inertial.get("mass")) == pytest.approx(64.0)
    assert [float(v) for v in inertial.get("diaginertia").split()] == pytest.approx(
        [64 / 12 * (64 + 1), 64 / 12 * (64 + 1), 64 / 12 * (64 + 64)])
    assert [float(v) for v in inertial.get("pos").split()] == pytest.approx([2, 0, -0.3])
    root = ET.parse(exported["cardan_shaft"]).getroot()
    link1 = next(b for b in root.iter("body") if b.get("name") == "link1")
    mass = float(link1.find("inertial").get("mass"))
    lk = linkage("cardan_shaft")
    shapes = build_shapes(lk.geometry["link1"], lk.expression_values())
    points = np.vstack([np.asarray(s.mesh.vertices) for s in shapes])
    thinnest = 0.05 * lk.length_scale  # the documented floor: 5 % of the length scale
    size = np.maximum(np.ptp(points, axis=0), thinnest) * 1e-3
    assert size[0] > np.ptp(points[:, 0]) * 1e-3  # the shaft is thinner than the floor
    assert mass == pytest.approx(np.prod(size), rel=1e-9)
    assert mass < 1e-3

"""MJCF import checked by MuJoCo: a fresh MJCF tree (degrees, every orientation form,
default classes, a body with two joints, a slide with a ref) imports with MuJoCo's body
poses at 20 random configurations; every loop model exported to MJCF imports back with the
same mobility and loops, closed where MuJoCo closes them; the round trip import -> export
-> import; located errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import run_cli
from robot_clients import requires_mujoco
from robot_helpers import LOOPS, driver_poses, export, linkage
from test_import_urdf import _matrices

FRESH_MJCF = """\
<mujoco model="fresh tree">
  <compiler angle="degree" eulerseq="zyx"/>
  <default>
    <joint damping="0.1"/>
    <default class="arm"><joint axis="0 1 0" range="-90 120"/>
      <geom type="capsule" size="0.02" rgba="0.9 0.4 0.1 1"/></default>
  </default>
  <worldbody>
    <geom type="box" size="0.2 0.2 0.02"/>
    <body name="base" pos="0.1 0 0.05" euler="30 10 -20">
      <joint name="yaw" type="hinge" axis="0 0 1" ref="15"/>
      <geom type="cylinder" size="0.05 0.03" rgba="0.2 0.2 0.8 0.5"/>
      <body name="upper" pos="0 0 0.1" axisangle="1 1 0 40" childclass="arm">
        <joint name="shoulder" pos="0 0 0.02"/>
        <joint name="twist" axis="0.3 0.4 0.5" range="-30 30"/>
        <geom fromto="0 0 0 0 0 0.3"/>
        <body name="fore" pos="0 0 0.3" xyaxes="0 1 0 -1 0 1">
          <joint name="elbow" pos="0.01 0 0"/>
          <geom type="box" size="0.01 0.02 0.1" pos="0 0 0.1"/>
          <body name="carriage" zaxis="1 0 1" pos="0.02 0.01 0.2">
            <joint name="extend" type="slide" axis="0 0 1" ref="0.05" range="0 0.1"/>
            <geom type="sphere" size="0.03"/>
            <body name="tool" quat="0.9 0.1 -0.3 0.2" pos="0 0 0.05"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _fresh(tmp_path):
    path = tmp_path / "fresh.xml"
    path.write_text(FRESH_MJCF)
    return path


def _import(source, out):
    result = run_cli(["import", source, "-o", out])
    assert result.exit_code == 0, result.stderr
    return out


def _qpos_of(model, values):
    import mujoco

    from linkc.interop.document import variable_name

    qpos = model.qpos0.copy()
    for j in range(model.njnt):
        qpos[model.jnt_qposadr[j]] = values[variable_name(model.joint(j).name, set())]
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return data


@requires_mujoco
def test_fresh_mjcf_tree_matches_mujoco(tmp_path):
    import mujoco
    import yaml

    from linkc.compiler.model import State

    source = _fresh(tmp_path)
    out = _import(source, tmp_path / "fresh.yaml")
    assert run_cli(["check", out]).exit_code == 0
    doc = yaml.safe_load(out.read_text())
    assert doc["workbench"] == "world"
    assert doc["drive"] == {"yaw": pytest.approx(np.radians(15)), "extend": 0.05}
    pairs = {p["name"]: p for p in doc["pairs"]}
    assert pairs["shoulder"]["upper"] == {"link": "upper__shoulder", "marker": [
        {"translate": [0, 0, 0.02]}, {"rotate": {"axis": "x", "angle": -np.pi / 2}}]}
    assert pairs["twist"]["limits"] == {"twist": pytest.approx(np.radians([-30, 30]))}
    assert pairs["tool_fixed"]["type"] == "fixed"
    assert [i.get("opacity") for i in doc["geometry"]["base"]] == [0.5]
    assert len(doc["geometry"]["upper"]) == 3  # a capsule: a cylinder and two spheres
    import linkc

    lk = linkc.compile_file(out)
    model = mujoco.MjModel.from_xml_path(str(source))
    rng = np.random.default_rng(3)
    for _ in range(20):
        values = {}
        for j in range(model.njnt):
            lo, hi = model.jnt_range[j] if model.jnt_limited[j] else (-np.pi, np.pi)
            values[model.joint(j).name] = float(rng.uniform(lo, hi))
        data = _qpos_of(model, values)
        ours = lk.link_transforms(State(np.array([values[c] for c in lk.coordinates]),
                                        lk.reference.p))
        for b in range(1, model.nbody):
            t = ours[lk.link_index[model.body(b).name]]
            assert np.abs(t[:3, 3] - data.xpos[b]).max() < 1e-9
            assert np.abs(t[:3, :3] - data.xmat[b].reshape(3, 3)).max() < 1e-9


@requires_mujoco
@pytest.mark.parametrize("name", sorted(set(LOOPS) - {"v_engine"}))
def test_exported_loops_import_back(tmp_path, name):
    """Every loop model, exported to MJCF and imported back: as many freedoms and loops,
    and at the imported model's own poses MuJoCo's equalities close and its bodies are
    the imported links. (Not the V-engine: its four cranks share one variable, coupled in
    MJCF by joint equalities, and one model file cannot share a variable between pairs,
    so the import warns and leaves the couplings out.)"""
    import mujoco

    import linkc

    xml = export(LOOPS[name], tmp_path / f"{name}.xml")
    back = linkc.compile_file(_import(xml, tmp_path / f"{name}.yaml"))
    original = linkage(name)
    assert back.mobility == original.mobility
    assert len(back.loops) == len(original.loops)
    model = mujoco.MjModel.from_xml_path(str(xml))
    for pose in driver_poses(back, 3):
        data = _qpos_of(model, pose.variables)
        rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert np.abs(data.efc_pos[: data.nefc][rows]).max() < 1e-9
        for b in range(1, model.nbody):
            t = pose.links[back.link_index[model.body(b).name]]
            assert np.abs(t[:3, 3] - data.xpos[b]).max() < 1e-9


@pytest.mark.parametrize("name", ["fresh", "cardan_shaft", "quad", "welded"])
def test_mjcf_import_export_import_gives_the_same_model(tmp_path, name):
    import yaml

    source = _fresh(tmp_path) if name == "fresh" else export(LOOPS[name],
                                                              tmp_path / f"{name}.xml")
    first = _import(source, tmp_path / "a.yaml")
    again = export(first, tmp_path / "again.xml")
    second = _import(again, tmp_path / "b.yaml")
    a, b = yaml.safe_load(first.read_text()), yaml.safe_load(second.read_text())
    assert _matrices(a) == _matrices(b)


BAD = {
    "free joint": ('<mujoco><worldbody><body name="b"><freejoint/></body></worldbody>'
                   "</mujoco>", "1:35", "free joint"),
    "include": ('<mujoco>\n  <include file="other.xml"/><worldbody/></mujoco>', "2:3",
                "<include>"),
    "unknown class": ('<mujoco><worldbody><body name="b">\n<joint class="nope"/></body>'
                      "</worldbody></mujoco>", "2:1", "no default class 'nope'"),
    "missing site": ('<mujoco><worldbody><body name="b"><joint/></body></worldbody>\n'
                     '<equality><connect site1="x" site2="y"/></equality></mujoco>', "2:11",
                     "no site named 'x'"),
    "malformed number": ('<mujoco><worldbody>\n  <body name="b" pos="0 0 one"><joint/>'
                         "</body></worldbody></mujoco>", "2:3", "expected 3 numbers"),
    "doctype": ('<?xml version="1.0"?>\n<!DOCTYPE m [<!ENTITY e "x">]>\n<mujoco/>', "2:1",
                "document type declarations"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_mjcf_is_a_located_error_and_writes_nothing(tmp_path, case):
    text, where, message = BAD[case]
    source = tmp_path / "bad.xml"
    source.write_text(text)
    result = run_cli(["import", source, "-o", tmp_path / "out.yaml"])
    assert result.exit_code == 1, result.stderr
    assert f"{source}:{where}" in result.stderr and message in result.stderr, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.xml"]

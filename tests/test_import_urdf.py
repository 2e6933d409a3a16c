"""URDF import: the serial arms of example-robot-data import, pass linkc check and give
Pinocchio's forward kinematics (every link, 20 random configurations); a fresh URDF with
other axes, names, a prismatic and fixed joints and package:// meshes; the round trip
import -> export -> import; located errors for bad input, nothing written on failure."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from robot_clients import pinocchio, requires_pinocchio, requires_robot_data, robot_data

#: the serial arms of example-robot-data (path below its robots/ folder)
ARMS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "so100": "so_arm_description/urdf/so100.urdf",
    "z1": "z1_description/urdf/z1.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
}


def _import(source: Path, out: Path):
    result = run_cli(["import", source, "-o", out])
    assert result.exit_code == 0, result.stderr
    return result


def _compile(path: Path):
    import linkc

    return linkc.compile_file(path)


def _random_configs(lk, count: int, seed: int) -> list[dict[str, float]]:
    """Joint values inside the limits (continuous joints in -pi..pi)."""
    rng = np.random.default_rng(seed)
    limits = {v: lim for p in lk.pairs for v, lim in p.limits.items()}
    out = []
    for _ in range(count):
        values = {}
        for v in lk.variables:
            lo, hi = limits.get(v, (-np.pi, np.pi))
            values[v] = float(rng.uniform(max(lo, -2 * np.pi), min(hi, 2 * np.pi)))
        out.append(values)
    return out


def _links_at(lk, values: dict[str, float]) -> np.ndarray:
    from linkc.compiler.model import State

    x = np.array([values[c] for c in lk.coordinates])
    return lk.link_transforms(State(x, lk.reference.p))


@requires_robot_data
@requires_pinocchio
@pytest.mark.parametrize("arm", sorted(ARMS))
def test_arm_imports_and_matches_pinocchio(tmp_path, arm):
    source = robot_data() / ARMS[arm]
    out = tmp_path / f"{arm}.yaml"
    _import(source, out)
    check = run_cli(["check", out])
    assert check.exit_code == 0, check.stdout + check.stderr
    lk = _compile(out)
    assert not lk.loops and lk.mobility == len(lk.variables)
    configs = _random_configs(lk, 20, seed=len(arm))
    links = [n for n in lk.links if n != lk.ground]
    answer = pinocchio({"file": str(source), "format": "urdf", "configs": configs,
                        "frames": links})
    assert sorted(answer["joints"]) == sorted(lk.variables)
    for values, frames in zip(configs, answer["placements"], strict=True):
        ours = _links_at(lk, values)
        for name in links:
            assert np.abs(ours[lk.link_index[name]] - np.array(frames[name])).max() < 1e-9, \
                (arm, name)


@requires_robot_data
def test_imported_ur5_gets_closed_form_ik_with_8_branches(tmp_path):
    import json

    out = tmp_path / "ur5.yaml"
    _import(robot_data() / ARMS["ur5"], out)
    result = run_cli(["ik", out, "--end", "wrist_3_link", "--base", "base_link", "--json"])
    assert result.exit_code == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer["solved"] and len(answer["branches"]) == 8
    assert all(b["verified"] for b in answer["branches"])
    assert answer["verification"]["ok"]


# ----------------------------------------------------------------------------- fresh URDF
FRESH_URDF = """\
<?xml version="1.0"?>
<robot name="fresh arm">
  <material name="teal"><color rgba="0 0.5 0.5 1"/></material>
  <link name="plinth">
    <visual><geometry><box size="0.3 0.3 0.05"/></geometry><material name="teal"/></visual>
  </link>
  <link name="tower/1">
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
      <geometry><mesh filename="package://freshbot/meshes/tower.stl" scale="1 1 2"/></geometry>
      <material name="glass"><color rgba="0.2 0.3 0.9 0.5"/></material>
    </visual>
  </link>
  <link name="arm"><visual><geometry><cylinder radius="0.02" length="0.4"/></geometry>
  </visual></link>
  <link name="slider"><visual><geometry><sphere radius="0.03"/></geometry></visual></link>
  <link name="tool"/>
  <joint name="yaw-joint" type="continuous">
    <parent link="plinth"/><child link="tower/1"/>
    <origin xyz="0.01 -0.02 0.05" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <joint name="pitch" type="revolute">
    <parent link="tower/1"/><child link="arm"/>
    <origin xyz="0 0.05 0.3" rpy="1.5707963267948966 0 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-1.2" upper="2.0" effort="10" velocity="1"/>
  </joint>
  <joint name="reach" type="prismatic">
    <parent link="arm"/><child link="slider"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.05" upper="0.3" effort="10" velocity="1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="slider"/><child link="tool"/>
    <origin xyz="0.01 0 0.04" rpy="0 1.0 0"/>
  </joint>
</robot>
"""


def _fresh(tmp_path: Path) -> Path:
    """The fresh URDF in a ROS-like package tree: freshbot/urdf/fresh.urdf and
    freshbot/meshes/tower.stl (package:// resolved by walking up)."""
    import trimesh

    pkg = tmp_path / "src" / "freshbot"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    trimesh.creation.box((0.05, 0.05, 0.2)).export(pkg / "meshes" / "tower.stl")
    path = pkg / "urdf" / "fresh.urdf"
    path.write_text(FRESH_URDF)
    return path


@requires_pinocchio
def test_fresh_urdf_imports_with_its_frames(tmp_path):
    import yaml

    source = _fresh(tmp_path)
    out = tmp_path / "model" / "fresh.yaml"
    out.parent.mkdir()
    result = _import(source, out)
    assert "tower/1" in result.stderr and "'tower_1'" in result.stderr  # renamed, warned
    doc = yaml.safe_load(out.read_text())
    assert doc["workbench"] == "plinth" and doc["units"] == {"length": "m"}
    pairs = {p["name"]: p for p in doc["pairs"]}
    assert pairs["yaw_joint"]["variables"] == ["yaw_joint"]
    assert pairs["pitch"]["limits"] == {"pitch": [-1.2, 2]}
    assert pairs["reach"]["type"] == "translational"
    assert pairs["flange"]["type"] == "fixed" and "variables" not in pairs["flange"]
    assert doc["drive"] == {"reach": 0.175}  # 0 is outside the slider's limits
    tower = doc["geometry"]["tower_1"][0]
    assert tower["mesh"] == "fresh_tower.stl" and (out.parent / "fresh_tower.stl").is_file()
    assert tower["scale"] == [1, 1, 2] and tower["opacity"] == 0.5
    assert doc["geometry"]["plinth"][0]["color"] == [0, 0.5, 0.5]
    lk = _compile(out)
    names = {"yaw_joint": "yaw-joint", "pitch": "pitch", "reach": "reach"}
    configs = _random_configs(lk, 20, seed=7)
    links = {"tower_1": "tower/1", "arm": "arm", "slider": "slider", "tool": "tool"}
    answer = pinocchio({"file": str(source), "format": "urdf", "frames": list(links.values()),
                        "configs": [{names[k]: v for k, v in c.items()} for c in configs]})
    for values, frames in zip(configs, answer["placements"], strict=True):
        ours = _links_at(lk, values)
        for ours_name, theirs in links.items():
            assert np.abs(ours[lk.link_index[ours_name]] - np.array(frames[theirs])).max() \
                < 1e-12


# ----------------------------------------------------------------------------- round trip
class Approx:
    """A transform that equals another within 1e-9."""

    def __init__(self, m):
        self.m = np.asarray(m)

    def __eq__(self, other):
        return isinstance(other, Approx) and np.allclose(self.m, other.m, atol=1e-9, rtol=0)

    def __repr__(self):
        return repr(self.m.round(9).tolist())


def _matrices(doc: dict) -> dict:
    """The document with every transform as its numbers (so that equal frames written in
    other words compare equal) and mesh file names reduced to their STL content."""
    from linkc.expr import parse_expression
    from linkc.geometry.numbers import evaluate_transform

    def transform(spec):
        def parsed(v):
            if isinstance(v, dict):
                return {k: parsed(x) if k != "axis" or not isinstance(x, str) else x
                        for k, x in v.items()}
            if isinstance(v, list):
                return [parsed(x) for x in v]
            return parse_expression(str(v)) if isinstance(v, str) else v
        return Approx(evaluate_transform(parsed(spec), {}, None))

    out = {k: v for k, v in doc.items() if k not in ("pairs", "geometry")}
    out["pairs"] = []
    for p in doc["pairs"]:
        q = dict(p)
        for side in ("lower", "upper"):
            end = q[side] if isinstance(q[side], dict) else {"link": q[side]}
            q[side] = (end["link"], transform(end.get("marker", [])))
        out["pairs"].append(q)
    out["geometry"] = {
        link: [{k: (transform(v) if k == "transform" else "mesh" if k == "mesh" else v)
                for k, v in item.items()} for item in items]
        for link, items in doc.get("geometry", {}).items()}
    return out


@pytest.mark.parametrize("arm", ["ur5", "panda", "so100", "fresh"])
def test_import_export_import_gives_the_same_model(tmp_path, arm):
    import yaml

    if arm == "fresh":
        source = _fresh(tmp_path)
    else:
        if robot_data() is None:
            pytest.skip("example-robot-data (PyPI) not found")
        source = robot_data() / ARMS[arm]
    first = tmp_path / "a" / f"{arm}.yaml"
    first.parent.mkdir()
    _import(source, first)
    exported = tmp_path / "b" / f"{arm}.urdf"
    exported.parent.mkdir()
    assert run_cli(["export", first, "-o", exported]).exit_code == 0
    second = tmp_path / "c" / f"{arm}.yaml"
    second.parent.mkdir()
    _import(exported, second)
    a, b = yaml.safe_load(first.read_text()), yaml.safe_load(second.read_text())
    assert _matrices(a) == _matrices(b)
    for link, items in a.get("geometry", {}).items():  # the meshes: the same triangles
        for x, y in zip(items, b["geometry"][link], strict=True):
            if "mesh" in x:
                import trimesh

                m1 = trimesh.load(first.parent / x["mesh"], force="mesh", process=False)
                m2 = trimesh.load(second.parent / y["mesh"], force="mesh", process=False)
                assert np.allclose(m1.vertices[m1.faces], m2.vertices[m2.faces], atol=1e-7)


# ----------------------------------------------------------------------------- bad input
BAD = {
    "cycle": ("""<robot name="r"><link name="a"/><link name="b"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>""",
              "2:1", "cycle"),
    "missing parent": ("""<robot name="r"><link name="a"/><link name="b"/>
<joint name="j1" type="fixed">
  <parent link="nowhere"/><child link="b"/></joint></robot>""", "3:3", "no link named"),
    "unknown type": ("""<robot name="r"><link name="a"/><link name="b"/>
<joint name="j1" type="hinge"><parent link="a"/><child link="b"/></joint></robot>""",
                     "2:1", "unknown joint type 'hinge'"),
    "floating": ("""<robot name="r"><link name="a"/><link name="b"/>
<joint name="j1" type="floating"><parent link="a"/><child link="b"/></joint></robot>""",
                 "2:1", "floating joint"),
    "malformed number": ("""<robot name="r"><link name="a"/><link name="b"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/>
    <origin xyz="0 0.1 zero"/></joint></robot>""", "3:5", "expected 3 numbers"),
    "mesh path": ("""<robot name="r"><link name="a"><visual><geometry>
    <mesh filename="package://nopkg/m.stl"/></geometry></visual></link><link name="b"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint></robot>""",
                  "2:5", "package 'nopkg' not found"),
    "entity bomb": ("""<?xml version="1.0"?>
<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;">]>
<robot name="&lol2;"/>""", "2:1", "document type declarations"),
    "not xml": ("<robot name='r'><link name='a'></robot>", "1:", "not well-formed"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_urdf_is_a_located_error_and_writes_nothing(tmp_path, case):
    text, where, message = BAD[case]
    source = tmp_path / "bad.urdf"
    source.write_text(textwrap.dedent(text))
    out = tmp_path / "out.yaml"
    result = run_cli(["import", source, "-o", out])
    assert result.exit_code == 1, result.stderr
    assert f"{source}:{where}" in result.stderr and message in result.stderr, result.stderr
    assert "Traceback" not in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.urdf"]

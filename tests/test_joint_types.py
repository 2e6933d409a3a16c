"""The joint-type registry (linkc.joint_types): the built-in records, and a joint type added
by a test-only registry entry (helical, ``Rz(q) Tz(pitch*q)``) that compiles, poses, moves,
differentiates and exports without any other module knowing about it.

Expected values are computed here by hand (numpy rotations and translations written in this
file), never by the code under test.
"""

from __future__ import annotations

import json
import math
import re
import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from linkc import joint_types
from linkc.api import compile_file
from linkc.compiler.joints import joint_values_from_transform
from linkc.errors import CompileError, SchemaError, SemanticError
from linkc.joint_types import JointType, Motion, UnknownJointTypeError
from linkc.numeric import rates as R
from linkc.numeric.pose import solve_pose
from linkc.schema import json_schema, json_schema_text

PITCH = 0.25  # cm of advance per radian of turn
ALPHA, RADIUS = 0.7, 2.0
SCHEMA_FILE = Path(__file__).resolve().parent.parent / "schemas" / "linkc-1.schema.json"


# ----------------------------------------------------------------------------- by hand
def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def screw(q: float) -> np.ndarray:
    """The helical joint by hand: a turn q about z and an advance PITCH*q along it."""
    return rz(q) @ trans(0, 0, PITCH * q)


# ----------------------------------------------------------------------------- fixture
def helical_type() -> JointType:
    return JointType(
        name="helical",
        freedoms=("R",),
        motions=((0, Motion("R", 2)), (0, Motion("T", 2, PITCH))),
        generated=None,  # no closure rows: a helical pair can only be a tree pair
        values=lambda e: [e[..., 2, 3] / PITCH],  # the advance fixes q (no 2 pi ambiguity)
        aliases=("screw",),
    )


@pytest.fixture
def helical():
    joint = joint_types.register(helical_type())
    try:
        yield joint
    finally:
        joint_types.unregister("helical")


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


CHAIN = """\
linkc: 1
name: ScrewChain
units: {length: cm}
parameters: {h: 2, r: 3}
pairs:
  - type: helical
    name: Screw
    variables: [q]
    lower: {link: Workbench, marker: {translate: [1, 2, 0]}}
    upper: nut
  - type: rotational
    name: Hinge
    variables: [phi]
    lower: {link: nut, marker: [{translate: [r, 0, h]}, {rotate: {axis: x, angle: 90deg}}]}
    upper: arm
drive: {q: 1.3, phi: 0.4}
motions:
  turn:
    keyframes: [{q: 0}, {q: 6}]
    resolution: 6
"""


def chain_frames(q: float, phi: float) -> dict[str, np.ndarray]:
    nut = trans(1, 2, 0) @ screw(q)
    return {"nut": nut, "arm": nut @ trans(3, 0, 2) @ rx(math.pi / 2) @ rz(phi)}


def sphere_model(backward: bool) -> str:
    """A screw turned by a crank (theta), its nut carrying a ball that runs in a socket on
    a vertical slide (w); the spherical pair closes the loop. ``backward``: the helical
    pair is given nut -> screw, so the tree traverses it upper to lower."""
    ends = "lower: nut\n    upper: screw" if backward else "lower: screw\n    upper: nut"
    return f"""\
linkc: 1
name: ScrewSphere
parameters: {{r: {RADIUS}, alpha: {ALPHA}}}
pairs:
  - type: rotational
    variables: [theta]
    lower: Workbench
    upper: screw
  - type: screw
    variables: [q]
    {ends}
  - type: translational
    variables: [w]
    lower: {{link: Workbench, marker: {{translate: ["r*cos(alpha)", "r*sin(alpha)", 0]}}}}
    upper: carriage
  - type: spherical
    name: Ball
    variables: [a, b, c]
    lower: {{link: nut, marker: {{translate: [r, 0, 0]}}}}
    upper: {{link: carriage, marker: {{rotate: {{axis: x, angle: 0.5}}}}}}
    loop_variables: [q, w]
drive: {{theta: 0.2, q: {-0.4 if backward else 0.4}, w: 0.1}}
"""


def sphere_expected(theta: float, backward: bool) -> dict[str, float | np.ndarray]:
    """The closed loop by hand: the ball centre (r, 0, 0) of the nut turns to angle alpha.
    Forward: nut = Rz(theta) screw(q), so theta + q = alpha and w = PITCH q. Backward:
    nut = Rz(theta) inv(screw(q)), so theta - q = alpha and w = -PITCH q."""
    q = theta - ALPHA if backward else ALPHA - theta
    nut = rz(theta) @ (np.linalg.inv(screw(q)) if backward else screw(q))
    return {"q": q, "w": (-PITCH if backward else PITCH) * q, "nut": nut}


# ----------------------------------------------------------------------------- records
def _joint_by_hand(joint: JointType, q: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    for k, motion in joint.motions:
        v = motion.coefficient * q[k]
        if motion.kind == "T":
            step = np.eye(4)
            step[motion.axis, 3] = v
        else:
            step = {2: rz, 0: rx}[motion.axis](v)
        m = m @ step
    return m


@pytest.mark.parametrize("joint", joint_types.BUILTIN_TYPES, ids=lambda j: j.name)
def test_builtin_records_are_consistent(joint: JointType) -> None:
    """At E = J(q) every closure row holds and is no spurious root, the values recover q,
    and the record's numeric and symbolic transforms are J(q) as composed by hand."""
    import sympy

    rng = np.random.default_rng(3)
    for _ in range(5):
        # angles inside the principal ranges of the values (spherical b in (0, pi))
        q = np.array([rng.uniform(0.2, 2.8) if k == "R" else rng.uniform(-3, 3)
                      for k in joint.freedoms])
        e = _joint_by_hand(joint, q)
        assert len(joint.generated) == 6 - len(joint.freedoms)
        for eq in joint.full:
            assert e[eq.i, eq.j] == pytest.approx(eq.target, abs=1e-12), eq
        assert not joint.is_spurious(e[None])[0]
        assert joint.values_from_transform(e[None])[0] == pytest.approx(q, abs=1e-12)
        numeric = np.eye(4)[None]
        for k, motion in joint.motions:
            numeric = numeric @ joint_types.numeric_motion(motion, np.array([q[k]]))
        assert numeric[0] == pytest.approx(e, abs=1e-12)
        symbolic = np.array(joint.transform([sympy.Float(v) for v in q]).evalf(), dtype=float)
        assert symbolic == pytest.approx(e, abs=1e-12)
    if joint.exclusions:  # a half turn about x flips the z-axis: a spurious root
        assert joint.is_spurious((e @ rx(math.pi))[None])[0]


def test_builtin_facts_the_schema_and_resolver_use() -> None:
    assert joint_types.names() == (
        "rotational", "translational", "universal", "planar", "cylindrical", "spherical",
        "fixed", "revolute", "prismatic")
    assert joint_types.get("revolute").name == "rotational"
    assert joint_types.alias_note() == "revolute = rotational, prismatic = translational"
    assert joint_types.dh_types() == ("rotational", "translational")
    assert joint_types.get("rotational").dh_parameter == "theta"
    assert joint_types.get("prismatic").dh_parameter == "d"
    assert joint_types.get("cylindrical").dh_parameter is None
    assert {j.name: j.dof for j in joint_types.registered()} == {
        "rotational": (1, 0), "translational": (0, 1), "universal": (2, 0), "planar": (1, 2),
        "cylindrical": (1, 1), "spherical": (3, 0), "fixed": (0, 0)}


def test_an_unknown_type_is_an_error_never_an_empty_list() -> None:
    with pytest.raises(UnknownJointTypeError, match="unknown joint type 'hinge'"):
        joint_values_from_transform("hinge", np.eye(4)[None])
    with pytest.raises(UnknownJointTypeError):
        joint_types.get("helical")
    with pytest.raises(UnknownJointTypeError):
        joint_types.unregister("helical")
    assert joint_values_from_transform("fixed", np.eye(4)[None]).shape == (1, 0)


def test_registration_is_checked() -> None:
    with pytest.raises(ValueError, match="already taken: revolute"):
        joint_types.register(JointType("hinge", ("R",), ((0, Motion("R", 2)),), None,
                                       aliases=("revolute",)))
    with pytest.raises(ValueError, match="cannot be unregistered"):
        joint_types.unregister("rotational")
    with pytest.raises(ValueError, match="1 freedoms need 5 generated closure rows"):
        JointType("hinge", ("R",), ((0, Motion("R", 2)),), (), values=lambda e: [])
    with pytest.raises(ValueError, match="every freedom must drive"):
        JointType("hinge", ("R", "T"), ((0, Motion("R", 2)),), None)
    assert "hinge" not in joint_types.names()


# ----------------------------------------------------------------------------- helical
def test_helical_serial_chain_poses_like_the_hand_computation(tmp_path, helical) -> None:
    lk = compile_file(write(tmp_path, "chain", CHAIN))
    assert lk.coordinates == ("q", "phi") and lk.coordinate_kinds == ("R", "R")
    assert lk.mobility == 2 and not lk.loops
    for q, phi in ((1.3, 0.4), (2.0, -0.5), (-7.5, 3.0), (12.0, 0.0)):
        pose = solve_pose(lk, {"q": q, "phi": phi})
        want = chain_frames(q, phi)
        for link in ("nut", "arm"):
            got = pose.links[lk.link_index[link]]
            assert got == pytest.approx(want[link], abs=1e-12), (link, q, phi)
            # the generic kernel agrees with the generated straight-line code
            t, _ = lk.kernel.forward(pose.state.x[None], pose.state.p)
            assert t[0, lk.link_index[link]] == pytest.approx(want[link], abs=1e-12)
        assert pose.variables == pytest.approx({"q": q, "phi": phi})


def test_helical_in_a_loop_closed_by_a_spherical_pair(tmp_path, helical) -> None:
    for backward in (False, True):
        lk = compile_file(write(tmp_path, f"sphere{backward}", sphere_model(backward)))
        assert lk.mobility == 1 and lk.driving_variables == ("theta",)
        assert lk.loops[0].loop_variables == ("q", "w")
        assert len(lk.loops[0].selected) == 2  # the ball stays on the socket's circle
        for theta in (0.2, 1.1, -1.5, 2.6):
            pose = solve_pose(lk, {"theta": theta})
            want = sphere_expected(theta, backward)
            assert pose.variables["q"] == pytest.approx(want["q"], abs=1e-10)
            assert pose.variables["w"] == pytest.approx(want["w"], abs=1e-10)
            # the ball's own angles: the carriage's tilt, whatever the crank does
            assert [pose.variables[v] for v in "abc"] == pytest.approx([-ALPHA, 0.5, 0.0],
                                                                       abs=1e-10)
            assert pose.links[lk.link_index["nut"]] == pytest.approx(want["nut"], abs=1e-10)
            assert pose.residual < 1e-12


def _fd_jacobian(fn, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for k in range(x.shape[1]):
        d = np.zeros_like(x)
        d[:, k] = h
        cols.append((fn(x + d) - fn(x - d)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_helical_jacobians_match_finite_differences(tmp_path, helical) -> None:
    """The twist Jacobian with motion coefficients, in the generated code and in the generic
    kernel, against central differences of the residual at open (unclosed) poses."""
    rng = np.random.default_rng(11)
    for backward in (False, True):
        lk = compile_file(write(tmp_path, f"jac{backward}", sphere_model(backward)))
        p = lk.reference.p
        x = rng.uniform(-2, 2, (4, lk.n_tree))
        system = lk.system(p)
        f, jac = system(x)
        assert jac == pytest.approx(_fd_jacobian(lambda y, fn=system: fn(y)[0], x), abs=1e-8)
        rows = [list(r) for r in lk.rows]
        _, kjac, _ = lk.kernel.closure(x, p, rows)
        assert kjac == pytest.approx(jac, abs=1e-12)
        assert lk.kernel.closure(x, p, rows, jacobian=False)[0] == pytest.approx(f, abs=1e-12)


def test_helical_rates_from_the_jets(tmp_path, helical) -> None:
    """Crank rate 1: the nut must not turn (q' = -1 forward) and rises at -PITCH per second."""
    for backward in (False, True):
        lk = compile_file(write(tmp_path, f"rates{backward}", sphere_model(backward)))
        pose = solve_pose(lk, {"theta": 0.9})
        kin = R.analyse(lk, [pose.state], 3)
        dq = 1.0 if backward else -1.0
        assert kin.variables["q"][1:, 0] == pytest.approx([dq, 0, 0], abs=1e-10)
        w_rate = -PITCH * dq if backward else PITCH * dq
        assert kin.variables["w"][1:, 0] == pytest.approx([w_rate, 0, 0], abs=1e-10)
        for v in "abc":
            assert kin.variables[v][1:, 0] == pytest.approx([0, 0, 0], abs=1e-10)
        nut = kin.link("nut")
        assert nut.angular[0, 0] == pytest.approx([0, 0, 0], abs=1e-10)
        assert nut.linear[0, 0] == pytest.approx([0, 0, w_rate], abs=1e-10)
        assert nut.linear[1, 0] == pytest.approx([0, 0, 0], abs=1e-10)
        assert kin.link("screw").angular[0, 0] == pytest.approx([0, 0, 1], abs=1e-12)


def test_helical_symbolic_equations_vanish_at_the_solved_pose(tmp_path, helical) -> None:
    from linkc.expr import symbol

    lk = compile_file(write(tmp_path, "sym", sphere_model(False)))
    pose = solve_pose(lk, {"theta": 1.1})
    values = {symbol(k): v for k, v in lk.expression_values(pose.state).items()}
    for eq in lk.symbolic.equations(0):
        assert abs(float(eq.xreplace(values))) < 1e-12
    res = run_cli(["compile", write(tmp_path, "sym", sphere_model(False))])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert [p["type"] for p in doc["pairs"]][1:] == ["rotational", "helical", "translational",
                                                     "spherical"]
    assert doc["pairs"][2]["name"] == "HelicalJoint-2"


def _vrml_frame(text: str, link: str) -> np.ndarray:
    m = re.search(rf"DEF {link} Transform {{\n  translation (\S+) (\S+) (\S+)\n"
                  rf"  rotation (\S+) (\S+) (\S+) (\S+)", text)
    assert m, link
    t = np.array([float(v) for v in m.groups()[:3]])
    axis, angle = np.array([float(v) for v in m.groups()[3:6]]), float(m.group(7))
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    out[:3, 3] = t
    return out


def _glb_nodes(path: Path) -> dict[str, dict]:
    data = path.read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + length])
    return {n.get("name"): n for n in gltf["nodes"]}


def _quat_matrix(q: list[float]) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_helical_models_export_vrml_and_gltf(tmp_path, helical) -> None:
    chain = write(tmp_path, "chain", CHAIN)
    res = run_cli(["pose", chain, "--set", "q=2", "--set", "phi=-0.5",
                   "--vrml", tmp_path / "chain.wrl", "--gltf", tmp_path / "chain.glb"])
    assert res.exit_code == 0, res.stderr
    want = chain_frames(2.0, -0.5)
    text = (tmp_path / "chain.wrl").read_text()
    nodes = _glb_nodes(tmp_path / "chain.glb")
    for link in ("nut", "arm"):
        assert _vrml_frame(text, link) == pytest.approx(want[link], abs=2e-5)
        node = nodes[link]  # lengths in metres: the model is in cm
        assert np.array(node["translation"]) == pytest.approx(want[link][:3, 3] * 0.01,
                                                              abs=1e-7)
        assert _quat_matrix(node["rotation"]) == pytest.approx(want[link][:3, :3], abs=1e-6)
    # a whole turn of the motion: the nut's position keys rise by PITCH per radian
    res = run_cli(["animate", chain, "--motion", "turn", "--vrml", tmp_path / "turn.wrl",
                   "--gltf", tmp_path / "turn.glb"])
    assert res.exit_code == 0, res.stderr
    keys = re.search(r"DEF nut_Position PositionInterpolator \{.*?keyValue \[(.*?)\]",
                     (tmp_path / "turn.wrl").read_text(), re.S).group(1)
    z = [float(row.split()[2]) for row in keys.split(",")]
    assert z == pytest.approx([PITCH * q for q in range(7)], abs=1e-6)
    assert (tmp_path / "turn.glb").read_bytes()[:4] == b"glTF"
    sphere = write(tmp_path, "sphere", sphere_model(False))
    res = run_cli(["pose", sphere, "--set", "theta=1.1", "--vrml", tmp_path / "sphere.wrl",
                   "--gltf", tmp_path / "sphere.glb"])
    assert res.exit_code == 0, res.stderr
    nut = sphere_expected(1.1, False)["nut"]
    assert _vrml_frame((tmp_path / "sphere.wrl").read_text(), "nut") == pytest.approx(
        nut, abs=2e-5)
    assert np.array(_glb_nodes(tmp_path / "sphere.glb")["nut"]["translation"]) == \
        pytest.approx(nut[:3, 3] * 0.001, abs=1e-7)  # default unit mm


def test_helical_closing_a_loop_is_a_located_error(tmp_path, helical) -> None:
    text = """\
linkc: 1
name: ScrewClosing
pairs:
  - type: rotational
    variables: [theta]
    lower: Workbench
    upper: screw
  - type: translational
    variables: [w]
    lower: Workbench
    upper: nut
  - type: helical
    variables: [q]
    lower: screw
    upper: nut
drive: {theta: 0.3}
"""
    path = write(tmp_path, "closing", text)
    with pytest.raises(CompileError) as info:
        compile_file(path)
    assert "pair 'HelicalJoint-3' closes a loop, but a helical pair has no loop-closure" \
        in info.value.message
    assert (info.value.location.file, info.value.location.line) == (str(path), 12)
    res = run_cli(["compile", path])
    assert res.exit_code == 1 and f"{path}:12:" in res.stderr
    # the same mechanism with the helical pair listed first: the guide closes the loop,
    # holding the nut still, so the screw's turn comes back as an advance w = -PITCH theta
    guide = "  - type: translational\n    variables: [w]\n    lower: Workbench\n    upper: nut\n"
    reordered = text.replace(guide, "").replace("drive:", guide + "drive:")
    lk = compile_file(write(tmp_path, "guided", reordered))
    assert lk.driving_variables == ("theta",) and lk.loops[0].loop_variables == ("q",)
    for theta in (0.3, 2.0, -1.0):
        pose = solve_pose(lk, {"theta": theta})
        assert pose.variables["q"] == pytest.approx(-theta, abs=1e-10)
        assert pose.variables["w"] == pytest.approx(-PITCH * theta, abs=1e-10)
        assert pose.links[lk.link_index["nut"]] == pytest.approx(
            trans(0, 0, -PITCH * theta), abs=1e-10)


def test_helical_has_no_dh_form(tmp_path, helical) -> None:
    text = """\
linkc: 1
name: ScrewDH
pairs:
  - type: helical
    variables: [q]
    lower: Workbench
    upper: nut
    dh: {a: 1}
"""
    with pytest.raises(SemanticError, match="dh takes a rotational or translational pair, "
                                            "not helical"):
        compile_file(write(tmp_path, "dh", text))


def test_schema_follows_the_registry(tmp_path) -> None:
    path = write(tmp_path, "chain", CHAIN)
    with pytest.raises(SchemaError, match="'type' must be one of rotational, translational, "
                                          "universal, planar, cylindrical, spherical, fixed, "
                                          "revolute or prismatic"):
        compile_file(path)
    joint_types.register(helical_type())
    try:
        prop = json_schema()["definitions"]["Pair"]["properties"]["type"]
        assert prop["enum"][-3:] == ["revolute", "prismatic", "screw"]
        assert "helical" in prop["enum"]
        assert prop["description"] == ("Joint type (revolute = rotational, prismatic = "
                                       "translational, screw = helical).")
        assert compile_file(path).pairs[1].type == "helical"
    finally:
        joint_types.unregister("helical")
    assert json_schema_text() == SCHEMA_FILE.read_text(encoding="utf-8")
    with pytest.raises(SchemaError):
        compile_file(path)

"""The four-piston V-engine of manual chapter 4 (models/v_engine.yaml attaching piston.yaml)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import MODELS, compiled, run_cli

OFFSETS = (0.0, 70.0, 140.0, 210.0)  # 0, d, 2d, 3d
PHI = (-45.0, 45.0, -45.0, 45.0)  # In[74], degrees
PHASE = (0.0, 90.0, -90.0, 0.0)  # p1, p1$1, p1$2, p1$3 of In[74], degrees


def rx(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def ry(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def placement(k: int) -> np.ndarray:
    """T_ground_workbench of piston k: translate along the crankshaft, incline about -x by
    phi_k, stand upright (about -y by 90 degrees)."""
    t = np.eye(4)
    t[0, 3] = OFFSETS[k]
    return t @ rx(-math.radians(PHI[k])) @ ry(-math.pi / 2)


def slider_x(crank: float, l1: float = 45.0, l2: float = 100.0, loffs: float = 0.0) -> float:
    """Closed-form crank-slider: the slider origin along the cylinder axis (+sqrt branch)."""
    return l1 * math.cos(crank) + math.sqrt(l2**2 - (loffs - l1 * math.sin(crank)) ** 2)


def test_structure_and_parameters_of_out_73() -> None:
    lk = compiled("v_engine.yaml")
    assert lk.mobility == 1 and len(lk.loops) == 4
    assert lk.driving_variables == ("theta1",)
    assert lk.parameter_names == (
        "d", "l0", "l1", "l2", "loffs", "piston1.p1", "piston2.p1", "piston3.p1", "piston4.p1",
        "phi1", "phi2", "phi3", "phi4")
    values = lk.parameter_values()
    assert [values[f"piston{k}.p1"] for k in range(1, 5)] == pytest.approx(
        [math.radians(a) for a in PHASE], abs=1e-15)
    assert [values[f"phi{k}"] for k in range(1, 5)] == pytest.approx(
        [math.radians(a) for a in PHI], abs=1e-15)
    assert [str(lk.derived[f"piston{k}.phi"]) for k in range(1, 5)] == [
        "phi1", "phi2", "phi3", "phi4"]
    cranks = [p for p in lk.pairs if p.name.endswith(".RotationalJoint-1")]
    assert [(p.name, p.variables) for p in cranks] == [
        (f"piston{k}.RotationalJoint-1", ("theta1",)) for k in range(1, 5)]
    assert [lp.loop_variables for lp in lk.loops] == [
        (f"piston{k}.theta2", f"piston{k}.theta3") for k in range(1, 5)]


def test_placements_offsets_and_inclinations() -> None:
    lk = compiled("v_engine.yaml")
    links = lk.link_transforms(lk.reference)
    for k in range(4):
        got = links[lk.link_index[f"piston{k + 1}.Workbench"]]
        np.testing.assert_allclose(got, placement(k), atol=1e-12)
    # every crank turns about the one crankshaft axis, the global x axis
    for k in range(4):
        np.testing.assert_allclose(links[lk.link_index[f"piston{k + 1}.Crank"]][:3, 2],
                                   [-1, 0, 0], atol=1e-12)


@pytest.mark.parametrize("theta1_deg", [0.0, 37.0, 135.0, 250.0, 310.0])
def test_one_crank_angle_drives_four_crank_sliders(theta1_deg: float) -> None:
    import linkc

    lk = compiled("v_engine.yaml")
    theta1 = math.radians(theta1_deg)
    pose = linkc.solve_pose(lk, {"theta1": theta1})
    # the pose solver's tolerance: 1e-12 relative to the model's length scale (~250 mm)
    assert pose.residual < 1e-12 * lk.length_scale
    for k in range(4):
        x = slider_x(theta1 + math.radians(PHASE[k]))
        assert pose.variables[f"piston{k + 1}.s"] == pytest.approx(x - 15.0, abs=1e-9)
        origin = pose.links[lk.link_index[f"piston{k + 1}.Slider"]][:, 3]
        np.testing.assert_allclose(origin, placement(k) @ [x, 0.0, 0.0, 1.0], atol=1e-9)


def test_cli_compile_reports_the_v_engine() -> None:
    result = run_cli(["compile", MODELS / "v_engine.yaml"])
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["name"] == "V-Engine" and doc["mobility"] == 1 and len(doc["loops"]) == 4
    assert list(doc["parameters"])[5:9] == [f"piston{k}.p1" for k in range(1, 5)]


def test_animates_through_310_degrees_to_vrml_and_gltf(tmp_path) -> None:
    out = [str(tmp_path / n) for n in ("v.wrl", "v.glb", "v.json")]
    result = run_cli(["animate", MODELS / "v_engine.yaml", "--motion", "run", "--vrml", out[0],
                      "--gltf", out[1], "--json", out[2]])
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "v.wrl").read_text().startswith("#VRML V2.0 utf8")
    assert (tmp_path / "v.glb").read_bytes()[:4] == b"glTF"
    frames = json.loads((tmp_path / "v.json").read_text())["frames"]
    assert frames[0]["variables"]["theta1"] == pytest.approx(0.0, abs=1e-12)
    assert frames[-1]["variables"]["theta1"] == pytest.approx(math.radians(310), abs=1e-12)
    for frame in frames:
        theta1 = frame["variables"]["theta1"]
        for k in range(4):
            x = slider_x(theta1 + math.radians(PHASE[k]))
            assert frame["variables"][f"piston{k + 1}.s"] == pytest.approx(x - 15.0, abs=1e-9)

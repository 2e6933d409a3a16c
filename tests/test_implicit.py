"""Implicit derived parameters (``implicit:``, the manual's $DerivedParametersB) on
models/strut_rocker.yaml: a crank-rocker four-bar whose gas strut (anchor S on the frame, pin
P in the middle of the rocker) is described by its extension e and inclination psi, defined
implicitly by ``(P - S) / L0 = (1 + e) (cos psi, sin psi)``.

Every expected number is computed here from the geometry alone: the coupler-rocker pin C as
the intersection of two circles, its velocity by differentiating the two circle equations
by hand, accelerations by central differences of that velocity.
"""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, closed_form, compiled, run_cli

import linkc
from linkc.errors import CompileError, LinkcError
from linkc.numeric.pose import solve_pose

MODEL = MODELS / "strut_rocker.yaml"
A, B, C, D = 40.0, 120.0, 80.0, 100.0  # crank, coupler, rocker, frame
S = np.array([20.0, 110.0])  # strut anchor on the frame
L0 = 90.0  # strut free length


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def geometry(phi: float) -> dict[str, float]:
    """Loop and strut at crank angle ``phi`` (the open branch: C to the left of B -> D),
    with first derivatives with respect to phi (suffix ``_phi``)."""
    pb = A * np.array([math.cos(phi), math.sin(phi)])
    pb_phi = A * np.array([-math.sin(phi), math.cos(phi)])
    pd = np.array([D, 0.0])
    v = pd - pb
    dist = float(np.linalg.norm(v))
    u = v / dist
    along = (B * B - C * C + dist * dist) / (2 * dist)
    pc = pb + along * u + math.sqrt(B * B - along * along) * np.array([-u[1], u[0]])
    # |C - B|^2 = b^2 and |C - D|^2 = c^2, differentiated: (C - B).(C' - B') = 0, (C - D).C' = 0
    pc_phi = np.linalg.solve(np.array([pc - pb, pc - pd]), [float((pc - pb) @ pb_phi), 0.0])
    p = (pc + pd) / 2
    p_phi = pc_phi / 2
    r = p - S
    length = float(np.linalg.norm(r))
    coupler = math.atan2(*(pc - pb)[::-1])
    rocker = math.atan2(*(pd - pc)[::-1])
    return {
        "beta": _wrap(coupler - phi), "gamma": _wrap(rocker - coupler),
        "e": length / L0 - 1.0, "psi": math.atan2(r[1], r[0]),
        "e_phi": float(r @ p_phi) / (length * L0),
        "psi_phi": float(r[0] * p_phi[1] - r[1] * p_phi[0]) / length**2,
    }


def second(name: str, phi: float, h: float = 1e-5) -> float:
    """d^2 name / d phi^2 by central differences of the exact first derivative."""
    return (geometry(phi + h)[f"{name}_phi"] - geometry(phi - h)[f"{name}_phi"]) / (2 * h)


def test_the_implicit_variables_are_coordinates_solved_with_the_loop() -> None:
    lk = compiled("strut_rocker.yaml")
    assert lk.implicit is not None and lk.implicit.variables == ("e", "psi")
    assert lk.driving_variables == ("phi",) and lk.mobility == 1
    assert set(lk.loops[0].loop_variables) == {"beta", "gamma"}
    assert lk.coordinate_kinds[-2:] == ("I", "I")
    doc = json.loads(run_cli(["compile", MODEL]).stdout)
    assert doc["implicit"] == ["e", "psi"]
    # the reference pose (drive: phi = 60deg): e and psi start from 0 and close
    ref = lk.variable_values(lk.reference)
    want = geometry(math.radians(60))
    for name in ("beta", "gamma", "e", "psi"):
        assert ref[name] == pytest.approx(want[name], abs=1e-9), name
    assert (ref["e"], math.degrees(ref["psi"])) == pytest.approx((0.35349, -37.27), abs=5e-3)


@pytest.mark.parametrize("degrees", [0.0, 95.0, 150.0, 200.0, 290.0])
def test_pose_values_match_the_geometry(degrees: float) -> None:
    lk = compiled("strut_rocker.yaml")
    phi = math.radians(degrees)
    pose = solve_pose(lk, {"phi": phi})
    assert pose.residual < 1e-10
    want = geometry(phi)
    for name in ("beta", "gamma", "psi"):
        assert _wrap(pose.variables[name] - want[name]) == pytest.approx(0.0, abs=1e-9), name
    assert pose.variables["e"] == pytest.approx(want["e"], abs=1e-10)
    # the strut pin P in the Ground frame: the rocker's origin is C, its x-axis points to D
    rocker = pose.links[lk.link_index["Rocker"]]
    pin = rocker @ np.array([C / 2, 0.0, 0.0, 1.0])
    polar = L0 * (1 + pose.variables["e"]) * np.array([math.cos(pose.variables["psi"]),
                                                      math.sin(pose.variables["psi"])])
    np.testing.assert_allclose(pin[:2] - S, polar, atol=1e-9)


def test_pose_json_of_the_command_line() -> None:
    result = run_cli(["pose", MODEL, "--set", "phi=150deg", "--json"])
    assert result.exit_code == 0, result.stderr
    got = json.loads(result.stdout)["variables"]
    want = geometry(math.radians(150))
    assert got["e"] == pytest.approx(want["e"], abs=1e-10)
    assert got["psi"] == pytest.approx(want["psi"], abs=1e-10)


@pytest.mark.parametrize(("degrees", "rate"), [(150.0, 2.0), (320.0, -0.5)])
def test_kinematics_rates_of_the_implicit_variables(degrees: float, rate: float) -> None:
    """``linkc kinematics``: e' = de/dphi phi' and, with phi'' = 0, e'' = d2e/dphi2 phi'^2."""
    result = run_cli(["kinematics", MODEL, "--link", "Rocker", "--set", f"phi={degrees}deg",
                      "--rate", f"phi={rate}", "--order", "2", "--json"])
    assert result.exit_code == 0, result.stderr
    (frame,) = json.loads(result.stdout)["frames"]
    phi = math.radians(degrees)
    want = geometry(phi)
    for name in ("e", "psi"):
        assert _wrap(frame["variables"][name] - want[name]) == pytest.approx(0.0, abs=1e-9)
        assert frame["rates"][name] == pytest.approx(want[f"{name}_phi"] * rate, abs=1e-9)
        acc = frame["variable_derivatives"]["2"][name]
        assert acc == pytest.approx(second(name, phi) * rate**2, abs=1e-6)
    assert abs(frame["rates"]["e"]) > 1e-3  # the strut moves: the check is not vacuous


def test_a_whole_crank_turn_stays_on_the_branch(tmp_path: Path) -> None:
    out = tmp_path / "frames.json"
    result = run_cli(["animate", MODEL, "--motion", "crank", "--json", out])
    assert result.exit_code == 0, result.stderr
    frames = json.loads(out.read_text())["frames"]
    assert len(frames) == 37
    extensions = []
    for frame in frames:
        want = geometry(frame["variables"]["phi"])
        assert frame["variables"]["e"] == pytest.approx(want["e"], abs=1e-9)
        assert _wrap(frame["variables"]["psi"] - want["psi"]) == pytest.approx(0.0, abs=1e-9)
        extensions.append(frame["variables"]["e"])
    assert min(extensions) < 0.1 and max(extensions) > 0.4  # the stroke over a turn


def test_no_closed_form_with_implicit_equations() -> None:
    """(``pose --branch`` then solves numerically with a note: tests/test_closed_form.py.)"""

    cf = closed_form("strut_rocker.yaml")
    assert not cf.available and "implicit derived parameters" in cf.reason
    assert cf.document()["fallback"] == "numeric"


def _compile(tmp_path: Path, implicit: str) -> linkc.Linkage:
    path = tmp_path / "m.yaml"
    path.write_text(textwrap.dedent("""\
        linkc: 1
        name: Arm
        parameters: {k: 2}
        implicit:
        {implicit}
        pairs:
          - {type: rotational, variables: [q1], lower: Workbench, upper: l1}
          - type: rotational
            variables: [q2]
            lower: {link: l1, marker: {translate: [1, 0, 0]}}
            upper: l2
        drive: {q1: 0.3, q2: 0.2}
        """).replace("{implicit}", textwrap.indent(implicit, "  ")))
    return linkc.compile_file(path)


def test_an_open_chain_with_an_implicit_angle(tmp_path: Path) -> None:
    """Kepler's equation E - k/4 sin(E) = q1 + q2 has no closed form; the solve and the
    rate dE/dt = (q1' + q2') / (1 - k/4 cos E) are checked against a plain iteration."""
    lk = _compile(tmp_path, "- variables: [E]\n  equations: ['E - k/4*sin(E) = q1 + q2']\n")
    pose = solve_pose(lk, {"q1": 1.1, "q2": 0.6})
    m = 1.7
    e = m
    for _ in range(100):
        e = m + 0.5 * math.sin(e)
    assert pose.variables["E"] == pytest.approx(e, abs=1e-12)
    from linkc.numeric import rates

    kin = rates.analyse(lk, [pose.state], 1)
    assert kin.variables["E"][1, 0] == pytest.approx(2.0 / (1 - 0.5 * math.cos(e)), abs=1e-10)


def test_equations_that_do_not_determine_their_variables(tmp_path: Path) -> None:
    with pytest.raises(CompileError) as err:
        _compile(tmp_path, "- variables: [u, w]\n  equations: ['u = q1', 'u*2 = q1*2']\n")
    assert "the implicit equations do not determine u, w" in err.value.message
    assert (err.value.location.line, err.value.location.column) == (5, 5)


def test_equations_may_not_use_closing_variables(tmp_path: Path) -> None:
    text = MODEL.read_text().replace("(1 + e)*sin(psi)\"", "(1 + e)*sin(psi + delta)\"")
    path = tmp_path / "strut.yaml"
    path.write_text(text)
    with pytest.raises(LinkcError) as err:
        linkc.compile_file(path)
    assert "implicit equation uses delta" in err.value.message
    assert err.value.location.file == str(path) and err.value.location.line > 0

"""The bundled model files in ``models/``: present, well-formed, and valid for ``linkc check``.

The numbers of the ``expect:`` blocks are the manual's (mobility, loops, driving variables);
``linkc check`` compiles every model and evaluates those blocks.
"""

from __future__ import annotations

import json

import pytest
import yaml
from conftest import MODELS, run_cli

SCHEMA_LINE = "# yaml-language-server: $schema=../schemas/linkc-1.schema.json"

#: model file stem -> (mobility, loops, driving variables), as the manual states them (the
#: strut rocker is not the manual's: a four-bar, one loop, driven by its crank)
MANUAL_EXPECT: dict[str, tuple[int, int, list[str]]] = {
    "fourbar": (1, 1, ["theta1"]),
    "crank_slider": (1, 1, ["theta1"]),
    "piston": (1, 1, ["theta1"]),
    "puma560": (6, 0, ["q1", "q2", "q3", "q4", "q5", "q6"]),
    "delta_robot": (
        9,
        5,
        ["q1", "q2", "q3", "psi1A", "psi1B", "psi2A", "psi2B", "psi3A", "psi3B"],
    ),
    "cardan_shaft": (1, 1, ["q1"]),
    "five_axis_mill": (5, 0, ["x", "y", "z", "a", "c"]),
    "rotary_test_out_of_place": (1, 0, ["q1"]),
    "rotary_test_in_place": (1, 0, ["q1"]),
    "rotary_test_dh": (1, 0, ["q1"]),
    "v_engine": (1, 4, ["theta1"]),
    # not from the manual: the parallel mechanisms of the README (actuated: joints)
    "rrr3": (3, 2, ["t1", "t2", "t3"]),
    "stewart": (6, 5, ["s1", "s2", "s3", "s4", "s5", "s6"]),
    "strut_rocker": (1, 1, ["phi"]),
    # the manual pictures the Abdank-Abakanowicz integrator without numbers: these are
    # its model's (the rolling wheel's Y stays a driver: a non-holonomic constraint)
    "integrator": (3, 3, ["x", "y", "Y"]),
}
#: arms beyond the manual (issue 16), from public data: stem -> (mobility, loops, driving)
ARM_EXPECT: dict[str, tuple[int, int, list[str]]] = {
    "puma560_rtb": (6, 0, ["q1", "q2", "q3", "q4", "q5", "q6"]),
    "ur5": (6, 0, ["q1", "q2", "q3", "q4", "q5", "q6"]),
    "stanford_arm": (6, 0, ["q1", "q2", "d3", "q4", "q5", "q6"]),
    "scara": (4, 0, ["q1", "q2", "d3", "q4"]),
    "panda": (7, 0, ["q1", "q2", "q3", "q4", "q5", "q6", "q7"]),
}
MANUAL_EXPECT.update(ARM_EXPECT)
#: the models added for the resolved linkages (issue 16), with their own expectations
MANUAL_EXPECT.update({
    "jansen_leg": (1, 3, ["theta"]),
    "watt_sixbar": (1, 2, ["theta"]),
    "stephenson_sixbar": (1, 2, ["theta"]),
    "spherical_fourbar": (1, 1, ["theta"]),
    "offset_slider_crank": (1, 1, ["theta"]),
})

ROTARY = ["rotary_test_out_of_place", "rotary_test_in_place", "rotary_test_dh"]


def _load(stem: str) -> dict:
    with open(MODELS / f"{stem}.yaml", encoding="utf-8") as handle:
        return yaml.safe_load(handle)


def _linkc(*args: str):
    """``linkc ARGS`` in-process."""
    return run_cli(list(args))


def test_the_folder_holds_exactly_the_bundled_models() -> None:
    assert sorted(p.stem for p in MODELS.glob("*.yaml")) == sorted(MANUAL_EXPECT)


@pytest.mark.parametrize("stem", sorted(MANUAL_EXPECT))
def test_model_starts_with_schema_line_and_version(stem: str) -> None:
    lines = (MODELS / f"{stem}.yaml").read_text(encoding="utf-8").splitlines()
    assert lines[0] == SCHEMA_LINE
    assert lines[1] == "linkc: 1"


@pytest.mark.parametrize("stem", sorted(MANUAL_EXPECT))
def test_model_is_yaml_with_the_manuals_expectations(stem: str) -> None:
    doc = _load(stem)
    assert isinstance(doc, dict)
    assert doc["linkc"] == 1
    mobility, loops, driving = MANUAL_EXPECT[stem]
    expect = {k: doc["expect"][k] for k in ("mobility", "loops", "driving_variables")}
    assert expect == {"mobility": mobility, "loops": loops, "driving_variables": driving}
    assert doc["motions"], "every bundled model has at least one motion"
    assert doc["geometry"], "every bundled model has geometry"


@pytest.mark.parametrize("stem", sorted(MANUAL_EXPECT))
def test_mesh_paths_exist_inside_the_models_folder(stem: str) -> None:
    for items in _load(stem)["geometry"].values():
        for item in items:
            if "mesh" in item:
                path = (MODELS / item["mesh"]).resolve()
                assert path.is_file()
                assert MODELS in path.parents


def test_delta_robot_loop_variables_are_those_of_section_5_2_2() -> None:
    closing = [p for p in _load("delta_robot")["pairs"] if "loop_variables" in p]
    assert [p["loop_variables"] for p in closing] == [
        ["theta2A", "phi2A", "phi1A"],
        ["theta3A", "phi3A", "phi1C"],
        ["theta1B", "phi1B", "theta1A"],
        ["theta2B", "phi2B", "theta1C"],
        ["theta3B", "phi3B", "psi1C"],
    ]
    assert "freeze" not in _load("delta_robot")


def test_linkc_check_accepts_every_bundled_model() -> None:
    result = _linkc("check", str(MODELS))
    assert result.exit_code == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == (
        f"{len(MANUAL_EXPECT)} files checked, 0 with errors"
    )
    # a bundled model is an example to copy: it assembles next to its drive: guess, with no
    # warning (the spherical four-bar and the offset slider-crank each had one)
    assert "warning" not in result.stderr, result.stderr


def test_the_three_rotary_test_scenarios_give_the_same_linkage() -> None:
    # T_link1_link2(q1) = Rz(q1) . [[diag(1, -1, -1), (0, 0, 6.2)], [0, 1]] in all three
    c, s = 0.766044443118978, 0.6427876096865393  # cos 40deg, sin 40deg
    want = [[c, s, 0.0, 0.0], [s, -c, 0.0, 0.0], [0.0, 0.0, -1.0, 6.2], [0.0, 0.0, 0.0, 1.0]]
    for stem in ROTARY:
        result = _linkc("pose", str(MODELS / f"{stem}.yaml"), "--set", "q1=40deg", "--json")
        assert result.exit_code == 0, result.stderr
        got = json.loads(result.stdout)["links"]["link2"]
        for row_got, row_want in zip(got, want, strict=True):
            assert row_got == pytest.approx(row_want, abs=1e-12), stem

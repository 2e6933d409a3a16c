"""Resolved linkages of the repository's loop models: every loop in closed form, each branch
evaluated from its printed text equals ``pose --branch K``, and each branch equals the
numeric pose continued along it over a full motion."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import MODELS, closed_form, compiled, run_cli
from resolved_checks import (
    bundled_closed_form_text,
    check_every_loop_solved,
    check_motion_matches_numeric,
    check_printed_branches,
    closed_form_text,
    compile_closed_form,
    driver_frames,
    shuffled_stephenson,
)

#: model -> (motion, structure of its units in order)
LOOP_MODELS = {
    "fourbar": ("crank", ["planar"]),
    "crank_slider": ("crank", ["planar"]),
    "piston": ("turn", ["planar"]),
    "v_engine": ("run", ["planar"] * 4),
    "cardan_shaft": (None, ["template"]),
    "jansen_leg": ("walk", ["planar"]),
    "watt_sixbar": ("crank", ["planar"]),
    "stephenson_sixbar": ("crank", ["planar"]),
    "spherical_fourbar": ("crank", ["spherical"]),
    "offset_slider_crank": ("crank", ["planar"]),
    "delta_robot": ("tilt", ["platform"]),
}


#: the module's tests share their mechanisms' resolution (a module fixture): one
#: worker runs them all (pytest-xdist, ``--dist loadgroup``)
pytestmark = pytest.mark.xdist_group("resolved_models")


@pytest.fixture(scope="module", params=sorted(LOOP_MODELS))
def resolved(request):
    name = request.param
    path = MODELS / f"{name}.yaml"
    lk = compiled(f"{name}.yaml")
    return name, path, lk, closed_form(f"{name}.yaml"), compile_closed_form(path)


def test_every_loop_is_solved(resolved):
    name, _, lk, cf, doc = resolved
    check_every_loop_solved(doc)
    assert [u.method for u in cf.units] == LOOP_MODELS[name][1]
    assert cf.available and cf.reference_branch is not None


def test_printed_branches_equal_pose_branch(resolved):
    _, path, lk, cf, doc = resolved
    check_printed_branches(path, lk, doc, cf)


def test_branches_follow_the_numeric_pose_over_a_motion(resolved):
    name, _, lk, cf, _ = resolved
    motion = LOOP_MODELS[name][0]
    if motion is None:  # the cardan shaft's model has no motion: one full turn of q1
        frames = np.linspace(0.0, 2 * np.pi, 73)[:, None]
    else:
        frames = driver_frames(lk, motion)
    assert check_motion_matches_numeric(lk, cf, frames) >= frames.shape[0]


def test_the_same_model_gives_byte_identical_json():
    for name in ("fourbar", "jansen_leg", "cardan_shaft", "spherical_fourbar"):
        first = bundled_closed_form_text(f"{name}.yaml")  # the session's first run
        second = closed_form_text(MODELS / f"{name}.yaml")  # and one now
        assert first == second


def test_json_records_structure_branches_and_reference():
    doc = compile_closed_form(MODELS / "jansen_leg.yaml")
    top = doc["closed_form"]
    assert len(top["units"]) == 1 and top["units"][0]["branches"] == 8
    assert len(top["branches"]) == 8
    part = doc["loops"][2]["closed_form"]["parts"][0]
    dyads = part["structure"]["dyads"]
    assert [d["type"] for d in dyads] == ["RRR", "RRR", "RRR"]
    assert [d["pairs"] for d in dyads] == [["A1", "C", "B1"], ["A2", "D1", "B2"],
                                           ["E", "F", "D2"]]
    assert part["structure"]["plane_normal"] == ["0", "0", "1"]
    ref = [b for b in part["branches"] if b["reference"]]
    assert len(ref) == 1 and ref[0]["index"] == top["units"][0]["reference_branch"]
    # the model's assembly: C right of the line from A to B (above it), D left of it (below),
    # F right of the line from E to D
    assert [c["option"] for c in ref[0]["choices"]] == ["-", "+", "-"]
    assert all(c["kind"] in ("real", "nonzero") for c in ref[0]["conditions"])


def test_delta_platform_is_a_three_sphere_intersection():
    doc = compile_closed_form(MODELS / "delta_robot.yaml")
    top = doc["closed_form"]
    assert top["available"] and len(top["units"]) == 1
    assert top["units"][0]["method"] == "platform" and top["units"][0]["branches"] == 2
    structure = doc["loops"][0]["closed_form"]["parts"][0]["structure"]
    assert structure["platform"]["platform"] == ["movingPlatform"]
    assert len(structure["platform"]["rods"]) == 6
    assert structure["platform"]["orientation"] == [["1", "0", "0"], ["0", "1", "0"],
                                                    ["0", "0", "1"]]


def test_branch_without_closed_form_is_an_error_unless_allow_numeric(tmp_path):
    """A Stephenson six-bar driven at its dyad's pivot: a triad, no chain of dyads."""
    path = str(shuffled_stephenson(tmp_path, {}))
    doc = compile_closed_form(path)
    assert not doc["closed_form"]["available"]
    assert doc["closed_form"]["numeric_loops"] == ["E", "O2"]
    for loop in doc["loops"]:
        attempts = loop["closed_form"]["attempts"]
        assert [a["method"] for a in attempts] == ["planar", "template"]
        assert "Assur group of a higher class" in attempts[0]["reason"]
    res = run_cli(["pose", path, "--branch", "0"])
    assert res.exit_code == 1
    assert "shuffled.yaml:" in res.stderr and "loops left numeric: 'E', 'O2'" in res.stderr
    assert "--allow-numeric" in res.stderr and "Traceback" not in res.stderr
    ok = run_cli(["pose", path, "--branch", "0", "--allow-numeric", "--json"])
    assert ok.exit_code == 0, ok.stderr
    assert "solving numerically" in ok.stderr
    assert json.loads(ok.stdout)["closed_form"] == {"branch": 0, "used": False}
    res = run_cli(["animate", path, "--drive", "q_o3=2.8..2.9", "--frames", "3", "--branch",
                   "0", "--json", str(tmp_path / "frames.json")])
    assert res.exit_code == 1 and "loops left numeric" in res.stderr
    assert not (tmp_path / "frames.json").exists()

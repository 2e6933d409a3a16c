"""Sarrus linkages resolved in closed form (two planar limbs, issue 16): a base and a plate
joined by a limb of three parallel revolutes and a limb of two more after the driven one, the
limbs' axes not parallel, so the plate only translates. Two models written here: the issue's
reproducer (limb axes along y and x, equal links, the free limb's last pair closing the
loop) and a skew one (limb axes along x and (1, 1, 0), unequal links, attachment points offset,
the driven limb's last pair closing the loop). Checked: every loop solved, printed branches
against ``pose --branch K``, every branch against the numeric pose continued along a motion,
the branches against ``linkc modes``, the plate's height against a circle computed here,
byte-identical JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run_cli
from resolved_checks import (
    branches_of_modes,
    check_every_loop_solved,
    check_motion_matches_numeric,
    check_printed_branches,
    compile_closed_form,
    compile_fresh,
    driver_frames,
)

import linkc
from linkc.compiler.model import State
from linkc.symbolic.closed_form import ClosedFormLinkage

SARRUS = """\
linkc: 1
name: Sarrus
workbench: base
parameters: {d: 3, L: 5}
pairs:
  - type: rotational
    variables: [b1]
    lower: {link: base, marker: {origin: [d, 0, 0], z: [0, 1, 0]}}
    upper: B1
  - type: rotational
    variables: [b2]
    lower: {link: B1, marker: {translate: [L, 0, 0]}}
    upper: B2
  - type: rotational
    variables: [b3]
    lower: {link: B2, marker: {translate: [L, 0, 0]}}
    upper: {link: top, marker: {origin: [d, 0, 0], z: [0, 1, 0]}}
  - type: rotational
    variables: [a1]
    lower: {link: base, marker: {origin: [0, -d, 0], z: [1, 0, 0]}}
    upper: A1
  - type: rotational
    variables: [a2]
    lower: {link: A1, marker: {translate: [L, 0, 0]}}
    upper: A2
  - type: rotational
    variables: [a3]
    lower: {link: A2, marker: {translate: [L, 0, 0]}}
    upper: {link: top, marker: {origin: [0, -d, 0], z: [1, 0, 0]}}
actuated: [b1]
drive: {b1: 60deg}
motions:
  lift: {keyframes: [{b1: 40deg}, {b1: 80deg}], resolution: 20}
"""

SKEW = """\
linkc: 1
name: SkewSarrus
workbench: floor
parameters: {l1: 4, l2: 6, m: 5}
pairs:
  - type: revolute
    variables: [q1]
    lower: {link: floor, marker: {origin: [2, -2, 0], z: [1, 1, 0]}}
    upper: armQ1
  - type: revolute
    variables: [q2]
    lower: {link: armQ1, marker: {translate: [m, 0, 0]}}
    upper: armQ2
  - type: revolute
    variables: [q3]
    lower: {link: armQ2, marker: {translate: [m, 0, 0]}}
    upper: {link: deck, marker: {origin: [1.5, -1.5, 0], z: [1, 1, 0]}}
  - type: revolute
    variables: [p1]
    lower: {link: floor, marker: {origin: [0, -3, 0], z: [1, 0, 0]}}
    upper: legP1
  - type: revolute
    variables: [p2]
    lower: {link: legP1, marker: {translate: [l1, 0, 0]}}
    upper: legP2
  - type: revolute
    variables: [p3]
    lower: {link: legP2, marker: {translate: [l2, 0, 0]}}
    upper: {link: deck, marker: {origin: [0, -2, 0], z: [1, 0, 0]}}
actuated: [p1]
drive: {p1: 50deg}
motions:
  raise: {keyframes: [{p1: 30deg}, {p1: 70deg}], resolution: 20}
"""

#: name -> (text, motion, driver, closing variable, valid branches, driven link, its length,
#: plate, plate point on the driven limb (plate frame), the second link's length)
MODELS = {
    "sarrus": (SARRUS, "lift", "b1", "a3", 2, "B1", 5.0, "top", [3, 0, 0], 5.0),
    "skew": (SKEW, "raise", "p1", "p3", 4, "legP1", 4.0, "deck", [0, -2, 0], 6.0),
}


#: the module's tests share their mechanisms' resolution (a module fixture): one
#: worker runs them all (pytest-xdist, ``--dist loadgroup``)
pytestmark = pytest.mark.xdist_group("sarrus_closed_form")


@pytest.fixture(scope="module", params=sorted(MODELS))
def model(request, tmp_path_factory):
    name = request.param
    return name, *compile_fresh(tmp_path_factory.mktemp(name), name, MODELS[name][0])


def test_every_loop_is_solved_as_two_planar_limbs(model):
    name, path, lk, cf, doc = model
    check_every_loop_solved(doc)
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["sarrus"]
    assert [lp.pair_index for lp in lk.loops] == [6]
    assert MODELS[name][3] in lk.loops[0].closing_variables
    count = MODELS[name][4]
    assert len(cf.units[0].valid) == count == len(doc["closed_form"]["branches"])


def test_the_branches_are_the_assembly_modes(model):
    """Each numeric assembly mode at the drive values places the links as one closed-form
    branch does, and every branch is one of them."""
    _, path, lk, cf, _ = model
    matched = branches_of_modes(path, lk, cf)
    assert matched == list(range(len(cf.branches)))


def test_printed_branches_equal_the_closed_form_pose(model):
    _, path, lk, cf, doc = model
    check_printed_branches(path, lk, doc, cf)


def test_branches_follow_the_numeric_pose(model):
    name, _, lk, cf, _ = model
    frames = driver_frames(lk, MODELS[name][1])
    assert check_motion_matches_numeric(lk, cf, frames) >= frames.shape[0]


def test_the_plate_translates_on_the_circle_of_the_driven_limb(model):
    """Per driver angle: the driven link's elbow ``E`` (its joint frame at angle 0 turned
    about the axis here), the plate's point on the driven limb stays in its reference
    vertical line through (x0, y0) and sits at the second link's length from ``E``:
    ``z = E_z +- sqrt(l^2 - (E - (x0, y0))_xy^2)``; every branch on a root, the plate's
    rotation unchanged, both roots used when there are four branches."""
    name, _, lk, cf, _ = model
    _, _, driver, _, count, link, first, plate, point, second = MODELS[name]
    li, pi_ = lk.link_index[link], lk.link_index[plate]
    x0 = lk.reference.x.copy()
    x0[lk.index[driver]] = 0.0
    t0 = lk.link_transforms(State(x0, lk.reference.p))[li]  # the driven link at angle 0
    axis, origin, u = t0[:3, 2], t0[:3, 3], t0[:3, 0]
    tr = lk.link_transforms(lk.reference)[pi_]
    p_ref = (tr @ np.array([*point, 1.0]))[:3]
    for angle in np.radians([25.0, 40.0, 55.0, 72.0, 88.0]):
        e = origin + first * (math.cos(angle) * u + math.sin(angle) * np.cross(axis, u))
        gap = math.hypot(*(e[:2] - p_ref[:2]))
        half = math.sqrt(second**2 - gap**2)
        want = [e[2] + half, e[2] - half]
        hit = set()
        for k in range(len(cf.branches)):
            t = cf.link_transforms(*cf.solve({driver: np.array([angle])}, branch=k))[0][pi_]
            q = (t @ np.array([*point, 1.0]))[:3]
            assert np.abs(q[:2] - p_ref[:2]).max() < 1e-9
            assert np.abs(t[:3, :3] - tr[:3, :3]).max() < 1e-9
            gaps = [abs(q[2] - w) for w in want]
            assert min(gaps) < 1e-9, (name, math.degrees(angle), k, q, want)
            hit.add(int(np.argmin(gaps)))
        assert len(hit) == (2 if count == 4 else 1)


def test_the_reproducer_top_rises_by_twice_the_link_sine(tmp_path):
    """The issue's numbers: the top plate at height 2 L sin(b1) (L = 5) on every branch."""
    path = tmp_path / "sarrus.yaml"
    path.write_text(SARRUS)
    lk = linkc.compile_file(path)
    cf = ClosedFormLinkage(lk)
    top = lk.link_index["top"]
    for angle in np.radians([-30.0, 10.0, 45.0, 60.0, 85.0]):
        for k in range(len(cf.branches)):
            t = cf.link_transforms(*cf.solve({"b1": np.array([angle])}, branch=k))[0][top]
            assert abs(t[2, 3] - 10.0 * math.sin(angle)) < 1e-9, (math.degrees(angle), k)


def test_the_folded_root_is_left_out(tmp_path):
    """The reproducer's second height (the plate back on the base) folds the free limb onto
    its axis (its first angle free): not an assembly mode, so the driven limb takes the
    other root of its equation, without a choice; the free limb keeps its two."""
    path = tmp_path / "sarrus.yaml"
    path.write_text(SARRUS)
    doc = compile_closed_form(path)
    part = doc["loops"][0]["closed_form"]["parts"][0]
    structure = part["structure"]
    assert [d["type"] for d in structure["dyads"]] == ["planar limbs"] * 2
    assert [d["plate"] for d in structure["dyads"]] == [["top"], ["top"]]
    assert [d["pairs"] for d in structure["dyads"]] == [
        ["RotationalJoint-2", "RotationalJoint-3"],
        ["RotationalJoint-4", "RotationalJoint-5", "RotationalJoint-6"]]
    assert [c["options"] for c in structure["choices"]] == [["+", "-"]]
    assert all(any("folded turn" in i["meaning"] for i in b["intermediates"])
               for b in part["branches"])


def test_the_same_sarrus_gives_byte_identical_json(tmp_path):
    path = tmp_path / "skew.yaml"
    path.write_text(SKEW)
    first = run_cli(["compile", str(path), "--closed-form"])
    second = run_cli(["compile", str(path), "--closed-form"])
    assert first.exit_code == 0 and first.stdout == second.stdout


@pytest.mark.parametrize("driver, drive, frames", [
    ("a1", "50deg", ("40deg", "80deg")),  # the three-pair limb is now limb B
    ("b2", "-120deg", ("-100deg", "-140deg")),  # the driven limb's middle pair
])
def test_the_reproducer_driven_elsewhere(tmp_path, driver, drive, frames):
    """The reproducer driven at another pair: still two planar limbs, every branch equal to
    the numeric pose along a motion, as many branches as ``linkc modes`` lists."""
    text = SARRUS.replace("actuated: [b1]", f"actuated: [{driver}]").replace(
        "drive: {b1: 60deg}", f"drive: {{{driver}: {drive}}}").replace(
        "{b1: 40deg}, {b1: 80deg}", f"{{{driver}: {frames[0]}}}, {{{driver}: {frames[1]}}}")
    path = tmp_path / "driven.yaml"
    path.write_text(text)
    lk = linkc.compile_file(path)
    cf = ClosedFormLinkage(lk)
    doc = compile_closed_form(path)
    check_every_loop_solved(doc)
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["sarrus"]
    check_printed_branches(path, lk, doc, cf, cli=False)
    d = driver_frames(lk, "lift")
    assert check_motion_matches_numeric(lk, cf, d) >= d.shape[0]
    res = run_cli(["modes", str(path), "--json"])
    assert res.exit_code == 0, res.stderr
    assert len(json.loads(res.stdout)["modes"]) == len(cf.branches)

"""Spatial RSSR four-bars resolved in closed form (a rod on a rocker, issue 16): an input
crank on a revolute, a rod with spherical ends, an output rocker on a revolute. Three models
written here: the issue's reproducer (output axis along x, the rod along its spin axis, the
rocker-rod pair closing the loop) and an oblique one (input axis along (0, 1, 1), output axis
along y, the rod's end off its spin axis, the rocker-rod pair written rod first, the output
revolute closing the loop) and one whose rod hangs from the rocker (the rocker-rod pair in
the tree with its spin frozen, the crank's spherical pair closing the loop, oblique axes).
Checked: every loop solved, printed branches against
``pose --branch K``, every branch against the numeric pose continued along a motion, the
output's positions against a circle-sphere intersection computed here, byte-identical JSON."""

from __future__ import annotations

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
    wrap,
)

import linkc
from linkc.symbolic.closed_form import ClosedFormLinkage

RSSR = """\
linkc: 1
name: RSSR
workbench: frame
parameters: {a: 2, b: 8, c: 5, dx: 6, dz: 3}
pairs:
  - {type: rotational, variables: [inA], lower: frame, upper: inputLink}
  - type: spherical
    variables: [s1, s2, s3]
    lower: {link: inputLink, marker: {translate: [a, 0, 0]}}
    upper: coupler
  - type: rotational
    variables: [outA]
    lower: {link: frame, marker: {origin: [dx, 0, dz], z: [1, 0, 0]}}
    upper: outputLink
  - type: spherical
    variables: [t1, t2, t3]
    lower: {link: outputLink, marker: {translate: [0, c, 0]}}
    upper: {link: coupler, marker: {translate: [0, 0, b]}}
actuated: [inA]
freeze: [s3]
drive: {inA: 20deg}
motions:
  turn: {keyframes: [{inA: 0deg}, {inA: 60deg}], resolution: 30}
"""

OBLIQUE = """\
linkc: 1
name: ObliqueRSSR
workbench: ground
parameters: {r: 1.5, l: 7, h: 4, gx: 5, gy: 2, off: 0.5}
pairs:
  - type: revolute
    variables: [phi_in]
    lower: {link: ground, marker: {origin: [0, 0, 0], z: [0, 1, 1]}}
    upper: crank
  - type: spherical
    variables: [e1, e2, e3]
    lower: {link: crank, marker: {origin: [r, 0, 0], z: [0, 0, 1]}}
    upper: rod
  - type: spherical
    variables: [k1, k2, k3]
    lower: {link: rod, marker: {translate: [0, off, l]}}
    upper: {link: lever, marker: {translate: [h, 0, 0]}}
  - type: rotational
    variables: [psi_out]
    lower: {link: ground, marker: {origin: [gx, gy, 1], z: [0, 1, 0]}}
    upper: lever
actuated: [phi_in]
freeze: [e3]
drive: {phi_in: 40deg}
motions:
  swing: {keyframes: [{phi_in: 20deg}, {phi_in: 70deg}], resolution: 25}
"""

#: the rod hung from the rocker: the rocker-rod pair in the tree (the rod its upper link,
#: its spin frozen), the crank's spherical pair closing the loop; every axis oblique
HANGING = """\
linkc: 1
name: TwistedRSSR
workbench: base
parameters: {r: 2, l: 8, h: 3.5, gx: 5, gy: -1, gz: 3}
pairs:
  - type: rotational
    name: outp
    variables: [psi]
    lower: {link: base, marker: {origin: [gx, gy, gz], z: [1, 0, 1]}}
    upper: {link: rocker, marker: {rotate: {axis: z, angle: 40deg}}}
  - type: spherical
    name: s_rocker
    variables: [k1, k2, k3]
    lower: {link: rocker, marker: {origin: [h, 0, 0], z: [0, 1, 0]}}
    upper: {link: rod, marker: {origin: [0, 0, l], z: [1, 0, 0]}}
  - type: rotational
    name: inp
    variables: [th]
    lower: {link: base, marker: {origin: [0, 0, 0], z: [0, 1, 1]}}
    upper: {link: crank, marker: {rotate: {axis: x, angle: 180deg}}}
  - type: spherical
    name: s_crank
    variables: [e1, e2, e3]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: rod, marker: {rotate: {axis: y, angle: 30deg}}}
actuated: [th]
freeze: [k3]
drive: {th: 20deg}
motions:
  part: {keyframes: [{th: -60deg}, {th: 70deg}], resolution: 52}
"""

#: the reproducer with the crank's spherical pair written rod first (the rod its lower link,
#: so the frozen last angle turns about the crank's marker, not about the rod) and a tilted
#: rod marker: the rod's direction then keeps |x| <= sin 20deg in the crank's marker frame,
#: so at each input angle only one of the rocker's two circle points is reachable
ROD_FIRST = RSSR.replace("""    lower: {link: inputLink, marker: {translate: [a, 0, 0]}}
    upper: coupler""", """    lower: {link: coupler, marker: {rotate: {axis: y, angle: 20deg}}}
    upper: {link: inputLink, marker: {translate: [a, 0, 0]}}""").replace(
    "turn: {keyframes: [{inA: 0deg}, {inA: 60deg}], resolution: 30}",
    "turn: {keyframes: [{inA: 15deg}, {inA: 55deg}], resolution: 40}")

#: name -> (text, motion, driver, rod's first-end link, rocker link, rocker pin (rocker
#: frame), rocker axis point and direction (world), rod length)
MODELS = {
    "rssr": (RSSR, "turn", "inA", "inputLink", "outputLink", [0, 5, 0],
             [6, 0, 3], [1, 0, 0], 8.0),
    "oblique": (OBLIQUE, "swing", "phi_in", "crank", "lever", [4, 0, 0],
                [5, 2, 1], [0, 1, 0], math.hypot(7, 0.5)),
    "hanging": (HANGING, "part", "th", "crank", "rocker", [3.5, 0, 0],
                [5, -1, 3], [math.sqrt(0.5), 0, math.sqrt(0.5)], 8.0),
}


#: the module's tests share their mechanisms' resolution (a module fixture): one
#: worker runs them all (pytest-xdist, ``--dist loadgroup``)
pytestmark = pytest.mark.xdist_group("rssr_closed_form")


@pytest.fixture(scope="module", params=sorted(MODELS))
def model(request, tmp_path_factory):
    name = request.param
    return name, *compile_fresh(tmp_path_factory.mktemp(name), name, MODELS[name][0])


def test_every_loop_is_solved_as_a_rod_on_a_rocker(model):
    name, path, lk, cf, doc = model
    check_every_loop_solved(doc)
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["rssr"]
    # two angles of the rocker times two aims of the rod: the four assembly modes
    assert len(cf.units[0].valid) == 4 == len(doc["closed_form"]["branches"])
    # each numeric assembly mode at the drive values places the links as one closed-form
    # branch does (a tree spherical pair's angles may be the other Euler solution)
    matched = branches_of_modes(path, lk, cf)
    assert matched == [0, 1, 2, 3]


def test_printed_branches_equal_the_closed_form_pose(model):
    _, path, lk, cf, doc = model
    check_printed_branches(path, lk, doc, cf)


def test_branches_follow_the_numeric_pose(model):
    name, _, lk, cf, _ = model
    frames = driver_frames(lk, MODELS[name][1])
    assert check_motion_matches_numeric(lk, cf, frames) >= frames.shape[0]


def _circle_sphere(centre, axis, pin_radius, sphere, length) -> list[np.ndarray]:
    """Points of the circle (``centre``, unit ``axis``, ``pin_radius``) at ``length`` from
    ``sphere``: ``k + rho (cos t e1 + sin t e2)`` with ``|. - sphere| = length``."""
    e1 = np.cross(axis, [0.3, 0.5, 0.7])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    v = centre - sphere
    # |v|^2 + rho^2 + 2 rho (v.e1 cos t + v.e2 sin t) = length^2
    a, b = 2 * pin_radius * (v @ e1), 2 * pin_radius * (v @ e2)
    rhs = length**2 - v @ v - pin_radius**2
    base, half = math.atan2(b, a), math.acos(rhs / math.hypot(a, b))
    return [centre + pin_radius * (math.cos(t) * e1 + math.sin(t) * e2)
            for t in (base + half, base - half)]


def test_the_rocker_meets_the_rod_where_circle_and_sphere_intersect(model):
    """Per input angle: the rod's first centre P (from the driven crank), the circle the
    rocker's pin describes, the two intersection points with the sphere |Q - P| = rod length
    computed here; each closed-form branch puts the pin on one of them, both are used."""
    name, _, lk, cf, _ = model
    _, _, driver, crank, rocker, pin, centre, axis, length = MODELS[name]
    centre, axis = np.array(centre, float), np.array(axis, float)
    links = lk.link_index
    for angle in np.radians([-50.0, 0.0, 15.0, 33.0, 61.0]):
        t = cf.link_transforms(*cf.solve({driver: np.array([angle])}, branch=0))[0]
        p = _rod_start(lk, t, crank)
        rho = float(np.linalg.norm(pin))
        want = _circle_sphere(centre, axis, rho, p, length)
        hit = set()
        for k in range(len(cf.branches)):
            x, pp = cf.solve({driver: np.array([angle])}, branch=k)
            tk = cf.link_transforms(x, pp)[0]
            q = tk[links[rocker]] @ np.array([*pin, 1.0])
            gaps = [float(np.linalg.norm(q[:3] - w)) for w in want]
            assert min(gaps) < 1e-9, (name, math.degrees(angle), k, gaps)
            hit.add(int(np.argmin(gaps)))
            assert np.allclose(tk[links[crank]], t[links[crank]], atol=1e-12)
        assert hit == {0, 1}


def _rod_start(lk, t, crank: str) -> np.ndarray:
    """The centre of the rod's spherical pair at ``crank`` (world): the rod's origin, where
    that pair's joint frame sits in every model."""
    pair = next(p for p in lk.pairs if p.type == "spherical" and crank in (p.lower, p.upper))
    rod = pair.upper if pair.lower == crank else pair.lower
    return t[lk.link_index[rod]][:3, 3]


def test_the_reproducer_output_angle_against_the_rocker_circle(tmp_path):
    """``outA`` itself: the angle about +x from the pin at ``outA = 0`` to each intersection
    point (circle x = 6 of radius 5 about (6, 0, 3), sphere of radius 8 about the crank end
    (2 cos inA, 2 sin inA, 0)), against the closed form's two values."""
    path = tmp_path / "rssr.yaml"
    path.write_text(RSSR)
    lk = linkc.compile_file(path)
    cf = ClosedFormLinkage(lk)
    x0 = lk.reference.x.copy()
    x0[lk.index["outA"]] = 0.0
    t0 = lk.link_transforms(type(lk.reference)(x0, lk.reference.p))
    pin0 = (t0[lk.link_index["outputLink"]] @ np.array([0, 5, 0, 1.0]))[:3]
    centre = np.array([6.0, 0.0, 3.0])
    for angle in np.radians([-40.0, 0.0, 20.0, 45.0, 75.0]):
        p = np.array([2 * math.cos(angle), 2 * math.sin(angle), 0.0])
        want = []
        for q in _circle_sphere(centre, np.array([1.0, 0, 0]), 5.0, p, 8.0):
            u, v = pin0 - centre, q - centre
            want.append(math.atan2(np.cross(u, v)[0], u @ v))
        got = [float(cf.solve({"inA": np.array([angle])}, branch=k)[0][0, lk.index["outA"]])
               for k in range(len(cf.branches))]
        for g in got:  # every branch on one intersection, each intersection on a branch
            assert min(abs(wrap(g - w)) for w in want) < 1e-9, (math.degrees(angle), g, want)
        for w in want:
            assert min(abs(wrap(g - w)) for g in got) < 1e-9, (math.degrees(angle), w, got)


def test_the_same_rssr_gives_byte_identical_json(tmp_path):
    path = tmp_path / "rssr.yaml"
    path.write_text(RSSR)
    first = run_cli(["compile", str(path), "--closed-form"])
    second = run_cli(["compile", str(path), "--closed-form"])
    assert first.exit_code == 0 and first.stdout == second.stdout


def test_the_rod_structure_is_recorded(tmp_path):
    path = tmp_path / "rssr.yaml"
    path.write_text(RSSR)
    doc = compile_closed_form(path)
    part = doc["loops"][0]["closed_form"]["parts"][0]
    (record,) = part["structure"]["dyads"]
    assert record["type"] == "rod on a rocker"
    assert record["links"] == ["coupler", "outputLink"]
    assert [c["options"] for c in part["structure"]["choices"]] == [["+", "-"], ["+", "-"]]
    ref = [b for b in part["branches"] if b["reference"]]
    assert len(ref) == 1
    assert any(c["meaning"] == "the rod cannot reach the rocker's circle"
               for c in ref[0]["conditions"])


def test_a_rod_aimed_with_its_first_angle_given(tmp_path):
    """ROD_FIRST: the aiming pair seen from the crank is Rz(-s3) Rx(-s2) Rz(-s1) with s3
    frozen (the given turn first): resolved, two assembly modes at the drive values (one
    rocker point, the rod's two aims), each a real closed-form branch, equal to the numeric
    continuation; the rocker pin on the circle-sphere intersection computed here."""
    path, lk, cf, doc = compile_fresh(tmp_path, "rod_first", ROD_FIRST)
    check_every_loop_solved(doc)
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["rssr"]
    real = [k for k in range(len(cf.branches))
            if np.isfinite(cf.solve({"inA": np.array([math.radians(20)])}, branch=k)[0]).all()]
    assert branches_of_modes(path, lk, cf) == real and len(real) == 2
    check_printed_branches(path, lk, doc, cf)
    frames = driver_frames(lk, "turn")
    assert check_motion_matches_numeric(lk, cf, frames) >= frames.shape[0]
    for angle in np.radians([16.0, 33.0, 55.0]):
        p = np.array([2 * math.cos(angle), 2 * math.sin(angle), 0.0])
        want = _circle_sphere(np.array([6.0, 0, 3]), np.array([1.0, 0, 0]), 5.0, p, 8.0)
        x, pp = cf.solve({"inA": np.array([angle])}, branch=cf.reference_branch)
        q = cf.link_transforms(x, pp)[0][lk.link_index["outputLink"]] @ [0, 5, 0, 1.0]
        assert min(np.linalg.norm(q[:3] - w) for w in want) < 1e-9

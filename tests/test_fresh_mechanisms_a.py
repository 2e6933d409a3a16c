"""Fresh mechanisms (none of them in models/), written as a new user would: other names,
rotated and offset markers, flipped axes, other pairs closing the loops, pairs in shuffled
order, drive: guesses with the driver only. Each is run through the command line (compile
--closed-form, pose, modes, animate --json over a motion, the reference closed-form branch,
kinematics) and its numbers are checked against geometry recomputed here with numpy
(circle and line intersections, distances, dead points), not by calling linkc.

Also the regressions found with them: an assembled angle equal to an in-limits one modulo
2 pi was reported (and its mode left out of `linkc modes`) as outside its joint limits, and
loop-closing angles jumped by 2 pi inside motions (animate, kinematics) where they pass
+-180 deg, and ignored their limits."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
from conftest import run_cli
from fresh_cli import cli_json as _json
from fresh_cli import compiled as _compiled
from fresh_cli import model_file as _model
from fresh_cli import motion_frames as _frames
from fresh_cli import wrap as _wrap


# ----------------------------------------------------------------------------- helpers
def _link_point(frame: dict, link: str, point) -> np.ndarray:
    t = np.array(frame["links"][link])
    return t[:3, :3] @ np.asarray(point, dtype=float) + t[:3, 3]


def _circles(a: np.ndarray, ra: float, c: np.ndarray, rc: float) -> tuple[np.ndarray, ...]:
    """The two intersections (+ left of a->c, - right) of circles (a, ra), (c, rc) in 2D."""
    d = np.linalg.norm(c - a)
    x = (ra * ra - rc * rc + d * d) / (2 * d)
    h = math.sqrt(ra * ra - x * x)
    u = (c - a) / d
    up = np.array([-u[1], u[0]])
    return a + x * u + h * up, a + x * u - h * up


def _same_branch(points: list[np.ndarray], expected: list[tuple[np.ndarray, ...]]) -> float:
    """Max distance of ``points`` from the branch of ``expected`` that the first one is on."""
    k = int(np.argmin([np.linalg.norm(points[0] - e) for e in expected[0]]))
    return max(float(np.linalg.norm(p - e[k])) for p, e in zip(points, expected, strict=True))


def _branch_equals_numeric(path: Path, motion: str, doc: dict, numeric: list[dict]) -> None:
    """The reference closed-form branch over the motion equals the numeric continuation."""
    ref = doc["closed_form"]["reference_branch"]
    closed = _frames(path, motion, "--branch", ref)
    assert len(closed) == len(numeric)
    for fa, fb in zip(numeric, closed, strict=True):
        assert fa["residual"] < 1e-9 and fb["residual"] < 1e-9
        for name, v in fa["variables"].items():
            assert abs(_wrap(v - fb["variables"][name])) < 1e-9, name
        for link, t in fa["links"].items():
            assert np.max(np.abs(np.array(t) - np.array(fb["links"][link]))) < 1e-9, link


# ----------------------------------------------------------------------------- four-bar
GROUND_CLOSED = """\
linkc: 1
name: GroundClosedFourBar
workbench: base
parameters: {g: 7, a: 2.5, b: 6, c: 4.5}
pairs:
  - type: rotational
    name: crankpivot
    variables: [phi]
    lower: {link: base, marker: {rotate: {axis: z, angle: 20deg}, translate: [1, 1, 0]}}
    upper: {link: crank, marker: {rotate: {axis: z, angle: -90deg}}}
  - type: rotational
    name: pinA
    variables: [qa]
    lower: {link: crank, marker: {translate: [0, -a, 0]}}
    upper: {link: coupler, marker: {rotate: {axis: z, angle: 45deg}}}
  - type: rotational
    name: pinB
    variables: [qb]
    lower: {link: coupler, marker: {translate: [b*cos(45deg), -b*sin(45deg), 0.3]}}
    upper: {link: rocker, marker: {translate: [c, 0, 0]}}
  - type: rotational            # closes the loop at the rocker's ground pivot
    name: rockerpivot
    variables: [qd]
    lower: {link: base, marker: {translate: [1 + g, 1, 0.3]}}
    upper: {link: rocker, marker: {rotate: {axis: z, angle: 30deg}}}
drive: {phi: 40deg}
motions:
  turn: {keyframes: [{phi: 0deg}, {phi: 360deg}], resolution: 72}
"""


def _rocker_pins(frames: list[dict]) -> tuple[list, list]:
    """Computed rocker pins B and their expected two options per frame (crank pin A from
    the crank angle: the crank's pin direction is at 20deg + phi)."""
    o, d = np.array([1.0, 1.0]), np.array([8.0, 1.0])
    got, expected = [], []
    for f in frames:
        phi = f["variables"]["phi"]
        a = o + 2.5 * np.array([math.cos(math.radians(20) + phi), math.sin(math.radians(20) + phi)])
        expected.append(_circles(a, 6.0, d, 4.5))
        got.append(_link_point(f, "rocker", [4.5, 0, 0])[:2])
    return got, expected


def test_four_bar_closed_at_its_ground_pivot(tmp_path):
    path = _model(tmp_path, "ground_closed", GROUND_CLOSED)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["phi"]
    (loop,) = doc["loops"]
    assert loop["pair"] == "rockerpivot" and loop["equations_non_redundant"] == 2
    assert sorted(loop["loop_variables"]) == ["qa", "qb"]
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["planar"]
    frames = _frames(path, "turn")
    assert len(frames) == 73
    got_pins, expected = _rocker_pins(frames)
    got = got_pins
    assert _same_branch(got, expected) < 1e-9  # one branch over the whole turn
    # the closing angle: the rocker's direction D -> B plus the marker's 30deg, continuous
    qd = np.array([f["variables"]["qd"] for f in frames])
    angle = np.array([math.atan2(b[1] - 1.0, b[0] - 8.0) for b in got]) + math.radians(30)
    assert np.max(np.abs(_wrap(qd - angle))) < 1e-9
    assert np.max(np.abs(np.diff(qd))) < 0.2  # no 2 pi jump where it passes 180deg
    assert qd.max() > math.pi > qd.min()
    _branch_equals_numeric(path, "turn", doc, frames)
    # transmission angles (between the links drawn from each joint to the next) over a turn
    res = run_cli(["sweep", path, "--param", "g=7..7:1", "--measure", "transmission:pinB",
                   "--measure", "transmission:rockerpivot", "--frames", "721", "-o", "-",
                   "--scheduler", "serial"])
    assert res.exit_code == 0, res.stderr
    header, row = res.stdout.strip().splitlines()[:2]
    got = dict(zip(header.split(","), map(float, row.split(",")), strict=True))
    phi = np.radians(np.linspace(0, 360, 721))
    o, dd = np.array([1.0, 1.0]), np.array([8.0, 1.0])
    pins_a = o + 2.5 * np.stack([np.cos(math.radians(20) + phi), np.sin(math.radians(20) + phi)], 1)
    k = int(np.argmin([np.linalg.norm(got_b - e) for got_b, e in zip([got_pins[0]] * 2,
                                                                      expected[0], strict=True)]))
    pins_b = np.array([_circles(a, 6.0, dd, 4.5)[k] for a in pins_a])

    def angle(p, q, r):
        u, v = q - p, r - p
        return np.arccos(np.sum(u * v, 1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1))

    at_b, at_d = angle(pins_b, pins_a, dd), angle(dd + 0 * pins_b, pins_b, o + 0 * pins_b)
    assert abs(got["transmission:pinB:min"] - at_b.min()) < 1e-9
    assert abs(got["transmission:pinB:max"] - at_b.max()) < 1e-9
    assert abs(got["transmission:rockerpivot:min"] - at_d.min()) < 1e-9
    assert abs(got["transmission:rockerpivot:max"] - at_d.max()) < 1e-9


def test_closing_angles_are_continuous_in_csv_and_kinematics(tmp_path):
    path = _model(tmp_path, "ground_closed", GROUND_CLOSED)
    csv = tmp_path / "turn.csv"
    assert run_cli(["animate", path, "--motion", "turn", "--csv", csv]).exit_code == 0
    header, *rows = csv.read_text().splitlines()
    k = header.split(",").index("qd")
    qd = np.array([float(r.split(",")[k]) for r in rows])
    assert np.max(np.abs(np.diff(qd))) < 0.2
    kin = _json(["kinematics", path, "--link", "rocker", "--drive", "phi=0..360deg",
                 "--frames", "37", "--json"])["frames"]
    qk = np.array([f["variables"]["qd"] for f in kin])
    assert np.max(np.abs(np.diff(qk))) < 0.3 and qk.max() > math.pi
    # the rocker's angular rate equals the closing angle's (its pivot is fixed)
    assert all(abs(f["angular_velocity"][2] - f["rates"]["qd"]) < 1e-9 for f in kin)


def test_closing_angle_is_reported_inside_its_limits(tmp_path):
    text = GROUND_CLOSED.replace(
        "    upper: {link: rocker, marker: {rotate: {axis: z, angle: 30deg}}}\n",
        "    upper: {link: rocker, marker: {rotate: {axis: z, angle: 30deg}}}\n"
        "    limits: {qd: [-300deg, -200deg]}\n")
    path = _model(tmp_path, "closing_limits", text)
    res = run_cli(["pose", path, "--json"])
    assert res.exit_code == 0 and "outside its limits" not in res.stderr
    pose = json.loads(res.stdout)
    qd = pose["variables"]["qd"]
    assert math.radians(-300) <= qd <= math.radians(-200)
    b = _link_point(pose, "rocker", [4.5, 0, 0])
    assert abs(_wrap(qd - math.atan2(b[1] - 1, b[0] - 8) - math.radians(30))) < 1e-12
    modes = _json(["modes", path, "--json"])
    assert modes["model_mode"] is not None and len(modes["modes"]) >= 1
    frames = _frames(path, "turn")
    q = np.array([f["variables"]["qd"] for f in frames])
    assert q[0] == frames[0]["variables"]["qd"] and math.radians(-300) <= q[0] <= -math.pi
    assert np.max(np.abs(np.diff(q))) < 0.2


# ------------------------------------------------------------ assembly inside the limits
DERIVED = """\
linkc: 1
name: DerivedFourBar
workbench: base
parameters: {s: 1.5, k: 3}
derived: {g: 4*s, a: s, b: k*s, c: 2.5*s, off: 15deg}
pairs:
  - {type: rotational, name: in, variables: [u], lower: base, upper: crank, pose: {u: off}}
  - type: rotational
    name: elbow
    variables: [v]
    lower: {link: crank, marker: {translate: [a, 0, 0]}}
    upper: coupler
    pose: {v: -off}
    limits: {v: [-170deg, 170deg]}
  - type: rotational
    name: knee
    variables: [w]
    lower: {link: coupler, marker: {translate: [b, 0, 0]}}
    upper: {link: rocker, marker: {translate: [c, 0, 0]}}
    pose: {w: 40deg}
  - type: rotational
    name: foot
    variables: [z1]
    lower: {link: base, marker: {translate: [g, 0, 0]}}
    upper: rocker
drive: {u: 10deg, v: 170deg, w: 100deg}
motions:
  turn: {keyframes: [{u: 0deg}, {u: 360deg}], resolution: 72}
"""


def test_assembly_takes_the_turn_of_an_angle_inside_its_limits(tmp_path):
    """Newton from the guess lands on v = 294deg; the same joint position is -66deg, inside
    [-170, 170] deg: the assembly, `pose` and `modes` report it there, with no warning."""
    path = _model(tmp_path, "derived", DERIVED)
    res = run_cli(["pose", path, "--json"])
    assert res.exit_code == 0 and "outside its limits" not in res.stderr
    pose = json.loads(res.stdout)
    v = pose["variables"]["v"]
    assert math.radians(-170) <= v <= math.radians(170)
    # independently: crank at 10 + 15 deg, coupler from A to the circle intersection B
    a = 1.5 * np.array([math.cos(math.radians(25)), math.sin(math.radians(25))])
    options = _circles(a, 4.5, np.array([6.0, 0.0]), 3.75)
    b = _link_point(pose, "rocker", [3.75, 0, 0])[:2]
    assert min(np.linalg.norm(b - o) for o in options) < 1e-9
    coupler = math.atan2(b[1] - a[1], b[0] - a[0])
    assert abs(_wrap(v - (coupler - math.radians(25) + math.radians(15)))) < 1e-9
    modes = _json(["modes", path, "--json"])
    assert len(modes["modes"]) == 2 and modes["model_mode"] is not None
    assert modes.get("outside_limits", 0) == 0
    assert all(math.radians(-170) <= m["variables"]["v"] <= math.radians(170)
               for m in modes["modes"])


# ----------------------------------------------------------------------- slider-cranks
INVERTED = """\
linkc: 1
name: InvertedSliderCrank
workbench: frame
parameters: {r: 3, d: 8, e: 0.5}
pairs:
  - type: rotational
    name: O
    variables: [phi]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [0, 0, -1]}}
    upper: crank
  - type: rotational
    name: A
    variables: [qa]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: block, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: rotational
    name: D
    variables: [psi]
    lower: {link: frame, marker: {origin: [d, 0, 0], z: [0, 0, -1]}}
    upper: guide
  - type: translational         # the block in the rocking guide closes the loop
    name: slot
    variables: [s]
    lower: {link: guide, marker: {rotate: {axis: y, angle: 90deg}, translate: [0, e, 0]}}
    upper: {link: block, marker: {matrix: [[0, 1, 0, 0], [0, 0, -1, 0], [-1, 0, 0, 0],
                                           [0, 0, 0, 1]]}}
drive: {phi: 30deg}
motions:
  turn: {keyframes: [{phi: 0deg}, {phi: 360deg}], resolution: 72}
"""


def test_inverted_slider_crank_closed_by_its_slide(tmp_path):
    path = _model(tmp_path, "inverted", INVERTED)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["phi"]
    assert doc["loops"][0]["pair"] == "slot" and doc["loops"][0]["equations_non_redundant"] == 2
    frames = _frames(path, "turn")
    d = np.array([8.0, 0.0, 0.0])
    angles = []
    for f in frames:
        a = _link_point(f, "crank", [3, 0, 0])
        assert abs(np.linalg.norm(a) - 3) < 1e-12 and abs(a[2]) < 1e-12
        assert np.linalg.norm(_link_point(f, "block", [0, 0, 0]) - a) < 1e-9
        # the slot line: through the guide's (0, e) along its x-axis; A on it
        t = np.array(f["links"]["guide"])
        p0, u = t[:3, :3] @ [0, 0.5, 0] + t[:3, 3], t[:3, 0]
        rel = a - p0
        assert np.linalg.norm(rel - (rel @ u) * u) < 1e-9
        assert abs(abs(f["variables"]["s"]) - math.sqrt(np.sum((a - d) ** 2) - 0.25)) < 1e-9
        angles.append(math.atan2(a[1], a[0]))
    steps = _wrap(np.diff(angles))  # the pin turns by the crank's steps (about -z)
    assert np.max(np.abs(np.abs(steps) - math.radians(5))) < 1e-9
    _branch_equals_numeric(path, "turn", doc, frames)


TILTED = """\
linkc: 1
name: TiltedGuideSlider
workbench: bed
parameters: {r: 2, l: 7, tilt: 30deg, off: 1.2}
pairs:
  - type: translational         # the slide first, on a guide tilted and offset
    name: guide
    variables: [s]
    lower: {link: bed, marker: [{rotate: {axis: z, angle: tilt}, translate: [0, off, 0]},
                                {rotate: {axis: y, angle: 90deg}}]}
    upper: {link: slide, marker: {rotate: {axis: y, angle: 90deg}}}
  - type: rotational
    name: wrist
    variables: [w]
    lower: slide
    upper: {link: rod, marker: {translate: [-l, 0, 0]}}
  - {type: rotational, name: main, variables: [phi], lower: bed, upper: crank}
  - type: rotational            # the crank pin closes the loop
    name: crankpin
    variables: [c]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: rod
actuated: [phi]
drive: {phi: 50deg}
motions:
  turn: {keyframes: [{phi: 0deg}, {phi: 360deg}], resolution: 72}
"""


def test_slider_first_on_a_tilted_offset_guide(tmp_path):
    path = _model(tmp_path, "tilted", TILTED)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["phi"]
    assert doc["loops"][0]["pair"] == "crankpin"
    p0 = np.array([0.0, 1.2])
    u = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])

    def wrists(phi: float) -> tuple[np.ndarray, ...]:
        c = 2 * np.array([math.cos(phi), math.sin(phi)])
        bq = u @ (p0 - c)
        disc = math.sqrt(bq * bq - (np.sum((p0 - c) ** 2) - 49))
        return tuple(p0 + t * u for t in (-bq + disc, -bq - disc))

    frames = _frames(path, "turn")
    got = [_link_point(f, "slide", [0, 0, 0])[:2] for f in frames]
    assert _same_branch(got, [wrists(f["variables"]["phi"]) for f in frames]) < 1e-9
    s = np.array([f["variables"]["s"] for f in frames])
    t = np.array([(g - p0) @ u for g in got])
    assert np.max(np.abs(np.abs(s - s[0]) - np.abs(t - t[0]))) < 1e-9
    _branch_equals_numeric(path, "turn", doc, frames)
    # the slide's velocity: dt/dphi = (W - C).C' / (u.(W - C)) along the guide
    kin = _json(["kinematics", path, "--link", "slide", "--set", "phi=50deg", "--json"])
    f = kin["frames"][0]
    phi = math.radians(50)
    c, dc = 2 * np.array([math.cos(phi), math.sin(phi)]), 2 * np.array([-math.sin(phi),
                                                                        math.cos(phi)])
    wv = _link_point(_json(["pose", path, "--json"]), "slide", [0, 0, 0])[:2]
    rate = (wv - c) @ dc / (u @ (wv - c))
    assert np.allclose(f["linear_velocity"], [*(rate * u), 0.0], atol=1e-9)
    assert abs(abs(f["rates"]["s"]) - abs(rate)) < 1e-9


# --------------------------------------------------------------------------- six-bars
STEPHENSON = """\
linkc: 1
name: StephensonThree
workbench: earth
parameters: {o2x: 5, o2y: 0.5, o3x: 1, o3y: -4, r: 1.6, ab: 5, ae_x: 2.5, ae_y: -1.5,
             rb: 3.5, ef: 3.8, f3: 3}
pairs:
  - type: rotational
    name: O2
    variables: [q_o2]
    lower: {link: earth, marker: {translate: [o2x, o2y, 0]}}
    upper: {link: rocker, marker: {rotate: {axis: z, angle: 180deg}}}
  - type: rotational
    name: B
    variables: [q_b]
    lower: {link: rocker, marker: {translate: [-rb, 0, 0]}}
    upper: {link: coupler, marker: {translate: [ab, 0, 0]}}
  - {type: rotational, name: O1, variables: [theta], lower: earth, upper: crank}
  - type: rotational
    name: A
    variables: [q_a]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: coupler
  - type: rotational
    name: O3
    variables: [q_o3]
    lower: {link: earth, marker: {translate: [o3x, o3y, 0]}}
    upper: {link: lever, marker: {rotate: {axis: z, angle: -60deg}}}
  - type: rotational
    name: F
    variables: [q_f]
    lower: {link: lever, marker: {translate: [f3, 0, 0]}}
    upper: {link: link_ef, marker: {translate: [ef, 0, 0]}}
  - type: rotational
    name: E
    variables: [q_e]
    lower: {link: coupler, marker: {translate: [ae_x, ae_y, 0]}}
    upper: link_ef
actuated: [theta]
drive: {theta: 70deg}
motions:
  turn: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
  part: {keyframes: [{theta: 0deg}, {theta: 200deg}], resolution: 40}
"""


def _stephenson(theta: np.ndarray, sign: int) -> tuple[np.ndarray, np.ndarray]:
    """Coupler pin B and point E (N, 2) of the four-bar O1-A-B-O2 on branch ``sign``."""
    o2 = np.array([5.0, 0.5])
    a = 1.6 * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    dv = o2 - a
    d = np.linalg.norm(dv, axis=1)
    x = (25 - 3.5**2 + d * d) / (2 * d)
    h = np.sqrt(25 - x * x)
    u = dv / d[:, None]
    up = np.stack([-u[:, 1], u[:, 0]], axis=1)
    b = a + x[:, None] * u + sign * h[:, None] * up
    ex = (b - a) / 5
    ey = np.stack([-ex[:, 1], ex[:, 0]], axis=1)
    return b, a + 2.5 * ex - 1.5 * ey


def test_stephenson_six_bar_locks_where_its_dyad_stretches(tmp_path):
    path = _model(tmp_path, "stephenson", STEPHENSON)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and [lp["pair"] for lp in doc["loops"]] == ["A", "E"]
    assert len(doc["closed_form"]["branches"]) == 4
    frames = _frames(path, "part")
    theta = np.array([f["variables"]["theta"] for f in frames])
    b = np.array([_link_point(f, "rocker", [-3.5, 0, 0])[:2] for f in frames])
    sign = min((1, -1), key=lambda sg: np.max(np.abs(_stephenson(theta, sg)[0] - b)))
    exp_b, exp_e = _stephenson(theta, sign)
    assert np.max(np.abs(exp_b - b)) < 1e-9
    e = np.array([_link_point(f, "link_ef", [0, 0, 0])[:2] for f in frames])
    assert np.max(np.abs(exp_e - e)) < 1e-9
    f_pin = np.array([_link_point(f, "lever", [3, 0, 0])[:2] for f in frames])
    assert np.max(np.abs(np.linalg.norm(f_pin - e, axis=1) - 3.8)) < 1e-9
    assert np.max(np.abs(np.linalg.norm(f_pin - [1, -4], axis=1) - 3)) < 1e-9
    _branch_equals_numeric(path, "part", doc, frames)
    # the full turn locks where |E O3| reaches |EF| - |FO3| = 0.8 (or the sum, 6.8)
    grid = np.radians(np.linspace(0, 360, 360001))
    de = np.linalg.norm(_stephenson(grid, sign)[1] - [1, -4], axis=1)
    bad = np.nonzero((de < 0.8) | (de > 6.8))[0]
    assert bad.size
    lock = math.degrees(grid[bad[0]])
    res = run_cli(["animate", path, "--motion", "turn", "--json", tmp_path / "t.json"])
    assert res.exit_code == 1
    m = re.search(r"locks at theta = ([0-9.]+)deg", res.stderr)
    assert m, res.stderr
    assert abs(float(m.group(1)) - lock) < 0.02


WATT = """\
linkc: 1
name: WattNoGuess
workbench: ground
parameters: {gx: 4, cr: 1.5, cp: 4, rk: 3, ex: 2, ey: 2, fx: 2, fy: -1.5, eg: 3, gf: 3}
pairs:
  - {type: rotational, name: F, variables: [q_f],
     lower: {link: rocker, marker: {translate: [fx, fy, 0]}},
     upper: {link: linkG, marker: {translate: [gf, 0, 0]}}}
  - {type: rotational, name: O2, variables: [q_o2],
     lower: {link: ground, marker: {translate: [gx, 0, 0]}}, upper: rocker}
  - {type: rotational, name: B, variables: [q_b],
     lower: {link: rocker, marker: {translate: [rk, 0, 0]}},
     upper: {link: cpl, marker: {translate: [cp, 0, 0]}}}
  - {type: rotational, name: O1, variables: [theta], lower: ground, upper: crank}
  - {type: rotational, name: A, variables: [q_a],
     lower: {link: crank, marker: {translate: [cr, 0, 0]}}, upper: cpl}
  - {type: rotational, name: G, variables: [q_g],
     lower: {link: linkE, marker: {translate: [eg, 0, 0]}}, upper: linkG}
  - {type: rotational, name: E, variables: [q_e],
     lower: {link: cpl, marker: {translate: [ex, ey, 0]}}, upper: linkE}
actuated: [theta]
drive: {theta: 60deg}
motions:
  turn: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
"""


def test_watt_six_bar_assembled_from_its_driver_alone(tmp_path):
    path = _model(tmp_path, "watt", WATT)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and [lp["pair"] for lp in doc["loops"]] == ["A", "E"]
    assert all(lp["equations_non_redundant"] == 2 for lp in doc["loops"])
    assert len(doc["closed_form"]["branches"]) == 4
    modes = _json(["modes", path, "--json"])
    assert len(modes["modes"]) == 4 and modes["model_mode"] is not None
    frames = _frames(path, "turn")
    got, expected = [], []
    for f in frames:
        th = f["variables"]["theta"]
        a = 1.5 * np.array([math.cos(th), math.sin(th)])
        expected.append(_circles(a, 4.0, np.array([4.0, 0.0]), 3.0))
        got.append(_link_point(f, "cpl", [4, 0, 0])[:2])
        e = _link_point(f, "cpl", [2, 2, 0])
        fp = _link_point(f, "rocker", [2, -1.5, 0])
        g = _link_point(f, "linkG", [0, 0, 0])
        assert abs(np.linalg.norm(g - e) - 3) < 1e-9 and abs(np.linalg.norm(g - fp) - 3) < 1e-9
    assert _same_branch(got, expected) < 1e-9
    _branch_equals_numeric(path, "turn", doc, frames)


# ----------------------------------------------------------------------------- spatial
RSCR = """\
linkc: 1
name: SkewRSCR
workbench: stand
parameters: {r: 1.5, l: 6, gx: 4, gy: 3, d: 2, h: 2.5}
pairs:
  - type: revolute
    name: input
    variables: [th]
    lower: {link: stand, marker: {origin: [0, 0, 0], z: [1, 1, 0]}}
    upper: crank
  - type: spherical
    name: ball
    variables: [b1, b2, b3]
    lower: {link: crank, marker: {origin: [r, 0, 0], z: [0, 1, 0]}}
    upper: {link: rod, marker: {rotate: {axis: x, angle: 90deg}}}
  - type: rotational
    name: output
    variables: [psi]
    lower: {link: stand, marker: {origin: [gx, gy, 0], z: [0, 0, 1]}}
    upper: {link: lever, marker: {rotate: {axis: z, angle: 25deg}}}
  - type: cylindrical
    name: sleeve
    variables: [cq, cs]
    lower: {link: lever, marker: {origin: [h, 0, 0], z: [1, 0, 0]}}
    upper: {link: rod, marker: {origin: [0, d, l], z: [0, 0, 1]}}
actuated: [th]
drive: {th: 10deg}
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""


def test_spatial_rscr_solved_numerically_over_a_turn(tmp_path):
    path = _model(tmp_path, "rscr", RSCR)
    doc = _json(["compile", path, "--closed-form"])
    assert doc["mobility"] == 1 and doc["loops"][0]["equations_non_redundant"] == 4
    assert not doc["closed_form"]["available"] and doc["closed_form"]["numeric_loops"] == [
        "sleeve"]
    frames = _frames(path, "turn")
    n = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    for f in frames:
        assert f["residual"] < 1e-9
        p = _link_point(f, "crank", [1.5, 0, 0])  # the ball's centre: on the input circle
        assert abs(np.linalg.norm(p) - 1.5) < 1e-12 and abs(p @ n) < 1e-12
        assert np.linalg.norm(_link_point(f, "rod", [0, 0, 0]) - p) < 1e-9
        # the sleeve's line: the lever's radial x-axis in the plane z = 0; the rod's marker
        # axis on it, at the distance d = 2 from the ball's centre
        t = np.array(f["links"]["lever"])
        q0, u = t[:3, 3], t[:3, 0]
        assert abs(q0 @ [0, 0, 1]) < 1e-12 and abs(u[2]) < 1e-12
        rel = p - q0
        assert abs(np.linalg.norm(rel - (rel @ u) * u) - 2) < 1e-9
    th = np.array([f["variables"]["th"] for f in frames])
    assert np.allclose(th, np.radians(np.arange(73) * 5), atol=1e-12)


BALL_TIP = """\
linkc: 1
name: PinnedPlanarArm
workbench: table
parameters: {l1: 3, l2: 4, l3: 3.5, px: 6, py: 2}
pairs:
  - type: rotational
    name: shoulder
    variables: [q1]
    lower: {link: table, marker: {rotate: {axis: z, angle: 90deg}}}
    upper: upperarm
  - type: rotational
    name: elbow
    variables: [q2]
    lower: {link: upperarm, marker: {translate: [l1, 0, 0]}}
    upper: forearm
  - type: rotational
    name: wrist
    variables: [q3]
    lower: {link: forearm, marker: {translate: [l2, 0, 0]}}
    upper: hand
  - type: spherical             # the 3R arm's tip on a ball joint in the table
    name: tip
    variables: [t1, t2, t3]
    lower: {link: table, marker: {translate: [px, py, 0]}}
    upper: {link: hand, marker: {translate: [l3, 0, 0]}}
actuated: [q1]
drive: {q1: -30deg}
motions:
  swing: {keyframes: [{q1: -60deg}, {q1: 0deg}], resolution: 30}
"""


def test_planar_three_r_chain_closed_to_ground_by_a_ball(tmp_path):
    path = _model(tmp_path, "ball_tip", BALL_TIP)
    doc = _compiled(path)
    (loop,) = doc["loops"]
    assert doc["mobility"] == 1 and loop["equations_generated"] == 3
    assert loop["equations_non_redundant"] == 2 and len(loop["redundant"]) == 1
    frames = _frames(path, "swing")
    got, expected = [], []
    for f in frames:
        angle = math.pi / 2 + f["variables"]["q1"]
        e = 3 * np.array([math.cos(angle), math.sin(angle)])
        assert np.linalg.norm(_link_point(f, "hand", [3.5, 0, 0]) - [6, 2, 0]) < 1e-9
        expected.append(_circles(e, 4.0, np.array([6.0, 2.0]), 3.5))
        got.append(_link_point(f, "hand", [0, 0, 0])[:2])
    assert _same_branch(got, expected) < 1e-9
    _branch_equals_numeric(path, "swing", doc, frames)


SPHERICAL = """\
linkc: 1
name: OffsetSphericalQuad
workbench: housing
parameters: {a0: 70deg, a1: 20deg, a2: 60deg, a3: 50deg, cx: 3, cy: -2, cz: 1}
pairs:
  - type: rotational
    name: drive_shaft
    variables: [th]
    lower: {link: housing, marker: {origin: [cx, cy, cz], z: [0, 0, 1]}}
    upper: crank
  - type: rotational
    name: out_shaft
    variables: [ph]
    lower: {link: housing, marker: {origin: [cx, cy, cz], z: [0, -sin(a0), cos(a0)]}}
    upper: {link: follower, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: rotational
    name: fpin
    variables: [qf]
    lower: {link: follower, marker: {origin: [0, 0, 0], z: [0, sin(a3), cos(a3)]}}
    upper: coupler
  - type: rotational
    name: cpin
    variables: [qc]
    lower: {link: crank, marker: {rotate: {axis: x, angle: a1}}}
    upper: {link: coupler, marker: {rotate: {axis: y, angle: a2}}}
actuated: [th]
drive: {th: 30deg}
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""


def test_spherical_four_bar_off_the_origin(tmp_path):
    path = _model(tmp_path, "spherical", SPHERICAL)
    doc = _compiled(path)
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["spherical"]
    frames = _frames(path, "turn")
    a1, a2 = math.radians(20), math.radians(60)
    z3 = np.array([0, -math.sin(math.radians(70)), math.cos(math.radians(70))])
    for f in frames:
        th = f["variables"]["th"]
        # the crank pin's axis: at a1 from z, turned by th about z (crank frame = Rz(th))
        u1 = np.array([math.sin(a1) * math.sin(th), -math.sin(a1) * math.cos(th), math.cos(a1)])
        crank = np.array(f["links"]["crank"])[:3, :3]
        assert np.allclose(crank @ [0, -math.sin(a1), math.cos(a1)], u1, atol=1e-12)
        follower = np.array(f["links"]["follower"])[:3, :3]
        u2 = follower @ [0, math.sin(math.radians(50)), math.cos(math.radians(50))]
        assert abs(u2 @ z3 - math.cos(math.radians(50))) < 1e-12
        assert abs(u1 @ u2 - math.cos(a2)) < 1e-9
        for link in ("crank", "coupler", "follower"):
            assert np.allclose(np.array(f["links"][link])[:3, 3], [3, -2, 1], atol=1e-9)
    _branch_equals_numeric(path, "turn", doc, frames)


BENNETT = """\
linkc: 1
name: BennettLoop
workbench: ground
parameters: {a1: 3, a2: 4, al1: 30deg, al2: asin(4*sin(30deg)/3)}
pairs:
  - {type: rotational, name: J1, variables: [q1], lower: ground, upper: L1}
  - type: rotational
    name: J2
    variables: [q2]
    lower: {link: L1, marker: [{translate: [a1, 0, 0]}, {rotate: {axis: x, angle: al1}}]}
    upper: L2
  - type: rotational
    name: J3
    variables: [q3]
    lower: {link: L2, marker: [{translate: [a2, 0, 0]}, {rotate: {axis: x, angle: al2}}]}
    upper: L3
  - type: rotational
    name: J4
    variables: [q4]
    lower: {link: L3, marker: [{translate: [a1, 0, 0]}, {rotate: {axis: x, angle: al1}}]}
    upper: {link: ground, marker: [{rotate: {axis: x, angle: -al2}}, {translate: [-a2, 0, 0]}]}
actuated: [q1]
drive: {q1: 50deg}
motions:
  turn: {keyframes: [{q1: 0deg}, {q1: 360deg}], resolution: 72}
"""


def test_bennett_linkage_is_mobile_although_overconstrained(tmp_path):
    """Four skew revolutes (Grubler: mobility -2) with Bennett's proportions move with one
    freedom: tan(q1/2) tan(q2/2) = sin((al2 + al1)/2) / sin((al2 - al1)/2)."""
    path = _model(tmp_path, "bennett", BENNETT)
    doc = _compiled(path)
    (loop,) = doc["loops"]
    assert doc["mobility"] == 1 and loop["equations_non_redundant"] == 2
    assert loop["redundancy_residual"] < 1e-9
    al1, al2 = math.radians(30), math.asin(4 * math.sin(math.radians(30)) / 3)
    ratio = math.sin((al2 + al1) / 2) / math.sin((al2 - al1) / 2)
    frames = _frames(path, "turn")
    for f in frames:
        q1, q2 = f["variables"]["q1"], f["variables"]["q2"]
        if abs(math.cos(q1 / 2)) > 1e-3 and abs(math.cos(q2 / 2)) > 1e-3:
            assert abs(math.tan(q1 / 2) * math.tan(q2 / 2) - ratio) < 1e-8 * ratio
        assert abs(_wrap(f["variables"]["q3"] + q1)) < 1e-9  # the opposite joint mirrors
    _branch_equals_numeric(path, "turn", doc, frames)


def _cylinder_closed(closing: bool) -> str:
    """GROUND_CLOSED with the rocker's pivot at the height hz, and a cylindrical pair at
    that pivot (``closing``) or at the crank pin A (in the spanning tree)."""
    text = GROUND_CLOSED.replace("parameters: {g: 7, a: 2.5, b: 6, c: 4.5}",
                                 "parameters: {g: 7, a: 2.5, b: 6, c: 4.5, hz: 0.9}")
    text = text.replace("marker: {translate: [1 + g, 1, 0.3]}", "marker: {translate: "
                        "[1 + g, 1, hz]}")
    if closing:
        old, new = ("  - type: rotational            # closes the loop at the rocker's ground "
                    "pivot\n    name: rockerpivot\n    variables: [qd]",
                    "  - type: cylindrical\n    name: rockerpivot\n    variables: [qd, zd]")
    else:
        old, new = ("  - type: rotational\n    name: pinA\n    variables: [qa]",
                    "  - type: cylindrical\n    name: pinA\n    variables: [qa, za]")
    assert old in text and "hz]" in text
    return text.replace(old, new)


def test_four_bar_with_a_cylindrical_pair_in_closed_form(tmp_path):
    """A cylindrical pair (its slide along the common axis) in a planar loop: at the rocker's
    pivot closing the loop, or at the crank pin in the tree. The motion is the revolute
    four-bar's; the slide is the height difference the loop leaves, 0.3 - hz (the rocker's
    origin is 0.3 above the coupler's, the pivot's marker at hz): its closed form is that
    constant, also after --param hz=2."""
    for closing, slide, sign in ((True, "zd", 1), (False, "za", -1)):
        path = _model(tmp_path, f"cylinder_{slide}", _cylinder_closed(closing))
        doc = _compiled(path)
        assert doc["mobility"] == 1 and [u["method"] for u in doc["closed_form"]["units"]] == [
            "planar"]
        frames = _frames(path, "turn")
        got, expected = _rocker_pins(frames)
        assert _same_branch(got, expected) < 1e-9
        assert max(abs(f["variables"][slide] - sign * (0.3 - 0.9)) for f in frames) < 1e-9
        _branch_equals_numeric(path, "turn", doc, frames)
        ref = str(doc["closed_form"]["reference_branch"])
        for extra in ([], ["--branch", ref]):
            pose = _json(["pose", path, "--param", "hz=2", "--set", "phi=123deg", "--json",
                          *extra])
            assert abs(pose["variables"][slide] - sign * (0.3 - 2)) < 1e-9
            assert pose["residual"] < 1e-9


def test_planar_three_r_chain_closed_by_a_slot(tmp_path):
    """The 3R arm's hand slides in a slot of the table (x = 6) keeping its orientation:
    the translational closing pair leaves one freedom; an RRP dyad in closed form."""
    text = BALL_TIP.replace(
        """  - type: spherical             # the 3R arm's tip on a ball joint in the table
    name: tip
    variables: [t1, t2, t3]
    lower: {link: table, marker: {translate: [px, py, 0]}}
    upper: {link: hand, marker: {translate: [l3, 0, 0]}}""",
        """  - type: translational
    name: tip
    variables: [t1]
    lower: {link: table, marker: [{translate: [px, py, 0]}, {rotate: {axis: x, angle: -90deg}}]}
    upper: {link: hand, marker: [{translate: [l3, 0, 0]}, {rotate: {axis: z, angle: 30deg}},
                                 {rotate: {axis: x, angle: -90deg}}]}""")
    assert "translational" in text
    path = _model(tmp_path, "slot_tip", text)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and doc["loops"][0]["equations_non_redundant"] == 2
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["planar"]
    frames = _frames(path, "swing")
    for f in frames:
        hand = np.array(f["links"]["hand"])
        assert abs(math.atan2(hand[1, 0], hand[0, 0]) - math.radians(-30)) < 1e-9
        tip = _link_point(f, "hand", [3.5, 0, 0])
        assert abs(tip[0] - 6) < 1e-9
        angle = math.pi / 2 + f["variables"]["q1"]
        elbow = 3 * np.array([math.cos(angle), math.sin(angle), 0])
        wrist = tip - 3.5 * np.array([math.cos(math.radians(-30)), math.sin(math.radians(-30)), 0])
        assert abs(np.linalg.norm(wrist - elbow) - 4) < 1e-9
        assert abs(abs(f["variables"]["t1"] - frames[0]["variables"]["t1"])
                   - abs(tip[1] - _link_point(frames[0], "hand", [3.5, 0, 0])[1])) < 1e-9
    _branch_equals_numeric(path, "swing", doc, frames)


def test_far_guess_warning_names_the_mode(tmp_path: Path) -> None:
    """A four-bar whose drive: guesses for the loop angles are far from every assembly
    (theta2 = 170deg, theta3 = 100deg) assembles and says which of the modes it is in."""
    source = (Path(__file__).resolve().parent.parent / "models/fourbar.yaml").read_text()
    guess = "drive:\n  theta1: 45deg\n  theta2: 0.40727\n  theta3: -2.21875\n"
    assert guess in source
    model = tmp_path / "far.yaml"
    model.write_text(source.replace(guess, "drive:\n  theta1: 45deg\n  theta2: 170deg\n"
                                           "  theta3: 100deg\n"))
    res = run_cli(["pose", str(model), "--json"])
    assert res.exit_code == 0, res.stderr
    warning = " ".join(res.stderr.split())
    assert "assembled far from its drive: guess (theta2, theta3" in warning
    found = re.search(r"it is in mode (\d) of the 2 found", warning)
    assert found is not None, warning
    modes = run_cli(["modes", str(model), "--set", "theta1=45deg", "--json"])
    assert modes.exit_code == 0, modes.stderr
    listed = json.loads(modes.stdout)["modes"]
    assert len(listed) == 2
    pose = json.loads(res.stdout)["variables"]
    k = int(found.group(1))
    assert abs(listed[k]["variables"]["theta2"] - pose["theta2"]) < 1e-9


def test_guess_for_a_loop_closing_variable_is_flagged(tmp_path: Path) -> None:
    """A drive: value for the closing pair's own variable (here the four-bar's theta4 at the
    pair that closes the loop) is not a guess linkc can use: a located warning says so, and
    the pose is the one without it."""
    source = (Path(__file__).resolve().parent.parent / "models/fourbar.yaml").read_text()
    guess = "  theta3: -2.21875\n"
    assert guess in source
    model = tmp_path / "extra_guess.yaml"
    model.write_text(source.replace(guess, guess + "  theta4: 1.0\n"))
    res = run_cli(["pose", str(model), "--json"])
    assert res.exit_code == 0, res.stderr
    line = source[: source.index(guess)].count("\n") + 2
    assert f"extra_guess.yaml:{line}:3: warning: drive: 'theta4' is a variable of the " \
           "loop-closing pair" in res.stderr
    plain = run_cli(["pose", str(Path(__file__).resolve().parent.parent /
                                 "models/fourbar.yaml"), "--json"])
    assert json.loads(plain.stdout)["variables"] == json.loads(res.stdout)["variables"]


TILTED_CRANK = """\
linkc: 1
name: TiltedCrank
workbench: base
parameters: {a: 12, b: 4, c: 11, d: 9}
pairs:
  - type: rotational
    variables: [crank]
    lower: {link: base, marker: {rotate: {axis: z, angle: 20deg}}}
    upper: arm
  - type: rotational
    variables: [u]
    lower: {link: arm, marker: {translate: [b, 0, 0]}}
    upper: bar
  - type: rotational
    variables: [v]
    lower: {link: bar, marker: {translate: [c, 0, 0]}}
    upper: lever
  - type: rotational
    variables: [w]
    lower: {link: base, marker: {translate: [a, 0, 0]}}
    upper: {link: lever, marker: {translate: [d, 0, 0]}}
drive: {crank: 60deg, u: 0.3, v: -2.0}
motions:
  turn: {keyframes: [{crank: 0deg}, {crank: 360deg}], resolution: 36}
"""


def test_a_constant_marker_angle_is_printed_as_itself(tmp_path):
    """A 20deg marker turn reads ``crank + pi/9`` in the closed form (it was
    ``crank + atan(sin(pi/9)/cos(pi/9))``); the closed-form branch still equals the numeric
    motion, and the crank pin sits at 20deg + crank on a circle of radius b."""
    path = _model(tmp_path, "tilted", TILTED_CRANK)
    doc = _compiled(path)
    text = json.dumps(doc)  # the loops' solved forms and the closed form
    assert "crank + pi/9" in text
    assert "atan(" not in text
    numeric = _frames(path, "turn")
    _branch_equals_numeric(path, "turn", doc, numeric)
    for frame in numeric:
        pin = _link_point(frame, "bar", [0, 0, 0])
        angle = math.radians(20) + frame["variables"]["crank"]
        assert np.allclose(pin[:2], [4 * math.cos(angle), 4 * math.sin(angle)], atol=1e-9)


def test_api_refuses_values_that_are_not_finite(tmp_path):
    """From Python, a NaN or infinite driving value or parameter is an ArgumentError naming
    it (it was a SolveError about 'the implicit equations' of a model without any, at
    'crank = nandeg'); motions refuse such keyframes the same way."""
    import pytest

    import linkc
    from linkc.errors import ArgumentError
    from linkc.numeric.motion import motion_from_keyframes
    from linkc.numeric.pose import solve_pose

    lk = linkc.compile_file(_model(tmp_path, "tilted", TILTED_CRANK))
    for values, params, name in (({"crank": math.nan}, None, "crank"),
                                 ({"crank": -math.inf}, None, "crank"),
                                 ({"crank": 0.3}, {"b": math.inf}, "b")):
        with pytest.raises(ArgumentError, match=f"'{name}' must be a finite number"):
            solve_pose(lk, values, params)
    with pytest.raises(ArgumentError, match="finite"):
        motion_from_keyframes(lk, [{"crank": 0.0}, {"crank": math.nan}], frames=5)
    assert solve_pose(lk, {"crank": 0.3}).residual < 1e-12

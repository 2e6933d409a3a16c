"""Fresh multi-loop and unusual mechanisms (none of them in models/): a Whitworth quick
return (a rotating guide, two loops each closed by a prismatic pair), an elliptic trammel
and a Scotch yoke (double sliders), a Watt and a Stephenson six-bar closed at other pairs
than the bundled ones, an eight-bar (three loops), an overconstrained double parallelogram,
and spatial loops with passive freedoms (a double RSSR). Each is compiled (mobility, loops,
non-redundant equations, loop variables), solved over a full crank turn with ``animate``
(numeric continuation and the closed-form branches), posed with ``pose`` and differentiated
with ``kinematics``; every number is checked against geometry recomputed here with numpy
(circle and line intersections, central finite differences), not by calling linkc."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from conftest import run_cli
from fresh_cli import TAU
from fresh_cli import cli_json as _json
from fresh_cli import compiled as _compiled
from fresh_cli import model_file as _model
from fresh_cli import motion_frames as _frames
from fresh_cli import wrap as _wrap
from robot_clients import requires_mujoco


# ----------------------------------------------------------------------------- helpers
def _pt(frame: dict, link: str, point=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A point given in ``link``'s frame, in ground coordinates."""
    t = np.array(frame["links"][link])
    return t[:3, :3] @ np.asarray(point, dtype=float) + t[:3, 3]


def _circles(a, ra: float, c, rc: float) -> tuple[np.ndarray, np.ndarray]:
    """The two intersections (+ left of a->c, - right) of circles (a, ra), (c, rc) in 2D."""
    a, c = np.asarray(a, float)[:2], np.asarray(c, float)[:2]
    d = np.linalg.norm(c - a)
    x = (ra * ra - rc * rc + d * d) / (2 * d)
    h = math.sqrt(ra * ra - x * x)
    u = (c - a) / d
    up = np.array([-u[1], u[0]])
    return a + x * u + h * up, a + x * u - h * up


def _on_branch(got: list, options: list) -> float:
    """Max distance of ``got`` from the option (index fixed by the first frame) of
    ``options``: one assembly branch kept through the whole motion."""
    k = int(np.argmin([np.linalg.norm(got[0] - o) for o in options[0]]))
    return max(float(np.linalg.norm(g - o[k])) for g, o in zip(got, options, strict=True))


def _same_frames(fa: list[dict], fb: list[dict], tol: float = 1e-9) -> None:
    assert len(fa) == len(fb)
    for a, b in zip(fa, fb, strict=True):
        assert a["residual"] < tol and b["residual"] < tol
        for name, v in a["variables"].items():
            assert abs(_wrap(v - b["variables"][name])) < tol, name
        for link, t in a["links"].items():
            assert np.max(np.abs(np.array(t) - np.array(b["links"][link]))) < tol, link


def _reference_branch_is_numeric(path: Path, motion: str, doc: dict, numeric: list) -> None:
    """The closed form's reference branch over the motion equals the numeric motion."""
    _same_frames(numeric, _frames(path, motion, "--branch", doc["closed_form"]["reference_branch"]))


def _continuous(frames: list[dict], step: float, names) -> None:
    """No angle of ``names`` jumps between frames by more than a few driver steps (no
    branch flip, no 2 pi wrap inside the motion)."""
    for name in names:
        v = np.array([f["variables"][name] for f in frames])
        assert np.max(np.abs(np.diff(v))) < 6 * step, name


def _velocity(path: Path, link: str, point, driver: str, value: float) -> np.ndarray:
    doc = _json(["kinematics", path, "--link", link, "--point", ",".join(map(str, point)),
                 "--set", f"{driver}={value!r}", "--rate", f"{driver}=1", "--json"])
    return np.array(doc["frames"][0]["linear_velocity"])


# ----------------------------------------------------------------------------- Whitworth
WHITWORTH = """\
linkc: 1
name: Whitworth
workbench: bed
parameters: {r: 3, d: 1.2, c: 2.5, l: 6, h: 1.5}
pairs:
  - type: revolute                # the rotating guide first, its marker turned
    name: guide_pivot
    variables: [psi]
    lower: {link: bed, marker: {translate: [0, -d, 0]}}
    upper: {link: guide, marker: {rotate: {axis: z, angle: 90deg}}}
  - {type: revolute, name: crank_pivot, variables: [th], lower: bed, upper: crank}
  - type: revolute
    name: pin
    variables: [qa]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: block, marker: {rotate: {axis: z, angle: -40deg}}}
  - type: prismatic               # the block slides along the guide: closes loop 1
    name: slot
    variables: [s]
    lower: {link: guide, marker: [{rotate: {axis: z, angle: -90deg}},
                                  {rotate: {axis: y, angle: 90deg}}]}
    upper: {link: block, marker: {rotate: {axis: y, angle: 90deg}}}
  - type: revolute
    name: tail
    variables: [qc]
    lower: {link: guide, marker: {translate: [0, c, 0]}}
    upper: {link: rod}
  - type: revolute
    name: wrist
    variables: [qd]
    lower: {link: rod, marker: {translate: [l, 0, 0]}}
    upper: {link: ram, marker: {translate: [0.5, 0, 0]}}
  - type: prismatic               # the ram on its horizontal way: closes loop 2
    name: ramway
    variables: [x]
    lower: {link: bed, marker: [{translate: [0, h, 0]}, {rotate: {axis: y, angle: -90deg}}]}
    upper: {link: ram, marker: {rotate: {axis: y, angle: -90deg}}}
actuated: [th]
drive: {th: 30deg}
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""
W_R, W_D, W_C, W_L, W_H = 3.0, 1.2, 2.5, 6.0, 1.5


def _whitworth(th: float, sign: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Crank pin A, guide tail C (on the guide's ray O4 -> A) and wrist D (on y = h, the
    root with the sign ``sign`` of D_x - C_x)."""
    o4 = np.array([0.0, -W_D])
    a = W_R * np.array([math.cos(th), math.sin(th)])
    c = o4 + W_C * (a - o4) / np.linalg.norm(a - o4)
    d = np.array([c[0] + sign * math.sqrt(W_L**2 - (W_H - c[1]) ** 2), W_H])
    return a, c, d


def test_whitworth_quick_return_two_prismatic_closures(tmp_path):
    path = _model(tmp_path, "whitworth", WHITWORTH)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["th"]
    assert [lp["pair"] for lp in doc["loops"]] == ["slot", "ramway"]
    assert [lp["equations_non_redundant"] for lp in doc["loops"]] == [2, 2]
    assert sorted(doc["loop_variables"]) == ["psi", "qa", "qc", "qd"]
    assert len(doc["closed_form"]["branches"]) == 4
    frames = _frames(path, "turn")
    assert len(frames) == 73
    sign = 1 if _pt(frames[0], "rod", [W_L, 0, 0])[0] > _pt(frames[0], "guide", [0, W_C, 0])[0] \
        else -1
    for f in frames:
        a, c, d = _whitworth(f["variables"]["th"], sign)
        assert np.linalg.norm(_pt(f, "block")[:2] - a) < 1e-9
        assert np.linalg.norm(_pt(f, "guide", [0, W_C, 0])[:2] - c) < 1e-9
        assert np.linalg.norm(_pt(f, "ram", [0.5, 0, 0])[:2] - d) < 1e-9
        assert abs(abs(f["variables"]["s"]) - np.linalg.norm(a - [0, -W_D])) < 1e-9
        assert np.allclose(np.array(f["links"]["ram"])[:3, :3], np.eye(3), atol=1e-12)
    _continuous(frames, math.radians(5), ["psi", "qa", "qc", "qd"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    # the guide turns all the way round (Whitworth: d < r): its angle grows by one turn
    psi = np.unwrap([f["variables"]["psi"] for f in frames])
    assert abs(psi[-1] - psi[0] - TAU) < 1e-9
    # the ram's speed against central differences of the recomputed wrist
    for th in (0.3, 1.9, 4.4):
        eps = 1e-6
        fd = (_whitworth(th + eps, sign)[2] - _whitworth(th - eps, sign)[2]) / (2 * eps)
        v = _velocity(path, "ram", (0.5, 0, 0), "th", th)
        assert np.max(np.abs(v[:2] - fd)) < 1e-8 and abs(v[2]) < 1e-12
        # the acceleration at a unit crank rate: second central differences (h = 1e-4)
        h = 1e-4
        fdd = (_whitworth(th + h, sign)[2] - 2 * _whitworth(th, sign)[2]
               + _whitworth(th - h, sign)[2]) / h**2
        acc = _json(["kinematics", path, "--link", "ram", "--order", "2", "--set",
                     f"th={th!r}", "--json"])["frames"][0]["linear_acceleration"]
        assert np.max(np.abs(np.array(acc[:2]) - fdd)) < 1e-6


# ----------------------------------------------------------------------------- overconstrained
PARALLELOGRAMS = """\
linkc: 1
name: DoubleParallelogram
workbench: base
parameters: {r: 2, g1: 3, g2: 5}
pairs:
  - {type: revolute, name: P1, variables: [a1], lower: base, upper: c1}
  - type: revolute
    name: Q1
    variables: [b1]
    lower: {link: c1, marker: {translate: [r, 0, 0]}}
    upper: deck
  - type: revolute
    name: P2
    variables: [a2]
    lower: {link: base, marker: {translate: [g1, 0, 0]}}
    upper: c2
  - type: revolute
    name: Q2
    variables: [b2]
    lower: {link: c2, marker: {translate: [r, 0, 0]}}
    upper: {link: deck, marker: {translate: [g1, 0, 0]}}
  - type: revolute                # a third, parallel crank: a redundant loop
    name: P3
    variables: [a3]
    lower: {link: base, marker: {translate: [g2, 0, 0]}}
    upper: {link: c3, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: revolute
    name: Q3
    variables: [b3]
    lower: {link: c3, marker: {translate: [0, -r, 0]}}
    upper: {link: deck, marker: {translate: [g2, 0, 0]}}
drive: {a1: 60deg}
motions:
  turn: {keyframes: [{a1: 60deg}, {a1: 420deg}], resolution: 72}
"""


def test_double_parallelogram_is_mobile_and_keeps_its_branch(tmp_path):
    """Grubler gives 0 (5 links, 6 revolutes); the third crank repeats the first loop's
    motion, so its loop adds one independent equation, not two: mobility 1. Least squares
    from the guess (a1 = 60deg, the rest 0) lands next to the folded pose a1 = 0, where
    both parallelograms can turn into antiparallelograms: closed there to 1e-12, the
    Jacobian's lost singular values are about 1e-6, and the point was taken for a generic
    one (rank decided there: 'negative mobility: pair Q2 imposes 2 independent
    constraints but the driving variables a1, b1, a2 can satisfy only 1')."""
    path = _model(tmp_path, "parallelograms", PARALLELOGRAMS)
    doc = _json(["compile", path])
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["a1"]
    assert doc["driving_variables"]["a1"] == 1.0471975511965979  # the drive: value
    assert [lp["pair"] for lp in doc["loops"]] == ["Q2", "Q3"]
    assert [lp["equations_non_redundant"] for lp in doc["loops"]] == [2, 1]
    assert doc["loops"][1]["redundancy_residual"] < 1e-9
    # one mode: the antiparallelogram does not fit the third crank
    assert len(_json(["modes", path, "--json"])["modes"]) == 1
    frames = _frames(path, "turn")
    for f in frames:  # the deck translates: every crank stays parallel to the first
        a1 = f["variables"]["a1"]
        tip = 2 * np.array([math.cos(a1), math.sin(a1)])
        for link, (x, y) in {"c1": (2, 0), "c2": (2, 0), "c3": (0, -2)}.items():
            base = {"c1": 0.0, "c2": 3.0, "c3": 5.0}[link]
            assert np.linalg.norm(_pt(f, link, [x, y, 0])[:2] - tip - [base, 0]) < 1e-9
        assert np.allclose(np.array(f["links"]["deck"])[:3, :3], np.eye(3), atol=1e-9)
    # through both folded poses (a1 = 180deg, 360deg) on the parallelogram branch
    _continuous(frames, math.radians(5), ["a1", "b1", "a2", "a3"])
    # the deck's velocity is the crank tip's: 2 (-sin a1, cos a1)
    for a1 in (0.4, 2.0, 5.0):
        v = _velocity(path, "deck", (1, 1, 0), "a1", a1)
        assert np.max(np.abs(v - [-2 * math.sin(a1), 2 * math.cos(a1), 0])) < 1e-9


# ----------------------------------------------------------------------------- double sliders
TRAMMEL = """\
linkc: 1
name: Trammel
workbench: table
parameters: {L: 5, px: 2}
pairs:
  - type: prismatic
    name: xslot
    variables: [u]
    lower: {link: table, marker: {rotate: {axis: y, angle: 90deg}}}
    upper: {link: shoeX, marker: {rotate: {axis: y, angle: 90deg}}}
  - {type: revolute, name: hinge_x, variables: [phi], lower: shoeX, upper: bar}
  - type: revolute
    name: hinge_y
    variables: [w]
    lower: {link: bar, marker: {translate: [L, 0, 0]}}
    upper: {link: shoeY, marker: {rotate: {axis: z, angle: 30deg}}}
  - type: prismatic               # the second shoe in the y slot closes the loop
    name: yslot
    variables: [v]
    lower: {link: table, marker: {rotate: {axis: x, angle: -90deg}}}
    upper: {link: shoeY, marker: {rotate: {axis: x, angle: -90deg}}}
actuated: [phi]
drive: {phi: 40deg}
motions:
  turn: {keyframes: [{phi: 10deg}, {phi: 370deg}], resolution: 72}
"""


def test_elliptic_trammel_driven_by_its_bar(tmp_path):
    """Both shoes start at 0 (no guess for u, v): the bar's point at px traces the
    ellipse x = -(L - px) cos(phi), y = px sin(phi)."""
    path = _model(tmp_path, "trammel", TRAMMEL)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["phi"]
    assert doc["loops"][0]["pair"] == "yslot"
    assert doc["loops"][0]["equations_non_redundant"] == 2
    assert sorted(doc["loops"][0]["loop_variables"]) == ["u", "w"]
    frames = _frames(path, "turn")
    for f in frames:
        phi = f["variables"]["phi"]
        want = np.array([-3 * math.cos(phi), 2 * math.sin(phi)])
        assert np.linalg.norm(_pt(f, "bar", [2, 0, 0])[:2] - want) < 1e-9
        assert abs(f["variables"]["u"] + 5 * math.cos(phi)) < 1e-9
        assert abs(abs(f["variables"]["v"]) - abs(5 * math.sin(phi))) < 1e-9
        assert abs(_pt(f, "shoeY")[0]) < 1e-9 and abs(_pt(f, "shoeX")[1]) < 1e-9
    _continuous(frames, math.radians(5), ["w"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    out = tmp_path / "trace.json"
    res = run_cli(["animate", path, "--motion", "turn", "--trace", "bar:2,0,0", "--json", out])
    assert res.exit_code == 0, res.stderr
    trace = np.array(json.loads(out.read_text())["traces"]["bar:2,0,0"])
    assert trace.shape == (73, 3)
    assert np.max(np.abs(trace[:, 0] ** 2 / 9 + trace[:, 1] ** 2 / 4 - 1)) < 1e-12
    for phi in (0.2, 2.5, 4.0):
        v = _velocity(path, "bar", (2, 0, 0), "phi", phi)
        assert np.max(np.abs(v - [3 * math.sin(phi), 2 * math.cos(phi), 0])) < 1e-9


YOKE = """\
linkc: 1
name: ScotchYoke
workbench: frame
parameters: {r: 1.5, off: 1.5}
pairs:
  - type: prismatic               # the yoke on the frame's x way
    name: way
    variables: [x]
    lower: {link: frame, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: yoke, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
  - type: prismatic               # the block in the yoke's vertical slot, off its origin
    name: slot
    variables: [s]
    lower: {link: yoke, marker: {origin: [off, 0, 0], z: [0, 1, 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [0, 1, 0]}}
  - {type: revolute, name: shaft, variables: [th], lower: frame, upper: crank}
  - type: revolute                # the crank pin closes the loop
    name: crankpin
    variables: [qp]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: block, marker: {rotate: {axis: z, angle: 15deg}}}
actuated: [th]
drive: {th: 0}
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""


def test_scotch_yoke_closed_at_its_crank_pin(tmp_path):
    """x = r cos(th) - off exactly (simple harmonic), s = r sin(th); the pin angle keeps
    the block from turning: qp = 15deg - th (mod 2 pi)."""
    path = _model(tmp_path, "yoke", YOKE)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["th"]
    assert doc["loops"][0]["pair"] == "crankpin"
    assert doc["loops"][0]["equations_non_redundant"] == 2
    frames = _frames(path, "turn")
    for f in frames:
        th = f["variables"]["th"]
        assert abs(f["variables"]["x"] - (1.5 * math.cos(th) - 1.5)) < 1e-9
        assert abs(f["variables"]["s"] - 1.5 * math.sin(th)) < 1e-9
        assert abs(_wrap(f["variables"]["qp"] - math.radians(15) + th)) < 1e-9
    _continuous(frames, math.radians(5), ["qp"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    for th in (0.3, 2.0, 5.5):
        v = _velocity(path, "yoke", (0, 0, 0), "th", th)
        assert np.max(np.abs(v - [-1.5 * math.sin(th), 0, 0])) < 1e-9


# ----------------------------------------------------------------------------- eight-bar
EIGHT = """\
linkc: 1
name: EightBar
workbench: Frame
parameters: {crank: 1.5, ab: 4, rk: 3, eg: 3, gf: 3, hk: 3.5, ko: 3}
pairs:
  - type: revolute
    name: O1
    variables: [theta]
    lower: {link: Frame, marker: {translate: [-1, 0.5, 0]}}
    upper: {link: Crank, marker: {rotate: {axis: z, angle: -90deg}}}
  - type: revolute
    name: A
    variables: [q_a]
    lower: {link: Crank, marker: {translate: [0, -crank, 0]}}
    upper: {link: plate_ABE, marker: {translate: [1, 1, 0]}}
  - type: revolute
    name: B
    variables: [q_b]
    lower: {link: plate_ABE, marker: {translate: [1 + ab, 1, 0]}}
    upper: {link: Rocker2, marker: {translate: [-rk, 0, 0]}}
  - type: revolute                # closes the four-bar at the rocker's ground pivot
    name: O2
    variables: [q_o2]
    lower: {link: Frame, marker: {translate: [3, 0.5, 0]}}
    upper: {link: Rocker2, marker: {rotate: {axis: z, angle: 180deg}}}
  - type: revolute
    name: E
    variables: [q_e]
    lower: {link: plate_ABE, marker: {translate: [3, 3, 0]}}
    upper: {link: tri_EGH}
  - type: revolute
    name: F
    variables: [q_f]
    lower: {link: Rocker2, marker: {translate: [-2, 1.5, 0]}}
    upper: {link: bar_FG, marker: {rotate: {axis: z, angle: 45deg}}}
  - type: revolute                # closes the Watt dyad in its middle
    name: G
    variables: [q_g]
    lower: {link: tri_EGH, marker: {translate: [eg, 0, 0]}}
    upper: {link: bar_FG, marker: [{rotate: {axis: z, angle: 45deg}}, {translate: [gf, 0, 0]}]}
  - type: revolute
    name: O3
    variables: [q_o3]
    lower: {link: Frame, marker: {translate: [1.5, 6, 0]}}
    upper: {link: lever_K}
  - type: revolute
    name: H
    variables: [q_h]
    lower: {link: tri_EGH, marker: {translate: [1.5, 0.8, 0]}}
    upper: {link: bar_HK}
  - type: revolute                # the third loop: a dyad H-K-O3 from the Watt link
    name: K
    variables: [q_k]
    lower: {link: bar_HK, marker: {translate: [hk, 0, 0]}}
    upper: {link: lever_K, marker: {translate: [ko, 0, 0]}}
actuated: [theta]
drive: {theta: 0}
motions:
  turn: {keyframes: [{theta: 0deg}, {theta: 360deg}], resolution: 72}
"""
E_O1, E_O2, E_O3 = np.array([-1.0, 0.5]), np.array([3.0, 0.5]), np.array([1.5, 6.0])


def _turned(v) -> np.ndarray:
    """The rotation (2x2) taking the x-axis to the direction of ``v``."""
    c, s = np.asarray(v, float) / np.linalg.norm(v)
    return np.array([[c, -s], [s, c]])


def _eight(th: float, signs, hk: float = 3.5, ko: float = 3.0) -> dict[str, np.ndarray] | None:
    """Pins B, G, K of the eight-bar on the dyad branches ``signs`` (+1: left of the
    line between the dyad's ends); None where a dyad cannot close."""
    a = E_O1 + 1.5 * np.array([math.cos(th), math.sin(th)])
    out = {}
    try:
        b = _circles(a, 4.0, E_O2, 3.0)[(1 - signs[0]) // 2]
        e = a + _turned(b - a) @ [2, 2]
        f = E_O2 + _turned(b - E_O2) @ [2, -1.5]
        g = _circles(e, 3.0, f, 3.0)[(1 - signs[1]) // 2]
        h = e + _turned(g - e) @ [1.5, 0.8]
        k = _circles(h, hk, E_O3, ko)[(1 - signs[2]) // 2]
    except ValueError:  # math.sqrt of a negative number: out of reach
        return None
    out.update(B=b, G=g, K=k)
    return out


def _eight_points(frame: dict) -> dict[str, np.ndarray]:
    return {"B": _pt(frame, "Rocker2", [-3, 0, 0])[:2],
            "G": _pt(frame, "tri_EGH", [3, 0, 0])[:2],
            "K": _pt(frame, "bar_HK", [3.5, 0, 0])[:2]}


def _which(points: dict, th: float) -> tuple[int, int, int] | None:
    """The dyad branches whose recomputed pins are ``points`` (to 1e-9)."""
    for signs in [(s1, s2, s3) for s1 in (1, -1) for s2 in (1, -1) for s3 in (1, -1)]:
        want = _eight(th, signs)
        if want and all(np.linalg.norm(points[k] - want[k]) < 1e-9 for k in want):
            return signs
    return None


def test_eight_bar_modes_branches_and_a_full_turn(tmp_path):
    """Three loops (closed at a ground pivot, in the middle of a dyad, at a dyad's far
    pin), markers turned and offset, no guess but the driver. At theta = 0 six of the
    eight dyad-branch combinations close: linkc modes finds exactly those, the closed
    form's branches are those six (two fail as out of reach), and the two modes that
    can turn the crank all the way (B left of A->O2, G right of E->F) keep their
    branches over a full turn, numerically and in closed form."""
    path = _model(tmp_path, "eight", EIGHT)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["theta"]
    assert [lp["pair"] for lp in doc["loops"]] == ["O2", "G", "K"]
    assert all(lp["equations_non_redundant"] == 2 for lp in doc["loops"])
    assert len(doc["closed_form"]["branches"]) == 8
    real = {s for s in [(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)]
            if _eight(0.0, s) is not None}
    assert len(real) == 6
    listing = _json(["modes", path, "--json"])
    modes = listing["modes"]
    found = [_which(_eight_points(m), 0.0) for m in modes]
    assert None not in found and set(found) == real and len(found) == 6
    # the velocity of the last pin K at the model's pose against central differences
    own = found[listing["model_mode"]]
    eps = 1e-6
    fd = (_eight(eps, own)["K"] - _eight(-eps, own)["K"]) / (2 * eps)
    v = _velocity(path, "bar_HK", (3.5, 0, 0), "theta", 0.0)
    assert np.max(np.abs(v[:2] - fd)) < 1e-8
    # other lengths of the last dyad (--param): the pose is carried over in its mode
    moved = _json(["pose", path, "--param", "hk=3.2", "--param", "ko=2.8", "--json"])
    want = _eight(0.0, own, hk=3.2, ko=2.8)
    got = {"B": _pt(moved, "Rocker2", [-3, 0, 0])[:2], "G": _pt(moved, "tri_EGH", [3, 0, 0])[:2],
           "K": _pt(moved, "bar_HK", [3.2, 0, 0])[:2]}
    assert all(np.linalg.norm(got[k] - want[k]) < 1e-9 for k in want)
    by_branch = {}
    for k in range(8):
        res = run_cli(["pose", path, "--branch", str(k), "--json"])
        if res.exit_code == 0:
            by_branch[k] = _which(_eight_points(json.loads(res.stdout)), 0.0)
        else:
            assert "loops closed by pairs 'O2', 'G', 'K' cannot close" in res.stderr
    assert set(by_branch.values()) == real and len(by_branch) == 6
    full_turn = [k for k, s in enumerate(found) if s[:2] == (1, -1)]
    assert len(full_turn) == 2
    for k in full_turn:
        frames = _frames(path, "turn", "--mode", str(k))
        assert len(frames) == 73
        for f in frames:
            assert _which(_eight_points(f), f["variables"]["theta"]) == found[k]
        _continuous(frames, math.radians(5), ["q_a", "q_b", "q_e", "q_f", "q_h", "q_o3"])
        branch = next(j for j, s in by_branch.items() if s == found[k])
        _same_frames(frames, _frames(path, "turn", "--branch", str(branch)))
    # forth and back over almost two turns each way: the branch is kept throughout
    out = tmp_path / "keys.json"
    res = run_cli(["animate", path, "--keyframe", "theta=0", "--keyframe", "theta=400deg",
                   "--keyframe", "theta=-300deg", "--resolution", "40", "--mode",
                   str(full_turn[0]), "--json", out])
    assert res.exit_code == 0, res.stderr
    keys = json.loads(out.read_text())["frames"]
    assert len(keys) == 81
    assert all(_which(_eight_points(f), f["variables"]["theta"]) == found[full_turn[0]]
               for f in keys)


# ----------------------------------------------------------------------------- spatial, passive
TWIN_RSSR = """\
linkc: 1
name: TwinRSSR
workbench: stand
parameters: {r: 1, l1: 4, l2: 2.6, k1: 2, k2: 1.5}
pairs:
  - type: revolute
    name: input
    variables: [th]
    lower: {link: stand, marker: {origin: [0, 0, 0], z: [0, 0, 1]}}
    upper: crank
  - type: spherical
    name: s1
    variables: [a1, b1, c1]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: rod1
  - type: revolute
    name: out1
    variables: [psi1]
    lower: {link: stand, marker: {origin: [3, 0, 1], z: [0, 1, 0]}}
    upper: rocker1
  - type: spherical
    name: t1
    variables: [d1, e1, f1]
    lower: {link: rocker1, marker: {translate: [k1, 0, 0]}}
    upper: {link: rod1, marker: {translate: [0, 0, l1]}}
  - type: spherical
    name: s2
    variables: [a2, b2, c2]
    lower: {link: crank, marker: {translate: [-r, 0, 0]}}
    upper: {link: rod2, marker: {rotate: {axis: y, angle: 90deg}}}
  - type: revolute
    name: out2
    variables: [psi2]
    lower: {link: stand, marker: {origin: [-2, 1, -1], z: [1, 1, 0]}}
    upper: rocker2
  - type: spherical
    name: t2
    variables: [d2, e2, f2]
    lower: {link: rocker2, marker: {translate: [k2, 0, 0]}}
    upper: {link: rod2, marker: {translate: [l2, 0, 0]}}
actuated: [th]
freeze: [c1, c2]
drive: {th: 20deg}
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""
#: per rocker: pivot, axis, the x-axis of MakeHomogenousMatrix[pivot, axis], arm, rod length
#: and on which side of the crank its rod hangs
TWIN = [(np.array([3.0, 0, 1]), np.array([0, 1.0, 0]), np.array([-1.0, 0, 0]), 2.0, 4.0, 1),
        (np.array([-2.0, 1, -1]), np.array([1.0, 1, 0]) / math.sqrt(2),
         np.array([-1.0, 1, 0]) / math.sqrt(2), 1.5, 2.6, -1)]


def _rocker_pins(th: float, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The two pins of rocker ``k`` at ``|pin - crank pin| = rod``: the circle of the
    pin, ``o + arm (cos psi x + sin psi y)``, meets the sphere about the crank pin where
    ``A cos psi + B sin psi + C = 0``."""
    o, z, x, arm, rod, side = TWIN[k]
    y = np.cross(z, x)
    p = side * np.array([math.cos(th), math.sin(th), 0.0])
    w = o - p
    a, b, c = 2 * arm * (w @ x), 2 * arm * (w @ y), w @ w + arm * arm - rod * rod
    base, half = math.atan2(b, a), math.acos(-c / math.hypot(a, b))
    return tuple(o + arm * (math.cos(s) * x + math.sin(s) * y)
                 for s in (base + half, base - half))


def test_twin_rssr_with_frozen_rod_spins(tmp_path):
    """One crank drives two rockers through two ball-ended rods (two loops, closed at the
    rockers' balls). Mobility 3 (the crank and both rods' spins about their own axes);
    freeze: [c1, c2] leaves 1, the spins fixed at 0: each rod's x-axis (rod2: its z-axis)
    stays horizontal, as Rz(a) Rx(b) Rz(0) about the crank's pin frame says."""
    bare = _model(tmp_path, "twin_free", TWIN_RSSR.replace("freeze: [c1, c2]\n", ""))
    res = run_cli(["compile", bare])
    assert res.exit_code == 1
    assert "its mobility is 3 but 1 variable(s) are actuated, so c1, c2" in res.stderr
    path = _model(tmp_path, "twin", TWIN_RSSR)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["th"]
    assert doc["frozen"] == {"c1": 0.0, "c2": 0.0}
    assert [lp["pair"] for lp in doc["loops"]] == ["t1", "t2"]
    assert [lp["equations_non_redundant"] for lp in doc["loops"]] == [3, 3]
    assert [u["method"] for u in doc["closed_form"]["units"]] == ["rssr", "rssr"]
    frames = _frames(path, "turn")
    assert len(frames) == 73
    for k, (rocker, rod, axis) in enumerate([("rocker1", "rod1", 0), ("rocker2", "rod2", 2)]):
        got = [_pt(f, rocker, [TWIN[k][3], 0, 0]) for f in frames]
        assert _on_branch(got, [_rocker_pins(f["variables"]["th"], k) for f in frames]) < 1e-9
        for f in frames:
            assert abs(np.array(f["links"][rod])[2, axis]) < 1e-9
    _continuous(frames, math.radians(5), ["psi1", "psi2", "a1", "b1", "a2", "b2"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    for th in (0.5, 3.0):  # rocker 2's pin velocity against central differences
        pins = _rocker_pins(th, 1)
        f = _json(["pose", path, "--set", f"th={th!r}", "--json"])
        j = int(np.argmin([np.linalg.norm(_pt(f, "rocker2", [1.5, 0, 0]) - q) for q in pins]))
        eps = 1e-6
        fd = (_rocker_pins(th + eps, 1)[j] - _rocker_pins(th - eps, 1)[j]) / (2 * eps)
        v = _velocity(path, "rocker2", (1.5, 0, 0), "th", th)
        assert np.max(np.abs(v - fd)) < 1e-8


# ----------------------------------------------------------------------------- six-bars
STEPHENSON = """\
linkc: 1
name: StephensonFar
workbench: Base
parameters: {o2x: 4, o3x: 1, o3y: 6, crank: 1.5, coupler: 4, rocker: 3, ex: 2, ey: 2.5,
             eg: 3.5, go3: 2.5}
pairs:
  - type: revolute                # the dyad hangs from the third pivot first
    name: O3
    variables: [q_o3]
    lower: {link: Base, marker: {translate: [o3x, o3y, 0]}}
    upper: {link: Lever, marker: [{rotate: {axis: z, angle: 120deg}}, {translate: [go3, 0, 0]}]}
  - type: revolute
    name: G
    variables: [q_g]
    lower: {link: Lever, marker: {rotate: {axis: z, angle: 120deg}}}
    upper: {link: Link_EG, marker: {translate: [-eg, 0, 0]}}
  - {type: revolute, name: O1, variables: [theta], lower: Base, upper: Crank}
  - type: revolute
    name: A
    variables: [q_a]
    lower: {link: Crank, marker: {translate: [crank, 0, 0]}}
    upper: {link: Plate, marker: {rotate: {axis: z, angle: -90deg}}}
  - type: revolute
    name: B
    variables: [q_b]
    lower: {link: Plate, marker: [{rotate: {axis: z, angle: -90deg}}, {translate: [coupler, 0, 0]}]}
    upper: {link: Rocker, marker: {translate: [rocker, 0, 0]}}
  - type: revolute                # closes the four-bar at the rocker's ground pivot
    name: O2
    variables: [q_o2]
    lower: {link: Base, marker: {translate: [o2x, 0, 0]}}
    upper: Rocker
  - type: revolute                # closes the dyad at the coupler point
    name: E
    variables: [q_e]
    lower: {link: Plate, marker: [{rotate: {axis: z, angle: -90deg}}, {translate: [ex, ey, 0]}]}
    upper: Link_EG
actuated: [theta]
drive: {theta: 60deg, q_a: 3, q_b: -3, q_g: 2.5, q_o3: -2}
motions:
  turn: {keyframes: [{theta: 60deg}, {theta: 420deg}], resolution: 72}
"""
S_O2, S_O3 = np.array([4.0, 0.0]), np.array([1.0, 6.0])


def _stephenson(th: float, signs) -> tuple[np.ndarray, np.ndarray] | None:
    """Pins B and G of the Stephenson six-bar on the dyad branches ``signs``."""
    a = 1.5 * np.array([math.cos(th), math.sin(th)])
    try:
        b = _circles(a, 4.0, S_O2, 3.0)[(1 - signs[0]) // 2]
        e = a + _turned(b - a) @ [2, 2.5]
        return b, _circles(e, 3.5, S_O3, 2.5)[(1 - signs[1]) // 2]
    except ValueError:
        return None


def _stephenson_pins(frame: dict) -> tuple[np.ndarray, np.ndarray]:
    return _pt(frame, "Rocker", [3, 0, 0])[:2], _pt(frame, "Lever")[:2]


def test_stephenson_six_bar_assembled_from_far_guesses(tmp_path):
    """Guesses for every loop variable far from any closure (the crank held at 60deg):
    least squares and the restarts that sample only the variables not in drive: found
    nothing (all of them were given: 256 copies of the same start), so the actuator was
    let go and the loops closed at theta = 73deg on the four-bar branch that exists only
    from 73 to 252deg; the way back to 60deg stopped at once ('the drive: values cannot
    be reached on the assembly branch (stopped at 6% of the way)'). The restarts now
    sample the given variables too before the actuator is let go."""
    path = _model(tmp_path, "stephenson", STEPHENSON)
    checked = run_cli(["check", path])
    assert checked.exit_code == 0 and "cannot be reached" not in checked.stderr
    assert "assembled far from its drive: guess (q_a, q_b, q_g, q_o3 moved" in checked.stderr
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["theta"]
    assert abs(doc["driving_variables"]["theta"] - math.radians(60)) < 1e-15
    assert [lp["pair"] for lp in doc["loops"]] == ["O2", "E"]
    assert all(lp["equations_non_redundant"] == 2 for lp in doc["loops"])
    signs = [(s1, s2) for s1 in (1, -1) for s2 in (1, -1)]
    real = [s for s in signs if _stephenson(math.radians(60), s) is not None]
    assert len(real) == 2
    modes = _json(["modes", path, "--json"])["modes"]
    assert len(modes) == 2
    frames = _frames(path, "turn")
    assert len(frames) == 73
    which = [s for s in real if np.allclose(np.hstack(_stephenson_pins(frames[0])),
                                             np.hstack(_stephenson(math.radians(60), s)),
                                             atol=1e-9)]
    assert len(which) == 1 and which[0][0] == 1  # the branch that turns all the way
    for f in frames:
        b, g = _stephenson(f["variables"]["theta"], which[0])
        got_b, got_g = _stephenson_pins(f)
        assert np.linalg.norm(got_b - b) < 1e-9 and np.linalg.norm(got_g - g) < 1e-9
    _continuous(frames, math.radians(5), ["q_o3", "q_g", "q_a", "q_b"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    # a pose far from the reference stays on its branch (the other one exists there too)
    assert _stephenson(3.5, (-1, which[0][1])) is not None
    for extra in ([], ["--branch", str(doc["closed_form"]["reference_branch"])]):
        far = _json(["pose", path, "--set", "theta=3.5", "--json", *extra])
        b, g = _stephenson(3.5, which[0])
        got_b, got_g = _stephenson_pins(far)
        assert np.linalg.norm(got_b - b) < 1e-9 and np.linalg.norm(got_g - g) < 1e-9
    for th in (1.0, 3.5):
        eps = 1e-6
        fd = (_stephenson(th + eps, which[0])[1] - _stephenson(th - eps, which[0])[1]) / (2 * eps)
        v = _velocity(path, "Lever", (0, 0, 0), "theta", th)
        assert np.max(np.abs(v[:2] - fd)) < 1e-8


WATT_TWO = """\
linkc: 1
name: WattTwo
workbench: base-plate
parameters: {c: 1.2, cp1: 3.5, rk: 2.5, rc: 2, cp2: 4, out: 3}
pairs:
  - type: revolute
    name: Joint-O3
    variables: [phi_out]
    lower: {link: base-plate, marker: {translate: [6, 1, 0]}}
    upper: {link: out-rocker, marker: {rotate: {axis: z, angle: 200deg}}}
  - {type: revolute, name: Joint-O1, variables: [th], lower: base-plate, upper: crank.1}
  - type: revolute
    name: Joint-A
    variables: [qa]
    lower: {link: crank.1, marker: {translate: [c, 0, 0]}}
    upper: {link: coupler.1}
  - type: revolute
    name: Joint-O2
    variables: [qr]
    lower: {link: base-plate, marker: {translate: [3, 0, 0]}}
    upper: {link: mid.rocker, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: revolute                # closes the first four-bar at the coupler pin
    name: Joint-B
    variables: [qb]
    lower: {link: coupler.1, marker: {translate: [cp1, 0, 0]}}
    upper: {link: mid.rocker, marker: {translate: [0, rk, 0]}}
  - type: revolute
    name: Joint-C
    variables: [qc]
    lower: {link: mid.rocker, marker: {translate: [rc, 0, 0]}}
    upper: {link: coupler.2}
  - type: revolute                # closes the second four-bar at the output pin
    name: Joint-D
    variables: [qd]
    lower: {link: coupler.2, marker: {translate: [cp2, 0, 0]}}
    upper: {link: out-rocker, marker: {translate: [out, 0, 0]}}
actuated: [th]
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""
W2_O2, W2_O3 = np.array([3.0, 0.0]), np.array([6.0, 1.0])


def _watt_two(th: float, signs) -> tuple[np.ndarray, np.ndarray]:
    """Pins B and D of the two four-bars in series (C a quarter turn clockwise from B
    about O2)."""
    a = 1.2 * np.array([math.cos(th), math.sin(th)])
    b = _circles(a, 3.5, W2_O2, 2.5)[(1 - signs[0]) // 2]
    v = (b - W2_O2) / 2.5
    c = W2_O2 + 2 * np.array([v[1], -v[0]])
    return b, _circles(c, 4.0, W2_O3, 3.0)[(1 - signs[1]) // 2]


def _watt_two_pins(frame: dict) -> np.ndarray:
    return np.hstack([_pt(frame, "mid.rocker", [0, 2.5, 0])[:2],
                      _pt(frame, "out-rocker", [3, 0, 0])[:2]])


def test_watt_two_with_no_guess_at_all(tmp_path):
    """Two four-bars in series through a ternary rocker, no drive: at all (every variable
    starts at 0), dashed and dotted names, loops closed at a coupler pin and an output
    pin. All four dyad-branch combinations turn the crank fully: modes, closed-form
    branches and the numeric motion against the recomputed pins."""
    path = _model(tmp_path, "watt_two", WATT_TWO)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["th"]
    assert [lp["pair"] for lp in doc["loops"]] == ["Joint-B", "Joint-D"]
    assert len(doc["closed_form"]["branches"]) == 4
    signs = [(s1, s2) for s1 in (1, -1) for s2 in (1, -1)]
    listing = _json(["modes", path, "--set", "th=0", "--json"])
    modes = listing["modes"]
    got = {tuple(_watt_two_pins(m)) for m in modes}
    assert len(modes) == 4
    # the modes found from Halton starts give their angles within (-pi, pi] (Newton had
    # landed on qc = 387.48deg, phi_out = 181.64deg); the model's own keeps its values
    for k, m in enumerate(modes):
        if k != listing["model_mode"]:
            assert all(-math.pi < m["variables"][v] <= math.pi
                       for v in ("phi_out", "qa", "qr", "qc")), m["variables"]
    own = _json(["pose", path, "--set", "th=0", "--json"])["variables"]
    assert modes[listing["model_mode"]]["variables"] == own
    for s in signs:
        want = np.hstack(_watt_two(0.0, s))
        assert min(np.max(np.abs(np.array(g) - want)) for g in got) < 1e-9
    frames = _frames(path, "turn")
    first = _watt_two_pins(frames[0])
    own = min(signs, key=lambda s: np.max(np.abs(np.hstack(_watt_two(0.0, s)) - first)))
    for f in frames:
        want = np.hstack(_watt_two(f["variables"]["th"], own))
        assert np.max(np.abs(_watt_two_pins(f) - want)) < 1e-9
    _continuous(frames, math.radians(5), ["phi_out", "qa", "qr", "qc"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    seen = set()
    for k in range(4):  # every closed-form branch stays on one combination all the way
        closed = _frames(path, "turn", "--branch", str(k))
        pins = _watt_two_pins(closed[0])
        s = min(signs, key=lambda s: np.max(np.abs(np.hstack(_watt_two(0.0, s)) - pins)))
        seen.add(s)
        for f in closed:
            want = np.hstack(_watt_two(f["variables"]["th"], s))
            assert np.max(np.abs(_watt_two_pins(f) - want)) < 1e-9
    assert seen == set(signs)


# ----------------------------------------------------------------------------- inverted
OSCILLATING = """\
linkc: 1
name: OscillatingGuide
workbench: ground
parameters: {r: 2, d: 5}
pairs:
  - {type: revolute, name: crank-axle, variables: [th], lower: ground, upper: crank}
  - type: revolute
    name: crank-pin
    variables: [qp]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: sleeve, marker: {rotate: {axis: z, angle: 70deg}}}
  - type: prismatic               # the guide slides through the sleeve (a moving slide)
    name: sleeve-slide
    variables: [s]
    lower: {link: sleeve, marker: {rotate: {axis: x, angle: 90deg}}}
    upper: {link: guide, marker: [{translate: [0, 0, 0]}, {rotate: {axis: x, angle: 90deg}}]}
    limits: {s: [0, 20]}
  - type: revolute                # closes at the guide's ground pivot
    name: guide-pivot
    variables: [psi]
    lower: {link: ground, marker: {translate: [d, 0, 0]}}
    upper: {link: guide, marker: {translate: [0, 0, 0]}}
actuated: [th]
drive: {th: 0}
motions:
  turn: {keyframes: [{th: 0deg}, {th: 360deg}], resolution: 72}
"""


def _guide_angle(th: float) -> float:
    """Direction angle of the crank pin A = 2 (cos th, sin th) seen from the pivot (5, 0)."""
    return math.atan2(2 * math.sin(th), 2 * math.cos(th) - 5)


def test_oscillating_guide_slide_on_a_moving_link_kept_in_its_limits(tmp_path):
    """Inverted slider-crank: the guide slides through a sleeve on the crank pin (the
    prismatic pair between two moving links), the loop closed at the guide's ground
    pivot; limits s in [0, 20] leave one of the two closed-form branches. The guide
    oscillates: its angular velocity against central differences of atan2."""
    path = _model(tmp_path, "oscillating", OSCILLATING)
    doc = _compiled(path)
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["th"]
    assert doc["loops"][0]["pair"] == "guide-pivot"
    assert sorted(doc["loops"][0]["loop_variables"]) == ["qp", "s"]
    frames = _frames(path, "turn")
    for f in frames:
        th = f["variables"]["th"]
        a = 2 * np.array([math.cos(th), math.sin(th)])
        assert np.linalg.norm(_pt(f, "sleeve")[:2] - a) < 1e-9
        assert np.linalg.norm(_pt(f, "guide")[:2] - [5, 0]) < 1e-9
        assert abs(f["variables"]["s"] - np.linalg.norm(a - [5, 0])) < 1e-9  # inside limits
        # T_sleeve_guide = Rx(90) Tz(s) Rx(-90) = a shift by -s along y: the guide's y-axis
        # points from the pivot to A
        up = np.array(f["links"]["guide"])[:2, 1]
        assert np.linalg.norm(up - (a - [5, 0]) / np.linalg.norm(a - [5, 0])) < 1e-9
    _continuous(frames, math.radians(5), ["qp", "psi"])
    _reference_branch_is_numeric(path, "turn", doc, frames)
    for th in (0.5, 2.0, 4.0):
        eps = 1e-6
        fd = (_guide_angle(th + eps) - _guide_angle(th - eps)) / (2 * eps)
        got = _json(["kinematics", path, "--link", "guide", "--set", f"th={th!r}", "--json"])
        w = got["frames"][0]["angular_velocity"]
        assert abs(w[2] - fd) < 1e-8 and abs(w[0]) < 1e-12 and abs(w[1]) < 1e-12


def _ram_driven() -> str:
    """WHITWORTH driven by its ram: the ram's way defined before the rod, so the wrist
    closes the second loop and the ram's slide x can be actuated."""
    text = WHITWORTH.replace("actuated: [th]\ndrive: {th: 30deg}", "actuated: [x]\ndrive: {x: -6}")
    start = text.index("  - type: prismatic               # the ram")
    ram = text[start : text.index("actuated:")]
    text = text.replace(ram, "")
    tail = text.index("  - type: revolute\n    name: tail")
    return text[:tail] + ram + text[tail:]


def test_whitworth_driven_backwards_by_its_ram(tmp_path):
    """actuated: [x]: the crank, the guide and the block follow the ram. The ram's origin
    is at (0, h) + x Ry(-90) e_z = (-x, h); the guide's tail C is on the circles about
    the wrist D (rod l) and the pivot O4 (arm c); the crank pin A where the guide's line
    meets the crank circle: 2 x 2 = 4 closed-form branches."""
    path = _model(tmp_path, "ram_driven", _ram_driven())
    doc = _compiled(path)
    assert doc["mobility"] == 1 and doc["driving_variables"] == {"x": -6.0}
    assert [lp["pair"] for lp in doc["loops"]] == ["slot", "wrist"]
    assert sorted(doc["loop_variables"]) == ["psi", "qa", "qc", "th"]
    assert len(doc["closed_form"]["branches"]) == 4
    res = run_cli(["animate", path, "--drive", "x=-6..-3.5", "--frames", "26", "--json",
                   tmp_path / "ram.json"])
    assert res.exit_code == 0, res.stderr
    frames = json.loads((tmp_path / "ram.json").read_text())["frames"]
    o4 = np.array([0.0, -W_D])
    got_c, want_c, got_a, want_a = [], [], [], []
    for f in frames:
        d = np.array([-f["variables"]["x"] + 0.5, W_H])
        assert np.linalg.norm(_pt(f, "ram", [0.5, 0, 0])[:2] - d) < 1e-9
        got_c.append(_pt(f, "guide", [0, W_C, 0])[:2])
        want_c.append(_circles(d, W_L, o4, W_C))
        u = (got_c[-1] - o4) / W_C  # A = o4 + t u with |A| = r
        t0, disc = -(o4 @ u), math.sqrt((o4 @ u) ** 2 - o4 @ o4 + W_R**2)
        want_a.append((o4 + (t0 + disc) * u, o4 + (t0 - disc) * u))
        got_a.append(_pt(f, "block")[:2])
    assert _on_branch(got_c, want_c) < 1e-9 and _on_branch(got_a, want_a) < 1e-9
    _continuous(frames, 0.1, ["th", "psi", "qa", "qc"])


def _twin_rsur() -> str:
    """TWIN_RSSR with universal pairs at the rockers (their second axis across each rod):
    the rods' spins are no longer idle."""
    text = TWIN_RSSR.replace("freeze: [c1, c2]\n", "")
    for k in ("1", "2"):
        text = text.replace(
            f"  - type: spherical\n    name: t{k}\n    variables: [d{k}, e{k}, f{k}]",
            f"  - type: universal\n    name: t{k}\n    variables: [d{k}, e{k}]")
    return text.replace("upper: {link: rod2, marker: {translate: [l2, 0, 0]}}",
                        "upper: {link: rod2, marker: {rotate: {axis: z, angle: 90deg}, "
                        "translate: [l2, 0, 0]}}")


def test_twin_rsur_spins_fixed_by_universal_pairs(tmp_path):
    """Mobility 1 with no freeze: (9 tree variables, 4 + 4 independent equations); each
    rod's cross axis (rod1: x, rod2: y) stays perpendicular to its rocker's axis; the
    pins are the RSSR's. No closed form (solved numerically): the numeric motion over a
    turn and the velocities against central differences."""
    path = _model(tmp_path, "twin_rsur", _twin_rsur())
    doc = _json(["compile", path])
    assert doc["mobility"] == 1 and list(doc["driving_variables"]) == ["th"]
    assert doc["frozen"] == {}
    assert [lp["equations_non_redundant"] for lp in doc["loops"]] == [4, 4]
    assert sorted(doc["loop_variables"]) == sorted(
        ["psi1", "c1", "b1", "a1", "psi2", "c2", "b2", "a2"])
    frames = _frames(path, "turn")
    assert len(frames) == 73
    for k, (rocker, rod, cross) in enumerate([("rocker1", "rod1", 0), ("rocker2", "rod2", 1)]):
        got = [_pt(f, rocker, [TWIN[k][3], 0, 0]) for f in frames]
        assert _on_branch(got, [_rocker_pins(f["variables"]["th"], k) for f in frames]) < 1e-9
        for f in frames:
            assert abs(np.array(f["links"][rod])[:3, cross] @ TWIN[k][1]) < 1e-9
    _continuous(frames, math.radians(5), ["psi1", "psi2", "a1", "b1", "c1", "a2", "b2", "c2"])
    for th in (0.5, 3.0):
        pins = _rocker_pins(th, 0)
        f = _json(["pose", path, "--set", f"th={th!r}", "--json"])
        j = int(np.argmin([np.linalg.norm(_pt(f, "rocker1", [2, 0, 0]) - q) for q in pins]))
        eps = 1e-6
        fd = (_rocker_pins(th + eps, 0)[j] - _rocker_pins(th - eps, 0)[j]) / (2 * eps)
        v = _velocity(path, "rocker1", (2, 0, 0), "th", th)
        assert np.max(np.abs(v - fd)) < 1e-8


# ----------------------------------------------------------------------------- MJCF
@requires_mujoco
def test_mjcf_of_the_multi_loop_mechanisms_closes_in_mujoco(tmp_path):
    """Every loop cut where MJCF can express it (the Whitworth's slides cannot be
    equalities: its crank pin and wrist are cut instead; the RSUR's universal pairs stay
    joints, its balls are cut): at linkc's frames of a turn MuJoCo's equality residuals
    vanish and its bodies sit where linkc puts the links; the Whitworth's wrist also
    where the circle-line geometry puts it."""
    import mujoco

    cases = {"whitworth": (WHITWORTH, ["pin", "wrist"]), "eight": (EIGHT, ["O2", "G", "K"]),
             "twin_rsur": (_twin_rsur(), ["s1", "s2"])}
    for name, (text, cuts) in cases.items():
        path = _model(tmp_path, name, text)
        out = tmp_path / f"{name}.xml"
        res = run_cli(["export", path, "-o", out])
        assert res.exit_code == 0, res.stderr
        model = mujoco.MjModel.from_xml_path(str(out))
        data = mujoco.MjData(model)
        assert sorted(model.equality(k).name for k in range(model.neq)) == sorted(cuts)
        frames = _frames(path, "turn")[::9]
        bench = _json(["compile", path])["workbench"]  # MJCF's world body
        for f in frames:
            for j in range(model.njnt):
                var = model.joint(j).name.rsplit("__", 1)[-1]
                data.qpos[model.jnt_qposadr[j]] = f["variables"][var]
            mujoco.mj_forward(model, data)
            rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
            assert rows.sum() >= 3 * len(cuts)
            assert np.abs(data.efc_pos[: data.nefc][rows]).max() < 1e-9
            for link in [k for k in f["links"] if k not in ("Ground", bench)]:
                t = np.array(f["links"][link])
                assert np.abs(data.body(link).xpos - t[:3, 3]).max() < 1e-9, link
                assert np.abs(data.body(link).xmat.reshape(3, 3) - t[:3, :3]).max() < 1e-9
            if name == "whitworth":
                t = np.array(data.body("ram").xmat).reshape(3, 3)
                wrist = t @ [0.5, 0, 0] + data.body("ram").xpos
                sign = 1 if wrist[0] > _whitworth(f["variables"]["th"], 1)[1][0] else -1
                assert np.linalg.norm(wrist[:2] - _whitworth(f["variables"]["th"], sign)[2]) \
                    < 1e-9


def test_whitworth_driven_by_time(tmp_path):
    """drive: {th: 0.5 + 2 t}: the ram's velocity and acceleration at t = 0, 0.5, 1 are
    2 dD/dth and 4 d2D/dth2 of the recomputed wrist (central differences)."""
    path = _model(tmp_path, "timed", WHITWORTH.replace("drive: {th: 30deg}",
                                                       "drive: {th: 0.5 + 2*t}"))
    doc = _json(["kinematics", path, "--link", "ram", "--point", "0.5,0,0", "--time", "0..1",
                 "--frames", "3", "--order", "2", "--json"])
    sign = None
    for f in doc["frames"]:
        th = 0.5 + 2 * f["time"]
        assert abs(f["variables"]["th"] - th) < 1e-12
        got = np.array([-f["variables"]["x"] + 0.5, W_H])  # the ram at (-x, h)
        if sign is None:
            sign = min((1, -1), key=lambda s: np.linalg.norm(_whitworth(th, s)[2] - got))
        assert np.linalg.norm(_whitworth(th, sign)[2] - got) < 1e-9
        h = 1e-4
        d = [_whitworth(th + k * h, sign)[2] for k in (-1, 0, 1)]
        assert np.max(np.abs(np.array(f["linear_velocity"][:2]) - (d[2] - d[0]) / h)) < 1e-7
        acc = 4 * (d[2] - 2 * d[1] + d[0]) / h**2
        assert np.max(np.abs(np.array(f["linear_acceleration"][:2]) - acc)) < 1e-5


def _cad_parallelograms() -> str:
    """PARALLELOGRAMS written in place (as from CAD): every link's frame and every joint's
    frame in one common frame at the pose a1 = 60deg, where all variables are 0."""

    def m(x: float, y: float, deg: float) -> str:
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        return "{matrix: " + json.dumps([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0],
                                         [0, 0, 0, 1]]) + "}"

    tip = (1.0, math.sqrt(3.0))
    frames = {"base": (0, 0, 0), "c1": (0, 0, 60), "c2": (3, 0, 60), "c3": (5, 0, 60),
              "deck": (*tip, 0)}
    joints = [("P1", "a1", "base", "c1", (0, 0)), ("Q1", "b1", "c1", "deck", tip),
              ("P2", "a2", "base", "c2", (3, 0)), ("Q2", "b2", "c2", "deck", (3 + tip[0], tip[1])),
              ("P3", "a3", "base", "c3", (5, 0)), ("Q3", "b3", "c3", "deck", (5 + tip[0], tip[1]))]
    text = "linkc: 1\nname: CadParallelograms\nworkbench: base\npairs:\n"
    for name, var, lo, up, (x, y) in joints:
        text += (f"  - type: revolute\n    name: {name}\n    variables: [{var}]\n"
                 f"    lower: {lo}\n    upper: {up}\n    in_place: {{lower_frame: "
                 f"{m(*frames[lo])}, upper_frame: {m(*frames[up])}, joint: {m(x, y, 0)}}}\n")
    return text + ("drive: {a1: 0}\nmotions:\n"
                   "  turn: {keyframes: [{a1: 0deg}, {a1: 360deg}], resolution: 72}\n")


def test_double_parallelogram_written_in_place(tmp_path):
    path = _model(tmp_path, "cad", _cad_parallelograms())
    doc = _json(["compile", path])
    assert doc["mobility"] == 1 and doc["driving_variables"] == {"a1": 0.0}
    assert [lp["equations_non_redundant"] for lp in doc["loops"]] == [2, 1]
    for f in _frames(path, "turn"):
        a = math.radians(60) + f["variables"]["a1"]
        t = np.array(f["links"]["deck"])
        assert np.linalg.norm(t[:2, 3] - [2 * math.cos(a), 2 * math.sin(a)]) < 1e-9
        assert np.max(np.abs(t[:3, :3] - np.eye(3))) < 1e-9
        for link, base in (("c2", 3.0), ("c3", 5.0)):  # parallel to the first crank
            np.testing.assert_allclose(np.array(f["links"][link])[:2, :2],
                                       np.array(f["links"]["c1"])[:2, :2], atol=1e-9)
            assert abs(np.array(f["links"][link])[0, 3] - base) < 1e-12

"""Block solves of sparse loop systems and the closed-form small solves of motions.

A fresh rig (not in the repository): one crank drives three independent four-bar loops and
the head of a chain of three coupled loops (each next loop's input is the previous loop's
rocker). Its loop Jacobian has six 2x2 diagonal blocks: four independent ones (stacked into
one batched solve) and two that depend on the chain before them. Checked against dense
solves of the same Jacobian, and the motion against circle intersections written here.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import linkc
from linkc.numeric import blocks
from linkc.numeric.blocks import BlockLinear
from linkc.numeric.motion import motion_from_keyframes, solve_motion
from linkc.numeric.small import CRAMER_ROWS, small_orientation, small_solve

ARM, COUPLER, ROCKER, TAP = 4.0, 9.0, 7.0, 5.0
#: ground pivots of the independent loops i1..i3 and of the chain c1..c3
PIVOTS = {"i1": (8.0, -3.0), "i2": (8.0, 0.0), "i3": (8.0, 3.0),
          "c1": (-6.0, 9.0), "c2": (-13.0, 13.0), "c3": (-19.0, 18.0)}
START, END = 50.0, 70.0  # the crank's range, degrees


def circle_meet(p, q, r_p: float, r_q: float) -> tuple[float, float]:
    """The meeting point of circles (p, r_p) and (q, r_q) left of p -> q."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    d = math.hypot(dx, dy)
    a = (r_p**2 - r_q**2 + d * d) / (2 * d)
    h = math.sqrt(r_p**2 - a * a)
    return p[0] + (a * dx - h * dy) / d, p[1] + (a * dy + h * dx) / d


def rig_angles(q: float) -> dict[str, float]:
    """Every loop variable of the rig at crank angle ``q`` (radians): per loop, the coupler
    angle relative to its input link and the rocker angle to the frame."""
    out = {}
    tip = (ARM * math.cos(q), ARM * math.sin(q))
    inputs = {"i1": (tip, q), "i2": (tip, q), "i3": (tip, q), "c1": (tip, q)}
    for name in ("i1", "i2", "i3", "c1", "c2", "c3"):
        (px, py), phi = inputs[name]
        qx, qy = PIVOTS[name]
        bx, by = circle_meet((px, py), (qx, qy), COUPLER, ROCKER)
        coupler = math.atan2(by - py, bx - px)
        rocker = math.atan2(by - qy, bx - qx)
        out[f"u_{name}"], out[f"v_{name}"] = coupler - phi, rocker
        nxt = {"c1": "c2", "c2": "c3"}.get(name)
        if nxt:
            inputs[nxt] = ((qx + TAP * math.cos(rocker), qy + TAP * math.sin(rocker)), rocker)
    return out


def rig_text() -> str:
    lines = ["linkc: 1", "name: BlockRig", "workbench: frame",
             f"parameters: {{arm: {ARM}, cp: {COUPLER}, rk: {ROCKER}, tap: {TAP}}}", "pairs:",
             "  - {type: rotational, variables: [q], lower: frame, upper: crank}"]
    for name, (gx, gy) in PIVOTS.items():
        prev = {"c2": "c1", "c3": "c2"}.get(name)
        lower = (f"{{link: rocker_{prev}, marker: {{translate: [tap, 0, 0]}}}}" if prev
                 else "{link: crank, marker: {translate: [arm, 0, 0]}}")
        lines += [
            f"  - {{type: rotational, variables: [u_{name}], lower: {lower}, "
            f"upper: coupler_{name}}}",
            f"  - {{type: rotational, variables: [v_{name}], lower: {{link: frame, "
            f"marker: {{translate: [{gx}, {gy}, 0]}}}}, upper: rocker_{name}}}",
            f"  - {{type: rotational, variables: [w_{name}], lower: {{link: rocker_{name}, "
            f"marker: {{translate: [rk, 0, 0]}}}}, upper: {{link: coupler_{name}, "
            f"marker: {{translate: [cp, 0, 0]}}}}, loop_variables: [u_{name}, v_{name}]}}"]
    drive = {"q": math.radians(START), **rig_angles(math.radians(START))}
    lines.append("drive: {" + ", ".join(f"{k}: {v!r}" for k, v in drive.items()) + "}")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def rig(tmp_path_factory) -> linkc.Linkage:
    path = Path(tmp_path_factory.mktemp("rig")) / "block_rig.yaml"
    path.write_text(rig_text())
    return linkc.compile_file(path)


def dense_unknown_jacobian(lk, vals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """J_u (N, m, k) and J_d (N, m, d) assembled entry by entry from the pattern's values."""
    pattern = lk.sparse_pattern
    m, n = lk.unknown_index.size, lk.n_tree
    jac = np.zeros((vals.shape[0], m, n))
    for v, (r, c) in enumerate(pattern.tolist()):
        jac[:, r, c] = vals[:, v]
    return jac[:, :, lk.unknown_index], jac[:, :, lk.driving_index]


def rig_states(lk, count: int = 40) -> np.ndarray:
    """Coordinates (count, n) of the rig over its crank range (exact loop variables)."""
    out = np.tile(lk.reference.x, (count, 1))
    for f, q in enumerate(np.radians(np.linspace(START, END, count))):
        out[f, lk.index["q"]] = q
        for name, value in rig_angles(float(q)).items():
            out[f, lk.index[name]] = value
    return out


def test_independent_blocks_are_stacked_and_the_chain_follows(rig) -> None:
    solver = BlockLinear(rig.sparse_pattern, rig.unknown_index.size, rig.unknown_index,
                         rig.driving_index, rig.col_scale)
    assert len(solver.blocks) == 6
    assert [(g.size, g.kb) for g in solver.groups] == [(4, 2), (1, 2), (1, 2)]
    name_of = {i: name for name, i in rig.index.items()}
    first = {name_of[int(rig.unknown_index[c])] for c in solver.groups[0].cols.ravel()}
    assert first == {f"{v}_{n}" for v in "uv" for n in ("i1", "i2", "i3", "c1")}


@pytest.mark.parametrize("frames", [3, CRAMER_ROWS + 24])  # LAPACK and closed-form paths
def test_stacked_block_solve_matches_the_dense_solve(rig, frames: int) -> None:
    solver = BlockLinear(rig.sparse_pattern, rig.unknown_index.size, rig.unknown_index,
                         rig.driving_index, rig.col_scale)
    x = rig_states(rig, frames)
    x[:, rig.unknown_index] += 0.05 * np.sin(np.arange(rig.unknown_index.size))  # off the rig
    _, vals = rig.sparse_system(rig.reference.p)(x)
    ju, jd = dense_unknown_jacobian(rig, vals)
    rhs = np.cos(np.arange(frames * ju.shape[1] * 3)).reshape(frames, ju.shape[1], 3)
    want = np.linalg.solve(ju, rhs)
    got = solver.solve(vals, rhs)
    assert np.max(np.abs(got - want)) < 1e-12 * max(1.0, float(np.max(np.abs(want))))
    gains = np.linalg.solve(ju, jd)
    assert np.max(np.abs(solver.gains(vals) - gains)) < 1e-12 * float(np.max(np.abs(gains)))
    f = rhs[:, :, 0]
    step = np.linalg.solve(ju * solver.su, -f[:, :, None])[:, :, 0]
    assert np.max(np.abs(solver.newton_step(vals, f) - step)) < 1e-12 * float(
        np.max(np.abs(step)))
    # det J_u is the product of the diagonal blocks' up to one row-order sign
    ratio = solver.orientation(vals) * np.sign(np.linalg.det(ju))
    assert np.all(ratio == ratio[0]) and ratio[0] != 0.0


def test_block_and_dense_motions_agree_with_the_circle_intersections(rig, monkeypatch) -> None:
    spec = motion_from_keyframes(rig, [{"q": math.radians(START)}, {"q": math.radians(END)}],
                                 frames=400)
    monkeypatch.setattr(blocks, "BLOCK_MIN", 0)  # the sparse system and block solver
    assert isinstance(blocks.motion_system(rig, rig.reference.p)[1], BlockLinear)
    sparse = solve_motion(rig, spec)
    monkeypatch.setattr(blocks, "BLOCK_MIN", 10**6)  # the dense system, closed-form solves
    dense = solve_motion(rig, spec)
    assert sparse.frame_count == dense.frame_count == 400
    assert np.max(np.abs(sparse.x - dense.x)) < 1e-10
    want = rig_states(rig, 400)
    u = rig.unknown_index
    assert np.max(np.abs(sparse.x[:, u] - want[:, u])) < 1e-9
    assert float(sparse.residuals.max()) < 1e-10


# ----------------------------------------------------------------------------- small solves
def _stack(k: int, rows: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(rows, k, k)) + 3.0 * np.eye(k)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_small_solve_matches_lapack(k: int) -> None:
    a = _stack(k, CRAMER_ROWS + 40, k)
    b = np.random.default_rng(7).normal(size=(a.shape[0], k, 2))
    assert np.max(np.abs(small_solve(a, b) - np.linalg.solve(a, b))) < 1e-12
    assert np.max(np.abs(small_solve(a, b[:, :, 0]) - np.linalg.solve(a, b[:, :, :1])[:, :, 0])
                  ) < 1e-12


def test_small_solve_takes_the_pseudo_inverse_where_singular() -> None:
    a = _stack(2, CRAMER_ROWS + 4, 3)
    a[5] = [[1.0, 2.0], [2.0, 4.0]]  # rank 1
    b = np.ones((a.shape[0], 2))
    got = small_solve(a, b)
    assert np.allclose(got[5], np.linalg.pinv(a[5]) @ b[5], atol=1e-14)
    rest = np.arange(a.shape[0]) != 5
    assert np.max(np.abs(got[rest] - np.linalg.solve(a[rest], b[rest][:, :, None])[:, :, 0])
                  ) < 1e-12


@pytest.mark.parametrize("k", [1, 2])
def test_small_orientation_is_the_sign_of_lapacks_determinant(k: int) -> None:
    a = np.random.default_rng(11).normal(size=(CRAMER_ROWS + 60, k, k))
    if k == 2:  # pivot ties, exact zeros, singular and swapped matrices
        a[:6] = [[[0.0, 1.0], [1.0, 0.0]], [[1.0, 2.0], [2.0, 4.0]], [[2.0, 1.0], [2.0, 3.0]],
                 [[-2.0, 1.0], [2.0, 3.0]], [[0.0, 0.0], [0.0, 0.0]], [[0.0, 1.0], [0.0, 5.0]]]
    else:
        a[:2] = 0.0
    sign, _ = np.linalg.slogdet(a)
    assert np.array_equal(small_orientation(a), sign)

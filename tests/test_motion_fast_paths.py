"""The motion solver's fast paths (issue 11): the sequential march on floats
(:mod:`linkc.numeric.single`), the batched levels over coordinate columns
(:mod:`linkc.numeric.columns`), the last level's one-step acceptance and the structural
false-root check. Checked on fresh models (a four-bar closed at the coupler-rocker pin with a
rotated, offset rocker pivot; a slider-crank on a tilted guide closed at the crank pin)
against independent geometry, against the general row-layout path of the same solver, and
on the closure residual of every frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

import linkc
from linkc.numeric import columns, single
from linkc.numeric.motion import TOL, motion_from_keyframes, solve_motion

L1, L2, L3, DX, DY, TILT = 4.0, 11.0, 9.0, 12.0, 3.0, math.radians(30.0)

FOURBAR = f"""
linkc: 1
name: RockerAtC
workbench: ground
parameters: {{a: {L1}, b: {L2}, c: {L3}}}
pairs:
  - {{type: rotational, name: crank_pivot, variables: [th], lower: ground, upper: crank}}
  - type: rotational
    name: crank_pin
    variables: [beta]
    lower: {{link: crank, marker: {{translate: [a, 0, 0]}}}}
    upper: coupler
  - type: rotational
    name: rocker_pivot
    variables: [psi]
    lower:
      {{link: ground, marker: {{translate: [{DX}, {DY}, 0], rotate: {{axis: z, angle: 30deg}}}}}}
    upper: rocker
  - type: rotational
    name: coupler_rocker_pin
    variables: [gamma]
    lower: {{link: coupler, marker: {{translate: [b, 0, 0]}}}}
    upper: {{link: rocker, marker: {{translate: [c, 0, 0]}}}}
drive: {{th: 0deg, beta: BETA, psi: PSI}}
"""


def rocker_c(th: np.ndarray) -> np.ndarray:
    """Absolute positions of pin C (F, 2) on the branch with C left of B -> D."""
    b = np.stack([L1 * np.cos(th), L1 * np.sin(th)], axis=1)
    d = np.array([DX, DY])
    bd = d - b
    dist = np.linalg.norm(bd, axis=1)
    along = (L2**2 - L3**2 + dist**2) / (2 * dist)
    up = np.sqrt(L2**2 - along**2)
    e = bd / dist[:, None]
    n = np.stack([-e[:, 1], e[:, 0]], axis=1)
    return b + along[:, None] * e + up[:, None] * n


def fourbar_file(tmp_path) -> linkc.Linkage:
    c = rocker_c(np.array([0.0]))[0]
    beta = math.atan2(c[1], c[0] - L1)  # crank at 0: coupler angle is absolute
    psi = math.atan2(c[1] - DY, c[0] - DX) - TILT
    path = tmp_path / "rocker_at_c.yaml"
    path.write_text(FOURBAR.replace("BETA", repr(beta)).replace("PSI", repr(psi)))
    return linkc.compile_file(path)


ALPHA, G0, LR = math.radians(20.0), (-3.0, -1.5), 10.0


def _guide_matrix() -> list[list[float]]:
    """Guide marker: z along the slide direction u, y along the global z."""
    ca, sa = math.cos(ALPHA), math.sin(ALPHA)
    return [[-sa, 0.0, ca, G0[0]], [ca, 0.0, sa, G0[1]], [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0]]


SLIDER = """
linkc: 1
name: TiltedSlider
workbench: frame
parameters: {r: 3, L: 10}
pairs:
  - {type: rotational, name: crank_pivot, variables: [q], lower: frame, upper: crank}
  - type: translational
    name: guide
    variables: [s]
    lower: {link: frame, marker: {matrix: GUIDE}}
    upper: slider
  - type: rotational
    name: wrist
    variables: [phi]
    lower: {link: slider, marker: {rotate: {axis: x, angle: -90deg}}}
    upper: rod
  - type: rotational
    name: crank_pin
    variables: [w]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: {link: rod, marker: {translate: [L, 0, 0]}}
drive: {q: 0deg, s: S0, phi: PHI0}
"""


def slider_s(q: np.ndarray) -> np.ndarray:
    """Slider travel s (F,) on the branch with the slider ahead of the crank pin."""
    b = np.stack([3.0 * np.cos(q), 3.0 * np.sin(q)], axis=1) - np.array(G0)
    u = np.array([math.cos(ALPHA), math.sin(ALPHA)])
    along = b @ u
    perp2 = np.sum(b * b, axis=1) - along**2
    return along + np.sqrt(LR**2 - perp2)


def slider_file(tmp_path) -> linkc.Linkage:
    s0 = float(slider_s(np.array([0.0]))[0])
    u = np.array([math.cos(ALPHA), math.sin(ALPHA)])
    p = np.array(G0) + s0 * u
    to_pin = np.array([3.0, 0.0]) - p  # the rod's x axis, from the slider to the crank pin
    # the rod frame's x is the slider marker's x (-sin a, cos a) turned by phi about z
    phi0 = math.atan2(to_pin[1], to_pin[0]) - math.atan2(u[0], -u[1])
    text = SLIDER.replace("GUIDE", repr(_guide_matrix())).replace("S0", repr(s0))
    path = tmp_path / "tilted_slider.yaml"
    path.write_text(text.replace("PHI0", repr(phi0)))
    return linkc.compile_file(path)


def turn(lk, name: str, frames: int, keys=(0.0, 2 * math.pi)):
    return motion_from_keyframes(lk, [{name: k} for k in keys], frames=frames)


def general_path(monkeypatch) -> None:
    """Make the solver take its row-layout numpy path everywhere."""
    monkeypatch.setattr(single, "usable", lambda linkage: False)
    monkeypatch.setattr(columns, "usable", lambda linkage: False)


def scaled_residual(lk, motion) -> float:
    f, _ = lk.system(motion.p)(motion.x)
    return float(np.max(np.abs(f)))


def test_fresh_fourbar_closed_at_the_coupler_rocker_pin(tmp_path, monkeypatch) -> None:
    lk = fourbar_file(tmp_path)
    assert single.usable(lk) and columns.usable(lk) and lk.static_false_roots
    m = solve_motion(lk, turn(lk, "th", 1801))
    th = m.x[:, lk.index["th"]]
    c = rocker_c(th)
    psi = np.arctan2(c[:, 1] - DY, c[:, 0] - DX) - TILT
    gap = np.abs(np.angle(np.exp(1j * (m.x[:, lk.index["psi"]] - psi))))
    assert float(np.max(gap)) < 1e-10
    assert scaled_residual(lk, m) < TOL
    general_path(monkeypatch)
    ref = solve_motion(lk, turn(lk, "th", 1801))
    assert float(np.max(np.abs(ref.x - m.x))) < 1e-10


def test_fresh_fourbar_back_and_forth_keeps_its_branch(tmp_path) -> None:
    lk = fourbar_file(tmp_path)
    keys = (0.3, 4.0, -2.5, 1.0)  # three segments, two reversals; starts off the reference
    m = solve_motion(lk, turn(lk, "th", 900, keys))
    c = rocker_c(m.x[:, lk.index["th"]])
    psi = np.arctan2(c[:, 1] - DY, c[:, 0] - DX) - TILT
    assert float(np.max(np.abs(np.angle(np.exp(1j * (m.x[:, lk.index["psi"]] - psi)))))) < 1e-10
    assert scaled_residual(lk, m) < TOL


def test_fresh_slider_on_a_tilted_guide(tmp_path, monkeypatch) -> None:
    lk = slider_file(tmp_path)
    assert single.usable(lk) and columns.usable(lk)
    m = solve_motion(lk, turn(lk, "q", 1441))
    s = slider_s(m.x[:, lk.index["q"]])
    assert float(np.max(np.abs(m.x[:, lk.index["s"]] - s))) < 1e-9
    assert scaled_residual(lk, m) < TOL
    general_path(monkeypatch)
    ref = solve_motion(lk, turn(lk, "q", 1441))
    assert float(np.max(np.abs(ref.x - m.x))) < 1e-9


@pytest.mark.parametrize("model, motion", [("watt_sixbar", "crank"),
                                           ("spherical_fourbar", "crank"),
                                           ("jansen_leg", "walk")])
def test_bundled_models_agree_with_the_general_path(models_dir, monkeypatch, model, motion):
    from linkc.numeric.motion import motion_from_document

    lk = linkc.compile_file(models_dir / f"{model}.yaml")
    spec = motion_from_document(lk, motion, frames=1000)
    fast = solve_motion(lk, spec)
    assert scaled_residual(lk, fast) < TOL
    general_path(monkeypatch)
    ref = solve_motion(lk, spec)
    assert float(np.max(np.abs(ref.x - fast.x))) < 1e-9


def test_static_false_root_verdict_matches_the_per_frame_check(models_dir) -> None:
    rng = np.random.default_rng(7)
    for name, static in (("fourbar", True), ("watt_sixbar", True), ("crank_slider", False),
                         ("spherical_fourbar", False)):
        lk = linkc.compile_file(models_dir / f"{name}.yaml")
        assert lk.static_false_roots is static
        x = lk.reference.x + rng.normal(0.0, 1.0, (64, lk.reference.x.size))
        es = lk.loop_poses(x, lk.reference.p)  # given poses: always the per-frame check
        assert np.array_equal(lk.false_roots(x, lk.reference.p),
                              lk.false_roots(x, lk.reference.p, es))


@pytest.mark.parametrize("k", [1, 2, 3])
def test_cramer_over_columns_matches_lapack(k) -> None:
    rng = np.random.default_rng(k)
    a = rng.normal(size=(200, k, k))
    b = rng.normal(size=(200, k))
    cols, det = columns.cramer([[a[:, i, j] for j in range(k)] for i in range(k)],
                               [b[:, i] for i in range(k)])
    want = np.linalg.solve(a, b[:, :, None])[:, :, 0]
    assert np.allclose(np.stack(cols, axis=1), want, rtol=1e-9, atol=1e-9)
    assert np.array_equal(np.sign(det), np.sign(np.linalg.det(a)))


@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_float_lu_matches_lapack(k) -> None:
    rng = np.random.default_rng(10 + k)
    for _ in range(50):
        a = rng.normal(size=(k, k))
        b = rng.normal(size=k)
        lu, perm, sign = single._lu(a.tolist())
        x = single._solve(lu, perm, b.tolist())
        assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-9, atol=1e-9)
        det_sign = sign * np.prod(np.sign(np.diag(np.array(lu))))
        assert det_sign == np.sign(np.linalg.det(a))
    with pytest.raises(single.Singular):
        single._lu([[1.0] * k for _ in range(k)] if k > 1 else [[0.0]])


def test_two_unknown_gains_are_the_general_elimination_bit_for_bit() -> None:
    """The written-out 2x2 orientation and gains give the numbers of the general LU path
    (row swaps included), and refuse singular and overflowed Jacobians the same way."""
    rng = np.random.default_rng(5)
    for n in range(300):
        ju = rng.normal(size=(2, 2)) * (10.0 ** rng.integers(-3, 4))
        if n % 3 == 0:
            ju[1, 0] = 4.0 * ju[0, 0]  # force the row swap
        jd = rng.normal(size=(2, int(rng.integers(1, 4))))
        sign, gains = single._orientation_and_gains_2(ju.tolist(), jd.tolist())
        lu, perm, s = single._lu(ju.tolist())
        for i in range(2):
            s = s if lu[i][i] > 0.0 else -s
        cols = [single._solve(lu, perm, list(col)) for col in jd.T.tolist()]
        assert sign == s == np.sign(np.linalg.det(ju))
        assert gains == [[c[i] for c in cols] for i in range(2)]
        assert np.allclose(gains, np.linalg.solve(ju, jd), rtol=1e-9, atol=1e-12)
    for bad in ([[1.0, 2.0], [2.0, 4.0]], [[0.0, 1.0], [0.0, 3.0]], [[math.inf, 1.0], [0.0, 1.0]]):
        with pytest.raises(single.Singular):
            single._orientation_and_gains_2(bad, [[1.0], [1.0]])


def test_column_newton_accepts_tiny_first_steps_and_iterates_the_rest(models_dir) -> None:
    lk = linkc.compile_file(models_dir / "fourbar.yaml")
    cs = columns.for_linkage(lk)
    exact = solve_motion(lk, turn(lk, "theta1", 400)).x
    rng = np.random.default_rng(3)
    far = np.arange(exact.shape[0]) % 3 == 0  # a third start 1e-3 away, the rest 1e-11
    noise = rng.normal(size=(exact.shape[0], len(cs.u))) * np.where(far, 1e-3, 1e-11)[:, None]
    guess = [exact[:, c] + noise[:, i] for i, c in enumerate(cs.u)]
    driving = [exact[:, c] for c in cs.d]
    r = cs.newton(guess, driving, TOL, 6, 0.5, accept_step=1e-8)
    assert r.converged.all()
    for i, c in enumerate(cs.u):
        assert float(np.max(np.abs(r.x[i] - exact[:, c]))) < 1e-10
    f = cs.evaluate(cs.coordinates(r.x, driving), exact.shape[0])[0]
    assert max(float(np.max(np.abs(v))) for v in f) < TOL  # also after the accepted steps
    # the frames that iterated on carry J at their result; the others J at their guess
    at_x = cs.evaluate(cs.coordinates([v[far] for v in r.x], [d[far] for d in driving]),
                       int(far.sum()))[1]
    at_guess = cs.evaluate(cs.coordinates([v[~far] for v in guess],
                                          [d[~far] for d in driving]), int((~far).sum()))[1]
    for r_row, x_row, g_row in zip(r.ju, at_x, at_guess, strict=True):
        for e, ex, eg in zip(r_row, x_row, g_row, strict=True):
            assert np.array_equal(e[far], ex) and np.array_equal(e[~far], eg)
    assert np.array_equal(r.orientation, np.sign(
        r.ju[0][0] * r.ju[1][1] - r.ju[0][1] * r.ju[1][0]))

"""``linkc.forward``: batched forward kinematics against an independent DH product (PUMA 560,
its table written out here) and against the one-pose path, into a preallocated array."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compiled

import linkc

# the PUMA 560 table of models/puma560.yaml, Rz(theta) Tz(d) Tx(a) Rx(alpha), lengths in mm
PUMA_DH = [(0.0, 500.0, -np.pi / 2), (400.0, 200.0, 0.0), (0.0, -25.0, np.pi / 2),
           (0.0, 325.0, -np.pi / 2), (0.0, 0.0, np.pi / 2), (0.0, 0.0, 0.0)]


def dh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


def test_puma_batch_equals_the_dh_product() -> None:
    lk = compiled("puma560.yaml")
    rng = np.random.default_rng(560)
    q = rng.uniform(-np.pi, np.pi, size=(50, 6))
    x = np.tile(lk.reference.x, (50, 1))
    names = [f"q{i + 1}" for i in range(6)]
    x[:, [lk.index[n] for n in names]] = q
    out = np.full((50, len(lk.links), 4, 4), np.nan)
    got = linkc.forward(lk, x, out=out)
    assert got is out
    for row in range(50):
        t = np.eye(4)
        for i, (a, d, alpha) in enumerate(PUMA_DH):
            t = t @ dh(a, d, alpha, q[row, i])
            assert np.abs(out[row, lk.link_index[f"link{i + 1}"]] - t).max() < 1e-9


def test_rows_equal_the_one_pose_path_and_parameters_apply() -> None:
    lk = compiled("fourbar.yaml")
    x = lk.reference.x[None] + np.linspace(-0.5, 0.5, 7)[:, None]
    t = linkc.forward(lk, x)
    assert t.shape == (7, len(lk.links), 4, 4)
    for row in range(7):
        one = lk.link_transforms(lk.reference.with_x(x[row]))
        assert np.array_equal(t[row], one)
    p = lk.reference.p.copy()
    p[lk.parameter_names.index("l1")] *= 2
    doubled = linkc.forward(lk, x[:1], p)
    tip = lk.link_index["link2"]  # the coupler's frame sits at the crank's tip
    assert np.allclose(doubled[0, tip, :3, 3], 2 * t[0, tip, :3, 3])


def test_shapes_are_checked() -> None:
    lk = compiled("fourbar.yaml")
    with pytest.raises(ValueError, match="x must have shape"):
        linkc.forward(lk, lk.reference.x)
    with pytest.raises(ValueError, match="out must be"):
        linkc.forward(lk, lk.reference.x[None], out=np.zeros((1, 1, 4, 4)))

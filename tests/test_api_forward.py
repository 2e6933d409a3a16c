"""``linkc.forward``: batched forward kinematics against an independent DH product (PUMA 560
tables and a fresh arm written out here) and against the one-pose path, into a preallocated
array, across the generated kernel's chunk boundaries."""

from __future__ import annotations

import pickle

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


# the RTB PUMA 560 of models/puma560_rtb.yaml (a, d, alpha), metres
RTB_DH = [(0.0, 0.67183, np.pi / 2), (0.4318, 0.0, 0.0), (0.0203, 0.15005, -np.pi / 2),
          (0.0, 0.4318, np.pi / 2), (0.0, 0.0, -np.pi / 2), (0.0, 0.0, 0.0)]

# a fresh arm, not a bundled file: a prismatic third axis with a fixed theta, odd twists
FRESH_ARM = """\
linkc: 1
name: FreshArm
units: {length: m}
workbench: base
pairs:
  - {type: rotational, variables: [j1], lower: base, upper: shoulder,
     dh: {a: 0.07, d: 0.33, alpha: -90deg, theta: j1}}
  - {type: rotational, variables: [j2], lower: shoulder, upper: upperarm,
     dh: {a: 0.26, d: 0.015, alpha: 0, theta: j2}}
  - {type: translational, variables: [s3], lower: upperarm, upper: slider,
     dh: {a: 0.02, d: s3, alpha: 90deg, theta: 30deg}}
  - {type: rotational, variables: [j4], lower: slider, upper: forearm,
     dh: {a: 0, d: 0.29, alpha: -90deg, theta: j4}}
  - {type: rotational, variables: [j5], lower: forearm, upper: wrist,
     dh: {a: 0.01, d: 0, alpha: 75deg, theta: j5}}
  - {type: rotational, variables: [j6], lower: wrist, upper: flange,
     dh: {a: 0, d: 0.08, alpha: 0, theta: j6}}
drive: {j1: 0, j2: 0, s3: 0.1, j4: 0, j5: 0, j6: 0}
"""
FRESH_LINKS = ["shoulder", "upperarm", "slider", "forearm", "wrist", "flange"]


def fresh_arm_chain(row: np.ndarray) -> list[np.ndarray]:
    """T_base_link of the fresh arm's links for (j1, j2, s3, j4, j5, j6), by DH products."""
    j1, j2, s3, j4, j5, j6 = row
    table = [(0.07, 0.33, -np.pi / 2, j1), (0.26, 0.015, 0.0, j2),
             (0.02, s3, np.pi / 2, np.pi / 6), (0.0, 0.29, -np.pi / 2, j4),
             (0.01, 0.0, np.deg2rad(75.0), j5), (0.0, 0.08, 0.0, j6)]
    t, out = np.eye(4), []
    for a, d, alpha, theta in table:
        t = t @ dh(a, d, alpha, theta)
        out.append(t)
    return out


@pytest.fixture(scope="module")
def fresh_arm(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("arm") / "fresh_arm.yaml"
    path.write_text(FRESH_ARM)
    return linkc.compile_file(path)


def fresh_rows(lk, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, size=(n, 6))
    q[:, 2] = rng.uniform(0.0, 0.4, size=n)  # the slider's stroke
    x = np.zeros((n, len(lk.coordinates)))
    x[:, [lk.index[v] for v in ("j1", "j2", "s3", "j4", "j5", "j6")]] = q
    return x


def test_fresh_arm_equals_the_dh_product_across_chunk_boundaries(fresh_arm) -> None:
    lk = fresh_arm
    chunk = lk.pose_system.links.chunk(10**9)
    assert 1 < chunk < 10**9
    base = lk.link_index["base"]
    assert linkc.forward(lk, np.zeros((0, 6))).shape == (0, len(lk.links), 4, 4)
    for n in (1, 2, chunk - 1, chunk, chunk + 1, 2 * chunk + 3):
        x = fresh_rows(lk, n, n)
        out = np.full((n, len(lk.links), 4, 4), np.nan)
        assert linkc.forward(lk, x, out=out) is out
        for row in {0, n // 2, n - 1, min(chunk, n - 1)}:
            t_base = out[row, base]
            for name, want in zip(FRESH_LINKS, fresh_arm_chain(x[row]), strict=True):
                got = np.linalg.inv(t_base) @ out[row, lk.link_index[name]]
                assert np.abs(got - want).max() < 1e-12, (n, row, name)
        # every row is exactly the one-pose (float) path's
        for row in {0, n - 1, min(chunk, n - 1)}:
            one = lk.link_transforms(lk.reference.with_x(x[row]))
            assert np.array_equal(out[row], one)


def test_rtb_puma_equals_the_dh_product() -> None:
    lk = compiled("puma560_rtb.yaml")
    n = lk.pose_system.links.chunk(10**9) + 5  # two chunks
    rng = np.random.default_rng(5600)
    q = rng.uniform(-np.pi, np.pi, size=(n, 6))
    x = np.zeros((n, len(lk.coordinates)))
    x[:, [lk.index[f"q{i + 1}"] for i in range(6)]] = q
    out = linkc.forward(lk, x)
    base = lk.link_index["link0"]
    for row in range(0, n, 97):
        t = np.eye(4)
        for i, (a, d, alpha) in enumerate(RTB_DH):
            t = t @ dh(a, d, alpha, q[row, i])
            got = np.linalg.inv(out[row, base]) @ out[row, lk.link_index[f"link{i + 1}"]]
            assert np.abs(got - t).max() < 1e-12
    assert np.array_equal(out[:, :, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], out[:, :, 3].shape))


@pytest.mark.parametrize("name", ["strut_rocker.yaml", "delta_robot.yaml", "v_engine.yaml"])
def test_closed_loops_take_the_full_coordinates_and_match_the_float_path(name: str) -> None:
    lk = compiled(name)
    n = lk.pose_system.links.chunk(10**9) + 2
    rng = np.random.default_rng(7)
    x = lk.reference.x[None] + rng.normal(0.0, 0.2, size=(n, len(lk.coordinates)))
    out = linkc.forward(lk, x)
    for row in (0, n - 2, n - 1):
        assert np.array_equal(out[row], lk.link_transforms(lk.reference.with_x(x[row])))


def test_out_is_written_in_place_also_when_not_contiguous(fresh_arm) -> None:
    lk = fresh_arm
    n = lk.pose_system.links.chunk(10**9) + 1
    x = fresh_rows(lk, n, 3)
    want = linkc.forward(lk, x)
    holder = np.full((n, len(lk.links) + 2, 4, 4), -7.0)
    view = holder[:, 1:-1]  # not C-contiguous
    assert linkc.forward(lk, x, out=view) is view
    assert np.array_equal(holder[:, 1:-1], want)
    assert (holder[:, 0] == -7.0).all() and (holder[:, -1] == -7.0).all()


def test_out_of_the_wrong_shape_or_dtype_is_a_clear_error(fresh_arm) -> None:
    lk = fresh_arm
    x = fresh_rows(lk, 4, 1)
    shape = (4, len(lk.links), 4, 4)
    for bad in (np.empty(shape, dtype=np.float32), np.empty((4, len(lk.links), 3, 4)),
                np.empty((5, len(lk.links), 4, 4)), np.empty(shape, dtype=np.int64),
                np.empty(shape).tolist()):
        with pytest.raises(ValueError, match=r"out must be a float64 array of shape"):
            linkc.forward(lk, x, out=bad)
    with pytest.raises(ValueError, match="x must have shape"):
        linkc.forward(lk, x[:, :3])


def test_the_links_kernel_pickles_as_its_source() -> None:
    lk = compiled("puma560_rtb.yaml")
    kernel = lk.pose_system.links
    again = pickle.loads(pickle.dumps(kernel))
    assert again.links_src == kernel.links_src
    x = np.random.default_rng(2).uniform(-3.0, 3.0, size=(300, 6))
    consts = lk.pose_system.forward_fn.bind(*lk.kernel.constants(lk.reference.p))
    a, b = np.empty((300, len(lk.links), 4, 4)), np.empty((300, len(lk.links), 4, 4))
    assert np.array_equal(kernel(x, consts, a), again(x, consts, b))

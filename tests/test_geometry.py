"""Geometry items resolved into shapes: primitives, transforms, colours, meshes, errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import geometry_items, parsed

from linkc.errors import (
    ExpressionError,
    Location,
    SchemaError,
    SemanticError,
    SourceError,
)
from linkc.geometry import build_shapes, default_shapes, marker_shape
from linkc.geometry.numbers import evaluate_transform
from linkc.geometry.primitives import convex_hull_2d
from linkc.geometry.rotations import (
    axis_angles,
    continuous_signs,
    quaternions_from_matrices,
)

HERE = Path(".")


def volume(mesh) -> float:
    """The enclosed volume of a linkc mesh, by trimesh (an independent computation)."""
    import trimesh

    return float(trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).volume)


def loc(i: int) -> Location:
    return Location("model.yaml", 20 + i, 7)


def one(item: dict, values: dict | None = None, base: Path = HERE):
    (shape,) = build_shapes(geometry_items([item], base, loc), values or {})
    return shape


def test_link_shape_is_the_manuals_bar() -> None:
    shape = one({"link_shape": {"length": 10, "r1": 1, "r2": 1, "width": 0.5}})
    assert shape.kind == "mesh"
    np.testing.assert_allclose(shape.mesh.bounds, [[-1, -1, -0.25], [11, 1, 0.25]], atol=1e-12)
    # two half 32-gons of radius 1 and a 10 x 2 strip, 0.5 thick
    area = 16 * math.sin(math.pi / 16) + 20.0
    assert volume(shape.mesh) == pytest.approx(0.5 * area, rel=1e-12)
    assert shape.color == (0.8, 0.8, 0.8) and shape.opacity == 1.0
    # different end radii: r2 = 2 at x = 10
    big = one({"link_shape": {"length": 10, "r1": 1, "r2": 2, "width": 0.2}})
    np.testing.assert_allclose(big.mesh.bounds, [[-1, -2, -0.1], [12, 2, 0.1]], atol=1e-12)
    # caps face -z / +z, sides outward: the volume is positive
    assert volume(big.mesh) > 0
    normals = big.mesh.face_normals
    assert np.isclose(normals[:, 2], 1).sum() == np.isclose(normals[:, 2], -1).sum() > 0


def test_box_cylinder_sphere_polygon_polyline() -> None:
    box = one({"box": {"size": [2, 4, 6]}})
    np.testing.assert_allclose(box.mesh.bounds, [[-1, -2, -3], [1, 2, 3]])
    assert volume(box.mesh) == pytest.approx(48.0)
    cyl = one({"cylinder": {"radius": 2, "height": 3}})
    np.testing.assert_allclose(cyl.mesh.bounds, [[-2, -2, -1.5], [2, 2, 1.5]], atol=1e-12)
    assert volume(cyl.mesh) == pytest.approx(16 * math.sin(math.pi / 16) * 4 * 3)
    ball = one({"sphere": {"radius": 3}})
    np.testing.assert_allclose(np.linalg.norm(ball.mesh.vertices, axis=1), 3.0)
    # an L-shaped (non-convex) polygon of area 3
    poly = one({"polygon": {"points": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}})
    assert poly.mesh.area == pytest.approx(3.0)
    np.testing.assert_allclose(poly.mesh.face_normals, [[0, 0, 1]] * 4, atol=1e-12)
    line = one({"polyline": {"points": [[0, 0, 0], [1, 2, 3], [4, 5, 6]]}, "color": "red"})
    assert line.kind == "polyline" and line.color == (1.0, 0.0, 0.0)
    np.testing.assert_allclose(line.points, [[0, 0, 0], [1, 2, 3], [4, 5, 6]])


def test_transforms_scale_and_expressions() -> None:
    values = {"l1": 5.0, "phi": math.pi / 2}
    # rotation then translation in one mapping
    m = evaluate_transform(parsed({"rotate": {"axis": "z", "angle": "90deg"},
                                   "translate": ["l1", 0, 0]}), values, Location())
    np.testing.assert_allclose(m @ [1, 0, 0, 1], [5, 1, 0, 1], atol=1e-12)
    # a list composes left to right: T = A @ B
    m = evaluate_transform(parsed([{"translate": [1, 0, 0]}, {"rotate": {"axis": [0, 0, 1],
                            "angle": "phi"}}]), values, Location())
    np.testing.assert_allclose(m @ [1, 0, 0, 1], [1, 1, 0, 1], atol=1e-12)
    # origin + z (the manual's {origin: [2,0,0], z: [1,1,0]})
    m = evaluate_transform(parsed({"origin": [2, 0, 0], "z": [1, 1, 0]}), {}, Location())
    s = math.sqrt(0.5)
    np.testing.assert_allclose(m[:3, :3], [[-s, 0, s], [s, 0, s], [0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(m[:3, 3], [2, 0, 0])
    m = evaluate_transform(parsed({"origin": [0, 0, 0], "z": [0, 0, -2]}), {}, Location())
    np.testing.assert_allclose(m[:3, 0], [1, 0, 0])
    m = evaluate_transform(parsed({"matrix": [[1, 0, 0, 3], [0, 1, 0, 0], [0, 0, 1, 0],
                                              [0, 0, 0, 1]]}), {}, Location())
    assert m[0, 3] == 3.0
    # scale first (in the shape's frame), then the transform (PlaceShape[g, mx, s])
    box = one({"box": {"size": [1, 1, 1]}, "scale": 2, "transform": {"translate": [1, 0, 0]}})
    np.testing.assert_allclose(box.mesh.bounds, [[0, -1, -1], [2, 1, 1]])
    cyl = one({"cylinder": {"radius": "r", "height": "2*r"}, "scale": [1, 1, "1/2"],
               "transform": {"rotate": {"axis": "x", "angle": "90deg"}}}, {"r": 3.0})
    # height 6 halved along z, then z turned onto -y/+y
    np.testing.assert_allclose(cyl.mesh.bounds, [[-3, -1.5, -3], [3, 1.5, 3]], atol=1e-9)
    # a mirror keeps the faces pointing outward
    mirrored = one({"box": {"size": [1, 2, 3]}, "scale": [-1, 1, 1]})
    assert volume(mirrored.mesh) == pytest.approx(6.0)
    line = one({"polyline": {"points": [[1, 0, 0], [2, 0, 0]]},
                "transform": {"rotate": {"axis": "z", "angle": "pi/2"}}})
    np.testing.assert_allclose(line.points, [[0, 1, 0], [0, 2, 0]], atol=1e-12)


def test_colors_and_opacity() -> None:
    assert one({"sphere": {"radius": 1}, "color": "Yellow"}).color == (1.0, 1.0, 0.0)
    assert one({"sphere": {"radius": 1}, "color": "#0080ff"}).color == pytest.approx(
        (0.0, 128 / 255, 1.0))
    assert one({"sphere": {"radius": 1}, "color": [0.5, "1/4", 1]}).color == (0.5, 0.25, 1.0)
    assert one({"sphere": {"radius": 1}, "color": "grey"}).color == pytest.approx((128 / 255,) * 3)
    assert one({"sphere": {"radius": 1}, "opacity": "1/2"}).opacity == 0.5


def test_markers_and_defaults() -> None:
    triad = one({"marker": {"size": 2}, "transform": {"translate": [1, 0, 0]}})
    assert triad.kind == "marker" and triad.size == 2.0
    np.testing.assert_allclose(triad.points, [[1, 0, 0], [3, 0, 0], [1, 2, 0], [1, 0, 2]])
    rotated = marker_shape(1.0, evaluate_transform(
        parsed({"rotate": {"axis": "z", "angle": "90deg"}}), {}, Location()))
    np.testing.assert_allclose(rotated.points, [[0, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1]],
                               atol=1e-12)
    text, axes = default_shapes("link1")
    assert text.kind == "text" and text.text == "link1" and text.size == 0.0
    assert axes.kind == "marker" and axes.size == 0.0
    np.testing.assert_allclose(text.points, [[0, 0, 0]])


def test_mesh_files_relative_to_the_model(tmp_path: Path) -> None:
    import trimesh

    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=[2, 4, 6]).export(tmp_path / "meshes" / "part.stl")
    trimesh.creation.box(extents=[1, 1, 1]).export(tmp_path / "meshes" / "cube.ply")
    part = one({"mesh": "meshes/part.stl", "scale": 10, "color": "steelblue"}, base=tmp_path)
    np.testing.assert_allclose(part.mesh.bounds, [[-10, -20, -30], [10, 20, 30]])
    assert volume(part.mesh) == pytest.approx(48000.0)
    cube = one({"mesh": "meshes/cube.ply"}, base=tmp_path)
    assert volume(cube.mesh) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("item", "error", "words"),
    [
        ({"sphere": {"radius": -1}}, SemanticError, "sphere radius must be positive"),
        ({"sphere": {"diameter": 1}}, SchemaError, "sphere is missing 'radius'"),
        ({"box": {"size": [1, 0, 1]}}, SemanticError, "box size must be positive"),
        ({"sphere": {"radius": 1}, "color": "nocolor"}, SchemaError, "unknown colour"),
        ({"sphere": {"radius": 1}, "color": [2, 0, 0]}, SemanticError, "0..1"),
        ({"sphere": {"radius": 1}, "opacity": 1.5}, SemanticError, "opacity"),
        ({"sphere": {"radius": "r2"}}, ExpressionError, "no value for 'r2'"),
        ({"sphere": {"radius": True}}, SchemaError, "number or an expression"),
        ({"polygon": {"points": [[0, 0], [1, 1], [2, 2]]}}, SemanticError, "no area"),
        ({"polyline": {"points": [[0, 0, 0]]}}, SchemaError, "at least 2"),
        ({"polyline": {"points": [[0, 0, 0], [1, 0, 0]], "radius": 0}}, SemanticError,
         "polyline radius must be positive"),
        ({"polyline": {"points": [[1, 1, 0], [1, 1, 0]], "radius": 0.1}}, SemanticError,
         "tube has no length"),
        ({"sphere": {"radius": 1}, "transform": {"shift": [1, 0, 0]}}, SchemaError, "'shift'"),
        ({"sphere": {"radius": 1}, "transform": {"rotate": {"axis": "w", "angle": 1}}},
         SchemaError, "rotation axis"),
        ({"sphere": {"radius": 1}, "transform": {"origin": [0, 0, 0], "z": [0, 0, 0]}},
         SemanticError, "zero vector"),
        ({"sphere": {"radius": 1}, "scale": 0}, SemanticError, "must not be zero"),
        ({"mesh": "nothere.stl"}, SourceError, "cannot read"),
        ({"mesh": "part.step"}, SchemaError, "unsupported file type"),
    ],
)
def test_errors_are_located_at_the_item(item: dict, error: type, words: str) -> None:
    with pytest.raises(error) as info:
        build_shapes(geometry_items([{"sphere": {"radius": 1}}, item], HERE, loc), {"r": 1.0})
    assert words in info.value.message
    assert info.value.location == Location("model.yaml", 21, 7)


def test_broken_mesh_file_is_a_source_error(tmp_path: Path) -> None:
    (tmp_path / "bad.stl").write_bytes(b"solid nothing\nendsolid\n")
    with pytest.raises(SourceError) as info:
        build_shapes(geometry_items([{"mesh": "bad.stl"}], tmp_path, loc), {})
    assert info.value.location == Location("model.yaml", 20, 7)


def test_hull_and_rotation_helpers() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0]])
    np.testing.assert_allclose(convex_hull_2d(square), [[0, 0], [1, 0], [1, 1], [0, 1]])
    # Shepperd's method near a half turn (trace -1) and continuity of signs/axes
    half = np.diag([-1.0, -1.0, 1.0])
    np.testing.assert_allclose(quaternions_from_matrices(half[None])[0], [0, 0, 1, 0])
    q = continuous_signs(np.array([[0, 0, 0.1, 0.995], [0, 0, -0.1, -0.995]]))
    assert q[1] @ q[0] > 0
    aa = axis_angles(np.array([[0, 0, 0, 1.0], [0, 0, -math.sin(0.1), math.cos(0.1)]]))
    np.testing.assert_allclose(aa, [[0, 0, 1, 0], [0, 0, 1, -0.2]], atol=1e-12)


def _continuous_signs_by_rows(q: np.ndarray) -> np.ndarray:
    """The definition, one row at a time: flip a quaternion facing away from the previous
    (already flipped) one."""
    q = np.array(q, dtype=float)
    for k in range(1, len(q)):
        if float(q[k] @ q[k - 1]) < 0.0:
            q[k] = -q[k]
    return q


def _axis_angles_by_rows(q: np.ndarray) -> np.ndarray:
    """The definition, one row at a time: the axis turned to face the previous one (+z
    first), carried over the identity."""
    out, previous = np.empty((len(q), 4)), np.array([0.0, 0.0, 1.0])
    for k, (x, y, z, w) in enumerate(q):
        v = np.array([x, y, z])
        s = float(np.linalg.norm(v))
        angle, axis = 2.0 * math.atan2(s, w), previous
        if s >= 1e-12:
            axis = v / s
            if float(axis @ previous) < 0.0:
                axis, angle = -axis, -angle
        out[k, :3], out[k, 3], previous = axis, angle, axis
    return out


@pytest.mark.parametrize("seed", range(6))
def test_whole_array_rotations_equal_their_row_by_row_definitions(seed: int) -> None:
    """``continuous_signs`` and ``axis_angles`` work on whole arrays (a 3,600-frame export
    spent most of its VRML time in their loops); identities, exact zeros of the dot product
    and sign flips included."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 80))
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for k in rng.integers(0, n, 4):
        q[k] = [0.0, 0.0, 0.0, rng.choice([1.0, -1.0])]  # identity, either sign
    if n > 3:
        q[2] = [1.0, 0.0, 0.0, 0.0]
        q[3] = [0.0, 1.0, 0.0, 0.0]  # dot product exactly zero with its predecessor
    assert np.array_equal(continuous_signs(q), _continuous_signs_by_rows(q))
    ours, rows = axis_angles(q), _axis_angles_by_rows(q)
    assert np.array_equal(np.sign(ours), np.sign(rows))
    np.testing.assert_allclose(ours, rows, rtol=0, atol=4e-15)


def test_a_polyline_with_a_radius_is_a_round_tube() -> None:
    """An L-shaped tube: every vertex within the radius of the polyline (distance to the
    nearest segment, computed here), its ends and its bend reach out to the radius, and its
    volume is the two cylinders plus the rounded bend (trimesh measures it)."""
    r = 0.5
    points = np.array([[0.0, 0, 0], [10, 0, 0], [10, 5, 0]])
    shape = one({"polyline": {"points": points.tolist(), "radius": "r"}}, {"r": r})
    assert shape.kind == "mesh" and shape.color == (0.8, 0.8, 0.8)  # a solid's default
    v = shape.mesh.vertices

    def to_segment(p, a, b):
        t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        return np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1)

    distance = np.minimum(to_segment(v, points[0], points[1]),
                          to_segment(v, points[1], points[2]))
    assert distance.max() == pytest.approx(r, rel=1e-9)
    np.testing.assert_allclose(shape.mesh.bounds, [[0, -r, -r], [10 + r, 5, r]], atol=1e-9)
    # two 16-gon prisms as long as the segments, plus at most a whole sphere at the bend
    prisms = 0.5 * 16 * r * r * math.sin(2 * math.pi / 16) * (10 + 5)
    assert prisms < volume(shape.mesh) < prisms + 4 / 3 * math.pi * r**3
    mirrored = one({"polyline": {"points": points.tolist(), "radius": r}, "scale": [-1, 1, 1]})
    assert volume(mirrored.mesh) == pytest.approx(volume(shape.mesh), rel=1e-12)

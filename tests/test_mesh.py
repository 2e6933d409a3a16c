"""linkc's own triangle mesh (``linkc.geometry.mesh``) against trimesh, which it replaced for
the primitives: the same vertices, faces and vertex normals bit for bit after rigid motions,
mirrors and scales; and a scene of primitives no longer imports trimesh."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS

from linkc.geometry import primitives
from linkc.geometry.mesh import Mesh

trimesh = pytest.importorskip("trimesh", reason="trimesh (a dependency) is the reference")


def as_trimesh(mesh: Mesh):
    return trimesh.Trimesh(mesh.vertices.copy(), mesh.faces.copy(), process=False)


def rotation(rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))  # proper rotation


def placements(seed: int) -> list[np.ndarray]:
    """A rigid motion, a mirror, a non-uniform scale with a turn, the identity."""
    rng = np.random.default_rng(seed)
    rigid = np.eye(4)
    rigid[:3, :3], rigid[:3, 3] = rotation(rng), rng.uniform(-5, 5, 3)
    mirror = rigid.copy()
    mirror[:3, 0] *= -1.0
    scaled = np.eye(4)
    scaled[:3, :3] = rotation(rng) @ np.diag([2.0, 0.5, 3.0])
    return [rigid, mirror, scaled, np.eye(4)]


PRIMITIVES = {
    "link_shape": lambda: primitives.link_shape(7.0, 1.0, 0.6, 0.4),
    "box": lambda: primitives.box((1.0, 2.0, 3.0)),
    "cylinder": lambda: primitives.cylinder(0.8, 2.5),
    "sphere": lambda: primitives.sphere(0.9 * 0.35),
    "polygon": lambda: primitives.polygon(np.array([[0.0, 0, 0], [4, 0, 0], [4, 1, 0],
                                                    [1, 1, 0], [0, 3, 0]])),
}


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
@pytest.mark.parametrize("seed", [1, 2])
def test_transforms_and_normals_equal_trimesh_bit_for_bit(kind: str, seed: int) -> None:
    for matrix in placements(seed):
        ours = PRIMITIVES[kind]()
        theirs = as_trimesh(ours)
        ours.apply_transform(matrix)
        theirs.apply_transform(matrix)
        assert ours.vertices.tobytes() == np.asarray(theirs.vertices).tobytes()
        assert np.array_equal(ours.faces, theirs.faces)  # a mirror flips the winding
        assert ours.vertex_normals.tobytes() == np.asarray(theirs.vertex_normals).tobytes()
        assert ours.face_normals.tobytes() == np.asarray(theirs.face_normals).tobytes()
        np.testing.assert_array_equal(ours.bounds, theirs.bounds)
        assert ours.area == pytest.approx(theirs.area, rel=1e-12)


def test_a_mirror_keeps_the_faces_outward() -> None:
    box = primitives.box((2.0, 2.0, 2.0)).apply_transform(np.diag([-1.0, 1.0, 1.0, 1.0]))
    centres = box.triangles.mean(axis=1)
    assert (np.einsum("ij,ij->i", box.face_normals, centres) > 0).all()
    assert as_trimesh(box).volume == pytest.approx(8.0)


def test_the_icosphere_is_trimeshs() -> None:
    for radius in (1.0, 0.315, 1e-3, 123.456):
        ours = primitives.sphere(radius)
        theirs = trimesh.creation.icosphere(subdivisions=2, radius=radius)
        assert ours.vertices.tobytes() == np.asarray(theirs.vertices).tobytes()
        assert np.array_equal(ours.faces, theirs.faces)
        assert (len(ours.vertices), len(ours.faces)) == (162, 320)
        np.testing.assert_allclose(np.linalg.norm(ours.vertices, axis=1), radius, rtol=1e-12)


def test_degenerate_faces_and_unused_vertices() -> None:
    """A face without area and a vertex no face uses: zero normals, as trimesh gives."""
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [5, 5, 5], [0, 0, 1]])
    faces = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 5], [1, 5, 2]])
    ours = Mesh(vertices, faces)
    theirs = trimesh.Trimesh(vertices, faces, process=False)
    assert np.array_equal(ours.face_normals[1], [0.0, 0.0, 0.0])
    assert np.array_equal(ours.vertex_normals[4], [0.0, 0.0, 0.0])
    assert ours.vertex_normals.tobytes() == np.asarray(theirs.vertex_normals).tobytes()
    assert ours.area == pytest.approx(0.5 + 0.5 + math.sqrt(3) / 2)


def test_copy_and_scale_leave_the_original() -> None:
    original = primitives.cylinder(1.0, 2.0)
    scaled = original.copy().apply_scale([2.0, 2.0, 0.5])
    np.testing.assert_allclose(original.bounds, [[-1, -1, -1], [1, 1, 1]], atol=1e-12)
    np.testing.assert_allclose(scaled.bounds, [[-2, -2, -0.5], [2, 2, 0.5]], atol=1e-12)


def test_a_scene_of_primitives_does_not_import_trimesh(tmp_path: Path) -> None:
    """``animate --vrml --gltf`` of the four-bar (link shapes, cylinders, spheres) in a fresh
    interpreter: trimesh (about a second of imports) only parses mesh files."""
    code = (
        "import runpy, sys\n"
        f"sys.argv = ['linkc', 'animate', {str(MODELS / 'fourbar.yaml')!r}, '--motion', "
        f"'crank', '--vrml', {str(tmp_path / 'a.wrl')!r}, '--gltf', "
        f"{str(tmp_path / 'a.glb')!r}]\n"
        "try:\n"
        "    runpy.run_module('linkc', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as exit:\n"
        "    status = exit.code\n"
        "print(f'STATUS={status} TRIMESH={\"trimesh\" in sys.modules}')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                            text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == "STATUS=0 TRIMESH=False"
    assert (tmp_path / "a.wrl").stat().st_size > 0 and (tmp_path / "a.glb").stat().st_size > 0

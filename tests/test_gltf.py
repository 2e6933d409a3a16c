"""glTF 2.0 export: scenes built by hand, written, read back with pygltflib, validated."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pygltflib
import pytest
from conftest import geometry_items
from test_vrml import crank_scene, four_link_scene
from validators import gltf_problems, requires_gltf_validator

from linkc.errors import ArgumentError, LinkcError
from linkc.export.gltf import gltf_bytes, srgb_to_linear, write_gltf
from linkc.export.scene import LinkVisual, Scene
from linkc.geometry import build_shapes

GOLDEN = Path(__file__).parent / "golden"
UPDATE_GOLDEN = os.environ.get("LINKC_UPDATE_GOLDEN") == "1"
_DTYPES = {5126: "<f4", 5125: "<u4", 5123: "<u2"}
_WIDTH = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}


def accessor_data(gltf: pygltflib.GLTF2, index: int) -> np.ndarray:
    """The values of accessor ``index`` as an (count, components) array."""
    acc = gltf.accessors[index]
    view = gltf.bufferViews[acc.bufferView]
    blob = gltf.binary_blob()
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    width = _WIDTH[acc.type]
    dtype = np.dtype(_DTYPES[acc.componentType])
    data = np.frombuffer(blob, dtype=dtype, count=acc.count * width, offset=start)
    return data.reshape(acc.count, width)


def quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def load(path: Path) -> pygltflib.GLTF2:
    gltf = pygltflib.GLTF2().load(str(path))
    if path.suffix == ".gltf":
        gltf.convert_buffers(pygltflib.BufferFormat.BINARYBLOB)
    return gltf


def test_crank_glb_nodes_samplers_and_first_last_keyframes(tmp_path: Path) -> None:
    scene = crank_scene(73)
    path = tmp_path / "crank.glb"
    write_gltf(scene, path)
    assert path.read_bytes()[:4] == b"glTF"
    gltf = load(path)
    # root (z-up -> y-up), Ground, crank, trace, the sun and the default camera
    assert [n.name for n in gltf.nodes] == ["Crank", "Ground", "crank", "trace tip", "sun",
                                            "camera"]
    assert gltf.nodes[0].children == [1, 2, 3, 4, 5]
    np.testing.assert_allclose(gltf.nodes[0].rotation, [-math.sqrt(0.5), 0, 0, math.sqrt(0.5)])
    assert gltf.scenes[gltf.scene].nodes == [0]
    np.testing.assert_allclose(gltf.nodes[2].translation, [0.001, 0.002, 0], rtol=1e-6)

    (anim,) = gltf.animations
    assert len(anim.samplers) == 2 and len(anim.channels) == 2  # only the crank moves
    assert {(c.target.node, c.target.path) for c in anim.channels} == {
        (2, "translation"), (2, "rotation")}
    for sampler in anim.samplers:
        assert sampler.interpolation == "LINEAR"
        times = accessor_data(gltf, sampler.input)[:, 0]
        assert len(times) == 73
        assert times[0] == 0.0 and times[-1] == pytest.approx(10.0)
        assert gltf.accessors[sampler.input].max == [pytest.approx(10.0)]
    by_path = {c.target.path: anim.samplers[c.sampler] for c in anim.channels}
    translations = accessor_data(gltf, by_path["translation"].output)
    rotations = accessor_data(gltf, by_path["rotation"].output).astype(float)
    assert translations.shape == (73, 3) and rotations.shape == (73, 4)
    np.testing.assert_allclose(translations[0], [0.001, 0.002, 0], rtol=1e-6)
    np.testing.assert_allclose(translations[-1], scene.poses[-1, 1, :3, 3] * 1e-3, rtol=1e-6)
    for k in (0, 1, 36, 72):
        np.testing.assert_allclose(quat_matrix(rotations[k]), scene.poses[k, 1, :3, :3],
                                   atol=1e-6)
    # continuous signs: the last key is -identity, not +identity
    assert all(rotations[k] @ rotations[k + 1] > 0 for k in range(72))
    np.testing.assert_allclose(rotations[-1], [0, 0, 0, -1], atol=1e-6)


def test_meshes_materials_units_and_lines(tmp_path: Path) -> None:
    scene = crank_scene(3)
    write_gltf(scene, tmp_path / "c.glb")
    gltf = load(tmp_path / "c.glb")
    ground, crank, trace = (gltf.meshes[gltf.nodes[i].mesh] for i in (1, 2, 3))
    # Ground has no geometry: an axis triad, three LINES (red, green, blue)
    assert [p.mode for p in ground.primitives] == [1, 1, 1]
    colors = [gltf.materials[p.material].pbrMetallicRoughness.baseColorFactor
              for p in ground.primitives]
    assert colors == [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]]
    # crank: link shape, box, marker triad (3 lines), polyline
    assert [p.mode for p in crank.primitives] == [4, 4, 1, 1, 1, 3]
    link_shape = crank.primitives[0]
    pos = accessor_data(gltf, link_shape.attributes.POSITION)
    np.testing.assert_allclose(pos.min(axis=0), [-0.001, -0.001, -0.00025], rtol=1e-6)
    np.testing.assert_allclose(pos.max(axis=0), [0.006, 0.001, 0.00025], rtol=1e-6)
    assert gltf.accessors[link_shape.attributes.POSITION].max == pytest.approx(
        [0.006, 0.001, 0.00025])
    normals = accessor_data(gltf, link_shape.attributes.NORMAL)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    indices = accessor_data(gltf, link_shape.indices)
    assert indices.max() < len(pos) and len(indices) % 3 == 0
    yellow = gltf.materials[link_shape.material]
    assert yellow.pbrMetallicRoughness.baseColorFactor == [1, 1, 0, 1]
    assert yellow.alphaMode == "OPAQUE"
    glass = gltf.materials[crank.primitives[1].material]
    assert glass.alphaMode == "BLEND"
    assert glass.pbrMetallicRoughness.baseColorFactor == [0, 0, 1, 0.5]
    marker = accessor_data(gltf, crank.primitives[2].attributes.POSITION)
    np.testing.assert_allclose(marker, [[0, 0, 0], [0.002, 0, 0]], atol=1e-9)
    assert len(accessor_data(gltf, trace.primitives[0].attributes.POSITION)) == 3
    assert srgb_to_linear(0.5) == pytest.approx(0.21404, abs=1e-5)


def test_four_links_and_static_pose(tmp_path: Path) -> None:
    write_gltf(four_link_scene(73), tmp_path / "four.glb")
    gltf = load(tmp_path / "four.glb")
    assert len(gltf.nodes) == 7  # root, 4 links, sun, camera
    (anim,) = gltf.animations
    assert len(anim.samplers) == 6
    assert all(gltf.accessors[s.input].count == 73 for s in anim.samplers)

    write_gltf(crank_scene(1), tmp_path / "pose.glb")
    gltf = load(tmp_path / "pose.glb")
    assert gltf.animations == []
    assert len(gltf.nodes) == 6


def test_repeated_times_are_dropped_for_strictly_increasing_input(tmp_path: Path) -> None:
    scene = crank_scene(5)
    times = np.array([0.0, 2.5, 2.5, 7.5, 10.0])
    scene = Scene(scene.name, "m", scene.links, scene.poses, times, (), 10.0)
    write_gltf(scene, tmp_path / "t.glb")
    gltf = load(tmp_path / "t.glb")
    sampler = gltf.animations[0].samplers[0]
    np.testing.assert_allclose(accessor_data(gltf, sampler.input)[:, 0], [0, 2.5, 7.5, 10])
    np.testing.assert_allclose(accessor_data(gltf, sampler.output)[1], scene.poses[2, 1, :3, 3])


def test_embedded_gltf_matches_glb(tmp_path: Path) -> None:
    scene = crank_scene(9)
    write_gltf(scene, tmp_path / "c.gltf")
    text = (tmp_path / "c.gltf").read_text()
    assert '"uri":"data:application/octet-stream;base64,' in text
    gltf = load(tmp_path / "c.gltf")
    glb = load_bytes(gltf_bytes(scene), tmp_path)
    assert len(gltf.nodes) == len(glb.nodes) == 6
    a = gltf.animations[0].samplers[1]
    np.testing.assert_array_equal(accessor_data(gltf, a.output), accessor_data(glb, a.output))


def load_bytes(data: bytes, folder: Path) -> pygltflib.GLTF2:
    path = folder / "tmp_loaded.glb"
    path.write_bytes(data)
    return load(path)


def test_byte_identical_output_and_golden(tmp_path: Path) -> None:
    scene = crank_scene(5, cycle_time=2.0, small=True)
    assert gltf_bytes(scene) == gltf_bytes(crank_scene(5, cycle_time=2.0, small=True))
    golden = GOLDEN / "crank_small.glb"
    if UPDATE_GOLDEN:
        write_gltf(scene, golden)
    write_gltf(scene, tmp_path / "out.glb")
    assert (tmp_path / "out.glb").read_bytes() == golden.read_bytes()
    assert golden.stat().st_size < 8000


def test_bad_suffix_and_failing_writer_leave_no_file(tmp_path: Path, monkeypatch) -> None:
    with pytest.raises(ArgumentError) as info:
        write_gltf(crank_scene(2), tmp_path / "x.obj")
    assert info.value.location.file == str(tmp_path / "x.obj")
    target = tmp_path / "x.glb"
    target.write_bytes(b"old")
    import linkc.export.atomic as atomic

    real_fsync = atomic.os.fsync

    def failing_fsync(fd: int) -> None:  # fails after the bytes were written
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", failing_fsync)
    with pytest.raises(LinkcError) as err:
        write_gltf(crank_scene(2), target)
    monkeypatch.setattr(atomic.os, "fsync", real_fsync)
    assert "No space left on device" in str(err.value)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.glb"]


def test_mesh_file_geometry_is_exported(tmp_path: Path) -> None:
    import trimesh

    trimesh.creation.box(extents=[2, 4, 6]).export(tmp_path / "part.stl")
    shapes = build_shapes(
        geometry_items([{"mesh": "part.stl", "color": "tomato"}], tmp_path), {})
    scene = Scene("Part", "cm", (LinkVisual("part", shapes),), np.eye(4)[None, None],
                  np.zeros(1), (), 10.0)
    write_gltf(scene, tmp_path / "part.glb")
    gltf = load(tmp_path / "part.glb")
    prim = gltf.meshes[0].primitives[0]
    assert gltf.accessors[prim.attributes.POSITION].max == pytest.approx([0.01, 0.02, 0.03])


@requires_gltf_validator
@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
@pytest.mark.parametrize("frames", [1, 73])
def test_khronos_validator_accepts_the_crank(tmp_path: Path, suffix: str, frames: int) -> None:
    path = tmp_path / f"crank{suffix}"
    write_gltf(crank_scene(frames), path)
    status, report = gltf_problems(path)
    assert status == 0, report
    assert " 0 errors" in report


@requires_gltf_validator
def test_khronos_validator_accepts_four_links(tmp_path: Path) -> None:
    path = tmp_path / "four.glb"
    write_gltf(four_link_scene(73), path)
    status, report = gltf_problems(path)
    assert status == 0, report


@requires_gltf_validator
def test_khronos_validator_reports_a_broken_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.glb"
    data = bytearray(gltf_bytes(crank_scene(3)))
    data[8:12] = (len(data) + 4).to_bytes(4, "little")  # wrong total length in the header
    path.write_bytes(bytes(data))
    status, report = gltf_problems(path)
    assert status == 1 and "error" in report

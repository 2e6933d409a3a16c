"""Pictures worth looking at: links without geometry drawn from their joint markers (bars,
cylinders on rotational axes, boxes on sliders, spheres), attached models' geometry, and
the lights and default camera of the VRML and glTF exports. Fresh models, not the bundled.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS

#: a mechanism without any geometry: a crank, a rod, a tilted slider and a ball-jointed arm
BARE = """\
linkc: 1
name: Bare
parameters: {r: 4, l: 10}
pairs:
  - {type: rotational, variables: [t], lower: Workbench, upper: crank}
  - type: rotational
    variables: [u]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: rod
  - type: rotational
    variables: [w]
    lower: {link: rod, marker: {translate: [l, 0, 0]}}
    upper: block
  - type: translational
    variables: [x]
    lower: {link: Workbench, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    loop_variables: [u, w]
  - type: spherical
    variables: [a, b, c]
    lower: {link: block, marker: {translate: [0, 0, 3]}}
    upper: {link: pointer, marker: {translate: [0, 0, -5]}}
drive: {t: 40deg, u: -55deg, w: 15deg}
"""


def _linkage(tmp_path: Path, text: str = BARE):
    import linkc

    path = tmp_path / "bare.yaml"
    path.write_text(text)
    return linkc.compile_file(path)


def _meshes(shapes) -> list:
    return [s.mesh for s in shapes if s.kind == "mesh"]


def test_links_without_geometry_are_drawn_from_their_joints(tmp_path: Path) -> None:
    from linkc.export.build_scene import link_shapes

    lk = _linkage(tmp_path)
    shapes = link_shapes(lk)
    assert "Ground" not in shapes  # no pair of its own: left out as before
    assert set(shapes) == {"Workbench", "crank", "rod", "block", "pointer"}
    # the crank: a bar from its joint A (origin) to B (r, 0, 0), a cylinder about z at each
    crank = _meshes(shapes["crank"])
    bar = crank[0]
    lo, hi = bar.bounds
    t = math.radians(40)  # the extent of the joint markers: from A to the block along x
    size = 0.025 * (4 * math.cos(t) + math.sqrt(100 - (4 * math.sin(t)) ** 2))
    assert lo[0] < 0 < 4 < hi[0] and hi[0] - lo[0] == pytest.approx(4 + size, rel=1e-6)
    assert hi[2] - lo[2] == pytest.approx(0.5 * size)  # thin along the joint axis (z)
    cylinders = crank[1:]
    assert len(cylinders) == 2
    # about z: at A the crank is the upper link (a short hub), at B the lower (a longer pin)
    for mesh, x, height in zip(cylinders, (0.0, 4.0), (1.6, 2.2), strict=True):
        clo, chi = mesh.bounds
        assert (clo[0] + chi[0]) / 2 == pytest.approx(x, abs=1e-9)
        assert chi[0] - clo[0] == pytest.approx(1.6 * size, rel=1e-3)
        assert chi[2] - clo[2] == pytest.approx(height * size)
    # the slider: a long rail on the Workbench along its x-axis, a short block on the block
    rails = [m for m in _meshes(shapes["Workbench"]) if np.ptp(m.bounds[:, 0]) >
             3 * np.ptp(m.bounds[:, 1])]
    assert len(rails) == 1
    block = _meshes(shapes["block"])
    assert any(math.isclose(np.ptp(m.bounds[:, 0]), 2.4 * size) for m in block)
    # the spherical joint: a sphere on the block at (0, 0, 3) and on the pointer at (0, 0, -5)
    spheres = [m for m in _meshes(shapes["pointer"])
               if np.allclose(np.ptp(m.bounds, axis=0), 1.8 * size, rtol=0.05)]
    assert len(spheres) == 1
    assert np.allclose(spheres[0].vertices.mean(axis=0), [0, 0, -5], atol=1e-6)


def test_default_pictures_replace_text_labels(tmp_path: Path) -> None:
    from linkc.export.build_scene import pose_scene
    from linkc.export.vrml import vrml_text
    from linkc.numeric.pose import solve_pose

    lk = _linkage(tmp_path)
    text = vrml_text(pose_scene(lk, solve_pose(lk)))
    assert "Text {" not in text and "FontStyle" not in text
    assert text.count("IndexedFaceSet") >= 10


def test_attached_models_bring_their_geometry() -> None:
    import linkc
    from linkc.export.build_scene import link_shapes

    engine = linkc.compile_file(MODELS / "v_engine.yaml")
    piston = linkc.compile_file(MODELS / "piston.yaml")
    shapes = link_shapes(engine)
    own = link_shapes(piston)
    for k in range(1, 5):
        for link in ("Crank", "ConnectingRod", "Slider", "Pin"):
            a, b = shapes[f"piston{k}.{link}"], own[link]
            assert len(a) == len(b)
            for sa, sb in zip(a, b, strict=True):
                assert sa.color == sb.color
                np.testing.assert_allclose(sa.mesh.bounds, sb.mesh.bounds, atol=1e-9)


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_gltf_has_a_sun_and_a_camera_framing_the_motion(tmp_path: Path) -> None:
    import pygltflib

    from linkc.export.build_scene import motion_scene
    from linkc.export.gltf import SUN_DIRECTION, gltf_bytes
    from linkc.export.vrml import scene_bounds
    from linkc.numeric.motion import motion_from_keyframes, solve_motion

    lk = _linkage(tmp_path)
    motion = solve_motion(lk, motion_from_keyframes(lk, [{"t": 0.0}, {"t": 2 * math.pi}],
                                                    resolution=36))
    scene = motion_scene(motion, markers="all")  # marker triads: unlit lines
    (tmp_path / "m.glb").write_bytes(gltf_bytes(scene))
    g = pygltflib.GLTF2().load(str(tmp_path / "m.glb"))
    assert {"KHR_lights_punctual", "KHR_materials_unlit"} <= set(g.extensionsUsed)
    (light,) = g.extensions["KHR_lights_punctual"]["lights"]
    assert light["type"] == "directional"
    sun = next(n for n in g.nodes if n.name == "sun")
    assert sun.extensions == {"KHR_lights_punctual": {"light": 0}}
    shine = -_quat_matrix(sun.rotation)[:, 2]  # a directional light shines along its -z
    np.testing.assert_allclose(shine, np.array(SUN_DIRECTION) / np.linalg.norm(SUN_DIRECTION),
                               atol=1e-6)
    camera_node = next(n for n in g.nodes if n.camera is not None)
    yfov = g.cameras[camera_node.camera].perspective.yfov
    lo, hi = scene_bounds(scene)
    metres = scene.metres_per_unit
    centre, radius = 0.5 * (lo + hi) * metres, 0.5 * np.linalg.norm(hi - lo) * metres
    eye = np.array(camera_node.translation)
    forward = -_quat_matrix(camera_node.rotation)[:, 2]
    to_centre = centre - eye
    distance = float(np.linalg.norm(to_centre))
    np.testing.assert_allclose(forward, to_centre / distance, atol=1e-5)  # looks at it
    assert radius <= distance * math.sin(yfov / 2) <= 1.5 * radius  # and frames it all


def test_vrml_has_a_sun_and_headlight(tmp_path: Path) -> None:
    from linkc.export.build_scene import pose_scene
    from linkc.export.vrml import vrml_text
    from linkc.numeric.pose import solve_pose

    lk = _linkage(tmp_path)
    text = vrml_text(pose_scene(lk, solve_pose(lk)))
    assert "headlight TRUE" in text
    assert "DirectionalLight { direction 0.35 0.55 -1" in text
    assert "specularColor" in text

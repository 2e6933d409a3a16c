"""Bundled models animated and exported: files parsed back against the solved poses and
checked by the real validators (tovrmlx3d, Khronos glTF validator)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib
import pytest
from conftest import compiled
from test_gltf import accessor_data, quat_matrix
from test_vrml import field_numbers, node_body, tokens
from validators import (
    gltf_problems,
    requires_gltf_validator,
    requires_tovrmlx3d,
    vrml_problems,
)

from linkc.export.build_scene import motion_scene
from linkc.export.gltf import write_gltf
from linkc.export.vrml import write_vrml
from linkc.numeric.motion import motion_from_document, solve_motion

CASES = {
    "fourbar": ("fourbar.yaml", "crank", None, 73),
    "puma": ("puma560.yaml", "three_keyframes", "link6", 11),
}


def scene_of(case: str):
    model, motion_name, markers, frames = CASES[case]
    lk = compiled(model)
    motion = solve_motion(lk, motion_from_document(lk, motion_name))
    assert motion.frame_count == frames
    return lk, motion, motion_scene(motion, markers=markers, marker_size=150.0)


@pytest.mark.parametrize("case", sorted(CASES))
def test_vrml_interpolators_match_the_solved_poses(case: str, tmp_path: Path) -> None:
    lk, motion, scene = scene_of(case)
    path = tmp_path / f"{case}.wrl"
    write_vrml(scene, path)
    toks = tokens(path.read_text())
    moving = [lk.links[i] for i in range(len(lk.links))
              if np.ptp(motion.link_transforms[:, i], axis=0).max() > 1e-12]
    assert toks.count("PositionInterpolator") == len(moving)
    assert toks.count("OrientationInterpolator") == len(moving)
    assert toks.count("TimeSensor") == 1
    for link in moving:
        body = node_body(toks, f"{link}_Position")
        keys = field_numbers(toks, body, "key")
        values = field_numbers(toks, body, "keyValue").reshape(-1, 3)
        assert keys.size == motion.frame_count and values.shape[0] == keys.size
        t = motion.link_transforms[:, lk.link_index[link], :3, 3]
        assert values[0] == pytest.approx(t[0], abs=1e-4 * max(1, np.abs(t).max()))
        assert values[-1] == pytest.approx(t[-1], abs=1e-4 * max(1, np.abs(t).max()))
    if case == "puma":
        trace = motion.trace_points(motion.spec.traces[0])
        body = node_body(toks, "Trace_link6__150__0__0_")
        pts = field_numbers(toks, body, "point", deep=True).reshape(-1, 3)
        assert pts.shape == (11, 3)
        assert pts[-1] == pytest.approx(trace[-1], abs=1e-3)


@pytest.mark.parametrize("case", sorted(CASES))
def test_gltf_animation_matches_the_solved_poses(case: str, tmp_path: Path) -> None:
    lk, motion, scene = scene_of(case)
    path = tmp_path / f"{case}.glb"
    write_gltf(scene, path)
    gltf = pygltflib.GLTF2().load(str(path))
    names = [n.name for n in gltf.nodes]
    shown = [n for n in lk.links if n != lk.ground]
    assert names[1 : 1 + len(shown)] == shown
    (anim,) = gltf.animations
    metres = 1e-3 if lk.length_unit == "mm" else 1.0
    for channel in anim.channels:
        sampler = anim.samplers[channel.sampler]
        times = accessor_data(gltf, sampler.input)[:, 0]
        assert times.size == motion.frame_count
        assert times[0] == 0.0 and times[-1] == pytest.approx(10.0)
        link = gltf.nodes[channel.target.node].name
        t = motion.link_transforms[:, lk.link_index[link]]
        values = accessor_data(gltf, sampler.output)
        if channel.target.path == "translation":
            assert values[-1] == pytest.approx(t[-1, :3, 3] * metres, abs=1e-5)
            assert values[0] == pytest.approx(t[0, :3, 3] * metres, abs=1e-5)
        else:
            assert quat_matrix(values[-1]) == pytest.approx(t[-1, :3, :3], abs=1e-5)


@requires_tovrmlx3d
@pytest.mark.parametrize("case", sorted(CASES))
def test_tovrmlx3d_accepts_the_bundled_animations(case: str, tmp_path: Path) -> None:
    _, _, scene = scene_of(case)
    path = tmp_path / f"{case}.wrl"
    write_vrml(scene, path)
    assert vrml_problems(path) == []


@requires_gltf_validator
@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_khronos_validator_accepts_the_bundled_animations(
    case: str, suffix: str, tmp_path: Path
) -> None:
    _, _, scene = scene_of(case)
    path = tmp_path / f"{case}{suffix}"
    write_gltf(scene, path)
    status, report = gltf_problems(path)
    assert status == 0, report
    assert " 0 errors" in report

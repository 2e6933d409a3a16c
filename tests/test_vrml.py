"""VRML97 export: scenes built by hand, written, parsed back and validated."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import geometry_items
from validators import requires_tovrmlx3d, vrml_problems

from linkc.errors import LinkcError
from linkc.export.atomic import atomic_open
from linkc.export.scene import LinkVisual, Scene, Trace
from linkc.export.vrml import Viewpoint, def_names, fmt, orientation_keys, write_vrml
from linkc.geometry import build_shapes
from linkc.geometry.numbers import rotation_matrix
from linkc.geometry.rotations import quaternions_from_matrices

GOLDEN = Path(__file__).parent / "golden"
UPDATE_GOLDEN = os.environ.get("LINKC_UPDATE_GOLDEN") == "1"


# -- scenes ------------------------------------------------------------------------------


def crank_scene(frames: int = 73, cycle_time: float = 10.0, small: bool = False) -> Scene:
    """Ground (no geometry) and a crank turning once about z at (1, 2, 0), a tip trace."""
    if small:
        items = [{"box": {"size": [5, 1, 0.5]}, "transform": {"translate": [2.5, 0, 0]},
                  "color": "yellow"}]
    else:
        items = [
            {"link_shape": {"length": 5, "r1": 1, "r2": 1, "width": 0.5}, "color": "yellow"},
            {"box": {"size": [1, 1, 1]}, "transform": {"translate": [5, 0, 0]},
             "color": [0, 0, 1], "opacity": 0.5},
            {"marker": {"size": 2}},
            {"polyline": {"points": [[0, 0, 0], [5, 0, 1]]}, "color": "#ff0000"},
        ]
    crank = LinkVisual("crank", build_shapes(geometry_items(items), {}))
    theta = np.linspace(0.0, 2.0 * math.pi, frames)
    poses = np.tile(np.eye(4), (frames, 2, 1, 1))
    for k, t in enumerate(theta):
        poses[k, 1, :3, :3] = rotation_matrix([0, 0, 1], t)
        poses[k, 1, :3, 3] = [1.0, 2.0, 0.0]
    tip = poses[:, 1, :3, 3] + 5.0 * np.column_stack([np.cos(theta), np.sin(theta), 0 * theta])
    return Scene(
        name="Crank",
        length_unit="mm",
        links=(LinkVisual("Ground"), crank),
        poses=poses,
        times=np.linspace(0.0, cycle_time, frames),
        traces=(Trace("tip", tip),),
        cycle_time=cycle_time,
    )


def four_link_scene(frames: int = 73) -> Scene:
    """Four links (a four-bar-like motion with arbitrary but smooth 3D poses)."""
    names = ["Ground", "link1", "link2", "link3"]
    shapes = [
        (),
        build_shapes(geometry_items([{"link_shape": {"length": 5, "r1": 1, "r2": 1,
                                                     "width": 0.1}, "color": "yellow"}]), {}),
        build_shapes(geometry_items([{"link_shape": {"length": 10, "r1": 1, "r2": 1,
                                                     "width": 0.1}, "color": [0.5, 0.5, 1]}]), {}),
        build_shapes(geometry_items([{"cylinder": {"radius": 1, "height": 15}, "opacity": 0.4},
                                     {"sphere": {"radius": 1}}]), {}),
    ]
    t = np.linspace(0.0, 2.0 * math.pi, frames)
    poses = np.tile(np.eye(4), (frames, 4, 1, 1))
    for k, a in enumerate(t):
        poses[k, 1, :3, :3] = rotation_matrix([0, 0, 1], a)
        poses[k, 2, :3, :3] = rotation_matrix([0.2, 0, 1], 0.5 * math.sin(a))
        poses[k, 2, :3, 3] = [5 * math.cos(a), 5 * math.sin(a), 0.0]
        poses[k, 3, :3, :3] = rotation_matrix([1, 1, 1], 3 * a)
        poses[k, 3, :3, 3] = [15.0, 0.0, 0.5 * math.cos(a)]
    return Scene("FourLinks", "mm", tuple(LinkVisual(n, s) for n, s in zip(names, shapes,
                 strict=True)), poses, np.linspace(0, 10, frames), (), 10.0)


# -- a tiny VRML reader ------------------------------------------------------------------

_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|#[^\n]*|[{}\[\]]|[^\s{}\[\],"#]+')


def tokens(text: str) -> list[str]:
    """VRML tokens without comments (commas are whitespace)."""
    return [t for t in _TOKEN.findall(text) if not t.startswith("#")]


def node_body(toks: list[str], def_name: str) -> int:
    """Index just after the ``{`` of the node DEF'd as ``def_name``."""
    i = toks.index("DEF", 0)
    while True:
        if toks[i] == "DEF" and toks[i + 1] == def_name:
            assert toks[i + 3] == "{"
            return i + 4
        i = toks.index("DEF", i + 1)


def field_numbers(toks: list[str], start: int, name: str, deep: bool = False) -> np.ndarray:
    """The numbers of field ``name`` of the node whose body starts at ``start``
    (a bracketed list or the single value's numbers up to the next word); ``deep``
    also looks into nested nodes."""
    depth = 0
    i = start
    while True:
        t = toks[i]
        if t in "{[":
            depth += 1
        elif t in "}]":
            if depth == 0:
                raise KeyError(name)
            depth -= 1
        elif (depth == 0 or deep) and t == name:
            break
        i += 1
    i += 1
    out = []
    if toks[i] == "[":
        i += 1
        while toks[i] != "]":
            out.append(float(toks[i]))
            i += 1
    else:
        while re.fullmatch(r"[-+0-9.eE]+", toks[i]):
            out.append(float(toks[i]))
            i += 1
    return np.asarray(out)


def axis_angle_matrix(row: np.ndarray) -> np.ndarray:
    return rotation_matrix(row[:3], row[3])


# -- tests -------------------------------------------------------------------------------


def test_crank_animation_nodes_keys_and_first_last_values(tmp_path: Path) -> None:
    scene = crank_scene(73)
    path = tmp_path / "crank.wrl"
    write_vrml(scene, path)
    text = path.read_text()
    assert text.startswith("#VRML V2.0 utf8\n")
    toks = tokens(text)
    assert toks.count("TimeSensor") == 1
    assert toks.count("PositionInterpolator") == 1  # Ground does not move
    assert toks.count("OrientationInterpolator") == 1
    assert toks.count("ROUTE") == 4
    body = node_body(toks, "Clock")
    assert field_numbers(toks, body, "cycleInterval").tolist() == [10.0]
    assert toks[toks.index("loop", body) + 1] == "TRUE"

    pos = node_body(toks, "crank_Position")
    keys = field_numbers(toks, pos, "key")
    values = field_numbers(toks, pos, "keyValue").reshape(-1, 3)
    assert len(keys) == 73 and keys[0] == 0.0 and keys[-1] == 1.0
    assert keys[36] == pytest.approx(0.5)
    assert values.shape == (73, 3)
    np.testing.assert_allclose(values[0], [1, 2, 0])
    np.testing.assert_allclose(values[-1], scene.poses[-1, 1, :3, 3])

    ori = node_body(toks, "crank_Orientation")
    okeys = field_numbers(toks, ori, "key")
    ovalues = field_numbers(toks, ori, "keyValue").reshape(-1, 4)
    assert len(okeys) == 73 == len(ovalues)  # 5 deg steps need no extra keys
    for k in (0, 1, 36, 72):
        np.testing.assert_allclose(axis_angle_matrix(ovalues[k]), scene.poses[k, 1, :3, :3],
                                   atol=1e-5)
    assert ovalues[1, 3] == pytest.approx(math.radians(5), abs=1e-6)
    # axis-angle values run continuously: crank angle 0 .. 2 pi about +z
    np.testing.assert_allclose(ovalues[:, 3], np.linspace(0, 2 * math.pi, 73), atol=1e-5)
    assert "ROUTE crank_Orientation.value_changed TO crank.set_rotation" in text


def test_orientation_keys_inserted_so_consecutive_steps_stay_below_pi() -> None:
    angles = [0.0, math.radians(170), math.radians(350), math.radians(530)]
    quats = quaternions_from_matrices(np.array([rotation_matrix([0, 0, 1], a) for a in angles]))
    keys, values = orientation_keys(np.array([0.0, 0.25, 0.5, 1.0]), quats)
    # each 170/180 deg step is split in two
    np.testing.assert_allclose(keys, [0, 0.125, 0.25, 0.375, 0.5, 0.75, 1.0])
    steps = [2 * math.acos(min(1.0, abs(values[k] @ values[k + 1])))
             for k in range(len(values) - 1)]
    assert max(steps) < math.pi / 2 + 1e-9
    # the inserted key lies half way (85 deg) and the path keeps turning positively
    half = rotation_matrix([0, 0, 1], math.radians(85))
    m = quaternions_from_matrices(half[None])[0]
    assert abs(values[1] @ m) == pytest.approx(1.0)
    assert all(values[k] @ values[k + 1] > 0 for k in range(len(values) - 1))


def test_half_turn_steps_are_resampled_in_the_file(tmp_path: Path) -> None:
    scene = crank_scene(5)  # 90 deg per frame: exactly the limit, no split
    write_vrml(scene, tmp_path / "a.wrl")
    toks = tokens((tmp_path / "a.wrl").read_text())
    assert len(field_numbers(toks, node_body(toks, "crank_Orientation"), "key")) == 5
    scene = crank_scene(3)  # 180 deg per frame: split into two 90 deg steps each
    write_vrml(scene, tmp_path / "b.wrl")
    toks = tokens((tmp_path / "b.wrl").read_text())
    body = node_body(toks, "crank_Orientation")
    np.testing.assert_allclose(field_numbers(toks, body, "key"), [0, 0.25, 0.5, 0.75, 1])
    values = field_numbers(toks, body, "keyValue").reshape(-1, 4)
    np.testing.assert_allclose(values[:, 3], [0, math.pi / 2, math.pi, 1.5 * math.pi,
                                              2 * math.pi], atol=1e-5)
    # positions stay on the frame keys
    assert len(field_numbers(toks, node_body(toks, "crank_Position"), "key")) == 3


def test_static_pose_has_no_animation_and_names_unshaped_links(tmp_path: Path) -> None:
    scene = crank_scene(1)
    write_vrml(scene, tmp_path / "pose.wrl")
    text = (tmp_path / "pose.wrl").read_text()
    toks = tokens(text)
    for word in ("TimeSensor", "PositionInterpolator", "OrientationInterpolator", "ROUTE"):
        assert word not in toks
    assert toks.count("Text") == 1  # only Ground has no geometry
    assert '"Ground"' in toks
    body = node_body(toks, "crank")
    assert field_numbers(toks, body, "translation").tolist() == [1.0, 2.0, 0.0]
    assert field_numbers(toks, body, "rotation").tolist() == [0.0, 0.0, 1.0, 0.0]


def test_traces_materials_markers_and_lines(tmp_path: Path) -> None:
    scene = crank_scene(73)
    write_vrml(scene, tmp_path / "c.wrl")
    text = (tmp_path / "c.wrl").read_text()
    toks = tokens(text)
    trace = node_body(toks, "Trace_tip")
    pts = field_numbers(toks, trace, "point", deep=True).reshape(-1, 3)
    assert pts.shape == (73, 3)
    np.testing.assert_allclose(pts[0], [6, 2, 0])
    np.testing.assert_allclose(pts[18], [1, 7, 0], atol=1e-5)
    assert toks.count("IndexedLineSet") == 3  # marker triad, polyline, trace
    assert toks.count("IndexedFaceSet") == 2
    assert "diffuseColor 0 0 1 specularColor 0.25 0.25 0.25 shininess 0.3 transparency 0.5" in text
    assert "diffuseColor 1 1 0 specularColor 0.25 0.25 0.25 shininess 0.3 transparency 0" in text
    assert "color Color { color [ 1 0 0, 0 1 0, 0 0 1 ] }" in text
    assert "point [ 0 0 0, 2 0 0, 0 2 0, 0 0 2 ]" in text  # marker of size 2


def test_default_viewpoint_frames_the_whole_motion(tmp_path: Path) -> None:
    scene = crank_scene(73, small=True)  # flat: top view first
    write_vrml(scene, tmp_path / "v.wrl")
    toks = tokens((tmp_path / "v.wrl").read_text())
    first = toks.index("Viewpoint") + 2
    assert toks[toks.index("description", first) + 1] == '"Top (xy)"'
    position = field_numbers(toks, first, "position")
    # the crank (box 0..5 along x, y +-0.5) sweeps x, y in [1-5.1, 1+5.1] x [2-5.1, 2+5.1]
    np.testing.assert_allclose(position[:2], [1, 2], atol=0.03)
    reach = math.hypot(5, 0.5)
    half_diagonal = math.hypot(2 * reach, 2 * reach, 0.5) / 2
    assert position[2] == pytest.approx(1.1 * half_diagonal / math.sin(math.pi / 8), rel=0.02)
    assert field_numbers(toks, first, "orientation").tolist() == [0, 0, 1, 0]

    vp = Viewpoint(position=(0, -50, 0), target=(0, 0, 0), description="Mine")
    write_vrml(scene, tmp_path / "w.wrl", viewpoint=vp)
    toks = tokens((tmp_path / "w.wrl").read_text())
    first = toks.index("Viewpoint") + 2
    assert toks[toks.index("description", first) + 1] == '"Mine"'
    orientation = field_numbers(toks, first, "orientation")
    np.testing.assert_allclose(axis_angle_matrix(orientation) @ [0, 0, -1], [0, 1, 0],
                               atol=1e-5)
    assert toks.count("Viewpoint") == 5


def test_names_numbers_and_determinism(tmp_path: Path) -> None:
    assert def_names(["link 1", "link_1", "1st", "ok"]) == ["link_1", "link_1_2", "N_1st", "ok"]
    assert fmt(-0.0) == "0" and fmt(1e-17) == "0" and fmt(1 / 3) == "0.333333"
    assert fmt(123456789.0) == "1.23457e+08"
    scene = four_link_scene(20)
    write_vrml(scene, tmp_path / "a.wrl")
    write_vrml(scene, tmp_path / "b.wrl")
    assert (tmp_path / "a.wrl").read_bytes() == (tmp_path / "b.wrl").read_bytes()
    toks = tokens((tmp_path / "a.wrl").read_text())
    assert toks.count("PositionInterpolator") == 3
    assert toks.count("ROUTE") == 12


def test_golden_small_vrml(tmp_path: Path) -> None:
    scene = crank_scene(5, cycle_time=2.0, small=True)
    golden = GOLDEN / "crank_small.wrl"
    if UPDATE_GOLDEN:
        write_vrml(scene, golden)
    write_vrml(scene, tmp_path / "out.wrl")
    assert (tmp_path / "out.wrl").read_bytes() == golden.read_bytes()
    assert golden.stat().st_size < 8000


def test_atomic_write_leaves_no_partial_file(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "out.wrl"
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write("partial")
        raise RuntimeError("writer failed midway")
    assert list(tmp_path.iterdir()) == []

    target.write_text("old content")
    import linkc.export.vrml as vrml

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(vrml._Writer, "shape", broken)
    with pytest.raises(RuntimeError):
        write_vrml(crank_scene(3), target)
    assert target.read_text() == "old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.wrl"]


def test_unwritable_target_is_a_located_linkc_error(tmp_path: Path) -> None:
    target = tmp_path / "missing" / "x.wrl"
    with pytest.raises(LinkcError) as info:
        write_vrml(crank_scene(2), target)
    assert info.value.location.file == str(target)
    assert "cannot write" in info.value.message


@requires_tovrmlx3d
@pytest.mark.parametrize("frames", [1, 3, 73])
def test_tovrmlx3d_accepts_the_crank(tmp_path: Path, frames: int) -> None:
    path = tmp_path / "crank.wrl"
    write_vrml(crank_scene(frames), path, viewpoint=Viewpoint((0, 0, 40), description='a "q"'))
    assert vrml_problems(path) == []


@requires_tovrmlx3d
def test_tovrmlx3d_accepts_four_links(tmp_path: Path) -> None:
    path = tmp_path / "four.wrl"
    write_vrml(four_link_scene(73), path)
    assert vrml_problems(path) == []


@requires_tovrmlx3d
def test_tovrmlx3d_reports_a_broken_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.wrl"
    path.write_text("#VRML V2.0 utf8\nTransform { nosuchfield 1 }\n")
    assert vrml_problems(path)  # the validator really reports problems


def test_numbers_are_written_as_fmt_writes_each() -> None:
    """The writer formats whole arrays at once; each number reads as :func:`fmt` gives it
    (no negative zero, noise below 1e-12 as 0, ``%.6g``)."""
    from linkc.export.vrml import _numbers, _rows

    rng = np.random.default_rng(3)
    values = np.concatenate([rng.standard_normal(600) * 10.0 ** rng.integers(-15, 15, 600),
                             [0.0, -0.0, 1e-12, -1e-12, 9.99e-13, -9.99e-13, 1e-7, 123456.5,
                              1234567.0, -5e-324]])
    assert _numbers(values) == " ".join(fmt(float(v)) for v in values)
    rows = [" ".join(fmt(float(v)) for v in row) for row in values.reshape(-1, 2)]
    lines = [", ".join(rows[i:i + 4]) for i in range(0, len(rows), 4)]
    assert _rows(values.reshape(-1, 2), 4, "  ") == ",\n  ".join(lines)

"""The JSON writer (orjson): exact floats, numpy arrays, -0.0 as 0.0, NaN/infinity refused
with their place in the document, motion frames equal to the one-pose documents."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import compiled

from linkc.errors import SolveError
from linkc.export.json_out import STREAM_BLOCK, dumps, motion_frames, pose_document


def test_floats_round_trip_exactly_and_arrays_are_written() -> None:
    rng = np.random.default_rng(7)
    values = [float(v) for v in rng.standard_normal(200) * 10.0 ** rng.integers(-12, 12, 200)]
    values += [1e-7, 5e-324, 1.7976931348623157e308, 0.1, 1 / 3]
    doc = {"floats": values, "array": np.array(values).reshape(-1, 5)}
    back = json.loads(dumps(doc))
    assert back["floats"] == values  # the very same doubles
    assert back["array"] == np.array(values).reshape(-1, 5).tolist()
    assert dumps(doc) == dumps(doc)
    assert dumps({"a": 1}, indent=False) == '{"a":1}\n'


@pytest.mark.parametrize(("doc", "where"), [
    ({"a": [1.0, {"b": np.array([1.0, np.nan])}]}, "a[1].b[1]"),
    ({"frames": [{"links": {"L": np.array([[0.0, np.inf], [1.0, 2.0]])}}]},
     "frames[0].links.L[0][1]"),
    ({"x": -math.inf}, "x"),
])
def test_non_finite_numbers_are_errors_naming_their_place(doc, where) -> None:
    with pytest.raises(SolveError) as info:
        dumps(doc)
    assert f"({where})" in info.value.message


def test_a_null_in_the_document_is_not_mistaken_for_nan() -> None:
    assert json.loads(dumps({"reason": None, "v": [1.5]})) == {"reason": None, "v": [1.5]}


def test_motion_frames_equal_the_pose_documents() -> None:
    from linkc.numeric.motion import motion_from_document, solve_motion

    lk = compiled("fourbar.yaml")
    motion = solve_motion(lk, motion_from_document(lk, "crank"))
    frames = json.loads(dumps({"frames": motion_frames(motion)}))["frames"]
    assert len(frames) == motion.frame_count
    for f in (0, 17, motion.frame_count - 1):
        assert frames[f] == json.loads(dumps(pose_document(lk, motion.pose(f))))
    text = dumps({"frames": motion_frames(motion)})
    assert "-0.0," not in text and "-0.0\n" not in text  # -0.0 written as 0.0


@pytest.mark.parametrize("frames", [2, STREAM_BLOCK, STREAM_BLOCK + 1, 3 * STREAM_BLOCK - 5])
def test_a_streamed_motion_is_the_same_text_as_the_whole_document(frames: int, tmp_path) -> None:
    """``--json -`` writes a motion block by block; the text equals the file's (written whole)
    and the standard library's reading of it, traces and extra entries included."""
    from linkc.export.registry import ExportRequest
    from linkc.export.streamed import StreamedText
    from linkc.numeric.motion import TracePoint, motion_from_document, solve_motion

    lk = compiled("fourbar.yaml")
    spec = replace(motion_from_document(lk, "crank"), resolution=(frames - 1,))
    motion = solve_motion(lk, spec)
    request = ExportRequest(lk, motion=motion, traces=[TracePoint("link2", (1.0, 2.0, 0.0))],
                            extra={"note": "x"})
    from linkc.export.json_out import render

    streamed = render(request, "-")
    whole = render(request, tmp_path / "m.json")
    assert isinstance(streamed, StreamedText) and isinstance(whole, str)
    pieces = list(streamed.pieces())
    assert len(pieces) == 2 + -(-frames // STREAM_BLOCK)  # head, one per block, tail
    assert "".join(pieces) == whole == streamed.text()
    doc = json.loads(whole)
    assert len(doc["frames"]) == frames and list(doc) == ["frames", "traces", "note"]
    assert doc["frames"][-1] == json.loads(dumps(pose_document(lk, motion.pose(frames - 1))))


def test_the_cli_streams_the_same_bytes_it_writes_to_a_file(tmp_path) -> None:
    from conftest import MODELS, run_cli

    args = ["animate", str(MODELS / "fourbar.yaml"), "--motion", "crank", "--frames", "700",
            "--trace", "link2:1,2,0"]
    out = run_cli([*args, "--json", "-"])
    assert out.exit_code == 0, out.stderr
    assert run_cli([*args, "--json", str(tmp_path / "m.json")]).exit_code == 0
    assert out.stdout == (tmp_path / "m.json").read_text()


def test_a_non_finite_frame_is_not_streamed_but_named() -> None:
    """A NaN in a frame: no stream (it could not be taken back half-way); the located error."""
    from linkc.export.json_out import render
    from linkc.export.registry import ExportRequest
    from linkc.numeric.motion import Motion, motion_from_document, solve_motion

    lk = compiled("fourbar.yaml")
    good = solve_motion(lk, replace(motion_from_document(lk, "crank"), resolution=(299,)))
    x = good.x.copy()
    x[280, 0] = np.nan
    bad = Motion(lk, good.spec, x, good.p, good.drivers, good.times)
    with pytest.raises(SolveError) as info:
        render(ExportRequest(lk, motion=bad), "-")
    assert "(frames[280]." in info.value.message

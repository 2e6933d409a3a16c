"""The JSON writer (orjson): exact floats, numpy arrays, -0.0 as 0.0, NaN/infinity refused
with their place in the document, motion frames equal to the one-pose documents."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import compiled

from linkc.errors import SolveError
from linkc.export.json_out import dumps, motion_frames, pose_document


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

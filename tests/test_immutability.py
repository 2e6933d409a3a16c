"""The compiled Linkage and its States cannot be changed (the Model/Data split)."""

from __future__ import annotations

import pytest
from conftest import compiled

from linkc.numeric.pose import solve_pose


def test_linkage_arrays_and_mappings_are_read_only() -> None:
    lk = compiled("fourbar.yaml")
    with pytest.raises(ValueError, match="read-only"):
        lk.reference.x[0] += 1
    with pytest.raises(ValueError, match="read-only"):
        lk.reference.p[0] = 2.0
    for arr in (lk.driving_index, lk.unknown_index, lk.col_scale):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0
    for mapping in (lk.index, lk.link_index, lk.derived, lk.pairs[1].limits, lk.geometry,
                    lk.motions, lk.motions["crank"].keyframes[0]):
        with pytest.raises(TypeError):
            mapping["x"] = 1  # type: ignore[index]
    with pytest.raises(AttributeError):
        lk.mobility = 3  # type: ignore[misc]


def test_states_are_read_only_and_solving_does_not_touch_the_reference() -> None:
    lk = compiled("fourbar.yaml")
    before = lk.reference.x.copy()
    pose = solve_pose(lk, {"theta1": 1.0})
    with pytest.raises(ValueError, match="read-only"):
        pose.state.x[0] = 0.0
    assert (lk.reference.x == before).all()
    moved = lk.reference.with_x(pose.state.x)
    assert moved.x is not pose.state.x or not moved.x.flags.writeable
    assert not moved.x.flags.writeable

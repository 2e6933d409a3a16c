"""Motions: keyframe interpolation, continuation on the assembly branch, locking."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, compiled

import linkc
from linkc.cli.grammar import parse_keyframe
from linkc.cli.ranges import parse_drive
from linkc.errors import ArgumentError, SemanticError, SolveError, UsageError
from linkc.numeric.core import newton
from linkc.numeric.motion import (
    driver_frames,
    motion_from_document,
    motion_from_keyframes,
    solve_motion,
)
from linkc.numeric.pose import solve_pose

TURN = [{"theta1": 0.0}, {"theta1": 2 * math.pi}]


def test_resolution_counts_intervals_per_segment() -> None:
    lk = compiled("fourbar.yaml")
    assert motion_from_document(lk, "crank").frame_count == 73
    spec = motion_from_keyframes(lk, [{"theta1": 0.0}, {"theta1": math.pi},
                                      {"theta1": 2 * math.pi}], resolution=[2, 8])
    drivers, _ = driver_frames(lk, spec)
    assert drivers.shape == (11, 1)
    assert drivers[:4, 0] == pytest.approx([0.0, math.pi / 2, math.pi, math.pi + math.pi / 8])
    assert motion_from_keyframes(lk, TURN).frame_count == 11  # default Resolution -> 10
    assert motion_from_keyframes(lk, TURN, frames=360).frame_count == 360
    with pytest.raises(ArgumentError, match="2 entries but the motion has 1 segment"):
        motion_from_keyframes(lk, TURN, resolution=[2, 8])


def test_omitted_keyframe_values_carry_over_and_puma_last_frame_matches_manual() -> None:
    lk = compiled("puma560.yaml")
    spec = motion_from_document(lk, "three_keyframes")
    motion = solve_motion(lk, spec)
    assert motion.frame_count == 11
    assert np.degrees(motion.drivers[5]) == pytest.approx([0, -70, 160, 0, 0, 0])
    assert np.degrees(motion.drivers[-1]) == pytest.approx([130, -70, 160, 60, 0, 90])
    origin = motion.link_transforms[-1, lk.link_index["link6"], :3, 3]
    assert origin == pytest.approx([-430.902, 241.278, 875.877], abs=1e-3)
    assert motion.times[0] == 0.0 and motion.times[-1] == 10.0
    tip = motion.trace_points(spec.traces[0])
    t6 = motion.link_transforms[:, lk.link_index["link6"]]
    assert tip[-1] == pytest.approx(t6[-1, :3, :3] @ [150, 0, 0] + t6[-1, :3, 3])


def test_360_frame_turn_stays_on_the_branch() -> None:
    lk = compiled("fourbar.yaml")
    motion = solve_motion(lk, motion_from_keyframes(lk, TURN, frames=360))
    assert motion.frame_count == 360 and motion.complete
    assert float(motion.residuals.max()) < 1e-10
    for name in ("theta2", "theta3"):
        col = motion.x[:, lk.index[name]]
        assert float(np.max(np.abs(np.diff(col)))) < 0.1
    # every frame is the pose reached from the model's assembly by continuation
    for f in (0, 45, 170, 300, 359):
        pose = solve_pose(lk, {"theta1": float(motion.drivers[f, 0])})
        assert motion.x[f] == pytest.approx(pose.state.x, abs=1e-9)
        assert motion.pose(f).variables["theta4"] == pytest.approx(pose.variables["theta4"])


def test_3600_frames_batched_refinement_is_accurate_and_continuous() -> None:
    lk = compiled("fourbar.yaml")
    motion = solve_motion(lk, motion_from_keyframes(lk, TURN, frames=3600))
    assert float(motion.residuals.max()) < 1e-10
    assert float(np.max(np.abs(np.diff(motion.x[:, lk.index["theta2"]])))) < 0.01
    pose = solve_pose(lk, {"theta1": float(motion.drivers[2718, 0])})
    assert motion.x[2718] == pytest.approx(pose.state.x, abs=1e-9)


def test_non_grashof_four_bar_locks_at_the_toggle_point() -> None:
    lk = linkc.compile_file(MODELS / "fourbar.yaml", {"l1": 12})
    spec = motion_from_keyframes(lk, [{"theta1": math.radians(45)},
                                      {"theta1": math.radians(405)}], frames=361)
    with pytest.raises(SolveError) as info:
        solve_motion(lk, spec)
    err = info.value
    assert err.location.file.endswith("fourbar.yaml")
    assert (err.location.line, err.location.column) == (29, 5)  # the loop-closing pair
    assert "RotationalJoint-4" in err.message
    assert "theta1 = 136deg (frame 92 of 361)" in err.message
    assert "locks at theta1 = 135.3" in err.message and "dead (toggle) point" in err.message
    partial = solve_motion(lk, spec, allow_partial=True)
    assert partial.frame_count == 91 and not partial.complete
    assert partial.warnings[-1].severity == "warning"
    assert float(partial.residuals.max()) < 1e-10


def test_delta_robot_motion_of_the_drive_arms_closes_every_loop() -> None:
    lk = compiled("delta_robot.yaml")
    spec = motion_from_document(lk, "tilt", resolution=4)
    motion = solve_motion(lk, spec)
    assert motion.frame_count == 17
    assert float(motion.residuals.max()) < 1e-10
    assert np.degrees(motion.drivers[8, :3]) == pytest.approx([10, 30, 10])


def test_model_motion_naming_a_loop_variable_is_located(tmp_path: Path) -> None:
    text = (MODELS / "fourbar.yaml").read_text()
    text = text.replace("keyframes: [{theta1: 0deg}, {theta1: 360deg}]\n    resolution: 72",
                        "keyframes: [{theta1: 0deg}, {theta2: 1}]\n    resolution: 72")
    path = tmp_path / "fourbar.yaml"
    path.write_text(text)
    lk = linkc.compile_file(path)
    with pytest.raises(SemanticError, match="'theta2' is a loop variable") as info:
        motion_from_document(lk, "crank")
    line = text.splitlines().index(
        "    keyframes: [{theta1: 0deg}, {theta2: 1}]") + 1
    assert (info.value.location.line, info.value.location.column) == (line, 34)
    with pytest.raises(ArgumentError, match="did you mean 'crank'"):
        motion_from_document(lk, "crnk")


def test_command_line_keyframes_and_drives() -> None:
    values = {"l1": 5.0}
    assert parse_keyframe("q1=0,q2=-70deg, q3=max(1, l1)", values) == pytest.approx(
        {"q1": 0.0, "q2": math.radians(-70), "q3": 5.0})
    assert parse_drive("theta1=0..360deg", values) == pytest.approx(
        ("theta1", 0.0, 2 * math.pi))
    for bad in ("theta1=0-360deg", "=0..1", "theta1=..1"):
        with pytest.raises(UsageError, match="VAR=A..B"):
            parse_drive(bad, values)
    with pytest.raises(UsageError, match="VAR=EXPR"):
        parse_keyframe("q1", values)
    with pytest.raises(ArgumentError, match="'theta2' is a loop variable"):
        motion_from_keyframes(compiled("fourbar.yaml"), [{"theta1": 0.0}, {"theta2": 1.0}])


def test_batch_newton_solves_stacked_systems() -> None:
    def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = np.stack([x[:, 0] ** 2 - x[:, 1], x[:, 2] - 1.0], axis=1)
        jac = np.zeros((x.shape[0], 2, 3))
        jac[:, 0, 0] = 2 * x[:, 0]
        jac[:, 1, 2] = 1.0
        return f, jac

    x0 = np.array([[1.5, 4.0, 0.0], [0.9, 1.0, 3.0], [2.5, 9.0, 1.0]])
    for line_search in (0, 10):  # batched full steps, and the damped per-row solver
        r = newton(fn, x0, np.array([0, 2]), line_search=line_search, max_step=0.5)
        assert r.x[:, 0] == pytest.approx([2.0, 1.0, 3.0])
        assert r.x[:, 2] == pytest.approx([1.0, 1.0, 1.0])
        assert float(r.residual.max()) < 1e-12 and r.converged.all()

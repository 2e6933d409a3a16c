"""The bundled Abdank-Abakanowicz integrator (models/integrator.yaml): its linkage keeps the
integrating wheel parallel to the measuring arm, whose slope is y / a, so the wheel rolls
along the slope of the integral curve the pen draws."""

from __future__ import annotations

import math

import numpy as np
from conftest import MODELS


def _solved():
    import linkc
    from linkc.numeric.motion import motion_from_document, solve_motion

    linkage = linkc.compile_file(MODELS / "integrator.yaml")
    return linkage, solve_motion(linkage, motion_from_document(linkage, "integrate"))


def test_structure() -> None:
    linkage, _ = _solved()
    assert linkage.mobility == 3
    assert linkage.driving_variables == ("x", "y", "Y")
    assert [lp.pair for lp in linkage.loops] == ["through", "rod1End", "rod2End"]


def test_wheel_is_parallel_to_the_arm_whose_slope_is_y_over_a() -> None:
    linkage, motion = _solved()
    a = linkage.parameter_values()["a"]
    values = motion.variables
    y = np.array([v["y"] for v in values])
    phi = np.array([v["phi"] for v in values])
    theta = np.array([v["theta"] for v in values])
    np.testing.assert_allclose(np.tan(phi), y / a, atol=1e-10)  # the arm through the sleeve
    np.testing.assert_allclose(theta, phi, atol=1e-10)  # the parallelogram keeps it parallel
    # the wheel's fork, seen in the Ground frame, points along the arm
    t = motion.link_transforms
    fork = t[:, linkage.link_index["wheelFrame"], :3, 0]
    arm = t[:, linkage.link_index["arm"], :3, 0]
    np.testing.assert_allclose(fork, arm, atol=1e-10)


def test_pen_draws_the_integral_along_the_wheel() -> None:
    """Between keyframes (h = 10 mm of x apart) the pen's slope dY/dx is the wheel's slope
    tan(theta) = y / a in the middle frame, within the trapezoid rule's error: the pen's
    chord is the mean of y / a over the segment, the middle frame's y the mean of its ends
    (y is keyframed linearly too): h^2 max|y''| / (12 a)."""
    linkage, motion = _solved()
    pen = motion.trace_points(motion.spec.traces[1])
    stylus = motion.trace_points(motion.spec.traces[0])
    np.testing.assert_allclose(stylus[:, 1], [v["y"] for v in motion.variables], atol=1e-9)
    theta = np.array([v["theta"] for v in motion.variables])
    frames = np.arange(0, motion.frame_count - 1, 4)  # keyframes (resolution 4)
    slope = (pen[frames + 4, 1] - pen[frames, 1]) / (pen[frames + 4, 0] - pen[frames, 0])
    middle = np.tan(theta[frames + 2])
    p = linkage.parameter_values()
    bound = 10.0**2 * p["A"] * (2 * math.pi / p["L"]) ** 2 / 12 / p["a"]
    assert np.abs(slope - middle).max() <= 1.05 * bound
    assert np.abs(slope - middle).max() > 0  # a real chord error, not a tautology

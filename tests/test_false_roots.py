"""Poses never land on a false root of the selected closure equations.

A ball on a crank-and-rotor (theta, q) meets a socket on a vertical slide (w) at angle
alpha on the same circle: the loop closes exactly when theta + q = alpha (mod 2 pi) and
w = 0. Of the spherical pair's three position equations one is redundant, so the two
selected ones also vanish with the ball on the opposite side of the circle (x = -2r in the
nut's frame). Continuation must refuse that root, far from the assembly as it may be.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import linkc
from linkc.numeric.motion import motion_from_keyframes, solve_motion
from linkc.numeric.pose import solve_pose

MODEL = """\
linkc: 1
name: BallOnRotor
parameters: {r: 2, alpha: 0.7}
pairs:
  - type: rotational
    variables: [theta]
    lower: Workbench
    upper: crank
  - type: rotational
    variables: [q]
    lower: crank
    upper: rotor
  - type: translational
    variables: [w]
    lower: {link: Workbench, marker: {translate: ["r*cos(alpha)", "r*sin(alpha)", 0]}}
    upper: slide
  - type: spherical
    name: Ball
    variables: [a, b, c]
    lower: {link: rotor, marker: {translate: [r, 0, 0]}}
    upper: {link: slide, marker: {rotate: {axis: x, angle: 0.5}}}
    loop_variables: [q, w]
drive: {theta: 0.2, q: 0.5, w: 0.0}
"""


def wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


@pytest.fixture(scope="module")
def linkage(tmp_path_factory: pytest.TempPathFactory):
    path: Path = tmp_path_factory.mktemp("ball") / "ball.yaml"
    path.write_text(MODEL)
    lk = linkc.compile_file(path)
    assert lk.driving_variables == ("theta",) and lk.loops[0].dropped
    return lk


@pytest.mark.parametrize("theta", [-2.5, 1.0, 3.0, -6.0])
def test_pose_far_from_the_assembly_is_the_true_root(linkage, theta: float) -> None:
    pose = solve_pose(linkage, {"theta": theta})
    assert wrap(pose.variables["theta"] + pose.variables["q"] - 0.7) == pytest.approx(0, abs=1e-12)
    assert pose.variables["w"] == pytest.approx(0.0, abs=1e-12)
    assert pose.residual < 1e-12


def test_motion_over_two_turns_stays_on_true_roots(linkage) -> None:
    spec = motion_from_keyframes(linkage, [{"theta": 0.2}, {"theta": -12.0}], frames=97)
    motion = solve_motion(linkage, spec)
    theta = motion.x[:, linkage.index["theta"]]
    q = motion.x[:, linkage.index["q"]]
    assert np.abs(wrap(theta + q - 0.7)).max() < 1e-12
    assert motion.residuals.max() < 1e-12
    assert not linkage.false_roots(motion.x, motion.p).any()

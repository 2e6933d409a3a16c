"""Acceptance of issue 6 on the double cardan shaft of manual section 7.1 / 7.2."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, compiled

from linkc.api import compile_file
from linkc.numeric import rates as R
from linkc.symbolic.derivatives import closed_form_rates

MISALIGNED = {"phi2": math.radians(30), "psi1": math.radians(-31)}


def timed_cardan(folder: Path) -> Path:
    """models/cardan_shaft.yaml with ReplaceDrivingVariables[.., {q1 -> omega t}],
    omega = 2 pi rad/s (manual 7.2.3)."""
    text = (MODELS / "cardan_shaft.yaml").read_text()
    text = text.replace("drive: {q1: 0deg,", "drive: {q1: omega*t,")
    text = text.replace("  l1: 150 ", "  omega: 2*pi\n  l1: 150 ")
    assert "omega*t" in text and "omega: 2*pi" in text
    path = folder / "cardan_timed.yaml"
    path.write_text(text)
    return path


def test_aligned_shaft_turns_uniformly() -> None:
    """phi1 = 0, psi1 = 30deg, phi2 = -30deg, psi2 = 0: link3 turns exactly with link1 (the
    manual's FindRoot gets {1.00001, -1.1e-10, 2.3e-5})."""
    lk = compiled("cardan_shaft.yaml")
    states = R.solve_frames(lk, [{"q1": a} for a in np.linspace(0, 2 * math.pi, 73)])
    kin = R.analyse(lk, states, 2)
    d = kin.link("link3")
    assert np.max(np.abs(d.angular[0] - [1.0, 0.0, 0.0])) < 1e-9
    assert np.max(np.abs(d.angular[1])) < 1e-9  # no angular acceleration
    assert np.max(np.abs(d.linear[0])) < 1e-9  # the origin of link3 stays on the axis
    assert np.max(np.abs(kin.variables["theta6"][1] + 1.0)) < 1e-9  # closing pair's rate


def test_misaligned_shaft_angular_velocity_over_one_second(tmp_path: Path) -> None:
    lk = compile_file(timed_cardan(tmp_path), MISALIGNED)
    law = R.driver_law(lk)
    ts = np.linspace(0.0, 1.0, 41)
    states = R.solve_time_frames(lk, law, ts)
    kin = R.analyse(lk, states, 2, law=law, time=ts)
    d = kin.link("link3", frame="link3")
    w = np.linalg.norm(d.angular[0], axis=1)
    # exact values; the manual prints 6.34799 (t = 0) and 6.21952 (its smallest, near
    # t = 0.25): its FindRoot poses tilt the shaft by 0.998 deg instead of 1 deg
    assert w[[0, 20, 40]] == pytest.approx([6.3481167] * 3, abs=1e-6)
    assert w[[10, 30]] == pytest.approx([6.2189180] * 2, abs=1e-6)
    assert w.max() == pytest.approx(6.3481167, abs=1e-6)
    assert w.min() == pytest.approx(6.2189180, abs=1e-6)
    assert np.argmax(w) == 0 and np.argmin(w) == 10
    assert w[:20] == pytest.approx(w[20:40], abs=1e-9)  # period 0.5 s
    assert np.trapezoid(w, ts) == pytest.approx(2 * math.pi, abs=1e-6)  # mean 2 pi rad/s
    # link3 turns about its own y axis (the bearing axis): w is along y in its LLRF
    assert np.max(np.abs(d.angular[0][:, [0, 2]])) < 1e-9
    assert d.angular[0][:, 1] == pytest.approx(w, abs=1e-12)
    # the angular acceleration is the derivative of that curve (finite differences: a check)
    alpha = d.angular[1][:, 1]
    fd = (w[2:] - w[:-2]) / (ts[2] - ts[0])
    assert fd == pytest.approx(alpha[1:-1], abs=0.02)
    assert abs(alpha[0]) < 1e-9 and abs(alpha[10]) < 1e-9
    assert np.max(np.abs(alpha)) > 0.5


def test_symbolic_angular_velocity_at_the_manuals_pose(tmp_path: Path) -> None:
    """cardanShaftT2 at t = 1/12 with omega = 2 pi (aligned): the manual gets
    {6.28323, -7.0e-10, 0.000142569}; exact: (2 pi, 0, 0)."""
    lk = compile_file(timed_cardan(tmp_path))
    law = R.driver_law(lk)
    ts = np.array([1.0 / 12.0])
    states = R.solve_time_frames(lk, law, ts)
    for method in (None, closed_form_rates):
        kin = R.analyse(lk, states, 1, law=law, time=ts, method=method)
        assert kin.link("link3").angular[0, 0] == pytest.approx([2 * math.pi, 0, 0], abs=1e-9)

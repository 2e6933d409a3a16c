"""Continuation keeps the assembly branch across a narrow gap between branches.

A four-bar next to its change point (crank length = coupler length + 1e-5, ground =
rocker: a near-kite) has two assembly branches that pass within about 1e-3 rad of each
other at crank angles 0 and 180 deg. Every solver that continues (``pose``, a motion, the
sweep's batched march) used to jump to the other branch there; the sign of det J_u (which
a continuous path of regular poses keeps) now refuses such a step. Checked against the
circle intersection of the branch, on the bundled four-bar and on a fresh formulation
(two ground pivots, the loop closed at the coupler-rocker pin)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run_cli

L1, L2 = 10.415311785760776, 10.415328400832742  # crank, coupler; ground = rocker = 15


def theta3_on_branch(theta1: float, l1: float = L1, l2: float = L2) -> float:
    """The bundled four-bar's theta3 on its reference branch (acos(c) - pi)."""
    bd2 = 15.0**2 + l1 * l1 - 2 * 15.0 * l1 * math.cos(theta1)
    c = (l2 * l2 + 15.0**2 - bd2) / (2 * l2 * 15.0)
    return math.acos(max(-1.0, min(1.0, c))) - math.pi


def wrapped(a: float) -> float:
    return abs(math.remainder(a, 2 * math.pi))


PARAMS = ["--param", f"l1={L1!r}", "--param", f"l2={L2!r}"]


@pytest.mark.parametrize("theta1", ["0", "180deg", "-5deg", "175deg"])
def test_pose_next_to_the_crossing_stays_on_the_branch(models_dir, theta1) -> None:
    res = run_cli(["pose", models_dir / "fourbar.yaml", *PARAMS, "--set", f"theta1={theta1}",
                   "--json"])
    assert res.exit_code == 0, res.stderr
    v = json.loads(res.stdout)["variables"]
    assert wrapped(v["theta3"] - theta3_on_branch(v["theta1"])) < 1e-9


def test_motion_through_both_crossings_stays_on_the_branch(models_dir, tmp_path) -> None:
    out = tmp_path / "m.json"
    res = run_cli(["animate", models_dir / "fourbar.yaml", "--motion", "crank", *PARAMS,
                   "--json", out])
    assert res.exit_code == 0, res.stderr
    frames = json.loads(out.read_text())["frames"]
    assert len(frames) == 73
    worst = max(wrapped(f["variables"]["theta3"] - theta3_on_branch(f["variables"]["theta1"]))
                for f in frames)
    assert worst < 1e-9


def test_sweep_of_near_change_point_designs_stays_on_the_branch(models_dir, tmp_path) -> None:
    import csv

    out = tmp_path / "s.csv"
    res = run_cli(["sweep", models_dir / "fourbar.yaml", "--param", f"l1={L1!r}",
                   "--param", "l2=10.4153284008327..10.4153284008328:2",
                   "--measure", "range:theta3", "--measure", "full_rotation:theta1",
                   "--scheduler", "serial", "-o", out])
    assert res.exit_code == 0, res.stderr
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 2
    th = np.linspace(0, 2 * np.pi, 73)
    for row in rows:
        want = [theta3_on_branch(t, L1, float(row["l2"])) for t in th]
        assert float(row["range:theta3:max"]) == pytest.approx(max(want), abs=1e-8)
        assert float(row["range:theta3:min"]) == pytest.approx(min(want), abs=1e-8)


PIN_KITE = f"""\
linkc: 1
name: PinKite
workbench: base
parameters: {{g: 15, crank: {L1!r}, coupler: {L2!r}, rocker: 15}}
pairs:
  - {{type: rotational, variables: [phi], lower: base, upper: crankLink}}
  - type: rotational
    variables: [psi]
    lower: {{link: base, marker: {{translate: [g, 0, 0]}}}}
    upper: rockerLink
  - type: rotational
    variables: [mu]
    lower: {{link: crankLink, marker: {{translate: [crank, 0, 0]}}}}
    upper: couplerLink
  - type: rotational
    variables: [nu]
    lower: {{link: rockerLink, marker: {{translate: [rocker, 0, 0]}}}}
    upper: {{link: couplerLink, marker: {{translate: [coupler, 0, 0]}}}}
drive: {{phi: 45deg, psi: 2.36, mu: -0.02}}
motions:
  turn: {{keyframes: [{{phi: 0deg}}, {{phi: 360deg}}], resolution: 72}}
"""


def test_fresh_formulation_keeps_its_branch_over_a_turn(tmp_path) -> None:
    model = tmp_path / "kite.yaml"
    model.write_text(PIN_KITE)
    ref = json.loads(run_cli(["pose", model, "--json"]).stdout)["variables"]
    out = tmp_path / "m.json"
    res = run_cli(["animate", model, "--motion", "turn", "--json", out])
    assert res.exit_code == 0, res.stderr
    frames = json.loads(out.read_text())["frames"]

    def pin(v):  # the coupler-rocker pin from the rocker angle
        return 15 + 15 * math.cos(v["psi"]), 15 * math.sin(v["psi"])

    def pins(phi):  # both circle intersections: (crank tip, coupler) and ((g, 0), rocker)
        ax, ay = L1 * math.cos(phi), L1 * math.sin(phi)
        dx, dy = 15 - ax, -ay
        d2 = dx * dx + dy * dy
        k = (L2 * L2 - 15.0**2 + d2) / 2
        h = math.sqrt(max(0.0, L2 * L2 * d2 - k * k))
        return [(ax + (k * dx - s * h * dy) / d2, ay + (k * dy + s * h * dx) / d2)
                for s in (1.0, -1.0)]

    side = int(np.argmin([math.dist(q, pin(ref)) for q in pins(ref["phi"])]))
    for f in frames:
        v = f["variables"]
        assert math.dist(pin(v), pins(v["phi"])[side]) < 1e-8, math.degrees(v["phi"])

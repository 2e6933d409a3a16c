"""`linkc ik` on a chain with fewer joints than the target's constraints: a fresh 3R elbow arm
(waist, shoulder, elbow). A full target (position and orientation, 6 constraints) selects
one of the elbow branches, so no branch reproduces every sampled target but each target is
reproduced by one of them ("selective"); `--position-only` solves for the end point alone
(four branches, all verified). An orientation the arm cannot reach is reported with the
condition that fails (an undetermined atan2). Checked against the arm's forward kinematics
written out in numpy here."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run_cli

H, A2, A3 = 0.4, 0.5, 0.35
ARM = f"""
linkc: 1
name: Elbow3R
workbench: base
parameters: {{h: {H}, a2: {A2}, a3: {A3}}}
pairs:
  - {{type: rotational, name: waist, variables: [q1], lower: base, upper: turret}}
  - type: rotational
    name: shoulder
    variables: [q2]
    lower: {{link: turret, marker: {{translate: [0, 0, h], rotate: {{axis: x, angle: 90deg}}}}}}
    upper: upper_arm
  - type: rotational
    name: elbow
    variables: [q3]
    lower: {{link: upper_arm, marker: {{translate: [a2, 0, 0]}}}}
    upper: forearm
drive: {{q1: 0.3, q2: 0.5, q3: -0.7}}
"""


def rz(q: float) -> np.ndarray:
    c, s = math.cos(q), math.sin(q)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def moved(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = [x, y, z]
    return out


RX90 = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])


def tool(q1: float, q2: float, q3: float) -> np.ndarray:
    """T_base_tool of the arm (tool marker at a3 along the forearm)."""
    return rz(q1) @ moved(0, 0, H) @ RX90 @ rz(q2) @ moved(A2, 0, 0) @ rz(q3) @ moved(A3, 0, 0)


@pytest.fixture
def arm(tmp_path):
    path = tmp_path / "elbow3r.yaml"
    path.write_text(ARM)
    return path


def ik(arm, *extra: str):
    return run_cli(["ik", arm, "--base", "base", "--end", "forearm", "--end-marker",
                    f"{A3},0,0", "--samples", "300", *extra])


def wrapped(a: float) -> float:
    return abs(math.remainder(a, 2 * math.pi))


def test_full_target_branches_are_selective(arm) -> None:
    res = ik(arm, "--json")
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    ver = doc["verification"]
    assert ver["selective"] and ver["covered"] == ver["samples"] == 300 and not ver["ok"]
    reproduced = [b["verification"]["reproduced"] for b in doc["branches"]]
    assert len(reproduced) == 2 and sum(reproduced) == 300 and min(reproduced) > 50
    assert "selects the branch" in res.stderr and "--position-only" in res.stderr
    table = ik(arm)
    assert "selective" in table.stdout and "FAILED" not in table.stdout


def test_full_target_one_branch_reproduces_it(arm) -> None:
    q = (0.7, -0.4, 1.1)
    target = ",".join(repr(float(v)) for v in tool(*q).ravel())
    res = ik(arm, "--json", "--target", target)
    assert res.exit_code == 0, res.stderr
    branches = json.loads(res.stdout)["target"]["branches"]
    errors = sorted(b["fk_error"] for b in branches if b is not None)
    assert errors[0] < 1e-9 and errors[-1] > 1e-3
    best = min((b for b in branches if b is not None), key=lambda b: b["fk_error"])
    assert max(wrapped(best["values"][f"q{k + 1}"] - q[k]) for k in range(3)) < 1e-9


def test_unreachable_orientation_names_the_undetermined_angle(arm) -> None:
    res = ik(arm, "--target", "0.3,0.2,0.6,0,0,0")  # the tool's z-axis cannot point up
    assert res.exit_code == 1
    assert "out of reach" in res.stderr and "z1^2 + z2^2 != 0" in res.stderr
    assert "Traceback" not in res.stderr


def test_position_only_finds_four_verified_branches(arm) -> None:
    q = (-2.2, 0.9, -0.6)
    point = tool(*q)[:3, 3]
    res = ik(arm, "--position-only", "--json", "--target", ",".join(map(repr, point.tolist())))
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["position_only"] and doc["verification"]["ok"]
    assert [b["verified"] for b in doc["branches"]] == [True] * 4
    found = doc["target"]["branches"]
    assert all(b is not None for b in found)
    for b in found:  # every branch puts the tool's origin on the point (independent FK)
        v = b["values"]
        assert np.allclose(tool(v["q1"], v["q2"], v["q3"])[:3, 3], point, atol=1e-9)
    assert any(max(wrapped(b["values"][f"q{k + 1}"] - q[k]) for k in range(3)) < 1e-9
               for b in found)

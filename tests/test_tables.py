"""The human output of ``linkc pose`` (linkc/export/tables.py): the variables table (role,
degrees for angles, value with unit) and the link origins in the Ground frame, read back
from the printed text and compared with geometry computed here."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import pytest
from conftest import MODELS, run_cli


def tables(text: str) -> list[tuple[str, dict[str, list[str]]]]:
    """The printed rich tables: (title, first cell -> the other cells) for each."""
    out: list[tuple[str, dict[str, list[str]]]] = []
    title = ""
    for line in text.splitlines():
        if line.startswith("┏"):
            out.append((title, {}))
        elif line.startswith("│"):
            cells = [c.strip() for c in line.strip("│").split("│")]
            out[-1][1][cells[0]] = cells[1:]
        elif line.strip() and not line.startswith(("┃", "┡", "└")):
            title = line.strip()
    return out


def pose_tables(*args: object) -> list[tuple[str, dict[str, list[str]]]]:
    result = run_cli(["pose", *args])
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""
    return tables(result.stdout)


def number(cell: str) -> float:
    return float(cell.split()[0])


def test_fourbar_table_at_the_quick_tours_pose() -> None:
    (title, variables), (origins_title, origins) = pose_tables(MODELS / "fourbar.yaml", "--set",
                                                               "theta1=45deg")
    assert title.startswith("FourBar: pose (residual ") and title.endswith(")")
    assert float(title.split("residual ")[1].rstrip(")")) < 1e-12
    assert list(variables) == ["theta1", "theta2", "theta3", "theta4"]
    assert [row[0] for row in variables.values()] == [
        "driving", "loop", "loop", "closing (RotationalJoint-4)"]
    assert all(row[2].endswith(" rad") for row in variables.values())
    assert variables["theta1"][1:] == ["45.000000", "0.785398163 rad"]
    # the manual's branch: theta2 -> 0.40727, theta3 -> -2.21875; degrees = radians * 180/pi
    assert number(variables["theta2"][2]) == pytest.approx(0.40727, abs=5e-6)
    assert number(variables["theta3"][2]) == pytest.approx(-2.21875, abs=5e-6)
    for row in variables.values():
        assert float(row[1]) == pytest.approx(math.degrees(number(row[2])), abs=1e-6)
    # link origins: B = l1 (cos, sin) 45deg, C on the circles |C - B| = 10, |C - D| = 15
    assert origins_title == "link origins in Ground (mm)"
    assert list(origins) == ["Ground", "link0", "link1", "link2", "link3"]
    b = (5 * math.cos(math.pi / 4), 5 * math.sin(math.pi / 4))
    c = [float(v) for v in origins["link3"]]
    assert [float(v) for v in origins["link2"]] == pytest.approx([*b, 0.0], abs=1e-5)
    assert math.dist(c[:2], b) == pytest.approx(10.0, abs=1e-4)
    assert math.dist(c[:2], (15.0, 0.0)) == pytest.approx(15.0, abs=1e-4)
    assert c[2] == 0.0 and c[1] > 0  # the upper intersection on this branch
    assert math.atan2(c[1] - b[1], c[0] - b[0]) == pytest.approx(
        math.pi / 4 + number(variables["theta2"][2]), abs=1e-5)


def test_translations_print_without_degrees_in_the_length_unit() -> None:
    (_, variables), (_, origins) = pose_tables(MODELS / "crank_slider.yaml", "--set",
                                               "theta1=30deg")
    assert variables["s"][0] == "closing (TranslationalJoint-4)"
    assert variables["s"][1] == ""  # not an angle
    assert variables["s"][2].endswith(" mm")
    # slider x = l1 cos(theta1) + sqrt(l2^2 - (l1 sin theta1)^2), s = x - l0
    x = 5 * math.cos(math.pi / 6) + math.sqrt(100 - (5 * math.sin(math.pi / 6)) ** 2)
    assert number(variables["s"][2]) == pytest.approx(x - 15, abs=1e-8)
    assert number(variables["theta3"][2]) == pytest.approx(math.asin(0.25), abs=1e-8)
    assert [float(v) for v in origins["Slider"]] == pytest.approx([x, 0.0, 0.0], abs=1e-4)


def test_frozen_and_implicit_roles_and_a_placement(tmp_path: Path) -> None:
    path = tmp_path / "arm.yaml"
    path.write_text(textwrap.dedent("""\
        linkc: 1
        name: Arm
        units: {length: cm}
        ground: World
        placement: {translate: [0, 0, 2]}
        parameters: {l: 3}
        implicit:
          - variables: [w]
            equations: ['w = q1 + q2']
        pairs:
          - {type: rotational, variables: [q1], lower: Workbench, upper: upper}
          - type: translational
            variables: [d]
            lower: {link: upper, marker: {origin: [l, 0, 0], z: [1, 0, 0]}}
            upper: fore
          - type: rotational
            variables: [q2]
            lower: fore
            upper: hand
        drive: {q1: 90deg, d: 0.5, q2: 10deg}
        freeze: [q2]
        """))
    (title, variables), (origins_title, origins) = pose_tables(path, "--set", "q1=30deg")
    assert title.startswith("Arm: pose")
    assert {k: v[0] for k, v in variables.items()} == {
        "q1": "driving", "d": "driving", "q2": "frozen", "w": "implicit"}
    assert variables["q2"][1:] == ["10.000000", f"{math.radians(10):.9g} rad"]
    assert variables["d"][1:] == ["", "0.5 cm"]
    assert variables["w"][1] == ""  # an implicit variable: no kind, no degrees
    assert number(variables["w"][2]) == pytest.approx(math.radians(40), abs=1e-9)
    assert variables["w"][2] == f"{math.radians(40):.9g}"  # no unit: its dimension is unknown
    assert origins_title == "link origins in World (cm)"
    # fore's origin: 2 up, then l + d along upper's x-axis, turned by q1 = 30deg
    want = [3.5 * math.cos(math.pi / 6), 3.5 * math.sin(math.pi / 6), 2.0]
    assert [float(v) for v in origins["fore"]] == pytest.approx(want, abs=1e-5)
    assert [float(v) for v in origins["Workbench"]] == [0.0, 0.0, 2.0]

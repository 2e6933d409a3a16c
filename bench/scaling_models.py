"""Generated model files for the scaling benchmarks (and tests): ladders of coupled
four-bar loops and N four-bars attached to one crank.

Ladder of N: a crank on the ground at the origin drives loop 1; loop k is a four-bar whose
input link is the rocker of loop k-1 (its ground pivot at x = (k-1) d): coupler k joins the
tip of that rocker to the tip of rocker k (pivot at x = k d). Mobility 1, N coupled loops, a
block lower-triangular constraint Jacobian.
"""

from __future__ import annotations

import math
from pathlib import Path

D, CRANK, COUPLER, ROCKER = 10.0, 6.0, 10.0, 6.0
START, END = 60.0, 80.0  # the motion's range of t0, degrees


def ladder_angles(n: int, t0: float) -> list[tuple[float, float]]:
    """(a_k, t_k) of the ladder's assembly at crank angle ``t0`` (radians), by circle
    intersection (the upper solution), k = 1..n; raises ValueError when it cannot close."""
    out = []
    px, py = CRANK * math.cos(t0), CRANK * math.sin(t0)
    prev = t0  # absolute angle of the input link of the loop
    for k in range(1, n + 1):
        qx, qy = k * D, 0.0
        dx, dy = qx - px, qy - py
        dist = math.hypot(dx, dy)
        x = (COUPLER**2 - ROCKER**2 + dist**2) / (2 * dist)
        h2 = COUPLER**2 - x * x
        if h2 < 0:
            raise ValueError(f"loop {k} cannot close")
        h = math.sqrt(h2)
        bx = px + (x * dx - h * dy) / dist
        by = py + (x * dy + h * dx) / dist
        coupler = math.atan2(by - py, bx - px)
        rocker = math.atan2(by - qy, bx - qx)
        out.append((coupler - prev, rocker))
        px, py, prev = bx, by, rocker
    return out


def ladder_text(n: int) -> str:
    """A ladder of ``n`` coupled four-bar loops (format v1 YAML), its drive: the exact
    assembly at t0 = 60 deg."""
    lines = ["linkc: 1", f"name: Ladder{n}",
             f"parameters: {{d: {D}, c: {CRANK}, l: {COUPLER}, r: {ROCKER}}}", "pairs:",
             "  - {type: rotational, variables: [t0], lower: Workbench, upper: rocker0}"]
    drive = [f"t0: {START}deg"]
    angles = ladder_angles(n, math.radians(START))
    ladder_angles(n, math.radians(END))  # the motion stays feasible
    for k in range(1, n + 1):
        tip = "c" if k == 1 else "r"
        lines += [
            f"  - {{type: rotational, variables: [a{k}], lower: {{link: rocker{k - 1}, "
            f"marker: {{translate: [{tip}, 0, 0]}}}}, upper: coupler{k}}}",
            f"  - {{type: rotational, variables: [t{k}], lower: {{link: Workbench, "
            f"marker: {{translate: [\"{k}*d\", 0, 0]}}}}, upper: rocker{k}}}",
            f"  - {{type: rotational, variables: [b{k}], lower: {{link: coupler{k}, "
            f"marker: {{translate: [l, 0, 0]}}}}, upper: {{link: rocker{k}, "
            f"marker: {{translate: [r, 0, 0]}}}}, loop_variables: [a{k}, t{k}]}}",
        ]
        drive += [f"a{k}: {angles[k - 1][0]!r}", f"t{k}: {angles[k - 1][1]!r}"]
    lines.append("drive: {" + ", ".join(drive) + "}")
    lines.append("motions:")
    lines.append(f"  turn: {{keyframes: [{{t0: {START}deg}}, {{t0: {END}deg}}], resolution: 999}}")
    return "\n".join(lines) + "\n"


FOURBAR = """linkc: 1
name: Bar
parameters: {l0: 15, l1: 5, l2: 10, l3: 15}
pairs:
  - {type: rotational, variables: [theta1], lower: Workbench, upper: link1}
  - type: rotational
    variables: [theta2]
    lower: {link: link1, marker: {translate: [l1, 0, 0]}}
    upper: link2
  - type: rotational
    variables: [theta3]
    lower: {link: link2, marker: {translate: [l2, 0, 0]}}
    upper: link3
  - type: rotational
    variables: [theta4]
    lower: {link: Workbench, marker: {translate: [l0, 0, 0]}}
    upper: {link: link3, marker: {translate: [l3, 0, 0]}}
    loop_variables: [theta2, theta3]
drive: {theta1: 45deg, theta2: 0.40727, theta3: -2.21875}
"""


def attached_text(n: int) -> str:
    """``n`` copies of a four-bar attached to one crank angle (common theta1), side by
    side (independent loops)."""
    lines = ["linkc: 1", f"name: Attached{n}", "parameters: {gap: 40}",
             "pairs:", "  - {type: rotational, variables: [theta1], lower: Workbench, "
             "upper: crank}", "drive: {theta1: 45deg}", "attach:"]
    for k in range(n):
        lines.append(f"  - {{model: bar.yaml, as: fb{k}, common: [theta1], "
                     f"placement: {{translate: [\"{k}*gap\", 0, 0]}}}}")
    lines.append("motions:")
    lines.append("  turn: {keyframes: [{theta1: 45deg}, {theta1: 65deg}], resolution: 999}")
    return "\n".join(lines) + "\n"


def write_ladder(folder: Path, n: int) -> Path:
    path = folder / f"ladder{n}.yaml"
    path.write_text(ladder_text(n))
    return path


def write_attached(folder: Path, n: int) -> Path:
    (folder / "bar.yaml").write_text(FOURBAR)
    path = folder / f"attached{n}.yaml"
    path.write_text(attached_text(n))
    return path


def serial_text(n: int) -> str:
    """The baseline: a serial chain of ``n`` links (no loop), ``n`` rotational pairs, its
    motion turning the first joint (1,000 frames)."""
    lines = ["linkc: 1", f"name: Serial{n}", f"parameters: {{l: {CRANK}}}", "pairs:",
             "  - {type: rotational, variables: [q1], lower: Workbench, upper: link1}"]
    for k in range(2, n + 1):
        lines.append(f"  - {{type: rotational, variables: [q{k}], lower: {{link: link{k - 1}, "
                     f"marker: {{translate: [l, 0, 0]}}}}, upper: link{k}}}")
    lines.append("drive: {" + ", ".join(f"q{k}: 0.1" for k in range(1, n + 1)) + "}")
    lines.append("motions:")
    lines.append(f"  turn: {{keyframes: [{{q1: {START}deg}}, {{q1: {END}deg}}], resolution: 999}}")
    return "\n".join(lines) + "\n"


def write_serial(folder: Path, n: int) -> Path:
    path = folder / f"serial{n}.yaml"
    path.write_text(serial_text(n))
    return path

"""Human-readable tables (rich) for the command line."""

from __future__ import annotations

import math

from linkc.compiler.model import Linkage
from linkc.numeric.pose import Pose


def print_pose(linkage: Linkage, pose: Pose) -> None:
    """Variables (degrees and radians for angles) and link origins in the Ground frame."""
    from rich.console import Console
    from rich.table import Table

    console = Console()
    kinds = dict(zip(linkage.coordinates, linkage.coordinate_kinds, strict=True))
    roles: dict[str, str] = {v: "driving" for v in linkage.driving_variables}
    roles.update({v: "frozen" for v in linkage.frozen})
    for lp in linkage.loops:
        roles.update({v: "loop" for v in lp.loop_variables})
        roles.update({v: f"closing ({lp.pair})" for v in lp.closing_variables})
    if linkage.implicit is not None:
        roles.update({v: "implicit" for v in linkage.implicit.variables})
    angular = _angular_variables(linkage)
    table = Table(title=f"{linkage.name}: pose (residual {pose.residual:.2e})")
    for col in ("variable", "role", "degrees", "value"):
        table.add_column(col, justify="left" if col in ("variable", "role") else "right")
    for name, value in pose.variables.items():
        is_angle = name in angular or kinds.get(name) == "R"
        deg = f"{math.degrees(value):.6f}" if is_angle else ""
        # an implicit variable's dimension is the model's business: printed without a unit
        unit = "rad" if is_angle else "" if roles.get(name) == "implicit" else (
            linkage.length_unit)
        table.add_row(name, roles.get(name, ""), deg, f"{value:.9g} {unit}".rstrip())
    console.print(table)
    links = Table(title=f"link origins in {linkage.ground} ({linkage.length_unit})")
    for col in ("link", "x", "y", "z"):
        links.add_column(col, justify="left" if col == "link" else "right")
    for i, name in enumerate(linkage.links):
        o = pose.links[i][:3, 3]
        links.add_row(name, *(f"{v:.6g}" for v in o))
    console.print(links)


def _angular_variables(linkage: Linkage) -> set[str]:
    from linkc import joint_types

    out = set()
    for p in linkage.pairs:
        for kind, v in zip(joint_types.get(p.type).freedoms, p.variables, strict=True):
            if kind == "R":
                out.add(v)
    return out

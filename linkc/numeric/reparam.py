"""Changing simple parameters of a compiled linkage (SetSimpleParameters).

The new reference state is reached by continuation from the old one at fixed driving
values, so the assembly mode is kept even when joints move far from the ``drive:`` guess.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from linkc.compiler.model import Linkage
from linkc.numeric.pose import solve_pose


def with_parameters(linkage: Linkage, parameters: Mapping[str, float]) -> Linkage:
    """A copy of ``linkage`` whose reference state has the given parameter values."""
    pose = solve_pose(linkage, {}, parameters)
    return replace(linkage, reference=pose.state)

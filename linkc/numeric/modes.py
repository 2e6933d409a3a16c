"""Assembly modes at given driving values (``linkc modes``, ``pose/animate --mode K``).

A mode is one distinct assembly of the loops with the driving (and frozen) variables held:
the four-bar has 2 at a crank angle, a chain of k planar dyads 2^k, a Stewart platform as
many as its forward kinematics has real solutions. They are found by
:func:`linkc.compiler.assembly.find_modes` (the pose continued from the model's own, then
seeded Halton starts; false roots and assemblies outside the joint limits left out; the same
link placements merged) and numbered by sorting on the loop variables' values, so the
numbering is deterministic. Angles in radians, lengths in model units.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from linkc.compiler import assembly
from linkc.compiler.model import Linkage, State
from linkc.errors import ArgumentError, LinkcError
from linkc.numeric.pose import (
    Pose,
    check_values,
    describe_values,
    finish_pose,
    parameter_vector,
    solve_pose,
)


@dataclass(frozen=True)
class Modes:
    """The assembly modes at one set of driver values: ``poses`` in mode order,
    ``model_mode`` the index of the mode the model's own pose continues into (None when
    continuation from it does not reach these values), ``outside_limits`` how many more
    assemblies were found outside the joint limits, ``singular`` how many singular ones
    (left out) and ``starts`` how many starts were tried."""

    linkage: Linkage
    poses: tuple[Pose, ...]
    model_mode: int | None
    outside_limits: int
    starts: int
    x: np.ndarray  # (n,) the fixed coordinates (drivers and frozen values)
    singular: int = 0  # singular solutions found (dead points, degenerate branches)

    @property
    def count(self) -> int:
        return len(self.poses)

    def where(self) -> str:
        """The driver values, for messages."""
        return describe_values(self.linkage, self.x)


def find_modes(linkage: Linkage, values: Mapping[str, float] | None = None,
               parameters: Mapping[str, float] | None = None, *,
               starts: int = assembly.MODE_STARTS, limits: bool = True) -> Modes:
    """Every assembly mode found at the driving ``values`` (others: the reference's) and
    ``parameters``. ``limits``: leave out assemblies outside the joint limits."""
    values = dict(values or {})
    check_values(linkage, values)
    if starts < 0:
        raise ArgumentError(f"`starts` must be at least 0, got {starts}")
    p = parameter_vector(linkage, parameters or {})
    x = linkage.reference.x.copy()
    for name, v in values.items():
        x[linkage.index[name]] = float(v)
    seeds = []
    try:
        seeds.append(solve_pose(linkage, values, parameters).state.x.copy())
    except LinkcError:  # the model's branch does not reach these values: no seed
        pass
    search = assembly.find_modes(linkage, x, p, seeds=seeds, starts=starts, limits=limits)
    poses = tuple(finish_pose(linkage, State(row.copy(), p)) for row in search.x)
    model_mode = assembly.mode_index(linkage, search, seeds[0], p) if seeds else None
    return Modes(linkage, poses, model_mode, search.outside, search.starts, x, search.singular)


def mode_pose(linkage: Linkage, mode: int, values: Mapping[str, float] | None = None,
              parameters: Mapping[str, float] | None = None, *, starts: int = assembly.MODE_STARTS,
              limits: bool = True) -> Pose:
    """Mode ``mode`` (0-based, as ``linkc modes`` numbers them) at the driving ``values``;
    an :class:`ArgumentError` naming `mode` when there is no such mode."""
    if mode < 0:
        raise ArgumentError(f"`mode` must be 0 or more, got {mode}")
    found = find_modes(linkage, values, parameters, starts=starts, limits=limits)
    if mode >= found.count:
        raise ArgumentError(
            f"`mode` {mode}: {found.count} assembly mode{'' if found.count == 1 else 's'} "
            f"found at {found.where()} (numbered from 0; see linkc modes)")
    return found.poses[mode]


def starting_from(linkage: Linkage, pose: Pose) -> Linkage:
    """``linkage`` with ``pose`` as its reference state: motions and continuation start
    there (in its assembly mode)."""
    return replace(linkage, reference=pose.state)

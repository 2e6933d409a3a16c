"""Many poses in a row (``linkc pose --sets``): each set of driving values and parameters
solved by continuation from the pose of the set before it, so the whole table stays on the
model's assembly branch (the first set continues from the model's reference state)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

from linkc.compiler.model import Linkage
from linkc.errors import LinkcError, Location, SolveError
from linkc.numeric.pose import Pose, solve_pose


@dataclass(frozen=True)
class PoseSet:
    """One row: driving ``values`` and simple ``parameters`` (radians, model lengths) and
    where the row was written (for errors)."""

    values: Mapping[str, float]
    parameters: Mapping[str, float]
    location: Location = Location()


def solve_pose_sets(linkage: Linkage, sets: Sequence[PoseSet], *, strict: bool = False
                    ) -> Iterator[Pose]:
    """The pose of every set, in order, each by continuation from the previous one (driving
    values and parameters both move along the straight segment between the two rows). A
    set that cannot be solved raises :class:`SolveError` located at its row, naming it."""
    start = linkage.reference
    for number, row in enumerate(sets, start=1):
        try:
            pose = solve_pose(linkage, row.values, row.parameters, start=start, strict=strict)
        except LinkcError as error:
            first, *rest = error.diagnostics
            raise SolveError(f"set {number}: {first.message}", row.location,
                             diagnostics=rest) from None
        start = pose.state
        yield pose

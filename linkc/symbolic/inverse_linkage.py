"""The inverse linkage in closed form (manual 6.3: the ``linkc ik`` branches as the new
driving functions): ``pose --target LINK=SPEC --branch K`` evaluates branch K of the chain's
closed-form inverse kinematics at the target instead of iterating.

Only where that is exact: a linkage without loops, a full placement (position and
rotation), and a chain whose joint variables are all driving variables. Otherwise
:func:`closed_form_target` returns the reason, and the caller solves numerically.
"""

from __future__ import annotations

import numpy as np

from linkc.compiler.model import Linkage, State
from linkc.errors import ArgumentError, SolveError
from linkc.numeric.pose import Pose, finish_pose
from linkc.numeric.target import REPRODUCED, Target, check_target, target_error

#: random reachable targets each branch is verified on before it is used
SAMPLES = 200


def closed_form_target(linkage: Linkage, target: Target, branch: int, *,
                       start: State | None = None, strict: bool = False
                       ) -> tuple[Pose | None, str | None]:
    """``(pose, None)`` from branch ``branch`` of the closed form, or ``(None, reason)``
    when there is none. A branch that is not real at the target is a :class:`SolveError`
    located at the target."""
    from linkc.symbolic import ik_report
    from linkc.symbolic.ik import solve_model_ik

    check_target(linkage, target)
    if linkage.loops:
        return None, "the linkage has loops (linkc ik solves open chains)"
    if target.position_only:
        return None, "a position-only target (linkc ik solves full placements)"
    model_ik = solve_model_ik(linkage, target.base, target.link, samples=SAMPLES)
    why = ik_report.unsolved_error(model_ik)
    if why is not None:
        return None, why.message
    names = [u.name for u in model_ik.solution.unknowns]
    if any(n not in linkage.driving_variables for n in names):
        return None, "the chain's joint variables are not all driving variables"
    if not 0 <= branch < len(model_ik.solution.branches):
        raise ArgumentError(f"`branch` {branch}: the closed form of {target.link!r} has "
                            f"{len(model_ik.solution.branches)} branches (0 to "
                            f"{len(model_ik.solution.branches) - 1})")
    values = ik_report.target_values(model_ik, target.matrix)  # out of reach: SolveError
    q = values.q[branch]
    if np.isnan(q).any():
        real = [str(b) for b in range(values.q.shape[0]) if not np.isnan(values.q[b]).any()]
        raise SolveError(f"branch {branch} of the closed form is not real at the target "
                         f"{target.describe()} (real branches: {', '.join(real)})",
                         target.location)
    st0 = start or linkage.reference
    x = st0.x.copy()
    for name, v in zip(names, q, strict=True):
        x[linkage.index[name]] = float(v)
    err = target_error(linkage, x, st0.p, target)
    if err > REPRODUCED:
        raise SolveError(f"branch {branch} of the closed form misses the target by {err:.3g}",
                         target.location)
    return finish_pose(linkage, State(x, st0.p), strict=strict), None

"""Diagnosis of a model's closed-form IK (:class:`~linkc.symbolic.ik.ModelIK`): why it is
not solved, which branches failed their verification, and every branch's joint values at
one target (4x4, in the base link's frame) or why the target is out of reach.

Angles in radians, lengths in model units; forward-kinematics errors are relative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from linkc.errors import Location, SolveError
from linkc.symbolic.ik import ModelIK


def unsolved_error(model: ModelIK) -> SolveError | None:
    """The error of a solution with unknowns left unsolved (located at the first one's
    pair), or None when every unknown is solved."""
    sol = model.solution
    if not sol.unsolved:
        return None
    first = next(iter(sol.unsolved))
    solved = [u.name for s in sol.steps if s.template != "let" for u in s.unknowns]
    return SolveError(
        f"cannot solve {', '.join(u.name for u in sol.unsolved)} in closed form: "
        f"{sol.unsolved[first]}" + (f" (solved: {', '.join(solved)})" if solved else ""),
        model.locations.get(first.name, Location(model.linkage.path)))


def verification_warnings(model: ModelIK) -> list[str]:
    """One message per branch that did not reproduce every sampled reachable target."""
    ver = model.solution.verification
    if ver is None:
        return []
    if ver.selective:
        sol = model.solution
        counts = ", ".join(f"branch {b}: {r - f}" for b, (r, f) in
                           enumerate(zip(ver.real, ver.failures, strict=True)))
        hint = "" if sol.position_only else "; --position-only solves for the end point alone"
        return [f"no branch reproduces every sampled target, but each of the {ver.samples} "
                f"is reproduced by one of them ({counts}): {len(sol.unknowns)} unknowns for "
                f"the {3 if sol.position_only else 6} constraints of the target, so the "
                f"target selects the branch{hint}"]
    return [f"branch {b} does not reproduce {ver.failures[b]} of {ver.real[b]} sampled "
            f"targets (largest error {ver.max_error[b]:.2e})" for b in ver.failing_branches()]


@dataclass(frozen=True, eq=False)
class TargetValues:
    """Joint values ``q`` (branches, unknowns) at ``target`` (4, 4), NaN rows where a
    branch is not real, and each branch's forward-kinematics ``errors`` (branches,)."""

    target: np.ndarray
    q: np.ndarray
    errors: np.ndarray

    def document(self, model: ModelIK) -> dict[str, Any]:
        """JSON-ready ``{"matrix", "branches"}`` (null for branches that are not real)."""
        q, unknowns = self.q, model.solution.unknowns
        return {
            "matrix": [[float(v) for v in row] for row in self.target],
            "branches": [None if np.isnan(q[b]).any() else {
                "values": {u.name: float(q[b, k]) for k, u in enumerate(unknowns)},
                "fk_error": float(self.errors[b])} for b in range(q.shape[0])],
        }


def target_values(model: ModelIK, target: np.ndarray) -> TargetValues:
    """Every branch at ``target``; a :class:`SolveError` naming the failing conditions
    (step, template, condition, value) when no branch is real."""
    from linkc.symbolic.ik import readable_condition

    t = np.asarray(target, dtype=float)
    q, errors = model.evaluate_target(t)
    if not np.isnan(q).all():
        return TargetValues(t, q, errors)
    fails = model.failing_conditions(t)
    seen, parts = set(), []
    for _, step, cond, value in fails:
        text = readable_condition(model.solution, cond)
        if text in seen:
            continue
        seen.add(text)
        parts.append(f"{', '.join(u.name for u in step.unknowns)} ({step.template}): {text} "
                     f"fails (value {value:.6g})")
    first = fails[0][1].unknowns[0].name if fails else None
    why = "; ".join(parts) or ("no condition the derivation recorded fails at this target, "
                               "yet no branch gives real joint values there")
    raise SolveError("the target is out of reach: no branch is real; " + why,
                     model.locations.get(first, Location(model.linkage.path)))

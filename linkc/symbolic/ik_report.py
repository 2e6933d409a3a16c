"""Diagnosis of a model's closed-form IK (:class:`~linkc.symbolic.ik.ModelIK`): why it is
not solved, which branches failed their verification, and every branch's joint values at
one target (4x4, in the base link's frame) or why the target is out of reach; its summary
for ``linkc ik`` (:class:`~linkc.symbolic.ik_summary.IKSummary`).

Angles in radians, lengths in model units; forward-kinematics errors are relative.
"""

from __future__ import annotations

import numpy as np

from linkc.errors import Location, SolveError
from linkc.symbolic.ik import ModelIK
from linkc.symbolic.ik_summary import IKSummary, Row, TargetValues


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


def summarize(model: ModelIK) -> IKSummary:
    """The summary of a derivation (sympy: expressions printed, programs generated)."""
    from linkc.symbolic.ik import ik_document, structure_text

    sol = model.solution
    error = unsolved_error(model)
    unsolved = None if error is None else (error.message, error.location)
    program = forward = None
    inputs: dict[str, float] = {}
    if not sol.unsolved:
        program, forward = sol.compiled_program, sol.compiled_forward
        inputs = {k: float(v) for k, v in sol._inputs(None).items()}
    return IKSummary(
        document=ik_document(model), unknowns=tuple(u.name for u in sol.unknowns),
        angle_unknowns=tuple(sol.angle_unknowns), position_only=sol.position_only,
        warnings=tuple(verification_warnings(model)), unsolved=unsolved,
        steps_title=(f"{model.linkage.name}: inverse kinematics of {model.end} relative to "
                     f"{model.base} ({structure_text(sol)})"),
        steps_rows=_step_rows(model), branches_title=_branches_title(model),
        branch_rows=_branch_rows(model), program=program, forward=forward, inputs=inputs,
        parameters={k: float(v) for k, v in sol.parameters.items()})


def _step_rows(model: ModelIK) -> tuple[Row, ...]:
    from linkc.symbolic.ik import readable_condition

    sol = model.solution
    shown = [st for st in sol.steps if st.template != "let"]  # not the named intermediates
    rows = []
    for k, st in enumerate(shown, 1):
        conds = "\n".join(readable_condition(sol, c) for c in st.expanded_conditions())
        what = st.template + (f"\n{st.note.partition(': ')[2]}" if st.note else "")
        rows.append((str(k), what, ", ".join(u.name for u in st.unknowns),
                     str(len(st.branches)), conds))
    return tuple(rows)


def _branches_title(model: ModelIK) -> str | None:
    ver = model.solution.verification
    if ver is None:
        return None
    return (f"branches (verified on {ver.samples} random reachable targets, tolerance "
            f"{ver.tolerance:g}; generating values found for {ver.generating_found})")


def _branch_rows(model: ModelIK) -> tuple[Row, ...]:
    sol = model.solution
    ver = sol.verification
    if ver is None:
        return ()
    forks = [k for k, st in enumerate(sol.steps) if len(st.branches) > 1]
    return tuple((str(b), " ".join(str(br.choices[k]) for k in forks), str(ver.real[b]),
                  f"{ver.max_error[b]:.1e}", _verdict(model, b))
                 for b, br in enumerate(sol.branches))


def _verdict(model: ModelIK, b: int) -> str:
    """The branch table's "verified" cell: yes, selective (it reproduces the sampled
    targets it fits, the others fit another branch) or FAILED."""
    ver = model.solution.verification
    if model.verified[b]:
        return "yes"
    if ver is not None and ver.selective and ver.real[b] > ver.failures[b]:
        return f"[yellow]selective ({ver.real[b] - ver.failures[b]})[/yellow]"
    return "[red]FAILED[/red]"

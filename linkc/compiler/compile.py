"""Compile a resolved model into a :class:`~linkc.compiler.model.Linkage`.

Two stages: the kinematic structure (graph, spanning tree, coordinates, kernels:
:mod:`linkc.compiler.structure`), then loop closure (assembly, exact ranks, non-redundant
equations, loop variables, redundancy check, the reference state:
:mod:`linkc.compiler.closure`). Finally the straight-line pose kernels are generated
(:mod:`linkc.compiler.codegen`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from linkc.compiler.assembly import with_guess_warnings
from linkc.compiler.closure import close_loops
from linkc.compiler.model import Linkage
from linkc.compiler.resolved import ResolvedModel
from linkc.compiler.structure import KinematicStructure, build_structure
from linkc.compiler.values import linalg_boundary
from linkc.errors import CompileError, Diagnostic
from linkc.numeric.core import single_threaded_blas


@np.errstate(all="ignore")  # non-finite numbers are located errors (compiler.values)
@linalg_boundary(CompileError)
def compile_linkage(model: ResolvedModel) -> Linkage:
    """Compile ``model``; raises :class:`CompileError` with a located message."""
    with single_threaded_blas():
        st = build_structure(model)
        closure = close_loops(st)
    choice = closure.choice
    m = model
    linkage = Linkage(
        name=m.name, path=m.path, ground=m.ground, workbench=m.workbench,
        length_unit=m.length_unit, links=st.links, pairs=st.pair_infos, graph=st.graph,
        parameter_names=tuple(m.parameters), derived=dict(m.derived),
        coordinates=st.coordinates, coordinate_kinds=st.kinds, n_tree=st.n_tree,
        driving_variables=tuple(choice.driving), frozen=tuple(choice.frozen),
        loops=tuple(choice.loops), kernel=st.kernel, rows=choice.rows, implicit=st.implicit,
        reference=closure.reference, length_scale=st.length_scale, resolved=m,
        warnings=closure.warnings,
    )
    _check_time_drive(linkage, m)
    linkage = replace(linkage, pose_system=_pose_system(linkage, st),
                      warnings=(*linkage.warnings, *_closing_guesses(linkage, m)))
    return with_guess_warnings(linkage) if closure.drive_reached else linkage


def _check_time_drive(linkage: Linkage, model: ResolvedModel) -> None:
    """A ``drive:`` value written as a function of the time t must be a driving variable's
    (else the time cannot move it): a located error naming the way out."""
    for name in getattr(model, "time_drive", {}):
        if name not in linkage.driving_variables:
            roles = "a loop variable" if any(name in lp.loop_variables
                                             for lp in linkage.loops) else "not driving"
            raise CompileError(
                f"{name!r} is given as a function of the time t in drive:, but it is {roles} "
                f"(driving variables: {', '.join(linkage.driving_variables) or 'none'}); make "
                f"it a driving variable with actuated: [{name}] (or loop_variables: on the "
                "closing pair)", model.location_of(f"drive.{name}"))


def _closing_guesses(linkage: Linkage, model: ResolvedModel) -> list[Diagnostic]:
    """Warnings for ``drive:`` values of loop-closing pairs' variables: the loop gives
    those values (from the closing pair's relative marker pose), the guess is not used."""
    closing = {v: lp.pair for lp in linkage.loops for v in lp.closing_variables}
    return [Diagnostic(f"drive: {v!r} is a variable of the loop-closing pair {closing[v]!r}: "
                       "its value follows from the loop, so this guess is not used",
                       model.location_of(f"drive.{v}"), "warning")
            for v in model.drive if v in closing and v not in linkage.driving_variables]


def _pose_system(linkage: Linkage, st: KinematicStructure):
    """The generated straight-line pose system (see :mod:`linkc.compiler.codegen`)."""
    from linkc.compiler.codegen import Generated, PoseSystem, generate_forward, generate_pose_system
    from linkc.compiler.links_kernel import generate_links

    k = linkage.kernel
    m = sum(len(r) for r in linkage.rows)
    sf, bf, pattern = generate_pose_system(k.n_tree, k.steps, k.loops, linkage.rows,
                                           st.structure)
    ff, fb = generate_forward(k.steps, k.n_links, k.loops, st.structure)
    return PoseSystem(k.n_tree, m, k.n_links, len(k.loops), Generated(k.n_tree, sf, bf),
                      Generated(k.n_tree, ff, fb), pattern,
                      generate_links(k.steps, k.n_links, st.structure))

"""The template fallback for one loop (manual 2.4.2): closure equations for the pattern solver.

The closure ``E = J(q_c)`` (``E = inv(T_c_lower M_lower) T_c_upper M_upper``, ``J`` the
closing pair's joint transform) is written as a chain of per-step transforms. Equations free
of the closing pair's own variables: the loop's non-redundant closure equations, Paul's
premultiplied levels of ``chain = J(q_c)``, and, for a rotational closing pair, the levels of
``chain · P = P`` for every joint centre ``P`` of the loop that lies on the closing axis (``J``
fixes those points: the cardan shaft's second cross, for instance, whose centre is on the
driven shaft). They go to :func:`~linkc.symbolic.pattern_solve.pattern_solve`.

Work is bounded by sizes, never by time: loops with more than :data:`MAX_MOTIONS` joint
motions on their path, or more than :data:`MAX_UNKNOWNS` unknowns, are not tried.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import sympy as sp

from linkc.compiler.transforms import rigid_inverse as _inv

from .ik import clean_numbers, starting_equations
from .normal_form import detect_angles
from .pattern_solve import PatternSolution, pattern_solve

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage

    from .templates import Template

#: loops with more joint motions on their path are not given to the template solver
MAX_MOTIONS = 9
#: nor loops with more unknowns
MAX_UNKNOWNS = 6
#: the pattern solver's own time budget is disabled: its work is bounded by the sizes above
NO_DEADLINE = 1e12


def loop_path_variables(linkage: Linkage, loop: int) -> list[str]:
    """The tree joint variables on loop ``loop``'s path (those its closure depends on)."""
    g = linkage.graph
    lp = linkage.loops[loop]
    down_lower, down_upper = g.loop_path(lp.pair_index)
    out: list[str] = []
    for k in (*down_lower, *down_upper):
        for v in linkage.pairs[g.tree[k].pair].variables:
            if v not in out:
                out.append(v)
    return out


def loop_chain(linkage: Linkage, loop: int) -> list[sp.Matrix]:
    """``[inv(M_lower), inv(L_a) .. inv(L_1), U_1 .. U_b, M_upper]``: their product is the
    loop's relative marker pose ``E`` (numbers cleaned: integral floats become integers)."""
    sym = linkage.symbolic
    lp = linkage.loops[loop]
    pair = sym._pairs[lp.pair_index]
    down_lower, down_upper = linkage.graph.loop_path(lp.pair_index)
    chain = [_inv(sp.Matrix(pair.lower_marker))]
    chain += [_inv(sym.step_transform(k)) for k in reversed(down_lower)]
    chain += [sym.step_transform(k) for k in down_upper]
    chain.append(sp.Matrix(pair.upper_marker))
    return [clean_numbers(m) for m in chain if m != sp.eye(4)]


def axis_points(linkage: Linkage, loop: int) -> list[sp.Matrix]:
    """Joint centres of the loop's end links on a rotational closing pair's axis, in the
    closing pair's lower marker frame (4-vectors ``(0, 0, z, 1)``)."""
    from linkc.compiler.pairs import base_pair

    lp = linkage.loops[loop]
    if lp.joint_type != "rotational":
        return []
    model = linkage.resolved
    pairs = [base_pair(model), *model.pairs]
    closing = pairs[lp.pair_index]
    edge = linkage.graph.edges[lp.pair_index]
    out: list[sp.Matrix] = []
    for k, p in enumerate(pairs):
        if k == lp.pair_index or p.dh is not None:
            continue
        e = linkage.graph.edges[k]
        for link, marker in ((e.lower, p.lower_marker), (e.upper, p.upper_marker)):
            for side, own in ((edge.lower, closing.lower_marker),
                              (edge.upper, closing.upper_marker)):
                if link != side:
                    continue
                point = clean_numbers(_inv(sp.Matrix(own)) * sp.Matrix(marker)[:, 3])
                point = point.applyfunc(sp.simplify)
                if point[0] == 0 and point[1] == 0 and point[2] != 0 and point not in out:
                    out.append(point)
    return out


def loop_equations(linkage: Linkage, loop: int) -> list[sp.Expr]:
    """Equations (each ``= 0``) of loop ``loop`` free of the closing pair's own variables."""
    from linkc.joint_types import get

    lp = linkage.loops[loop]
    joint = get(lp.joint_type)
    closing = [sp.Symbol(f"_closing{i}", real=True) for i in range(len(joint.freedoms))]
    target = joint.transform(closing)
    chain = loop_chain(linkage, loop)
    out = [clean_numbers(e) for e in linkage.symbolic.equations(loop)]
    seen = {sp.expand(e) for e in out}

    def add(eq: sp.Expr) -> None:
        if eq == 0 or eq.free_symbols & set(closing):
            return
        key = sp.expand(eq)
        if key == 0 or key in seen or -key in seen:
            return
        seen.add(key)
        out.append(eq)

    for level in starting_equations(chain, target):
        for eq in level.equations:
            add(eq)
    for point in axis_points(linkage, loop):
        for k in range(len(chain)):
            left = point
            for m in chain[:k]:
                left = _inv(m) * left
            right = point
            for m in reversed(chain[k:]):
                right = m * right
            for i in range(3):
                add(sp.expand(left[i] - right[i]))
    return out


def solve_template_loop(
    linkage: Linkage,
    loop: int,
    unknowns: Sequence[str],
    known: Sequence[str],
    *,
    templates: Sequence[Template] | None = None,
    use_base_templates: bool = True,
    excluded: Sequence[str] = (),
) -> tuple[PatternSolution | None, str | None]:
    """Pattern solution of ``unknowns`` of loop ``loop`` from the ``known`` names, or None
    with the reason (sizes over budget, unknowns not solved)."""
    from linkc.expr import symbol

    motions = len(loop_path_variables(linkage, loop))
    if motions > MAX_MOTIONS:
        return None, (f"its path has {motions} joint variables, more than the template "
                      f"solver's budget of {MAX_MOTIONS}")
    if len(unknowns) > MAX_UNKNOWNS:
        return None, (f"it has {len(unknowns)} unknowns, more than the template solver's "
                      f"budget of {MAX_UNKNOWNS}")
    kinds = {n: linkage.coordinate_kinds[linkage.index[n]] for n in unknowns}
    equations = loop_equations(linkage, loop)
    allowed = {symbol(n) for n in (*known, *unknowns)}
    usable = [e for e in equations if e.free_symbols <= allowed]
    syms = [symbol(n) for n in unknowns]
    angles = tuple(sorted({*detect_angles(usable), *(u for u in syms if kinds[u.name] == "R")},
                          key=lambda s: s.name))
    solution = pattern_solve(usable, syms, templates=templates,
                             use_base_templates=use_base_templates, excluded=excluded,
                             timeout=NO_DEADLINE, angles=angles)
    if solution.unsolved:
        names = ", ".join(u.name for u in solution.unsolved)
        why = next(iter(solution.unsolved.values()))
        return solution, f"{names} not solved by templates: {why}"
    return solution, None

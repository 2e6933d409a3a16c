"""Loop variables for a named set of actuated joints (``actuated:``).

ALGORITHMS.md, "Actuated joints": every free tree coordinate that is not actuated (and not
frozen) must become a loop variable. That works iff those columns of the stacked loop
Jacobian (the selected rows of every loop, plus the implicit equations) form a square,
nonsingular matrix at the generic configurations. The columns are tested by greedy column
pivoting (a column is kept when it adds rank at every sampled pose); a set that does not
drive the linkage is a located error naming the loop it over-determines (or the freedoms it
leaves undriven) and proposing a set that does. The valid columns are then shared out to the
loops in definition order: per loop the best-conditioned ones for the stacked loops so far
(the user's ``loop_variables`` first), and, where loops are coupled (a parallel mechanism's
platform closes every leg), those that move the loop most.

Jacobians are the scaled generated closure Jacobians (rows: equations, columns: coordinates).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from linkc.compiler.resolved import ResolvedPair
from linkc.compiler.selection import conditioning, pick_columns, rank
from linkc.errors import CompileError, Diagnostic, Location

#: a column adds rank when the normalised smallest singular value stays above this
INDEPENDENT = 1e-6
#: a column "moves" a loop when some entry of its rows exceeds this (scaled)
MOVES = 1e-9


@dataclass
class ActuationProblem:
    """What the choice needs: coordinates (tree ones first), the frozen and actuated names,
    the loop-closing pairs in loop order with their selected rows (indices into the
    Jacobians' rows), the implicit equations' rows and columns, and where things are."""

    coordinates: tuple[str, ...]
    n_tree: int
    frozen: list[str]
    actuated: tuple[str, ...]
    pairs: list[ResolvedPair]
    loop_rows: list[list[int]]
    implicit_rows: list[int]
    implicit_cols: list[int]
    location_of: Callable[[str], Location]
    notes: list[Diagnostic] = field(default_factory=list)

    @property
    def cindex(self) -> dict[str, int]:
        return {c: i for i, c in enumerate(self.coordinates)}

    @property
    def free_tree(self) -> list[int]:
        """Tree coordinates that are not frozen, in definition order."""
        return [i for i, c in enumerate(self.coordinates[: self.n_tree]) if c not in self.frozen]

    @property
    def all_rows(self) -> list[int]:
        return self.implicit_rows + [r for rows in self.loop_rows for r in rows]


def independent_columns(jacs: list[np.ndarray], rows: list[int], base: list[int],
                        cands: list[int], limit: int | None = None) -> list[int]:
    """The candidates, in order, that each add rank to ``J[rows, base + kept]`` at every
    sampled pose (greedy column pivoting), at most ``limit`` of them."""
    kept: list[int] = []
    for c in cands:
        if limit is not None and len(kept) >= limit:
            break
        if conditioning(jacs, rows, base + kept + [c]) > INDEPENDENT:
            kept.append(c)
    return kept


def choose_actuated(problem: ActuationProblem, jacs: list[np.ndarray]) -> list[list[int]]:
    """Per loop, its loop-variable columns, such that exactly the actuated (and frozen)
    coordinates remain driving; a located :class:`CompileError` otherwise."""
    pb = problem
    cindex = pb.cindex
    where = pb.location_of("actuated")
    for i, name in enumerate(pb.actuated):
        if name not in cindex:
            pair = next((p.name for p in pb.pairs if name in p.variables), "?")
            raise CompileError(
                f"actuated variable {name!r} belongs to the loop-closing pair {pair!r}, whose "
                "variables follow from its loop; to actuate it, let another pair of that loop "
                "close it (define this pair before that one)", pb.location_of(f"actuated.{i}"))
    acted = {cindex[n] for n in pb.actuated}
    others = [c for c in pb.free_tree if c not in acted]
    rows = pb.all_rows
    # the latest columns first (the manual's rule for loop variables): what is left over
    # are the freedoms nearest the base, where actuators usually are
    basis = sorted(independent_columns(jacs, rows, pb.implicit_cols, others[::-1]))
    if len(basis) < len(rows) or len(others) > len(basis):
        raise CompileError(_why_not(pb, jacs, others, basis), where)
    return _share_out(pb, jacs, basis)


def _why_not(pb: ActuationProblem, jacs: list[np.ndarray], others: list[int],
             basis: list[int]) -> str:
    """Why the actuated set does not drive the linkage, and a set that does."""
    names = pb.coordinates
    rows = pb.all_rows
    act = ", ".join(pb.actuated) or "(none)"
    proposal = _proposal(pb, jacs, basis)
    suggest = f"; a set that drives it: actuated: [{', '.join(proposal)}]"
    if len(basis) < len(rows):
        k, needed, got = _over_determined_loop(pb, jacs, others)
        pr = pb.pairs[k]
        left = [names[c] for c in others if _moves(jacs, pb.loop_rows[k], c)]
        return (f"actuated: [{act}] over-determines the loop closed by pair {pr.name!r}: it "
                f"imposes {needed} independent constraints, but the variables left to close "
                f"it ({', '.join(left) or 'none'}) can satisfy only {got} of them (the "
                f"actuated ones are not independent there){suggest}")
    extra = [c for c in others if c not in basis]
    idle = [names[c] for c in extra if not any(_moves(jacs, r, c) for r in pb.loop_rows)]
    parts = [f"{', '.join(idle)} (moving no loop: idle freedoms, such as a leg's spin about "
             "its own axis, or an open chain's joints)"] if idle else []
    for c in extra:
        loops = [pb.pairs[k].name for k in range(len(pb.pairs)) if _moves(jacs, pb.loop_rows[k], c)]
        if loops:
            parts.append(f"{names[c]} (in the loop{'s' if len(loops) > 1 else ''} closed by "
                         f"{', '.join(repr(n) for n in loops)})")
    hint = f", or freeze: [{', '.join(names[c] for c in extra)}]"
    mobility = len(others) + len(pb.actuated) - len(rows)
    return (f"actuated: [{act}] leaves the linkage under-determined: its mobility is "
            f"{mobility} but {len(pb.actuated)} variable(s) are actuated, so "
            f"{'; '.join(parts)} would still move freely{suggest}{hint}")


def _moves(jacs: list[np.ndarray], rows: list[int], col: int) -> bool:
    return bool(rows) and any(np.max(np.abs(j[rows, col])) > MOVES for j in jacs)


def _over_determined_loop(pb: ActuationProblem, jacs: list[np.ndarray],
                          others: list[int]) -> tuple[int, int, int]:
    """The first loop whose rows the non-actuated columns cannot all satisfy: (loop,
    its independent constraints, how many of them the columns satisfy)."""
    cols = pb.implicit_cols + others
    rows = list(pb.implicit_rows)
    before = max(rank(j[np.ix_(rows, cols)]) for j in jacs) if rows else 0
    for k, loop_rows in enumerate(pb.loop_rows):
        rows = rows + loop_rows
        now = max(rank(j[np.ix_(rows, cols)]) for j in jacs)
        if now < len(rows):
            return k, len(loop_rows), now - before
        before = now
    return len(pb.loop_rows) - 1, len(pb.loop_rows[-1]), 0


def _proposal(pb: ActuationProblem, jacs: list[np.ndarray], basis: list[int]) -> list[str]:
    """Driving variables of a valid choice close to the user's: the independent
    non-actuated columns first, completed from the actuated ones."""
    rows = pb.all_rows
    acted = [pb.cindex[n] for n in pb.actuated]
    fill = independent_columns(jacs, rows, pb.implicit_cols + basis, acted,
                               limit=len(rows) - len(basis))
    loop = set(basis) | set(fill)
    return [pb.coordinates[c] for c in pb.free_tree if c not in loop]


def _share_out(pb: ActuationProblem, jacs: list[np.ndarray], basis: list[int]) -> list[list[int]]:
    """The loop variables of each loop, from ``basis`` (every column used once)."""
    remaining = list(basis)
    unknown = list(pb.implicit_cols)
    rows_sel = list(pb.implicit_rows)
    out: list[list[int]] = []
    for k, pr in enumerate(pb.pairs):
        rows_sel = rows_sel + pb.loop_rows[k]
        need = len(pb.loop_rows[k])
        prefer = _preferred(pb, pr, remaining)
        picked = pick_columns(jacs, rows_sel, unknown, prefer, min(need, len(prefer)),
                              ordered=True) if prefer else []
        rest = [c for c in remaining if c not in picked]
        picked += pick_columns(jacs, rows_sel, unknown + picked, rest, need - len(picked),
                               ordered=False)
        if len(picked) < need:  # coupled loops: take the columns that move this loop most
            rest = [c for c in remaining if c not in picked]
            weight = [max(float(np.max(np.abs(j[pb.loop_rows[k], c]), initial=0.0))
                          for j in jacs) for c in rest]
            order = sorted(range(len(rest)), key=lambda i: -weight[i])
            picked += [rest[i] for i in order[: need - len(picked)]]
        for c in picked:
            remaining.remove(c)
        unknown += picked
        out.append(picked)
    if remaining:  # cannot happen: the basis has exactly one column per selected row
        names = ", ".join(pb.coordinates[c] for c in remaining)
        raise CompileError(f"internal: loop variables {names} were not shared out",
                           pb.location_of("actuated"))
    return out


def _preferred(pb: ActuationProblem, pr: ResolvedPair, remaining: list[int]) -> list[int]:
    """The pair's ``loop_variables`` still available; the others are skipped with a note."""
    if not pr.loop_variables:
        return []
    cindex = pb.cindex
    out = []
    for v in pr.loop_variables:
        c = cindex.get(v)
        if c is not None and c in remaining:
            out.append(c)
            continue
        why = ("actuated" if v in pb.actuated else "frozen" if v in pb.frozen else
               "a variable of a loop-closing pair" if c is None else
               "already a loop variable of an earlier loop")
        pb.notes.append(Diagnostic(
            f"loop variable {v!r} of pair {pr.name!r} is skipped: it is {why}",
            pr.locations.get("loop_variables", pr.location), "note"))
    return out

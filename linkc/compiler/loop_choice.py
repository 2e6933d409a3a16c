"""Per loop, in definition order: its non-redundant equations and its loop variables.

Exact rank at the sampled generic configurations decides both (ALGORITHMS.md, "Loop
closure"): a loop's non-redundant rows are its rank increment over the earlier loops; its
loop variables are well-conditioned driving variables (the user's ``loop_variables`` first,
the manual's "last first" otherwise), or, with ``actuated:``, every variable that is not
actuated (:mod:`linkc.compiler.actuation`). The work per loop does not grow with the number
of loops (:class:`~linkc.compiler.selection.Incremental`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linkc import joint_types
from linkc.compiler import constraints as cons
from linkc.compiler.actuation import ActuationProblem, choose_actuated
from linkc.compiler.model import Loop
from linkc.compiler.resolved import ResolvedPair
from linkc.compiler.selection import Incremental, greedy_rows, pick_loop_columns, rank
from linkc.compiler.structure import KinematicStructure
from linkc.errors import CompileError, Diagnostic


@dataclass
class LoopChoice:
    """What the analysis decided: the loops, their selected rows, the unknown coordinates
    (implicit variables, then every loop's variables in solve order), the remaining
    driving variables and the frozen ones."""

    loops: list[Loop]
    rows: tuple[tuple[cons.ClosureRow, ...], ...]
    unknown: np.ndarray
    driving: list[str]
    frozen: list[str]


class LoopChooser:
    """The choice for one kinematic structure at its sampled Jacobians (``gen_rows``: the
    generated closure rows per loop; implicit rows follow them)."""

    def __init__(self, st: KinematicStructure, gen_rows: list[list[cons.ClosureRow]],
                 notes: list[Diagnostic]) -> None:
        self.st = st
        self.gen_rows = gen_rows
        self.loop_pairs: list[ResolvedPair] = st.closing_pairs
        self.cindex = {c: i for i, c in enumerate(st.coordinates)}
        self.m_gen = sum(len(r) for r in gen_rows)
        self.n_impl = 0 if st.implicit is None else len(st.implicit.equations)
        self.notes = notes

    def choose(self, jacs: list[np.ndarray], free: np.ndarray,
               frozen: list[str]) -> LoopChoice:
        st = self.st
        states = [Incremental(j, free) for j in jacs]
        impl_rows = list(range(self.m_gen, self.m_gen + self.n_impl))
        impl_cols = [self.cindex[v] for v in (st.implicit.variables if st.implicit else ())]
        for state in states:
            state.add_rows(impl_rows)
        loop_rows = self.all_loop_rows(states)
        if st.model.actuated is not None:
            problem = ActuationProblem(
                st.coordinates, st.n_tree, frozen, st.model.actuated, self.loop_pairs,
                loop_rows, impl_rows, impl_cols, st.model.location_of)
            picks = choose_actuated(problem, jacs)
            self.notes += problem.notes
            self.check_locked(loop_rows)
        else:
            picks = self.choose_columns(states, jacs, loop_rows, impl_rows, impl_cols, frozen)
        unknown = impl_cols + [c for p in picks for c in p]
        driving = [c for c in st.coordinates[: st.n_tree]
                   if c not in frozen and self.cindex[c] not in unknown]
        self.check_idle(loop_rows, driving)
        offsets = np.cumsum([0] + [len(r) for r in self.gen_rows])
        selected = [tuple(sorted(r - offsets[li] for r in rows))
                    for li, rows in enumerate(loop_rows)]
        loops = [self.loop_record(li, pr, selected[li], picks[li])
                 for li, pr in enumerate(self.loop_pairs)]
        rows = tuple(tuple(self.gen_rows[li][i] for i in sel)
                     for li, sel in enumerate(selected))
        return LoopChoice(loops, rows, np.array(unknown, dtype=int), driving, frozen)

    # -- equations
    def all_loop_rows(self, states: list[Incremental]) -> list[list[int]]:
        """Per loop, its non-redundant rows (indices into the generated Jacobian's rows)."""
        out = []
        offset = 0
        for li, pr in enumerate(self.loop_pairs):
            g = list(range(offset, offset + len(self.gen_rows[li])))
            offset += len(g)
            chosen = self.loop_rows(pr, states, g)
            for state in states:
                state.add_rows(chosen)
            out.append(chosen)
        return out

    def loop_rows(self, pr: ResolvedPair, states: list[Incremental], g: list[int]) -> list[int]:
        """The loop's non-redundant rows: its rank increment over the earlier loops at the
        sample where it is largest (or the ``enforce_dof`` counts)."""
        projected = [state.projected(g) for state in states]
        ranks = [rank(a) for a in projected]
        best = int(np.argmax(ranks))
        if pr.enforce_dof is not None:
            return self.enforced_rows(pr, projected[best], g)
        return [g[i] for i in greedy_rows(projected[best], ranks[best])]

    def enforced_rows(self, pr: ResolvedPair, projected: np.ndarray, g: list[int]) -> list[int]:
        rot, trans = pr.enforce_dof
        jr, jt = joint_types.get(pr.type, pr.location).dof
        want = {"rotation": max(0, rot - jr), "translation": max(0, trans - jt)}
        eqs = cons.generated_equations(pr.type)
        out: list[int] = []  # local row indices
        for group, count in want.items():
            grp = [i for i, e in enumerate(eqs) if e.group == group]
            if count > len(grp):
                raise CompileError(
                    f"enforce_dof asks for {count} {group} equations but a {pr.type} pair "
                    f"generates {len(grp)}", pr.locations.get("enforce_dof", pr.location))
            local = greedy_rows(projected[grp], count, projected[out] if out else None)
            out += [grp[i] for i in local]
        return sorted(g[i] for i in out)

    # -- loop variables
    def choose_columns(self, states: list[Incremental], jacs: list[np.ndarray],
                       loop_rows: list[list[int]], impl_rows: list[int],
                       impl_cols: list[int], frozen: list[str]) -> list[list[int]]:
        """The compiler's own choice, loop after loop: well-conditioned candidates (the
        user's ``loop_variables`` first)."""
        st = self.st
        for state in states:
            state.add_unknowns(impl_rows, impl_cols)
        driving = [c for c in st.coordinates[: st.n_tree] if c not in frozen]
        picks: list[list[int]] = []
        for li, pr in enumerate(self.loop_pairs):
            rows = loop_rows[li]
            cands = self.candidates(pr, jacs, rows, driving, frozen)
            picked = self.pick(states, rows, cands, pr)
            if len(picked) < len(rows):
                self.too_few(pr, states, rows, driving, cands, picked)
            for state in states:
                state.add_unknowns(rows, picked)
            for c in picked:
                driving.remove(st.coordinates[c])
            picks.append(picked)
            if not driving and rows and not pr.locking:
                raise self.locked(pr, len(rows))
        return picks

    def pick(self, states: list[Incremental], rows: list[int], cands: list[int],
             pr: ResolvedPair) -> list[int]:
        """The loop's variables among ``cands``; without the user's ``loop_variables``, the
        variables that ``drive:`` gives as functions of the time t stay driving variables
        when the loop closes without them."""
        ordered = bool(pr.loop_variables)
        timed = set(getattr(self.st.model, "time_drive", {})) if not ordered else set()
        kept = [c for c in cands if self.st.coordinates[c] not in timed]
        if timed and len(kept) < len(cands):
            picked = pick_loop_columns(states, rows, kept, len(rows), ordered=False)
            if len(picked) == len(rows):
                return picked
        return pick_loop_columns(states, rows, cands, len(rows), ordered=ordered)

    def candidates(self, pr: ResolvedPair, jacs, chosen_rows: list[int], driving: list[str],
                   frozen: list[str]) -> list[int]:
        """Loop-variable candidates: the user's ``loop_variables`` (checked; those used by
        an earlier loop are skipped with a note), else every driving variable that moves
        the loop's selected rows."""
        cindex = self.cindex
        if pr.loop_variables:
            where = pr.locations.get("loop_variables", pr.location)
            usable = []
            for v in pr.loop_variables:
                if v in driving:
                    usable.append(cindex[v])
                elif v in cindex and v not in frozen:
                    self.notes.append(Diagnostic(
                        f"loop variable {v!r} of pair {pr.name!r} is skipped: it is already a "
                        "loop variable of an earlier loop", where, "note"))
                else:
                    why = "frozen" if v in frozen else "not a joint variable of a tree pair"
                    raise CompileError(f"loop variable {v!r} is not available: {why}", where)
            return usable
        cands = [cindex[v] for v in driving
                 if any(np.max(np.abs(j[np.ix_(chosen_rows, [cindex[v]])]), initial=0) > 1e-9
                        for j in jacs)]
        if len(chosen_rows) > len(cands):
            raise CompileError(
                f"negative mobility: pair {pr.name!r} imposes {len(chosen_rows)} independent "
                f"constraints but only {len(cands)} driving variables can move the loop",
                pr.location)
        return cands

    def too_few(self, pr: ResolvedPair, states: list[Incremental], rows: list[int],
                driving: list[str], cands: list[int], picked: list[int]) -> None:
        names = [self.st.coordinates[c] for c in cands]
        r_k = len(rows)
        if pr.loop_variables:
            others = [self.cindex[v] for v in driving if self.cindex[v] not in picked]
            works = [self.st.coordinates[c] for c in pick_loop_columns(
                states, rows, picked + others, r_k, ordered=True)]
            hint = (f"; loop_variables: [{', '.join(works)}] would close it"
                    if len(works) == r_k else "")
            raise CompileError(
                f"the loop variables {', '.join(names) or '(none available)'} cannot close "
                f"the loop of pair {pr.name!r}: it needs {r_k} independent ones and only "
                f"{len(picked)} of them move it independently{hint}",
                pr.locations.get("loop_variables", pr.location))
        raise CompileError(
            f"negative mobility: pair {pr.name!r} imposes {r_k} independent constraints "
            f"but the driving variables {', '.join(names)} can satisfy only "
            f"{len(picked)}", pr.location)

    def check_idle(self, loop_rows: list[list[int]], driving: list[str]) -> None:
        """A locked linkage with a loop that adds no constraint (three fixed pairs between
        two links, say) is an error at that loop's pair unless it allows locking."""
        idle = [pr for pr, rows in zip(self.loop_pairs, loop_rows, strict=True)
                if not rows and not pr.locking]
        if not driving and idle:
            raise CompileError(
                f"mobility 0: the linkage cannot move, and pair {idle[0].name!r} closes a loop "
                "that adds no constraint (its links are already joined rigidly); remove the "
                "redundant pair, or set 'locking: true' on it to allow a locked structure",
                idle[0].location)

    def locked(self, pr: ResolvedPair, r_k: int) -> CompileError:
        return CompileError(
            f"mobility 0: pair {pr.name!r} locks the linkage (it imposes {r_k} "
            "independent constraints on the last driving variables); set "
            "'locking: true' on the pair to allow a locked structure", pr.location)

    def check_locked(self, loop_rows: list[list[int]]) -> None:
        """With nothing actuated, the last loop that constrains must allow locking."""
        if self.st.model.actuated:
            return
        last = [li for li, r in enumerate(loop_rows) if r]
        if last and not self.loop_pairs[last[-1]].locking:
            raise self.locked(self.loop_pairs[last[-1]], len(loop_rows[last[-1]]))

    def loop_record(self, li: int, pr: ResolvedPair, selected: tuple[int, ...],
                    picked: list[int]) -> Loop:
        eqs = cons.generated_equations(pr.type)
        return Loop(
            pair=pr.name, pair_index=self.st.graph.closing[li], joint_type=pr.type,
            equations_generated=tuple(eqs), selected=selected,
            dropped=tuple(i for i in range(len(eqs)) if i not in selected),
            redundancy_residual=0.0,
            loop_variables=tuple(self.st.coordinates[c] for c in picked),
            closing_variables=tuple(pr.variables), location=pr.location,
        )


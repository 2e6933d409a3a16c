"""Loop closure: assembly, exact ranks, non-redundant equations, loop variables, mobility.

The second half of compilation (the manual's ``DefineKinematicPair`` for loop-closing
pairs, done for all loops), on a :class:`~linkc.compiler.structure.KinematicStructure`:

1. assembly: move the linkage from its ``drive:`` guess into a closed placement
   (minimum-norm least squares, the manual's FindMinimum step);
2. generic configurations: random moves along the constraint manifold, re-closed;
3. per loop, in definition order: the non-redundant equations (rank increments of the
   stacked loop Jacobian, pivoted QR), the loop variables (well-conditioned columns);
4. redundancy check of the dropped equations at perturbed poses;
5. the reference state: the drivers brought back to their ``drive:`` values by
   continuation, on the assembly branch.

Systems have the loops' closure rows first, then the implicit equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linkc import joint_types
from linkc.compiler import constraints as cons
from linkc.compiler.actuation import ActuationProblem, choose_actuated
from linkc.compiler.assembly import coordinate_box, search_assembly
from linkc.compiler.model import Loop, State, closure_system
from linkc.compiler.resolved import ResolvedPair
from linkc.compiler.selection import RANK_TOL, pick_columns, pick_rows, rank
from linkc.compiler.structure import KinematicStructure
from linkc.errors import CompileError, Diagnostic
from linkc.expr import as_expr, symbol
from linkc.numeric.core import continuation, newton

CLOSE_TOL = 1e-12  # closure tolerance (scaled residual)
N_SAMPLES = 3  # generic configurations besides the assembled one
SAMPLE_SEED = 20030101
REDUNDANCY_SEED = 7


@dataclass
class LoopChoice:
    """What the analysis decided: the loops, their selected rows, the unknown coordinates
    (loop variables then implicit... in solve order) and the remaining driving variables."""

    loops: list[Loop]
    rows: tuple[tuple[cons.ClosureRow, ...], ...]
    unknown: np.ndarray
    driving: list[str]
    frozen: list[str]


@dataclass
class Closure:
    """The result of :func:`close_loops`."""

    choice: LoopChoice
    reference: State
    warnings: tuple[Diagnostic, ...]


class _Analysis:
    def __init__(self, st: KinematicStructure) -> None:
        self.st = st
        self.n = len(st.coordinates)
        self.cindex = {c: i for i, c in enumerate(st.coordinates)}
        self.col_scale = st.col_scale
        self.loop_pairs: list[ResolvedPair] = st.closing_pairs
        self.gen_rows = [cons.generated_rows(p.type, st.length_scale) for p in self.loop_pairs]
        self.full_rows = [cons.full_rows(p.type, st.length_scale) for p in self.loop_pairs]
        self.m_gen = sum(len(r) for r in self.gen_rows)
        self.n_impl = 0 if st.implicit is None else len(st.implicit.equations)
        self.notes: list[Diagnostic] = []

    def system(self, rows):
        st = self.st
        return closure_system(st.kernel, rows, st.p0, st.implicit, self.n)

    # -- 1. assembly
    def guess(self) -> np.ndarray:
        """The coordinates given by ``drive:`` (others 0)."""
        st, m = self.st, self.st.model
        psub = {symbol(k): v for k, v in zip(m.parameters, st.p0, strict=True)}
        guess = np.zeros(self.n)
        for name, expr in m.drive.items():
            if name in self.cindex:
                guess[self.cindex[name]] = float(as_expr(expr).xreplace(psub))
        return guess

    def frozen(self) -> list[str]:
        m = self.st.model
        for v in m.freeze:
            if v not in self.cindex:
                raise CompileError(f"cannot freeze {v!r}: it is the variable of a loop-closing "
                                   "pair", m.location_of(f"freeze.{v}"))
        return list(m.freeze)

    def assemble(self, guess: np.ndarray, free: np.ndarray) -> np.ndarray:
        """Least squares from the guess; when it does not close, homotopy and seeded
        restarts (the variables not given in ``drive:`` sampled over their ranges)."""
        st = self.st
        if not self.full_rows and st.implicit is None:
            return guess
        given = {self.cindex[n] for n in st.model.drive if n in self.cindex}
        sample = np.array([c for c in free if c not in given], dtype=int)
        limits = {self.cindex[v]: b for info in st.pair_infos for v, b in info.limits.items()
                  if v in self.cindex}
        lo, hi = coordinate_box(st.kinds, limits, guess, sample, st.length_scale)
        fn = self.system(self.full_rows)

        def inside(x: np.ndarray) -> bool:
            return all(a - 1e-9 <= x[c] <= b + 1e-9 for c, (a, b) in limits.items())

        held = {self.cindex[n] for n in (st.model.actuated or ()) if self.cindex.get(n) in given}
        found = None
        if held:  # the actuators stay at their drive: values while the loops close
            found = search_assembly(fn, guess, np.array([c for c in free if c not in held]),
                                    scale=self.col_scale, tol=CLOSE_TOL, sample=sample, lo=lo,
                                    hi=hi, acceptable=inside)
        if found is None or found.x is None:
            found = search_assembly(fn, guess, free, scale=self.col_scale, tol=CLOSE_TOL,
                                    sample=sample, lo=lo, hi=hi, acceptable=inside)
        if found.x is None:
            self.assembly_error(found.best, found.starts)
        if found.found_by > 0:
            self.notes.append(Diagnostic(
                f"assembled from seeded restart {found.found_by} of {found.starts - 1} (the "
                "drive: guess alone did not close the loops, or closed them on a degenerate "
                "branch); `linkc modes` lists the assembly modes, expect: {mode: K} pins one",
                st.model.location_of("drive"), "note"))
        return found.x

    def assembly_error(self, x: np.ndarray, starts: int = 1) -> None:
        st = self.st
        f, _, _ = st.kernel.closure(x[None, :st.n_tree], st.p0, self.full_rows, jacobian=False)
        r0 = 0
        worst, which = -1.0, 0
        for li, rows in enumerate(self.full_rows):
            v = float(np.max(np.abs(f[0, r0 : r0 + len(rows)]))) if rows else 0.0
            r0 += len(rows)
            if v > worst:
                worst, which = v, li
        pr = self.loop_pairs[which] if self.loop_pairs else None
        if pr is None or worst < 1e-9:
            raise CompileError("the implicit equations cannot be satisfied near the drive: "
                               "guess", st.model.implicit[0].location)
        raise CompileError(
            f"the linkage cannot be assembled: the loop closed by pair {pr.name!r} does not "
            f"close (best residual {worst * 1.0:.3g} after {starts} starts: least squares "
            "and homotopy from the drive: guess, then seeded restarts); check the "
            "parameters, the markers or the drive: values", pr.location)

    # -- 2. generic configurations
    def samples(self, x0: np.ndarray, free: np.ndarray) -> list[np.ndarray]:
        """Closed configurations moved randomly (seeded) along the constraint manifold."""
        fn = self.system(self.full_rows)
        col_scale = self.col_scale
        rng = np.random.default_rng(SAMPLE_SEED)
        out = []
        _, jac = fn(x0[None])
        a = jac[0][:, free] * col_scale[free]
        _, sv, vt = np.linalg.svd(a) if a.size else (None, np.zeros(0), np.eye(free.size))
        r = int(np.sum(sv > RANK_TOL * (sv[0] if sv.size else 1.0)))
        null = vt[r:].T
        if null.shape[1] == 0:
            return out
        for _ in range(N_SAMPLES):
            d = null @ rng.standard_normal(null.shape[1])
            d /= np.linalg.norm(d)
            for h in (0.3, 0.1, 0.03):
                x = x0.copy()
                x[free] += h * d * col_scale[free]
                res = newton(fn, x[None], free, tol=CLOSE_TOL, max_iter=200, scale=col_scale)
                if res.converged[0]:
                    out.append(res.x[0])
                    break
        return out

    def check_implicit_rank(self, jacs: list[np.ndarray]) -> None:
        st = self.st
        if st.implicit is None:
            return
        r0 = self.m_gen
        for blk in st.model.implicit:
            cols = [self.cindex[v] for v in blk.variables]
            rr = list(range(r0, r0 + len(blk.equations)))
            rk = max(rank(j[np.ix_(rr, cols)]) for j in jacs)
            if rk < len(blk.variables) or len(blk.equations) != len(blk.variables):
                raise CompileError(
                    f"the implicit equations do not determine {', '.join(blk.variables)} "
                    f"({len(blk.equations)} equations, rank {rk} in those variables)",
                    blk.location)
            r0 += len(blk.equations)

    # -- 3. per loop: equations and loop variables
    def choose(self, jacs: list[np.ndarray], free: np.ndarray, frozen: list[str]) -> LoopChoice:
        st = self.st
        loop_rows = self.all_loop_rows(jacs, free)
        impl_rows = list(range(self.m_gen, self.m_gen + self.n_impl))
        impl_cols = [self.cindex[v] for v in (st.implicit.variables if st.implicit else ())]
        if st.model.actuated is not None:
            problem = ActuationProblem(
                st.coordinates, st.n_tree, frozen, st.model.actuated, self.loop_pairs,
                loop_rows, impl_rows, impl_cols, st.model.location_of)
            picks = choose_actuated(problem, jacs)
            self.notes += problem.notes
            self.check_locked(loop_rows)
        else:
            picks = self.choose_columns(jacs, loop_rows, impl_rows, impl_cols, frozen)
        unknown = impl_cols + [c for p in picks for c in p]
        driving = [c for c in st.coordinates[: st.n_tree]
                   if c not in frozen and self.cindex[c] not in unknown]
        loops: list[Loop] = []
        selected: list[tuple[int, ...]] = []
        offset = 0
        for li, pr in enumerate(self.loop_pairs):
            g0 = offset
            offset += len(self.gen_rows[li])
            sel_local = tuple(sorted(r - g0 for r in loop_rows[li]))
            selected.append(sel_local)
            eqs = cons.generated_equations(pr.type)
            loops.append(Loop(
                pair=pr.name, pair_index=st.graph.closing[li], joint_type=pr.type,
                equations_generated=tuple(eqs), selected=sel_local,
                dropped=tuple(i for i in range(len(eqs)) if i not in sel_local),
                redundancy_residual=0.0,
                loop_variables=tuple(st.coordinates[c] for c in picks[li]),
                closing_variables=tuple(pr.variables), location=pr.location,
            ))
        rows = tuple(tuple(self.gen_rows[li][i] for i in sel)
                     for li, sel in enumerate(selected))
        return LoopChoice(loops, rows, np.array(unknown, dtype=int), driving, frozen)

    def all_loop_rows(self, jacs: list[np.ndarray], free: np.ndarray) -> list[list[int]]:
        """Per loop, in definition order, its non-redundant rows (indices into the
        generated Jacobian's rows)."""
        rows_sel: list[int] = list(range(self.m_gen, self.m_gen + self.n_impl))
        out = []
        offset = 0
        for li, pr in enumerate(self.loop_pairs):
            g = list(range(offset, offset + len(self.gen_rows[li])))
            offset += len(g)
            chosen = self.loop_rows(pr, jacs, rows_sel, g, free)
            rows_sel = rows_sel + chosen
            out.append(chosen)
        return out

    def choose_columns(self, jacs: list[np.ndarray], loop_rows: list[list[int]],
                       impl_rows: list[int], impl_cols: list[int],
                       frozen: list[str]) -> list[list[int]]:
        """The compiler's own choice, loop after loop: well-conditioned candidates (the
        user's ``loop_variables`` first)."""
        st = self.st
        rows_sel = list(impl_rows)
        unknown = list(impl_cols)
        driving = [c for c in st.coordinates[: st.n_tree] if c not in frozen]
        picks: list[list[int]] = []
        for li, pr in enumerate(self.loop_pairs):
            chosen_rows = loop_rows[li]
            r_k = len(chosen_rows)
            rows_sel = rows_sel + chosen_rows
            cands = self.candidates(pr, jacs, chosen_rows, driving, frozen)
            picked = pick_columns(jacs, rows_sel, unknown, cands, r_k,
                                  ordered=bool(pr.loop_variables))
            if len(picked) < r_k:
                self.too_few(pr, jacs, rows_sel, unknown, driving, cands, picked, r_k)
            unknown += picked
            for c in picked:
                driving.remove(st.coordinates[c])
            picks.append(picked)
            if not driving and r_k > 0 and not pr.locking:
                raise self.locked(pr, r_k)
        return picks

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

    def loop_rows(self, pr: ResolvedPair, jacs, rows_sel: list[int], g: list[int],
                  cols: np.ndarray) -> list[int]:
        """The loop's non-redundant rows: the rank increment over the earlier loops at the
        sample where it is largest (or the ``enforce_dof`` counts)."""
        ranks = [rank(j[np.ix_(rows_sel + g, cols)]) for j in jacs]
        best = int(np.argmax(ranks))
        if pr.enforce_dof is not None:
            return self.enforced_rows(pr, jacs[best], rows_sel, g, cols)
        return pick_rows(jacs[best], rows_sel, g, cols, ranks[best] - len(rows_sel))

    def enforced_rows(self, pr: ResolvedPair, jac, rows_sel, g, cols) -> list[int]:
        rot, trans = pr.enforce_dof
        jr, jt = joint_types.get(pr.type, pr.location).dof
        want = {"rotation": max(0, rot - jr), "translation": max(0, trans - jt)}
        eqs = cons.generated_equations(pr.type)
        out: list[int] = []
        for group, count in want.items():
            grp = [r for r, e in zip(g, eqs, strict=True) if e.group == group]
            if count > len(grp):
                raise CompileError(
                    f"enforce_dof asks for {count} {group} equations but a {pr.type} pair "
                    f"generates {len(grp)}", pr.locations.get("enforce_dof", pr.location))
            out += pick_rows(jac, rows_sel + out, grp, cols, count)
        return out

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

    def too_few(self, pr: ResolvedPair, jacs, rows_sel: list[int], unknown: list[int],
                driving: list[str], cands: list[int], picked: list[int], r_k: int) -> None:
        names = [self.st.coordinates[c] for c in cands]
        if pr.loop_variables:
            others = [self.cindex[v] for v in driving if self.cindex[v] not in picked]
            more = pick_columns(jacs, rows_sel, unknown + picked, others, r_k - len(picked),
                                ordered=False)
            works = [self.st.coordinates[c] for c in picked + more]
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

    # -- 4. redundancy check
    def check_redundancy(self, choice: LoopChoice, samples: list[np.ndarray], square,
                         free: np.ndarray) -> list[Loop]:
        st = self.st
        rng = np.random.default_rng(REDUNDANCY_SEED)
        unknown = set(choice.unknown.tolist())
        drivers = np.array([i for i in free if i not in unknown], dtype=int)
        worst = np.zeros(len(choice.loops))
        for s in samples:
            x = s.copy()
            if drivers.size:
                x[drivers] += 0.02 * rng.standard_normal(drivers.size) * self.col_scale[drivers]
            res = newton(square, x[None], choice.unknown, tol=CLOSE_TOL, scale=self.col_scale)
            if not res.converged[0]:
                continue
            f, _, _ = st.kernel.closure(res.x[:, : st.n_tree], st.p0, self.gen_rows,
                                        jacobian=False)
            r0 = 0
            for li, lp in enumerate(choice.loops):
                vals = np.abs(f[0, r0 : r0 + len(self.gen_rows[li])])
                r0 += len(self.gen_rows[li])
                if lp.dropped:
                    worst[li] = max(worst[li], float(np.max(vals[list(lp.dropped)])))
        out = []
        for li, lp in enumerate(choice.loops):
            if worst[li] > 1e-7 and self.loop_pairs[li].enforce_dof is None:
                bad = [lp.equations_generated[i].label for i in lp.dropped]
                raise CompileError(
                    f"the equations dropped as redundant for pair {lp.pair!r} ({'; '.join(bad)}) "
                    f"do not vanish when the linkage moves (residual {worst[li]:.3g}): the rank "
                    "decision at the sampled poses was wrong; check the markers or use "
                    "enforce_dof", lp.location)
            out.append(Loop(**{**lp.__dict__, "redundancy_residual": float(worst[li])}))
        return out

    # -- 5. the reference state
    def reference(self, x0: np.ndarray, guess: np.ndarray, square,
                  unknown: np.ndarray) -> tuple[np.ndarray, list[Diagnostic]]:
        """The drivers moved back to their ``drive:`` values by continuation from the
        assembled pose ``x0`` (the assembled pose itself, with a warning, when the way is
        blocked)."""
        m = self.st.model
        target = x0.copy()
        unknown_set = set(unknown.tolist())
        for name in m.drive:
            if name in self.cindex and self.cindex[name] not in unknown_set:
                target[self.cindex[name]] = guess[self.cindex[name]]
        if not np.any(target != x0):
            return x0, []

        def make(s: float):
            return square, x0 + s * (target - x0)

        x_ref, reached, _ = continuation(make, x0, unknown, tol=CLOSE_TOL, scale=self.col_scale)
        if reached >= 1.0:
            return x_ref, []
        return x0, [Diagnostic(
            "the drive: values cannot be reached on the assembly branch "
            f"(stopped at {reached:.0%} of the way); the assembled pose is used",
            m.location_of("drive"), "warning")]


def close_loops(st: KinematicStructure) -> Closure:
    """Assemble ``st``'s linkage and analyse its loops (see the module docstring)."""
    a = _Analysis(st)
    guess = a.guess()
    frozen = a.frozen()
    free = np.array([i for i in range(a.n) if st.coordinates[i] not in frozen], dtype=int)
    x0 = a.assemble(guess, free)
    samples = [x0] + a.samples(x0, free)
    fn_gen = a.system(a.gen_rows)
    jacs = [fn_gen(s[None])[1][0] * a.col_scale for s in samples]
    a.check_implicit_rank(jacs)
    choice = a.choose(jacs, free, frozen)
    square = a.system([list(r) for r in choice.rows])
    choice.loops = a.check_redundancy(choice, samples, square, free)
    x_ref, warnings = a.reference(x0, guess, square, choice.unknown)
    return Closure(choice, State(np.asarray(x_ref, dtype=float), st.p0),
                   tuple(a.notes + warnings))

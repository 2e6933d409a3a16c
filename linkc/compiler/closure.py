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
from linkc.compiler.model import Loop, State
from linkc.compiler.resolved import ResolvedPair
from linkc.compiler.selection import (
    RANK_TOL,
    Incremental,
    greedy_rows,
    pick_loop_columns,
    rank,
)
from linkc.compiler.structure import KinematicStructure
from linkc.errors import CompileError, Diagnostic
from linkc.expr import as_expr, symbol
from linkc.numeric.core import continuation, newton

CLOSE_TOL = 1e-12  # closure tolerance (scaled residual)
N_SAMPLES = 3  # generic configurations besides the assembled one
#: largest closure residual (scaled) of a sample closed by the provisional square system
SAMPLE_CHECK = 1e-8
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


class _FullKernel:
    """The generated residual/Jacobian kernel of every loop's full closure rows at the
    structure's parameters; systems of row subsets select its outputs."""

    def __init__(self, st: KinematicStructure, full_rows: list[list[cons.ClosureRow]]) -> None:
        from linkc.compiler.codegen import Generated, PoseSystem, generate_pose_system

        k = st.kernel
        self.st, self.full_rows = st, full_rows
        sf, bf, pattern = generate_pose_system(k.n_tree, k.steps, k.loops, full_rows,
                                               st.structure)
        m = sum(len(r) for r in full_rows)
        self.kernel = PoseSystem(k.n_tree, m, k.n_links, len(k.loops), Generated(k.n_tree, sf, bf),
                                 Generated(k.n_tree, sf, bf), pattern)
        mats, scalars = k.constants(st.p0)
        self.consts = Generated.bind(mats, scalars)
        self.offsets = np.cumsum([0] + [len(r) for r in full_rows])

    def rows_index(self, rows: list[list[cons.ClosureRow]]) -> np.ndarray:
        return np.array([self.offsets[li] + self.full_rows[li].index(r)
                         for li, loop_rows in enumerate(rows) for r in loop_rows], dtype=int)

    def sparse_system(self, rows: list[list[cons.ClosureRow]]):
        """``(fn, pattern)``: ``fn(x) -> (F, J values)`` of the rows and the implicit
        equations, ``pattern`` (nnz, 2) of (row, coordinate)."""
        idx = self.rows_index(rows)
        where = {int(r): i for i, r in enumerate(idx)}
        keep = [v for v, r in enumerate(self.kernel.pattern[:, 0]) if int(r) in where]
        pattern = [(where[int(self.kernel.pattern[v, 0])], int(self.kernel.pattern[v, 1]))
                   for v in keep]
        st, implicit = self.st, self.st.implicit
        if implicit is not None:
            pattern += [(idx.size + int(i), int(j)) for i, j in implicit.pattern]
        kernel, consts = self.kernel, self.consts

        def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            f, vals = kernel.evaluate_sparse(x, consts)
            f, vals = f[:, idx], vals[:, keep]
            if implicit is not None:
                fi, ji = implicit.fn(x, st.p0)
                ip = implicit.pattern
                f = np.concatenate([f, fi], axis=1)
                vals = np.concatenate([vals, ji[:, ip[:, 0], ip[:, 1]]], axis=1)
            return f, vals

        return fn, np.array(pattern, dtype=np.int64).reshape(-1, 2)

    def system(self, rows: list[list[cons.ClosureRow]]):
        idx = self.rows_index(rows)
        st, n = self.st, len(self.st.coordinates)
        kernel, consts, implicit = self.kernel, self.consts, st.implicit

        def fn(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            f, jac = kernel.evaluate(x, consts=consts)
            f, jac = f[:, idx], jac[:, idx]
            if jac.shape[2] != n:
                pad = np.zeros(jac.shape[:2] + (n,))
                pad[:, :, : jac.shape[2]] = jac
                jac = pad
            if implicit is not None:
                fi, ji = implicit.fn(x, st.p0)
                f = np.concatenate([f, fi], axis=1)
                jac = np.concatenate([jac, ji], axis=1)
            return f, jac

        return fn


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
        self._full: _FullKernel | None = None

    def system(self, rows):
        """``fn(x) -> (F, J)`` of the given rows per loop (each a subset of the loop's full
        rows) and the implicit equations, from one generated kernel of all full rows."""
        if self._full is None:
            self._full = _FullKernel(self.st, self.full_rows)
        return self._full.system(rows)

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
        if not self.full_rows and self.st.implicit is None:
            return guess
        res = newton(self.system(self.full_rows), guess[None], free, tol=CLOSE_TOL,
                     max_iter=200, scale=self.col_scale)
        if not res.converged[0]:
            self.assembly_error(res.x[0])
        return res.x[0]

    def assembly_error(self, x: np.ndarray) -> None:
        st = self.st
        f = self.system(self.full_rows)(x[None])[0]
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
            f"close (residual {worst * 1.0:.3g} after least squares from the drive: guess); "
            "check the parameters, the markers or the drive: values", pr.location)

    def square(self, choice: LoopChoice, free: np.ndarray):
        """``(fn, linear)`` of the chosen square system for batched Newton: the sparse
        system and its block solver for large linkages, else the dense one."""
        from linkc.numeric.blocks import BLOCK_MIN, BlockLinear
        from linkc.numeric.core import DenseLinear

        rows = [list(r) for r in choice.rows]
        unknown = set(choice.unknown.tolist())
        drivers = np.array([i for i in free if i not in unknown], dtype=int)
        if choice.unknown.size <= BLOCK_MIN:
            return self.system(rows), DenseLinear(choice.unknown, drivers, self.col_scale)
        self.system(rows)  # builds the full kernel
        fn, pattern = self._full.sparse_system(rows)
        return fn, BlockLinear(pattern, choice.unknown.size, choice.unknown, drivers,
                               self.col_scale)

    # -- 2. generic configurations
    def drive_samples(self, x0: np.ndarray, free: np.ndarray) -> list[np.ndarray] | None:
        """Closed configurations with the drivers moved randomly (seeded), closed by the
        square system chosen at ``x0``; ``None`` when one of them leaves an equation
        unsatisfied (``x0`` is special: its rank is not the generic one)."""
        try:
            choice = self.choose([self.scaled_jacobian(x0)], free, self.frozen())
        except CompileError:
            return None
        fn, linear = self.square(choice, free)
        drivers = linear.driving
        if drivers.size == 0 or choice.unknown.size == 0:
            return [] if drivers.size == 0 else None
        full = self.system(self.full_rows)
        rng = np.random.default_rng(SAMPLE_SEED)
        gains = linear.gains(fn(x0[None])[1])[0]
        out = []
        for _ in range(N_SAMPLES):
            d = rng.standard_normal(drivers.size)
            d /= np.linalg.norm(d)
            for h in (0.3, 0.1, 0.03):
                step = h * d * self.col_scale[drivers]
                x = x0.copy()
                x[drivers] += step
                x[choice.unknown] -= gains @ step
                res = newton(fn, x[None], choice.unknown, tol=CLOSE_TOL, max_iter=30,
                             max_step=0.5, line_search=0, linear=linear)
                if res.converged[0]:
                    if np.max(np.abs(full(res.x)[0]), initial=0.0) > SAMPLE_CHECK:
                        return None
                    out.append(res.x[0])
                    break
        return out

    def scaled_jacobian(self, x: np.ndarray) -> np.ndarray:
        """The generated rows' Jacobian at ``x``, columns scaled (m, n)."""
        return self.system(self.gen_rows)(x[None])[1][0] * self.col_scale

    def samples(self, x0: np.ndarray, free: np.ndarray) -> list[np.ndarray]:
        """Closed configurations moved randomly (seeded) along the constraint manifold."""
        fast = self.drive_samples(x0, free)
        if fast is not None:
            return fast
        return self.manifold_samples(x0, free)

    def manifold_samples(self, x0: np.ndarray, free: np.ndarray) -> list[np.ndarray]:
        """Closed configurations moved randomly along the null space of the full closure
        Jacobian at ``x0`` and closed by least squares (for special ``x0``)."""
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
        """Per loop, in definition order: its non-redundant rows and its loop variables, by
        exact rank at the sampled configurations (:class:`Incremental`, linear in the
        number of loops)."""
        st = self.st
        states = [Incremental(j, free) for j in jacs]
        unknown = [self.cindex[v] for v in (st.implicit.variables if st.implicit else ())]
        if unknown:
            impl = list(range(self.m_gen, self.m_gen + self.n_impl))
            for state in states:
                state.add_rows(impl)
                state.add_unknowns(impl, unknown)
        driving = [c for c in st.coordinates[: st.n_tree] if c not in frozen]
        loops: list[Loop] = []
        selected: list[tuple[int, ...]] = []
        offset = 0
        for li, pr in enumerate(self.loop_pairs):
            g = list(range(offset, offset + len(self.gen_rows[li])))
            offset += len(g)
            chosen_rows = self.loop_rows(pr, states, g)
            r_k = len(chosen_rows)
            for state in states:
                state.add_rows(chosen_rows)
            cands = self.candidates(pr, jacs, chosen_rows, driving, frozen)
            picked = pick_loop_columns(states, chosen_rows, cands, r_k,
                                       ordered=bool(pr.loop_variables))
            if len(picked) < r_k:
                self.too_few(pr, cands, picked, r_k)
            for state in states:
                state.add_unknowns(chosen_rows, picked)
            unknown += picked
            for c in picked:
                driving.remove(st.coordinates[c])
            sel_local = tuple(sorted(r - g[0] for r in chosen_rows))
            selected.append(sel_local)
            loops.append(self.loop_record(li, pr, sel_local, picked))
            if not driving and r_k > 0 and not pr.locking:
                raise CompileError(
                    f"mobility 0: pair {pr.name!r} locks the linkage (it imposes {r_k} "
                    "independent constraints on the last driving variables); set "
                    "'locking: true' on the pair to allow a locked structure", pr.location)
        rows = tuple(tuple(self.gen_rows[li][i] for i in sel)
                     for li, sel in enumerate(selected))
        return LoopChoice(loops, rows, np.array(unknown, dtype=int), driving, frozen)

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

    def candidates(self, pr: ResolvedPair, jacs, chosen_rows: list[int], driving: list[str],
                   frozen: list[str]) -> list[int]:
        """Loop-variable candidates: the user's ``loop_variables`` (checked), else every
        driving variable that moves the loop's selected rows."""
        cindex = self.cindex
        if pr.loop_variables:
            where = pr.locations.get("loop_variables", pr.location)
            for v in pr.loop_variables:
                if v not in driving:
                    why = ("frozen" if v in frozen else "already a loop variable of an "
                           "earlier loop" if v in cindex else "not a joint variable of a "
                           "tree pair")
                    raise CompileError(f"loop variable {v!r} is not available: {why}", where)
            return [cindex[v] for v in pr.loop_variables]
        cands = [cindex[v] for v in driving
                 if any(np.max(np.abs(j[np.ix_(chosen_rows, [cindex[v]])]), initial=0) > 1e-9
                        for j in jacs)]
        if len(chosen_rows) > len(cands):
            raise CompileError(
                f"negative mobility: pair {pr.name!r} imposes {len(chosen_rows)} independent "
                f"constraints but only {len(cands)} driving variables can move the loop",
                pr.location)
        return cands

    def too_few(self, pr: ResolvedPair, cands: list[int], picked: list[int], r_k: int) -> None:
        if pr.loop_variables:
            raise CompileError(
                f"the loop variables {', '.join(pr.loop_variables)} cannot close the loop "
                f"of pair {pr.name!r}: it needs {r_k} independent ones and only "
                f"{len(picked)} of them move it independently",
                pr.locations.get("loop_variables", pr.location))
        names = [self.st.coordinates[c] for c in cands]
        raise CompileError(
            f"negative mobility: pair {pr.name!r} imposes {r_k} independent constraints "
            f"but the driving variables {', '.join(names)} can satisfy only "
            f"{len(picked)}", pr.location)

    # -- 4. redundancy check
    def check_redundancy(self, choice: LoopChoice, samples: list[np.ndarray],
                         free: np.ndarray) -> list[Loop]:
        rng = np.random.default_rng(REDUNDANCY_SEED)
        unknown = set(choice.unknown.tolist())
        drivers = np.array([i for i in free if i not in unknown], dtype=int)
        worst = np.zeros(len(choice.loops))
        gen = self.system(self.gen_rows)
        fn, linear = self.square(choice, free)
        for s in samples:
            x = s.copy()
            if drivers.size:
                x[drivers] += 0.02 * rng.standard_normal(drivers.size) * self.col_scale[drivers]
            res = newton(fn, x[None], choice.unknown, tol=CLOSE_TOL, max_iter=30,
                         max_step=0.5, line_search=0, linear=linear)
            if not res.converged[0]:
                continue
            f = gen(res.x)[0]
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
    jacs = [a.scaled_jacobian(s) for s in samples]
    a.check_implicit_rank(jacs)
    choice = a.choose(jacs, free, frozen)
    square = a.system([list(r) for r in choice.rows])
    choice.loops = a.check_redundancy(choice, samples, free)
    x_ref, warnings = a.reference(x0, guess, square, choice.unknown)
    return Closure(choice, State(np.asarray(x_ref, dtype=float), st.p0), tuple(warnings))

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

from linkc.compiler import constraints as cons
from linkc.compiler.analysis_kernel import AnalysisKernel
from linkc.compiler.assembly import (
    AssemblySearch,
    coordinate_box,
    into_limits,
    periodic_columns,
    search_assembly,
)
from linkc.compiler.loop_choice import LoopChoice, LoopChooser
from linkc.compiler.model import Loop, State
from linkc.compiler.resolved import ResolvedPair
from linkc.compiler.selection import RANK_TOL, rank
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
class Closure:
    """The result of :func:`close_loops`."""

    choice: LoopChoice
    reference: State
    warnings: tuple[Diagnostic, ...]
    #: the reference state is at the drive: values (False: they could not be reached)
    drive_reached: bool = True


class _Analysis:
    def __init__(self, st: KinematicStructure) -> None:
        self.st = st
        self.n = len(st.coordinates)
        self.cindex = {c: i for i, c in enumerate(st.coordinates)}
        self.col_scale = st.col_scale
        self.loop_pairs: list[ResolvedPair] = st.closing_pairs
        scales = st.loop_scales
        self.gen_rows = [cons.generated_rows(p.type, s) for p, s in zip(self.loop_pairs, scales,
                                                                        strict=True)]
        self.full_rows = [cons.full_rows(p.type, s) for p, s in zip(self.loop_pairs, scales,
                                                                    strict=True)]
        self.m_gen = sum(len(r) for r in self.gen_rows)
        self.n_impl = 0 if st.implicit is None else len(st.implicit.equations)
        self._full: AnalysisKernel | None = None
        self.notes: list[Diagnostic] = []

    def system(self, rows):
        """``fn(x) -> (F, J)`` of the given rows per loop (each a subset of the loop's full
        rows) and the implicit equations, from one generated kernel of all full rows."""
        if self._full is None:
            self._full = AnalysisKernel(self.st, self.full_rows)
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
        """Least squares from the guess; when it does not close, homotopy and seeded
        restarts: first with the variables not given in ``drive:`` sampled over their
        ranges, then (nothing closed: the guesses themselves are off) with every variable
        but the held actuators sampled."""
        st = self.st
        if not self.full_rows and st.implicit is None:
            return guess
        given = {self.cindex[n] for n in st.model.drive if n in self.cindex}
        limits = {self.cindex[v]: b for info in st.pair_infos for v, b in info.limits.items()
                  if v in self.cindex}
        fn = self.system(self.full_rows)

        held = {self.cindex[n] for n in (st.model.actuated or ()) if self.cindex.get(n) in given}
        closing = set(st.graph.closing)
        periodic = periodic_columns([(pr.type, pr.variables) for k, pr in enumerate(st.pairs)
                                     if k not in closing], self.cindex) - held

        def inside(x: np.ndarray) -> bool:  # Newton lands on angles modulo 2 pi
            x = into_limits(x, limits, periodic)
            return all(a - 1e-9 <= x[c] <= b + 1e-9 for c, (a, b) in limits.items())

        def search(unknown: np.ndarray) -> AssemblySearch:
            narrow = np.array([c for c in unknown if c not in given], dtype=int)
            found = None
            for sample in [narrow] + ([unknown] if unknown.size > narrow.size else []):
                lo, hi = coordinate_box(st.kinds, limits, guess, sample, st.length_scale)
                found = search_assembly(fn, guess, unknown, scale=self.col_scale, tol=CLOSE_TOL,
                                        sample=sample, lo=lo, hi=hi, acceptable=inside)
                if found.x is not None:
                    break
            return found

        found = None
        if held:  # the actuators stay at their drive: values while the loops close
            found = search(np.array([c for c in free if c not in held]))
        if found is None or found.x is None:
            found = search(free)
        if found.x is None:
            self.assembly_error(found.best, found.starts)
        if found.found_by > 0:
            self.notes.append(Diagnostic(
                f"assembled from seeded restart {found.found_by} of {found.starts - 1} (the "
                "drive: guess alone did not close the loops, or closed them on a degenerate "
                "branch); `linkc modes` lists the assembly modes, expect: {mode: K} pins one",
                st.model.location_of("drive"), "note"))
        return into_limits(found.x, limits, periodic)

    def assembly_error(self, x: np.ndarray, starts: int = 1) -> None:
        st = self.st
        f = self.system(self.full_rows)(x[None])[0]
        r0 = 0
        worst, which = -1.0, 0
        for li, rows in enumerate(self.full_rows):
            v = float(np.max(np.abs(f[0, r0 : r0 + len(rows)]))) if rows else 0.0
            v = np.inf if np.isnan(v) else v  # a NaN residual is the worst
            r0 += len(rows)
            if v > worst:
                worst, which = v, li
        pr = self.loop_pairs[which] if self.loop_pairs else None
        if (pr is None or worst < 1e-9) and st.model.implicit:
            raise CompileError("the implicit equations cannot be satisfied near the drive: "
                               "guess", st.model.implicit[0].location)
        if pr is None:  # nothing to blame but the numbers
            raise CompileError("the linkage cannot be assembled: the closure equations have "
                               "no finite value at the drive: guess; check the parameters",
                               st.model.location_of("parameters"))
        residual = f"{worst:.3g}" if np.isfinite(worst) else "not a finite number"
        raise CompileError(
            f"the linkage cannot be assembled: the loop closed by pair {pr.name!r} does not "
            f"close (best residual {residual} after {starts} starts: least squares "
            "and homotopy from the drive: guess, then seeded restarts); check the "
            "parameters, the markers or the drive: values", pr.location)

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
            choice = self.choose([self.scaled_jacobian(x0)], free, self.frozen(), [])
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

    def choose(self, jacs: list[np.ndarray], free: np.ndarray, frozen: list[str],
               notes: list[Diagnostic] | None = None) -> LoopChoice:
        """Per loop its non-redundant rows and loop variables (:mod:`loop_choice`); the
        notes it makes are kept unless ``notes`` collects them elsewhere."""
        chooser = LoopChooser(self.st, self.gen_rows, self.notes if notes is None else notes)
        return chooser.choose(jacs, free, frozen)

    # -- 4. redundancy check
    def check_redundancy(self, choice: LoopChoice, samples: list[np.ndarray],
                         free: np.ndarray) -> list[Loop]:
        rng = np.random.default_rng(REDUNDANCY_SEED)
        unknown = set(choice.unknown.tolist())
        drivers = np.array([i for i in free if i not in unknown], dtype=int)
        worst = np.zeros(len(choice.loops))
        checked = False  # no sample re-closed: the dropped equations were never evaluated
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
            checked = True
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
            residual = float(worst[li]) if checked else None
            out.append(Loop(**{**lp.__dict__, "redundancy_residual": residual}))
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
    return Closure(choice, State(np.asarray(x_ref, dtype=float), st.p0),
                   tuple(a.notes + warnings), drive_reached=not warnings)

"""Resolved linkages: the loop-closure equations solved in closed form (manual 2.4.2).

For each loop of a compiled :class:`~linkc.compiler.model.Linkage` the closure ``E = J(q_c)``
(``E = inv(T_c_lower M_lower) T_c_upper M_upper``, ``J`` the closing pair's joint transform)
is written as a chain of per-step transforms; Paul's premultiplied levels of it give the
equations free of the closing pair's own variables, which together with the loop's
non-redundant equations go to :func:`~linkc.symbolic.pattern_solve.pattern_solve` (unknowns:
the loop variables; knowns: drivers, parameters, earlier loops' variables). Every branch is
verified on random driver values against all generated closure equations (and the flipped-axis
check); failing branches are reported and never offered. The valid branches then act as
explicit derived variables (``$DerivedParametersA``): :meth:`ClosedFormLinkage.solve` evaluates
whole motions at once, vectorised over frames, with no Newton iteration.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from linkc.compiler.transforms import rigid_inverse as _inv
from linkc.errors import Location, SolveError, UsageError
from linkc.expr import as_expr

from .codegen import Program
from .ik import IKSolution, clean_numbers, starting_equations
from .normal_form import detect_angles
from .pattern_solve import Branch, Condition, PatternSolution, pattern_solve
from .templates import Template

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage, State
    from linkc.numeric.pose import Pose

TWO_PI = 2.0 * math.pi
RESIDUAL_TOL = 1e-9


def wrap_angles(q: np.ndarray) -> np.ndarray:
    """Angles (radians) into (-pi, pi], elementwise; NaN stays NaN."""
    return q - TWO_PI * np.ceil((q - math.pi) / TWO_PI)


@dataclass
class BranchCheck:
    """Numeric verification of one loop branch on random driver values."""

    samples: int
    real: int
    failures: int
    max_residual: float

    @property
    def valid(self) -> bool:
        return self.real > 0 and self.failures == 0

    @property
    def reason(self) -> str | None:
        if self.failures:
            return (f"does not close the loop at {self.failures} of {self.real} real samples "
                    f"(largest residual {self.max_residual:.3g}): a spurious root")
        if not self.real:
            return f"not real at any of {self.samples} sampled driver values"
        return None


@dataclass(eq=False)
class LoopClosedForm:
    """The closed form of one loop: the pattern solution, its branches and their checks."""

    loop: int
    pair: str
    unknowns: tuple[str, ...]
    location: Location
    solution: PatternSolution | None = None
    checks: list[BranchCheck] = field(default_factory=list)
    reference: int | None = None  # index into ``branches`` of the model's assembly mode
    reason: str | None = None  # why there is no closed form
    elapsed: float = 0.0
    angles: tuple[bool, ...] = ()

    @property
    def solved(self) -> bool:
        return self.solution is not None and self.solution.solved and bool(self.valid)

    @cached_property
    def branches(self) -> list[Branch]:
        return self.solution.branches if self.solution is not None else []

    @property
    def valid(self) -> list[int]:
        """Indices of the verified branches (those a linkage may be resolved on)."""
        return [b for b, c in enumerate(self.checks) if c.valid]

    @cached_property
    def ik(self) -> IKSolution:
        """The solution wrapped for :mod:`linkc.symbolic.codegen` (no target matrix)."""
        assert self.solution is not None
        syms = tuple(sp.Symbol(n, real=True) for n in self.unknowns)
        angles = tuple(s for s, a in zip(syms, self.angles, strict=True) if a)
        return IKSolution(syms, self.solution.steps, dict(self.solution.unsolved),
                          self.elapsed, (), sp.eye(4), pattern=self.solution, angles=angles)

    @cached_property
    def program(self) -> Program:
        return self.ik.program

    @cached_property
    def function(self):
        """``f(*inputs) -> list per branch of lists per unknown`` (numpy, lambdified once)."""
        return lambdify_program(self.program)


def lambdify_program(program: Program):
    """The straight-line program as one numpy function of its inputs (``sympy.lambdify``
    on our own expression trees, with the program's assignments as the CSE)."""
    outputs = [[sp.Float("nan") if s is sp.nan else s for s in row] for row in program.outputs]

    def cse(_exprs):
        return list(program.assignments), outputs

    return sp.lambdify(list(program.inputs), outputs, modules="numpy", cse=cse)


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


def loop_equations(linkage: Linkage, loop: int, deadline: float | None = None) -> list[sp.Expr]:
    """Equations (each ``= 0``) of loop ``loop`` free of the closing pair's own variables:
    the non-redundant closure equations, then those of Paul's levels of ``chain = J(q_c)``."""
    from linkc.compiler.joints import JOINT_MOTIONS, symbolic_joint

    lp = linkage.loops[loop]
    closing = [sp.Symbol(f"_closing{i}", real=True)
               for i in range(len(JOINT_MOTIONS[lp.joint_type]))]
    target = symbolic_joint(lp.joint_type, closing)
    chain = loop_chain(linkage, loop)
    out = [clean_numbers(e) for e in linkage.symbolic.equations(loop)]
    seen = {sp.expand(e) for e in out}
    for level in starting_equations(chain, target, deadline=deadline):
        for eq in level.equations:
            if eq.free_symbols & set(closing):
                continue
            key = sp.expand(eq)
            if key in seen or -key in seen:
                continue
            seen.add(key)
            out.append(eq)
    return out


def solve_loop(
    linkage: Linkage,
    loop: int,
    known: Sequence[str],
    *,
    templates: Sequence[Template] | None = None,
    use_base_templates: bool = True,
    excluded: Sequence[str] = (),
    timeout: float = 60.0,
) -> LoopClosedForm:
    """Closed form of one loop's variables given the ``known`` names (drivers, parameters,
    earlier loops' variables). Not verified yet (see :class:`ClosedFormLinkage`)."""
    from linkc.expr import symbol

    lp = linkage.loops[loop]
    kinds = {n: linkage.coordinate_kinds[linkage.index[n]] for n in lp.loop_variables}
    out = LoopClosedForm(loop, lp.pair, tuple(lp.loop_variables), lp.location,
                         angles=tuple(kinds[n] == "R" for n in lp.loop_variables))
    start = time.monotonic()
    equations = loop_equations(linkage, loop, start + timeout)
    allowed = {symbol(n) for n in (*known, *lp.loop_variables)}
    usable = [e for e in equations if e.free_symbols <= allowed]
    foreign = sorted({s.name for e in equations for s in e.free_symbols} - {s.name for s in allowed}
                     - {f"_closing{i}" for i in range(6)})
    unknowns = [symbol(n) for n in lp.loop_variables]
    angles = tuple(sorted({*detect_angles(usable), *(u for u in unknowns if kinds[u.name] == "R")},
                          key=lambda s: s.name))
    remaining = max(0.0, timeout - (time.monotonic() - start))
    solution = pattern_solve(usable, unknowns, templates=templates,
                             use_base_templates=use_base_templates, excluded=excluded,
                             timeout=remaining, angles=angles)
    out.elapsed = time.monotonic() - start
    out.solution = solution
    if solution.unsolved:
        names = ", ".join(u.name for u in solution.unsolved)
        why = next(iter(solution.unsolved.values()))
        extra = (f" (equations with {', '.join(foreign)} were left out: not known here)"
                 if foreign else "")
        out.reason = f"{names} not solved in closed form: {why}{extra}"
    return out


class ClosedFormLinkage:
    """A compiled linkage resolved in closed form: every loop's variables are explicit
    functions of the drivers and parameters, one function per branch.

    ``branches`` lists the combined branches (one verified branch per loop, loop 0 varying
    slowest); ``reference_branch`` is the one matching the model's reference (assembled)
    state. ``available`` is False (with ``reason``) when some loop has no verified closed
    form, or the model has implicit equations: callers then fall back to the numeric solve.
    """

    def __init__(
        self,
        linkage: Linkage,
        *,
        templates: Sequence[Template] | None = None,
        use_base_templates: bool = True,
        excluded: Sequence[str] = (),
        timeout: float = 60.0,
        samples: int = 200,
        seed: int = 0,
    ) -> None:
        self.linkage = linkage
        self.loops: list[LoopClosedForm] = []
        self.reason: str | None = None
        self.elapsed = 0.0
        start = time.monotonic()
        if linkage.implicit is not None:
            self.reason = ("the model has implicit derived parameters (implicit:), which are "
                           "solved numerically")
        known = [*linkage.parameter_names, *linkage.derived, *linkage.driving_variables]
        for k, lp in enumerate(linkage.loops):
            remaining = timeout - (time.monotonic() - start)
            failed = any(not (c.solution and c.solution.solved) for c in self.loops)
            if remaining <= 0 or failed:
                why = (f"not attempted: the time budget of {timeout:g} s was spent"
                       if remaining <= 0 else "not attempted: an earlier loop has no closed form")
                self.loops.append(LoopClosedForm(k, lp.pair, tuple(lp.loop_variables),
                                                 lp.location, reason=why))
                continue
            cf = solve_loop(linkage, k, known, templates=templates,
                            use_base_templates=use_base_templates, excluded=excluded,
                            timeout=remaining)
            self.loops.append(cf)
            known += list(cf.unknowns)
        for cf in self.loops:
            if cf.solution is not None and cf.solution.solved:
                self._verify(cf, samples, seed)
                if not cf.valid:
                    cf.reason = "no branch closes the loop: " + "; ".join(
                        f"branch {b}: {c.reason}" for b, c in enumerate(cf.checks))
                else:
                    self._mark_reference(cf)
            if cf.reason and self.reason is None:
                self.reason = f"loop closed by pair {cf.pair!r}: {cf.reason}"
        self.elapsed = time.monotonic() - start

    # ----------------------------------------------------------------- structure
    @property
    def available(self) -> bool:
        return self.reason is None and all(cf.solved for cf in self.loops)

    @cached_property
    def branches(self) -> list[tuple[int, ...]]:
        """Combined branches: per loop the index into that loop's ``branches``."""
        if not self.available:
            return []
        return list(itertools.product(*(cf.valid for cf in self.loops)))

    @property
    def reference_branch(self) -> int | None:
        if not self.available or any(cf.reference is None for cf in self.loops):
            return None
        return self.branches.index(tuple(cf.reference for cf in self.loops))

    # ----------------------------------------------------------------- evaluation
    def _inputs(self, cf: LoopClosedForm, x: np.ndarray, values: Mapping[str, float]) -> list:
        index = self.linkage.index
        out = []
        for sym in cf.program.inputs:
            if sym.name in index and sym.name not in values:
                out.append(x[:, index[sym.name]])
            elif sym.name in values:
                out.append(values[sym.name])
            else:
                raise SolveError(f"no value for {sym.name} in the closed form of loop "
                                 f"{cf.pair!r}", cf.location)
        return out

    def _evaluate_loop(self, cf: LoopClosedForm, x: np.ndarray, values: Mapping[str, float],
                       branch: int) -> np.ndarray:
        """Loop ``cf``'s variables (N, k) on ``branch`` (an index into ``cf.branches``)."""
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            rows = cf.function(*self._inputs(cf, x, values))
        n = x.shape[0]
        out = np.empty((n, len(cf.unknowns)))
        for k, value in enumerate(rows[branch]):
            out[:, k] = np.broadcast_to(np.asarray(value, dtype=float), (n,))
        for k, is_angle in enumerate(cf.angles):
            if is_angle:
                out[:, k] = wrap_angles(out[:, k])
        out[np.isnan(out).any(axis=1)] = np.nan
        return out

    def _constants(self, p: np.ndarray) -> dict[str, float]:
        """Simple and derived parameter values at ``p``."""
        from linkc.expr import symbol

        values = dict(zip(self.linkage.parameter_names, map(float, p), strict=True))
        subs = {symbol(k): v for k, v in values.items()}
        for name, expr in self.linkage.derived.items():
            v = float(as_expr(expr).xreplace(subs))
            values[name] = v
            subs[symbol(name)] = v
        return values

    def solve(
        self,
        drivers: Mapping[str, Any] | None = None,
        *,
        branch: int | None = None,
        parameters: Mapping[str, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates ``x`` (N, n) and parameters ``p`` (P,) for driver values (scalars or
        (N,) arrays, radians / model lengths; others keep their reference values) on
        combined ``branch`` (default: the reference branch). Rows where the branch is not
        real are NaN. Vectorised over N; no Newton iteration."""
        from linkc.numeric.pose import check_values, parameter_vector

        lk = self.linkage
        if not self.available:
            raise SolveError(f"{lk.name} has no closed form: {self.reason}", Location(lk.path))
        chosen = self._branch(branch)
        drivers = dict(drivers or {})
        check_values(lk, drivers)
        p = parameter_vector(lk, parameters or {})
        arrays = {k: np.asarray(v, dtype=float) for k, v in drivers.items()}
        n = max([a.shape[0] for a in arrays.values() if a.ndim] or [1])
        x = np.repeat(lk.reference.x[None], n, axis=0)
        for name, a in arrays.items():
            x[:, lk.index[name]] = a
        values = self._constants(p)
        for cf, b in zip(self.loops, chosen, strict=True):
            cols = [lk.index[v] for v in cf.unknowns]
            x[:, cols] = self._evaluate_loop(cf, x, values, b)
        return x, p

    def _branch(self, branch: int | None) -> tuple[int, ...]:
        if branch is None:
            branch = self.reference_branch if self.reference_branch is not None else 0
        if not 0 <= branch < len(self.branches):
            raise UsageError(f"--branch {branch} is out of range: {self.linkage.name} has "
                             f"{len(self.branches)} closed-form branches (0..."
                             f"{len(self.branches) - 1})")
        return self.branches[branch]

    def pose(self, values: Mapping[str, float] | None = None, *, branch: int | None = None,
             parameters: Mapping[str, float] | None = None, strict: bool = False) -> Pose:
        """One :class:`~linkc.numeric.pose.Pose` from the closed form (no Newton)."""
        from linkc.compiler.model import State
        from linkc.numeric.pose import finish_pose

        x, p = self.solve(values, branch=branch, parameters=parameters)
        if np.isnan(x[0]).any():
            raise SolveError(self._not_real_message(x[0], p, branch), self._failing_location(x[0]))
        return finish_pose(self.linkage, State(x[0], p), strict=strict)

    def _failing_location(self, x: np.ndarray) -> Location:
        for cf in self.loops:
            if np.isnan(x[[self.linkage.index[v] for v in cf.unknowns]]).any():
                return cf.location
        return Location(self.linkage.path)

    def _not_real_message(self, x: np.ndarray, p: np.ndarray, branch: int | None) -> str:
        from linkc.numeric.pose import describe_values

        k = self.reference_branch if branch is None else branch
        for cf in self.loops:
            if np.isnan(x[[self.linkage.index[v] for v in cf.unknowns]]).any():
                return (f"the loop closed by pair {cf.pair!r} cannot close at "
                        f"{describe_values(self.linkage, x)} on closed-form branch {k}: "
                        "a real-solution condition of its closed form fails there "
                        "(out of reach)")
        return "the closed form is not real here"

    def link_transforms(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``T_ground_link`` (N, L, 4, 4) of the states ``x`` (N, n)."""
        t, _ = self.linkage.kernel.forward(x[:, : self.linkage.n_tree], p)
        return t

    def residuals(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Max closure error (N,) of every generated equation at the states ``x``."""
        return self.linkage.residual_batch(x, p)

    # ----------------------------------------------------------------- verification
    def _sample_drivers(self, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        lk = self.linkage
        limits: dict[str, tuple[float, float]] = {}
        for pair in lk.pairs:
            limits.update(pair.limits)
        out = {}
        for name in lk.driving_variables:
            i = lk.index[name]
            ref = float(lk.reference.x[i])
            if name in limits:
                lo, hi = limits[name]
            elif lk.coordinate_kinds[i] == "R":
                lo, hi = -math.pi, math.pi
            else:
                lo, hi = ref - 0.5 * lk.length_scale, ref + 0.5 * lk.length_scale
            out[name] = rng.uniform(lo, hi, n)
        return out

    def _verify(self, cf: LoopClosedForm, samples: int, seed: int) -> None:
        """Check every branch of loop ``cf`` on random drivers (earlier loops on their
        reference branches, else their first valid one)."""
        from linkc.compiler.constraints import generated_rows, spurious

        lk = self.linkage
        rng = np.random.default_rng(seed + cf.loop)
        n = max(1, samples)
        x = np.repeat(lk.reference.x[None], n, axis=0)
        for name, a in self._sample_drivers(n, rng).items():
            x[:, lk.index[name]] = a
        p = lk.reference.p
        values = self._constants(p)
        for prev in self.loops[: cf.loop]:
            if not prev.valid:
                cf.checks = [BranchCheck(n, 0, 0, 0.0) for _ in cf.branches]
                return
            b = prev.reference if prev.reference is not None else prev.valid[0]
            x[:, [lk.index[v] for v in prev.unknowns]] = self._evaluate_loop(prev, x, values, b)
        rows = generated_rows(cf_joint := lk.loops[cf.loop].joint_type, lk.length_scale)
        ii = np.array([r.i for r in rows], dtype=int)
        jj = np.array([r.j for r in rows], dtype=int)
        scale = np.array([r.scale for r in rows])
        target = np.array([r.target for r in rows])
        cols = [lk.index[v] for v in cf.unknowns]
        checks = []
        for b in range(len(cf.branches)):
            trial = x.copy()
            trial[:, cols] = self._evaluate_loop(cf, x, values, b)
            ok = ~np.isnan(trial).any(axis=1)
            if not ok.any():
                checks.append(BranchCheck(n, 0, 0, 0.0))
                continue
            e = lk.kernel.relative_poses(trial[ok, : lk.n_tree], p)[cf.loop]
            res = np.abs((e[:, ii, jj] - target) * scale).max(axis=1) if len(rows) else \
                np.zeros(int(ok.sum()))
            bad = (res > RESIDUAL_TOL) | spurious(cf_joint, e)
            checks.append(BranchCheck(n, int(ok.sum()), int(bad.sum()), float(res.max())))
        cf.checks = checks

    def _mark_reference(self, cf: LoopClosedForm) -> None:
        """The valid branch reproducing the reference state's loop variables (mod 2 pi)."""
        lk = self.linkage
        x = lk.reference.x[None].copy()
        values = self._constants(lk.reference.p)
        for prev in self.loops[: cf.loop]:
            if prev.reference is not None:
                x[:, [lk.index[v] for v in prev.unknowns]] = self._evaluate_loop(
                    prev, x, values, prev.reference)
        ref = lk.reference.x[[lk.index[v] for v in cf.unknowns]]
        best, best_err = None, 1e-6
        for b in cf.valid:
            got = self._evaluate_loop(cf, x, values, b)[0]
            diff = got - ref
            for k, is_angle in enumerate(cf.angles):
                if is_angle:
                    diff[k] = wrap_angles(diff[k])
            err = float(np.max(np.abs(diff))) if diff.size else 0.0
            if np.isfinite(err) and err < best_err:
                best, best_err = b, err
        cf.reference = best

    # ----------------------------------------------------------------- reporting
    def document(self) -> dict[str, Any]:
        """JSON-ready summary (top-level ``closed_form`` of ``linkc compile --closed-form``)."""
        return {
            "available": self.available,
            "fallback": None if self.available else "numeric",
            "reason": self.reason,
            "branches": [{"index": k, "loop_branches": list(c)}
                         for k, c in enumerate(self.branches)],
            "reference_branch": self.reference_branch,
            "elapsed": round(self.elapsed, 3),
        }

    def loop_document(self, k: int) -> dict[str, Any]:
        """JSON-ready closed form of loop ``k`` (``loops[k].closed_form``)."""
        from .printing import branch_listing, branch_text

        cf = self.loops[k]
        doc: dict[str, Any] = {"solved": cf.solved, "unknowns": list(cf.unknowns),
                               "reason": cf.reason}
        if cf.solution is not None:
            doc["steps"] = [{"template": s.template, "unknowns": [u.name for u in s.unknowns],
                             "branches": len(s.branches)} for s in cf.solution.steps]
        branches = []
        for b, br in enumerate(cf.branches):
            check = cf.checks[b] if b < len(cf.checks) else None
            branches.append({
                "index": b,
                "valid": bool(check and check.valid),
                "reference": cf.reference == b,
                "values": branch_text(br.values),
                "listing": branch_listing(br.values),
                "templates": list(br.templates),
                "conditions": [condition_text(c) for c in br.conditions],
                "verification": None if check is None else {
                    "samples": check.samples, "real": check.real,
                    "failures": check.failures, "max_residual": check.max_residual},
                "rejected": None if check is None else check.reason if not check.valid else None,
            })
        doc["branches"] = branches
        return doc


def condition_text(c: Condition) -> str:
    """``"expr >= 0"`` / ``"expr != 0"`` in linkc syntax."""
    from .printing import condition_text as text

    return text(c.kind, c.expr)


def resolve_closed_form(linkage: Linkage, **options: Any) -> ClosedFormLinkage:
    """:class:`ClosedFormLinkage` of ``linkage`` (options as its constructor)."""
    return ClosedFormLinkage(linkage, **options)


def state_rows(x: np.ndarray, p: np.ndarray) -> list[State]:
    """States of the rows of ``x`` (N, n) at parameters ``p``."""
    from linkc.compiler.model import State

    return [State(row, p) for row in x]


def closed_form_motion(cf: ClosedFormLinkage, spec: Any, *, branch: int | None = None,
                       allow_partial: bool = False):
    """A :class:`linkc.numeric.motion.Motion` of ``spec`` evaluated in closed form on
    ``branch`` (all frames at once). A frame where the branch is not real stops the motion:
    :class:`SolveError` naming it, or (``allow_partial``) the frames before it, with a warning."""
    from linkc.errors import Diagnostic
    from linkc.numeric.motion import Motion, describe_drivers, driver_frames

    lk = cf.linkage
    drivers, _ = driver_frames(lk, spec)
    x, p = cf.solve({n: drivers[:, k] for k, n in enumerate(lk.driving_variables)},
                    branch=branch)
    bad = np.nonzero(np.isnan(x).any(axis=1))[0]
    count = int(bad[0]) if bad.size else x.shape[0]
    warnings: list[Diagnostic] = []
    if bad.size:
        k = cf.reference_branch if branch is None else branch
        message = (f"frame {count} cannot close on closed-form branch {k} at "
                   f"{describe_drivers(lk, drivers[count])}: out of reach")
        where = cf._failing_location(x[count])
        if not allow_partial or count == 0:
            raise SolveError(message, where)
        warnings.append(Diagnostic(f"{message}; writing the {count} frames before it "
                                   "(--allow-partial)", where, "warning"))
    n = drivers.shape[0]
    times = np.linspace(0.0, spec.cycle_time, n)[:count] if n > 1 else np.zeros(1)
    return Motion(lk, spec, x[:count].copy(), p, drivers[:count].copy(), times,
                  not bad.size, tuple(warnings))

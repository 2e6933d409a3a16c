"""Inverse kinematics of open chains in closed form (manual 6.2, GenerateInvKinEquations).

``chain`` is the list of per-pair 4x4 transforms ``A1..An`` from the base frame to the end
frame (``A1 @ ... @ An = T_base_end``), entries in joint variables and parameters. The target
``T_base_end`` defaults to the symbols ``x1 x2 x3 y1 y2 y3 z1 z2 z3 O1 O2 O3`` (columns: x, y,
z axes and origin, as the manual's ``$x1..$O3``).

Two solvers, both deterministic (work is bounded by counts, never by time): the manual's
template solver on Paul's equations (:mod:`linkc.symbolic.pattern_solve`) and, for serial
arms, subproblem decomposition by structure (:mod:`linkc.symbolic.arm_ik`). ``method="auto"``
tries the templates first, as the manual does, and decomposes the arm when they leave
unknowns unsolved.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import sympy as sp

from linkc.errors import SolveError
from linkc.expr import as_expr

from .ik_summary import METHODS, relative_error
from .normal_form import (
    PolyEquation,
    detect_angles,
    polynomial_equation,
    to_polynomial_symbols,
)
from .pattern_solve import (
    DEFAULT_BUDGET,
    Branch,
    Condition,
    PatternSolution,
    Step,
    pattern_solve,
)
from .program import (
    Program,
    build_program,
    compile_program,
    evaluate_program,
    straight_line,
    target_index,
)
from .templates import Template

TARGET_NAMES = ("x1", "x2", "x3", "y1", "y2", "y3", "z1", "z2", "z3", "O1", "O2", "O3")


def clean_numbers(expr):
    """``expr`` (expression or matrix) with integral floats (``1.0*q``) made integers, so that
    the normal form sees integer multiples of angles."""
    if isinstance(expr, sp.MatrixBase):
        return sp.Matrix(expr).applyfunc(clean_numbers)
    expr = as_expr(expr)
    floats = {f: sp.Integer(int(f)) for f in expr.atoms(sp.Float) if float(f).is_integer()}
    return expr.xreplace(floats) if floats else expr


def target_names(taken: Iterable[str] = ()) -> tuple[str, ...]:
    """The target entries' names: :data:`TARGET_NAMES`, or, when a model's own names
    (``taken``) include one of them (a parameter ``z2``, a slide ``x1``), the first of
    ``Tx1..TO3``, ``T_x1..T_O3``, ``T__x1..`` that clashes with none."""
    taken = set(taken)
    prefix = ""
    while any(prefix + n in taken for n in TARGET_NAMES):
        prefix = "T" + "_" * len(prefix)
    return tuple(prefix + n for n in TARGET_NAMES)


def target_matrix(names: Sequence[str] = TARGET_NAMES) -> sp.Matrix:
    """The symbolic target ``[[x1, y1, z1, O1], [x2, y2, z2, O2], [x3, y3, z3, O3], [0,0,0,1]]``
    (entries named ``names``, in the order of :data:`TARGET_NAMES`)."""
    x1, x2, x3, y1, y2, y3, z1, z2, z3, o1, o2, o3 = (sp.Symbol(n, real=True) for n in names)
    return sp.Matrix([[x1, y1, z1, o1], [x2, y2, z2, o2], [x3, y3, z3, o3], [0, 0, 0, 1]])


def rigid_inverse(m: sp.Matrix) -> sp.Matrix:
    """Inverse of a homogeneous rigid transform: ``[R^T, -R^T p]``."""
    rot = m[:3, :3].T
    pos = -rot * m[:3, 3]
    out = sp.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = pos
    return out


@dataclass(frozen=True, eq=False)
class EquationSet:
    """The equations of one Paul level ``k``: ``inv(A_k)..inv(A_1) target = A_{k+1}..A_n``.

    ``equations`` are ``lhs - rhs`` (each ``= 0``) in trig form, ``entries`` their (row, col)
    and ``polynomials`` the same equations as :class:`PolyEquation` (for the solver).
    """

    level: int
    equations: tuple[sp.Expr, ...]
    entries: tuple[tuple[int, int], ...]
    polynomials: tuple[PolyEquation, ...]


def _chain_angles(chain: Sequence[sp.Matrix], target: sp.Matrix) -> tuple[sp.Symbol, ...]:
    return detect_angles([*(e for m in chain for e in m), *target])


def starting_equations(
    chain: Sequence[sp.Matrix],
    target: sp.Matrix | None = None,
    *,
    paul: bool = True,
    position_only: bool = False,
    lengths: Sequence[sp.Symbol] = (),
    deadline: float | None = None,
) -> list[EquationSet]:
    """Starting equations of the IK problem, level 0 and (``paul``) the premultiplied levels.

    Identically true equations are dropped. ``position_only`` keeps only the origin column
    (for loop closures where the end orientation is free). ``lengths``: unknown lengths.
    ``deadline`` is accepted for old callers and ignored (every level is built: no
    wall-clock budget).
    """
    del deadline
    target = target_matrix() if target is None else sp.Matrix(target)
    chain = [sp.Matrix(m) for m in chain]
    angles = _chain_angles(chain, target)
    poly = [to_polynomial_symbols(m, angles).applyfunc(sp.expand) for m in chain]
    n = len(poly)
    suffix = [sp.eye(4)] * (n + 1)
    for k in range(n - 1, -1, -1):
        suffix[k] = (poly[k] * suffix[k + 1]).applyfunc(sp.expand)
    left = to_polynomial_symbols(target, angles)
    cols = (3,) if position_only else (0, 1, 2, 3)
    levels = range(n) if paul else range(1)
    out: list[EquationSet] = []
    for k in levels:
        if k > 0:
            left = (rigid_inverse(poly[k - 1]) * left).applyfunc(sp.expand)
        eqs, entries, polys = [], [], []
        for i in range(3):
            for j in cols:
                diff = sp.expand(left[i, j] - suffix[k][i, j])
                if diff == 0:
                    continue
                pe = polynomial_equation(diff, angles, lengths)
                if pe.is_zero:
                    continue
                eqs.append(pe.as_expr())
                entries.append((i, j))
                polys.append(pe)
        out.append(EquationSet(k, tuple(eqs), tuple(entries), tuple(polys)))
    return out


@dataclass
class Verification:
    """Numeric check of every branch on random reachable targets."""

    samples: int
    real: list[int]
    max_error: list[float]
    failures: list[int]
    generating_found: int
    tolerance: float
    #: sampled targets reproduced by at least one branch
    covered: int = 0

    @property
    def ok(self) -> bool:
        return not any(self.failures) and self.generating_found == self.samples

    @property
    def selective(self) -> bool:
        """No branch reproduces every sampled target, but each target is reproduced by
        one of them (and its generating values are among the branches): the target has
        more constraints than the chain has unknowns, and the target selects the branch."""
        return bool(any(self.failures)) and self.covered == self.samples == \
            self.generating_found

    def failing_branches(self) -> list[int]:
        return [b for b, f in enumerate(self.failures) if f]


@dataclass(eq=False)
class IKSolution:
    """Closed-form IK: ordered unknowns, steps (named intermediates, template or subproblem
    steps), branches (with templates and conditions), unsolved unknowns with reasons.

    ``parameters``: numbers for every other symbol of the chain (defaults of the inputs);
    ``free``: joint variables kept as inputs (IKFast's free joints; verification samples
    them); ``structure``: how the solution was found (``{"method": "templates", ...}`` or
    the subproblem structure, :class:`linkc.symbolic.arm_ik.ArmStructure`); ``elapsed`` is
    kept for old callers and is 0 (no wall-clock measurement in the solver).
    """

    unknowns: tuple[sp.Symbol, ...]
    steps: list[Step]
    unsolved: dict[sp.Symbol, str]
    elapsed: float
    chain: tuple[sp.Matrix, ...]
    target: sp.Matrix
    parameters: dict[str, float] = field(default_factory=dict)
    position_only: bool = False
    pattern: PatternSolution | None = None
    verification: Verification | None = None
    angles: tuple[sp.Symbol, ...] | None = None
    structure: dict | None = None
    free: tuple[str, ...] = ()

    @cached_property
    def angle_unknowns(self) -> tuple[bool, ...]:
        """Per unknown: True for an angle (wrapped into (-pi, pi] on output)."""
        found = set(self.angles) if self.angles is not None else set(
            _chain_angles(self.chain, self.target))
        return tuple(u in found for u in self.unknowns)

    @cached_property
    def branches(self) -> list[Branch]:
        return self.pattern.branches if self.pattern else []

    @cached_property
    def program(self) -> Program:
        """The straight-line program of every branch, without the assignments no output
        needs (the cos/sin of the last angles, unused vector components)."""
        return live_program(build_program(self))

    def _inputs(self, parameters: Mapping[str, object] | None) -> dict[str, object]:
        values: dict[str, object] = dict(self.parameters)
        values.update(parameters or {})
        missing = [s.name for s in self.program.inputs if s.name not in values]
        if missing:
            raise SolveError(f"values needed for {', '.join(missing)}")
        return values

    def evaluate(
        self, T: np.ndarray | None = None, parameters: Mapping[str, object] | None = None
    ) -> np.ndarray:
        """Joint values (N, branches, dof) for targets ``T`` (N, 4, 4) or (4, 4); NaN where a
        branch is not real. ``parameters`` override the solution's parameter values."""
        if self.unsolved:
            raise SolveError("the solution is incomplete: unsolved "
                             + ", ".join(u.name for u in self.unsolved))
        compiled = self.compiled_program
        if compiled is None:
            return evaluate_program(self.program, T, self._inputs(parameters))
        return compiled.evaluate(T, self._inputs(parameters))

    @cached_property
    def compiled_program(self):
        """:attr:`program` as generated code (the same numbers; no sympy needed to run it),
        None when it cannot be written."""
        return compile_program(self.program)

    @cached_property
    def compiled_forward(self):
        """:meth:`forward` as generated code (the same numbers), None when it cannot be
        written."""
        from linkc.numeric.straight_line import CompiledForward

        free, repl, reduced = self._fk_program
        code = straight_line(free, repl, reduced)
        return None if code is None else CompiledForward(code, tuple(s.name for s in free))

    @cached_property
    def _fk_program(self) -> tuple[tuple[sp.Symbol, ...], list, list[sp.Expr]]:
        total = sp.eye(4)
        for m in self.chain:
            total = total * m
        repl, reduced = sp.cse(list(total[:3, :]), symbols=sp.numbered_symbols("_f", real=True))
        free: set[sp.Symbol] = set()
        for e in total[:3, :]:
            free |= e.free_symbols
        return tuple(sorted(free, key=lambda s: s.name)), repl, reduced

    def forward(self, values: Mapping[str, object]) -> np.ndarray:
        """Forward kinematics ``A1..An`` (N, 4, 4) for joint/parameter values by name."""
        from .program import evaluate_expression as _eval

        if self.compiled_forward is not None:
            return self.compiled_forward(values)
        free, repl, reduced = self._fk_program
        env = {s: np.asarray(values[s.name], dtype=float) for s in free}
        n = max([v.shape[0] for v in env.values() if v.ndim] or [1])
        for sym, expr in repl:
            env[sym] = _eval(expr, env)
        out = np.zeros((n, 4, 4))
        out[:, 3, 3] = 1.0
        for idx, expr in enumerate(reduced):
            out[:, idx // 4, idx % 4] = np.broadcast_to(_eval(expr, env), (n,))
        return out

    def verify(
        self,
        fk: Callable[[Mapping[str, np.ndarray]], np.ndarray] | None = None,
        n_samples: int = 1000,
        *,
        seed: int = 0,
        rtol: float = 1e-9,
        ranges: Mapping[str, tuple[float, float]] | None = None,
    ) -> Verification:
        """Draw random joint values, build targets by ``fk`` (default: the chain), check every
        real branch reproduces the target (``rtol`` relative) and that the generating values
        are among the branches. Constant targets (loop closures) check the residual only."""
        fk = fk or self.forward
        rng = np.random.default_rng(seed)
        angles = set(_chain_angles(self.chain, self.target))
        free = {s for m in self.chain for e in m for s in e.free_symbols}
        fixed = {k: v for k, v in self.parameters.items() if k not in self.free}
        sampled = sorted((free - {sp.Symbol(k, real=True) for k in fixed}),
                         key=lambda s: s.name)
        values: dict[str, object] = dict(fixed)
        for s in sampled:
            lo, hi = (ranges or {}).get(s.name, (-math.pi, math.pi) if s in angles else (0.1, 1.0))
            values[s.name] = rng.uniform(lo, hi, n_samples)
        symbolic_target = bool(target_index(self.target))
        targets = fk(values) if symbolic_target else _numeric_matrix(self.target, values,
                                                                      n_samples)
        inputs = values
        q = self.evaluate(targets if symbolic_target else None, inputs)
        nb = q.shape[1]
        real, errs, fails = [0] * nb, [0.0] * nb, [0] * nb
        covered = np.zeros(n_samples, dtype=bool)
        for b in range(nb):
            ok = ~np.isnan(q[:, b, 0])
            real[b] = int(ok.sum())
            if not ok.any():
                continue
            trial = {k: (np.asarray(v)[ok] if np.ndim(v) else v) for k, v in values.items()}
            for k, u in enumerate(self.unknowns):
                trial[u.name] = q[ok, b, k]
            got = fk(trial)
            ref = targets[ok]
            err = relative_error(got, ref, self.position_only)
            errs[b] = float(err.max())
            fails[b] = int((err > rtol).sum())
            covered[np.flatnonzero(ok)[err <= rtol]] = True
        found = n_samples
        if symbolic_target:
            gen = np.stack([np.asarray(values[u.name]) for u in self.unknowns], axis=1)
            diff = q - gen[:, None, :]
            for k, u in enumerate(self.unknowns):
                if u in angles:
                    diff[:, :, k] = np.angle(np.exp(1j * diff[:, :, k]))
            gap = np.abs(diff)
            gap[np.isnan(gap)] = np.inf
            close = gap.max(axis=2) < 1e-6
            found = int(np.any(close, axis=1).sum())
        return Verification(n_samples, real, errs, fails, found, rtol, int(covered.sum()))


def live_program(program: Program) -> Program:
    """``program`` with only the assignments the outputs depend on (and the targets and
    inputs they read)."""
    from dataclasses import replace

    needed = {s for row in program.outputs for s in row if isinstance(s, sp.Symbol)}
    kept = []
    for sym, expr in reversed(program.assignments):
        if sym in needed:
            kept.append((sym, expr))
            needed |= expr.free_symbols
    kept.reverse()
    return replace(program, assignments=tuple(kept),
                   targets=tuple(t for t in program.targets if t[0] in needed),
                   inputs=tuple(s for s in program.inputs if s in needed))


def _numeric_matrix(m: sp.Matrix, values: Mapping[str, object], n: int) -> np.ndarray:
    """A constant or parameter-dependent 4x4 matrix evaluated to (n, 4, 4)."""
    from .program import evaluate_expression as _eval

    env = {s: np.asarray(values[s.name], dtype=float) for s in m.free_symbols}
    out = np.empty((n, 4, 4))
    for i in range(4):
        for j in range(4):
            out[:, i, j] = np.broadcast_to(_eval(m[i, j], env), (n,))
    return out




def _template_solution(chain, unknowns, target, angles, position_only, templates,
                       use_base_templates, excluded, budget, values=None) -> PatternSolution:
    """The template solver on Paul's equations; with numeric ``values`` of the other
    symbols, steps that degenerate at every sampled reachable target are passed over
    (:mod:`linkc.symbolic.reachable`)."""
    from .reachable import reachable_samples, step_judge

    lengths = tuple(u for u in unknowns if u not in set(angles))
    sets = starting_equations(chain, target, position_only=position_only, lengths=lengths)
    polys = [p for s in sets for p in s.polynomials]
    judge = None
    if values is not None:
        judge = step_judge(*reachable_samples(chain, target, unknowns, angles, values))
    return pattern_solve(polys, unknowns, templates=templates,
                         use_base_templates=use_base_templates, excluded=excluded,
                         angles=angles, budget=budget, admissible=judge)


def _reserved_names(chain, target, unknowns, parameters) -> set[str]:
    names = {s.name for m in (*chain, target) for e in m for s in e.free_symbols}
    return names | {u.name for u in unknowns} | set(parameters) | set(TARGET_NAMES)


def solve_inverse_kinematics(
    chain: Sequence[sp.Matrix],
    unknowns: Sequence[sp.Symbol],
    *,
    parameters: Mapping[str, float] | None = None,
    templates: Sequence[Template] | None = None,
    use_base_templates: bool = True,
    excluded: Sequence[str] = (),
    timeout: float | None = None,
    target: sp.Matrix | None = None,
    position_only: bool = False,
    verify_samples: int = 0,
    method: str = "auto",
    budget: int = DEFAULT_BUDGET,
    free: Sequence[str] = (),
) -> IKSolution:
    """Solve ``A1..An = target`` for ``unknowns`` in closed form.

    ``method``: "templates" (Paul's equations and the template solver), "subproblems" (the
    serial-arm decomposition, :func:`linkc.symbolic.arm_ik.solve_arm`) or "auto" (templates,
    then subproblems when unknowns are left). ``parameters`` are numeric values of every
    other symbol (the solution stays symbolic in them; the arm structure is recognised at
    them); ``free`` names known joint variables that stay inputs. ``budget``: template
    binding attempts (deterministic); ``timeout`` is accepted and ignored.
    ``verify_samples`` > 0 runs :meth:`IKSolution.verify` at once.
    """
    del timeout  # no wall-clock budget: the derivation is bounded by ``budget``
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
    target = target_matrix() if target is None else sp.Matrix(target)
    chain = tuple(sp.Matrix(m) for m in chain)
    angles = _chain_angles(chain, target)
    values = {k: float(v) for k, v in (parameters or {}).items()}
    pattern: PatternSolution | None = None
    structure: dict | None = None
    if method in ("auto", "templates"):
        pattern = _template_solution(chain, unknowns, target, angles, position_only,
                                     templates, use_base_templates, excluded, budget,
                                     values)
        structure = {"method": "templates", "templates": [s.template for s in pattern.steps],
                     "work": pattern.work}
    if method == "subproblems" or (method == "auto" and pattern is not None
                                   and pattern.unsolved):
        arm, why = _arm_solution(chain, unknowns, target, values, free, position_only)
        if arm is not None:
            pattern = PatternSolution(tuple(unknowns), arm.steps, {}, 0.0)
            structure = arm.structure.as_dict()
        elif pattern is None:
            pattern = PatternSolution(tuple(unknowns), [], {u: why for u in unknowns}, 0.0)
            structure = {"method": "subproblems", "reason": why}
        else:
            pattern.unsolved = {u: f"{r}; subproblems: {why}" for u, r in pattern.unsolved.items()}
            structure = {**(structure or {}), "subproblems": why}
    assert pattern is not None
    solution = IKSolution(tuple(unknowns), pattern.steps, pattern.unsolved, 0.0, chain, target,
                          values, position_only, pattern, structure=structure,
                          free=tuple(free))
    if verify_samples and not solution.unsolved:
        solution.verification = solution.verify(n_samples=verify_samples)
    return solution


def _arm_solution(chain, unknowns, target, values, free, position_only):
    """The subproblem solution (or None and why)."""
    from .arm_ik import solve_arm

    reserved = _reserved_names(chain, target, unknowns, values)
    return solve_arm(chain, unknowns, target, values, free=free, reserved=sorted(reserved),
                     position_only=position_only)


# --- inverse kinematics of a compiled linkage (``linkc ik``) --------------------------------


def model_chain(
    linkage,
    base: str,
    end: str,
    base_marker: np.ndarray | None = None,
    end_marker: np.ndarray | None = None,
) -> list[sp.Matrix]:
    """Per-step transforms from link ``base`` to link ``end`` along the spanning tree (up to
    the common ancestor by inverse steps, then down), product ``T_base_end``; the markers
    (4x4, in the base/end link frames) are folded into the first and last transform."""
    from linkc.errors import ArgumentError

    for what, name in (("`base`", base), ("`end`", end)):
        if name not in linkage.link_index:
            import difflib

            close = difflib.get_close_matches(name, linkage.links, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ArgumentError(f"{what} {name!r} is not a link of {linkage.name} (links: "
                                f"{', '.join(linkage.links)}){hint}")
    if base == end:
        raise ArgumentError("`base` and `end` name the same link")
    sym = linkage.symbolic
    g = linkage.graph
    a, b = g.path(linkage.link_index[base]), g.path(linkage.link_index[end])
    common = 0
    while common < min(len(a), len(b)) and a[common] == b[common]:
        common += 1
    chain = [rigid_inverse(sym.step_transform(k)) for k in reversed(a[common:])]
    chain += [sym.step_transform(k) for k in b[common:]]
    chain = [clean_numbers(m) for m in chain]
    if base_marker is not None:
        chain[0] = rigid_inverse(_exact_matrix(base_marker)) * chain[0]
    if end_marker is not None:
        chain[-1] = chain[-1] * _exact_matrix(end_marker)
    return chain


def _exact_matrix(m: np.ndarray) -> sp.Matrix:
    """A numeric 4x4 as a sympy matrix (integral entries exact)."""
    return clean_numbers(sp.Matrix(4, 4, [sp.Float(float(v)) for v in np.asarray(m).ravel()]))


@dataclass(eq=False)
class ModelIK:
    """Closed-form IK of one compiled linkage between two links (``linkc ik``)."""

    linkage: object
    base: str
    end: str
    solution: IKSolution
    locations: dict[str, object]  # unknown name -> Location of its pair

    @property
    def verified(self) -> list[bool]:
        """Per branch: reproduced every sampled reachable target."""
        v = self.solution.verification
        if v is None:
            return [False] * len(self.solution.branches)
        return [f == 0 and r > 0 for f, r in zip(v.failures, v.real, strict=True)]

    def evaluate_target(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint values (branches, dof) for one target (4, 4) and each branch's forward-
        kinematics error (relative, NaN where the branch is not real)."""
        q = self.solution.evaluate(np.asarray(target, dtype=float)[None])[0]
        errors = np.full(q.shape[0], np.nan)
        ok = ~np.isnan(q).any(axis=1)
        if ok.any():
            values: dict[str, object] = dict(self.solution.parameters)
            for k, u in enumerate(self.solution.unknowns):
                values[u.name] = q[ok, k]
            got = self.solution.forward(values)
            ref = np.repeat(np.asarray(target, dtype=float)[None], int(ok.sum()), axis=0)
            errors[ok] = relative_error(got, ref, self.solution.position_only)
        return q, errors

    def failing_conditions(self, target: np.ndarray) -> list[tuple[int, Step, Condition, float]]:
        """Per branch that is not real at ``target``: the first step whose condition fails,
        the condition and its value (evaluated step by step, as the solution is built)."""
        from .program import evaluate_expression as _eval

        # numpy floats: a division by zero on the way is inf or NaN, caught by the
        # conditions, not a ZeroDivisionError (an identity target of a wrist arm)
        f64 = np.float64
        t = np.asarray(target, dtype=float)
        base_env: dict[sp.Symbol, object] = {
            sym: f64(t[i, j]) for sym, (i, j) in target_index(self.solution.target).items()}
        base_env.update({sp.Symbol(k, real=True): f64(v)
                         for k, v in self.solution.parameters.items()})
        out = []
        for b, br in enumerate(self.solution.branches):
            env = dict(base_env)
            for step, choice in zip(self.solution.steps, br.choices, strict=True):
                with np.errstate(all="ignore"):
                    for sym, expr in step.coefficients:
                        env[sym] = f64(_eval(expr, env))
                    failed = None
                    for cond in step.conditions:
                        value = float(_eval(cond.expr, env))
                        if (cond.kind == "real" and not value >= 0.0) or (
                                cond.kind == "nonzero" and value == 0.0):
                            failed = (cond, value)
                            break
                    for u, expr in step.branches[choice]:
                        failed = failed or _undetermined_angle(expr, env, step.template)
                        env[u] = f64(_eval(expr, env))
                if failed is not None or any(math.isnan(env[u]) for u in step.unknowns):
                    cond, value = failed or (step.conditions[0] if step.conditions else
                                             Condition("real", sp.nan, step.template), math.nan)
                    expanded = Condition(cond.kind, step.expand(cond.expr), cond.template)
                    out.append((b, step, expanded, value))
                    break
        return out


def _undetermined_angle(expr: sp.Expr, env: Mapping, template: str
                        ) -> tuple[Condition, float] | None:
    """The condition ``y^2 + x^2 != 0`` of an ``atan2(y, x)`` in ``expr`` whose arguments
    both vanish at ``env`` (the angle is undetermined there; the generated program, which
    takes cos and sin of such angles as x / r and y / r, gives no real value), else None."""
    from .program import evaluate_expression as _eval

    for a in sorted(expr.atoms(sp.atan2), key=sp.default_sort_key):
        y, x = (float(_eval(arg, env)) for arg in a.args)
        if y == 0.0 and x == 0.0:
            return Condition("nonzero", a.args[0] ** 2 + a.args[1] ** 2, template), 0.0
    return None


def solve_model_ik(
    linkage,
    base: str,
    end: str,
    *,
    base_marker: np.ndarray | None = None,
    end_marker: np.ndarray | None = None,
    unknowns: Sequence[str] | None = None,
    templates: Sequence[Template] | None = None,
    use_base_templates: bool = True,
    excluded: Sequence[str] = (),
    timeout: float | None = None,
    samples: int = 1000,
    seed: int = 0,
    rtol: float = 1e-9,
    free: Mapping[str, float | None] | Sequence[str] = (),
    method: str = "auto",
    budget: int = DEFAULT_BUDGET,
    position_only: bool = False,
) -> ModelIK:
    """Closed-form IK of ``end`` relative to ``base`` of a compiled linkage, verified on
    ``samples`` random reachable targets (of the end marker's origin alone with
    ``position_only``, IKFast's Translation3D). Unknowns default to the chain's joint variables
    except the ``free`` ones (kept as inputs: name -> value, None for the model's value);
    every other name (parameters, derived parameters, other variables) takes its value at
    the linkage's reference state. ``timeout`` is accepted and ignored."""
    from linkc.expr import symbol

    del timeout
    chain = model_chain(linkage, base, end, base_marker, end_marker)
    free_values = dict(free) if isinstance(free, Mapping) else dict.fromkeys(free)
    names = _model_unknowns(linkage, chain, base, end, unknowns, free_values)
    in_chain = {s.name for m in chain for e in m for s in e.free_symbols}
    values = linkage.expression_values()
    for n, v in free_values.items():
        if v is not None:
            values[n] = float(v)
    parameters = {k: v for k, v in values.items() if k in in_chain and k not in names}
    target = target_matrix(target_names(in_chain | set(names) | set(free_values)))
    unknown_symbols = [symbol(n) for n in names]
    ranges = _sample_ranges(linkage, [*names, *sorted(free_values)])

    def solve(how: str) -> IKSolution:
        found = solve_inverse_kinematics(chain, unknown_symbols, target=target,
                                         parameters=parameters, templates=templates,
                                         use_base_templates=use_base_templates,
                                         excluded=excluded, method=how, budget=budget,
                                         free=sorted(free_values), position_only=position_only)
        if not found.unsolved and samples > 0:
            found.verification = found.verify(n_samples=samples, seed=seed, rtol=rtol,
                                              ranges=ranges)
        return found

    solution = solve(method)
    if method == "auto" and _templates_failed(solution):
        decomposed = solve("subproblems")
        ver = decomposed.verification
        if not decomposed.unsolved and ver is not None and (ver.ok or ver.selective):
            decomposed.structure = {**(decomposed.structure or {}), "templates": (
                "rejected: their branches do not reproduce the sampled targets")}
            solution = decomposed
    locations = {}
    for pair in linkage.pairs:
        for v in pair.variables:
            locations[v] = pair.location
    return ModelIK(linkage, base, end, solution, locations)


def _templates_failed(solution: IKSolution) -> bool:
    """A complete template solution whose verification fails (not merely selective): a
    template applied to an equation that holds for every reachable target (its coefficients
    vanish there, such as ``z1 cos q + z2 sin q = 0`` for an arm whose tool z stays
    vertical) gives branches that are never real or never reproduce the target."""
    ver = solution.verification
    return ((solution.structure or {}).get("method") == "templates" and not solution.unsolved
            and ver is not None and not ver.ok and not ver.selective)


def _model_unknowns(linkage, chain, base: str, end: str, unknowns, free) -> list[str]:
    """The unknowns of ``linkc ik`` (checked: they and the free joints occur in the chain)."""
    from linkc.errors import ArgumentError

    in_chain = {s.name for m in chain for e in m for s in e.free_symbols}
    chain_vars = [v for v in linkage.coordinates if v in in_chain]
    for n in free:
        if n not in chain_vars:
            raise ArgumentError(f"`free`: {n!r} is not a joint variable of the chain from "
                                f"{base!r} to {end!r} (its joint variables: "
                                f"{', '.join(chain_vars)})")
    if unknowns is None:
        names = [v for v in chain_vars if v not in free]
    else:
        names = list(unknowns)
        for n in names:
            if n not in in_chain:
                raise ArgumentError(f"`unknowns`: {n!r} does not occur in the chain from "
                                    f"{base!r} to {end!r} (its joint variables: "
                                    f"{', '.join(chain_vars)})")
            if n in free:
                raise ArgumentError(f"{n!r} is both an unknown and `free`")
    if not names:
        raise ArgumentError(f"the chain from {base!r} to {end!r} has no joint variables"
                            + (" left to solve for" if free else ""))
    return names


def _sample_ranges(linkage, names: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Verification ranges: the pairs' limits, else (-pi, pi] or +-the model's length scale."""
    limits: dict[str, tuple[float, float]] = {}
    for pair in linkage.pairs:
        limits.update(pair.limits)
    ranges = {}
    for n in names:
        kind = linkage.coordinate_kinds[linkage.index[n]] if n in linkage.index else "R"
        ranges[n] = limits.get(n, (-math.pi, math.pi) if kind == "R"
                               else (-linkage.length_scale, linkage.length_scale))
    return ranges



def structure_text(sol: IKSolution) -> str:
    """One line saying how the solution was found (for tables and messages)."""
    st = sol.structure or {}
    if st.get("method") == "subproblems" and "name" in st:
        extra = []
        if st.get("reversed"):
            extra.append("solved from the end link")
        if st.get("zero_parameters"):
            extra.append("taking " + ", ".join(f"{n} = 0" for n in st["zero_parameters"]))
        if st.get("free"):
            extra.append("free " + ", ".join(st["free"]))
        return "subproblems: " + st["title"] + (f" ({'; '.join(extra)})" if extra else "")
    return "templates"





def expression_text(expr: sp.Expr) -> str:
    """How solutions are printed (one place: JSON, tables, messages)."""
    from linkc.expr import to_text

    return to_text(expr)


def step_kind(step: Step) -> str:
    """"intermediate" (a named value), "subproblem" or "template"."""
    if step.template == "let":
        return "intermediate"
    return "subproblem" if step.template in SUBPROBLEM_NAMES else "template"


#: step names of the subproblem solver (:mod:`linkc.symbolic.subproblems`)
SUBPROBLEM_NAMES = ("SP1", "SP3", "SP4", "SP3P", "LIN", "SUM")


def _condition_text(c: Condition) -> str:
    from .printing import condition_text

    return condition_text(c.kind, c.expr)


def readable_condition(sol: IKSolution, c: Condition, limit: int = 160) -> str:
    """A condition for people: named intermediates substituted while the text stays under
    ``limit`` characters (the JSON keeps the names, with their definitions)."""
    lets = {sym: expr for st in sol.steps if st.template == "let"
            for sym, expr in st.branches[0]}
    expr = c.expr
    text = expression_text(expr)
    for _ in range(len(lets) + 1):
        nxt = expr.xreplace(lets)
        if nxt == expr:
            break
        candidate = expression_text(nxt)
        if len(candidate) > limit:
            break
        expr, text = nxt, candidate
    return f"{text} {'>=' if c.kind == 'real' else '!='} 0"


def branch_sequence(sol: IKSolution, branch: Branch) -> list[tuple[sp.Symbol, sp.Expr, str]]:
    """The branch as ordered (name, expression, kind) of intermediates and unknowns: each
    expression uses the target entries, parameters, inputs and earlier names only."""
    out = []
    for step, choice in zip(sol.steps, branch.choices, strict=True):
        for sym, expr in step.coefficients:
            out.append((sym, expr, "intermediate"))
        for u, expr in step.branches[choice]:
            out.append((u, expr, "unknown" if u in sol.unknowns else "intermediate"))
    return out


def _step_entry(s: Step, expressions: bool) -> dict:
    entry = {"kind": step_kind(s), "template": s.template,
             "unknowns": [u.name for u in s.unknowns], "branches": len(s.branches),
             "conditions": [_condition_text(c) for c in s.expanded_conditions()]}
    if s.note:
        entry["equation"] = s.note
    if expressions:
        entry["coefficients"] = {k.name: expression_text(v) for k, v in s.coefficients}
        entry["solutions"] = [{u.name: expression_text(e) for u, e in br} for br in s.branches]
    return entry


def _branch_entry(sol: IKSolution, b: int, br: Branch, verified: bool,
                  expressions: bool) -> dict:
    ver = sol.verification
    forks = [k for k, st in enumerate(sol.steps) if len(st.branches) > 1]
    entry = {"index": b,
             "templates": [t for t in br.templates if t != "let"],
             "choices": [br.choices[k] for k in forks], "verified": verified,
             "conditions": [_condition_text(c) for c in br.conditions],
             "degenerate": [_condition_text(c) for c in br.conditions if c.kind == "nonzero"]}
    if expressions:
        seq = branch_sequence(sol, br)
        entry["sequence"] = [{"name": n.name, "kind": k, "value": expression_text(e)}
                             for n, e, k in seq]
        entry["values"] = {n.name: expression_text(e) for n, e, _ in seq}
    if ver is not None:
        entry["verification"] = {"real": ver.real[b], "failures": ver.failures[b],
                                 "max_error": ver.max_error[b],
                                 "reproduced": ver.real[b] - ver.failures[b]}
    return entry


def ik_document(model: ModelIK, *, expressions: bool = True) -> dict:
    """JSON-ready data of a solution (expressions in linkc syntax); deterministic: the same
    model gives the same document byte for byte."""
    sol = model.solution
    ver = sol.verification
    verified = model.verified
    structure = dict(sol.structure or {})
    return {
        "name": model.linkage.name,
        "base": model.base,
        "end": model.end,
        "unknowns": [u.name for u in sol.unknowns],
        "free": list(sol.free),
        "parameters": dict(sorted(sol.parameters.items())),
        "solved": not sol.unsolved,
        "unsolved": {u.name: why for u, why in sol.unsolved.items()},
        "method": structure.get("method"),
        "structure": structure,
        "steps": [_step_entry(s, expressions) for s in sol.steps],
        "branches": [_branch_entry(sol, b, br, verified[b], expressions)
                     for b, br in enumerate(sol.branches)],
        "verification": None if ver is None else {
            "samples": ver.samples, "tolerance": ver.tolerance,
            "generating_found": ver.generating_found, "ok": ver.ok,
            "failing_branches": ver.failing_branches(), "covered": ver.covered,
            "selective": ver.selective},
        "position_only": sol.position_only,
    }

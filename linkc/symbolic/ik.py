"""Inverse kinematics of open chains in closed form (manual 6.2, GenerateInvKinEquations).

``chain`` is the list of per-pair 4x4 transforms ``A1..An`` from the base frame to the end
frame (``A1 @ ... @ An = T_base_end``), entries in joint variables and parameters. The target
``T_base_end`` defaults to the symbols ``x1 x2 x3 y1 y2 y3 z1 z2 z3 O1 O2 O3`` (columns: x, y,
z axes and origin, as the manual's ``$x1..$O3``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import sympy as sp

from linkc.errors import SolveError

from .codegen import Program, build_program, evaluate_program
from .normal_form import (
    PolyEquation,
    detect_angles,
    polynomial_equation,
    to_polynomial_symbols,
)
from .pattern_solve import Branch, PatternSolution, Step, pattern_solve
from .templates import Template

TARGET_NAMES = ("x1", "x2", "x3", "y1", "y2", "y3", "z1", "z2", "z3", "O1", "O2", "O3")


def clean_numbers(expr):
    """``expr`` (expression or matrix) with integral floats (``1.0*q``) made integers, so that
    the normal form sees integer multiples of angles."""
    if isinstance(expr, sp.MatrixBase):
        return sp.Matrix(expr).applyfunc(clean_numbers)
    expr = sp.sympify(expr)
    floats = {f: sp.Integer(int(f)) for f in expr.atoms(sp.Float) if float(f).is_integer()}
    return expr.xreplace(floats) if floats else expr


def target_matrix() -> sp.Matrix:
    """The symbolic target ``[[x1, y1, z1, O1], [x2, y2, z2, O2], [x3, y3, z3, O3], [0,0,0,1]]``."""
    x1, x2, x3, y1, y2, y3, z1, z2, z3, o1, o2, o3 = (sp.Symbol(n, real=True) for n in TARGET_NAMES)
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
) -> list[EquationSet]:
    """Starting equations of the IK problem, level 0 and (``paul``) the premultiplied levels.

    Identically true equations are dropped. ``position_only`` keeps only the origin column
    (for loop closures where the end orientation is free). ``lengths``: unknown lengths.
    """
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

    @property
    def ok(self) -> bool:
        return not any(self.failures) and self.generating_found == self.samples

    def failing_branches(self) -> list[int]:
        return [b for b, f in enumerate(self.failures) if f]


@dataclass(eq=False)
class IKSolution:
    """Closed-form IK: ordered unknowns, branches (with templates and conditions), unsolved
    unknowns with reasons and the derivation time (s)."""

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
        return build_program(self)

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
        return evaluate_program(self.program, T, self._inputs(parameters))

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
        from .codegen import _eval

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
        sampled = sorted((free - {sp.Symbol(k, real=True) for k in self.parameters}),
                         key=lambda s: s.name)
        values: dict[str, object] = dict(self.parameters)
        for s in sampled:
            lo, hi = (ranges or {}).get(s.name, (-math.pi, math.pi) if s in angles else (0.1, 1.0))
            values[s.name] = rng.uniform(lo, hi, n_samples)
        symbolic_target = bool(self.target.free_symbols & {sp.Symbol(n, real=True)
                                                           for n in TARGET_NAMES})
        targets = fk(values) if symbolic_target else _numeric_matrix(self.target, values,
                                                                      n_samples)
        inputs = values
        q = self.evaluate(targets if symbolic_target else None, inputs)
        nb = q.shape[1]
        real, errs, fails = [0] * nb, [0.0] * nb, [0] * nb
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
            err = _relative_error(got, ref, self.position_only)
            errs[b] = float(err.max())
            fails[b] = int((err > rtol).sum())
        found = n_samples
        if symbolic_target:
            gen = np.stack([np.asarray(values[u.name]) for u in self.unknowns], axis=1)
            diff = q - gen[:, None, :]
            for k, u in enumerate(self.unknowns):
                if u in angles:
                    diff[:, :, k] = np.angle(np.exp(1j * diff[:, :, k]))
            close = np.nanmax(np.abs(diff), axis=2) < 1e-6
            found = int(np.any(close, axis=1).sum())
        return Verification(n_samples, real, errs, fails, found, rtol)


def _numeric_matrix(m: sp.Matrix, values: Mapping[str, object], n: int) -> np.ndarray:
    """A constant or parameter-dependent 4x4 matrix evaluated to (n, 4, 4)."""
    from .codegen import _eval

    env = {s: np.asarray(values[s.name], dtype=float) for s in m.free_symbols}
    out = np.empty((n, 4, 4))
    for i in range(4):
        for j in range(4):
            out[:, i, j] = np.broadcast_to(_eval(m[i, j], env), (n,))
    return out


def _relative_error(got: np.ndarray, ref: np.ndarray, position_only: bool) -> np.ndarray:
    scale = np.maximum(1.0, np.linalg.norm(ref[:, :3, 3], axis=1))
    pos = np.abs(got[:, :3, 3] - ref[:, :3, 3]).max(axis=1) / scale
    if position_only:
        return pos
    rot = np.abs(got[:, :3, :3] - ref[:, :3, :3]).reshape(len(got), -1).max(axis=1)
    return np.maximum(pos, rot)


def solve_inverse_kinematics(
    chain: Sequence[sp.Matrix],
    unknowns: Sequence[sp.Symbol],
    *,
    parameters: Mapping[str, float] | None = None,
    templates: Sequence[Template] | None = None,
    use_base_templates: bool = True,
    excluded: Sequence[str] = (),
    timeout: float = 60.0,
    target: sp.Matrix | None = None,
    position_only: bool = False,
    verify_samples: int = 0,
) -> IKSolution:
    """Solve ``A1..An = target`` for ``unknowns`` with Paul's equations and the templates.

    ``parameters`` are numeric values used to evaluate and verify (the solution stays
    symbolic in them); ``verify_samples`` > 0 runs :meth:`IKSolution.verify` at once.
    """
    start = time.monotonic()
    target = target_matrix() if target is None else sp.Matrix(target)
    angles = _chain_angles(chain, target)
    lengths = tuple(u for u in unknowns if u not in set(angles))
    sets = starting_equations(chain, target, position_only=position_only, lengths=lengths)
    polys = [p for s in sets for p in s.polynomials]
    remaining = timeout - (time.monotonic() - start)
    pattern = pattern_solve(polys, unknowns, templates=templates,
                            use_base_templates=use_base_templates, excluded=excluded,
                            timeout=max(0.0, remaining), angles=angles)
    solution = IKSolution(tuple(unknowns), pattern.steps, pattern.unsolved,
                          time.monotonic() - start, tuple(sp.Matrix(m) for m in chain), target,
                          {k: float(v) for k, v in (parameters or {}).items()}, position_only,
                          pattern)
    if verify_samples and not solution.unsolved:
        solution.verification = solution.verify(n_samples=verify_samples)
    return solution

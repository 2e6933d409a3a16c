"""Reachable targets of a chain, for judging template steps (:mod:`linkc.symbolic.ik`).

A template can match an equation that holds for *every reachable* target, such as
``z1 cos q + z2 sin q = 0`` for an arm whose tool z axis stays vertical (``z1 = z2 = 0``):
its solution then divides by a quantity that is zero wherever the arm reaches. Such a step
is found numerically: at a few reachable targets (random joint values, forward kinematics;
fixed seed, so the result is the same on every run) its nonzero condition vanishes at all
of them, or its real condition is negative at all of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from .pattern_solve import Step
from .program import evaluate_expression, target_index

#: reachable targets a step is judged on
SAMPLES = 8
#: a condition this small (relative to the chain's size to the power 4) counts as zero
RELATIVE_ZERO = 1e-12


def reachable_samples(chain: Sequence[sp.Matrix], target: sp.Matrix,
                      unknowns: Sequence[sp.Symbol], angles: Sequence[sp.Symbol],
                      values: Mapping[str, float]) -> tuple[list[dict], float]:
    """Environments (symbol -> float) of :data:`SAMPLES` reachable targets (the target
    entries, the unknowns' generating values, ``values``) and the largest target distance;
    ``([], 0)`` when the target is not the generic symbolic one or a symbol has no value."""
    index = target_index(target)
    if len(index) != 12:
        return [], 0.0
    base = {sp.Symbol(k, real=True): float(v) for k, v in values.items()}
    known = set(base) | set(unknowns)
    if any(s not in known for m in chain for e in m for s in e.free_symbols):
        return [], 0.0
    rng = np.random.default_rng(20240917)
    angle_set = set(angles)
    samples, size = [], 0.0
    with np.errstate(all="ignore"):
        for _ in range(SAMPLES):
            env = dict(base)
            for u in unknowns:
                env[u] = rng.uniform(-math.pi, math.pi) if u in angle_set else rng.uniform(0.1, 1)
            total = np.eye(4)
            for m in chain:
                total = total @ np.array([[float(evaluate_expression(m[i, j], env))
                                           for j in range(4)] for i in range(4)])
            if not np.all(np.isfinite(total)):
                return [], 0.0
            env.update({sym: float(total[i, j]) for sym, (i, j) in index.items()})
            size = max(size, float(np.abs(total[:3, 3]).max()))
            samples.append(env)
    return samples, size


def step_judge(samples: Sequence[Mapping], size: float) -> Callable[[Step], bool] | None:
    """Whether a template step can solve reachable targets: False when one of its nonzero
    conditions vanishes, or one of its real conditions is negative, at every sample. None
    without samples (every step admitted)."""
    if not samples:
        return None
    zero = RELATIVE_ZERO * (1.0 + size) ** 4

    def admissible(step: Step) -> bool:
        values = []
        with np.errstate(all="ignore"):
            for sample in samples:
                env = dict(sample)
                try:
                    for sym, expr in step.coefficients:
                        env[sym] = float(evaluate_expression(expr, env))
                    values.append([float(evaluate_expression(c.expr, env))
                                   for c in step.conditions])
                except (KeyError, TypeError, ValueError, ZeroDivisionError):
                    return True  # cannot judge: keep the manual's choice
        for k, cond in enumerate(step.conditions):
            column = [row[k] for row in values]
            if cond.kind == "nonzero" and all(abs(v) <= zero for v in column):
                return False
            if cond.kind == "real" and all(v < -zero for v in column):
                return False
        return True

    return admissible

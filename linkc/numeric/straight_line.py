"""Straight-line numpy code generated from closed-form expressions (the branches of an IK
solution, a chain's forward kinematics): Python source compiled once per process and
pickled as its text, so a cached derivation runs without sympy.

The source is written by :func:`linkc.symbolic.program.straight_line`, which mirrors
:func:`linkc.symbolic.program.evaluate_expression` operation for operation (the same numpy
calls on the same operands in the same order), so both give the same bits.

Numpy only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

_TWO_PI = 2.0 * np.pi


class StraightLine:
    """A generated function ``run(*args) -> tuple`` (source text ``source`` defining
    ``run``, reading the floats ``constants`` as ``_c[k]`` and numpy as ``_np``)."""

    def __init__(self, source: str, constants: Sequence[float]) -> None:
        self.source = source
        self.constants = tuple(float(c) for c in constants)
        self._run = None

    def __getstate__(self) -> dict[str, Any]:
        return {"source": self.source, "constants": self.constants}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.source, self.constants, self._run = state["source"], state["constants"], None

    def function(self):
        """The compiled ``run`` (compiled once; a SyntaxError when the source cannot be)."""
        if self._run is None:
            from linkc.compiler.codegen import bind_function

            self._run = bind_function(self.source, {"_np": np, "_c": self.constants})
        return self._run

    def __call__(self, *args: Any) -> tuple:
        return self.function()(*args)


def finish_branches(out: np.ndarray, wrap: Sequence[bool]) -> np.ndarray:
    """``out`` (N, branches, dof) with the angles (``wrap`` per unknown) wrapped into
    (-pi, pi] and every entry of a branch that is not real (a NaN) NaN; in place."""
    for k, is_angle in enumerate(wrap):
        if is_angle:
            out[:, :, k] -= _TWO_PI * np.ceil((out[:, :, k] - np.pi) / _TWO_PI)
    bad = np.isnan(out).any(axis=2)
    out[bad] = np.nan
    return out


@dataclass(frozen=True, eq=False)
class CompiledProgram:
    """A closed-form solution's program as generated code: ``code(*targets, *inputs)``
    returns every branch's unknowns (branch-major); ``targets`` the (row, col) of the target
    matrix each first argument reads, ``inputs`` the names of the others; ``wrap`` per
    unknown: an angle, wrapped into (-pi, pi]."""

    code: StraightLine
    targets: tuple[tuple[int, int], ...]
    inputs: tuple[str, ...]
    branches: int
    dof: int
    wrap: tuple[bool, ...]

    def evaluate(self, targets: np.ndarray | None, inputs: Mapping[str, Any],
                 chunk: int = 4096) -> np.ndarray:
        """(N, branches, dof) for targets (N, 4, 4), (4, 4) or None and inputs by name
        (scalars or (N,) arrays); NaN in every entry of a branch that is not real there
        (:func:`linkc.symbolic.program.evaluate_program`, the same numbers)."""
        n = 1
        env: list[Any] = []
        if targets is not None:
            targets = np.asarray(targets, dtype=float)
            if targets.ndim == 2:
                targets = targets[None]
            n = targets.shape[0]
            env += [targets[:, i, j] for i, j in self.targets]
        elif self.targets:
            raise ValueError("this solution needs a target matrix")
        for name in self.inputs:
            if name not in inputs:
                raise KeyError(name)
            value = np.asarray(inputs[name], dtype=float)
            if value.ndim:
                n = max(n, value.shape[0])
            env.append(value)
        out = np.empty((n, self.branches, self.dof))
        for start in range(0, n, chunk):
            stop = min(n, start + chunk)
            block = [v[start:stop] if np.ndim(v) else v for v in env]
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                values = self.code(*block)
            for idx, value in enumerate(values):
                out[start:stop, idx // self.dof, idx % self.dof] = value
        return finish_branches(out, self.wrap)


@dataclass(frozen=True, eq=False)
class CompiledForward:
    """A chain's forward kinematics as generated code: ``code(*values)`` (the ``free``
    symbols' values, by name) returns the 12 upper entries of the 4x4, row-major."""

    code: StraightLine
    free: tuple[str, ...]

    def __call__(self, values: Mapping[str, Any]) -> np.ndarray:
        """(N, 4, 4) for joint/parameter values by name (scalars or (N,) arrays)."""
        env = [np.asarray(values[name], dtype=float) for name in self.free]
        n = max([v.shape[0] for v in env if v.ndim] or [1])
        out = np.zeros((n, 4, 4))
        out[:, 3, 3] = 1.0
        for idx, value in enumerate(self.code(*env)):
            out[:, idx // 4, idx % 4] = np.broadcast_to(value, (n,))
        return out

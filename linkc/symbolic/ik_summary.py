"""What ``linkc ik`` shows of a derivation, kept without sympy: the JSON document, the rows
of its tables, its warnings, why it is unsolved, and its branches and chain as generated code
(:mod:`linkc.numeric.straight_line`), so a cached derivation evaluates another ``--target``
without importing sympy.

Angles in radians, lengths in model units; forward-kinematics errors are relative.
Built by :func:`linkc.symbolic.ik_report.summarize` (sympy, once per derivation); read
with numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.errors import Location, SolveError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.numeric.straight_line import CompiledForward, CompiledProgram

Row = tuple[str, ...]
#: how ``linkc ik`` may solve: templates, then subproblems; or only one of them
METHODS = ("auto", "templates", "subproblems")


@dataclass(frozen=True)
class TargetValues:
    """Joint values ``q`` (branches, unknowns) at ``target`` (4, 4), NaN rows where a
    branch is not real, and each branch's forward-kinematics ``errors`` (branches,)."""

    target: np.ndarray
    q: np.ndarray
    errors: np.ndarray

    def document(self, unknowns: tuple[str, ...]) -> dict[str, Any]:
        """JSON-ready ``{"matrix", "branches"}`` (null for branches that are not real)."""
        q = self.q
        return {
            "matrix": [[float(v) for v in row] for row in self.target],
            "branches": [None if np.isnan(q[b]).any() else {
                "values": {u: float(q[b, k]) for k, u in enumerate(unknowns)},
                "fk_error": float(self.errors[b])} for b in range(q.shape[0])],
        }


def rpy_matrix(x: float, y: float, z: float, rx: float, ry: float, rz: float) -> np.ndarray:
    """``Rz(rz) Ry(ry) Rx(rx)`` with origin (x, y, z): fixed-axis roll-pitch-yaw (radians),
    (4, 4)."""
    cx, sx, cy, sy, cz, sz = (math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry),
                              math.cos(rz), math.sin(rz))
    m = np.eye(4)
    m[:3, :3] = [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
                 [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
                 [-sy, cy * sx, cy * cx]]
    m[:3, 3] = [x, y, z]
    return m


def relative_error(got: np.ndarray, ref: np.ndarray, position_only: bool) -> np.ndarray:
    """Per pose (N,): the largest position difference over max(1, |target origin|) and,
    unless ``position_only``, the largest rotation entry difference."""
    scale = np.maximum(1.0, np.linalg.norm(ref[:, :3, 3], axis=1))
    pos = np.abs(got[:, :3, 3] - ref[:, :3, 3]).max(axis=1) / scale
    if position_only:
        return pos
    rot = np.abs(got[:, :3, :3] - ref[:, :3, :3]).reshape(len(got), -1).max(axis=1)
    return np.maximum(pos, rot)


@dataclass(frozen=True, eq=False)
class IKSummary:
    """A derivation as ``linkc ik`` reports it. ``steps_title``/``steps_rows`` and
    ``branches_title``/``branch_rows``: its tables' cells (rich markup); ``unsolved``:
    the error's message and location; ``program``/``forward``: the branches and the chain
    as generated code (None when they could not be written: then targets go through the
    solution); ``inputs``: the values the program reads; ``parameters``: the chain's."""

    document: dict[str, Any]
    unknowns: tuple[str, ...]
    angle_unknowns: tuple[bool, ...]
    position_only: bool
    warnings: tuple[str, ...]
    unsolved: tuple[str, Location] | None
    steps_title: str
    steps_rows: tuple[Row, ...]
    branches_title: str | None
    branch_rows: tuple[Row, ...]
    program: CompiledProgram | None
    forward: CompiledForward | None
    inputs: dict[str, float]
    parameters: dict[str, float]

    def unsolved_error(self) -> SolveError | None:
        return None if self.unsolved is None else SolveError(*self.unsolved)

    def target_values(self, target: np.ndarray) -> TargetValues | None:
        """Every branch at ``target`` (4, 4); None when no branch is real there or the code
        is missing (the caller then asks the solution, whose error says why)."""
        if self.program is None or self.forward is None:
            return None
        t = np.asarray(target, dtype=float)
        q = self.program.evaluate(t[None], self.inputs)[0]
        if np.isnan(q).all():
            return None
        errors = np.full(q.shape[0], np.nan)
        ok = ~np.isnan(q).any(axis=1)
        values: dict[str, object] = dict(self.parameters)
        for k, name in enumerate(self.unknowns):
            values[name] = q[ok, k]
        got = self.forward(values)
        ref = np.repeat(t[None], int(ok.sum()), axis=0)
        errors[ok] = relative_error(got, ref, self.position_only)
        return TargetValues(t, q, errors)

"""Test helpers for serial arms: independent forward kinematics (standard and modified
Denavit-Hartenberg, written here from the conventions, not from linkc), model files written
from DH tables in several styles, and the check that every branch of a closed form reproduces
random reachable targets."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Row:
    """One DH row: ``kind`` "R" (theta = q + theta) or "P" (d = q + d); lengths in metres,
    angles in degrees."""

    kind: str
    a: float
    d: float
    alpha: float
    theta: float = 0.0
    limits: tuple[float, float] | None = None  # radians / metres


@dataclass(frozen=True)
class ArmTable:
    """A DH table with names: ``modified`` selects Craig's convention; ``tool`` a fixed
    4x4 after the last joint (in the last frame)."""

    name: str
    rows: tuple[Row, ...]
    variables: tuple[str, ...]
    links: tuple[str, ...]  # len(rows) + 1
    modified: bool = False
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    m = np.zeros(np.shape(t) + (4, 4))
    m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1] = c, -s, s, c
    m[..., 2, 2] = m[..., 3, 3] = 1.0
    return m


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    m = np.zeros(np.shape(t) + (4, 4))
    m[..., 1, 1], m[..., 1, 2], m[..., 2, 1], m[..., 2, 2] = c, -s, s, c
    m[..., 0, 0] = m[..., 3, 3] = 1.0
    return m


def _trans(x, y, z, n):
    m = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    m[:, 0, 3], m[:, 1, 3], m[:, 2, 3] = x, y, z
    return m


def forward(table: ArmTable, q: np.ndarray) -> np.ndarray:
    """``T_base_tool`` (N, 4, 4) for joint values ``q`` (N, joints), from the DH table."""
    n = q.shape[0]
    out = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    for k, row in enumerate(table.rows):
        theta = math.radians(row.theta) + (q[:, k] if row.kind == "R" else 0.0)
        d = row.d + (q[:, k] if row.kind == "P" else 0.0)
        theta = np.broadcast_to(theta, (n,))
        alpha = np.full(n, math.radians(row.alpha))
        if table.modified:  # Rx(alpha) Tx(a) Rz(theta) Tz(d)
            step = _rx(alpha) @ _trans(row.a, 0, 0, n) @ _rz(theta) @ _trans(0, 0, d, n)
        else:  # Rz(theta) Tz(d) Tx(a) Rx(alpha)
            step = _rz(theta) @ _trans(0, 0, d, n) @ _trans(row.a, 0, 0, n) @ _rx(alpha)
        out = out @ step
    return out @ table.tool


def _num(x: float) -> str:
    return repr(float(x))


def arm_yaml(table: ArmTable, style: str = "dh", *, order: Sequence[int] | None = None,
             parameters: bool = True) -> str:
    """A linkc model of ``table``. ``style``: "dh" (the ``dh:`` key, standard tables only),
    "lower" (each pair's lower marker carries the fixed part: modified DH Tx(a) Rx(alpha)
    Tz(d) Rz(theta0)), "upper" (standard DH with the fixed part Tz(d) Tx(a) Rx(alpha) as the
    inverse of the upper marker). ``order``: the order the pairs are written in.
    ``parameters``: non-zero lengths as named parameters (else literal numbers)."""
    params: dict[str, float] = {}

    def length(value: float, name: str) -> str:
        if value == 0.0:
            return "0"
        if parameters:
            params[name] = value
            return name
        return _num(value)

    pairs = []
    for k, row in enumerate(table.rows):
        var, lo, up = table.variables[k], table.links[k], table.links[k + 1]
        a, d = length(row.a, f"a_{var}"), length(row.d, f"d_{var}")
        kind = "rotational" if row.kind == "R" else "translational"
        lines = [f"  - type: {kind}", f"    variables: [{var}]"]
        if style == "dh":
            theta = f"{var} + {_num(row.theta)}deg" if row.kind == "R" else f"{_num(row.theta)}deg"
            dd = f"{var} + {d}" if row.kind == "P" else d
            lines += [f"    lower: {lo}", f"    upper: {up}",
                      f"    dh: {{a: {a}, d: {dd}, alpha: {_num(row.alpha)}deg, "
                      f"theta: {theta}}}"]
        elif style == "lower":
            parts = [f"{{translate: [{a}, 0, 0]}}",
                     f"{{rotate: {{axis: x, angle: {_num(row.alpha)}deg}}}}",
                     f"{{translate: [0, 0, {d}]}}",
                     f"{{rotate: {{axis: z, angle: {_num(row.theta)}deg}}}}"]
            lines += [f"    lower: {{link: {lo}, marker: [{', '.join(parts)}]}}",
                      f"    upper: {up}"]
        else:
            parts = [f"{{rotate: {{axis: x, angle: {_num(-row.alpha)}deg}}}}",
                     f"{{translate: [-({a}), 0, 0]}}", f"{{translate: [0, 0, -({d})]}}"]
            lower = (f"{{link: {lo}, marker: {{rotate: {{axis: z, angle: {_num(row.theta)}deg}}}}}}"
                     if row.theta else lo)
            lines += [f"    lower: {lower}",
                      f"    upper: {{link: {up}, marker: [{', '.join(parts)}]}}"]
        if row.limits is not None:
            lines.append(f"    limits: {{{var}: [{_num(row.limits[0])}, {_num(row.limits[1])}]}}")
        pairs.append("\n".join(lines))
    if not np.allclose(table.tool, np.eye(4)):
        rows = ", ".join("[" + ", ".join(_num(v) for v in r) + "]" for r in table.tool)
        pairs.append(f"  - type: fixed\n    lower: {{link: {table.links[-1]}, marker: "
                     f"{{matrix: [{rows}]}}}}\n    upper: {table.links[-1]}_tool")
    order = list(order) if order is not None else list(range(len(pairs)))
    body = "\n".join(pairs[i] for i in order)
    drive = ", ".join(f"{v}: {0.3 if table.rows[k].kind == 'P' else 0}"
                      for k, v in enumerate(table.variables))
    text = [f"linkc: 1\nname: {table.name}\nunits: {{length: m}}\nworkbench: {table.links[0]}"]
    if params:
        text.append("parameters:\n" + "\n".join(f"  {k}: {_num(v)}" for k, v in params.items()))
    text += [f"pairs:\n{body}", f"drive: {{{drive}}}"]
    return "\n".join(text) + "\n"


def end_link(table: ArmTable) -> str:
    return table.links[-1] + ("_tool" if not np.allclose(table.tool, np.eye(4)) else "")


def sample_joints(table: ArmTable, n: int, rng: np.random.Generator) -> np.ndarray:
    """Random joint values (N, joints) within the rows' limits (default +-pi, 0.2..1 m)."""
    cols = []
    for row in table.rows:
        lo, hi = row.limits or ((-math.pi, math.pi) if row.kind == "R" else (0.2, 1.0))
        cols.append(rng.uniform(lo, hi, n))
    return np.stack(cols, axis=1)


def relative_error(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    """Per target: position error over max(1, |p|) and rotation entry error, the larger."""
    scale = np.maximum(1.0, np.linalg.norm(want[:, :3, 3], axis=1))
    pos = np.abs(got[:, :3, 3] - want[:, :3, 3]).max(axis=1) / scale
    rot = np.abs(got[:, :3, :3] - want[:, :3, :3]).reshape(len(got), -1).max(axis=1)
    return np.maximum(pos, rot)


@dataclass
class BranchReport:
    branches: int
    real: list[int]
    max_error: float
    generating_found: int


def check_branches(solution, table: ArmTable, n: int = 1000, seed: int = 0,
                   free: Mapping[str, int] | None = None, tol: float = 1e-9) -> BranchReport:
    """Targets from random joints through :func:`forward`; every real branch value must
    reproduce its target through :func:`forward` to ``tol``, and the generating joints must
    be among the branches. ``free``: free joint name -> its column (passed as inputs)."""
    rng = np.random.default_rng(seed)
    q = sample_joints(table, n, rng)
    targets = forward(table, q)
    inputs = {name: q[:, col] for name, col in (free or {}).items()}
    got = solution.evaluate(targets, inputs)
    assert got.shape[0] == n
    columns = [table.variables.index(u.name) for u in solution.unknowns]
    angle = [table.rows[c].kind == "R" for c in columns]
    real, worst = [], 0.0
    found = np.zeros(n, dtype=bool)
    for b in range(got.shape[1]):
        ok = ~np.isnan(got[:, b, 0])
        real.append(int(ok.sum()))
        if not ok.any():
            continue
        trial = q[ok].copy()
        trial[:, columns] = got[ok, b, :]
        err = relative_error(forward(table, trial), targets[ok])
        worst = max(worst, float(err.max()))
        diff = got[ok, b, :] - q[ok][:, columns]
        for k, is_angle in enumerate(angle):
            if is_angle:
                diff[:, k] = np.angle(np.exp(1j * diff[:, k]))
        hit = np.abs(diff).max(axis=1) < 1e-6
        idx = np.flatnonzero(ok)
        found[idx[hit]] = True
    assert worst < tol, f"largest forward-kinematics error {worst:.2e}"
    return BranchReport(got.shape[1], real, worst, int(found.sum()))

"""The kernels of one linkage at many parameter vectors at once: one design per row.

The compiled linkage's generated straight-line code reads its parameter-dependent constants
from a flat list; bound to per-row arrays instead of numbers, the same code evaluates every
design of a batch in one call. Rows of the coordinate arrays given to :meth:`Bound.system`
carry one extra last column, the row's index into the bound designs, so that a batched
Newton solve (:func:`linkc.numeric.core.newton`) may work on any subset of rows.

Shapes: ``P`` (R, number of simple parameters); ``x`` (r, n) coordinates, ``xe`` (r, n + 1)
coordinates plus design index; link transforms ``T_ground_link`` (r, L, 4, 4).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from linkc.compiler.model import DROPPED_TOL, Linkage
from linkc.errors import CompileError, Location


class Bound:
    """The kernels of ``linkage`` bound to the designs ``P`` (R, P)."""

    def __init__(self, linkage: Linkage, P: np.ndarray) -> None:
        self.lk = linkage
        self.P = np.asarray(P, dtype=float).reshape(-1, len(linkage.parameter_names))
        self.n = len(linkage.coordinates)
        if linkage.pose_system is None:
            raise CompileError(f"{linkage.name} has no generated pose kernel",
                               Location(linkage.path))
        mats, scalars = linkage.kernel.constants_batch(self.P)
        self._c = _columns(mats.reshape(self.P.shape[0], -1))
        self._s = _columns(scalars)
        pattern = linkage.pose_system.pattern
        self._flat = pattern[:, 0] * (self.n + 1) + pattern[:, 1]
        self._flat_n = pattern[:, 0] * self.n + pattern[:, 1]

    @property
    def rows(self) -> int:
        return int(self.P.shape[0])

    def consts(self, ids: np.ndarray) -> tuple[list, list]:
        """The generated kernels' constants of designs ``ids`` (r,): numbers where every
        design agrees, else (r,) arrays."""
        return ([v[ids] if isinstance(v, np.ndarray) else v for v in self._c],
                [v[ids] if isinstance(v, np.ndarray) else v for v in self._s])

    def system(self, xe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F (r, m), J (r, m, n + 1))`` of the pose system (selected closure rows, then
        the implicit equations) at rows ``xe`` (coordinates plus design index)."""
        return self.evaluate(xe[:, :-1], xe[:, -1].astype(np.intp), self.n + 1)

    def evaluate(self, x: np.ndarray, ids: np.ndarray | None, width: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """``(F (r, m), J (r, m, width))`` at coordinates ``x`` (r, n) of designs ``ids``
        (None: every design, in order); J's columns past n are zero."""
        lk = self.lk
        width = self.n if width is None else width
        r = x.shape[0]
        if ids is None:
            ids = np.arange(r)
            consts = (self._c, self._s)
        else:
            consts = None
        pad = r == 1  # the generated code's one-row path works on floats
        if pad:
            x, ids, consts = np.concatenate([x, x]), np.concatenate([ids, ids]), None
        f, vals = lk.pose_system.evaluate_sparse(x, consts or self.consts(ids))
        if pad:
            f, vals, x, ids = f[:1], vals[:1], x[:1], ids[:1]
        flat = self._flat if width == self.n + 1 else self._flat_n
        jac = np.zeros((r, f.shape[1] * width))
        jac[:, flat] = vals
        jac = jac.reshape(r, f.shape[1], width)
        if lk.implicit is not None:
            fi, ji = lk.implicit.fn(x, self.P[ids].T)
            f = np.concatenate([f, fi], axis=1)
            if width > self.n:
                ji = np.concatenate([ji, np.zeros((r, ji.shape[1], width - self.n))], axis=2)
            jac = np.concatenate([jac, ji], axis=1)
        return f, jac

    def forward(self, x: np.ndarray, ids: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """``T_ground_link`` (r, L, 4, 4) and each loop's relative marker pose E (r, 4, 4)
        at coordinates ``x`` (r, n) of designs ``ids``."""
        ps = self.lk.pose_system
        r = x.shape[0]
        pad = r == 1
        xx = np.concatenate([x, x]) if pad else x
        ii = np.concatenate([ids, ids]) if pad else ids
        out = ps.forward_fn(xx, self.consts(ii))[:r]
        blocks = out.reshape(r, ps.n_links + ps.n_loops, 12)
        t = np.zeros((r, ps.n_links + ps.n_loops, 4, 4))
        t[:, :, :3, :3] = blocks[:, :, :9].reshape(r, -1, 3, 3)
        t[:, :, :3, 3] = blocks[:, :, 9:]
        t[:, :, 3, 3] = 1.0
        return t[:, : ps.n_links], [t[:, ps.n_links + i] for i in range(ps.n_loops)]

    def invalid(self, x: np.ndarray, ids: np.ndarray, es: list[np.ndarray]) -> np.ndarray:
        """(r,) True where ``x`` solves the selected equations but is no assembly (a
        flipped joint axis, an equation dropped as redundant that does not hold), or where
        the implicit equations or the full closure residual are not small."""
        bad = self.lk.false_roots(x, None, es)  # type: ignore[arg-type]
        tol = DROPPED_TOL * max(1.0, self.lk.length_scale)
        return bad | ~(self.residual(x, ids, es) < tol)

    def residual(self, x: np.ndarray, ids: np.ndarray, es: list[np.ndarray]) -> np.ndarray:
        """(r,) max abs loop-closure error of every generated equation (model units) and
        implicit equation, as :meth:`Linkage.residual_batch` per design."""
        from linkc.compiler.constraints import generated_equations

        lk = self.lk
        res = np.zeros(x.shape[0])
        for lp, e in zip(lk.loops, es, strict=True):
            eqs = generated_equations(lp.joint_type)
            if eqs:
                vals = e[:, [q.i for q in eqs], [q.j for q in eqs]]
                res = np.maximum(res, np.max(np.abs(vals), axis=1))
        if lk.implicit is not None and lk.implicit.equations:
            fi, _ = lk.implicit.fn(x, self.P[ids].T)
            res = np.maximum(res, np.max(np.abs(fi), axis=1))
        return res

    def variables(self, x: np.ndarray, es: list[np.ndarray]) -> dict[str, np.ndarray]:
        """Every joint variable (tree pairs, closing pairs from the loop poses) and implicit
        variable at rows ``x`` (r, n), name -> (r,), in pair definition order."""
        return self.lk.variable_columns(x, es)

    @cached_property
    def scale(self) -> np.ndarray:
        """Column scales of ``xe`` (the linkage's, then 1 for the design index)."""
        return np.concatenate([self.lk.col_scale, [1.0]])


def _columns(values: np.ndarray) -> list:
    """Columns of ``values`` (R, K): a number where every row agrees, else the (R,) column."""
    if values.shape[1] == 0:
        return []
    same = np.all(values == values[:1], axis=0)
    return [float(values[0, k]) if same[k] else np.ascontiguousarray(values[:, k])
            for k in range(values.shape[1])]

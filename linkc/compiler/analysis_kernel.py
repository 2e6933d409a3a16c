"""The compile-time closure kernel: every loop's full closure rows, generated once.

The analysis of the loops (assembly, samples, ranks, the redundancy check) evaluates
residuals and Jacobians of row subsets many times at the structure's parameters; one
generated straight-line kernel of all full rows serves them all (dense Jacobians for the
rank decisions, sparse ones for the block solver).
"""

from __future__ import annotations

import numpy as np

from linkc.compiler import constraints as cons
from linkc.compiler.structure import KinematicStructure


class AnalysisKernel:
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

"""The parameter-dependent constants of a kernel as one picklable callable.

``KernelConstants(p)`` maps simple parameter values ``p`` (P,) to the constant 4x4 matrices
(joint markers, the placement; model units) and the scalar joint offsets: the numbers known
at compile time (``base``) with the entries that depend on parameters filled in by generated
numpy code. The sympy constants are kept :class:`~linkc.compiler.serial.Deferred`: they are
only needed to locate a constant that has no finite value.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from linkc.compiler.serial import Deferred, NumpyFunction
from linkc.compiler.values import checked_constants
from linkc.errors import Location


class KernelConstants:
    """``p (P,) -> (matrices, scalars)``, checked finite (a located :class:`CompileError`
    at the pair of the first constant that is not); ``batch(ps (N, P))`` for many."""

    def __init__(self, base: list[np.ndarray], where: list[tuple[int, int, int]],
                 fn: NumpyFunction | None, owners: Sequence[tuple[str, Location]],
                 symbolic: Deferred) -> None:
        self.base, self.where, self.fn = base, where, fn
        self.owners = tuple(owners)
        #: (sympy constants in order: matrices then scalars, the parameter symbols)
        self.symbolic = symbolic

    def raw(self, p: np.ndarray) -> tuple[list[np.ndarray], list[float]]:
        """The constants at ``p``, unchecked."""
        values = [float(v) for v in self.fn(*p)] if self.fn is not None else []
        n_entries = len(self.where)
        ms = [a.copy() for a in self.base]
        for (m, i, j), v in zip(self.where, values[:n_entries], strict=True):
            ms[m][i, j] = v
        return ms, values[n_entries:]

    def __call__(self, p: np.ndarray) -> tuple[list[np.ndarray], list[float]]:
        return checked_constants(self.raw, p, _LazyEntries(self.symbolic, 0),
                                 _LazyEntries(self.symbolic, 1), self.owners.__getitem__)

    def batch(self, ps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows of parameter vectors ``ps`` (N, P) -> matrices (N, M, 4, 4) and scalar
        offsets (N, S), the same numbers as a call row by row."""
        rows = ps.shape[0]
        base, n_entries = self.base, len(self.where)
        ms = np.repeat(np.stack(base)[None] if base else np.zeros((1, 0, 4, 4)), rows, 0)
        values = self.fn(*ps.T) if self.fn is not None else []
        cols = [np.broadcast_to(np.asarray(v, dtype=float), (rows,)) for v in values]
        for (m, i, j), v in zip(self.where, cols[:n_entries], strict=True):
            ms[:, m, i, j] = v
        scalars = np.stack(cols[n_entries:], axis=1) if len(cols) > n_entries else (
            np.zeros((rows, 0)))
        return ms, scalars


class _LazyEntries(Sequence[Any]):
    """Item ``k`` of a deferred tuple, unpickled only when a failure is located."""

    def __init__(self, deferred: Deferred, k: int) -> None:
        self._deferred, self._k = deferred, k

    def _items(self) -> Sequence[Any]:
        return self._deferred.get()[self._k]

    def __getitem__(self, i: Any) -> Any:
        return self._items()[i]

    def __len__(self) -> int:
        return len(self._items())

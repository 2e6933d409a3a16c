"""Closed-form time derivatives of the loop variables (the manual's ``ToTimeDependentLinkage``).

The non-redundant closure equations ``F(q) = 0`` (and the implicit equations) are
differentiated in time symbolically: with the total-derivative operator
``D e = sum_k sum_i de/dq_i^(k) q_i^(k+1)`` the k-th derivative ``D^k F = 0`` is linear in
the k-th derivatives, with the constraint Jacobian ``J = dF/dq`` as coefficient matrix:
``J_loop q_loop^(k) = -(D^k F with q_loop^(k) = 0)`` (``J_loop q' = -J_drive q'_drive`` at
k = 1, ``J q'' = -J' q'`` at k = 2). The solution is written in closed form (Cramer's rule,
``adj(J_loop) rhs / det(J_loop)``) over the Jacobian entries and right-hand sides, which
are evaluated through ``sympy.cse``-reduced generated code. Linkages with more than
``MAX_CRAMER`` loop unknowns keep the closed-form entries but solve the linear system
numerically per pose.

Derivative symbols are named with primes (``theta2'``, ``theta2''``); they cannot clash
with model names. Derived parameters stay symbols (their values are inputs).
"""

from __future__ import annotations

import weakref
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy

from linkc.compiler.implicit import derivative_symbols, total_derivative
from linkc.expr import symbol

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage

MAX_CRAMER = 4


_CACHE: weakref.WeakKeyDictionary[Any, dict[int, ClosedFormRates]] = weakref.WeakKeyDictionary()


def closed_form_rates(linkage: Linkage, order: int) -> ClosedFormRates:
    """The closed-form derivatives of ``linkage`` up to ``order`` (built once, cached)."""
    cache = _CACHE.setdefault(linkage, {})
    hit = cache.get(order)
    if hit is None:
        hit = cache[order] = ClosedFormRates(linkage, order)
    return hit


class ClosedFormRates:
    """Symbolic time derivatives of a linkage's loop (and implicit) variables.

    ``equations``: the constraint expressions F (== 0); ``unknowns``: loop + implicit
    variables (``linkage.unknown_index`` order); ``drivers``: the other coordinates.
    """

    def __init__(self, linkage: Linkage, order: int) -> None:
        self.linkage = linkage
        self.order = order
        self.xs = [symbol(n) for n in linkage.coordinates]
        self.ds = derivative_symbols(linkage.coordinates, order)
        self.params = [symbol(n) for n in linkage.parameter_names]
        self.derived = [symbol(n) for n in linkage.derived]
        eqs: list[sympy.Expr] = []
        for k in range(len(linkage.loops)):
            eqs += linkage.symbolic.equations(k)
        if linkage.implicit is not None:
            eqs += list(linkage.implicit.equations)
        self.equations = eqs
        self.u = [int(i) for i in linkage.unknown_index]
        self.unknowns = [linkage.coordinates[i] for i in self.u]
        self.jacobian = sympy.Matrix(eqs).jacobian([self.xs[i] for i in self.u]) \
            if eqs else sympy.zeros(0, 0)
        # D^k F, k = 1..order
        levels: list[list[sympy.Expr]] = []
        cur = eqs
        for _ in range(order):
            cur = [total_derivative(e, self.xs, self.ds) for e in cur]
            levels.append(cur)
        self._differentiated = levels

    def rhs(self, k: int) -> list[sympy.Expr]:
        """Right-hand side of ``J_loop q_loop^(k) = rhs``: ``-(D^k F)`` at ``q_loop^(k) = 0``."""
        zero = {self.ds[k - 1][i]: sympy.S.Zero for i in self.u}
        return [-e.xreplace(zero) for e in self._differentiated[k - 1]]

    @cached_property
    def _generic(self) -> tuple[list[sympy.Symbol], list[sympy.Symbol], list[sympy.Expr] | None]:
        """Cramer's rule for a generic n x n system ``A y = b`` (None when n > MAX_CRAMER)."""
        n = len(self.u)
        a = sympy.Matrix(n, n, lambda i, j: sympy.Symbol(f"a_{i}_{j}"))
        b = sympy.Matrix(n, 1, lambda i, j: sympy.Symbol(f"b_{i}"))
        flat_a = list(a)
        flat_b = list(b)
        if n > MAX_CRAMER:
            return flat_a, flat_b, None
        det = a.det(method="berkowitz")
        sol = list(a.adjugate(method="berkowitz") * b / det)
        return flat_a, flat_b, sol

    def formulas(self, k: int) -> dict[str, sympy.Expr]:
        """The closed-form k-th derivative of each unknown (sympy; may be large: the
        Jacobian entries and right-hand sides substituted into Cramer's rule)."""
        flat_a, flat_b, sol = self._generic
        if sol is None:
            raise ValueError(f"more than {MAX_CRAMER} loop unknowns: no closed form is built")
        subs = dict(zip(flat_a, list(self.jacobian), strict=True))
        subs.update(zip(flat_b, self.rhs(k), strict=True))
        return {name: s.xreplace(subs) for name, s in zip(self.unknowns, sol, strict=True)}

    def cse(self, k: int) -> tuple[list[tuple[sympy.Symbol, sympy.Expr]], list[sympy.Expr]]:
        """``sympy.cse`` of the Jacobian entries and the k-th right-hand side."""
        return sympy.cse([*list(self.jacobian), *self.rhs(k)])

    def _args(self, k: int) -> list[sympy.Symbol]:
        args = list(self.xs)
        for level in self.ds[:k]:
            args += level
        return args + self.params + self.derived

    @cached_property
    def _evaluators(self) -> list[tuple[Any, Any]]:
        """Per order: (entries fn(args) -> [J..., rhs...], solution fn(a..., b...) or None)."""
        flat_a, flat_b, sol = self._generic
        solve = sympy.lambdify([*flat_a, *flat_b], sol, modules="numpy") if sol else None
        out = []
        for k in range(1, self.order + 1):
            entries = sympy.lambdify(self._args(k), [*list(self.jacobian), *self.rhs(k)],
                                     modules="numpy", cse=True)
            out.append((entries, solve))
        return out

    def derived_values(self, p: np.ndarray) -> list[float]:
        subs = {s: sympy.Float(float(v)) for s, v in zip(self.params, p, strict=True)}
        full = self.linkage.symbolic.derived_substitution
        return [float(full[s].xreplace(subs)) for s in self.derived]

    def evaluate(self, xd: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Fill the unknown columns of the derivative stack ``xd`` (order+1, N, n) (see
        :func:`linkc.numeric.rates.coordinate_derivatives`), order by order."""
        xd = np.array(xd, dtype=float)
        order = xd.shape[0] - 1
        if order > self.order:
            raise ValueError(f"built for order {self.order}, asked for {order}")
        n_frames, n = xd.shape[1], len(self.u)
        if n == 0:
            return xd
        consts = [*map(float, p), *self.derived_values(p)]
        m = len(self.u)
        for k in range(1, order + 1):
            entries, solve = self._evaluators[k - 1]
            cols = [xd[j, :, i] for j in range(k + 1) for i in range(xd.shape[2])]
            vals = [np.broadcast_to(np.asarray(v, dtype=float), (n_frames,))
                    for v in entries(*cols, *consts)]
            if solve is not None:
                y = solve(*vals)
                xd[k][:, self.u] = np.stack(
                    [np.broadcast_to(np.asarray(v, dtype=float), (n_frames,)) for v in y],
                    axis=1)
            else:
                a = np.stack(vals[: m * m], axis=1).reshape(n_frames, m, m)
                b = np.stack(vals[m * m:], axis=1)
                xd[k][:, self.u] = np.linalg.solve(a, b[:, :, None])[:, :, 0]
        return xd

"""Implicit derived parameters (DerivedParametersB): equations solved with the loops.

The equations ``g(x, p) = 0`` of the model's ``implicit:`` blocks determine the implicit
variables together with the loop-closure equations. They are compiled once into batched
numpy functions (residual and Jacobian over every coordinate) and, on demand, into their
total time derivatives (for rates). Also the two sympy helpers for time derivatives that the
numeric rates and the closed-form rates share.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.compiler.serial import Deferred, lambdify_numpy
from linkc.errors import CompileError, Location

if TYPE_CHECKING:  # pragma: no cover - typing only
    import sympy

    from linkc.compiler.resolved import ImplicitBlock

# sympy is imported inside the functions: a linkage loaded from the compile cache evaluates
# its implicit equations through generated numpy code only (the equations are deferred)


def derivative_symbols(names: Sequence[str], order: int) -> list[list[sympy.Symbol]]:
    """``out[k-1][i]``: the symbol of the k-th time derivative of ``names[i]`` (primes:
    ``theta2'``, which cannot clash with model names)."""
    import sympy

    return [[sympy.Symbol(n + "'" * k, real=True) for n in names] for k in range(1, order + 1)]


def total_derivative(expr: sympy.Expr, xs: Sequence[sympy.Symbol],
                     ds: Sequence[Sequence[sympy.Symbol]]) -> sympy.Expr:
    """Time derivative of ``expr`` whose coordinates ``xs`` and their derivative symbols
    ``ds`` (as from :func:`derivative_symbols`) depend on time; other symbols are constant."""
    import sympy

    levels = [list(xs), *[list(d) for d in ds]]
    free = expr.free_symbols
    out = sympy.S.Zero
    for k in range(len(levels) - 1):
        for s, nxt in zip(levels[k], levels[k + 1], strict=True):
            if s in free:
                out += sympy.diff(expr, s) * nxt
    return out


class ImplicitSystem:
    """The implicit equations of a linkage: ``fn(x (N, n), p (P,)) -> (F (N, m), J (N, m,
    n))`` over every coordinate; ``equations`` are sympy expressions (each ``== 0``) of the
    coordinates and simple parameters."""

    def __init__(self, variables: tuple[str, ...], equations: tuple[sympy.Expr, ...],
                 coordinates: tuple[str, ...], parameters: tuple[str, ...],
                 location: Location | None = None) -> None:
        import sympy

        from linkc.expr import symbol

        self.variables = variables
        self._equations = Deferred(tuple(equations))
        self.n_equations = len(equations)
        self.coordinates = coordinates
        self.parameters = parameters
        xs = [symbol(c) for c in coordinates]
        ps = [symbol(c) for c in parameters]
        jac = sympy.Matrix(list(equations)).jacobian(xs)
        #: (row, coordinate) of the Jacobian's structurally non-zero entries
        self.pattern = np.array([(i, j) for i in range(jac.rows) for j in range(jac.cols)
                                 if jac[i, j] != 0], dtype=np.int64).reshape(-1, 2)
        self._f = lambdify_numpy([*xs, *ps], list(equations), cse=True)
        self._j = lambdify_numpy([*xs, *ps], jac.tolist(), cse=True)
        if location is not None:  # numpy failures are located errors
            from linkc.compiler.values import guarded

            self._f = guarded(self._f, "the implicit equations", location)
            self._j = guarded(self._j, "the implicit equations", location)
        self._derivatives: dict[int, Callable[..., Any]] = {}

    @property
    def equations(self) -> tuple[sympy.Expr, ...]:
        """The equations (each ``== 0``), sympy."""
        return self._equations.get()

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_derivatives"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._derivatives = {}

    def fn(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (N, m) and Jacobian (N, m, n) at coordinates ``x`` (N, n)."""
        n, m = len(self.coordinates), self.n_equations
        cols = [x[:, i] for i in range(n)]
        shape = x.shape[:1]
        f = np.stack([np.broadcast_to(np.asarray(v, float), shape)
                      for v in self._f(*cols, *p)], axis=1)
        jv = self._j(*cols, *p)
        out = np.empty((x.shape[0], m, n))
        for i in range(m):
            for j in range(n):
                out[:, i, j] = np.broadcast_to(np.asarray(jv[i][j], float), shape)
        return f, out

    def derivative_function(self, order: int) -> Callable[..., Any]:
        """The ``order``-th total time derivative of the equations, lambdified over
        (coordinates, their derivatives of orders 1..order, simple parameters)."""
        fn = self._derivatives.get(order)
        if fn is None:
            import sympy

            from linkc.expr import symbol

            xs = [symbol(c) for c in self.coordinates]
            ds = derivative_symbols(self.coordinates, order)
            exprs = list(self.equations)
            for _ in range(order):
                exprs = [total_derivative(e, xs, ds) for e in exprs]
            args = [*xs, *[s for level in ds for s in level],
                    *[symbol(c) for c in self.parameters]]
            fn = self._derivatives[order] = sympy.lambdify(args, exprs, modules="numpy",
                                                           cse=True)
        return fn


def implicit_system(blocks: Sequence[ImplicitBlock], coordinates: Sequence[str],
                    parameters: Sequence[str], derived: dict[sympy.Symbol, sympy.Expr]
                    ) -> ImplicitSystem | None:
    """The compiled implicit system (``None`` without ``implicit:`` blocks); ``derived``
    expands derived parameters into simple ones. Raises a located :class:`CompileError` when
    an equation uses a name that is neither a parameter nor a tree or implicit variable."""
    if not blocks:
        return None
    from linkc.expr import as_expr, symbol

    allowed = {symbol(c) for c in coordinates} | {symbol(p) for p in parameters}
    eqs = []
    for blk in blocks:
        for e in blk.equations:
            full = as_expr(e).xreplace(derived)
            extra = {s for s in full.free_symbols if s not in allowed}
            if extra:
                names = ", ".join(sorted(map(str, extra)))
                raise CompileError(f"implicit equation uses {names}: only parameters, tree "
                                   "joint variables and implicit variables may appear "
                                   "(not the variables of loop-closing pairs)", blk.location)
            eqs.append(full)
    return ImplicitSystem(tuple(v for blk in blocks for v in blk.variables), tuple(eqs),
                          tuple(coordinates), tuple(parameters), blocks[0].location)

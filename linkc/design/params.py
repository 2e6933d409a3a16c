"""Expressions of the parameters evaluated for many designs at once."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from linkc.compiler.model import Linkage


def parameter_function(linkage: Linkage, exprs: Sequence[Any]
                       ) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(P (R, P)) -> (R, len(exprs))``: sympy expressions of the simple and derived
    parameters (derived ones expanded) evaluated for every design row of ``P``."""
    import sympy

    from linkc.expr import as_expr, symbol

    derived = {symbol(k): as_expr(v) for k, v in linkage.derived.items()}
    params = [symbol(n) for n in linkage.parameter_names]
    safe = [sympy.Symbol(f"p{i}", real=True) for i in range(len(params))]
    ren = dict(zip(params, safe, strict=True))
    full = []
    for e in exprs:
        e = as_expr(e)
        for _ in range(len(derived) + 1):  # derived parameters may use earlier ones
            if not (e.free_symbols & set(derived)):
                break
            e = e.xreplace(derived)
        full.append(e.xreplace(ren))
    fn = sympy.lambdify(safe, full, modules="numpy") if full else None

    def evaluate(P: np.ndarray) -> np.ndarray:
        rows = P.shape[0]
        if fn is None:
            return np.zeros((rows, 0))
        values = fn(*np.asarray(P, dtype=float).T)
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), (rows,))
                         for v in values], axis=1)

    return evaluate


def expression_function(names: Sequence[str], expr: Any) -> Callable[..., np.ndarray]:
    """``fn(*arrays)``: a sympy expression of ``names`` evaluated elementwise on arrays."""
    import sympy

    from linkc.expr import symbol

    safe = [sympy.Symbol(f"v{i}", real=True) for i in range(len(names))]
    ren = {symbol(n): s for n, s in zip(names, safe, strict=True)}
    fn = sympy.lambdify(safe, expr.xreplace(ren), modules="numpy")

    def evaluate(*arrays: np.ndarray) -> np.ndarray:
        shape = np.broadcast_shapes(*(np.shape(a) for a in arrays)) if arrays else ()
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(fn(*arrays), dtype=float), shape).copy()

    return evaluate

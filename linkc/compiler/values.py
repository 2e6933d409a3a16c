"""Numbers of a model checked where the model's text is still known (issue 15).

Every simple and derived parameter must have a finite real value, and the numeric
constants of the kinematic kernel (joint markers and offsets, evaluated by numpy) must be
finite. A failure (an overflow, a division by zero, a complex value, an argument numpy
cannot take) is a :class:`CompileError` located at the parameter or the pair, instead of a
traceback or a NaN that surfaces later as a confusing failure.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.errors import CompileError, LinkcError, Location, quote

if TYPE_CHECKING:  # pragma: no cover - typing only
    import sympy

    from linkc.compiler.resolved import ResolvedModel

# sympy and linkc.expr are imported inside the functions that need them: the checked
# constants run on every pose, also of a linkage loaded from the compile cache without sympy


def _number(expr: Any) -> float | str:
    """``float(expr)``, or why there is none ("not finite", "complex", ...)."""
    import sympy

    if isinstance(expr, sympy.Basic) and expr.has(sympy.zoo, sympy.nan):
        return "it is undefined (division by zero?)"
    try:
        value = float(expr)
    except (TypeError, ValueError):
        return "it has no real value (complex or undefined)"
    except (OverflowError, ZeroDivisionError, ArithmeticError):
        return "it overflows"
    except Exception as exc:  # noqa: BLE001 - sympy raises many kinds on extreme values
        return f"it cannot be evaluated ({type(exc).__name__})"
    if math.isnan(value):
        return "it is undefined (division by zero?)"
    if not math.isfinite(value):
        return "it is not finite (it overflows the floating-point range)"
    return value


def parameter_values(model: ResolvedModel, syms: Sequence[sympy.Symbol]) -> np.ndarray:
    """Values of the simple parameters (in ``syms`` order) after checking that every simple
    and derived parameter has a finite real value."""
    import sympy

    from linkc.expr import as_expr, symbol

    vals: dict[sympy.Symbol, float] = {}
    subs: dict[sympy.Symbol, sympy.Float] = {}
    for s, (name, expr) in zip(syms, model.parameters.items(), strict=True):
        e = as_expr(expr).xreplace(subs)
        where = model.location_of(f"parameters.{name}")
        if e.free_symbols:
            raise CompileError(f"parameter {name!r} must have a numeric value", where)
        vals[s] = _checked(e, f"parameter {name!r}", where)
        subs[s] = sympy.Float(vals[s])
    for name, expr in model.derived.items():
        e = as_expr(expr).xreplace(subs)
        if e.free_symbols:  # names the compiler reports itself (joint variables ...)
            continue
        value = _checked(e, f"derived parameter {name!r}", model.location_of(f"derived.{name}"))
        subs[symbol(name)] = sympy.Float(value)
    return np.array([vals[s] for s in syms], dtype=float)


def _checked(expr: Any, what: str, where: Location) -> float:
    value = _number(expr)
    if isinstance(value, str):
        raise CompileError(f"{what} has no usable value: {value}", where)
    return value


def checked_constants(
    evaluate: Callable[[np.ndarray], tuple[list[np.ndarray], list[float]]],
    p: np.ndarray,
    entries: Sequence[Any],
    params: Sequence[sympy.Symbol],
    locate: Callable[[int], tuple[str, Location]],
) -> tuple[list[np.ndarray], list[float]]:
    """``evaluate(p)`` (the kernel's lambdified constants), checked: an exception or a
    non-finite number is a :class:`CompileError` at the pair of the first constant that
    fails on its own (``entries``: the sympy constants in order; ``locate(i)``: the pair
    name and location of constant ``i``)."""
    with np.errstate(all="ignore"):
        try:
            mats, scalars = evaluate(p)
            ok = all(np.all(np.isfinite(m)) for m in mats) and bool(
                np.all(np.isfinite(scalars)))
        except Exception:  # noqa: BLE001 - numpy/lambdify raise many kinds
            ok = False
    if ok:
        return mats, scalars
    index, reason = _first_failure(entries, params, p)
    name, where = locate(index)
    raise CompileError(f"a joint marker or offset of pair {quote(name)} has no finite value "
                       f"at these parameter values: {reason}", where)


def linalg_boundary(kind: type[LinkcError]) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorate a function of a model or linkage (its first argument, which has ``path``):
    a ``LinAlgError`` inside (LAPACK on numbers that overflowed) becomes ``kind``, located at
    the file, instead of a traceback (issue 15)."""

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def call(subject: Any, *args: Any, **kwargs: Any) -> Any:
            try:
                return fn(subject, *args, **kwargs)
            except np.linalg.LinAlgError as exc:
                raise kind(f"a numerical failure ({exc}): are the lengths or angles too "
                           "large?", Location(str(getattr(subject, "path", "<input>")))) from None

        return call

    return decorate


def guarded(fn: Callable[..., Any], what: str, where: Location) -> Callable[..., Any]:
    """``fn`` (a lambdified numpy function of the model's expressions) whose exceptions are
    a :class:`CompileError` at ``where``: numpy cannot take some values sympy accepts (an
    integer beyond 64 bits, ...). Picklable when ``fn`` is."""
    return _Guarded(fn, what, where)


class _Guarded:
    def __init__(self, fn: Callable[..., Any], what: str, where: Location) -> None:
        self.fn, self.what, self.where = fn, what, where

    def __call__(self, *args: Any) -> Any:
        try:
            return self.fn(*args)
        except (TypeError, ValueError, ArithmeticError, AttributeError) as exc:
            raise CompileError(f"{self.what} cannot be evaluated in floating point "
                               f"({type(exc).__name__}: is a number too large?)",
                               self.where) from None


def _first_failure(entries: Sequence[Any], params: Sequence[sympy.Symbol],
                   p: np.ndarray) -> tuple[int, str]:
    """The first constant that fails alone, and why (numpy first, as the kernel does)."""
    import sympy

    from linkc.expr import as_expr

    values = dict(zip(params, (float(v) for v in p), strict=True))
    for i, entry in enumerate(entries):
        matrix = sympy.Matrix(entry) if not isinstance(entry, sympy.MatrixBase) else entry
        with np.errstate(all="ignore"):
            try:
                fn = sympy.lambdify(list(params), matrix, modules="numpy")
                numbers = np.asarray(fn(*p), dtype=float)
            except Exception as exc:  # noqa: BLE001
                return i, f"{type(exc).__name__} in floating point: is a number too large?"
        if not np.all(np.isfinite(numbers)):
            for item in matrix:
                why = _number(as_expr(item).xreplace(values))
                if isinstance(why, str):
                    return i, why
            return i, "it overflows the floating-point range"
    return 0, "it is not finite"

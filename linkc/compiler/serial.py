"""Serialising a compiled :class:`~linkc.compiler.model.Linkage` (for the compile cache).

- :func:`dumps` / :func:`loads`: pickle with two reductions of our own: a
  ``MappingProxyType`` (:func:`linkc.compiler.immutable.frozen`) goes as its dict and comes
  back as a proxy of it, a read-only array comes back read-only.
- :class:`NumpyFunction`: a lambdified numpy function kept with its generated source; it
  pickles as that source and is compiled again on load (no sympy needed). The source holds
  generated identifiers, numbers and numpy function names only (sympy's printer), never user
  text.
- :class:`Deferred`: a value pickled on its own and unpickled on first use, so that what
  holds sympy expressions (the resolved model, symbolic constants) is not even imported
  on the numeric paths.

Only the standard library and numpy here; sympy is imported by the objects that need it.
"""

from __future__ import annotations

import builtins
import io
import pickle
import types
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from linkc.compiler import immutable

PROTOCOL = 5


class _Pickler(pickle.Pickler):
    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, types.MappingProxyType):
            return _proxy, (dict(obj),)
        if isinstance(obj, np.ndarray) and not obj.flags.writeable:
            return immutable.readonly, (np.array(obj), obj.dtype)
        return NotImplemented


def _proxy(items: dict[Any, Any]) -> types.MappingProxyType:
    return types.MappingProxyType(items)


def dumps(value: Any) -> bytes:
    """``value`` pickled (mapping proxies and read-only arrays kept as such)."""
    buf = io.BytesIO()
    _Pickler(buf, protocol=PROTOCOL).dump(value)
    return buf.getvalue()


def loads(data: bytes) -> Any:
    return pickle.loads(data)


class Deferred:
    """A value unpickled on first :meth:`get` (pickled on its own when stored)."""

    __slots__ = ("_data", "_value", "_loaded")

    def __init__(self, value: Any = None, data: bytes | None = None) -> None:
        self._value, self._data, self._loaded = value, data, data is None

    def get(self) -> Any:
        if not self._loaded:
            self._value, self._loaded = loads(self._data), True
        return self._value

    def __reduce__(self) -> tuple[Any, ...]:
        data = self._data if self._data is not None else dumps(self._value)
        return _deferred, (data,)


def _deferred(data: bytes) -> Deferred:
    return Deferred(data=data)


# ------------------------------------------------------------------ lambdified functions
_NAMESPACE: dict[str, Any] | None = None


def numpy_namespace() -> dict[str, Any]:
    """The names sympy's numpy printer uses (as ``lambdify(modules="numpy")`` binds them)."""
    global _NAMESPACE
    if _NAMESPACE is None:
        ns: dict[str, Any] = {}
        ns.update({k: v for k, v in vars(np).items() if not k.startswith("__")})
        ns.update({k: v for k, v in vars(np.linalg).items() if not k.startswith("_")})
        ns.update({"I": 1j, "numpy": np, "builtins": builtins, "range": range})
        _NAMESPACE = ns
    return _NAMESPACE


def _names(code: types.CodeType) -> set[str]:
    out = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            out |= _names(const)
    return out


class NumpyFunction:
    """A generated numpy function and its source; ``portable`` when the source compiled in
    :func:`numpy_namespace` binds every name to the same object as at generation (only then
    is it pickled; otherwise pickling raises and the linkage is not cached)."""

    def __init__(self, source: str, name: str, fallback: Callable[..., Any] | None = None,
                 ) -> None:
        self.source, self.name = source, name
        code = compile(source, f"<linkc generated {name}>", "exec")
        fcode = next(k for k in code.co_consts if isinstance(k, types.CodeType))
        self._fn = types.FunctionType(fcode, numpy_namespace())
        self.portable = True
        if fallback is not None:
            ns, was = numpy_namespace(), fallback.__globals__
            for n in _names(fcode):
                if n in was and ns.get(n) is not was[n]:
                    self.portable = False
                    self._fn = fallback
                    break

    def __call__(self, *args: Any) -> Any:
        return self._fn(*args)

    def __reduce__(self) -> tuple[Any, ...]:
        if not self.portable:
            raise pickle.PicklingError(f"{self.name}: not portable generated code")
        return NumpyFunction, (self.source, self.name)


def lambdify_numpy(args: Sequence[Any], exprs: Any, *, cse: bool = True) -> NumpyFunction:
    """``sympy.lambdify(args, exprs, modules="numpy", cse=cse)`` kept with its source."""
    import inspect

    import sympy

    fn = sympy.lambdify(list(args), exprs, modules="numpy", cse=cse)
    return NumpyFunction(inspect.getsource(fn), fn.__name__, fallback=fn)

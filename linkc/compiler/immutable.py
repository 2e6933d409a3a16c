"""Deep immutability of compiled values (as trimesh does for its cached arrays).

``readonly`` gives a float or int array that cannot be written (``flags.writeable = False``;
a copy when the input is not already such an array); ``frozen`` turns nested dicts into
``MappingProxyType`` views and lists into tuples.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np


def readonly(a: Any, dtype: Any = float) -> np.ndarray:
    """A read-only array of ``a`` (copied unless it already is a read-only ``dtype`` array
    that owns its data)."""
    if (isinstance(a, np.ndarray) and a.dtype == dtype and not a.flags.writeable
            and a.base is None):
        return a
    out = np.array(a, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


def frozen(value: Any) -> Any:
    """A deep read-only copy: dicts become ``MappingProxyType``s, lists tuples."""
    if isinstance(value, MappingProxyType):
        return value
    if isinstance(value, Mapping):
        return MappingProxyType({k: frozen(v) for k, v in value.items()})
    if isinstance(value, list | tuple):
        return tuple(frozen(v) for v in value)
    return value

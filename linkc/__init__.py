"""linkc: a compiler and command-line toolchain for mechanical linkages.

The public API is imported lazily so that ``import linkc`` (and ``linkc --help``) does not
pull in sympy, numpy or scipy.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_API = {
    "load": "linkc.api",
    "compile_linkage": "linkc.api",
    "compile_file": "linkc.api",
    "solve_pose": "linkc.api",
    "forward": "linkc.api",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        import importlib

        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'linkc' has no attribute {name!r}")

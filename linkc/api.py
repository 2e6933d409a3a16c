"""The public Python API: load a model file, compile it, pose it.

    >>> import linkc
    >>> lk = linkc.compile_file("models/fourbar.yaml")
    >>> pose = linkc.solve_pose(lk, {"theta1": 0.5})
    >>> pose.variables["theta2"]
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from linkc.compiler.model import Linkage
from linkc.compiler.resolved import ResolvedModel
from linkc.numeric.pose import Pose, solve_pose

__all__ = ["Linkage", "Pose", "compile_file", "compile_linkage", "load", "solve_pose"]


def load(path: str | os.PathLike[str]) -> ResolvedModel:
    """Read, validate and resolve a model file (YAML or JSON). Raises LinkcError."""
    from linkc.compiler.load import load_model

    return load_model(path)


def compile_linkage(model: ResolvedModel) -> Linkage:
    """Compile a resolved model (see :mod:`linkc.compiler.compile`)."""
    from linkc.compiler.compile import compile_linkage as _compile

    return _compile(model)


def compile_file(
    path: str | os.PathLike[str], parameters: Mapping[str, float] | None = None
) -> Linkage:
    """Load and compile a model file. ``parameters`` override simple parameters: the
    reference pose is carried over to them by continuation (the assembly mode is kept)."""
    linkage = compile_linkage(load(path))
    if parameters:
        from linkc.numeric.reparam import with_parameters

        linkage = with_parameters(linkage, parameters)
    return linkage

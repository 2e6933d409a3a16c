"""The public Python API: load a model file, compile it, pose it.

    >>> import linkc
    >>> lk = linkc.compile_file("models/fourbar.yaml")
    >>> pose = linkc.solve_pose(lk, {"theta1": 0.5})
    >>> pose.variables["theta2"]
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np

from linkc.compiler.model import Linkage
from linkc.compiler.resolved import ResolvedModel
from linkc.numeric.pose import Pose, solve_pose

__all__ = ["Linkage", "Pose", "compile_file", "compile_linkage", "forward", "load",
           "solve_pose"]


def load(path: str | os.PathLike[str]) -> ResolvedModel:
    """Read, validate and resolve a model file (YAML or JSON). Raises LinkcError."""
    from linkc.compiler.load import load_model

    return load_model(path)


def compile_linkage(model: ResolvedModel) -> Linkage:
    """Compile a resolved model (see :mod:`linkc.compiler.compile`)."""
    from linkc.compiler.compile import compile_linkage as _compile

    return _compile(model)


def compile_file(
    path: str | os.PathLike[str], parameters: Mapping[str, float] | None = None, *,
    cache: bool = False,
) -> Linkage:
    """Load and compile a model file. ``parameters`` override simple parameters: the
    reference pose is carried over to them by continuation (the assembly mode is kept).
    ``cache=True``: through the compile cache under ``$XDG_CACHE_HOME/linkc``
    (:mod:`linkc.compiler.cache`; ``LINKC_NO_CACHE=1`` still turns it off)."""

    def build() -> Linkage:
        linkage = compile_linkage(load(path))
        if parameters:
            from linkc.numeric.reparam import with_parameters

            linkage = with_parameters(linkage, parameters)
        return linkage

    if not cache:
        return build()
    from linkc.compiler.cache import compile_cached

    options = {"api.parameters": sorted((str(k), float(v)) for k, v in (parameters or {}).items())}
    return compile_cached(path, options, build)


def forward(linkage: Linkage, x: np.ndarray, p: np.ndarray | None = None, *,
            out: np.ndarray | None = None) -> np.ndarray:
    """Batched forward kinematics: ``T_ground_link`` (N, L, 4, 4) for N rows of coordinates
    ``x`` (N, n), columns in ``linkage.coordinates`` order (radians, model lengths), links in
    ``linkage.links`` order, at parameters ``p`` (P,) in ``linkage.parameter_names`` order
    (default: the model's). Rows need not close the loops (use :func:`solve_pose` or the
    motion solver for that). ``out``: a preallocated float64 array (N, L, 4, 4) (any strides)
    that receives the result and is returned."""
    xs = np.asarray(x, dtype=float)
    if xs.ndim != 2 or xs.shape[1] != len(linkage.coordinates):
        raise ValueError(f"x must have shape (N, {len(linkage.coordinates)}), got {xs.shape}")
    ps = linkage.reference.p if p is None else np.asarray(p, dtype=float)
    if ps.shape != linkage.reference.p.shape:
        raise ValueError(f"p must have shape {linkage.reference.p.shape}, got {ps.shape}")
    shape = (xs.shape[0], len(linkage.links), 4, 4)
    if out is not None and (not isinstance(out, np.ndarray) or out.shape != shape
                            or out.dtype != np.float64):
        raise ValueError(f"out must be a float64 array of shape {shape}")
    target = np.empty(shape) if out is None else out
    if linkage.pose_system is not None:  # the generated kernel, written straight into it
        mats, scalars = linkage.kernel.constants(ps)
        return linkage.pose_system.links_into(xs, mats, scalars, target)
    target[...] = linkage.forward(xs, ps)[0]
    return target

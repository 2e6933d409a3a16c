"""The designs of a sweep: a grid of parameter values, or seeded Latin-hypercube samples.

A design space is described by a few numbers (ranges, counts, a seed) and generates the
parameter values of any index range wherever it runs, so that a chunk of work is sent as
``(first, stop)`` and never as an array of designs. Grid order is that of nested loops
with the first swept parameter outermost (``itertools.product``); samples are in the order
the seed generates them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from linkc.errors import ArgumentError


@dataclass(frozen=True)
class Axis:
    """Parameter ``name`` swept from ``start`` to ``end`` in ``count`` evenly spaced values
    (grid) or sampled in ``[start, end]`` (``count`` 0, Latin hypercube)."""

    name: str
    start: float
    end: float
    count: int = 0

    def values(self) -> np.ndarray:
        """The grid values (count,): ``start`` alone when count is 1."""
        if self.count == 1:
            return np.array([self.start])
        return np.linspace(self.start, self.end, self.count)


@dataclass(frozen=True)
class DesignSpace:
    """``axes`` over a grid (every axis has a count), or ``samples`` Latin-hypercube
    samples of the axes' intervals drawn with ``seed``."""

    axes: tuple[Axis, ...]
    samples: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.axes:
            raise ArgumentError("`param`: give at least one parameter to sweep, NAME=A..B:N")
        names = [a.name for a in self.axes]
        for name in names:
            if names.count(name) > 1:
                raise ArgumentError(f"`param`: {name!r} is swept twice")
        if self.samples < 0:
            raise ArgumentError(f"`samples` must be positive, got {self.samples}")
        for a in self.axes:
            if self.samples == 0 and a.count < 1:
                raise ArgumentError(f"`param` {a.name}: give the number of values, "
                                    f"{a.name}=A..B:N (or sample with `samples`)")
            if self.samples and a.count:
                raise ArgumentError(f"`param` {a.name}: with `samples` give the interval "
                                    f"only, {a.name}=A..B (no :N)")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def size(self) -> int:
        """Number of designs."""
        if self.samples:
            return self.samples
        return int(np.prod([a.count for a in self.axes]))

    def values(self, first: int, stop: int) -> np.ndarray:
        """Parameter values of designs ``first .. stop - 1``: (stop - first, axes)."""
        first, stop = max(0, first), min(stop, self.size)
        if self.samples:
            return _latin_hypercube(self.axes, self.samples, self.seed)[first:stop].copy()
        index = np.arange(first, stop)
        counts = [a.count for a in self.axes]
        digits = np.unravel_index(index, counts) if index.size else [index] * len(counts)
        return np.stack([a.values()[d] for a, d in zip(self.axes, digits, strict=True)],
                        axis=1).reshape(index.size, len(self.axes))


@lru_cache(maxsize=4)
def _latin_hypercube(axes: Sequence[Axis], samples: int, seed: int) -> np.ndarray:
    """(samples, axes): per axis a random permutation of the ``samples`` strata of its
    interval and a uniform point in each stratum (numpy's PCG64 seeded with ``seed``)."""
    rng = np.random.default_rng(seed)
    out = np.empty((samples, len(axes)))
    for j, a in enumerate(axes):
        strata = rng.permutation(samples)
        u = (strata + rng.random(samples)) / samples
        out[:, j] = a.start + u * (a.end - a.start)
    out.setflags(write=False)
    return out

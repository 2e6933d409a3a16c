"""A sweep job: everything a worker needs to evaluate any chunk of designs, in a few bytes.

A :class:`Job` names the model file (with a digest of its text, checked where it runs),
the fixed parameter overrides, the design space (ranges, counts, seed), the measures (as
text) and the motion. :func:`evaluate_chunk` is what a scheduler runs: it compiles the
model once per process (cached by the job's key), generates the designs of its index range
and returns their table columns. Chunks are fixed by the job, so every scheduler computes
the same rows in the same batches and gives the same table.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from linkc.design.space import DesignSpace
from linkc.errors import LinkcError, Location
from linkc.numeric.motion import MotionSpec

#: Designs per chunk (a batch of the batched solvers).
CHUNK = 2048
#: How designs are evaluated (``--method``): the closed form when the model has one
#: (``auto``), always the closed form, or always numeric continuation.
METHODS = ("auto", "closed-form", "numeric")


def file_digest(path: str | Path) -> str:
    """sha256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class Job:
    """A sweep of the designs ``space`` of the model at ``model`` (absolute path, text
    digest ``digest``) with the ``fixed`` parameter overrides: the ``measures`` (texts)
    over the ``motion``, ``chunk`` designs per batch, evaluated by ``method`` (one of
    :data:`METHODS`)."""

    model: str
    digest: str
    space: DesignSpace
    measures: tuple[str, ...]
    fixed: tuple[tuple[str, float], ...] = ()
    motion: MotionSpec | None = None
    chunk: int = CHUNK
    method: str = "auto"
    key: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not self.key:
            text = repr((self.model, self.digest, self.space, self.measures, self.fixed,
                         self.motion, self.method))
            object.__setattr__(self, "key", hashlib.sha256(text.encode()).hexdigest())

    @property
    def size(self) -> int:
        return self.space.size

    def chunks(self) -> list[tuple[int, int]]:
        """``(first, stop)`` of every chunk, in order."""
        n, c = self.size, max(1, self.chunk)
        return [(i, min(n, i + c)) for i in range(0, n, c)]

    def evaluate(self, first: int, stop: int) -> dict[str, np.ndarray]:
        return evaluate_chunk(self, first, stop)


def run_chunk(job, first: int, stop: int) -> dict[str, np.ndarray]:
    """What a scheduler runs: chunk ``first .. stop - 1`` of any job (``job.evaluate``)."""
    return job.evaluate(first, stop)


_PLANS: dict[str, object] = {}
_LINKAGES: dict[tuple, object] = {}


def linkage_of(model: str, digest: str, fixed: tuple[tuple[str, float], ...] = ()):
    """The model at ``model`` compiled with the ``fixed`` overrides, once per process; the
    file must still have the text of ``digest``."""
    key = (model, digest, fixed)
    linkage = _LINKAGES.get(key)
    if linkage is None:
        from linkc.compiler.compile import compile_linkage
        from linkc.compiler.load import load_model
        from linkc.numeric.reparam import with_parameters

        if file_digest(model) != digest:
            raise LinkcError("the model file differs from the one the job was started "
                             "with (changed since, or another file on this worker)",
                             Location(model))
        linkage = compile_linkage(load_model(model))
        if fixed:
            linkage = with_parameters(linkage, dict(fixed))
        _LINKAGES[key] = linkage
    return linkage


def remember_linkage(model: str, digest: str, fixed: tuple[tuple[str, float], ...],
                     linkage) -> None:
    """Seed :func:`linkage_of`'s cache with a linkage compiled already."""
    _LINKAGES[(model, digest, fixed)] = linkage


def plan_of(job: Job, linkage=None):
    """The job's :class:`~linkc.design.evaluate.Plan`, compiled once per process (or made
    from ``linkage``, the model already compiled with the job's fixed overrides)."""
    plan = _PLANS.get(job.key)
    if plan is None:
        plan = _PLANS[job.key] = _build_plan(job, linkage)
    return plan


def _build_plan(job: Job, linkage=None):
    from linkc.design.evaluate import Plan
    from linkc.design.measures import parse_measure

    if linkage is None:
        linkage = linkage_of(job.model, job.digest, job.fixed)
    measures = tuple(parse_measure(m, linkage) for m in job.measures)
    plan = Plan(linkage, measures, job.motion)
    return Plan(linkage, measures, job.motion, closed_model(plan, job.method))


def closed_model(plan, method: str):
    """The plan's closed model for ``method`` (None: numeric continuation); ``closed-form``
    without a usable closed form is an ArgumentError saying why."""
    from linkc.design.closed import resolve_closed_model
    from linkc.design.closed_eval import covers
    from linkc.errors import ArgumentError

    if method not in METHODS:
        raise ArgumentError(f"`method` must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "numeric":
        return None
    model, why = resolve_closed_model(plan.linkage)
    if model is not None and not covers(model, plan):
        model, why = None, ("a measured loop-closing variable comes from a loop solved by a "
                            "template (numeric continuation gives it)")
    if model is None and method == "closed-form":
        raise ArgumentError(f"`method` closed-form: {plan.linkage.name} has no usable closed "
                            f"form ({why}); use --method numeric or auto")
    return model


def design_parameters(job: Job, first: int, stop: int) -> np.ndarray:
    """Full parameter vectors (rows, P) of designs ``first .. stop - 1``."""
    plan = plan_of(job)
    lk = plan.linkage
    values = job.space.values(first, stop)
    P = np.tile(lk.reference.p, (values.shape[0], 1))
    for j, name in enumerate(job.space.names):
        P[:, lk.parameter_names.index(name)] = values[:, j]
    return P


def evaluate_chunk(job: Job, first: int, stop: int) -> dict[str, np.ndarray]:
    """The table columns of designs ``first .. stop - 1``: the swept parameters, then every
    measure's columns."""
    from linkc.design.evaluate import evaluate_designs

    plan = plan_of(job)
    values = job.space.values(first, stop)
    out = {name: values[:, j].copy() for j, name in enumerate(job.space.names)}
    out.update(evaluate_designs(plan, design_parameters(job, first, stop)))
    return out


def columns(job: Job) -> list[str]:
    """Every column of the job's table, in order."""
    plan = plan_of(job)
    return list(job.space.names) + list(plan.columns)


def integer_columns(job: Job) -> set[str]:
    """Columns of whole numbers (flags and counts)."""
    plan = plan_of(job)
    out = set()
    for m in plan.measures:
        if m.integer:
            out.update(m.columns)
        elif m.kind == "dead_points":
            out.add(m.columns[0])
    return out

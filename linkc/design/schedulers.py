"""Where the chunks of a job run: in this process, in a pool of processes, or on Dask.

Schedulers (``--scheduler``):

- ``serial``: chunk after chunk in this process;
- ``processes``: a pool of local worker processes (one per core);
- ``dask-local``: a Dask ``LocalCluster`` started for the job (one single-threaded worker
  process per core);
- ``tcp://HOST:PORT`` (or another Dask address) and ``scheduler-file:PATH``: a running
  Dask cluster (``dask scheduler``, ``dask worker ADDRESS``).

Without a choice, ``DASK_SCHEDULER_ADDRESS`` names the cluster when it is set; otherwise
jobs of at least :data:`DASK_MIN_DESIGNS` designs go to ``dask-local`` and smaller ones
run serially. Tasks carry the job (a few hundred bytes) and an index range; the designs are
generated where they run. Results come back per chunk and are put in order, so every
scheduler gives the same table. An interrupt (Ctrl-C) stops the job and keeps the chunks
finished so far.
"""

from __future__ import annotations

import logging
import os
import signal
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from linkc.design.job import Job, run_chunk
from linkc.errors import ArgumentError

#: Designs from which the default scheduler is ``dask-local``.
DASK_MIN_DESIGNS = 5000
ENV_ADDRESS = "DASK_SCHEDULER_ADDRESS"

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Scheduler:
    """A resolved scheduler: ``kind`` (serial, processes, dask-local, dask) and, for a
    running Dask cluster, its ``address`` or ``scheduler_file``; ``why`` says how it was
    chosen."""

    kind: str
    address: str = ""
    scheduler_file: str = ""
    why: str = ""

    def describe(self) -> str:
        where = self.address or self.scheduler_file
        return f"{self.kind} ({where})" if where else self.kind


def resolve(text: str | None, designs: int, env: Mapping[str, str] | None = None
            ) -> Scheduler:
    """The scheduler named by ``text`` (see the module docstring), else the default for a
    job of ``designs`` designs."""
    env = os.environ if env is None else env
    if text is None or not text.strip():
        address = env.get(ENV_ADDRESS, "").strip()
        if address:
            return Scheduler("dask", address=address, why=ENV_ADDRESS)
        if designs >= DASK_MIN_DESIGNS:
            return Scheduler("dask-local", why=f"{designs} designs")
        return Scheduler("serial", why=f"{designs} designs")
    text = text.strip()
    if text in ("serial", "processes", "dask-local"):
        return Scheduler(text)
    if text.startswith("scheduler-file:"):
        path = text.partition(":")[2].strip()
        if not path:
            raise ArgumentError("`scheduler` scheduler-file: needs a path, "
                                "scheduler-file:PATH")
        return Scheduler("dask", scheduler_file=path)
    scheme, sep, rest = text.partition("://")
    if sep and scheme and rest:
        return Scheduler("dask", address=text)
    raise ArgumentError(f"`scheduler` {text!r} is not a scheduler (serial, processes, "
                        "dask-local, tcp://HOST:PORT or scheduler-file:PATH)")


@dataclass
class Outcome:
    """The chunks of a job that finished: ``parts`` (chunk index -> columns), whether the
    job was ``interrupted``."""

    parts: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)
    interrupted: bool = False

    def rows(self, job: Job) -> int:
        chunks = job.chunks()
        return sum(chunks[i][1] - chunks[i][0] for i in self.parts)

    def table(self, names: list[str]) -> dict[str, np.ndarray]:
        """The finished rows in design order, column by column."""
        order = sorted(self.parts)
        return {n: np.concatenate([self.parts[i][n] for i in order]) if order else
                np.zeros(0) for n in names}


def run(job: Job, scheduler: Scheduler, progress: Progress | None = None) -> Outcome:
    """Evaluate every chunk of ``job`` on ``scheduler``; ``progress(done, total)`` (designs)
    after each chunk. A KeyboardInterrupt stops the work: the outcome holds what finished."""
    out = Outcome()
    report = progress or (lambda done, total: None)
    chunks = job.chunks()
    runner = {"serial": _serial, "processes": _processes, "dask-local": _dask,
              "dask": _dask}[scheduler.kind]
    try:
        runner(job, chunks, scheduler, out, lambda: report(out.rows(job), job.size))
    except KeyboardInterrupt:
        out.interrupted = True
    return out


def _serial(job: Job, chunks, scheduler: Scheduler, out: Outcome, tick) -> None:
    for i, (a, b) in enumerate(chunks):
        out.parts[i] = run_chunk(job, a, b)
        tick()


def _ignore_interrupts() -> None:
    """Worker start-up: Ctrl-C is the parent's to handle (it stops the pool)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _processes(job: Job, chunks, scheduler: Scheduler, out: Outcome, tick) -> None:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    workers = max(1, min(os.cpu_count() or 1, len(chunks)))
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_interrupts,
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        pending = {pool.submit(run_chunk, job, a, b): i
                   for i, (a, b) in enumerate(chunks)}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                out.parts[pending.pop(fut)] = fut.result()
                tick()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask(job: Job, chunks, scheduler: Scheduler, out: Outcome, tick) -> None:
    from distributed import Client, as_completed

    for name in ("distributed", "distributed.worker", "distributed.scheduler",
                 "distributed.nanny", "distributed.core"):
        logging.getLogger(name).setLevel(logging.ERROR)
    cluster = None
    if scheduler.kind == "dask-local":
        from distributed import LocalCluster

        cluster = LocalCluster(host="127.0.0.1",  # never reachable from other machines
                               n_workers=max(1, min(os.cpu_count() or 1, len(chunks))),
                               threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    elif scheduler.scheduler_file:
        client = Client(scheduler_file=scheduler.scheduler_file, timeout=30)
    else:
        client = Client(scheduler.address, timeout=30)
    futures = []
    try:
        futures = [client.submit(run_chunk, job, a, b, key=f"linkc-{job.key[:16]}-{i}",
                                 pure=False)
                   for i, (a, b) in enumerate(chunks)]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut, result in as_completed(futures, with_results=True):
            out.parts[index[fut.key]] = result
            tick()
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()

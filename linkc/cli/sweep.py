"""``linkc sweep``: measure many designs of a model (a grid or Latin-hypercube samples of its
parameters) on a scheduler, into a CSV or Parquet table."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_keyframe
from linkc.cli.lengths import length_parameters, length_variables
from linkc.cli.linkage import compile_model
from linkc.cli.options import ForceOpt, ModelArg
from linkc.cli.ranges import check_fixed_params, parse_drive, parse_sweep_param
from linkc.cli.run import run
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.design.job import Job
    from linkc.design.schedulers import Outcome, Scheduler
    from linkc.numeric.motion import MotionSpec

#: the option of each library parameter an error may name
OPTIONS = {"param": "--param", "samples": "--samples", "measure": "--measure",
           "scheduler": "--scheduler", "output": "-o", "frames": "--frames",
           "resolution": "--resolution", "motion": "--motion", "drives": "--drive",
           "keyframes": "--keyframe", "method": "--method"}

SchedulerOpt = Annotated[
    str | None,
    typer.Option("--scheduler", help="serial, processes, dask-local, tcp://HOST:PORT or "
                 "scheduler-file:PATH (default: $DASK_SCHEDULER_ADDRESS if set, else "
                 "dask-local from 5000 designs, serial below)."),
]


def sweep_motion(linkage: Linkage, *, motion: str | None, drive: list[str] | None,
                 keyframe: list[str] | None, frames: int | None, resolution: int | None,
                 required: bool) -> MotionSpec | None:
    """The motion the measures are taken over: the one chosen, else the model's first
    (a usage error when a measure needs one and the model has none)."""
    from linkc.numeric import frames as fr
    from linkc.numeric.motion import motion_names

    chosen = [n for n, v in (("--motion", motion), ("--drive", drive),
                             ("--keyframe", keyframe)) if v]
    if len(chosen) > 1:
        raise UsageError(f"{' and '.join(chosen)} cannot be combined; choose one")
    if not chosen:
        if not required:
            return None
        names = motion_names(linkage)
        if not names:
            raise UsageError("these measures are taken over a motion: give --motion NAME, "
                             "--drive VAR=A..B or --keyframe \"VAR=EXPR,...\" (the model "
                             "has no motions:)")
        motion = names[0]
    values = linkage.expression_values()
    lengths = length_variables(linkage)
    return fr.motion_spec(linkage, motion=motion,
                          drives=[parse_drive(d, values, lengths) for d in drive or []],
                          keyframes=[parse_keyframe(k, values, lengths=lengths)
                                     for k in keyframe or []],
                          frames=frames, resolution=resolution)


def build_job(model: str, param: list[str], measure: list[str], *, samples: int | None,
              seed: int | None, motion: str | None, drive: list[str] | None,
              keyframe: list[str] | None, frames: int | None, resolution: int | None,
              batch: int | None, method: str = "auto") -> tuple[Job, Linkage]:
    """The job of the command line and the model compiled with its fixed overrides."""
    import os

    from linkc.design.job import CHUNK, METHODS, Job, file_digest, plan_of
    from linkc.design.measures import parse_measure
    from linkc.design.space import Axis, DesignSpace
    from linkc.numeric.pose import parameter_vector

    if seed is not None and samples is None:
        raise UsageError("--seed seeds the Latin-hypercube samples of --samples; a grid has "
                         "nothing random: add --samples N or drop --seed")
    base = compile_model(model, None)
    values = base.expression_values()
    axes: list[Axis] = []
    fixed: dict[str, float] = {}
    for item in param:
        name, value = parse_sweep_param(item, values, length_parameters(base))
        if isinstance(value, Axis):
            axes.append(value)
        else:
            fixed[name] = value
    parameter_vector(base, {**fixed, **{a.name: a.start for a in axes}})  # names checked
    check_fixed_params(list(param), values)
    if not measure:
        raise UsageError("give at least one --measure (assembles, mobility, "
                         "full_rotation:VAR, range:VAR, ...)")
    if method not in METHODS:
        raise UsageError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    if batch is not None and batch < 1:
        raise UsageError(f"--batch must be at least 1, got {batch}")
    space = DesignSpace(tuple(axes), samples or 0, seed or 0)
    linkage = base
    if fixed:
        from linkc.numeric.reparam import with_parameters

        linkage = with_parameters(base, fixed)
    parsed = [parse_measure(m, linkage) for m in measure]
    spec = sweep_motion(linkage, motion=motion, drive=drive, keyframe=keyframe, frames=frames,
                        resolution=resolution, required=any(m.needs_motion for m in parsed))
    path = os.path.abspath(model)
    job = Job(path, file_digest(path), space, tuple(m.text for m in parsed),
              tuple(fixed.items()), spec, batch or CHUNK, method)
    plan_of(job, linkage)
    return job, linkage


def run_with_progress(job: Job, scheduler: Scheduler) -> Outcome:
    """Run the job; a rich progress bar on stderr when it is a terminal."""
    from linkc.design.schedulers import run as run_job

    if not sys.stderr.isatty():
        return run_job(job, scheduler)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    columns = (*Progress.get_default_columns()[:1], BarColumn(), MofNCompleteColumn(),
               TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(f"{job.size} designs on {scheduler.describe()}", total=job.size)
        return run_job(job, scheduler,
                       progress=lambda done, total: bar.update(task, completed=done))


@app.command("sweep")
def sweep_command(
    model: ModelArg,
    param: Annotated[
        list[str],
        typer.Option("--param", help="Sweep NAME=A..B:N (N values), sample NAME=A..B (with "
                     "--samples) or fix NAME=EXPR (repeatable)."),
    ],
    measure: Annotated[
        list[str],
        typer.Option("--measure", help="assembles, mobility, full_rotation:VAR, "
                     "dead_points:VAR, range:VAR, trace:<LINK>:x,y,z, transmission:PAIR or an "
                     "expression of aggregates such as max(theta3)-min(theta3) (repeatable)."),
    ],
    output: Annotated[
        str, typer.Option("-o", "--output", help="The table: OUT.csv or OUT.parquet "
                          "('-': CSV on standard output).")
    ],
    samples: Annotated[
        int | None, typer.Option("--samples", help="Latin-hypercube samples of the "
                                 "NAME=A..B intervals instead of a grid.")
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Seed of --samples (default 0; only with "
                                 "--samples).")
    ] = None,
    motion: Annotated[
        str | None, typer.Option("--motion", help="The motion measures are taken over "
                                 "(default: the model's first).")
    ] = None,
    drive: Annotated[
        list[str] | None, typer.Option("--drive", help="Measure over a drive VAR=A..B.")
    ] = None,
    keyframe: Annotated[
        list[str] | None, typer.Option("--keyframe", help="Measure over keyframes "
                                       "\"VAR=EXPR,...\" (repeat).")
    ] = None,
    frames: Annotated[int | None, typer.Option("--frames", help="Frames of the motion.")] = None,
    resolution: Annotated[
        int | None, typer.Option("--resolution", help="Intervals per keyframe segment.")
    ] = None,
    scheduler: SchedulerOpt = None,
    batch: Annotated[
        int | None, typer.Option("--batch", help="Designs per batch (chunk of work).")
    ] = None,
    method: Annotated[
        str, typer.Option("--method", help="auto (the closed form when the model has one, "
                          "else numeric continuation), closed-form or numeric.")
    ] = "auto",
    force: ForceOpt = False,
) -> None:
    """Measure many designs of a model: a grid or Latin-hypercube samples of its parameters."""

    def action() -> int:
        import time

        from linkc.design.job import columns, integer_columns
        from linkc.design.schedulers import resolve
        from linkc.design.table import table_format, write_table

        table_format(output)
        job, _ = build_job(model, param, measure, samples=samples, seed=seed, motion=motion,
                           drive=drive, keyframe=keyframe, frames=frames,
                           resolution=resolution, batch=batch, method=method)
        chosen = resolve(scheduler, job.size)
        started = time.perf_counter()
        outcome = run_with_progress(job, chosen)
        seconds = time.perf_counter() - started
        names = columns(job)
        write_table(output, outcome.table(names), integer_columns(job))
        done = outcome.rows(job)
        where = "standard output" if output == "-" else output
        if outcome.interrupted:
            print(f"note: interrupted: wrote the {done} of {job.size} designs finished so far "
                  f"to {where} (rows of unfinished batches are missing)", file=sys.stderr)
            return 130
        print(f"wrote {where} ({done} designs, {len(names)} columns, "
              f"{chosen.describe()}, {seconds:.1f} s)", file=sys.stderr)
        return 0

    run(action, OPTIONS, force=force)

"""``linkc animate``: solve a motion frame after frame and export it (VRML97, glTF, JSON)."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import (
    parse_keyframe,
    parse_markers,
    parse_trace,
    parse_viewpoint,
)
from linkc.cli.lengths import length_variables
from linkc.cli.linkage import closed_form, compile_model
from linkc.cli.options import (
    AllowNumericOpt,
    BranchOpt,
    ForceOpt,
    GltfOpt,
    MarkerSizeOpt,
    MarkersOpt,
    ModelArg,
    ModeOpt,
    ParamOpt,
    TargetBaseOpt,
    TraceOpt,
    ViewpointOpt,
    VrmlOpt,
)
from linkc.cli.ranges import parse_drive
from linkc.cli.run import check_distinct_outputs, check_gltf_path, run, warn, write_exports
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.numeric.motion import Motion, MotionSpec

#: the option of each library parameter an error may name
OPTIONS = {"frames": "--frames", "resolution": "--resolution", "cycle_time": "--cycle-time",
           "path": "--plot", "traces": "--trace",
           "motion": "--motion", "drives": "--drive", "keyframes": "--keyframe",
           "time": "--time",
           "markers": "--markers", "branch": "--branch", "mode": "--mode",
           "target_keyframes": "--target-keyframe", "target": "--target-keyframe",
           "marker_size": "--marker-size"}


def motion_spec(linkage: Linkage, *, motion: str | None, drive: list[str] | None,
                keyframe: list[str] | None, frames: int | None, resolution: int | None,
                cycle_time: float | None, time: str | None = None) -> MotionSpec:
    """The motion chosen on the command line (exactly one of --motion, --drive,
    --keyframe, --time); usage errors otherwise."""
    from linkc.numeric import frames as fr
    from linkc.numeric.motion import motion_names

    chosen = [n for n, v in (("--motion", motion), ("--drive", drive),
                             ("--keyframe", keyframe), ("--time", time)) if v]
    if not chosen:
        names = motion_names(linkage)
        known = f" (the model's motions: {', '.join(names)})" if names else ""
        timed = " or --time A..B" if getattr(linkage.resolved, "time_drive", None) else ""
        raise UsageError(f"choose a motion: --motion NAME, --drive VAR=A..B, --keyframe "
                         f"\"VAR=EXPR,...\" (repeated){timed}{known}")
    if len(chosen) > 1:
        raise UsageError(f"{' and '.join(chosen)} cannot be combined; choose one")
    fr.check_timing(frames=frames, resolution=resolution, cycle_time=cycle_time)
    values = linkage.expression_values() if not motion else {}
    lengths = length_variables(linkage)
    if time:
        from linkc.cli.ranges import parse_time_range

        if resolution is not None:
            raise UsageError("--time solves one keyframe per frame: give --frames, not "
                             "--resolution")
        return fr.time_motion(linkage, parse_time_range(time, values), frames=frames,
                              cycle_time=cycle_time)
    return fr.motion_spec(linkage, motion=motion,
                          drives=[parse_drive(d, values, lengths) for d in drive or []],
                          keyframes=[parse_keyframe(k, values, lengths=lengths)
                                     for k in keyframe or []],
                          frames=frames, resolution=resolution, cycle_time=cycle_time)


def _solve_with_progress(linkage: Linkage, spec: MotionSpec, allow_partial: bool) -> Motion:
    from linkc.numeric.motion import PROGRESS_FRAMES, solve_motion

    if not (sys.stderr.isatty() and spec.frame_count >= PROGRESS_FRAMES):
        return solve_motion(linkage, spec, allow_partial=allow_partial)
    from rich.console import Console
    from rich.progress import Progress

    with Progress(console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(f"solving {spec.frame_count} frames", total=spec.frame_count)
        return solve_motion(linkage, spec, allow_partial=allow_partial,
                            progress=lambda done, total: bar.update(task, completed=done))


def print_motion_summary(linkage: Linkage, motion: Motion, seconds: float) -> None:
    """Frames, driver ranges, max residual and solve time as a rich table."""
    import math

    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{linkage.name}: motion {motion.spec.name!r} "
                  f"({motion.frame_count} frames, {seconds * 1000:.1f} ms)")
    for col in ("driving variable", "first", "last", "min", "max"):
        table.add_column(col, justify="left" if col == "driving variable" else "right")
    for k, name in enumerate(linkage.driving_variables):
        col = motion.drivers[:, k]
        if float(col.max() - col.min()) == 0.0 and motion.frame_count > 1:
            continue
        angle = linkage.coordinate_kinds[linkage.index[name]] == "R"
        show = (lambda v: f"{math.degrees(v):.6g}deg") if angle else (
            lambda v: f"{v:.6g} {linkage.length_unit}")
        table.add_row(name, *(show(float(v)) for v in (col[0], col[-1], col.min(),
                                                        col.max())))
    console = Console()
    console.print(table)
    console.print(f"max residual {float(motion.residuals.max()):.2e}; cycle time "
                  f"{motion.cycle_time:g} s")


def _plot_traces(linkage: Linkage, motion: Motion, traces, path: str) -> bytes:
    """The traced curves of ``motion`` drawn for ``--plot path`` (PNG or SVG bytes)."""
    from linkc.export.plot import render_traces
    from linkc.export.traces import dead_frames, trace_paths

    paths = trace_paths(motion, traces)
    if not paths:
        raise UsageError("--plot draws traced points: give --trace LINK:x,y,z (or a motion "
                         "with trace:)")
    return render_traces(path, paths, dead_frames(motion), f"{linkage.name}: motion "
                         f"{motion.spec.name!r}", linkage.length_unit)


@app.command("animate")
def animate_command(
    model: ModelArg,
    motion: Annotated[
        str | None, typer.Option("--motion", help="A motion of the model's motions:.")
    ] = None,
    drive: Annotated[
        list[str] | None,
        typer.Option("--drive", help="Drive VAR from A to B: VAR=A..B (repeatable: several "
                     "variables together)."),
    ] = None,
    keyframe: Annotated[
        list[str] | None,
        typer.Option("--keyframe", help="A keyframe \"VAR=EXPR,...\" (repeat, at least 2; "
                     "omitted variables keep their previous values)."),
    ] = None,
    time_span: Annotated[
        str | None,
        typer.Option("--time", help="A model driven by the time t (drive: {q1: omega*t}): "
                     "from t = A to B seconds, A..B (played in B - A s)."),
    ] = None,
    frames: Annotated[
        int | None, typer.Option("--frames", help="Total number of frames.")
    ] = None,
    resolution: Annotated[
        int | None, typer.Option("--resolution", help="Intervals per keyframe segment.")
    ] = None,
    cycle_time: Annotated[
        float | None, typer.Option("--cycle-time", help="Animation duration in seconds "
                                   "(default: the motion's, else 10).")
    ] = None,
    vrml: VrmlOpt = None,
    gltf: GltfOpt = None,
    json_path: Annotated[
        str | None, typer.Option("--json", help="Write every frame's pose as JSON "
                                 "({\"frames\": [...]}; '-' for standard output).")
    ] = None,
    csv_path: Annotated[
        str | None, typer.Option("--csv", help="Write one CSV row per frame: time, every "
                                 "variable, traced points' x, y, z ('-' for standard output).")
    ] = None,
    plot: Annotated[
        str | None, typer.Option("--plot", help="Draw the traced points' curves into F.png "
                                 "or F.svg (in their plane; dead points marked).")
    ] = None,
    trace: TraceOpt = None,
    markers: MarkersOpt = None,
    marker_size: MarkerSizeOpt = 0.0,
    allow_partial: Annotated[
        bool, typer.Option("--allow-partial", help="When the motion locks, write the frames "
                           "before it (with a warning) instead of failing.")
    ] = False,
    param: ParamOpt = None,
    viewpoint: ViewpointOpt = None,
    branch: BranchOpt = None,
    allow_numeric: AllowNumericOpt = False,
    mode: ModeOpt = None,
    target_keyframe: Annotated[
        list[str] | None,
        typer.Option("--target-keyframe", help="A target keyframe \"LINK=SPEC\" (repeat, at "
                     "least 2; SPEC as pose --target): a Cartesian path, straight lines and "
                     "slerp between the keyframes."),
    ] = None,
    target_base: TargetBaseOpt = None,
    force: ForceOpt = False,
) -> None:
    """Solve a motion frame after frame and export it (VRML97, glTF, JSON)."""

    def action() -> int:
        import time

        from linkc.export.registry import ExportRequest

        check_distinct_outputs([("--vrml", vrml), ("--gltf", gltf), ("--json", json_path),
                                ("--csv", csv_path), ("--plot", plot)])
        linkage = compile_model(model, param)
        known = linkage.expression_values()
        traces = [parse_trace(t, linkage, known) for t in trace or []]
        views = [parse_viewpoint(v, known, k) for k, v in enumerate(viewpoint or [])]
        if gltf:
            check_gltf_path(gltf, located=False)
        if plot is not None:
            from linkc.export.plot import plot_format

            plot_format(plot)
        started = time.perf_counter()
        if target_keyframe:
            from linkc.cli.driving import target_motion

            if motion or drive or keyframe or time_span or branch is not None:
                raise UsageError("--target-keyframe cannot be combined with --motion, --drive, "
                                 "--keyframe, --time or --branch")
            solved = target_motion(linkage, target_keyframe, target_base, frames=frames,
                                   resolution=resolution, cycle_time=cycle_time, mode=mode,
                                   allow_partial=allow_partial)
        else:
            linkage, solved = _solve_motion(linkage, motion=motion, drive=drive,
                                            keyframe=keyframe, time=time_span, frames=frames,
                                            resolution=resolution, cycle_time=cycle_time,
                                            branch=branch, mode=mode,
                                            allow_partial=allow_partial,
                                            allow_numeric=allow_numeric,
                                            outputs=(vrml, gltf, json_path, csv_path))
        seconds = time.perf_counter() - started
        warn(solved.warnings)
        if vrml or gltf:
            from linkc.export.build_scene import interpolation_warnings

            warn(interpolation_warnings(solved))
        request = ExportRequest(linkage, motion=solved, markers=parse_markers(markers),
                                marker_size=marker_size, traces=traces, viewpoints=views)
        pictures = [(plot, _plot_traces(linkage, solved, traces, plot))] if plot else []
        write_exports(request, [("vrml", vrml), ("gltf", gltf), ("json", json_path),
                                ("csv", csv_path)], pictures)
        for path in (vrml, gltf, json_path, csv_path, plot):
            if path and path != "-":
                print(f"wrote {path} ({solved.frame_count} frames)", file=sys.stderr)
        if not (vrml or gltf or json_path or csv_path or plot):
            print_motion_summary(linkage, solved, seconds)
        return 0

    run(action, OPTIONS, force=force)


def _solve_motion(linkage: Linkage, *, motion: str | None, drive: list[str] | None,
                  keyframe: list[str] | None, frames: int | None, resolution: int | None,
                  time: str | None = None,
                  cycle_time: float | None, branch: int | None, mode: int | None,
                  allow_partial: bool, allow_numeric: bool = False,
                  outputs: tuple[str | None, ...] = ()) -> tuple[Linkage, Motion]:
    """The motion of --motion/--drive/--keyframe/--time, from assembly mode ``mode`` at its first
    frame (then the linkage starting there is returned too), or in closed form."""
    if mode is not None and branch is not None:
        raise UsageError("--mode and --branch cannot be combined; choose one")
    spec = motion_spec(linkage, motion=motion, drive=drive, keyframe=keyframe, frames=frames,
                       resolution=resolution, cycle_time=cycle_time, time=time)
    from linkc.budgets import check_output

    for path in outputs:  # the output budget, before anything is solved
        if path:
            check_output(spec.frame_count, len(linkage.links), path)
    if mode is not None:
        from linkc.cli.driving import mode_start
        from linkc.numeric.motion import driver_frames

        first = driver_frames(linkage, spec)[0][0]
        linkage = mode_start(linkage, mode, dict(zip(linkage.driving_variables,
                                                     map(float, first), strict=True)))
    cf = closed_form(linkage, branch, allow_numeric) if branch is not None else None
    if cf is not None:  # closed form, all frames at once (issue 5)
        from linkc.symbolic.closed_form import closed_form_motion

        return linkage, closed_form_motion(cf, spec, branch=branch, allow_partial=allow_partial)
    return linkage, _solve_with_progress(linkage, spec, allow_partial)

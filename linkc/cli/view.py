"""``linkc view``: one self-contained HTML page that poses and plays the linkage."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from linkc.cli.app import app
from linkc.cli.grammar import parse_markers, parse_trace
from linkc.cli.linkage import compile_model, derived
from linkc.cli.options import ForceOpt, MarkersOpt, ModelArg, ParamOpt, TraceOpt
from linkc.cli.run import run, write_output
from linkc.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.numeric.motion import MotionSpec
    from linkc.symbolic.closed_form import ClosedFormLinkage

#: the option of each library parameter an error may name
OPTIONS = {"frames": "--frames", "resolution": "--resolution", "cycle_time": "--cycle-time",
           "motion": "--motion", "drives": "--drive", "keyframes": "--keyframe",
           "time": "--time", "markers": "--markers"}
#: frames of the motion solved for the page at least (its traces and table)
PAGE_FRAMES = 361

MotionOpt = Annotated[str | None, typer.Option("--motion", help="A motion of the model's "
                                               "motions: to play (default: the first one).")]
DriveOpt = Annotated[list[str] | None, typer.Option("--drive", help="Play VAR from A to B: "
                                                    "VAR=A..B (repeatable).")]
KeyframeOpt = Annotated[list[str] | None, typer.Option("--keyframe", help="Play keyframes "
                                                       "\"VAR=EXPR,...\" (repeat, at least 2).")]
CycleOpt = Annotated[float | None, typer.Option("--cycle-time", help="Seconds of one play.")]
TimeOpt = Annotated[str | None, typer.Option("--time", help="A model driven by the time t: "
                                             "play t from A to B seconds, A..B.")]


def page_motion(linkage: Linkage, *, motion: str | None, drive: list[str] | None,
                keyframe: list[str] | None, cycle_time: float | None,
                time: str | None = None) -> MotionSpec | None:
    """The motion the page plays: the one chosen, else the model's first (None without
    one), with at least :data:`PAGE_FRAMES` frames."""
    from linkc.cli.animate import motion_spec
    from linkc.numeric.motion import motion_names

    if not (motion or drive or keyframe or time):
        names = motion_names(linkage)
        if not names:
            return None
        motion = names[0]
    spec = motion_spec(linkage, motion=motion, drive=drive, keyframe=keyframe, frames=None,
                       resolution=None, cycle_time=cycle_time, time=time)
    if spec.frame_count < PAGE_FRAMES:
        spec = motion_spec(linkage, motion=motion, drive=drive, keyframe=keyframe,
                           frames=PAGE_FRAMES, resolution=None, cycle_time=cycle_time,
                           time=time)
    return spec


def page_closed_form(linkage: Linkage, notes: list[str]) -> ClosedFormLinkage | None:
    """The closed form the page evaluates, or None (with a note appended to ``notes``: the
    page solves by Newton from the last pose) when a loop has none."""
    from linkc.symbolic.closed_form import ClosedFormLinkage

    cf = ClosedFormLinkage(linkage)
    if cf.available:
        return cf
    names = ", ".join(repr(lc.pair) for lc in cf.numeric_loops) or "none"
    notes.append(f"note: {linkage.name} has no closed form ({cf.reason}); loops left numeric: "
                 f"{names}; the page solves them by Newton")
    return None


def page_text(linkage: Linkage, spec: MotionSpec | None, traces: list, markers,
              numeric: bool) -> tuple[str, list[str]]:
    """The viewer page of ``linkage`` playing ``spec`` (exact poses from its closed form
    unless ``numeric`` or there is none) and the notes to print."""
    from linkc.export.registry import ExportRequest, exporter_for
    from linkc.numeric.motion import solve_motion

    notes: list[str] = []
    cf = None if numeric or not linkage.loops else page_closed_form(linkage, notes)
    solved = None
    if spec is not None:
        if cf is not None:
            from linkc.symbolic.closed_form import closed_form_motion

            solved = closed_form_motion(cf, spec)
        else:
            solved = solve_motion(linkage, spec)
    request = ExportRequest(linkage, motion=solved, closed_form=cf, traces=traces,
                            markers=markers)
    return exporter_for("page.html", "html").render(request, "page.html"), notes


@app.command("view")
def view_command(
    model: ModelArg,
    output: Annotated[str, typer.Option("-o", "--output", help="The page to write (.html).")],
    motion: MotionOpt = None,
    drive: DriveOpt = None,
    keyframe: KeyframeOpt = None,
    time_span: TimeOpt = None,
    cycle_time: CycleOpt = None,
    param: ParamOpt = None,
    trace: TraceOpt = None,
    markers: MarkersOpt = None,
    numeric: Annotated[bool, typer.Option("--numeric", help="Do not look for a closed form: "
                                          "the page solves by Newton from the last pose.")
                       ] = False,
    force: ForceOpt = False,
) -> None:
    """Write one self-contained HTML page that poses and plays the linkage.

    three.js, no network; a slider per driving variable, the motion played."""

    def action() -> int:
        from pathlib import Path

        if Path(output).suffix.lower() not in (".html", ".htm"):
            raise UsageError(f"-o must name an .html page, got {output!r}")
        linkage = compile_model(model, param)

        def build() -> tuple[str, list[str]]:
            spec = page_motion(linkage, motion=motion, drive=drive, keyframe=keyframe,
                               cycle_time=cycle_time, time=time_span)
            known = linkage.expression_values()
            traces = [parse_trace(t, linkage, known) for t in trace or []]
            return page_text(linkage, spec, traces, parse_markers(markers), numeric)

        asked = ("view", motion, drive, keyframe, cycle_time, trace, markers, numeric,
                 time_span)
        page, notes = derived(model, param, asked, build)
        for note in notes:
            print(note, file=sys.stderr)
        write_output(output, page)
        print(f"wrote {output}", file=sys.stderr)
        return 0

    run(action, OPTIONS, force=force)

"""The ``linkc`` command line: parse arguments, call the library, format output.

No mathematics lives here. Heavy libraries (sympy, numpy, scipy, trimesh) are imported
inside the command functions so that ``linkc --help`` stays instant.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Annotated, Any

import typer

from linkc import __version__
from linkc.errors import LinkcError, UsageError

app = typer.Typer(
    name="linkc",
    help="A compiler and command-line toolchain for mechanical linkages.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

_state: dict[str, Any] = {"debug": False}


def _version(value: bool) -> None:
    if value:
        typer.echo(f"linkc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version.")
    ] = False,
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks of errors.")] = False,
) -> None:
    _state["debug"] = debug


def report(error: LinkcError) -> None:
    """Print every diagnostic of ``error`` as ``file:line:column: error: message``
    (``linkc: error: message`` when it is about the command line, not a file)."""
    for diag in error.diagnostics:
        if diag.location.file == "<input>" and diag.location.line <= 0:
            print(f"linkc: {diag.severity}: {diag.message}", file=sys.stderr)
        else:
            print(str(diag), file=sys.stderr)


def run(action: Callable[[], int | None], force: bool = False) -> None:
    """Run ``action``; turn a :class:`LinkcError` into located messages and an exit status.
    ``force``: outputs may replace read-only files (``--force``)."""
    import warnings

    from linkc.export.atomic import allow_replace_read_only

    try:
        # hardening (issue 15): non-finite numbers are located errors, so numpy's floating
        # RuntimeWarnings are expected and handled, never printed
        with allow_replace_read_only(force), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            from linkc.budgets import check_environment

            check_environment()  # a malformed LINKC_MAX_* variable: exit 2
            status = action() or 0
    except LinkcError as error:
        if _state["debug"]:
            raise
        report(error)
        raise typer.Exit(2 if isinstance(error, UsageError) else 1) from None
    except KeyboardInterrupt:
        raise typer.Exit(130) from None
    if status:
        raise typer.Exit(status)


# --- check and schema (owner: schema/resolver engineer) ----------------------------------


@app.command("check")
def check_command(
    paths: Annotated[
        list[str], typer.Argument(help="Model files or folders (searched for *.yaml/*.yml/*.json).")
    ],
    output_format: Annotated[
        str | None,
        typer.Option(
            "--format",
            help="text, json or github (default: github when GITHUB_ACTIONS=true, else text).",
        ),
    ] = None,
) -> None:
    """Validate model files and their expect: assertions."""

    def action() -> int:
        from linkc import check

        chosen = check.choose_format(output_format)
        results = check.check_paths(paths, check.default_compile_step())
        if chosen == "json":
            sys.stdout.write(check.format_json(results))
        elif chosen == "github":
            sys.stdout.write(check.format_github(results))
        else:
            errors, line = check.format_text(results)
            sys.stderr.write(errors)
            sys.stdout.write(line)
        return 0 if all(r.ok for r in results) else 1

    run(action)


@app.command("schema")
def schema_command() -> None:
    """Print the JSON Schema of format v1 (draft-07)."""

    def action() -> int:
        from linkc.schema import json_schema_text

        sys.stdout.write(json_schema_text())
        return 0

    run(action)


# --- compile and pose (owner: compiler) ---------------------------------------------------

# hardening (issue 15): --force, the one option of every command that writes files
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Replace output files even when they are read-only.")
]

ParamOpt = Annotated[
    list[str] | None,
    typer.Option("--param", help="Override a simple parameter: NAME=EXPR (repeatable)."),
]


def parse_assignments(
    items: list[str] | None, what: str, values: dict[str, float] | None = None
) -> dict[str, float]:
    """``["a=30deg", "b=l1/2"]`` -> {"a": 0.5236, "b": ...}; expressions may use ``values``."""
    from linkc.errors import Location
    from linkc.expr import evaluate, parse_expression

    out: dict[str, float] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name or not text.strip():
            raise UsageError(f"{what} expects NAME=EXPR, got {item!r}")
        where = Location(f"<{what} {name}>", 1, len(name) + 2)
        try:
            expr = parse_expression(text, where)
            out[name] = evaluate(expr, {**(values or {}), **out}, where)
        except LinkcError as error:  # a bad option value is a usage error (exit 2)
            raise UsageError(diagnostics=error.diagnostics) from None
    return out


def _compile(model: str, params: list[str] | None, *, name: str | None = None,
             placement: str | None = None, relative: bool = False):
    from linkc.api import compile_linkage, load
    from linkc.numeric.reparam import with_parameters

    resolved = load(model)
    if name:
        from linkc.compiler.attach import rename_linkage

        resolved = rename_linkage(resolved, name)
    if placement is not None:
        from linkc.compiler.attach import place_linkage

        resolved = place_linkage(resolved, placement, absolute=not relative)
    linkage = compile_linkage(resolved)
    for w in linkage.warnings:
        print(str(w), file=sys.stderr)
    overrides = parse_assignments(params, "--param", linkage.parameter_values())
    if overrides:
        linkage = with_parameters(linkage, overrides)
    return linkage


PlacementOpt = Annotated[
    str | None,
    typer.Option("--placement", help="Place the linkage (PlaceLinkage): the Ground -> Workbench "
                 "transform, as YAML, e.g. '{rotate: {axis: z, angle: 30deg}, translate: "
                 "[0, 0, 10]}'."),
]
RelativeOpt = Annotated[
    bool,
    typer.Option("--relative-placement", help="Apply --placement on top of the model's "
                 "placement instead of replacing it."),
]


def write_output(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (``-`` is standard output)."""
    if path == "-":
        sys.stdout.write(text)
        return
    from linkc.export.atomic import write_text_atomic

    write_text_atomic(path, text)


@app.command("compile")
def compile_command(
    model: Annotated[str, typer.Argument(help="The model file.")],
    output: Annotated[str, typer.Option("-o", "--output", help="Output JSON file.")] = "-",
    param: ParamOpt = None,
    name: Annotated[str | None, typer.Option("--name", help="Rename the linkage.")] = None,
    placement: PlacementOpt = None,
    relative: RelativeOpt = False,
    closed_form: Annotated[bool, typer.Option(
        "--closed-form", help="Solve each loop in closed form (template solver) and record "
        "its branches (loops[k].closed_form, closed_form).")] = False,
    force: ForceOpt = False,
) -> None:
    """Compile a model and print the resolved model as JSON."""

    def action() -> int:
        from linkc.export.json_out import compile_document, dumps

        linkage = _compile(model, param, name=name, placement=placement, relative=relative)
        doc = compile_document(linkage)
        if closed_form:  # closed form (issue 5)
            from linkc.symbolic.closed_form import ClosedFormLinkage

            cf = ClosedFormLinkage(linkage)
            doc["closed_form"] = cf.document()
            for k, entry in enumerate(doc["loops"]):
                entry["closed_form"] = cf.loop_document(k)
            if not cf.available:
                print(f"note: {linkage.name} has no closed form ({cf.reason}); poses are "
                      "solved numerically", file=sys.stderr)
        write_output(output, dumps(doc))
        return 0

    run(action, force=force)


# --- scene export options (owner: motions and export, issue 4) ---------------------------

VrmlOpt = Annotated[str | None, typer.Option("--vrml", help="Write a VRML97 world (.wrl).")]
GltfOpt = Annotated[
    str | None, typer.Option("--gltf", help="Write glTF 2.0: binary .glb or JSON .gltf.")
]
MarkersOpt = Annotated[
    str | None,
    typer.Option("--markers", help="Draw LLRF axis triads: 'all' or LINK,LINK,..."),
]
MarkerSizeOpt = Annotated[
    float, typer.Option("--marker-size", help="Axis length of marker triads (model units; "
                        "0: automatic).")
]
TraceOpt = Annotated[
    list[str] | None,
    typer.Option("--trace", help="Trace a point of a link: LINK:x,y,z (repeatable)."),
]
ViewpointOpt = Annotated[
    list[str] | None,
    typer.Option("--viewpoint", help="A VRML viewpoint: x,y,z[:tx,ty,tz[:ux,uy,uz]] "
                 "(position, target, up; repeatable; the first is bound at start)."),
]


def _traces(linkage, items: list[str] | None) -> list:
    from linkc.numeric.motion import parse_trace

    values = linkage.expression_values()
    return [parse_trace(t, linkage, values) for t in items or []]


def _viewpoints(linkage, items: list[str] | None) -> list:
    """``--viewpoint x,y,z[:tx,ty,tz[:ux,uy,uz]]`` -> VRML viewpoints (usage errors)."""
    from linkc.errors import Location
    from linkc.export.vrml import Viewpoint
    from linkc.expr import evaluate, parse_expression

    values = linkage.expression_values()
    out = []
    for k, item in enumerate(items or []):
        groups = item.split(":")
        vectors = []
        for group in groups:
            comps = [c.strip() for c in group.split(",")]
            if len(groups) > 3 or len(comps) != 3 or not all(comps):
                raise UsageError(f"--viewpoint expects x,y,z[:tx,ty,tz[:ux,uy,uz]], got {item!r}")
            where = Location("<--viewpoint>", 1, 1)
            try:
                vectors.append(tuple(evaluate(parse_expression(c, where), values, where)
                                     for c in comps))
            except LinkcError as exc:
                raise UsageError(diagnostics=exc.diagnostics) from None
        kwargs = {"description": f"User {k + 1}"}
        if len(vectors) > 1:
            kwargs["target"] = vectors[1]
        if len(vectors) > 2:
            kwargs["up"] = vectors[2]
        out.append(Viewpoint(vectors[0], **kwargs))
    return out


def write_scene_files(scene, *, vrml: str | None = None, gltf: str | None = None,
                      viewpoints=None, json_text: str | None = None,
                      json_path: str | None = None) -> None:
    """Render every requested output first, then write each atomically: a failure while
    rendering leaves every target untouched."""
    from pathlib import Path

    from linkc.errors import Location
    from linkc.export.atomic import OutputSet

    rendered: list[tuple[str, str | bytes]] = []
    if gltf:
        from linkc.export.gltf import gltf_bytes

        suffix = Path(gltf).suffix.lower()
        if suffix not in (".glb", ".gltf"):
            raise UsageError(f"--gltf output must end in .glb or .gltf, got {gltf!r}",
                             Location(gltf))
    if vrml:
        from linkc.export.vrml import vrml_text

        rendered.append((vrml, vrml_text(scene, viewpoint=viewpoints or None)))
    if gltf:
        binary = Path(gltf).suffix.lower() == ".glb"
        data = gltf_bytes(scene, binary=binary)
        rendered.append((gltf, data if binary else data.decode("utf-8")))
    if json_path and json_text is not None:
        rendered.append((json_path, json_text))
    with OutputSet() as outputs:  # every temporary file first, then all renames (issue 15)
        for path, content in rendered:
            if isinstance(content, bytes):
                outputs.write_bytes(path, content)
            else:
                outputs.write_text(path, content)


BranchOpt = Annotated[
    int | None,
    typer.Option("--branch", help="Use closed-form branch K of the loops (see compile "
                 "--closed-form): no Newton iteration; falls back to the numeric solve, "
                 "with a note, when there is no closed form."),
]


@app.command("pose")
def pose_command(
    model: Annotated[str, typer.Argument(help="The model file.")],
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Set a driving variable: VAR=EXPR (repeatable, '45deg')."),
    ] = None,
    param: ParamOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the pose as JSON.")] = False,
    from_guess: Annotated[
        bool,
        typer.Option("--from-guess", help="Solve directly from the model's pose, without "
                     "continuation (the assembly branch may change)."),
    ] = False,
    strict: Annotated[
        bool, typer.Option("--strict", help="Joint limits violated are errors, not warnings.")
    ] = False,
    placement: PlacementOpt = None,
    relative: RelativeOpt = False,
    vrml: VrmlOpt = None,
    gltf: GltfOpt = None,
    markers: MarkersOpt = None,
    marker_size: MarkerSizeOpt = 0.0,
    trace: TraceOpt = None,
    viewpoint: ViewpointOpt = None,
    branch: BranchOpt = None,
    force: ForceOpt = False,
) -> None:
    """Solve the linkage at given driving values and print the pose."""

    def action() -> int:
        from linkc.export.json_out import dumps, pose_document
        from linkc.numeric.pose import solve_pose

        linkage = _compile(model, param, placement=placement, relative=relative)
        values = parse_assignments(set_, "--set", linkage.parameter_values())
        cf = _closed_form(linkage, branch) if branch is not None else None
        if cf is not None:  # closed form, no Newton iteration (issue 5)
            from linkc.numeric.pose import check_values

            check_values(linkage, values)
            pose = cf.pose(values, branch=branch, strict=strict)
        else:
            pose = solve_pose(linkage, values, from_guess=from_guess, strict=strict)
        for w in pose.warnings:
            print(str(w), file=sys.stderr)
        if vrml or gltf:  # export: scene options (issue 4)
            from linkc.export.build_scene import pose_scene

            scene = pose_scene(linkage, pose, markers=markers, marker_size=marker_size,
                               traces=_traces(linkage, trace))
            write_scene_files(scene, vrml=vrml, gltf=gltf,
                              viewpoints=_viewpoints(linkage, viewpoint))
        if as_json:
            doc = pose_document(linkage, pose)
            if branch is not None:
                doc["closed_form"] = {"branch": branch, "used": cf is not None}
            sys.stdout.write(dumps(doc))
        elif not (vrml or gltf):
            from linkc.export.tables import print_pose

            print_pose(linkage, pose)
        return 0

    run(action, force=force)


# --- graph (owner: composition, issue 7) ----------------------------------------------------


@app.command("graph")
def graph_command(
    model: Annotated[str, typer.Argument(help="The model file.")],
    output_format: Annotated[
        str, typer.Option("--format", help="mermaid (renders on GitHub) or dot (Graphviz).")
    ] = "mermaid",
    output: Annotated[str, typer.Option("-o", "--output", help="Output file.")] = "-",
    force: ForceOpt = False,
) -> None:
    """Print the kinematic graph: links as nodes, pairs as edges (loop-closing ones dashed)."""

    def action() -> int:
        from linkc.export.graph import FORMATS

        if output_format not in FORMATS:
            raise UsageError(f"--format must be one of {', '.join(FORMATS)}, "
                             f"not {output_format!r}")
        from linkc.api import load
        from linkc.export.graph import graph_text

        write_output(output, graph_text(load(model), output_format))
        return 0

    run(action, force=force)


# --- kinematics (owner: kinematics, issue 6) ------------------------------------------------


@app.command("kinematics")
def kinematics_command(
    model: Annotated[str, typer.Argument(help="The model file.")],
    link: Annotated[str, typer.Option("--link", help="The link whose motion is reported.")],
    point: Annotated[
        str | None,
        typer.Option("--point", help="Point x,y,z in the link's LLRF, or the name of a pair "
                     "whose joint marker origin on the link is the point (default: origin)."),
    ] = None,
    order: Annotated[
        int, typer.Option("--order", help="Highest derivative: 1 velocity, 2 acceleration, "
                          "3 jerk, ...")
    ] = 1,
    frame: Annotated[
        str | None,
        typer.Option("--frame", help="Give vectors along this link's LLRF axes (default: "
                     "Ground)."),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="One pose: VAR=EXPR (repeatable; t=EXPR for time-driven "
                     "models)."),
    ] = None,
    drive: Annotated[
        str | None, typer.Option("--drive", help="Sweep a driving variable: VAR=A..B.")
    ] = None,
    motion: Annotated[
        str | None, typer.Option("--motion", help="A motion of the model (motions:).")
    ] = None,
    time: Annotated[
        str | None,
        typer.Option("--time", help="Time range A..B in seconds (models whose drive: uses t)."),
    ] = None,
    frames: Annotated[
        int | None,
        typer.Option("--frames", help="Frames of --drive/--time (default 51) or --motion."),
    ] = None,
    rate: Annotated[
        list[str] | None,
        typer.Option("--rate", help="Driving velocity VAR=EXPR (repeatable; default: the "
                     "model's rates:, else 1)."),
    ] = None,
    param: ParamOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the frames as JSON.")] = False,
    as_csv: Annotated[bool, typer.Option("--csv", help="Print one CSV row per frame.")] = False,
    output: Annotated[
        str, typer.Option("-o", "--output", help="Write --json/--csv output to this file.")
    ] = "-",
    plot: Annotated[
        str | None, typer.Option("--plot", help="Draw the quantities into F.png or F.svg.")
    ] = None,
    quantity: Annotated[
        list[str] | None,
        typer.Option("--quantity", help="NAME[:x|y|z|magnitude] (angular_velocity:y, "
                     "linear_acceleration, ...) or VAR' / VAR'' (a joint variable's rate); "
                     "repeatable; selects table and plot columns."),
    ] = None,
    method: Annotated[
        str, typer.Option("--method", help="numeric (default, fast) or symbolic (closed "
                          "form, as ToTimeDependentLinkage).")
    ] = "numeric",
    force: ForceOpt = False,
) -> None:
    """Velocities, accelerations and higher derivatives of a link (GetLinkageDerivative)."""

    def action() -> int:
        import numpy as np

        from linkc.numeric import rates as kin

        if as_json and as_csv:
            raise UsageError("give --json or --csv, not both")
        chosen = [o for o, v in (("--set", set_), ("--drive", drive), ("--motion", motion),
                                 ("--time", time)) if v]
        if len(chosen) > 1:
            raise UsageError(f"give one of --set, --drive, --motion, --time (got "
                             f"{', '.join(chosen)})")
        if not 1 <= order <= kin.MAX_ORDER:
            raise UsageError(f"--order must be between 1 and {kin.MAX_ORDER}, got {order}")
        if method not in ("numeric", "symbolic"):
            raise UsageError(f"--method must be numeric or symbolic, not {method!r}")
        if frames is not None and frames < 1:
            raise UsageError(f"--frames must be at least 1, got {frames}")
        if frames is not None:  # hardening (issue 15): the frames budget
            from linkc.budgets import check_frames

            check_frames(frames, usage=True, what=f"--frames {frames}")
        if plot is not None:
            from linkc.export.plot import plot_format

            plot_format(plot)
        linkage = _compile(model, param)
        values = linkage.parameter_values()
        kin._link(linkage, link)
        if frame is not None:
            kin._link(linkage, frame)
        overrides = parse_assignments(rate, "--rate", values)
        law = kin.driver_law(linkage, overrides)
        states, times, axis = _kinematics_frames(linkage, law, set_, drive, motion, time,
                                                 frames, values)
        result = kin.analyse(linkage, states, order, law=law, time=times, method=method)
        where = _kinematics_point(linkage, link, point, values)
        derivs = result.link(link, where, frame)
        records = kin.frame_records(result, derivs)
        columns = _kinematics_columns(linkage, result, quantity)
        if as_json:
            from linkc.export.json_out import dumps

            doc = {
                "link": link, "point": [float(v) for v in where], "frame": derivs.frame,
                "order": order, "method": method, "length_unit": linkage.length_unit,
                "frames": records,
            }
            write_output(output, dumps(doc))
        elif as_csv:
            write_output(output, _kinematics_csv(linkage, records, axis, order))
        else:
            _kinematics_table(linkage, link, derivs.frame, records, axis, columns)
        if plot is not None:
            from linkc.export.plot import Series, plot_series

            xs = np.asarray(axis[1], dtype=float)
            series = [Series(label, unit, np.array([_pick(r, key) for r in records]))
                      for key, label, unit in columns]
            title = (f"{linkage.name}: {link}" + (f" at {tuple(float(v) for v in where)}"
                                                  if np.any(where) else "")
                     + f" (vectors in {derivs.frame})")
            plot_series(plot, xs, axis[0], series, title)
        return 0

    run(action, force=force)


def _kinematics_frames(linkage, law, set_, drive, motion, time, frames, values):
    """Solved states, times (or None) and the abscissa (label, values) of the frames."""
    import math

    import numpy as np

    from linkc.numeric import rates as kin
    from linkc.numeric.motion import (
        motion_from_document,
        motion_from_keyframes,
        parse_drive,
        solve_motion,
    )
    from linkc.numeric.pose import solve_pose

    def label_of(name: str) -> tuple[str, float]:
        angle = linkage.coordinate_kinds[linkage.index[name]] == "R"
        return (f"{name} (deg)", 180.0 / math.pi) if angle else (
            f"{name} ({linkage.length_unit})", 1.0)

    if law.timed:
        if drive or motion:
            raise UsageError("this model is driven by the time t (drive: uses t): use "
                             "--time A..B or --set t=EXPR")
        if time:
            lo, hi = _time_range(time, values)
            count = frames or 51
            times = np.linspace(lo, hi, count) if count > 1 else np.array([lo])
        else:
            given = parse_assignments(set_, "--set", values)
            extra = sorted(set(given) - {"t"})
            if extra:
                raise UsageError(f"--set {extra[0]}: in a time-driven model only t can be "
                                 "set (t is the only driver)")
            times = np.array([given.get("t", 0.0)])
        states = kin.solve_time_frames(linkage, law, times)
        return states, times, ("time t (s)", times)
    if time:
        raise UsageError("--time needs a model whose drive: values use the time t "
                         "(e.g. drive: {q1: omega*t})")
    if drive:
        name, lo, hi = parse_drive(drive, values)
        spec = motion_from_keyframes(linkage, [{name: lo}, {name: hi}], frames=frames or 51)
    elif motion:
        spec = motion_from_document(linkage, motion, frames=frames)
    else:
        given = parse_assignments(set_, "--set", values)
        state = solve_pose(linkage, given).state
        name = next(iter(given), linkage.driving_variables[0] if linkage.mobility else None)
        if name is None:
            return [state], None, ("frame", np.zeros(1))
        label, factor = label_of(name)
        return [state], None, (label, np.array([state.x[linkage.index[name]] * factor]))
    solved = solve_motion(linkage, spec)
    for w in solved.warnings:
        print(str(w), file=sys.stderr)
    changing = np.ptp(solved.drivers, axis=0) > 0 if len(solved.drivers) > 1 else []
    idx = [k for k, c in enumerate(changing) if c]
    if not idx:
        return solved.frames, None, ("frame", np.arange(len(solved.frames), dtype=float))
    name = linkage.driving_variables[idx[0]]
    label, factor = label_of(name)
    return solved.frames, None, (label, solved.drivers[:, idx[0]] * factor)


def _time_range(text: str, values: dict[str, float]) -> tuple[float, float]:
    from linkc.errors import LinkcError, Location
    from linkc.expr import evaluate, parse_expression

    lo, dots, hi = text.partition("..")
    if not dots or not lo.strip() or not hi.strip():
        raise UsageError(f"--time expects A..B (seconds, for example 0..1), got {text!r}")
    out = []
    for part, offset in ((lo, 1), (hi, len(lo) + 3)):
        where = Location("<--time>", 1, offset)
        try:
            out.append(float(evaluate(parse_expression(part, where), values, where)))
        except LinkcError as exc:
            raise UsageError(diagnostics=exc.diagnostics) from None
    return out[0], out[1]


def _kinematics_point(linkage, link: str, point: str | None, values: dict[str, float]):
    import numpy as np

    from linkc.numeric import rates as kin

    if point is None:
        return np.zeros(3)
    parts = point.split(",")
    if len(parts) == 1 and parts[0].strip() and not parts[0].strip()[0].isdigit():
        name = parts[0].strip()
        if name not in values:
            return kin.marker_point(linkage, link, name)
    if len(parts) != 3:
        raise UsageError(f"--point expects x,y,z or a pair name, got {point!r}")
    return np.array(list(parse_assignments([f"{a}={t}" for a, t in zip("xyz", parts,
                                            strict=True)], "--point", values).values()))


def _kinematics_columns(linkage, result, quantity: list[str] | None):
    """(record key, label, unit) per chosen quantity; key is (name, component) or
    ("var", name, k)."""
    from linkc.numeric import rates as kin

    names = kin.vector_quantities(result.order)
    chosen = quantity or ([f"linear_{kin.order_name(1)}", f"angular_{kin.order_name(1)}"]
                          + ([f"linear_{kin.order_name(result.order)}",
                              f"angular_{kin.order_name(result.order)}"]
                             if result.order >= 2 else []))
    out = []
    for q in chosen:
        base, _, comp = q.partition(":")
        base = base.strip()
        stripped = base.rstrip("'")
        primes = len(base) - len(stripped)
        if primes:
            if stripped not in result.variables:
                raise UsageError(f"--quantity {q!r}: {stripped!r} is not a joint variable")
            if primes > result.order:
                raise UsageError(f"--quantity {q!r} needs --order {primes}")
            angle = linkage.index.get(stripped) is None or \
                linkage.coordinate_kinds[linkage.index[stripped]] == "R"
            unit = ("rad" if angle else linkage.length_unit) + (
                "/s" if primes == 1 else f"/s^{primes}")
            out.append((("var", stripped, primes), base, unit))
            continue
        if base not in names:
            import difflib

            close = difflib.get_close_matches(base, names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise UsageError(f"--quantity {q!r}: unknown quantity (with --order "
                             f"{result.order}: {', '.join(names)}){hint}")
        comp = comp.strip() or "magnitude"
        if comp not in ("x", "y", "z", "magnitude"):
            raise UsageError(f"--quantity {q!r}: component must be x, y, z or magnitude")
        label = base.replace("_", " ") + (f" {comp}" if comp != "magnitude" else " |.|")
        out.append(((base, comp), label, kin.quantity_unit(base, linkage.length_unit)))
    return out


def _pick(record: dict, key) -> float:
    import math

    if key[0] == "var":
        _, name, k = key
        return record["rates"][name] if k == 1 else record["variable_derivatives"][str(k)][name]
    base, comp = key
    if comp == "magnitude":
        return record[f"{base}_magnitude"]
    value = record[base]["xyz".index(comp)]
    return 0.0 if math.isnan(value) else value


def _kinematics_csv(linkage, records: list[dict], axis, order: int) -> str:
    import csv
    import io

    from linkc.numeric import rates as kin

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    names = kin.vector_quantities(order)
    variables = list(records[0]["variables"]) if records else []
    header = [axis[0], "time"]
    for q in names:
        header += [f"{q}_x", f"{q}_y", f"{q}_z", f"{q}_magnitude"]
    header += variables + [f"{v}'" for v in variables]
    writer.writerow(header)
    for x, rec in zip(axis[1], records, strict=True):
        row = [repr(float(x)), "" if rec["time"] is None else repr(rec["time"])]
        for q in names:
            row += [repr(v) for v in rec[q]] + [repr(rec[f"{q}_magnitude"])]
        row += [repr(rec["variables"][v]) for v in variables]
        row += [repr(rec["rates"][v]) for v in variables]
        writer.writerow(row)
    return buf.getvalue()


def _kinematics_table(linkage, link: str, frame: str, records: list[dict], axis, columns
                      ) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=max(Console().width, 100))
    if len(records) == 1:
        rec = records[0]
        table = Table(title=f"{linkage.name}: {link} (vectors in {frame})")
        for col in ("quantity", "x", "y", "z", "magnitude", "unit"):
            table.add_column(col, justify="left" if col in ("quantity", "unit") else "right")
        order = 1 + len(rec.get("variable_derivatives", {}))
        from linkc.numeric import rates as kin

        for q in kin.vector_quantities(order):
            table.add_row(q.replace("_", " "), *(f"{v:.8g}" for v in rec[q]),
                          f"{rec[q + '_magnitude']:.8g}",
                          kin.quantity_unit(q, linkage.length_unit))
        console.print(table)
        var = Table(title="joint variables" + (f" at t = {rec['time']:.9g} s"
                                               if rec["time"] is not None else ""))
        var.add_column("variable")
        var.add_column("value", justify="right")
        var.add_column("rate (1/s)", justify="right")
        higher = sorted(rec.get("variable_derivatives", {}), key=int)
        for k in higher:
            var.add_column(f"derivative {k}", justify="right")
        for name, value in rec["variables"].items():
            var.add_row(name, f"{value:.9g}", f"{rec['rates'][name]:.9g}",
                        *(f"{rec['variable_derivatives'][k][name]:.9g}" for k in higher))
        console.print(var)
        return
    table = Table(title=f"{linkage.name}: {link} (vectors in {frame})")
    table.add_column(axis[0], justify="right")
    for _, label, unit in columns:
        table.add_column(f"{label} ({unit})", justify="right")
    for x, rec in zip(axis[1], records, strict=True):
        table.add_row(f"{float(x):.6g}", *(f"{_pick(rec, key):.9g}" for key, _, _ in columns))
    console.print(table)


# --- animate (owner: motions and export, issue 4) ----------------------------------------


def motion_spec(linkage, *, motion: str | None, drive: list[str] | None,
                keyframe: list[str] | None, frames: int | None, resolution: int | None,
                cycle_time: float | None):
    """The motion chosen on the command line (exactly one of --motion, --drive,
    --keyframe); usage errors otherwise."""
    from linkc.numeric import motion as mo

    chosen = [n for n, v in (("--motion", motion), ("--drive", drive),
                             ("--keyframe", keyframe)) if v]
    if not chosen:
        names = mo.motion_names(linkage)
        known = f" (the model's motions: {', '.join(names)})" if names else ""
        raise UsageError(f"choose a motion: --motion NAME, --drive VAR=A..B or --keyframe "
                         f"\"VAR=EXPR,...\" (repeated){known}")
    if len(chosen) > 1:
        raise UsageError(f"{' and '.join(chosen)} cannot be combined; choose one")
    if frames is not None and resolution is not None:
        raise UsageError("--frames and --resolution cannot be combined; choose one")
    if frames is not None and frames < 2:
        raise UsageError(f"--frames must be at least 2, got {frames}")
    if resolution is not None and resolution < 1:
        raise UsageError(f"--resolution must be at least 1, got {resolution}")
    if cycle_time is not None and not cycle_time > 0:
        raise UsageError(f"--cycle-time must be positive, got {cycle_time:g}")
    if motion:
        return mo.motion_from_document(linkage, motion, resolution=resolution, frames=frames,
                                       cycle_time=cycle_time)
    values = linkage.expression_values()
    if drive:
        start: dict[str, float] = {}
        end: dict[str, float] = {}
        for item in drive:
            name, lo, hi = mo.parse_drive(item, values)
            start[name], end[name] = lo, hi
        keyframes = [start, end]
    else:
        keyframes = [mo.parse_keyframe(k, values) for k in keyframe or []]
    return mo.motion_from_keyframes(linkage, keyframes, resolution=resolution, frames=frames,
                                    cycle_time=cycle_time)


def _solve_with_progress(linkage, spec, allow_partial: bool):
    from linkc.numeric.motion import PROGRESS_FRAMES, solve_motion

    if not (sys.stderr.isatty() and spec.frame_count >= PROGRESS_FRAMES):
        return solve_motion(linkage, spec, allow_partial=allow_partial)
    from rich.console import Console
    from rich.progress import Progress

    with Progress(console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(f"solving {spec.frame_count} frames", total=spec.frame_count)
        return solve_motion(linkage, spec, allow_partial=allow_partial,
                            progress=lambda done, total: bar.update(task, completed=done))


def print_motion_summary(linkage, motion, seconds: float) -> None:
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


@app.command("animate")
def animate_command(
    model: Annotated[str, typer.Argument(help="The model file.")],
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
    force: ForceOpt = False,
) -> None:
    """Solve a motion frame after frame and export it (VRML97, glTF, JSON)."""

    def action() -> int:
        import time

        linkage = _compile(model, param)
        spec = motion_spec(linkage, motion=motion, drive=drive, keyframe=keyframe,
                           frames=frames, resolution=resolution, cycle_time=cycle_time)
        traces = _traces(linkage, trace)
        views = _viewpoints(linkage, viewpoint)
        for path in (vrml, gltf, json_path):  # hardening (issue 15): output budget, up front
            if path:
                from linkc.budgets import check_output

                check_output(spec.frame_count, len(linkage.links), path)
        if gltf and not gltf.lower().endswith((".glb", ".gltf")):
            raise UsageError(f"--gltf output must end in .glb or .gltf, got {gltf!r}")
        cf = _closed_form(linkage, branch) if branch is not None else None
        started = time.perf_counter()
        if cf is not None:  # closed form, all frames at once (issue 5)
            from linkc.symbolic.closed_form import closed_form_motion

            solved = closed_form_motion(cf, spec, branch=branch, allow_partial=allow_partial)
        else:
            solved = _solve_with_progress(linkage, spec, allow_partial)
        seconds = time.perf_counter() - started
        for w in solved.warnings:
            print(str(w), file=sys.stderr)
        json_text = None
        if json_path:
            from linkc.export.json_out import dumps, pose_document

            json_text = dumps({"frames": [pose_document(linkage, solved.pose(f))
                                          for f in range(solved.frame_count)]})
        scene = None
        if vrml or gltf:
            from linkc.export.build_scene import motion_scene

            scene = motion_scene(solved, markers=markers, marker_size=marker_size,
                                 traces=traces)
        write_scene_files(scene, vrml=vrml, gltf=gltf, viewpoints=views,
                          json_text=json_text, json_path=json_path)
        for path in (vrml, gltf, json_path):
            if path and path != "-":
                print(f"wrote {path} ({solved.frame_count} frames)", file=sys.stderr)
        if not (vrml or gltf or json_path):
            print_motion_summary(linkage, solved, seconds)
        return 0

    run(action, force=force)


# --- ik and closed forms (owner: closed form, issue 5) -------------------------------------


def _names(text: str | None) -> list[str]:
    return [n.strip() for n in (text or "").split(",") if n.strip()]


def _closed_form(linkage, branch: int | None):
    """The linkage's closed form, or None with a note on stderr (numeric fallback)."""
    from linkc.symbolic.closed_form import ClosedFormLinkage

    cf = ClosedFormLinkage(linkage)
    if not cf.available:
        print(f"note: {linkage.name} has no closed form ({cf.reason}); solving numerically",
              file=sys.stderr)
        return None
    if branch is not None:
        cf._branch(branch)  # range check: a usage error
    return cf


def _print_ik(model_ik, target_rows) -> None:
    """Rich tables: steps (template, unknowns, conditions), branches, target values."""
    import math

    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from linkc.symbolic.closed_form import condition_text

    sol = model_ik.solution
    console = Console()
    steps = Table(title=f"{model_ik.linkage.name}: inverse kinematics of {model_ik.end} "
                  f"relative to {model_ik.base} ({sol.elapsed:.2f} s)")
    for col in ("step", "template", "unknowns", "branches", "conditions"):
        steps.add_column(col, justify="right" if col in ("step", "branches") else "left")
    for k, st in enumerate(sol.steps, 1):
        conds = "\n".join(condition_text(c) for c in st.expanded_conditions())
        steps.add_row(str(k), st.template, ", ".join(u.name for u in st.unknowns),
                      str(len(st.branches)), conds)
    console.print(steps)
    ver = sol.verification
    if ver is not None:
        table = Table(title=f"branches (verified on {ver.samples} random reachable targets, "
                      f"tolerance {ver.tolerance:g}; generating values found for "
                      f"{ver.generating_found})")
        for col in ("branch", "choices", "real", "max error", "verified"):
            table.add_column(col, justify="left" if col == "choices" else "right")
        for b, br in enumerate(sol.branches):
            table.add_row(str(b), " ".join(map(str, br.choices)), str(ver.real[b]),
                          f"{ver.max_error[b]:.1e}",
                          "yes" if model_ik.verified[b] else "[red]FAILED[/red]")
        console.print(table)
    if target_rows is not None:
        q, errors = target_rows
        angle = sol.angle_unknowns
        table = Table(title="joint values for the target (angles in degrees)")
        for col in ("branch", *(u.name for u in sol.unknowns), "FK error"):
            table.add_column(col, justify="right")
        for b in range(q.shape[0]):
            if np.isnan(q[b]).any():
                table.add_row(str(b), *(["-"] * q.shape[1]), "not real")
                continue
            vals = [f"{math.degrees(v):.4f}" if a else f"{v:.6g}"
                    for v, a in zip(q[b], angle, strict=True)]
            table.add_row(str(b), *vals, f"{errors[b]:.1e}")
        console.print(table)


@app.command("ik")
def ik_command(
    model: Annotated[str, typer.Argument(help="The model file.")],
    end: Annotated[str, typer.Option("--end", help="The end link (e.g. the tool).")],
    base: Annotated[str, typer.Option("--base", help="The base link the target is given in.")],
    end_marker: Annotated[str | None, typer.Option(
        "--end-marker", help="A frame on the end link: x,y,z[,rx,ry,rz] or 16 numbers.")] = None,
    base_marker: Annotated[str | None, typer.Option(
        "--base-marker", help="A frame on the base link: x,y,z[,rx,ry,rz] or 16 numbers."
    )] = None,
    unknowns: Annotated[str | None, typer.Option(
        "--unknowns", help="Unknowns a,b,... (default: the chain's joint variables).")] = None,
    exclude: Annotated[str | None, typer.Option(
        "--exclude", help="Symbols a,b,... used only when nothing else matches.")] = None,
    templates: Annotated[str | None, typer.Option(
        "--templates", help="A YAML file of user templates.")] = None,
    no_base_templates: Annotated[bool, typer.Option(
        "--no-base-templates", help="Do not use the base templates T1-T9, T12.")] = False,
    timeout: Annotated[float, typer.Option("--timeout", help="Time budget (s).")] = 60.0,
    samples: Annotated[int, typer.Option(
        "--samples", help="Random reachable targets each branch is verified on.")] = 1000,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the verification.")] = 0,
    as_json: Annotated[bool, typer.Option("--json", help="Print the solution as JSON.")] = False,
    target: Annotated[str | None, typer.Option(
        "--target", help="Evaluate every branch for one target: x,y,z,rx,ry,rz (rotation "
        "Rz(rz) Ry(ry) Rx(rx), angles accept deg) or 16 numbers (4x4 row-major).")] = None,
    emit: Annotated[str | None, typer.Option(
        "--emit", help="Write generated code: 'python' (a numpy-only module; needs -o).")] = None,
    output: Annotated[str | None, typer.Option("-o", "--output", help="Output file.")] = None,
    param: ParamOpt = None,
    force: ForceOpt = False,
) -> None:
    """Solve the inverse kinematics of a chain in closed form (template solver)."""

    def action() -> int:
        import numpy as np

        from linkc.errors import Location, SolveError
        from linkc.export.json_out import dumps
        from linkc.symbolic.ik import ik_document, solve_model_ik, transform_from_text

        if emit is not None and emit != "python":
            raise UsageError(f"--emit supports 'python', not {emit!r}")
        if emit is not None and not output:
            raise UsageError("--emit python needs -o FILE.py")
        if output and emit is None:
            raise UsageError("-o is the output of --emit python")
        linkage = _compile(model, param)
        values = linkage.expression_values()
        markers = {}
        for what, text in (("--base-marker", base_marker), ("--end-marker", end_marker)):
            if text is not None:
                markers[what] = transform_from_text(text, values, what)
        user = None
        if templates:
            from linkc.symbolic.templates import load_templates

            user = load_templates(templates)
        result = solve_model_ik(
            linkage, base, end, base_marker=markers.get("--base-marker"),
            end_marker=markers.get("--end-marker"),
            unknowns=_names(unknowns) if unknowns else None, templates=user,
            use_base_templates=not no_base_templates, excluded=_names(exclude),
            timeout=timeout, samples=samples, seed=seed)
        sol = result.solution
        doc = ik_document(result)
        if sol.unsolved:
            if as_json:
                sys.stdout.write(dumps(doc))
            first = next(iter(sol.unsolved))
            solved = [u.name for s in sol.steps for u in s.unknowns]
            raise SolveError(
                f"cannot solve {', '.join(u.name for u in sol.unsolved)} in closed form: "
                f"{sol.unsolved[first]}"
                + (f" (solved: {', '.join(solved)})" if solved else ""),
                result.locations.get(first.name, Location(linkage.path)))
        ver = sol.verification
        if ver is not None:
            for b in ver.failing_branches():
                print(f"warning: branch {b} does not reproduce {ver.failures[b]} of "
                      f"{ver.real[b]} sampled targets (largest error {ver.max_error[b]:.2e})",
                      file=sys.stderr)
        target_rows = None
        if target is not None:
            t = transform_from_text(target, values, "--target")
            q, errors = result.evaluate_target(t)
            if np.isnan(q).all():
                fails = result.failing_conditions(t)
                from linkc.symbolic.closed_form import condition_text

                seen, parts = set(), []
                for _, step, cond, value in fails:
                    text = condition_text(cond)
                    if text in seen:
                        continue
                    seen.add(text)
                    parts.append(f"{', '.join(u.name for u in step.unknowns)} "
                                 f"({step.template}): {text} fails (value {value:.6g})")
                first = fails[0][1].unknowns[0].name if fails else None
                raise SolveError("the target is out of reach: no branch is real; "
                                 + "; ".join(parts),
                                 result.locations.get(first, Location(linkage.path)))
            target_rows = (q, errors)
            doc["target"] = {
                "matrix": [[float(v) for v in row] for row in t],
                "branches": [None if np.isnan(q[b]).any() else {
                    "values": {u.name: float(q[b, k]) for k, u in enumerate(sol.unknowns)},
                    "fk_error": float(errors[b])} for b in range(q.shape[0])],
            }
        if emit == "python":
            from linkc.export.atomic import write_text_atomic
            from linkc.symbolic.codegen import emit_python

            write_text_atomic(output, emit_python(sol, name=linkage.name))
            print(f"wrote {output}", file=sys.stderr)
        if as_json:
            sys.stdout.write(dumps(doc))
        elif emit is None or target is not None:
            _print_ik(result, target_rows)
        return 0

    run(action, force=force)


def main() -> None:
    """Console-script entry point."""
    app()

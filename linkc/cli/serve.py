"""``linkc serve``: the viewer page served live on localhost, posed by linkc on every move."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.options import ModelArg, ParamOpt
from linkc.cli.run import run
from linkc.cli.view import CycleOpt, DriveOpt, KeyframeOpt, MotionOpt, TimeOpt
from linkc.errors import UsageError

OPTIONS = {"motion": "--motion", "drives": "--drive", "keyframes": "--keyframe",
           "time": "--time", "cycle_time": "--cycle-time"}


@app.command("serve")
def serve_command(
    model: ModelArg,
    port: Annotated[int, typer.Option("--port", help="TCP port (0: any free one).")] = 8000,
    host: Annotated[str, typer.Option("--host", help="Address to listen on.")] = "127.0.0.1",
    allow_remote: Annotated[bool, typer.Option("--allow-remote", help="Allow a --host that "
                                               "other machines reach (no authentication!).")
                            ] = False,
    motion: MotionOpt = None,
    drive: DriveOpt = None,
    keyframe: KeyframeOpt = None,
    time_span: TimeOpt = None,
    cycle_time: CycleOpt = None,
    param: ParamOpt = None,
) -> None:
    """Serve the viewer page on localhost, solving every slider move with linkc.

    Each move is solved from the last pose (the branch is kept), simple parameters have
    sliders too, and saving the model file reloads the page."""

    def action() -> int:
        from linkc.cli.linkage import compile_model
        from linkc.cli.view import page_motion
        from linkc.serve.server import PageServer, is_local
        from linkc.serve.session import Session

        if not is_local(host) and not allow_remote:
            raise UsageError(f"--host {host!r} is not a local address: other machines could "
                             "reach the server; add --allow-remote to serve there anyway")
        if not 0 <= port <= 65535:
            raise UsageError(f"--port must lie in 0..65535, got {port}")
        session = Session(
            model, lambda path: compile_model(path, param),
            lambda lk: page_motion(lk, motion=motion, drive=drive, keyframe=keyframe,
                                   cycle_time=cycle_time, time=time_span))
        try:
            server = PageServer((host, port), session, remote=allow_remote,
                                log=lambda text: print(text, file=sys.stderr, flush=True))
        except OSError as exc:
            raise UsageError(f"cannot listen on {host}:{port}: {exc.strerror}") from None
        print(f"serving {model} at {server.url} (Ctrl-C stops)", file=sys.stderr, flush=True)
        server.watch()
        try:
            server.serve_forever()
        finally:
            server.server_close()
        return 0

    run(action, OPTIONS)

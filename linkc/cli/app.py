"""The typer application of ``linkc`` and its global options (``--version``, ``--debug``)."""

from __future__ import annotations

from typing import Annotated

import typer

from linkc import __version__
from linkc.cli.run import settings

app = typer.Typer(
    name="linkc",
    help="A compiler and command-line toolchain for mechanical linkages.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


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
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Compile the model again "
                                           "instead of using the compile cache.")] = False,
) -> None:
    settings["debug"] = debug
    settings["no_cache"] = no_cache

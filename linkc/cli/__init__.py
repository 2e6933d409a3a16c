"""The ``linkc`` command line: one module per command, shared options and every argument
grammar in :mod:`linkc.cli.options`, running and reporting in :mod:`linkc.cli.run`.

No mathematics lives here. Heavy libraries (sympy, numpy, scipy, trimesh) are imported
inside the command functions, and a command's module only when that command is looked up
(:mod:`linkc.cli.app`), so that ``linkc --help`` stays instant.
"""

from __future__ import annotations

from linkc.cli.app import COMMANDS, app

__all__ = ["COMMANDS", "app", "main"]


def main() -> None:
    """Console-script entry point."""
    app()

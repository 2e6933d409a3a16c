"""The ``linkc`` command line: one module per command, shared options and every argument
grammar in :mod:`linkc.cli.options`, running and reporting in :mod:`linkc.cli.run`.

No mathematics lives here. Heavy libraries (sympy, numpy, scipy, trimesh) are imported
inside the command functions so that ``linkc --help`` stays instant.
"""

from __future__ import annotations

import importlib

from linkc.cli.app import app

#: the command modules, in the order ``linkc --help`` lists them (each registers itself)
COMMANDS = ("check", "schema", "compile", "pose", "modes", "graph", "kinematics", "animate",
            "ik", "export", "import_", "view", "serve",
            "sweep", "synth")
for _command in COMMANDS:
    importlib.import_module(f"linkc.cli.{_command}")

__all__ = ["COMMANDS", "app", "main"]


def main() -> None:
    """Console-script entry point."""
    app()

"""The typer application of ``linkc``, its global options (``--version``, ``--debug``) and
its table of commands.

The commands are registered lazily: ``linkc --help`` lists every command of :data:`COMMANDS`
with its one-line help without importing any command module, and a command's module (which
registers it with ``@app.command``) is imported only when that command is looked up, to run it
or to show its ``--help``. Both helps are drawn without rich (:mod:`linkc.cli.plain_help`,
typer's rich layout).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterator, Mapping, MutableMapping
from typing import TYPE_CHECKING, Annotated, Any, NamedTuple

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

from linkc import __version__
from linkc.cli import coercion

if TYPE_CHECKING:  # pragma: no cover - typing only
    from typer import Context
    from typer._click import Command


def _option_type(option: TyperOption, ctx: Any) -> str | None:
    """The type column of an option's help: nothing for a flag (typer 0.29 writes ``<bool>``,
    as if the flag took a value), ``<str>`` for a repeatable text option (not
    ``<list[str]>``: its help says it repeats); otherwise typer's."""
    if option.metavar is None and option.is_flag:
        return None
    shown = _TYPER_OPTION_TYPE(option, ctx)
    return "<str>" if shown == "<list[str]>" else shown


def _argument_type(argument: TyperArgument, ctx: Any) -> str | None:
    """The type column of an argument's help: ``<str>`` for several (``paths...`` says so)."""
    shown = _TYPER_ARGUMENT_TYPE(argument, ctx)
    return "<str>" if shown == "<list[str]>" else shown


_TYPER_OPTION_TYPE = TyperOption.display_type_rich
_TYPER_ARGUMENT_TYPE = TyperArgument.display_type_rich
TyperOption.display_type_rich = _option_type  # type: ignore[method-assign]
TyperArgument.display_type_rich = _argument_type  # type: ignore[method-assign]
coercion.install()  # option values converted without importing pydantic


class CommandEntry(NamedTuple):
    """A command of the table: the module of ``linkc.cli`` that registers it and its one-line
    help as ``linkc --help`` lists it (the first paragraph of the command's help, line breaks
    kept; ``tests/test_cli_help.py`` keeps the two equal)."""

    module: str
    summary: str


#: every command, in the order ``linkc --help`` lists them
COMMANDS: dict[str, CommandEntry] = {
    "check": CommandEntry("check", "Validate model files and their expect: assertions."),
    "schema": CommandEntry("schema", "Print the JSON Schema of format v1 (draft-07)."),
    "compile": CommandEntry("compile", "Compile a model and print the resolved model as JSON."),
    "pose": CommandEntry("pose", "Solve the linkage at given driving values (or a target "
                         "placement); print the pose."),
    "modes": CommandEntry("modes", "List the distinct assembly modes at the given driving "
                          "values."),
    "graph": CommandEntry("graph", "Print the kinematic graph: links as nodes, pairs as edges "
                          "(loop-closing ones dashed)."),
    "kinematics": CommandEntry("kinematics", "Velocities, accelerations and higher derivatives "
                               "of a link (GetLinkageDerivative)."),
    "animate": CommandEntry("animate", "Solve a motion frame after frame and export it "
                            "(VRML97, glTF, JSON)."),
    "ik": CommandEntry("ik", "Solve the inverse kinematics of a chain in closed form."),
    "export": CommandEntry("export", "Write the linkage as a robot description (MJCF, URDF, "
                           "SDFormat), loops closed."),
    "import": CommandEntry("import_", "Import a URDF or MJCF robot as a linkc model (checked "
                           "by compiling it first)."),
    "view": CommandEntry("view", "Write one self-contained HTML page that poses and plays "
                         "the linkage."),
    "serve": CommandEntry("serve", "Serve the viewer page on localhost, solving every slider "
                          "move with linkc."),
    "sweep": CommandEntry("sweep", "Measure many designs of a model: a grid or Latin-hypercube "
                          "samples of its parameters."),
    "synth": CommandEntry("synth", "Path synthesis: parameter values whose traced point passes "
                          "through target points."),
}


def build_command(name: str) -> Command:
    """The click command ``name`` of :data:`COMMANDS`: its module imported (registering it on
    :data:`app`), then built by typer as an eager group would build it."""
    importlib.import_module(f"linkc.cli.{COMMANDS[name].module}")
    for info in reversed(app.registered_commands):
        if info.name == name:
            return typer.main.get_command_from_info(
                info, pretty_exceptions_short=app.pretty_exceptions_short,
                rich_markup_mode=app.rich_markup_mode)
    raise RuntimeError(f"linkc.cli.{COMMANDS[name].module} does not register {name!r}")


def write_help(command: Command, ctx: Context, formatter: Any, rich_help: Any) -> None:
    """The help of ``command`` drawn without rich, straight to standard output as typer's
    rich help is; ``rich_help(ctx, formatter)`` when it is not drawn there."""
    from linkc.cli.plain_help import render_help

    text = render_help(command, ctx)
    if text is None:
        rich_help(ctx, formatter)
    else:
        sys.stdout.write(text)


class LinkcCommand(TyperCommand):
    """A ``linkc`` command: its help drawn without rich."""

    def format_help(self, ctx: Context, formatter: Any) -> None:
        write_help(self, ctx, formatter, super().format_help)


class LinkcTyper(typer.Typer):
    """typer's app whose commands are :class:`LinkcCommand` unless they say otherwise."""

    def command(self, name: str | None = None, *, cls: type[TyperCommand] | None = None,
                **kwargs: Any) -> Any:
        return super().command(name, cls=cls or LinkcCommand, **kwargs)


class LazyCommands(MutableMapping[str, "Command"]):
    """The commands of the group by name: every name of :data:`COMMANDS` (then any other
    command added), each built on first look-up."""

    def __init__(self, built: Mapping[str, Command]) -> None:
        self.built: dict[str, Command] = dict(built)

    def __getitem__(self, name: str) -> Command:
        if name not in self.built:
            if name not in COMMANDS:
                raise KeyError(name)
            self.built[name] = build_command(name)
        return self.built[name]

    def __setitem__(self, name: str, command: Command) -> None:
        self.built[name] = command

    def __delitem__(self, name: str) -> None:
        del self.built[name]

    def __iter__(self) -> Iterator[str]:
        yield from COMMANDS
        yield from (name for name in self.built if name not in COMMANDS)

    def __len__(self) -> int:
        return len(COMMANDS) + sum(name not in COMMANDS for name in self.built)

    def __contains__(self, name: object) -> bool:
        return name in COMMANDS or name in self.built


class LinkcGroup(TyperGroup):
    """The ``linkc`` group: lazy commands, and its help drawn without rich."""

    def __init__(self, *, commands: Mapping[str, Command] | None = None, **attrs: Any) -> None:
        super().__init__(commands=LazyCommands(commands or {}), **attrs)

    def list_commands(self, ctx: Context) -> list[str]:
        return list(self.commands)

    def summary(self, name: str) -> str:
        """The one-line help of command ``name`` (its module is not imported)."""
        if name in COMMANDS:
            return COMMANDS[name].summary
        command = self.commands[name]
        return command.short_help or command.help or ""

    def format_help(self, ctx: Context, formatter: Any) -> None:
        write_help(self, ctx, formatter, super().format_help)

    def get_help_option(self, ctx: Context) -> Any:
        option = super().get_help_option(ctx)
        if option is not None and getattr(option, "_runtime_param", False) is None:
            # the flag is None (not given) or True: nothing to coerce, so do not let typer
            # build a pydantic TypeAdapter (importing pydantic) for it on every command
            try:
                from typer._coercion import PassThroughRuntimeParam
            except ImportError:  # pragma: no cover - another typer: its own coercion
                return option
            option._runtime_param = PassThroughRuntimeParam(
                parameter_info=option.type_descriptor.parameter_info, annotation=bool)
        return option

    def parse_args(self, ctx: Context, args: list[str]) -> list[str]:
        if not args and self.no_args_is_help and not ctx.resilient_parsing:
            # the help, as a usage error (exit 2), without typer's rich error path
            self.format_help(ctx, None)
            ctx.exit(2)
        return super().parse_args(ctx, args)


app = LinkcTyper(
    name="linkc",
    cls=LinkcGroup,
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
    from linkc.cli.run import settings

    settings["debug"] = debug
    settings["no_cache"] = no_cache

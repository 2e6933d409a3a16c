"""The lazily registered command line: ``linkc --help`` lists every command module's command
with its one-line help, in typer's rich layout drawn without rich, and imports no command
module and no heavy library; ``linkc CMD --help`` still shows the command's full help.

The commands are checked against the command modules themselves (their ``@app.command``
lines), the top-level help against typer's own rich rendering of the same group.
"""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import sys
from pathlib import Path
from typing import Annotated

import pytest
import typer
from conftest import ROOT, run_cli
from typer.testing import CliRunner

from linkc.cli.app import COMMANDS, LinkcTyper, app, build_command

CLI = ROOT / "linkc" / "cli"
_REGISTERS = re.compile(r'^@app\.command\("([\w-]+)"', re.MULTILINE)
_SGR = re.compile(r"\x1b\[[0-9;]*m")
HANG_GUARD_SECONDS = 120


def registered_by_modules() -> dict[str, str]:
    """Every command some module of ``linkc/cli/`` registers, with that module's name."""
    out: dict[str, str] = {}
    for path in sorted(CLI.glob("*.py")):
        for name in _REGISTERS.findall(path.read_text()):
            assert name not in out, f"{name!r} registered by {out[name]} and {path.stem}"
            out[name] = path.stem
    return out


def listed(help_text: str) -> list[str]:
    """The command names of the Commands panel of a help text, in order."""
    panel = help_text.split("─ Commands ─", 1)[1]
    return [m.group(1) for m in re.finditer(r"^│ (\S+) ", panel, re.MULTILINE)]


def first_paragraph(text: str) -> str:
    import inspect

    return inspect.cleandoc(text).split("\n\n")[0].strip()


def test_the_table_is_every_command_of_the_modules() -> None:
    modules = registered_by_modules()
    assert len(modules) >= 15
    assert {name: entry.module for name, entry in COMMANDS.items()} == modules


def test_help_lists_every_registered_command_with_its_help() -> None:
    result = run_cli(["--help"])
    assert result.exit_code == 0
    assert listed(result.stdout) == list(COMMANDS)
    assert set(listed(result.stdout)) == set(registered_by_modules())
    flat = " ".join(result.stdout.replace("│", " ").split())
    for name in COMMANDS:
        help_text = build_command(name).help or ""
        assert " ".join(first_paragraph(help_text).split()) in flat, name


@pytest.mark.parametrize("name", list(COMMANDS))
def test_summary_is_the_commands_own_help(name: str) -> None:
    command = build_command(name)
    assert command.name == name
    assert COMMANDS[name].summary == first_paragraph(command.short_help or command.help or "")


def rich_and_plain(command, ctx, width: int, monkeypatch: pytest.MonkeyPatch):
    """Typer's rich help of ``command`` and :func:`render_help`'s, ``width`` wide."""
    from typer import rich_utils

    from linkc.cli.plain_help import render_help

    monkeypatch.setattr(rich_utils, "MAX_WIDTH", width)
    # typer reads $FORCE_COLOR once, when rich_utils is first imported (by any test)
    monkeypatch.setattr(rich_utils, "FORCE_TERMINAL", None)
    monkeypatch.setenv("COLUMNS", str(width))
    rich_out = io.StringIO()
    with contextlib.redirect_stdout(rich_out):
        rich_utils.rich_format_help(obj=command, ctx=ctx, markup_mode="rich")
    return rich_out.getvalue(), render_help(command, ctx, stream=io.StringIO())


@pytest.mark.parametrize("width", [50, 80, 132])
def test_root_help_is_typers_rich_help(width: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Byte for byte what typer's rich help of the same (fully loaded) group prints."""
    import typer.main

    group = typer.main.get_command(app)
    ctx = group.make_context("linkc", ["--debug"])
    rich_text, ours = rich_and_plain(group, ctx, width, monkeypatch)
    assert ours == rich_text
    assert "\x1b" not in ours


@pytest.mark.parametrize("width", [80, 100, 132])
@pytest.mark.parametrize("name", list(COMMANDS))
def test_command_help_is_typers_rich_help(name: str, width: int,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """Every command's help, byte for byte as typer's rich help prints it, drawn without rich
    from 80 columns up unless rich turns a code of it into an emoji (``trace:LINK:x`` ->
    ``trace🔗x``: typer's rich help draws that)."""
    import typer.main

    group = typer.main.get_command(app)
    root = group.make_context("linkc", ["--debug"])
    command = group.get_command(root, name)
    ctx = command.make_context(name, [], parent=root, resilient_parsing=True)
    rich_text, ours = rich_and_plain(command, ctx, width, monkeypatch)
    if ours is None:
        assert any(ch >= "\u1100" for ch in rich_text)
    else:
        assert ours == rich_text


@pytest.mark.parametrize("width", [30, 50, 60])
def test_narrow_command_help_is_typers_or_left_to_typer(width: int,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    import typer.main

    group = typer.main.get_command(app)
    root = group.make_context("linkc", ["--debug"])
    drawn = 0
    for name in COMMANDS:
        command = group.get_command(root, name)
        ctx = command.make_context(name, [], parent=root, resilient_parsing=True)
        rich_text, ours = rich_and_plain(command, ctx, width, monkeypatch)
        assert ours is None or ours == rich_text, name
        drawn += ours is not None
    assert width < 60 or drawn


probe = LinkcTyper(add_completion=False)


@probe.command("markup")
def _markup(a: Annotated[int, typer.Option(help="[bold]loud[/bold] words")] = 1) -> None:
    """Rich markup with a closing tag."""


@probe.command("ranged")
def _ranged(b: Annotated[int, typer.Option(min=0, max=3, help="Bounded.")] = 1) -> None:
    """A number range."""


@probe.command("envvar")
def _envvar(c: Annotated[str, typer.Option(envvar="LINKC_PROBE", help="From the "
                                           "environment.")] = "x") -> None:
    """An environment variable."""


@probe.command("emoji")
def _emoji(d: Annotated[str, typer.Option(help="trace:LINK:x,y,z and \\[k] kept")] = "x",
           ) -> None:
    """An emoji code and an escaped bracket."""


@probe.command("plain")
def _plain(e: Annotated[str, typer.Option(help="A style tag [k] is dropped: loops[k].x, "
                                          "x,y,z[:tx,ty,tz]")] = "x",
           f: Annotated[int, typer.Argument(help="Required.")] = ...) -> None:
    """Drawn here: a tag rich drops, brackets it keeps, a required argument."""


@pytest.mark.parametrize("name", ["markup", "ranged", "envvar", "emoji"])
def test_what_is_not_drawn_is_left_to_typer(name: str) -> None:
    """Rich markup with closing tags, number ranges, environment variables, emoji codes:
    typer's rich help draws them."""
    import typer.main

    from linkc.cli.plain_help import render_help

    group = typer.main.get_command(probe)
    root = group.make_context("probe", ["plain", "1"])
    command = group.get_command(root, name)
    ctx = command.make_context(name, [], parent=root, resilient_parsing=True)
    assert render_help(command, ctx, stream=io.StringIO()) is None
    result = CliRunner().invoke(probe, [name, "--help"])
    assert result.exit_code == 0 and command.help in result.stdout


def test_markup_rich_drops_is_dropped_here_too(monkeypatch: pytest.MonkeyPatch) -> None:
    import typer.main

    group = typer.main.get_command(probe)
    root = group.make_context("probe", ["plain", "1"])
    command = group.get_command(root, "plain")
    ctx = command.make_context("plain", [], parent=root, resilient_parsing=True)
    rich_text, ours = rich_and_plain(command, ctx, 80, monkeypatch)
    assert ours == rich_text
    assert "loops.x" in ours and "x,y,z[:tx,ty,tz]" in ours and "*    f " in ours


def test_root_help_colours_only_when_asked(monkeypatch: pytest.MonkeyPatch) -> None:
    plain = run_cli(["--help"]).stdout
    monkeypatch.setenv("FORCE_COLOR", "1")
    coloured = run_cli(["--help"]).stdout
    assert "\x1b[" in coloured and _SGR.sub("", coloured) == plain
    monkeypatch.setenv("NO_COLOR", "1")
    assert run_cli(["--help"]).stdout == plain


def test_no_command_is_the_help_as_a_usage_error() -> None:
    bare = run_cli([])
    assert bare.exit_code == 2 and bare.stderr == ""
    assert bare.stdout + "\n" == run_cli(["--help"]).stdout


def test_unknown_commands_still_get_suggestions() -> None:
    result = run_cli(["chek"])
    assert result.exit_code == 2
    assert "No such command 'chek'. Did you mean 'check', 'schema'?" in result.stderr


@pytest.mark.parametrize("name", list(COMMANDS))
def test_command_help_shows_every_option(name: str) -> None:
    result = run_cli([name, "--help"])
    assert result.exit_code == 0, result.stderr
    # typer's rich help (what plain_help leaves to it) keeps colours an earlier test forced
    stdout = _SGR.sub("", result.stdout)
    assert f"Usage: linkc {name} [OPTIONS]" in stdout
    command = build_command(name)
    for param in command.params:
        for opt in param.opts:
            if opt.startswith("-"):
                assert opt in stdout, (name, opt)
    assert " ".join(first_paragraph(command.help or "").split()) in " ".join(
        stdout.replace("│", " ").split())


def imported_by(args: list[str], tmp_path: Path) -> tuple[int, set[str], str]:
    """Run ``python -m linkc ARGS`` as the interpreter does (runpy) in a fresh process; its
    exit status, the modules it imported, and what it printed."""
    code = (
        "import runpy, sys\n"
        f"sys.argv = ['linkc', *{args!r}]\n"
        "try:\n"
        "    runpy.run_module('linkc', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as exit:\n"
        "    status = exit.code\n"
        "print('\\nSTATUS=%s MODULES=%s' % (status, ','.join(sorted(sys.modules))))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                            text=True, timeout=HANG_GUARD_SECONDS, check=False,
                            env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    last = result.stdout.splitlines()[-1]
    status, modules = re.fullmatch(r"STATUS=(\S+) MODULES=(.*)", last).groups()
    return int(status), set(modules.split(",")), result.stdout


HEAVY = ("numpy", "sympy", "scipy", "pydantic", "yaml", "trimesh", "matplotlib", "lark")


def test_help_imports_no_command_module_and_no_heavy_library(tmp_path: Path) -> None:
    status, modules, out = imported_by(["--help"], tmp_path)
    assert status == 0 and set(listed(out)) == set(COMMANDS)
    assert not [m for m in HEAVY + ("rich",) if m in modules]
    commands = {f"linkc.cli.{entry.module}" for entry in COMMANDS.values()}
    assert not commands & modules
    status, modules, out = imported_by(["--version"], tmp_path)
    assert status == 0 and out.startswith("linkc ")
    assert not [m for m in HEAVY + ("rich",) if m in modules]


@pytest.mark.parametrize("name", ["schema", "pose", "sweep"])
def test_command_help_imports_its_module_only(name: str, tmp_path: Path) -> None:
    status, modules, out = imported_by([name, "--help"], tmp_path)
    assert status == 0 and f"Usage: python -m linkc {name} [OPTIONS]" in out
    assert not [m for m in HEAVY if m in modules]
    assert f"linkc.cli.{COMMANDS[name].module}" in modules
    assert "linkc.cli.check" not in modules and "linkc.cli.synth" not in modules


def test_flags_show_no_type_and_repeatable_options_show_their_element() -> None:
    """A flag takes no value, so its help shows no type (typer 0.29 wrote ``<bool>``); a
    repeatable option or argument shows ``<str>``, not ``<list[str]>``."""
    from linkc.cli.app import COMMANDS

    for name in ["", *COMMANDS]:
        result = run_cli([name, "--help"] if name else ["--help"])
        assert result.exit_code == 0, (name, result.stderr)
        assert "<bool>" not in result.stdout and "<list[" not in result.stdout, name
    assert re.search(r"--json +Print the pose as JSON", run_cli(["pose", "--help"]).stdout)

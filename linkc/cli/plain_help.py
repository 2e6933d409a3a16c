"""The help of ``linkc`` and of its commands drawn without rich, in the layout of typer's rich
help: the usage, the help text, Arguments and Options panels (and the Commands panel of the
group) in rounded boxes at the console's width, colours only on a terminal. Importing rich
and typer's rich help costs more than the rest of ``linkc --help``.

:func:`render_help` returns ``None`` for what it does not draw exactly as typer does (rich
closing tags or emoji codes in a help text, wide characters, environment variables, number ranges,
help panels, deprecated commands, epilogs, columns too narrow for the help text): the caller
then lets typer draw it. ``tests/test_cli_help.py`` compares the two byte for byte.
"""

from __future__ import annotations

import inspect
import sys
from typing import TYPE_CHECKING, Any

from typer.core import TyperArgument, TyperGroup, TyperOption

from linkc.cli.plain_text import (
    BOLD,
    COMMAND,
    DIM,
    OPTION,
    REQUIRED,
    TYPES,
    USAGE,
    Painter,
    Unsupported,
    checked,
    console_width,
    pad,
    use_colour,
    wrap,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from typer import Context
    from typer._click import Command

def panel(title: str, rows: list[str], width: int, paint: Painter) -> list[str]:
    """``rows`` (already ``width - 4`` columns, possibly styled) in a rounded box titled
    ``title``."""
    rule = "─" * max(width - 5 - len(title), 0)
    lines = [paint("╭─", DIM) + paint(f" {title} ", DIM) + paint(rule + "╮", DIM)]
    lines += [paint("│", DIM) + f" {row} " + paint("│", DIM) for row in rows]
    lines.append(paint("╰" + "─" * (width - 2) + "╯", DIM))
    return lines


def param_help(param: Any, ctx: Context) -> list[str]:
    """The items of a parameter's help cell: its help text, its default, ``[required]``."""
    envvar = getattr(param, "envvar", None)
    if envvar is None and getattr(param, "allow_from_autoenv", None) and param.name:
        envvar = ctx.auto_envvar_prefix  # typer shows ``PREFIX_NAME`` when it is set
    if (envvar and getattr(param, "show_envvar", False)) or getattr(param, "rich_help_panel",
                                                                     None):
        raise Unsupported(param.name)
    items = []
    if param.help:
        paragraphs = param.help.split("\n\n")
        if any(p.startswith("\b") for p in paragraphs):
            raise Unsupported(param.name)
        text = "\n".join(p.replace("\n", " ").strip() for p in paragraphs).strip()
        items.append(checked(inspect.cleandoc(text)))
    default = param._extract_default_help_str(ctx=ctx)
    custom = isinstance(param.show_default, str)
    if custom or (default is not None and (param.show_default or ctx.show_default)):
        text = param._get_default_string(ctx=ctx, show_default_is_str=custom,
                                         default_value=default)
        if text:
            items.append(f"[default: {text}]")
    if param.required:
        items.append("[required]")
    return items


def param_cells(param: Any, ctx: Context) -> list[str]:
    """The name and type columns of a parameter: long names, short names (an argument's
    name), secondary long and short names, the type."""
    shown = None
    if isinstance(param, TyperArgument):
        shown = param.display_name_raw
        if param.metavar is None and param.nargs != 1:
            shown += "..."
    cells: list[list[str]] = [[], [], [], []]
    for k, opts in ((0, param.opts), (2, param.secondary_opts)):
        for opt in opts:
            if "--" in opt:
                cells[k].append(opt)
            else:
                cells[k + 1].append(shown or opt)
    if param._get_number_range_help_str():
        raise Unsupported(param.name)
    kind = param.display_type_rich(ctx=ctx) or ""
    return [",".join(c) for c in cells] + [kind]


def help_lines(items: list[str], width: int) -> list[str]:
    """The help cell's items as rich's ``Columns`` lays them out ``width`` wide: side by side
    when they fit, else one under the other."""
    if len(items) > 2:
        raise Unsupported(items)
    if not items:
        return [""]
    if len(items) == 2:
        first, second = (min(max(map(len, i.split("\n"))), width) for i in items)
        if first + 1 + second <= width:
            left, right = wrap(items[0], first), wrap(items[1], second)
            left += [""] * (len(right) - len(left))
            right += [""] * (len(left) - len(right))
            return [(a.ljust(first) + " " + b).rstrip() for a, b in zip(left, right, strict=True)]
    return [line for item in items for line in wrap(item, width)]


def params_rows(params: list[Any], ctx: Context, inner: int, paint: Painter) -> list[str]:
    """The rows of an Arguments or Options panel, ``inner`` columns wide."""
    if not params:
        return []
    table = [(param_cells(p, ctx), param_help(p, ctx), bool(p.required)) for p in params]
    if any(required for _, _, required in table):
        table = [(["*" if required else "", *cells], items, required)
                 for cells, items, required in table]
    count = len(table[0][0])
    widths = [max(len(cells[i]) for cells, _, _ in table) for i in range(count)]
    # the first column has no left padding, every other one a space on each side; the
    # help column takes the rest (rich shrinks other columns too below that: not drawn here)
    padded = [w + (1 if i == 0 else 2) for i, w in enumerate(widths)]
    starts = [sum(padded[:i]) + (0 if i == 0 else 1) for i in range(count)]
    help_at = sum(padded) + 1
    if inner - help_at + 1 < max(padded):
        raise Unsupported("narrow")
    rows = []
    for cells, items, _ in table:
        lines = help_lines(items, inner - help_at)
        head, column = "", 0
        for i, cell in enumerate(cells):
            style = REQUIRED if cell == "*" else (TYPES if i == count - 1 else OPTION)
            head += " " * (starts[i] - column) + paint(cell, style)
            column = starts[i] + len(cell)
        rows.append(pad(head + " " * (help_at - column) + lines[0], inner))
        rows += [pad(" " * help_at + line, inner) for line in lines[1:]]
    return rows


def commands_rows(group: Any, ctx: Context, inner: int, paint: Painter) -> list[str]:
    """The rows of the Commands panel: each name and its one-line help (the group's
    ``summary``, which imports no command module)."""
    names = group.list_commands(ctx)
    if not names:
        return []
    name_width = max(len(n) for n in names)
    text_at = name_width + 2
    rows = []
    for name in names:
        summary = checked(inspect.cleandoc(group.summary(name)).split("\n\n")[0].strip())
        lines = wrap(summary, inner - text_at)
        rows.append(pad(paint(name.ljust(name_width), COMMAND) + paint(" ", COMMAND) + " "
                        + lines[0], inner))
        rows += [pad(" " * text_at + line, inner) for line in lines[1:]]
    return rows


def head_lines(command: Command, ctx: Context, width: int, paint: Painter) -> list[str]:
    """The usage (bold, between blank lines) and the help text."""
    blank = " " * width
    out = [paint(blank, BOLD)]
    for line in wrap(command.get_usage(ctx), width - 2):
        styled = (paint("Usage: ", USAGE) + paint(line[7:], BOLD) if line.startswith("Usage: ")
                  else paint(line, BOLD))
        out.append(paint(" ", BOLD) + styled + paint(" " * (width - 2 - len(line)), BOLD)
                   + paint(" ", BOLD))
    out.append(paint(blank, BOLD))
    if command.help:
        first, *rest = inspect.cleandoc(command.help).partition("\f")[0].split("\n\n")
        if first.startswith("\b"):
            raise Unsupported(command.name)
        lines = wrap(checked(inspect.cleandoc(first.replace("\n", " ").strip())), width - 2)
        if rest:
            text = checked(inspect.cleandoc("\n\n".join(rest)))
            lines += [""] + [paint(line, DIM) for line in wrap(text, width - 2)]
        out += [" " + pad(line, width - 2) + " " for line in lines]
        out.append(blank)
    return out


def render_help(command: Command, ctx: Context, stream: Any = None) -> str | None:
    """The whole help of ``command`` (a command, or the group with a ``summary`` of each
    command) as typer's rich help prints it to ``stream`` (default: standard output), or
    ``None`` when it is not drawn here."""
    if command.deprecated or command.epilog:
        return None
    width = console_width()
    paint = Painter(use_colour(sys.stdout if stream is None else stream))
    params = [p for p in command.get_params(ctx) if not getattr(p, "hidden", False)]
    inner = width - 4
    try:
        out = head_lines(command, ctx, width, paint)
        panels = [("Arguments", params_rows([p for p in params if isinstance(p, TyperArgument)],
                                            ctx, inner, paint)),
                  ("Options", params_rows([p for p in params if isinstance(p, TyperOption)],
                                          ctx, inner, paint))]
        if isinstance(command, TyperGroup):
            panels.append(("Commands", commands_rows(command, ctx, inner, paint)))
    except Unsupported:
        return None
    for title, rows in panels:
        if rows:
            out += panel(title, rows, width, paint)
    return "\n".join(out) + "\n"

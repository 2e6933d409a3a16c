"""``linkc --help`` drawn without rich, in the layout of typer's rich help (usage, help text,
an Options panel and a Commands panel in rounded boxes, the console's width, colours only on
a terminal), so that listing the commands imports neither rich nor any command module.

The commands' one-line help comes from the group's table (:data:`linkc.cli.app.COMMANDS`);
``linkc CMD --help`` is still typer's rich help of the command.
"""

from __future__ import annotations

import inspect
import os
import re
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - typing only
    from typer import Context

    from linkc.cli.app import LinkcGroup

_SGR = re.compile(r"\x1b\[[0-9;]*m")
#: SGR codes of typer's rich styles
BOLD, DIM, USAGE, OPTION, TYPES, COMMAND, REQUIRED = "1", "2", "1;33", "1;36", "1;33", "1;36", "31"


def console_width() -> int:
    """The width rich would give the help: ``$TERMINAL_WIDTH``, ``$COLUMNS``, the terminal's
    width, else 80."""
    for variable in ("TERMINAL_WIDTH", "COLUMNS"):
        value = os.environ.get(variable, "")
        if value.isdigit() and int(value) > 0:
            return int(value)
    width = 0
    for fd in (0, 1, 2):
        try:
            width = os.get_terminal_size(fd).columns
        except (AttributeError, ValueError, OSError):  # not a terminal
            continue
        break
    if width and os.environ.get("TERM", "").lower() in ("dumb", "unknown"):
        return 80
    return width or 80


def use_colour(stream: Any) -> bool:
    """Colours as rich decides them: forced by ``$FORCE_COLOR``, ``$PY_COLORS`` or
    ``$GITHUB_ACTIONS``, else on a terminal that is not dumb; never with ``$NO_COLOR``."""
    env = os.environ
    if env.get("_TYPER_FORCE_DISABLE_TERMINAL") or env.get("NO_COLOR"):
        return False
    if env.get("GITHUB_ACTIONS") or env.get("FORCE_COLOR") or env.get("PY_COLORS"):
        return True
    isatty = getattr(stream, "isatty", None)
    if not (isatty and isatty()):
        return False
    return env.get("TERM", "").lower() not in ("dumb", "unknown")


def wrap(text: str, width: int) -> list[str]:
    """``text`` wrapped at ``width`` columns word by word, its own line breaks kept (words
    longer than a line are cut)."""
    width = max(width, 1)
    lines: list[str] = []
    for paragraph in text.split("\n"):
        current = ""
        for word in paragraph.split():
            while len(word) > width:
                if current:
                    lines.append(current)
                    current = ""
                lines.append(word[:width])
                word = word[width:]
            if current and len(current) + 1 + len(word) <= width:
                current += " " + word
            elif current:
                lines.append(current)
                current = word
            else:
                current = word
        lines.append(current)
    return lines


class Painter:
    """Text in SGR styles, or plain."""

    def __init__(self, colour: bool) -> None:
        self.colour = colour

    def __call__(self, text: str, sgr: str) -> str:
        return f"\x1b[{sgr}m{text}\x1b[0m" if self.colour and text else text


def panel(title: str, rows: list[str], width: int, paint: Painter) -> list[str]:
    """``rows`` (already ``width - 4`` columns, possibly styled) in a rounded box titled
    ``title``."""
    rule = "─" * max(width - 5 - len(title), 0)
    lines = [paint("╭─", DIM) + paint(f" {title} ", DIM) + paint(rule + "╮", DIM)]
    lines += [paint("│", DIM) + f" {row} " + paint("│", DIM) for row in rows]
    lines.append(paint("╰" + "─" * (width - 2) + "╯", DIM))
    return lines


def option_cells(param: Any, ctx: Context) -> tuple[list[str], str, bool]:
    """The columns of an option as typer's rich help draws them: long names, short names,
    secondary long and short names, the type; then its help text and whether it is
    required."""
    longs = [o for o in param.opts if "--" in o]
    shorts = [o for o in param.opts if "--" not in o]
    sec_longs = [o for o in param.secondary_opts if "--" in o]
    sec_shorts = [o for o in param.secondary_opts if "--" not in o]
    display = getattr(param, "display_type_rich", None)
    kind = display(ctx=ctx) if display else param.make_metavar(ctx)
    items = [" ".join(inspect.cleandoc(param.help or "").split())]  # one paragraph
    extract = getattr(param, "_extract_default_help_str", None)
    if extract is not None:
        default = extract(ctx=ctx)
        custom = isinstance(param.show_default, str)
        if custom or (default is not None and (param.show_default or ctx.show_default)):
            text = param._get_default_string(ctx=ctx, show_default_is_str=custom,
                                             default_value=default)
            if text:
                items.append(f"[default: {text}]")
    if param.required:
        items.append("[required]")
    cells = [",".join(longs), ",".join(shorts), ",".join(sec_longs), ",".join(sec_shorts),
             kind or ""]
    return cells, " ".join(i for i in items if i), bool(param.required)


def options_rows(group: LinkcGroup, ctx: Context, inner: int, paint: Painter) -> list[str]:
    """The rows of the Options panel, ``inner`` columns wide."""
    table = [option_cells(p, ctx) for p in group.get_params(ctx) if not getattr(p, "hidden",
                                                                             False)]
    if any(required for _, _, required in table):
        table = [(["*" if required else "", *cells], text, required)
                 for cells, text, required in table]
    if not table:
        return []
    count = len(table[0][0])
    widths = [max(len(cells[i]) for cells, _, _ in table) for i in range(count)]
    # the first column has no left padding; every other one a space on each side
    starts, at = [], 0
    for i, w in enumerate(widths):
        at += 0 if i == 0 else 1
        starts.append(at)
        at += w + 1
    help_at = at + 1
    rows = []
    for cells, text, _ in table:
        lines = wrap(text, inner - help_at)
        head, column = "", 0
        for i, cell in enumerate(cells):
            style = REQUIRED if cell == "*" else (TYPES if i == count - 1 else OPTION)
            head += " " * (starts[i] - column) + paint(cell, style)
            column = starts[i] + len(cell)
        rows.append(_pad(head + " " * (help_at - column) + lines[0], inner))
        rows += [_pad(" " * help_at + line, inner) for line in lines[1:]]
    return rows


def _pad(text: str, inner: int) -> str:
    """``text`` padded with spaces to ``inner`` visible columns (SGR codes take none)."""
    visible = len(_SGR.sub("", text))
    return text + " " * max(inner - visible, 0)


def commands_rows(group: LinkcGroup, ctx: Context, inner: int, paint: Painter) -> list[str]:
    """The rows of the Commands panel: each name and its one-line help."""
    names = group.list_commands(ctx)
    if not names:
        return []
    name_width = max(len(n) for n in names)
    text_at = name_width + 2
    rows = []
    for name in names:
        lines = wrap(inspect.cleandoc(group.summary(name)).split("\n\n")[0].strip(),
                     inner - text_at)
        rows.append(_pad(paint(name.ljust(name_width), COMMAND) + paint(" ", COMMAND) + " "
                         + lines[0], inner))
        rows += [_pad(" " * text_at + line, inner) for line in lines[1:]]
    return rows


def render_root_help(group: LinkcGroup, ctx: Context, stream: Any = None) -> str:
    """The whole help of the group as ``stream`` (default: standard output) shows it."""
    width = console_width()
    paint = Painter(use_colour(sys.stdout if stream is None else stream))
    blank = " " * width
    out = [paint(blank, BOLD)]
    for line in wrap(group.get_usage(ctx), width - 2):
        styled = (paint("Usage: ", USAGE) + paint(line[7:], BOLD) if line.startswith("Usage: ")
                  else paint(line, BOLD))
        out.append(paint(" ", BOLD) + styled + paint(" " * (width - 2 - len(line)), BOLD)
                   + paint(" ", BOLD))
    out.append(paint(blank, BOLD))
    if group.help:
        first, *rest = inspect.cleandoc(group.help).partition("\f")[0].split("\n\n")
        lines = wrap(first.replace("\n", " ").strip(), width - 2)
        if rest:
            lines += [""] + [paint(line, DIM) for line in wrap("\n\n".join(rest), width - 2)]
        out += [" " + _pad(line, width - 2) + " " for line in lines]
        out.append(blank)
    inner = width - 4
    for title, rows in (("Options", options_rows(group, ctx, inner, paint)),
                        ("Commands", commands_rows(group, ctx, inner, paint))):
        if rows:
            out += panel(title, rows, width, paint)
    return "\n".join(out) + "\n"

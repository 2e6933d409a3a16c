"""Text as typer's rich help prints it, without rich: rich markup read as rich reads it,
words wrapped as rich wraps them, the console's width and whether it takes colours (SGR
codes of typer's styles). What rich would print otherwise raises :class:`Unsupported`.
"""

from __future__ import annotations

import os
import re
from typing import Any

_SGR = re.compile(r"\x1b\[[0-9;]*m")
_WORD = re.compile(r"\s*\S+\s*")
#: a rich markup tag (rich.markup.RE_TAGS), an emoji code
_TAG = re.compile(r"((\\*)\[([a-z#/@][^[]*?)])")
_EMOJI = re.compile(r"(:(\S*?)(?:(?:\-)(emoji|text))?:)")  # rich._emoji_replace
#: SGR codes of typer's rich styles
BOLD, DIM, USAGE, OPTION, TYPES, COMMAND, REQUIRED = "1", "2", "1;33", "1;36", "1;33", "1;36", "31"


class Unsupported(Exception):
    """Something typer's rich help draws that this module does not."""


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


def checked(text: str) -> str:
    """``text`` as typer's rich help prints it: rich markup read (a style tag such as
    ``[k]`` is dropped, ``\\[`` is a literal bracket); closing and meta tags, emoji codes and
    wide characters are not drawn here."""
    out, position = [], 0
    for match in _TAG.finditer(text):
        full, escapes, tag = match.groups()
        out.append(text[position:match.start()])
        position = match.end()
        backslashes, escaped = divmod(len(escapes), 2)
        out.append("\\" * backslashes)
        if escaped:
            out.append(full[len(escapes):])
        elif tag.startswith(("/", "@")):
            raise Unsupported(text)
    out.append(text[position:])
    plain = "".join(out)
    if any(ch >= "\u1100" for ch in plain) or emoji_codes(plain):
        raise Unsupported(text)
    return plain


def emoji_codes(text: str) -> list[str]:
    """The emoji codes (``:link:``) rich would replace in ``text``."""
    names = [match.group(2).lower() for match in _EMOJI.finditer(text)]
    if not names:
        return []
    from rich._emoji_codes import EMOJI

    return [name for name in names if name in EMOJI]


def wrap(text: str, width: int) -> list[str]:
    """``text`` wrapped at ``width`` columns as rich wraps it: its own line breaks kept,
    word by word (a word longer than a line is not drawn here)."""
    width = max(width, 1)
    lines: list[str] = []
    for line in text.split("\n"):
        breaks, offset = [], 0
        for match in _WORD.finditer(line):
            start, word = match.start(), match.group()
            length = len(word.rstrip())
            if width - offset >= length:
                offset += len(word)
            elif length > width:  # folded or cut with an ellipsis, as the place decides
                raise Unsupported(word)
            elif offset and start:
                breaks.append(start)
                offset = len(word)
        edges = [0, *breaks, len(line)]
        lines += [line[a:b].rstrip() for a, b in zip(edges, edges[1:], strict=False)]
    return lines


class Painter:
    """Text in SGR styles, or plain."""

    def __init__(self, colour: bool) -> None:
        self.colour = colour

    def __call__(self, text: str, sgr: str) -> str:
        return f"\x1b[{sgr}m{text}\x1b[0m" if self.colour and text else text


def pad(text: str, width: int) -> str:
    """``text`` padded with spaces to ``width`` visible columns (SGR codes take none)."""
    return text + " " * max(width - len(_SGR.sub("", text)), 0)

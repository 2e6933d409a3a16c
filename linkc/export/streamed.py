"""Text an exporter renders piece by piece while it is written (a long motion's JSON on
standard output), instead of one string held in memory."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass


@dataclass(frozen=True)
class StreamedText:
    """``pieces()`` yields the text in order. The renderer checks everything that could fail
    before it returns one, so writing the pieces cannot fail half-way."""

    pieces: Callable[[], Iterator[str]]

    def text(self) -> str:
        """The whole text (for a file, written atomically at once)."""
        return "".join(self.pieces())

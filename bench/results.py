"""``bench/RESULTS.md``: each benchmark script owns one ``## `` section of it."""

from __future__ import annotations

import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"


def write_section(heading: str, text: str) -> None:
    """Replace the section that starts with ``heading`` by ``text`` (up to the next
    ``## `` heading), or append ``text`` when the file has no such section."""
    old = RESULTS.read_text() if RESULTS.exists() else ""
    start = old.find(heading)
    if start < 0:
        new = old.rstrip("\n") + ("\n\n" if old.strip() else "") + text
    else:
        end = old.find("\n## ", start + len(heading))
        new = old[:start] + text + (old[end + 1:] if end >= 0 else "")
    RESULTS.write_text(new)


def publish(heading: str, section: str) -> None:
    """Print a script's ``section``; with ``--write`` on its command line, also write it into
    RESULTS.md under ``heading`` (without, nothing is written)."""
    print(section)
    if "--write" in sys.argv[1:]:
        write_section(heading, section)

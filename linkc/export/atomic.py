"""Atomic file writing: a temporary file in the target's folder, then ``os.replace``.

A writer that fails (an exception of any kind) leaves no partial file behind, and an
existing target stays untouched. OS errors become located :class:`LinkcError`.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from linkc.errors import LinkcError, Location


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open ``path`` for writing (``"w"`` text as UTF-8 with ``\\n``, or ``"wb"``) atomically.

    The file appears under its name only when the ``with`` block ends without an exception.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise LinkcError(
            f"cannot write {target}: {exc.strerror or exc}", Location(str(target))
        ) from exc
    tmp = Path(tmp_name)
    try:
        if mode == "w":
            handle: IO = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        else:
            handle = os.fdopen(fd, "wb")
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        try:
            file_mode = target.stat().st_mode & 0o7777
        except OSError:
            file_mode = 0o666 & ~_umask()
        os.chmod(tmp, file_mode)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):
            raise LinkcError(
                f"cannot write {target}: {exc.strerror or exc}", Location(str(target))
            ) from exc
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)

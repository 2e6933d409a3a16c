"""Reading input files without ever blocking on them (issue 15): regular files only.

``linkc check`` reads untrusted folders. A FIFO named ``model.yaml`` would block a plain
``open()`` forever and a device could be read without end, so every model and mesh file is
checked with ``os.stat`` first, opened with ``O_NONBLOCK`` and checked again with
``fstat`` (a node swapped in between cannot block either). Only the standard library is
used here; callers turn the exceptions into located errors.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import stat
from collections.abc import Iterator

#: while a :func:`recording` is active: the files read or looked at (compile cache manifest)
_READS: contextvars.ContextVar[list[tuple[str, str | None]] | None] = contextvars.ContextVar(
    "linkc_reads", default=None)


@contextlib.contextmanager
def recording() -> Iterator[list[tuple[str, str | None]]]:
    """Collect what :func:`read_regular` and :func:`node_kind` are asked about inside the
    block, in order: ``(absolute path, "sha256:<hex>" of the bytes read)``, or ``(path,
    None)`` for a path that was only looked at or could not be read."""
    reads: list[tuple[str, str | None]] = []
    token = _READS.set(reads)
    try:
        yield reads
    finally:
        _READS.reset(token)


def _record(path: str | os.PathLike[str], data: bytes | None = None) -> None:
    reads = _READS.get()
    if reads is not None:
        with contextlib.suppress(TypeError, ValueError, OSError):
            digest = None
            if data is not None:
                import hashlib

                digest = "sha256:" + hashlib.sha256(data).hexdigest()
            reads.append((os.path.abspath(os.fspath(path)), digest))


class NotRegularFile(OSError):
    """The path names a directory, a FIFO, a device or a socket (``kind`` says which)."""

    def __init__(self, kind: str) -> None:
        super().__init__(kind)
        self.kind = kind


def _kind_of_node(mode: int) -> str | None:
    """What a non-regular node is ("a directory", "a FIFO", ...); None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def node_kind(path: str | os.PathLike[str]) -> str | None:
    """None for a regular file (links followed), ``"missing"`` when nothing is there, else
    what it is (``"a directory"``, ``"a FIFO (named pipe)"``, ...). Other OS errors (a
    symlink loop, a name too long) and ``ValueError`` (a NUL byte) propagate."""
    _record(path)
    try:
        return _kind_of_node(os.stat(path).st_mode)
    except FileNotFoundError:
        return "missing"


def read_regular(path: str | os.PathLike[str], limit: int) -> bytes:
    """At most ``limit`` bytes of the regular file ``path``.

    Raises :class:`NotRegularFile` for anything else, ``FileNotFoundError``, other
    ``OSError`` s and ``ValueError`` (a NUL byte in the name) as ``open`` would.
    """
    _record(path)
    data = _read_regular(path, limit)
    _record(path, data)
    return data


def _read_regular(path: str | os.PathLike[str], limit: int) -> bytes:
    kind = _kind_of_node(os.stat(path).st_mode)
    if kind is not None:
        raise NotRegularFile(kind)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    try:
        kind = _kind_of_node(os.fstat(fd).st_mode)
        if kind is not None:
            raise NotRegularFile(kind)
        chunks: list[bytes] = []
        size = 0
        while size < limit:
            chunk = os.read(fd, min(limit - size, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)

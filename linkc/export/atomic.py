"""Writing output files so that nothing is ever half-written or destroyed.

The output policy, by what the target path names (links followed):

- a **regular file**, or nothing yet: written to a temporary file in the target's folder,
  flushed and synced, then renamed over the target with ``os.replace`` (atomic). The mode of
  an existing file is kept. A **read-only** existing file (no write bit, or not writable by
  this user) is refused unless replacing it is allowed (``--force``,
  :func:`allow_replace_read_only`);
- a **symbolic link**: its final target is written as above; the link stays a link;
- a **character device or a FIFO** (``/dev/stdout``, a named pipe, a terminal): written
  directly, streamed, with no temporary file; the node is never replaced;
- a directory, a block device or a socket: refused.

:class:`OutputSet` is the transaction of a run that writes several files: every temporary
file is written first, and the renames happen only when all of them (and every streamed
output) succeeded; a failure of any kind (an exception, a full disk, Ctrl-C) removes every
temporary file and leaves every old output untouched. While temporary files exist,
SIGTERM and SIGHUP are handled like SIGINT: the temporary files are removed, then the
process ends by the same signal. OS errors become located :class:`LinkcError` s.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from linkc.errors import LinkcError, Location, quote

#: whether read-only targets may be replaced (the command line's ``--force``)
_FORCE: contextvars.ContextVar[bool] = contextvars.ContextVar("linkc_force", default=False)

#: signals that remove the temporary files before ending the process
_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


@contextlib.contextmanager
def allow_replace_read_only(enabled: bool = True) -> Iterator[None]:
    """Within the block, outputs may replace read-only files (``--force``)."""
    token = _FORCE.set(bool(enabled))
    try:
        yield
    finally:
        _FORCE.reset(token)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _error(target: str | Path, reason: str) -> LinkcError:
    return LinkcError(f"cannot write {quote(os.fspath(target))}: {reason}",
                      Location(os.fspath(target)))


@dataclass
class _Plan:
    """Where and how one output goes: ``stream`` (write ``path`` directly) or a rename of a
    temporary file onto ``final`` (the link target for a symlink)."""

    path: str
    final: str
    stream: bool
    mode: int | None  # the mode to give the new file (None: the default from the umask)


def plan_output(path: str | os.PathLike[str], *, force: bool | None = None) -> _Plan:
    """Decide how ``path`` is written (see the module docstring); raises LinkcError for
    targets that must not be written."""
    name = os.fspath(path)
    allow = _FORCE.get() if force is None else force
    try:
        st = os.stat(name)  # follows links: what the output really lands on
    except FileNotFoundError:
        st = None
    except (OSError, ValueError) as exc:
        raise _error(name, getattr(exc, "strerror", None) or str(exc)) from None
    if st is not None:
        mode = st.st_mode
        if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
            return _Plan(name, name, True, None)
        if stat.S_ISDIR(mode):
            raise _error(name, "it is a directory")
        if not stat.S_ISREG(mode):
            kind = "a block device" if stat.S_ISBLK(mode) else "not a regular file"
            raise _error(name, f"it is {kind}; linkc writes only files, FIFOs and "
                         "character devices")
    final = os.path.realpath(name) if os.path.islink(name) else name
    if st is None:
        return _Plan(name, final, False, None)
    read_only = not (st.st_mode & 0o222) or not os.access(final, os.W_OK)
    if read_only and not allow:
        raise _error(name, "the file is read-only (use --force to replace it)")
    return _Plan(name, final, False, st.st_mode & 0o7777)


class _Staged:
    """One temporary file of an :class:`OutputSet`."""

    def __init__(self, plan: _Plan, tmp: Path) -> None:
        self.plan = plan
        self.tmp = tmp


class OutputSet:
    """A transaction over several output files (see the module docstring).

    >>> with OutputSet() as outputs:            # doctest: +SKIP
    ...     outputs.write_text("a.wrl", vrml)
    ...     outputs.write_bytes("a.glb", glb)
    ... # both appear here, or neither does

    ``"-"`` is standard output (written when the set commits). ``force`` allows replacing
    read-only files (default: :func:`allow_replace_read_only`).
    """

    def __init__(self, *, force: bool | None = None) -> None:
        self.force = force
        self._staged: list[_Staged] = []
        self._streams: list[tuple[_Plan | None, bytes | str]] = []
        self._done = False

    # -- the transaction -----------------------------------------------------------------
    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, kind: type[BaseException] | None, *_: object) -> None:
        if kind is None:
            self.commit()
        else:
            self.abort()

    def abort(self) -> None:
        """Remove every temporary file; no target is touched."""
        staged, self._staged, self._streams = self._staged, [], []
        for item in staged:
            with contextlib.suppress(OSError):
                item.tmp.unlink()
        _forget(self)
        self._done = True

    def commit(self) -> None:
        """Write the streamed outputs, then rename every temporary file onto its target."""
        try:
            for plan, content in self._streams:
                self._write_stream(plan, content)
            for item in self._staged:
                mode = item.plan.mode if item.plan.mode is not None else 0o666 & ~_umask()
                try:
                    os.chmod(item.tmp, mode)
                    os.replace(item.tmp, item.plan.final)
                except OSError as exc:
                    raise _error(item.plan.path, exc.strerror or str(exc)) from None
        except BaseException:
            self.abort()
            raise
        self._staged, self._streams = [], []
        _forget(self)
        self._done = True

    # -- adding outputs ------------------------------------------------------------------
    def write_text(self, path: str | os.PathLike[str], text: str) -> None:
        """Add ``text`` (UTF-8, ``\\n`` line ends) as the content of ``path``."""
        self._write(path, text)

    def write_bytes(self, path: str | os.PathLike[str], data: bytes) -> None:
        """Add ``data`` as the content of ``path``."""
        self._write(path, data)

    def _write(self, path: str | os.PathLike[str], content: str | bytes) -> None:
        if os.fspath(path) == "-":
            self._streams.append((None, content))
            return
        plan = plan_output(path, force=self.force)
        if plan.stream:
            self._streams.append((plan, content))
            return
        with self._open_staged(plan, "w" if isinstance(content, str) else "wb") as handle:
            handle.write(content)

    @contextlib.contextmanager
    def open(self, path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO]:
        """A handle whose content becomes ``path`` when the set commits (``"w"``: UTF-8
        text with ``\\n``; ``"wb"``). A FIFO or character device is written directly."""
        if mode not in ("w", "wb"):
            raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
        plan = plan_output(path, force=self.force)
        if plan.stream:
            with _open_stream(plan, mode) as handle:
                yield handle
            return
        with self._open_staged(plan, mode) as handle:
            yield handle

    @contextlib.contextmanager
    def _open_staged(self, plan: _Plan, mode: str) -> Iterator[IO]:
        folder = os.path.dirname(plan.final) or "."
        base = os.path.basename(plan.final)
        _remember(self)
        with _signals_held():  # the file and its record together: a signal removes both
            try:
                fd, tmp_name = tempfile.mkstemp(prefix=f".{base[:100]}.", suffix=".tmp",
                                                dir=folder)
            except (OSError, ValueError) as exc:
                raise _error(plan.path, getattr(exc, "strerror", None) or str(exc)) from None
            item = _Staged(plan, Path(tmp_name))
            self._staged.append(item)
        try:
            if mode == "w":
                handle: IO = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
            else:
                handle = os.fdopen(fd, "wb")
            with handle:
                yield handle
                handle.flush()
                os.fsync(handle.fileno())
        except BaseException as exc:
            self.abort()
            if isinstance(exc, OSError):
                raise _error(plan.path, exc.strerror or str(exc)) from None
            raise

    @staticmethod
    def _write_stream(plan: _Plan | None, content: str | bytes) -> None:
        if plan is None:  # standard output
            if isinstance(content, str):
                sys.stdout.write(content)
            else:
                sys.stdout.flush()
                sys.stdout.buffer.write(content)
            sys.stdout.flush()
            return
        with _open_stream(plan, "w" if isinstance(content, str) else "wb") as handle:
            handle.write(content)


@contextlib.contextmanager
def _open_stream(plan: _Plan, mode: str) -> Iterator[IO]:
    """The FIFO or character device ``plan.path`` opened for writing (never created,
    never truncated, checked again after opening)."""
    try:
        fd = os.open(plan.path, os.O_WRONLY | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise _error(plan.path, exc.strerror or str(exc)) from None
    try:
        node = os.fstat(fd).st_mode
    except OSError as exc:
        os.close(fd)
        raise _error(plan.path, exc.strerror or str(exc)) from None
    if not (stat.S_ISCHR(node) or stat.S_ISFIFO(node)):
        os.close(fd)
        raise _error(plan.path, "the target changed while it was being opened")
    handle: IO = (os.fdopen(fd, "w", encoding="utf-8", newline="\n") if mode == "w"
                  else os.fdopen(fd, "wb"))
    try:
        with handle:
            yield handle
    except OSError as exc:
        raise _error(plan.path, exc.strerror or str(exc)) from None


# -- signals: SIGTERM/SIGHUP remove the temporary files, like SIGINT -------------------------
_OPEN_SETS: list[OutputSet] = []
_PREVIOUS: dict[int, object] = {}
_LOCK = threading.Lock()


def _on_signal(signum: int, frame: object) -> None:
    for outputs in list(_OPEN_SETS):
        outputs.abort()
    previous = _PREVIOUS.get(signum, signal.SIG_DFL)
    _restore()
    if callable(previous):
        previous(signum, frame)
        return
    if previous == signal.SIG_IGN:
        return
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)  # end the way the sender meant


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP until the block ends (they are delivered then), so a
    temporary file is never created without its record in the set that removes it."""
    held = {getattr(signal, "SIGINT", None), *_SIGNALS} - {None}
    if not hasattr(signal, "pthread_sigmask") or not held:
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _remember(outputs: OutputSet) -> None:
    with _LOCK:
        if outputs in _OPEN_SETS:
            return
        _OPEN_SETS.append(outputs)
        if len(_OPEN_SETS) > 1 or threading.current_thread() is not threading.main_thread():
            return
        for signum in _SIGNALS:
            with contextlib.suppress(ValueError, OSError):
                _PREVIOUS[signum] = signal.signal(signum, _on_signal)


def _forget(outputs: OutputSet) -> None:
    with _LOCK:
        if outputs in _OPEN_SETS:
            _OPEN_SETS.remove(outputs)
        if not _OPEN_SETS:
            _restore()


def _restore() -> None:
    if threading.current_thread() is not threading.main_thread():
        return
    for signum, previous in list(_PREVIOUS.items()):
        with contextlib.suppress(ValueError, OSError, TypeError):
            signal.signal(signum, previous)  # type: ignore[arg-type]
    _PREVIOUS.clear()


# -- one file ----------------------------------------------------------------------------------
@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", *, force: bool | None = None) -> Iterator[IO]:
    """Open ``path`` for writing (``"w"`` text as UTF-8 with ``\\n``, or ``"wb"``) under the
    output policy: the file appears under its name only when the ``with`` block ends
    without an exception (a FIFO or character device is written directly)."""
    with OutputSet(force=force) as outputs, outputs.open(path, mode) as handle:
        yield handle


def write_text_atomic(path: str | Path, text: str, *, force: bool | None = None) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` under the output policy."""
    with OutputSet(force=force) as outputs:
        outputs.write_text(path, text)


def write_bytes_atomic(path: str | Path, data: bytes, *, force: bool | None = None) -> None:
    """Write ``data`` to ``path`` under the output policy."""
    with OutputSet(force=force) as outputs:
        outputs.write_bytes(path, data)


__all__ = ["OutputSet", "allow_replace_read_only", "atomic_open", "plan_output",
           "write_bytes_atomic", "write_text_atomic"]

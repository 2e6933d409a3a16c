"""The compile cache: compiled linkages stored under ``$XDG_CACHE_HOME/linkc``.

An entry is found by its key, the SHA-256 of: linkc's version and a fingerprint of its code
and of the libraries whose objects a linkage pickles (numpy, sympy, pydantic: file sizes
and modification times), the Python version, the working folder, the model path as given
and the SHA-256 of its bytes, the caller's options that change the compile (``--param``
overrides, placement, renaming) and the ``LINKC_MAX_*`` budgets. An entry also holds a
manifest: every other file the compile looked at (attached models, meshes) with the
SHA-256 of its bytes (or what it was: missing, a directory); a lookup checks them all and
recompiles on any difference.

An entry that is stale, truncated, corrupt, of another format or not a private regular
file is ignored (and overwritten by the next store), never trusted and never an error.
Writers go through a temporary file in the cache folder, ``fsync`` and ``os.replace``, so
concurrent writers leave one whole entry. ``LINKC_NO_CACHE=1`` (or ``enabled=False``, the
command line's ``--no-cache``) turns the cache off; ``LINKC_CACHE_DEBUG=1`` says on stderr
what the cache did. Deleting the folder is always safe.

Derived values (:func:`derived_cached`: what ``linkc ik`` derives, the documents of
``linkc compile``) are stored next to the linkages, keyed by the linkage's key and what was
asked, with the manifest of the linkage they were derived from: the same edits invalidate
both.

Standard library only until an entry is loaded (the pose path of a cached linkage never
imports sympy or pydantic).
"""

from __future__ import annotations

import hashlib
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage

MAGIC = b"linkc-compile-cache 1\n"
#: the header of a derived value's entry (``<key>.drv``)
DERIVED_MAGIC = b"linkc-derived-cache 2\n"
#: largest entry read back (bigger files are ignored)
MAX_ENTRY_BYTES = 256 * 1024 * 1024
#: entries kept in the folder (the least recently used beyond are deleted on a store)
MAX_ENTRIES = 512
#: what the cache did in this process (tests read it): hit, miss, stored, ignored
COUNTS: dict[str, int] = {"hit": 0, "miss": 0, "stored": 0, "ignored": 0}
#: the manifest of each linkage this process compiled or loaded, by its key (a derived
#: value is stored with it)
_MANIFESTS: dict[str, tuple[tuple[str, str], ...]] = {}


def enabled_by_environment() -> bool:
    return os.environ.get("LINKC_NO_CACHE", "").strip().lower() in ("", "0", "false", "no")


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/linkc`` (``~/.cache/linkc`` when unset or not absolute)."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "linkc"


def _debug(message: str) -> None:
    if os.environ.get("LINKC_CACHE_DEBUG", "").strip() not in ("", "0"):
        print(f"linkc cache: {message}", file=sys.stderr)


def _count(what: str, message: str) -> None:
    COUNTS[what] += 1
    _debug(message)


def compile_cached(model: str | os.PathLike[str], options: Mapping[str, Any],
                   build: Callable[[], Linkage], *, enabled: bool = True) -> Linkage:
    """``build()`` (the compile of the model file ``model`` with ``options``), from the
    cache when a valid entry exists, else built and stored. Errors of ``build`` propagate
    (nothing is stored)."""
    keyed = _keyed(model, options, enabled)
    if keyed is None:
        return build()
    path, key = keyed
    found = _lookup(f"{key}.lkc", key, _decode)
    if found is not None:
        return found
    _count("miss", f"miss {path}")
    from linkc.files import recording

    with recording() as reads:
        linkage = build()
    _store(key, linkage, reads)
    return linkage


def derived_cached(model: str | os.PathLike[str], options: Mapping[str, Any],
                   what: Sequence[Any], build: Callable[[], Any], *,
                   enabled: bool = True) -> Any:
    """``build()``, a value derived from the linkage that :func:`compile_cached` gives for
    ``model`` and ``options`` and from ``what`` (the derivation's own options, compared by
    ``repr``), from the cache when a valid entry exists. ``build`` must compile through
    :func:`compile_cached`; the value is stored (pickled) only when that linkage's manifest
    is known (it was stored or loaded), so an edit of the model, an attached file or a mesh
    invalidates it as it does the linkage. Errors of ``build`` propagate (nothing stored)."""
    keyed = _keyed(model, options, enabled)
    if keyed is None:
        return build()
    path, key = keyed
    derived = hashlib.sha256(f"{key}\0{what!r}".encode("utf-8", "surrogateescape")).hexdigest()
    found = _lookup(f"{derived}.drv", derived, _decode_derived)
    if found is not None:
        return found[0]
    _count("miss", f"miss {path} {what!r}")
    value = build()
    manifest = _MANIFESTS.get(key)
    if manifest is not None:
        import pickle
        import zlib

        try:  # compressed: a viewer page is ~0.7 MB of text, ~0.2 MB compressed
            blob = zlib.compress(pickle.dumps(value, protocol=5), 1)
        except Exception as exc:  # noqa: BLE001 - a value that cannot be pickled
            _debug(f"not stored ({type(exc).__name__}: {exc})")
        else:
            _write_entry(derived, "drv", DERIVED_MAGIC, (derived, manifest, blob))
    return value


def command_options(params: Sequence[str] = (), name: str | None = None,
                    placement: str | None = None, relative: bool = False) -> dict[str, Any]:
    """The options a command's linkage is keyed by besides the model file: its ``--param``
    overrides (as given), renaming and placement (``linkc check`` of a file keys its linkage
    with none of them: the linkage ``linkc pose FILE`` compiles)."""
    return {"params": list(params), "name": name, "placement": placement,
            "relative": relative}


def _keyed(model: str | os.PathLike[str], options: Mapping[str, Any], enabled: bool
           ) -> tuple[str, str] | None:
    """``(path, key)`` of the linkage of ``model`` with ``options``; None when the cache is
    off, the model is not a file, or no key can be taken (no working folder, an unreadable
    checkout: then the caller works as without cache)."""
    path = os.fspath(model)
    if not (enabled and enabled_by_environment()) or path in ("", "-"):
        return None
    try:
        return path, _key(path, options)
    except OSError:
        return None


def _decode_derived(raw: bytes, key: str) -> tuple[Any] | None:
    """``(value,)`` of a derived entry, None when a file of its manifest changed."""
    import pickle
    import zlib

    checked = _checked(raw, DERIVED_MAGIC, key)
    return None if checked is None else (pickle.loads(zlib.decompress(checked[1])),)


def _checked(raw: bytes, magic: bytes, key: str) -> tuple[tuple, bytes] | None:
    """``(manifest, blob)`` of an entry's bytes (header ``magic``, SHA-256, the pickled
    ``(key, manifest, blob)``); None when a file of its manifest changed; ValueError when
    the entry is not one of ``key``'s (truncated, corrupt, another format or key)."""
    import pickle

    head = len(magic)
    if raw[:head] != magic:
        raise ValueError("not a cache entry")
    digest, payload = raw[head: head + 32], raw[head + 32:]
    if hashlib.sha256(payload).digest() != digest:
        raise ValueError("checksum mismatch (truncated or corrupt)")
    stored_key, manifest, blob = pickle.loads(payload)
    if stored_key != key:
        raise ValueError("another key")
    if any(_digest(path) != was for path, was in manifest):
        return None
    return tuple(manifest), blob


# ----------------------------------------------------------------- key and manifest
def _fingerprint() -> list[str]:
    """linkc's version, Python's, and sizes/mtimes of linkc's files and the libraries a
    pickled linkage refers to (an edited checkout or an upgrade invalidates every entry);
    taken once per process (a command computes several keys)."""
    if not _FINGERPRINT:
        _FINGERPRINT.extend(_take_fingerprint())
    return list(_FINGERPRINT)


_FINGERPRINT: list[str] = []


def _take_fingerprint() -> list[str]:
    import importlib.util

    import linkc

    out = [f"linkc {linkc.__version__}", sys.version]
    roots = [Path(linkc.__file__).parent]
    for name in ("numpy", "sympy", "pydantic"):
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.origin:
            roots.append(Path(spec.origin))
    for root in roots:  # linkc: every file (the viewer's scripts too); libraries: code
        files = [root] if root.is_file() else sorted(
            f for f in root.rglob("*") if f.is_file() and "__pycache__" not in f.parts)
        for f in files:
            try:
                st = f.stat()
            except OSError:
                continue
            out.append(f"{f}:{st.st_size}:{st.st_mtime_ns}")
    return out


def _key(path: str, options: Mapping[str, Any]) -> str:
    h = hashlib.sha256()
    for part in _fingerprint():
        h.update(part.encode("utf-8", "surrogateescape") + b"\0")
    h.update(os.getcwd().encode("utf-8", "surrogateescape") + b"\0")
    h.update(path.encode("utf-8", "surrogateescape") + b"\0")
    h.update(_digest(os.path.abspath(path)).encode() + b"\0")
    h.update(repr(sorted((str(k), repr(v)) for k, v in options.items())).encode() + b"\0")
    budgets = sorted((k, v) for k, v in os.environ.items() if k.startswith("LINKC_MAX_"))
    h.update(repr(budgets).encode("utf-8", "surrogateescape"))
    return h.hexdigest()


def file_digest(path: str) -> str:
    """``sha256:<hex>`` of the file at ``path`` (``missing``, ``node:...`` when it is not a
    regular file): for the key of a derived value that reads another file."""
    return _digest(os.path.abspath(path))


def _digest(path: str) -> str:
    """``sha256:<hex>`` of a regular file's bytes, else what is there (``missing``, ...)."""
    from linkc.files import NotRegularFile, read_regular

    try:
        data = read_regular(path, MAX_ENTRY_BYTES)
    except NotRegularFile as exc:
        return f"node:{exc.kind}"
    except FileNotFoundError:
        return "missing"
    except (OSError, ValueError) as exc:
        return f"error:{type(exc).__name__}"
    return "sha256:" + hashlib.sha256(data).hexdigest()


def _manifest(reads: Sequence[tuple[str, str | None]]) -> tuple[tuple[str, str], ...] | None:
    """Per file the compile read or looked at: the digest of the bytes it read (taken at
    the read, so an edit during the compile cannot be missed), else of what is there now.
    None when a file was read twice with different contents (nothing to store)."""
    seen: dict[str, str | None] = {}
    for path, digest in reads:
        was = seen.get(path)
        if digest is not None and was is not None and was != digest:
            return None
        if was is None:
            seen[path] = digest
    return tuple((p, d if d is not None else _digest(p)) for p, d in seen.items())


# ----------------------------------------------------------------- files
def _usable_dir(create: bool) -> Path | None:
    """The cache folder if it is a real folder of ours (no symlink, not writable by
    others); created (0700) when ``create``."""
    folder = cache_dir()
    try:
        if create and not os.path.lexists(folder):
            os.makedirs(folder, mode=0o700, exist_ok=True)
        st = os.lstat(folder)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode) or (hasattr(os, "getuid") and st.st_uid != os.getuid()):
        _debug(f"ignored {folder}: not a folder of this user")
        return None
    if st.st_mode & 0o022:
        _debug(f"ignored {folder}: writable by others")
        return None
    return folder


def _read_entry(entry: Path) -> bytes | None:
    """The bytes of ``entry`` if it is a private regular file (never through a symlink)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(entry, flags)
    except OSError:
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_mode & 0o077 or st.st_size > MAX_ENTRY_BYTES \
                or (hasattr(os, "getuid") and st.st_uid != os.getuid()):
            return None
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
        return b"".join(chunks)
    except OSError:
        return None
    finally:
        os.close(fd)


def _lookup(name: str, key: str, decode: Callable[[bytes, str], Any]) -> Any:
    """``decode(bytes, key)`` of the entry ``name`` of the cache folder, counted as a hit
    (and marked recently used); None when there is none, or it is stale or bad (ignored)."""
    folder = _usable_dir(create=False)
    if folder is None:
        return None
    entry = folder / name
    raw = _read_entry(entry)
    if raw is None:
        return None
    try:
        found = decode(raw, key)
    except Exception as exc:  # noqa: BLE001 - a bad entry is ignored, whatever it holds
        _count("ignored", f"ignored {entry} ({type(exc).__name__}: {exc})")
        return None
    if found is None:
        _count("ignored", f"ignored {entry} (stale)")
        return None
    _count("hit", f"hit {entry}")
    with _suppress():
        os.utime(entry, follow_symlinks=False)  # recently used (see _prune)
    return found


def _decode(raw: bytes, key: str) -> Linkage | None:
    """The linkage of an entry: header, checksum, key, manifest (every file unchanged)."""
    checked = _checked(raw, MAGIC, key)
    if checked is None:
        return None
    from linkc.compiler.model import Linkage
    from linkc.compiler.serial import loads

    manifest, blob = checked
    linkage = loads(blob)
    if not isinstance(linkage, Linkage):
        raise ValueError("not a linkage")
    _MANIFESTS[key] = manifest
    return linkage


def _store(key: str, linkage: Linkage, reads: Sequence[tuple[str, str | None]]) -> None:
    """Write the entry (silently skipped when the linkage cannot be pickled or the folder
    cannot be written)."""
    from linkc.compiler.serial import dumps

    try:
        blob = dumps(linkage)
    except Exception as exc:  # noqa: BLE001 - e.g. generated code that is not portable
        _debug(f"not stored ({type(exc).__name__}: {exc})")
        return
    manifest = _manifest(reads)
    if manifest is None:
        _debug("not stored (a file changed during the compile)")
        return
    if _write_entry(key, "lkc", MAGIC, (key, manifest, blob)):
        _MANIFESTS[key] = manifest


def _write_entry(key: str, suffix: str, magic: bytes, content: tuple) -> bool:
    """Write ``<key>.<suffix>`` (header, checksum, pickled ``content``) through a temporary
    file and ``os.replace``; False when the folder cannot be written."""
    import pickle

    payload = pickle.dumps(content, protocol=5)
    data = magic + hashlib.sha256(payload).digest() + payload
    folder = _usable_dir(create=True)
    if folder is None:
        return False
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=f".{suffix}", dir=folder)
    except OSError as exc:
        _debug(f"not stored ({exc})")
        return False
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, folder / f"{key}.{suffix}")
    except OSError as exc:
        _debug(f"not stored ({exc})")
        with _suppress():
            os.unlink(tmp)
        return False
    _count("stored", f"stored {folder / f'{key}.{suffix}'}")
    _prune(folder)
    return True


def _prune(folder: Path) -> None:
    """Keep the newest :data:`MAX_ENTRIES` entries (hits refresh an entry's time) and drop
    temporary files that a killed writer left more than an hour ago."""
    import time

    try:
        items = [(e.stat(follow_symlinks=False).st_mtime, e) for e in os.scandir(folder)]
    except OSError:
        return
    now = time.time()
    stale = [e for t, e in items if e.name.startswith(".tmp-") and now - t > 3600]
    entries = sorted(((t, e) for t, e in items if e.name.endswith((".lkc", ".drv"))
                      and not e.name.startswith(".")), key=lambda te: te[0])
    stale += [e for _, e in entries[: max(0, len(entries) - MAX_ENTRIES)]]
    for e in stale:
        with _suppress():
            os.unlink(e.path)


def _suppress():
    import contextlib

    return contextlib.suppress(OSError)

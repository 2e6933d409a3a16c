"""The output policy of linkc/export/atomic.py (issue 15): outputs never destroy anything.

Devices are private nodes made with ``mknod`` in a temporary folder (the null device's
numbers, so writing to them is harmless); never /dev/null or any real device.
"""

from __future__ import annotations

import os
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import MODELS, as_a_foreground_job, run_cli

from linkc.errors import LinkcError
from linkc.export.atomic import OutputSet, atomic_open, write_bytes_atomic, write_text_atomic

FOURBAR = MODELS / "fourbar.yaml"
HANG_GUARD_SECONDS = 120


def private_device(folder: Path, name: str = "dev") -> Path:
    """A character device node with the null device's numbers, in ``folder``."""
    node = folder / name
    try:
        os.mknod(node, 0o600 | stat.S_IFCHR, os.makedev(1, 3))
    except (PermissionError, AttributeError, OSError) as exc:
        pytest.skip(f"mknod is not permitted here ({exc})")
    return node


def temp_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_a_character_device_stays_a_device(tmp_path: Path) -> None:
    node = private_device(tmp_path)
    result = run_cli(["compile", FOURBAR, "-o", node])
    assert result.exit_code == 0, result.stderr
    assert stat.S_ISCHR(node.stat().st_mode) and node.stat().st_rdev == os.makedev(1, 3)
    write_bytes_atomic(node, b"x" * 100_000)
    with atomic_open(node, "w") as handle:
        handle.write("streamed")
    assert stat.S_ISCHR(node.stat().st_mode)
    assert temp_files(tmp_path) == []  # written directly, no temporary file


def test_animate_to_a_device_and_a_file(tmp_path: Path) -> None:
    node = private_device(tmp_path)
    result = run_cli(["animate", FOURBAR, "--motion", "crank", "--vrml", node,
                      "--gltf", tmp_path / "a.glb"])
    assert result.exit_code == 0, result.stderr
    assert stat.S_ISCHR(node.stat().st_mode)
    assert (tmp_path / "a.glb").read_bytes()[:4] == b"glTF"


def test_a_fifo_is_streamed(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = subprocess.Popen([sys.executable, "-c", f"import sys; data = open({str(fifo)!r}, "
                               "'rb').read(); print(len(data), data[:1].decode())"],
                              stdout=subprocess.PIPE, text=True)
    write_text_atomic(fifo, "{" + " " * 5000 + "}")
    out, _ = reader.communicate(timeout=HANG_GUARD_SECONDS)
    assert out.split() == ["5002", "{"]
    assert stat.S_ISFIFO(fifo.stat().st_mode) and temp_files(tmp_path) == []


def test_a_symlink_writes_its_target_and_stays_a_link(tmp_path: Path) -> None:
    real = tmp_path / "data" / "real.json"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(os.path.relpath(real, tmp_path))
    chain = tmp_path / "chain.json"
    chain.symlink_to("link.json")
    result = run_cli(["compile", FOURBAR, "-o", chain])
    assert result.exit_code == 0, result.stderr
    assert chain.is_symlink() and link.is_symlink()
    assert os.readlink(chain) == "link.json" and os.readlink(link) == "data/real.json"
    assert real.read_text().startswith('{\n  "name": "FourBar"')
    assert temp_files(tmp_path) == temp_files(real.parent) == []
    dangling = tmp_path / "dangling.json"  # a link to a file that is not there yet
    dangling.symlink_to("data/new.json")
    write_text_atomic(dangling, "new")
    assert dangling.is_symlink() and (real.parent / "new.json").read_text() == "new"


def test_a_read_only_file_is_refused_without_force(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    target.write_text("keep me")
    target.chmod(0o444)
    result = run_cli(["compile", FOURBAR, "-o", target])
    assert result.exit_code == 1
    assert result.stderr == (f"{target}: error: cannot write '{target}': the file is "
                             "read-only (use --force to replace it)\n")
    assert target.read_text() == "keep me"
    forced = run_cli(["compile", FOURBAR, "-o", target, "--force"])
    assert forced.exit_code == 0, forced.stderr
    assert target.read_text().startswith("{") and stat.S_IMODE(target.stat().st_mode) == 0o444
    with pytest.raises(LinkcError, match="read-only"):
        write_text_atomic(target, "again")
    write_text_atomic(target, "again", force=True)
    assert target.read_text() == "again"


def test_a_folder_or_a_missing_folder_is_a_located_error(tmp_path: Path) -> None:
    result = run_cli(["compile", FOURBAR, "-o", tmp_path])
    assert result.exit_code == 1 and "it is a directory" in result.stderr
    result = run_cli(["compile", FOURBAR, "-o", tmp_path / "no" / "x.json"])
    assert result.exit_code == 1 and "No such file or directory" in result.stderr


def test_output_set_renames_only_when_everything_succeeded(tmp_path: Path) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    b.write_text("old b")
    with pytest.raises(RuntimeError), OutputSet() as outputs:
        outputs.write_text(a, "new a")
        outputs.write_bytes(b, b"new b")
        assert a.read_text() == "old a" and len(temp_files(tmp_path)) == 2
        raise RuntimeError("the third output failed")
    assert (a.read_text(), b.read_text()) == ("old a", "old b")
    assert temp_files(tmp_path) == []
    with OutputSet() as outputs:
        outputs.write_text(a, "new a")
        with outputs.open(b, "wb") as handle:
            handle.write(b"new b")
    assert (a.read_text(), b.read_text()) == ("new a", "new b")


def _limited(limit: int):
    def setup() -> None:  # a full disk: writes past ``limit`` bytes fail with EFBIG
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return setup


def test_a_disk_full_multi_output_run_leaves_every_old_output(tmp_path: Path) -> None:
    outputs = {"--gltf": tmp_path / "A.glb", "--vrml": tmp_path / "B.wrl",
               "--json": tmp_path / "C.json"}
    args = [sys.executable, "-m", "linkc", "animate", str(FOURBAR), "--motion", "crank"]
    for option, path in outputs.items():
        args += [option, str(path)]
    fresh = subprocess.run(args, capture_output=True, text=True, timeout=HANG_GUARD_SECONDS)
    assert fresh.returncode == 0, fresh.stderr
    sizes = {path.name: path.stat().st_size for path in outputs.values()}
    assert sizes["C.json"] > max(sizes["A.glb"], sizes["B.wrl"])
    for path in outputs.values():
        path.write_text(f"old {path.name}")
    limit = (sizes["C.json"] + max(sizes["A.glb"], sizes["B.wrl"])) // 2  # only C fails
    full = subprocess.run(args, capture_output=True, text=True, timeout=HANG_GUARD_SECONDS,
                          preexec_fn=_limited(limit))
    assert full.returncode == 1, full.stderr
    assert full.stderr == f"{outputs['--json']}: error: cannot write '{outputs['--json']}': " \
                          "File too large\n"
    for path in outputs.values():
        assert path.read_text() == f"old {path.name}"
    assert temp_files(tmp_path) == []


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, -signal.SIGTERM),
                                               (signal.SIGHUP, -signal.SIGHUP),
                                               (signal.SIGINT, 130)])
def test_signals_remove_temporary_files(tmp_path: Path, signum: int, status: int) -> None:
    # --gltf is staged as a temporary file, then the run blocks opening the FIFO given to
    # --json (nobody reads it): the signal arrives while the temporary file exists
    fifo = tmp_path / "frames.json"
    os.mkfifo(fifo)
    target = tmp_path / "A.glb"
    target.write_text("old")
    proc = subprocess.Popen([sys.executable, "-m", "linkc", "animate", str(FOURBAR), "--motion",
                             "crank", "--gltf", str(target), "--json", str(fifo)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=as_a_foreground_job)
    try:
        deadline = time.monotonic() + HANG_GUARD_SECONDS
        while not temp_files(tmp_path) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            time.sleep(0.05)
        assert temp_files(tmp_path), "the run never staged its temporary file"
        proc.send_signal(signum)
        proc.wait(timeout=HANG_GUARD_SECONDS)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    # ended by the signal, as the sender meant (Ctrl-C: 130)
    assert proc.returncode == status, proc.stderr.read() if proc.stderr else ""
    assert temp_files(tmp_path) == []
    assert target.read_text() == "old"


def test_sigterm_in_the_library_removes_the_temporary_file(tmp_path: Path) -> None:
    code = (
        "import os, signal, sys\n"
        "from linkc.export.atomic import atomic_open\n"
        f"with atomic_open({str(tmp_path / 'big.bin')!r}, 'wb') as handle:\n"
        "    handle.write(b'x' * 1_000_000)\n"
        "    handle.flush()\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    handle.write(b'never')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=HANG_GUARD_SECONDS)
    assert result.returncode == -signal.SIGTERM, result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("signame", "status"), [("SIGTERM", -signal.SIGTERM),
                                                 ("SIGHUP", -signal.SIGHUP),
                                                 ("SIGINT", 1)])
def test_signal_right_after_the_temporary_file_is_made(tmp_path: Path, signame: str,
                                                        status: int) -> None:
    """A signal that arrives the moment the temporary file exists (before linkc could note
    it) still removes it: the signals are held while the file and its record are made."""
    code = (
        "import os, signal, sys, tempfile\n"
        "made = tempfile.mkstemp\n"
        "def mkstemp(*args, **kwargs):\n"
        "    out = made(*args, **kwargs)\n"
        f"    os.kill(os.getpid(), signal.{signame})\n"
        "    return out\n"
        "tempfile.mkstemp = mkstemp\n"
        "from linkc.export.atomic import write_text_atomic\n"
        "try:\n"
        f"    write_text_atomic({str(tmp_path / 'out.txt')!r}, 'never')\n"
        "except KeyboardInterrupt:\n"
        "    sys.exit(1)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=HANG_GUARD_SECONDS)
    assert result.returncode == status, result.stderr
    assert list(tmp_path.iterdir()) == []


def test_previous_signal_handlers_come_back(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGTERM)
    with OutputSet() as outputs:
        outputs.write_text(tmp_path / "x.txt", "x")
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before

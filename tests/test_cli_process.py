"""The command line as a real process: start-up cost, ``python -m linkc``, the console
script, exit statuses 0/1/2 and Ctrl-C (SIGINT -> 130).

Everything else runs the CLI in-process (``run_cli``). The timeouts only guard against hangs;
they are not timing assertions.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, as_a_foreground_job, run_cli

HANG_GUARD_SECONDS = 120
HEAVY = ("sympy", "scipy", "numpy", "trimesh", "pydantic", "matplotlib")


def linkc(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    """``python -m linkc ARGS`` in a fresh interpreter."""
    return subprocess.run([sys.executable, "-m", "linkc", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=HANG_GUARD_SECONDS, check=False)


def test_help_does_not_import_heavy_libraries(tmp_path: Path) -> None:
    """``python -m linkc --help`` exactly as the interpreter runs it (runpy), then a look at
    what it imported."""
    code = (
        "import runpy, sys\n"
        "sys.argv = ['linkc', '--help']\n"
        "try:\n"
        "    runpy.run_module('linkc', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as exit:\n"
        "    status = exit.code\n"
        f"heavy = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
        "print(f'STATUS={status} HEAVY=' + ','.join(heavy))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                            text=True, timeout=HANG_GUARD_SECONDS, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == "STATUS=0 HEAVY="
    assert "check" in result.stdout and "schema" in result.stdout and "pose" in result.stdout


def test_python_dash_m_linkc() -> None:
    version = linkc("--version")
    assert version.returncode == 0, version.stderr
    assert version.stdout.startswith("linkc ")
    bare = linkc()  # no command: the help, as a usage error
    assert bare.returncode == 2
    assert "Usage: python -m linkc [OPTIONS] COMMAND [ARGS]..." in bare.stdout + bare.stderr
    unknown = linkc("nosuch")
    assert unknown.returncode == 2 and "No such command 'nosuch'" in unknown.stderr


def test_console_script() -> None:
    script = Path(sys.executable).parent / "linkc"
    if not script.exists():
        pytest.skip(f"no console script next to {sys.executable} (not installed with pip)")
    result = subprocess.run([str(script), "--version"], capture_output=True, text=True,
                            timeout=HANG_GUARD_SECONDS, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("linkc ")


def test_exit_0_and_the_same_output_as_in_process() -> None:
    result = linkc("schema")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout == run_cli(["schema"]).stdout and result.stdout.endswith("}\n")


def test_exit_1_on_an_error_of_the_model(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("linkc: 1\nname: [a\n")
    result = linkc("compile", str(path))
    assert result.returncode == 1
    assert result.stdout == ""
    assert result.stderr == (f"{path}:3:1: error: YAML syntax error: did not find expected ',' "
                             "or ']' (while parsing a flow sequence at line 2)\n")


def test_exit_2_on_a_usage_error(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    result = linkc("check", str(missing))
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr == f"{missing}: error: no such file or folder: '{missing}'\n"


def _cpu_seconds(pid: int) -> float:
    """User plus system CPU time of a running process (Linux ``/proc``)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_for_cpu_seconds(proc: subprocess.Popen[str], seconds: float) -> None:
    """Wait until the process has worked ``seconds`` of CPU time: progress measured by work
    done, not by the wall clock, which a loaded machine stretches (a fixed sleep once sent
    the signal before the interpreter had installed its handler: status -2)."""
    deadline = time.monotonic() + HANG_GUARD_SECONDS
    while (proc.poll() is None and _cpu_seconds(proc.pid) < seconds
           and time.monotonic() < deadline):
        time.sleep(0.05)


def test_sigint_exits_130_without_a_traceback(tmp_path: Path) -> None:
    """Ctrl-C while the command works: ``linkc compile`` of a ladder of 300 coupled loops
    (seconds of work) is interrupted once it has been running for a while."""
    sys.path.insert(0, str(ROOT / "bench"))
    from scaling_models import write_ladder

    model = write_ladder(tmp_path, 300)
    proc = subprocess.Popen([sys.executable, "-m", "linkc", "compile", str(model), "-o",
                             str(tmp_path / "out.json")], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=as_a_foreground_job)
    try:
        _wait_for_cpu_seconds(proc, 1.5)  # past the imports, inside the compilation
        assert proc.poll() is None, "the command finished before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=HANG_GUARD_SECONDS)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert out == ""

"""The real robot-description clients the export/import tests use, found or not: MuJoCo,
Pinocchio, yourdfpy (PyPI, the dev extra), urdfdom's ``check_urdf`` and Gazebo's
``ign sdf``/``gz sdf`` (Debian, ``tools/install-validators.sh``), and the URDFs of the
``example-robot-data`` package. Tests use the ``requires_*`` marks, which skip saying why.
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
from pathlib import Path

import pytest

HINT = "install the dev extra (pip install -e '.[dev]') and run tools/install-validators.sh"


def _has(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def sdf_checker() -> list[str] | None:
    """The command that checks an SDFormat file (``ign sdf -k`` or ``gz sdf -k``)."""
    for tool in ("gz", "ign"):
        exe = shutil.which(tool)
        if exe is None:
            continue
        probe = subprocess.run([exe, "sdf", "--help"], capture_output=True, text=True,
                               timeout=60)
        if probe.returncode == 0 and "--check" in probe.stdout + probe.stderr:
            return [exe, "sdf", "-k"]
    return None


def robot_data() -> Path | None:
    """The ``robots`` folder of the example-robot-data package, or None."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    folder = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return folder if folder.is_dir() else None


requires_mujoco = pytest.mark.skipif(not _has("mujoco"), reason=f"mujoco not found: {HINT}")
requires_pinocchio = pytest.mark.skipif(not _has("pinocchio"),
                                        reason=f"pinocchio (PyPI pin) not found: {HINT}")
requires_yourdfpy = pytest.mark.skipif(not _has("yourdfpy"), reason=f"yourdfpy not found: {HINT}")
requires_check_urdf = pytest.mark.skipif(
    shutil.which("check_urdf") is None,
    reason=f"check_urdf (Debian liburdfdom-tools) not found: {HINT}")
requires_sdf_checker = pytest.mark.skipif(
    sdf_checker() is None,
    reason=f"ign/gz sdf (Debian ignition-tools + libsdformat-dev) not found: {HINT}")
requires_robot_data = pytest.mark.skipif(
    robot_data() is None, reason=f"example-robot-data (PyPI) not found: {HINT}")


def pinocchio(request: dict) -> dict:
    """Run ``tests/pinocchio_probe.py`` on ``request`` in a fresh Python process."""
    import json
    import sys

    probe = Path(__file__).resolve().parent / "pinocchio_probe.py"
    proc = subprocess.run([sys.executable, str(probe)], input=json.dumps(request),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)

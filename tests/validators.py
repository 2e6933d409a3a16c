"""Find and run the real validators of exported files (installed by
``tools/install-validators.sh``): Castle Game Engine's ``tovrmlx3d`` for VRML97 and the
Khronos glTF validator (npm ``gltf-validator`` in ``.validators/``) for glTF 2.0.

Tests use the ``requires_*`` marks, which skip with a clear reason when a tool is absent.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
GLTF_SCRIPT = REPO / "tools" / "gltf-validate.mjs"
VALIDATORS_DIR = Path(os.environ.get("LINKC_VALIDATORS_DIR", REPO / ".validators"))
INSTALL_HINT = "run tools/install-validators.sh"


def tovrmlx3d() -> str | None:
    """Path of ``tovrmlx3d`` (Debian package view3dscene), or None."""
    return shutil.which("tovrmlx3d")


def gltf_validator() -> str | None:
    """Path of ``node`` when the npm gltf-validator is installed in .validators/, or None."""
    node = shutil.which("node")
    package = VALIDATORS_DIR / "node_modules" / "gltf-validator" / "package.json"
    return node if node and package.is_file() and GLTF_SCRIPT.is_file() else None


requires_tovrmlx3d = pytest.mark.skipif(
    tovrmlx3d() is None, reason=f"tovrmlx3d (Debian package view3dscene) not found: {INSTALL_HINT}"
)
requires_gltf_validator = pytest.mark.skipif(
    gltf_validator() is None,
    reason=f"node or npm gltf-validator not found in {VALIDATORS_DIR}: {INSTALL_HINT}",
)

_PROBLEM = re.compile(r"warning|error", re.IGNORECASE)


def vrml_problems(path: Path) -> list[str]:
    """Warnings and errors ``tovrmlx3d`` reports while reading and converting ``path``."""
    exe = tovrmlx3d()
    assert exe is not None, "tovrmlx3d is not installed"
    env = dict(os.environ, HOME=os.environ.get("HOME", "/tmp"))
    proc = subprocess.run(
        [exe, str(path), "--encoding", "classic"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        check=False,
    )
    problems = [line for line in proc.stderr.splitlines() if _PROBLEM.search(line)]
    if proc.returncode != 0:
        problems.append(f"tovrmlx3d exited with status {proc.returncode}: {proc.stderr.strip()}")
    if not proc.stdout.strip():
        problems.append("tovrmlx3d wrote no output")
    return problems


def gltf_problems(path: Path) -> tuple[int, str]:
    """(exit status, report) of the Khronos validator on ``path``; status 0 means no errors."""
    node = gltf_validator()
    assert node is not None, "gltf-validator is not installed"
    proc = subprocess.run(
        [node, str(GLTF_SCRIPT), str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, LINKC_VALIDATORS_DIR=str(VALIDATORS_DIR)),
        check=False,
    )
    return proc.returncode, proc.stdout + proc.stderr

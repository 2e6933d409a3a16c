"""Behaviour lock: every bundled model's command outputs, byte for byte.

For each model in ``models/`` the files under ``tests/golden/models/`` hold what linkc wrote:
``compile`` JSON, ``pose --json``, the pose exported as VRML97 and glTF (binary), and the
model's first motion animated to VRML97 and glTF. A refactor must keep them identical; a
change of behaviour regenerates them on purpose:

    LINKC_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/test_golden_models.py

and the diff of ``tests/golden/models`` is reviewed with the change.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import MODELS, run_cli

GOLDEN = Path(__file__).resolve().parent / "golden" / "models"
UPDATE = os.environ.get("LINKC_UPDATE_GOLDEN") == "1"
BUNDLED = sorted(p.stem for p in MODELS.glob("*.yaml"))


def _first_motion(model: Path) -> str | None:
    import yaml

    names = list((yaml.safe_load(model.read_text()) or {}).get("motions") or {})
    return names[0] if names else None


def _outputs(name: str, out: Path) -> dict[str, bytes]:
    """Run the commands for model ``name``; return output file name -> bytes."""
    model = MODELS / f"{name}.yaml"
    files: dict[str, bytes] = {}
    res = run_cli(["compile", str(model)])
    assert res.exit_code == 0, res.stderr
    files["compile.json"] = res.stdout.encode()
    res = run_cli(["pose", str(model), "--json"])
    assert res.exit_code == 0, res.stderr
    files["pose.json"] = res.stdout.encode()
    res = run_cli(["pose", str(model), "--vrml", str(out / "pose.wrl"),
                   "--gltf", str(out / "pose.glb")])
    assert res.exit_code == 0, res.stderr
    motion = _first_motion(model)
    if motion is not None:
        res = run_cli(["animate", str(model), "--motion", motion,
                       "--vrml", str(out / "motion.wrl"), "--gltf", str(out / "motion.glb")])
        assert res.exit_code == 0, res.stderr
    for f in sorted(out.iterdir()):
        files[f.name] = f.read_bytes()
    return files


@pytest.mark.parametrize("name", BUNDLED)
def test_outputs_are_byte_identical(name: str, tmp_path: Path) -> None:
    got = _outputs(name, tmp_path)
    folder = GOLDEN / name
    if UPDATE:
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.iterdir():
            old.unlink()
        for fname, data in got.items():
            (folder / fname).write_bytes(data)
    want = {f.name: f.read_bytes() for f in sorted(folder.iterdir())} if folder.is_dir() else {}
    assert sorted(got) == sorted(want), f"golden files of {name} missing: regenerate them"
    for fname in sorted(got):
        assert got[fname] == want[fname], f"{name}/{fname} differs from the golden file"

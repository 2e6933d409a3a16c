"""The compile cache (issue 11, item 2): hits, invalidation by every file the compile read,
bad entries ignored, turning it off, concurrent writers, outputs identical with and without
it. Every test uses a fresh ``XDG_CACHE_HOME`` and sees the cache through
``LINKC_CACHE_DEBUG`` messages and :data:`linkc.compiler.cache.COUNTS`, never through timing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import MODELS, ROOT, run_cli

from linkc.compiler import cache

FOURBAR = """\
linkc: 1
name: Quad
workbench: base
parameters:
  a: 12
  b: 4
  c: 11
  d: 9
pairs:
  - type: rotational
    variables: [crank]
    lower: base
    upper: arm
  - type: rotational
    variables: [u]
    lower: {link: arm, marker: {translate: [b, 0, 0]}}
    upper: bar
  - type: rotational
    variables: [v]
    lower: {link: bar, marker: {translate: [c, 0, 0]}}
    upper: lever
  - type: rotational
    variables: [w]
    lower: {link: base, marker: {translate: [a, 0, 0]}}
    upper: {link: lever, marker: {translate: [d, 0, 0]}}
drive:
  crank: 60deg
  u: 0.3
  v: -2.0
"""


@pytest.fixture
def cache_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The cache turned on in a fresh XDG_CACHE_HOME; its ``linkc`` folder is returned."""
    home = tmp_path / "xdg"
    monkeypatch.setenv("XDG_CACHE_HOME", str(home))
    monkeypatch.delenv("LINKC_NO_CACHE", raising=False)
    monkeypatch.setenv("LINKC_CACHE_DEBUG", "1")
    return home / "linkc"


def entries(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.lkc")) if folder.is_dir() else []


def pose_json(model: Path | str, *args: str) -> tuple[dict, str]:
    result = run_cli(["pose", str(model), "--json", *args])
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout), result.stderr


def test_second_call_hits_and_gives_the_same_pose(cache_on: Path, tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    first, err1 = pose_json(model)
    assert "linkc cache: miss" in err1 and "linkc cache: stored" in err1
    assert len(entries(cache_on)) == 1
    second, err2 = pose_json(model)
    assert "linkc cache: hit" in err2 and "stored" not in err2
    assert first == second
    entry = entries(cache_on)[0]
    assert entry.stat().st_mode & 0o777 == 0o600
    assert cache_on.stat().st_mode & 0o777 == 0o700


def test_editing_a_parameter_recompiles_with_the_new_value(cache_on: Path,
                                                            tmp_path: Path) -> None:
    import math

    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    pose_json(model)
    model.write_text(FOURBAR.replace("  b: 4\n", "  b: 5\n"))
    doc, err = pose_json(model)
    assert "linkc cache: miss" in err and "hit" not in err
    again, err = pose_json(model)
    assert "hit" in err and again == doc
    vs = doc["variables"]
    crank, u, v = vs["crank"], vs["u"], vs["v"]
    # closure with the new b, recomputed here: the lever end reached through arm (b), bar
    # (c) and lever (d) is the base pivot at (a, 0)
    x = 5 * math.cos(crank) + 11 * math.cos(crank + u) + 9 * math.cos(crank + u + v)
    y = 5 * math.sin(crank) + 11 * math.sin(crank + u) + 9 * math.sin(crank + u + v)
    assert math.isclose(x, 12, abs_tol=1e-9) and math.isclose(y, 0, abs_tol=1e-9)


def test_editing_an_attached_file_recompiles(cache_on: Path, tmp_path: Path) -> None:
    import math

    part = tmp_path / "quad.yaml"
    part.write_text(FOURBAR)
    top = tmp_path / "rig.yaml"
    top.write_text(textwrap.dedent("""\
        linkc: 1
        name: Rig
        workbench: table
        pairs: []
        attach:
          - model: quad.yaml
            as: q1
            base_link: table
        """))
    pose_json(top)
    _, err = pose_json(top)
    assert "hit" in err
    part.write_text(FOURBAR.replace("  c: 11\n", "  c: 10.5\n"))
    doc, err = pose_json(top)
    assert "miss" in err and "hit" not in err
    vs = doc["variables"]
    crank, u, v = vs["q1.crank"], vs["q1.u"], vs["q1.v"]
    x = 4 * math.cos(crank) + 10.5 * math.cos(crank + u) + 9 * math.cos(crank + u + v)
    y = 4 * math.sin(crank) + 10.5 * math.sin(crank + u) + 9 * math.sin(crank + u + v)
    assert math.isclose(x, 12, abs_tol=1e-9) and math.isclose(y, 0, abs_tol=1e-9)
    _, err = pose_json(top)
    assert "hit" in err


def test_editing_a_mesh_recompiles(cache_on: Path, tmp_path: Path) -> None:
    mesh = tmp_path / "meshes" / "tri.obj"
    mesh.parent.mkdir()
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR + "geometry:\n  arm:\n    - mesh: meshes/tri.obj\n")
    pose_json(model)
    _, err = pose_json(model)
    assert "hit" in err
    mesh.write_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n")
    _, err = pose_json(model)
    assert "miss" in err and "hit" not in err
    # a mesh that disappears is the compile's error again, not a stale success
    mesh.unlink()
    result = run_cli(["pose", str(model), "--json"])
    assert result.exit_code == 1
    assert "does not exist" in result.stderr and "hit" not in result.stderr


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty", "flipped"])
def test_a_damaged_entry_is_ignored_and_rebuilt(cache_on: Path, tmp_path: Path,
                                                damage: str) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    good, _ = pose_json(model)
    (entry,) = entries(cache_on)
    data = entry.read_bytes()
    bad = {"truncated": data[: len(data) // 2], "garbage": os.urandom(len(data)),
           "empty": b"",
           "flipped": data[:-10] + bytes([data[-10] ^ 0xFF]) + data[-9:]}[damage]
    entry.write_bytes(bad)
    entry.chmod(0o600)
    doc, err = pose_json(model)
    assert doc == good
    assert "hit" not in err and "stored" in err
    _, err = pose_json(model)  # rebuilt: a valid entry again
    assert "hit" in err


def test_entries_of_others_or_through_symlinks_are_not_read(cache_on: Path,
                                                            tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    pose_json(model)
    (entry,) = entries(cache_on)
    entry.chmod(0o644)  # readable by others: not ours alone, not trusted
    _, err = pose_json(model)
    assert "hit" not in err
    (entry,) = entries(cache_on)
    outside = tmp_path / "outside.lkc"
    outside.write_bytes(entry.read_bytes())
    outside.chmod(0o600)
    entry.unlink()
    entry.symlink_to(outside)
    _, err = pose_json(model)
    assert "hit" not in err
    assert not entry.is_symlink()  # replaced by a regular file; the target untouched
    assert outside.read_bytes()


def test_no_cache_option_and_environment_write_nothing(cache_on: Path, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    result = run_cli(["--no-cache", "pose", str(model), "--json"])
    assert result.exit_code == 0 and "linkc cache" not in result.stderr
    assert not cache_on.exists()
    monkeypatch.setenv("LINKC_NO_CACHE", "1")
    result = run_cli(["pose", str(model), "--json"])
    assert result.exit_code == 0 and "linkc cache" not in result.stderr
    assert not cache_on.exists()


def test_options_are_part_of_the_key(cache_on: Path, tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    plain, _ = pose_json(model)
    moved, err = pose_json(model, "--param", "a=12.5")
    assert "miss" in err
    assert moved["variables"] != plain["variables"]
    again, err = pose_json(model, "--param", "a=12.5")
    assert "hit" in err and again == moved
    placed, err = pose_json(model, "--placement", "{translate: [1, 2, 3]}")
    assert "miss" in err
    assert len(entries(cache_on)) == 3


def test_library_compile_file_cache(cache_on: Path, tmp_path: Path) -> None:
    import numpy as np

    import linkc

    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    before = dict(cache.COUNTS)
    cold = linkc.compile_file(model, cache=True)
    warm = linkc.compile_file(model, cache=True)
    assert cache.COUNTS["hit"] == before["hit"] + 1
    assert cache.COUNTS["stored"] == before["stored"] + 1
    assert warm is not cold
    np.testing.assert_array_equal(warm.reference.x, cold.reference.x)
    assert not warm.reference.x.flags.writeable  # still immutable
    from types import MappingProxyType

    assert all(isinstance(p.limits, MappingProxyType) for p in warm.pairs)
    assert isinstance(warm.derived, MappingProxyType)
    with pytest.raises(TypeError):
        warm.pairs[1].pose["u"] = 1.0  # type: ignore[index]
    assert warm.parameter_values() == cold.parameter_values()
    assert dict(warm.derived) == dict(cold.derived)
    x = np.array([cold.reference.x, cold.reference.x + 0.1])
    f1, j1 = cold.system(cold.reference.p)(x)
    f2, j2 = warm.system(warm.reference.p)(x)
    np.testing.assert_array_equal(f1, f2)
    np.testing.assert_array_equal(j1, j2)


def test_old_entries_are_pruned(cache_on: Path, tmp_path: Path,
                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    for a in ("12", "12.2", "12.4"):
        pose_json(model, "--param", f"a={a}")
    assert len(entries(cache_on)) == 2
    _, err = pose_json(model, "--param", "a=12.4")  # the newest ones are kept
    assert "hit" in err


def test_a_file_read_twice_with_different_bytes_is_not_stored() -> None:
    assert cache._manifest([("/m.yaml", "sha256:aa"), ("/m.yaml", "sha256:bb")]) is None
    assert cache._manifest([("/m.yaml", "sha256:aa"), ("/m.yaml", None),
                            ("/m.yaml", "sha256:aa")]) == (("/m.yaml", "sha256:aa"),)


WRITER = """
import sys
sys.path.insert(0, {root!r})
from linkc.compiler import cache
from linkc.api import compile_file
for _ in range(3):
    compile_file({model!r}, cache=True)
print(cache.COUNTS["stored"])
"""


def test_two_processes_writing_the_same_entry(cache_on: Path, tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    env = {**os.environ, "LINKC_CACHE_DEBUG": "0"}
    code = WRITER.format(root=str(ROOT), model=str(model))
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        assert int(out) >= 0
    (entry,) = entries(cache_on)
    assert not list(cache_on.glob(".tmp-*"))  # no temporary file left behind
    _, err = pose_json(model)  # a different key (CLI options), the library entry stays
    assert cache._decode(entry.read_bytes(), entry.stem) is not None


@pytest.mark.parametrize("model_name, command", [
    ("fourbar", ["pose", "--json"]),
    ("fourbar", ["animate", "--motion", "quick_tour", "--json", "-"]),
    ("fourbar", ["animate", "--motion", "crank", "--vrml", "{tmp}/a.wrl", "--gltf",
                 "{tmp}/a.glb"]),
    ("jansen_leg", ["pose", "--vrml", "{tmp}/p.wrl", "--gltf", "{tmp}/p.glb"]),  # drawn links
    ("puma560", ["pose", "--vrml", "{tmp}/p.wrl"]),  # Denavit-Hartenberg pairs
    ("jansen_leg", ["compile", "--closed-form"]),  # the document read back
    ("puma560", ["ik", "--base", "link0", "--end", "link6", "--samples", "100", "--target",
                 "400,175,825,0,90deg,0"]),  # the derivation's summary and generated code
])
def test_warm_commands_import_no_sympy(cache_on: Path, tmp_path: Path, model_name: str,
                                       command: list[str]) -> None:
    env = {**os.environ, "LINKC_CACHE_DEBUG": "0", "PYTHONPATH": str(ROOT)}
    model = str(MODELS / f"{model_name}.yaml")
    argv = ["linkc", command[0], model, *(c.replace("{tmp}", str(tmp_path))
                                          for c in command[1:])]
    code = (f"import sys, runpy\nsys.argv = {argv!r}\n"
            "try:\n    runpy.run_module('linkc', run_name='__main__')\n"
            "except SystemExit:\n    pass\n"
            "heavy = any(m in sys.modules for m in ('sympy', 'linkc.schema', 'pydantic'))\n"
            "print('SYMPY' if heavy else 'NOSYMPY', file=sys.stderr)\n")
    runs = [subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, cwd=ROOT, timeout=300) for _ in range(2)]
    assert runs[0].returncode == 0 and runs[1].returncode == 0, runs[1].stderr
    assert runs[0].stderr.strip().endswith("SYMPY")  # cold: the compile needs it
    assert runs[1].stderr.strip().endswith("NOSYMPY")
    assert runs[0].stdout == runs[1].stdout


def _outputs(model: Path, out: Path, *first: str) -> dict[str, bytes]:
    """Pose JSON (and its stderr), compile JSON, VRML and glTF of ``model``."""
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    r = run_cli([*first, "pose", str(model), "--json", "--vrml", str(out / "p.wrl"),
                 "--gltf", str(out / "p.gltf")])
    assert r.exit_code == 0, r.stderr
    files["pose.json"] = r.stdout.encode()
    files["pose.stderr"] = "\n".join(line for line in r.stderr.splitlines()
                                     if not line.startswith("linkc cache:")).encode()
    r = run_cli([*first, "compile", str(model)])
    assert r.exit_code == 0, r.stderr
    files["compile.json"] = r.stdout.encode()
    for name in ("p.wrl", "p.gltf"):
        files[name] = (out / name).read_bytes()
    return files


@pytest.mark.parametrize("model", sorted(p.name for p in MODELS.glob("*.yaml")))
def test_bundled_models_identical_cold_and_warm(cache_on: Path, tmp_path: Path,
                                                model: str) -> None:
    path = MODELS / model
    cold = _outputs(path, tmp_path / "cold", "--no-cache")
    assert not entries(cache_on)
    stored = _outputs(path, tmp_path / "stored")
    assert len(entries(cache_on)) == 1
    hits = cache.COUNTS["hit"]
    warm = _outputs(path, tmp_path / "warm")
    # pose and compile both from the entry, and compile's document from its own
    assert cache.COUNTS["hit"] == hits + 3
    assert len(derived_entries(cache_on)) == 1
    for name in cold:
        assert cold[name] == stored[name], f"{model}: {name} differs after a store"
        assert cold[name] == warm[name], f"{model}: {name} differs from the cache"


ARM = """\
linkc: 1
name: Crane
workbench: pedestal
parameters: {h: 0.6, reach: 0.9, tip: 0.4}
pairs:
  - {type: rotational, name: slew, variables: [s1], lower: pedestal, upper: mast}
  - type: rotational
    name: luff
    variables: [s2]
    lower: {link: mast, marker: {translate: [0, 0, h], rotate: {axis: x, angle: 90deg}}}
    upper: boom
  - type: rotational
    name: knuckle
    variables: [s3]
    lower: {link: boom, marker: {translate: [reach, 0, 0]}}
    upper: jib
drive: {s1: 0.2, s2: 0.4, s3: -0.5}
"""


def derived_entries(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.drv")) if folder.is_dir() else []


def ik_run(model: Path, *args: str):
    result = run_cli(["ik", str(model), "--base", "pedestal", "--end", "jib",
                      "--end-marker", "0.4,0,0", "--position-only", "--samples", "200",
                      "--target", "0.5,0.3,0.9", *args])
    assert result.exit_code == 0, result.stderr
    return result


def test_ik_derivation_is_cached_and_invalidated(cache_on: Path, tmp_path: Path) -> None:
    """A second `linkc ik` reads the derivation back (same table, same joint values); an
    edited model, another option or an edited templates file derives again; a truncated
    entry is ignored without an error; --no-cache stores nothing."""
    model = tmp_path / "crane.yaml"
    model.write_text(ARM)
    first = ik_run(model)
    assert "miss" in first.stderr and ".drv" in first.stderr
    assert len(derived_entries(cache_on)) == 2  # the solution and what ik shows of it
    second = ik_run(model)
    hits = [line for line in second.stderr.splitlines() if "hit" in line and ".drv" in line]
    assert len(hits) == 1  # the summary alone: the solution (sympy) is not read
    assert second.stdout == first.stdout
    json1, json2 = (json.loads(ik_run(model, "--json").stdout) for _ in range(2))
    assert json1 == json2 and len(derived_entries(cache_on)) == 2  # --json: same derivation
    # ... keyed by the derivation's options and invalidated by an edit of the model
    ik_run(model, "--seed", "3")
    assert len(derived_entries(cache_on)) == 4
    model.write_text(ARM.replace("reach: 0.9", "reach: 0.8"))
    edited = ik_run(model)
    assert "hit" not in "".join(line for line in edited.stderr.splitlines() if ".drv" in line)
    assert edited.stdout != first.stdout  # another arm, other joint values
    # a templates file is part of the key by its bytes
    templates = tmp_path / "mine.yaml"
    templates.write_text("templates: []\n")
    ik_run(model, "--templates", str(templates))
    again = ik_run(model, "--templates", str(templates))
    assert any("hit" in line and ".drv" in line for line in again.stderr.splitlines())
    templates.write_text("templates: []\n# edited\n")
    changed = ik_run(model, "--templates", str(templates))
    assert not any("hit" in line and ".drv" in line for line in changed.stderr.splitlines())
    # a truncated entry is ignored and rewritten
    for entry in derived_entries(cache_on):
        entry.write_bytes(entry.read_bytes()[:40])
    cut = ik_run(model)
    assert "ignored" in cut.stderr and cut.stdout == edited.stdout
    # --no-cache neither reads nor stores
    before = len(derived_entries(cache_on))
    result = run_cli(["--no-cache", "ik", str(model), "--base", "pedestal", "--end", "jib",
                      "--end-marker", "0.4,0,0", "--position-only", "--seed", "9"])
    assert result.exit_code == 0, result.stderr
    assert len(derived_entries(cache_on)) == before


def test_derived_value_needs_the_linkage_manifest_and_errors_store_nothing(
        cache_on: Path, tmp_path: Path) -> None:
    """A derivation that fails stores nothing; a value whose linkage was not compiled
    through the cache (no manifest known) is not stored either."""
    model = tmp_path / "crane.yaml"
    model.write_text(ARM)
    result = run_cli(["ik", str(model), "--base", "pedestal", "--end", "hook"])
    assert result.exit_code == 2 and "hook" in result.stderr  # a usage error
    assert derived_entries(cache_on) == []
    other = tmp_path / "other.yaml"
    other.write_text(ARM.replace("Crane", "Other"))
    assert cache.derived_cached(other, {}, ("x",), lambda: 42) == 42
    assert derived_entries(cache_on) == []  # nothing compiled `other` through the cache


def test_compile_document_is_cached_with_its_notes(cache_on: Path, models_dir: Path) -> None:
    """`linkc compile` (and `--closed-form`) reads its JSON text back on a second call, with
    the same notes on stderr (here: strut_rocker has no closed form)."""
    model = str(models_dir / "strut_rocker.yaml")
    for extra in ([], ["--closed-form"]):
        first = run_cli(["compile", model, *extra])
        second = run_cli(["compile", model, *extra])
        assert first.exit_code == second.exit_code == 0, first.stderr
        assert any("hit" in line and ".drv" in line for line in second.stderr.splitlines())
        assert second.stdout == first.stdout
        notes = [[line for line in r.stderr.splitlines() if line.startswith("note:")]
                 for r in (first, second)]
        assert notes[0] == notes[1] and (("has no closed form" in "".join(notes[0]))
                                         == bool(extra))
    assert "closed_form" in json.loads(second.stdout)


def test_view_page_is_cached_with_its_notes(cache_on: Path, models_dir: Path,
                                            tmp_path: Path) -> None:
    """`linkc view` writes the page read back on a second call (same bytes, same note);
    another option derives again; the viewer's scripts are part of linkc's fingerprint."""
    model = str(models_dir / "strut_rocker.yaml")
    pages = []
    for i in range(2):
        page = tmp_path / f"v{i}.html"
        r = run_cli(["view", model, "-o", str(page)])
        assert r.exit_code == 0, r.stderr
        assert "has no closed form" in r.stderr
        pages.append(page.read_bytes())
    assert any("hit" in line and ".drv" in line for line in r.stderr.splitlines())
    assert pages[0] == pages[1] and b"<html" in pages[0].lower()
    r = run_cli(["view", model, "-o", str(tmp_path / "n.html"), "--numeric"])
    assert r.exit_code == 0 and not any("hit" in line and ".drv" in line
                                        for line in r.stderr.splitlines())
    assert any(f"page{os.sep}viewer.js:" in part for part in cache._fingerprint())


def test_robot_export_is_cached_by_format_name_and_pose(cache_on: Path, models_dir: Path,
                                                        tmp_path: Path) -> None:
    """`linkc export` writes the description and its meshes read back on a second call
    (same bytes); another file name (the meshes are named after it) or --set derives
    again."""
    model = str(models_dir / "jansen_leg.yaml")

    def export(folder: str, name: str, *args: str) -> dict[str, bytes]:
        out = tmp_path / folder
        out.mkdir()
        r = run_cli(["export", model, "-o", str(out / name), *args])
        assert r.exit_code == 0, r.stderr
        export.hit = any("hit" in line and ".drv" in line for line in r.stderr.splitlines())
        return {f.name: f.read_bytes() for f in sorted(out.iterdir())}

    first = export("a", "leg.urdf")
    assert not export.hit and any(n.startswith("leg_") and n.endswith(".stl") for n in first)
    assert export("b", "leg.urdf") == first and export.hit
    other = export("c", "walker.urdf")
    assert not export.hit and any(n.startswith("walker_") for n in other)
    posed = export("d", "leg.urdf", "--set", "theta=40deg")
    assert not export.hit and posed != first


def check_json(*paths: Path | str, first: tuple[str, ...] = ()) -> tuple[dict, str, int]:
    result = run_cli([*first, "check", *map(str, paths), "--format", "json"])
    return json.loads(result.stdout), result.stderr, result.exit_code


def test_check_reads_its_diagnostics_back_and_edits_invalidate(cache_on: Path,
                                                               tmp_path: Path) -> None:
    """A second check of unchanged files reads the diagnostics back (a failed expect: and a
    limit warning included); editing the model or the file it attaches checks it again."""
    part = tmp_path / "quad.yaml"
    part.write_text(FOURBAR.replace("    variables: [crank]\n",
                                    "    variables: [crank]\n    limits: {crank: [0, 30deg]}\n")
                    + "expect:\n  mobility: 2\n")
    top = tmp_path / "rig.yaml"
    top.write_text("linkc: 1\nname: Rig\nworkbench: table\npairs: []\nattach:\n"
                   "  - model: quad.yaml\n    as: q1\n    base_link: table\n")
    first, err1, code1 = check_json(part, top)
    assert code1 == 1 and err1.count("linkc cache: miss") == 4  # two linkages, two checks
    second, err2, code2 = check_json(part, top)
    assert (second, code2) == (first, code1)
    assert err2.count("linkc cache: hit") == 2 and "miss" not in err2
    messages = [d["message"] for f in first["files"] for d in f["diagnostics"]]
    assert any("mobility" in m for m in messages) and any("limits" in m for m in messages)
    part.write_text(part.read_text().replace("  mobility: 2\n", "  mobility: 1\n"))
    third, err3, code3 = check_json(part, top)
    assert "hit" not in err3 and code3 == 0  # both depend on the edited file
    assert not any("mobility" in d["message"] for f in third["files"]
                   for d in f["diagnostics"])


def test_check_warms_the_cache_of_the_other_commands(cache_on: Path, tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    _, _, code = check_json(model)
    assert code == 0
    doc, err = pose_json(model)
    assert "linkc cache: hit" in err and "miss" not in err
    assert doc == json.loads(run_cli(["--no-cache", "pose", str(model), "--json"]).stdout)


def test_check_of_a_broken_file_stores_nothing(cache_on: Path, tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR.replace("  a: 12\n", "  a: 40\n"))  # cannot close
    for _ in range(2):
        out, err, code = check_json(model)
        assert code == 1 and "stored" not in err and "hit" not in err
        assert "cannot" in out["files"][0]["diagnostics"][0]["message"]
    assert not cache_on.exists() or not list(cache_on.iterdir())


def test_check_without_cache(cache_on: Path, tmp_path: Path) -> None:
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR)
    for first in (("--no-cache",), ()):
        out, err, code = check_json(model, first=first)
        assert code == 0 and out["summary"]["errors"] == 0
        assert ("stored" in err) == (not first)
        assert "hit" not in err


def test_check_of_a_model_with_expect_problems_does_not_poison_the_cache(
        cache_on: Path, tmp_path: Path) -> None:
    """check reports a misspelt expect: key (with the block's other mismatches) every time,
    and stores no linkage for it: pose refuses the file afterwards as before."""
    model = tmp_path / "quad.yaml"
    model.write_text(FOURBAR + "expect:\n  mobilty: 1\n  loops: 2\n")
    for _ in range(2):
        out, err, code = check_json(model)
        messages = [d["message"] for d in out["files"][0]["diagnostics"]]
        assert code == 1 and any("mobilty" in m for m in messages), messages
        assert any("loop" in m and "2" in m for m in messages), messages
        assert "stored" not in err and "hit" not in err
    refused = run_cli(["pose", str(model)])
    assert refused.exit_code == 1 and "mobilty" in refused.stderr

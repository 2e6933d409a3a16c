"""The reproducers of issue 15 (and more of the same kinds) as regression tests.

Each input gives a located error (``file:line:column: error: ...``) or a clear budget
message, exit status 1 (2 for malformed command-line options), no traceback and no numpy
warning. Models are written fresh here (other names, other links, other pairs closing the
loops) rather than taken from models/. Inputs that could hang run in a subprocess whose
timeout is only a hang guard, never a timing assertion.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import MODELS, run_cli

HANG_GUARD_SECONDS = 120
LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): error: (?P<message>.+)$")

#: a four-bar with fresh names: frame, crank, rod, lever; the lever pair closes the loop
QUAD = """linkc: 1
name: Quad
workbench: frame
parameters:
{params}
{derived}pairs:
  - {{type: rotational, variables: [a1], lower: frame, upper: crank}}
  - {{type: rotational, variables: [a2], lower: {{link: crank, marker: {{translate: [r1, 0, 0]}}}},
     upper: rod}}
  - {{type: rotational, variables: [a3], lower: {{link: rod, marker: {{translate: [r2, 0, 0]}}}},
     upper: lever}}
  - {{type: rotational, variables: [a4], lower: {{link: frame, marker: {{translate: [r0, 0, 0]}}}},
     upper: {{link: lever, marker: {{translate: [r3, 0, 0]}}}}}}
drive: {{a1: 40deg, a2: 0.31, a3: -2.19}}
motions:
  swing: {{keyframes: [{{a1: 0deg}}, {{a1: 50deg}}], resolution: {resolution}}}
{extra}"""
PARAMS = {"r0": "12", "r1": "4", "r2": "9", "r3": "11"}


def quad(tmp: Path, *, name: str = "quad.yaml", derived: dict[str, str] | None = None,
         resolution: str = "5", extra: str = "", **params: str) -> Path:
    values = {k: v for k, v in {**PARAMS, **params}.items() if v is not None}
    text = QUAD.format(
        params="\n".join(f"  {k}: {v}" for k, v in values.items()),
        derived=("derived:\n" + "".join(f"  {k}: {v}\n" for k, v in derived.items()))
        if derived else "",
        resolution=resolution, extra=extra)
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return path


def located(result, path: Path | None = None, status: int = 1) -> re.Match:
    """The first stderr line, which must be a located error about ``path``."""
    out = result.stdout + result.stderr
    assert result.exit_code == status, out[-2000:]
    assert "Traceback" not in out and "RuntimeWarning" not in out, out[-2000:]
    first = result.stderr.splitlines()[0]
    match = LOCATED.match(first)
    assert match, first
    if path is not None:
        assert match["file"] == str(path), first
    return match


def check(path: Path):
    return run_cli(["check", str(path)])


def linkc(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "linkc", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=HANG_GUARD_SECONDS)


def test_fresh_quad_is_valid(tmp_path: Path) -> None:
    result = check(quad(tmp_path))
    assert result.exit_code == 0, result.stderr
    assert result.stdout == "1 file checked, 0 with errors\n"


# -- 2. denial of service from tiny files -----------------------------------------------------
def _fan_out(tmp: Path, files: int, copies: int, stem: str = "level") -> Path:
    for i in range(files):
        body = (f"linkc: 1\nname: L{i}\nparameters: {{w: 1}}\n"
                "pairs: [{type: rotational, variables: [s], lower: Workbench, upper: disc}]\n")
        if i + 1 < files:
            body += "attach:\n" + "".join(f"  - {{model: {stem}{i + 1}.yaml, as: c{k}}}\n"
                                          for k in range(copies))
        (tmp / f"{stem}{i}.yaml").write_text(body)
    return tmp / f"{stem}0.yaml"


def test_attach_fan_out_is_bounded_by_the_instance_budget(tmp_path: Path) -> None:
    top = _fan_out(tmp_path, 7, 8)  # the 7 files attaching the next 8 times
    assert sum(p.stat().st_size for p in tmp_path.iterdir()) < 2500  # tiny files
    match = located(check(top), top)
    assert (int(match["line"]), int(match["col"])) == (6, 13)  # the first attach entry
    assert "too many attached model instances" in match["message"]
    assert "LINKC_MAX_ATTACH_INSTANCES" in match["message"]


def test_wide_attach_is_bounded_too(tmp_path: Path) -> None:
    part = tmp_path / "part.yaml"
    part.write_text("linkc: 1\nname: P\npairs: [{type: rotational, variables: [s], "
                    "lower: Workbench, upper: disc}]\n")
    host = tmp_path / "host.yaml"
    host.write_text("linkc: 1\nname: H\npairs: [{type: fixed, lower: Workbench, upper: base}]\n"
                    "attach:\n" + "".join(f"  - {{model: part.yaml, as: p{k}}}\n"
                                          for k in range(10_001)))
    match = located(check(host), host)
    assert int(match["line"]) == 4 + 10_001  # the entry that passes 10,000


def test_attach_budget_can_be_raised_and_lowered(tmp_path: Path, monkeypatch) -> None:
    top = _fan_out(tmp_path, 3, 4)  # 4 + 16 = 20 instances
    assert check(top).exit_code == 0
    monkeypatch.setenv("LINKC_MAX_ATTACH_INSTANCES", "19")
    assert "more instances than the budget of 19" in check(top).stderr
    monkeypatch.setenv("LINKC_MAX_ATTACH_INSTANCES", "20")
    assert check(top).exit_code == 0
    monkeypatch.setenv("LINKC_MAX_ATTACH_INSTANCES", "lots")
    result = check(top)
    assert result.exit_code == 2 and "must be a positive integer" in result.stderr


@pytest.mark.parametrize("lines", [23, 40])
def test_doubling_derived_chain_names_the_parameter(tmp_path: Path, lines: int) -> None:
    derived = {"g0": "r1"} | {f"g{i}": f"g{i - 1} + g{i - 1}*g{i - 1}" for i in range(1, lines)}
    path = quad(tmp_path, derived=derived)
    match = located(check(path), path)
    # g_i = Add(g_(i-1), Pow(g_(i-1), 2)) has 2 s_(i-1) + 3 nodes, s_0 = 1 (the symbol r1):
    # s_i = 2^(i+2) - 3, so g11 has 8,189 and g12 16,381 > 10,000
    assert match["message"].startswith("derived parameter 'g12' is too large with its derived "
                                       "parameters substituted (through the derived "
                                       "parameter 'g11'): 16,381 nodes")
    assert int(match["line"]) == 6 + 4 + 12  # params start at line 5; derived: at 9


def test_composed_rotations_are_bounded(tmp_path: Path) -> None:
    steps = ", ".join(["{rotate: {axis: [1, 2, 3], angle: r1}}"] * 40)
    path = quad(tmp_path).read_text().replace("marker: {translate: [r1, 0, 0]}",
                                              f"marker: [{steps}]")
    target = tmp_path / "rot.yaml"
    target.write_text(path)
    match = located(check(target), target)
    assert "composing 7 steps gives entries that are too large" in match["message"]


def test_fifo_in_a_checked_folder_and_given_directly(tmp_path: Path) -> None:
    folder = tmp_path / "models"
    folder.mkdir()
    quad(folder, name="good.yaml")
    os.mkfifo(folder / "pipe.yaml")
    result = linkc("check", "models", cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert result.stderr.splitlines() == [
        "models/pipe.yaml: error: 'models/pipe.yaml' is a FIFO (named pipe), not a model file"]
    assert result.stdout == "2 files checked, 1 with errors\n"
    direct = linkc("check", "models/pipe.yaml", cwd=tmp_path)
    assert direct.returncode == 1 and "is a FIFO" in direct.stderr
    compiled = linkc("compile", "models/pipe.yaml", cwd=tmp_path)
    assert compiled.returncode == 1 and "is a FIFO" in compiled.stderr


def test_model_path_that_is_a_device_or_a_directory(tmp_path: Path) -> None:
    (tmp_path / "dir.yaml").mkdir()  # check searches a folder; compile needs a file
    result = run_cli(["compile", str(tmp_path / "dir.yaml")])
    assert result.exit_code == 1 and "is a directory, not a model file" in result.stderr
    device = tmp_path / "dev.yaml"
    try:
        os.mknod(device, 0o600 | 0o020000, os.makedev(1, 3))  # a private null-device node
    except (PermissionError, AttributeError, OSError):
        pytest.skip("mknod is not permitted here")
    result = linkc("check", str(device), cwd=tmp_path)
    assert result.returncode == 1 and "is a device, not a model file" in result.stderr


# -- 4. tracebacks ---------------------------------------------------------------------------
@pytest.mark.parametrize(("mesh", "words"), [
    ("x\\0.stl", "embedded null byte"),
    ("m" * 300 + ".stl", "File name too long"),
    ("loop.stl", "cannot be used"),
    ("adir.stl", "is a directory, not a regular file"),
    ("pipe.stl", "is a FIFO (named pipe), not a regular file"),
])
def test_mesh_paths_that_cannot_be_used(tmp_path: Path, mesh: str, words: str) -> None:
    (tmp_path / "loop.stl").symlink_to("loop.stl")
    (tmp_path / "adir.stl").mkdir()
    os.mkfifo(tmp_path / "pipe.stl")
    path = quad(tmp_path, extra=f'geometry:\n  rod:\n    - mesh: "{mesh}"\n')
    result = linkc("check", str(path), cwd=tmp_path)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    match = LOCATED.match(result.stderr.splitlines()[0])
    assert match and int(match["line"]) == 22 and words in match["message"], result.stderr


@pytest.mark.parametrize(("params", "derived", "words"), [
    ({"r1": "exp(1000)"}, None, "parameter 'r1' has no usable value: it is not finite"),
    ({"r1": "10^300*10^300"}, None, "number too large (more than 300 digits)"),
    ({"r1": None, "zero": "0"}, {"r1": "1/zero"}, "derived parameter 'r1' has no usable value: "
                                                  "it is undefined (division by zero?)"),
    ({"r1": None, "two": "2"}, {"r1": "sqrt(two - 7)"}, "derived parameter 'r1' has no usable "
                                                        "value: it has no real value"),
    ({"r1": None, "big": "1e300"}, {"r1": "big*big"}, "derived parameter 'r1' has no usable "
                                                      "value: it is not finite"),
    ({"r1": "acos(cos(1e300 - 1e-300 + 795))"}, None, "cannot evaluate this expression"),
])
def test_non_finite_parameters_are_located(tmp_path: Path, params, derived, words) -> None:
    path = quad(tmp_path, derived=derived, **params)
    match = located(check(path), path)
    assert words in match["message"]


def test_marker_numpy_cannot_evaluate_is_located_at_the_pair(tmp_path: Path) -> None:
    path = quad(tmp_path)
    path.write_text(path.read_text().replace("[r2, 0, 0]", "[r2 + sin(10^40), 0, 0]"))
    match = located(check(path), path)
    assert int(match["line"]) == 13  # the rod -> lever pair
    assert "pair 'RotationalJoint-3' has no finite value" in match["message"]


def test_v_engine_with_huge_spacing_is_located(tmp_path: Path) -> None:
    for name in ("v_engine.yaml", "piston.yaml"):
        (tmp_path / name).write_text((MODELS / name).read_text())
    engine = tmp_path / "v_engine.yaml"
    engine.write_text(engine.read_text().replace("  d: 70 ", "  d: 7e11 "))
    # each piston loop is judged by its own size: it assembles where double precision still
    # closes it, and a pose where it cannot is a located error, never a traceback
    result = check(engine)
    assert result.exit_code in (0, 1) and "Traceback" not in result.stderr
    if result.exit_code:
        located(result)
    for angle in ("0deg", "30deg", "200deg"):
        pose = run_cli(["pose", str(engine), "--set", f"theta1={angle}", "--json"])
        if pose.exit_code == 0:
            import json

            assert json.loads(pose.stdout)["residual"] < 1e-6
        else:
            located(pose, engine)


def test_parameter_override_that_overflows(tmp_path: Path) -> None:
    path = quad(tmp_path, derived={"k": "r1*r1"})
    path.write_text(path.read_text().replace("[r1, 0, 0]", "[k/4, 0, 0]"))
    assert run_cli(["pose", str(path)]).exit_code == 0
    match = located(run_cli(["pose", str(path), "--param", "r1=1e200"]), path)
    assert "pair 'RotationalJoint-2' has no finite value" in match["message"]


def test_resolution_budget_in_check_and_animate(tmp_path: Path) -> None:
    path = quad(tmp_path, resolution="10000000")
    match = located(check(path), path)
    assert int(match["line"]) == 19
    assert match["message"] == ("the motion has too many frames: 10,000,001 frames, more than "
                                "the budget of 100,000 (raise it with the environment variable "
                                "LINKC_MAX_MOTION_FRAMES=N)")
    out = tmp_path / "swing.json"
    located(run_cli(["animate", str(path), "--motion", "swing", "--json", out]), path)
    assert not out.exists()
    huge = quad(tmp_path, name="huge.yaml", resolution="1e20")
    assert "expected a positive integer" in located(check(huge), huge)["message"]


@pytest.mark.parametrize(("args", "words"), [
    (["--frames", "99999999999999999999"], "--frames 99999999999999999999: 99,999,999,999"),
    (["--frames", "10000000"], "more than the budget of 100,000"),
    (["--resolution", "99999999999999999999"], "the motion has too many frames"),
    (["--frames", "60000"], "60,000 frames of 5 links is too large"),  # output budget
    (["--cycle-time", "inf"], "--cycle-time must be a positive number of seconds"),
    (["--cycle-time", "1e30"], "at most 1e+09"),
])
def test_animate_option_ranges_are_usage_errors(tmp_path: Path, args, words) -> None:
    path = quad(tmp_path)
    out = tmp_path / "o.gltf"
    result = run_cli(["animate", str(path), "--motion", "swing", "--gltf", out, *args])
    assert result.exit_code == 2, result.stderr
    assert words in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()


def test_model_cycle_time_must_be_usable(tmp_path: Path) -> None:
    path = quad(tmp_path)
    path.write_text(path.read_text().replace("resolution: 5}", "resolution: 5, "
                                             "cycle_time: 10^300}"))
    match = located(check(path), path)
    assert "cycle_time must be at most 1e+09 seconds" in match["message"]


def test_kinematics_frames_budget(tmp_path: Path) -> None:
    result = run_cli(["kinematics", str(quad(tmp_path)), "--link", "rod", "--drive",
                      "a1=0..1", "--frames", "99999999999"])
    assert result.exit_code == 2 and "more than the budget" in result.stderr


def test_non_finite_results_are_errors_not_tracebacks(tmp_path: Path) -> None:
    path = quad(tmp_path)
    result = run_cli(["kinematics", str(path), "--link", "rod", "--rate", "a1=1e300",
                      "--order", "3", "--json"])
    assert result.exit_code == 1 and "Traceback" not in result.stderr
    assert "is not a finite number" in result.stderr
    for size in ("inf", "1e300"):
        bad = run_cli(["pose", str(path), "--markers", "all", "--marker-size", size,
                       "--gltf", tmp_path / "m.glb"])
        assert bad.exit_code == 2 and "--marker-size must be a finite length" in bad.stderr
    far = run_cli(["pose", str(path), "--trace", "rod:1e299,0,0", "--gltf", tmp_path / "t.glb"])
    assert far.exit_code == 1 and "not finite or beyond 1e+30" in far.stderr
    assert not list(tmp_path.glob("*.glb"))


# -- 5. lenient parsing ----------------------------------------------------------------------
@pytest.mark.parametrize("digit", ["\u09ea", "\u0664", "\uff18", "\u0967"])
def test_only_ascii_digits(tmp_path: Path, digit: str) -> None:
    path = quad(tmp_path, r1=f'"{digit}"')
    match = located(check(path), path)
    assert match["message"] == f"unexpected character {digit!r}"
    tagged = quad(tmp_path, name="tagged.yaml", r1=f'!!int "{digit}"')
    assert "ASCII digits only" in located(check(tagged), tagged)["message"]
    floats = quad(tmp_path, name="floats.yaml", r1=f'!!float "1.{digit}"')
    assert "ASCII digits only" in located(check(floats), floats)["message"]


@pytest.mark.parametrize(("value", "message"), [
    ("true", "'linkc' must be the integer 1 (the format version), not true"),
    ("yes", "'linkc' must be 1 (the format version)"),  # YAML 1.2: yes is a word
    ("1.0", "'linkc' must be the integer 1 (the format version), not 1.0"),
    ("1.000", "'linkc' must be the integer 1 (the format version), not 1.0"),
    ("'1'", "'linkc' must be 1 (the format version)"),
    ("2", "'linkc' must be 1 (the format version)"),
])
def test_format_version_is_the_integer_one(tmp_path: Path, value: str, message: str) -> None:
    path = quad(tmp_path)
    path.write_text(path.read_text().replace("linkc: 1\n", f"linkc: {value}\n"))
    match = located(check(path), path)
    assert int(match["line"]) == 1 and int(match["col"]) == (9 if value[0] == "'" else 8)
    assert match["message"] == message


# -- 6. smaller -------------------------------------------------------------------------------
def test_random_bytes_mesh(tmp_path: Path) -> None:
    (tmp_path / "noise.stl").write_bytes(bytes(range(256)) * 20)
    (tmp_path / "noise.obj").write_bytes(b"v 0 0 0\n\xff\xfe\n")
    (tmp_path / "noise.ply").write_bytes(b"not a ply")
    for name, words in (("noise.stl", "is not a valid STL file"),
                        ("noise.obj", "is not a valid OBJ file"),
                        ("noise.ply", "is not a valid PLY file")):
        path = quad(tmp_path, extra=f"geometry:\n  lever:\n    - mesh: {name}\n")
        result = run_cli(["pose", str(path), "--gltf", tmp_path / "p.glb"])
        match = located(result, path)
        assert int(match["line"]) == 22 and words in match["message"]
        assert "charset_normalizer" not in result.stderr


def test_mesh_budgets_are_checked_before_parsing(tmp_path: Path) -> None:
    big = tmp_path / "huge.stl"
    with open(big, "wb") as handle:  # a sparse 250 MB file: no disk space, no time
        handle.truncate(250 * 1024 * 1024)
    path = quad(tmp_path, extra="geometry:\n  lever:\n    - mesh: huge.stl\n")
    match = located(run_cli(["pose", str(path), "--vrml", tmp_path / "p.wrl"]), path)
    assert "mesh 'huge.stl' is too large: more bytes than the budget of 67,108,864" in \
        match["message"]
    header = tmp_path / "claims.stl"  # a binary STL header claiming 300,000 triangles
    header.write_bytes(b"\0" * 80 + (300_000).to_bytes(4, "little") + b"\0" * 50 * 300_000)
    path = quad(tmp_path, extra="geometry:\n  lever:\n    - mesh: claims.stl\n")
    match = located(run_cli(["pose", str(path), "--vrml", tmp_path / "p.wrl"]), path)
    assert "too many triangles with mesh 'claims.stl' (300,000)" in match["message"]
    ply = tmp_path / "claims.ply"
    ply.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nelement face 900000000\n"
                    b"property list uchar int vertex_indices\nend_header\n0 0 0\n")
    path = quad(tmp_path, extra="geometry:\n  lever:\n    - mesh: claims.ply\n")
    match = located(run_cli(["pose", str(path), "--vrml", tmp_path / "p.wrl"]), path)
    assert "(900,000,000)" in match["message"]
    assert not (tmp_path / "p.wrl").exists()


def test_a_mesh_referenced_many_times_counts_every_time(tmp_path: Path) -> None:
    obj = "".join(f"v {i} {i % 3} {i % 5}\n" for i in range(30)) + "".join(
        f"f {i + 1} {i + 2} {i + 3}\n" for i in range(28))
    (tmp_path / "part.obj").write_text(obj)
    items = "".join("    - mesh: part.obj\n" for _ in range(8000))  # 8000 x 28 > 200,000
    path = quad(tmp_path, extra=f"geometry:\n  lever:\n{items}")
    match = located(run_cli(["pose", str(path), "--gltf", tmp_path / "p.glb"]), path)
    assert "the geometry has too many triangles: 200,004 triangles" in match["message"]


def test_three_fixed_pairs_between_two_links(tmp_path: Path) -> None:
    path = tmp_path / "bolted.yaml"
    path.write_text("linkc: 1\nname: Bolted\npairs:\n"
                    + "".join(f"  - {{type: fixed, name: bolt{k}, lower: Workbench, "
                              "upper: plate}\n" for k in range(3)))
    match = located(check(path), path)
    assert (int(match["line"]), int(match["col"])) == (5, 5)
    assert match["message"].startswith("mobility 0: the linkage cannot move, and pair 'bolt1' "
                                       "closes a loop that adds no constraint")
    allowed = tmp_path / "allowed.yaml"
    allowed.write_text(path.read_text().replace("upper: plate}", "upper: plate, locking: true}"))
    assert check(allowed).exit_code == 0


def test_ik_target_that_is_not_a_number_is_a_usage_error() -> None:
    result = run_cli(["ik", MODELS / "puma560.yaml", "--end", "link6", "--base", "link0",
                      "--target", "nan,0,0,0,0,0"])
    assert result.exit_code == 2
    assert result.stderr.splitlines()[0] == "<--target>:1:1: error: no value for 'nan'"


def test_placement_option_errors_are_usage_errors(tmp_path: Path) -> None:
    for text in ("{rotate: {axis: q}}", "{a: [}", "{translate: [nope, 0, 0]}"):
        result = run_cli(["pose", str(quad(tmp_path)), "--placement", text])
        assert result.exit_code == 2, (text, result.stderr)
        assert result.stderr.startswith("<--placement>:1:")


def test_long_integers_are_located(tmp_path: Path) -> None:
    path = quad(tmp_path, r1="9" * 5000)
    match = located(check(path), path)
    assert (int(match["line"]), int(match["col"])) == (6, 7)
    assert match["message"] == "integer too long (5000 digits; at most 1000)"
    doc = tmp_path / "long.json"
    doc.write_text('{"linkc": 1,\n "name": "J",\n "parameters": {"k": ' + "7" * 5000 + "}}")
    match = located(check(doc), doc)
    assert (int(match["line"]), int(match["col"])) == (3, 22)
    assert "set_int_max_str_digits" not in match["message"]
    nan = tmp_path / "nan.json"
    nan.write_text('{"linkc": 1,\n "name": "J",\n "parameters": {"k": NaN}}')
    match = located(check(nan), nan)
    assert (int(match["line"]), int(match["col"])) == (3, 22)
    assert match["message"] == "'NaN' is not a JSON number"


def test_unreachable_drive_warning_has_line_and_column(tmp_path: Path) -> None:
    # the crank a1 drives (the loop variables are a2, a3); the loop closes only while the
    # distance from the crank pin to the lever pivot, sqrt(9^2 + 12^2 - 2*9*12*cos a1), is
    # at most r2 + r3 = 15: up to a1 = 90deg. The drive: value 150deg (20.3) is out of reach.
    path = quad(tmp_path, r0="12", r1="9", r2="4", r3="11")
    path.write_text(path.read_text().replace("a1: 40deg", "a1: 150deg").replace(
        "[r3, 0, 0]}}}", "[r3, 0, 0]}}, loop_variables: [a2, a3]}"))
    result = run_cli(["compile", str(path), "-o", tmp_path / "c.json"])
    warnings = [line for line in result.stderr.splitlines() if ": warning: " in line]
    assert warnings, result.stderr
    assert len(warnings) == 1 and re.fullmatch(
        re.escape(f"{path}:17:8: warning: the drive: values cannot be reached on the assembly "
                  "branch (stopped at ") + r"\d+% of the way\); the assembled pose is used",
        warnings[0]), warnings


def test_no_numpy_warning_reaches_stderr(tmp_path: Path) -> None:
    path = quad(tmp_path, derived={"h": "r1*1e150"})
    path.write_text(path.read_text().replace("[r1, 0, 0]", "[r1 + h*h*1e-300, 0, 0]"))
    result = linkc("check", str(path), cwd=tmp_path)
    assert "RuntimeWarning" not in result.stderr and "Traceback" not in result.stderr


def test_json_frames_are_finite(tmp_path: Path) -> None:
    out = tmp_path / "frames.json"
    result = run_cli(["animate", str(quad(tmp_path)), "--motion", "swing", "--json", out])
    assert result.exit_code == 0, result.stderr
    frames = json.loads(out.read_text())["frames"]
    assert len(frames) == 6

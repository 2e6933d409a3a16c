"""Models written fresh (not bundled) against the model format and its diagnostics: one serial
chain defined three ways (markers, in-place CAD frames, Denavit-Hartenberg), every transform
spelling, derived and implicit parameters, attachments, ``--placement``, JSON models, and the
messages of ``linkc check`` on malformed files. Numbers are recomputed here with numpy."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from frames import rot, trans

# --- independent transforms ------------------------------------------------------------------


def rot_about(axis, angle: float) -> np.ndarray:
    """Rodrigues' rotation about the (unnormalised) ``axis``."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    return m


def origin_z(o, z) -> np.ndarray:
    """MakeHomogenousMatrix[o, z] as DESIGN.md states it."""
    z = np.asarray(z, float) / np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x = np.array([1.0, 0, 0]) if np.linalg.norm(x) < 1e-12 else x / np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, o
    return m


def dh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    return rot("z", theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot("x", alpha)


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def pose_links(path: Path, *extra: str) -> dict[str, np.ndarray]:
    result = run_cli(["pose", path, "--json", *extra])
    assert result.exit_code == 0, result.stderr
    return {k: np.array(v) for k, v in json.loads(result.stdout)["links"].items()}


# --- one chain, three definitions ------------------------------------------------------------

R = math.radians
Q1, Q2, S3 = R(25), R(-40), 0.7
CHAIN_DH = [(2.0, 1.5, R(60)), (1.0, 0.5, R(-30))]  # (a, d, alpha) of the two revolutes
TH3, A3 = R(15), 0.3  # the slide: theta fixed, d = s3 the variable

DH_MODEL = """linkc: 1
name: DhChain
workbench: base
parameters: {a1: 2, d1: 1.5, al1: 60deg, a2: 1, al2: -30deg, th3: 15deg}
pairs:
  - {type: revolute, lower: base, upper: arm1, dh: {a: a1, d: d1, alpha: al1, theta: q1}}
  - {type: revolute, lower: arm1, upper: arm2, dh: {a: a2, d: 0.5, alpha: al2, theta: q2}}
  - {type: prismatic, lower: arm2, upper: tip, dh: {a: 0.3, d: s3, alpha: 0, theta: th3}}
drive: {q1: 25deg, q2: -40deg, s3: 0.7}
"""

MARKER_MODEL = """linkc: 1
name: MarkerChain
workbench: base
parameters: {a1: 2, d1: 1.5, al1: 60deg, a2: 1, al2: -30deg, th3: 15deg}
pairs:
  - type: revolute
    variables: [q1]
    lower: {link: base}
    upper: {link: arm1, marker: [{rotate: {axis: x, angle: -al1}}, {translate: [-a1, 0, -d1]}]}
  - type: revolute
    variables: [q2]
    lower: {link: arm1}
    upper: {link: arm2, marker: [{rotate: {axis: x, angle: -al2}}, {translate: [-a2, 0, -0.5]}]}
  - type: prismatic
    variables: [s3]
    lower: {link: arm2, marker: {rotate: {axis: z, angle: th3}}}
    upper: {link: tip, marker: {translate: [-0.3, 0, 0]}}
drive: {q1: 25deg, q2: -40deg, s3: 0.7}
"""


def expected_chain() -> dict[str, np.ndarray]:
    arm1 = dh(*CHAIN_DH[0], Q1)
    arm2 = arm1 @ dh(*CHAIN_DH[1], Q2)
    return {"base": np.eye(4), "arm1": arm1, "arm2": arm2, "tip": arm2 @ dh(A3, S3, 0, TH3)}


def in_place_model() -> str:
    """The chain's link frames at q = 0 in one common frame, written as 4x4 matrices (CAD)."""
    frames = [np.eye(4)]
    for a, d, alpha in CHAIN_DH:
        frames.append(frames[-1] @ dh(a, d, alpha, 0.0))
    frames.append(frames[-1] @ dh(A3, 0.0, 0.0, TH3))

    def m(t: np.ndarray) -> str:
        return "{matrix: " + json.dumps([[float(v) for v in row] for row in t]) + "}"

    text = "linkc: 1\nname: CadChain\nworkbench: base\npairs:\n"
    links = ["base", "arm1", "arm2", "tip"]
    for k, (kind, var) in enumerate([("revolute", "q1"), ("revolute", "q2"), ("prismatic", "s3")]):
        text += (f"  - type: {kind}\n    variables: [{var}]\n    lower: {links[k]}\n"
                 f"    upper: {links[k + 1]}\n    in_place: {{lower_frame: {m(frames[k])}, "
                 f"upper_frame: {m(frames[k + 1])}, joint: {m(frames[k])}}}\n")
    return text + "drive: {q1: 25deg, q2: -40deg, s3: 0.7}\n"


@pytest.mark.parametrize("kind", ["dh", "markers", "in_place"])
def test_one_chain_three_definitions_same_pose(tmp_path, kind):
    text = {"dh": DH_MODEL, "markers": MARKER_MODEL, "in_place": in_place_model()}[kind]
    links = pose_links(write(tmp_path, f"{kind}.yaml", text))
    for name, want in expected_chain().items():
        np.testing.assert_allclose(links[name], want, atol=1e-12, err_msg=name)


def test_json_model_equals_its_yaml(tmp_path):
    import yaml

    data = yaml.safe_load(MARKER_MODEL)
    yaml_links = pose_links(write(tmp_path, "m.yaml", MARKER_MODEL))
    json_links = pose_links(write(tmp_path, "m.json", json.dumps(data, indent=2)))
    for name in yaml_links:
        np.testing.assert_array_equal(json_links[name], yaml_links[name])


# --- transform spellings ---------------------------------------------------------------------

SPELLINGS = """linkc: 1
name: Spellings
parameters: {k: 2}
pairs:
  - {type: fixed, lower: {link: Workbench, marker: {origin: [1, 2, 3], z: [1, 1, 0]}},
     upper: {link: A}}
  - {type: fixed, lower: {link: A, marker: {origin: [0, k, 0], z: [0, 0, -2]}}, upper: {link: B}}
  - {type: fixed, lower: {link: B, marker: {rotate: {axis: [1, 1, 1], angle: 120deg},
     translate: [1, 0, 0]}}, upper: {link: C}}
  - {type: fixed, lower: {link: C, marker: [{translate: [1, 0, 0]},
     {rotate: {axis: z, angle: 90deg}}, {translate: [1, 0, 0]}]},
     upper: {link: D, marker: {rotate: {axis: y, angle: 0.5}}}}
"""


def test_every_transform_spelling_against_numpy(tmp_path):
    links = pose_links(write(tmp_path, "t.yaml", SPELLINGS))
    a = origin_z([1, 2, 3], [1, 1, 0])
    b = a @ origin_z([0, 2, 0], [0, 0, -2])
    c = b @ trans(1, 0, 0) @ rot_about([1, 1, 1], R(120))  # rotation, then translation
    d = c @ trans(1, 0, 0) @ rot("z", math.pi / 2) @ trans(1, 0, 0) @ np.linalg.inv(rot("y", 0.5))
    for name, want in {"A": a, "B": b, "C": c, "D": d}.items():
        np.testing.assert_allclose(links[name], want, atol=1e-12, err_msg=name)


# --- derived and implicit parameters ---------------------------------------------------------

IMPLICIT = """linkc: 1
name: ImpArm
parameters: {l: 10, k: 3}
derived:
  m: 2*k
  n: m + l/5
implicit:
  - variables: [s]
    equations: ["s^3 + s = l"]
  - variables: [u]
    equations: ["u*cos(q1) = 1"]
pairs:
  - {type: revolute, variables: [q1], lower: {link: Workbench}, upper: {link: A}}
  - {type: prismatic, variables: [p], lower: {link: A, marker: {translate: [2, n, 0]}},
     upper: {link: B}}
drive: {q1: 30deg, p: 1}
expect: {mobility: 2, loops: 0, driving_variables: [q1, p]}
"""


def test_derived_and_implicit_parameters(tmp_path):
    path = write(tmp_path, "imp.yaml", IMPLICIT)
    assert run_cli(["check", path]).exit_code == 0
    result = run_cli(["pose", path, "--json", "--set", "q1=60deg"])
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["variables"]["s"] == pytest.approx(2.0, abs=1e-12)  # 2^3 + 2 = 10
    assert out["variables"]["u"] == pytest.approx(2.0, abs=1e-12)  # 1/cos(60deg)
    want = rot("z", R(60)) @ trans(2, 2 * 3 + 10 / 5, 0) @ trans(0, 0, 1)
    np.testing.assert_allclose(np.array(out["links"]["B"]), want, atol=1e-12)


def test_expected_value_of_a_driver_blames_drive_not_the_mode(tmp_path):
    path = write(tmp_path, "e.yaml", IMPLICIT.replace(
        "expect: {mobility: 2, loops: 0, driving_variables: [q1, p]}",
        "expect: {variables: {q1: 30deg, p: 2}}"))
    result = run_cli(["check", path])
    assert result.exit_code == 1
    assert f"{path}:17:33: error: expected p = 2, the assembled drive: pose has 1" in result.stderr
    assert "it is a driving variable and takes its drive: value" in result.stderr
    assert "another mode" not in result.stderr


# --- attachments ------------------------------------------------------------------------------

FINGER = """linkc: 1
name: Finger
placement: {rotate: {axis: x, angle: 90deg}}
parameters: {len: 2, bend: 10deg}
pairs:
  - {type: revolute, variables: [k1], lower: {link: Workbench}, upper: {link: Pha}}
  - type: revolute
    variables: [k2]
    lower: {link: Pha, marker: {translate: [len, 0, 0]}}
    upper: {link: Phb}
drive: {k1: bend, k2: 20deg}
"""

HAND = """linkc: 1
name: Hand
parameters: {w: 3, len: 1.5}
pairs:
  - {type: revolute, variables: [wrist], lower: {link: Workbench}, upper: {link: Palm}}
attach:
  - model: finger.yaml
    as: f1
    base_link: Palm
    placement: {translate: [0, 0, w]}
    common: [len]
  - model: finger.yaml
    as: f2
    base_link: Palm
    placement: {translate: [0, w, 0]}
    absolute: true
    parameters: {len: 2*w}
drive: {wrist: 30deg}
"""

ARM = """linkc: 1
name: Arm
pairs:
  - {type: prismatic, variables: [lift], lower: {link: Workbench}, upper: {link: Post}}
attach:
  - {model: hand.yaml, as: h, base_link: Post, common: [wrist]}
drive: {lift: 0.5}
"""


def finger_poses(base: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    pha = base @ rot("z", R(10))
    return pha, pha @ trans(length, 0, 0) @ rot("z", R(20))


def test_attachments_placed_renamed_shared_and_nested(tmp_path):
    write(tmp_path, "finger.yaml", FINGER)
    write(tmp_path, "hand.yaml", HAND)
    result = run_cli(["pose", write(tmp_path, "arm.yaml", ARM), "--json",
                      "--set", "wrist=50deg"])
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert sorted(out["variables"]) == ["h.f1.k1", "h.f1.k2", "h.f2.k1", "h.f2.k2", "lift",
                                        "wrist"]
    links = {k: np.array(v) for k, v in out["links"].items()}
    palm = trans(0, 0, 0.5) @ rot("z", R(50))
    np.testing.assert_allclose(links["h.Palm"], palm, atol=1e-12)
    # f1: on top of the finger's own placement; the common len is the hand's 1.5
    for got, want in zip((links["h.f1.Pha"], links["h.f1.Phb"]),
                         finger_poses(palm @ trans(0, 0, 3) @ rot("x", R(90)), 1.5), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)
    # f2: absolute placement (the finger's own dropped), its len overridden to 2*w
    for got, want in zip((links["h.f2.Pha"], links["h.f2.Phb"]),
                         finger_poses(palm @ trans(0, 3, 0), 6.0), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_error_in_a_nested_attachment_is_located_in_its_file(tmp_path):
    write(tmp_path, "finger.yaml", FINGER.replace("[len, 0, 0]", "[lenn, 0, 0]"))
    write(tmp_path, "hand.yaml", HAND)
    arm = write(tmp_path, "arm.yaml", ARM)
    for fmt in ("json", "github"):
        result = run_cli(["check", tmp_path, "--format", fmt])
        assert result.exit_code == 1
    result = run_cli(["check", arm, "--format", "json"])
    diags = json.loads(result.stdout)["files"][0]["diagnostics"]
    assert [(d["file"], d["line"], d["column"]) for d in diags] == [
        (str(tmp_path / "finger.yaml"), 9, 45)]
    assert "undefined name 'lenn'" in diags[0]["message"]
    result = run_cli(["pose", arm])
    assert result.exit_code == 1
    assert result.stderr.startswith(f"{tmp_path / 'finger.yaml'}:9:45: error: undefined name")


# --- --placement -------------------------------------------------------------------------------


def test_placement_option_takes_a_list_of_steps(tmp_path):
    path = write(tmp_path, "finger.yaml", FINGER)
    spec = "[{translate: [0, 5, 0]}, {rotate: {axis: z, angle: 90deg}}]"
    links = pose_links(path, "--placement", spec)
    np.testing.assert_allclose(links["Workbench"], trans(0, 5, 0) @ rot("z", math.pi / 2),
                               atol=1e-12)
    links = pose_links(path, "--placement", spec, "--relative-placement")
    np.testing.assert_allclose(
        links["Workbench"], trans(0, 5, 0) @ rot("z", math.pi / 2) @ rot("x", math.pi / 2),
        atol=1e-12)


@pytest.mark.parametrize(("spec", "message"), [
    ("{matrix: [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
     "<--placement>:1:1: error: --placement is not a rigid transform"),
    ("{matrix: [[len,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
     "<--placement>:1:1: error: --placement is not a rigid transform"),
    ("", "<--placement>:1:1: error: the value is empty (expected a transform"),
    ("translate", "<--placement>:1:1: error: --placement is not a transform: expected a "
     "transform: a mapping"),
    ("{translate: [0, 5]}", "<--placement>:1:13: error: --placement is not a transform: "
     "expected a list of 3"),
])
def test_bad_placement_option_is_a_usage_error_of_the_option(tmp_path, spec, message):
    path = write(tmp_path, "finger.yaml", FINGER)
    out = tmp_path / "out.json"
    result = run_cli(["compile", path, "--placement", spec, "-o", out])
    assert result.exit_code == 2
    assert result.stderr.startswith(message)
    assert "model file" not in result.stderr and "finger.yaml" not in result.stderr
    assert not out.exists()


# --- malformed files ---------------------------------------------------------------------------

BASE = """linkc: 1
name: M
parameters: {l: 2}
pairs:
  - {type: revolute, variables: [q1], lower: {link: Workbench}, upper: {link: L1}}
  - {type: revolute, variables: [q2], lower: {link: L1, marker: {translate: [l, 0, 0]}},
     upper: {link: L2}}
drive: {q1: 10deg}
"""


@pytest.mark.parametrize(("old", "new", "where", "message"), [
    ("[l, 0, 0]", "[2mm, 0, 0]", "6:79", "unknown unit 'mm' after 2: the only units are deg "
     "and rad (lengths are in the model's units: {length: ..}); for a product write 2*mm"),
    ("10deg", "30degrees", "8:15", "unknown unit 'degrees' after 30"),
    ("10deg", "\"10\u00b0\"", "8:16", "unexpected character '\u00b0' (write angles as 30deg)"),
])
def test_unit_mistakes_are_named(tmp_path, old, new, where, message):
    path = write(tmp_path, "m.yaml", BASE.replace(old, new))
    result = run_cli(["check", path])
    assert result.exit_code == 1
    assert f"{path}:{where}: error: {message}" in result.stderr


def test_empty_json_model_says_it_is_empty(tmp_path):
    for text in ("", "  \n"):
        path = write(tmp_path, "m.json", text)
        result = run_cli(["check", path])
        assert result.exit_code == 1
        assert f"{path}:1:1: error: the file is empty (expected a model mapping)" in result.stderr


def test_check_reports_every_problem_of_every_file(tmp_path):
    write(tmp_path, "a.yaml", BASE.replace("{link: L1}}", "{link: L1}, nmae: J1}", 1)
          .replace("revolute, variables: [q2]", "revolut, variables: [q2]"))
    write(tmp_path, "b.yaml", BASE.replace("[l, 0, 0]", "[lx, 0, 0]")
          .replace("q1: 10deg", "q1: 10deg, q7: 3"))
    write(tmp_path, "ok.yaml", BASE)
    result = run_cli(["check", tmp_path, "--format", "json"])
    assert result.exit_code == 1
    out = json.loads(result.stdout)
    got = {Path(f["path"]).name: [(d["line"], d["column"], d["message"].split(";")[0])
                                   for d in f["diagnostics"]] for f in out["files"]}
    assert got == {
        "a.yaml": [(5, 84, "unknown key 'nmae'"),
                   (6, 12, "'type' must be one of rotational, translational, universal, planar, "
                    "cylindrical, spherical, fixed, revolute or prismatic")],
        "b.yaml": [(6, 78, "undefined name 'lx' in joint markers (only parameters and derived "
                    "names)"), (8, 20, "drive: 'q7' is not a joint variable")],
        "ok.yaml": []}
    assert out["summary"] == {"errors": 4, "files": 3, "invalid": 2, "warnings": 0}
    github = run_cli(["check", tmp_path, "--format", "github"])
    assert github.exit_code == 1
    assert sum(line.startswith("::error file=") for line in github.stdout.splitlines()) == 4
    assert run_cli(["check", tmp_path / "ok.yaml", "--format", "github"]).exit_code == 0


def test_check_warns_about_a_drive_outside_its_limits(tmp_path):
    path = write(tmp_path, "lim.yaml", """linkc: 1
name: Limited
pairs:
  - {type: revolute, variables: [q], lower: Workbench, upper: A, limits: {q: [0, 10deg]}}
drive: {q: 90deg}
""")
    result = run_cli(["check", path, "--format", "json"])
    assert result.exit_code == 0  # a warning, not an error
    out = json.loads(result.stdout)
    [diag] = out["files"][0]["diagnostics"]
    assert (diag["line"], diag["column"], diag["severity"]) == (4, 5, "warning")
    assert diag["message"] == ("q = 1.5708 is outside its limits [0, 0.174533] "
                               "(pair 'RotationalJoint-1')")
    assert out["summary"]["warnings"] == 1


def test_overflowing_marker_is_a_located_error(tmp_path):
    path = write(tmp_path, "big.yaml", """linkc: 1
name: Big
parameters: {L: 1e300}
pairs:
  - {type: revolute, variables: [q], lower: Workbench, upper: A}
  - {type: revolute, variables: [r], lower: {link: A, marker: {translate: [L*L, 0, 0]}},
     upper: B}
""")
    out = tmp_path / "out.json"
    result = run_cli(["compile", path, "-o", out])
    assert result.exit_code == 1
    assert result.stderr == (
        f"{path}:6:5: error: a joint marker or offset of pair 'RotationalJoint-2' has no finite "
        "value at these parameter values: it is not finite (it overflows the floating-point "
        "range)\n")
    assert not out.exists()


def test_misspelt_link_gets_a_did_you_mean(tmp_path):
    path = write(tmp_path, "typo.yaml", """linkc: 1
name: Typo
pairs:
  - {type: revolute, variables: [q], lower: Workbench, upper: Link1}
  - {type: revolute, variables: [r], lower: Lnik1, upper: Link2}
""")
    result = run_cli(["check", path])
    assert result.exit_code == 1
    assert (f"{path}:5:5: error: link(s) 'Lnik1', 'Link2' not connected to the ground link "
            "'Ground'; did you mean 'Link1' for 'Lnik1'?\n") in result.stderr


@pytest.mark.parametrize("theta", ["2*q1", "sin(q1)", "-q1"])
def test_dh_theta_must_be_the_variable_plus_an_offset(tmp_path, theta):
    path = write(tmp_path, "dh.yaml", f"""linkc: 1
name: DhOffset
pairs:
  - {{type: revolute, variables: [q1], lower: Workbench, upper: A,
     dh: {{a: 1, d: 0, alpha: 0, theta: "{theta}"}}}}
""")
    result = run_cli(["check", path])
    assert result.exit_code == 1
    assert (f"{path}:5:41: error: dh theta of a rotational pair must be its joint variable plus "
            f"a constant offset (q1 + offset), not {theta}\n") in result.stderr


def test_dh_theta_with_an_offset(tmp_path):
    path = write(tmp_path, "dh.yaml", """linkc: 1
name: DhOffset
pairs:
  - {type: revolute, variables: [q1], lower: Workbench, upper: A,
     dh: {a: 1, d: 0.5, alpha: 30deg, theta: q1 + 10deg}}
drive: {q1: 20deg}
""")
    links = pose_links(path)
    np.testing.assert_allclose(links["A"], dh(1, 0.5, R(30), R(30)), atol=1e-12)


def test_folder_check_reports_a_model_without_its_version_line(tmp_path):
    write(tmp_path, "ok.yaml", BASE)
    forgot = write(tmp_path, "forgot.yaml", BASE.replace("linkc: 1\n", ""))
    write(tmp_path, "ci.yaml", "on: push\njobs: {}\n")  # not a model: skipped
    result = run_cli(["check", tmp_path])
    assert result.exit_code == 1
    assert result.stderr == (f"{forgot}:1:1: error: not a linkc model: no top-level "
                             "'linkc: 1' key\n")
    assert result.stdout.strip() == "2 files checked, 1 with errors"


def test_check_refuses_geometry_that_the_exporters_refuse(tmp_path):
    path = write(tmp_path, "g.yaml", BASE + """geometry:
  L1: [{sphere: {radius: -1}}, {box: {size: [l - 3, 1, 1]}}]
  L2: [{cylinder: {radius: l, height: 1}, scale: 0}]
""")
    result = run_cli(["check", path])
    assert result.exit_code == 1
    assert result.stderr == (
        f"{path}:10:8: error: sphere radius must be positive, got -1\n"
        f"{path}:10:32: error: box size must be positive, got [-1.0, 1.0, 1.0]\n"
        f"{path}:11:8: error: scale factors must not be zero\n")
    gltf = tmp_path / "g.glb"
    assert run_cli(["pose", path, "--gltf", gltf]).exit_code == 1
    assert not gltf.exists()

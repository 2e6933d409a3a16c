"""Format v1 pydantic models: every key accepted, every wrong value located exactly."""

from __future__ import annotations

import json

import pytest

from linkc.errors import LinkcError, SchemaError
from linkc.schema import Document, validate_document
from linkc.source import load_text

FULL = """\
linkc: 1
name: Full
units: {length: cm}
ground: G
workbench: W
placement:
  - {rotate: {axis: z, angle: phi}, translate: [1, 0, 0]}
  - {origin: [2, 0, 0], z: [1, 1, 0]}
  - {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}
parameters: {phi: 0deg, l1: 5, l2: 10.5}
derived: {half: l1/2}
implicit:
  - variables: [beta]
    equations: ["sin(beta) + cos(phi) = 0.5"]
freeze: [s1]
pairs:
  - type: revolute
    name: A
    variables: [q1]
    lower: W
    upper: {link: L1, marker: {rotate: {axis: [0, 0, 1], angle: 30deg}}}
    limits: {q1: [-pi, pi]}
    pose: {q1: 0.1}
    locking: true
    enforce_dof: {rotation: 1, translation: 0}
  - type: prismatic
    variables: [s1]
    lower: L1
    upper: L2
    dh: {a: l1, alpha: 0, theta: 0}
  - type: cylindrical
    variables: [c1, c2]
    lower: L2
    upper: L3
    in_place: {lower_frame: {translate: [0, 0, 0]}, upper_frame: {translate: [1, 0, 0]},
               joint: {translate: [half, 0, 0]}}
    loop_variables: [q1]
  - {type: universal, variables: [u1, u2], lower: L3, upper: L4}
  - {type: planar, variables: [x, y, t], lower: L4, upper: L5}
  - {type: spherical, variables: [s_a, s_b, s_c], lower: L5, upper: L6}
  - {type: fixed, lower: L6, upper: L7}
  - {type: rotational, variables: [r1], lower: L7, upper: L8, dh: {d: 1, theta: r1 + pi/2}}
  - {type: translational, variables: [d1], lower: L8, upper: L9}
drive: {q1: 45deg}
geometry:
  L1:
    - link_shape: {length: l1, r1: 1, r2: 1, width: 0.1}
      color: yellow
      opacity: 0.5
      transform: {translate: [0, 0, 1]}
      scale: 2
    - {box: {size: [1, 2, 3]}, color: "#ff8000", scale: [1, 1, 2]}
    - {cylinder: {radius: 1, height: 2}, color: [0.5, 0.5, 1]}
    - {sphere: {radius: half}}
    - {polygon: {points: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}}
    - {polyline: {points: [[0, 0, 0], [1, 0, 0]]}}
    - {mesh: meshes/part.stl}
    - {marker: {size: 2}}
motions:
  crank:
    keyframes: [{q1: 0deg}, {q1: 180deg}, {q1: 360deg}]
    resolution: [10, 20]
    trace: [{link: L1, point: [0, 5, 0]}]
    cycle_time: 2
  short: {keyframes: [{q1: 0}, {q1: 1}], resolution: 5}
attach:
  - model: piston.yaml
    as: piston1
    base_link: W
    placement: {translate: [0, 0, 1]}
    absolute: false
    common: [phi]
    parameters: {l1: 3}
expect: {mobility: 1, loops: 0, driving_variables: [q1]}
"""


def doc(text: str) -> Document:
    return validate_document(load_text(text, "m.yaml"))


def errors(text: str) -> list[tuple[int, int, str]]:
    with pytest.raises(SchemaError) as info:
        doc(text)
    return [(d.location.line, d.location.column, d.message) for d in info.value.diagnostics]


def replace(old: str, new: str) -> str:
    assert FULL.count(old) == 1, old
    return FULL.replace(old, new)


def test_full_example_accepts_every_key() -> None:
    d = doc(FULL)
    assert d.name == "Full" and d.units.length == "cm" and (d.ground, d.workbench) == ("G", "W")
    assert len(d.placement) == 3 and d.placement[1].z == [1, 1, 0]
    assert d.parameters == {"phi": "0deg", "l1": 5, "l2": 10.5}
    assert d.implicit[0].variables == ["beta"] and d.freeze == ["s1"]
    assert [p.type for p in d.pairs] == [
        "revolute", "prismatic", "cylindrical", "universal", "planar", "spherical", "fixed",
        "rotational", "translational",
    ]
    first = d.pairs[0]
    assert first.name == "A" and first.limits == {"q1": ["-pi", "pi"]} and first.locking
    assert (first.enforce_dof.rotation, first.enforce_dof.translation) == (1, 0)
    assert d.pairs[1].dh.a == "l1" and d.pairs[1].dh.d is None
    assert d.pairs[2].in_place.joint.translate == ["half", 0, 0]
    assert [g.primitive for g in d.geometry["L1"]] == [
        "link_shape", "box", "cylinder", "sphere", "polygon", "polyline", "mesh", "marker"
    ]
    assert d.motions["crank"].resolution == [10, 20] and d.motions["short"].resolution == 5
    assert d.attach[0].as_ == "piston1" and d.attach[0].parameters == {"l1": 3}
    assert d.expect.mobility == 1 and d.expect.driving_variables == ["q1"]


def test_defaults() -> None:
    d = doc("linkc: 1\nname: M\n")
    assert (d.ground, d.workbench, d.units.length) == ("Ground", "Workbench", "mm")
    assert d.pairs == [] and d.placement is None and d.expect is None


def test_json_input_same_schema() -> None:
    data = {"linkc": 1, "name": "J", "pairs": [
        {"type": "rotational", "variables": ["q"], "lower": "Workbench", "upper": "a"}]}
    d = validate_document(load_text(json.dumps(data), "m.json"))
    assert d.pairs[0].upper == "a"
    bad = '{\n  "linkc": 1,\n  "name": "J",\n  "pairs": [{"type": "hinge"}]\n}\n'
    with pytest.raises(SchemaError) as info:
        validate_document(load_text(bad, "m.json"))
    found = [(d.location.line, d.location.column, d.message) for d in info.value.diagnostics]
    assert found[:2] == [(4, 13, "missing required key 'lower'"),
                         (4, 13, "missing required key 'upper'")]
    assert found[2][:2] == (4, 23) and found[2][2].startswith("'type' must be one of rotational")


@pytest.mark.parametrize(
    ("old", "new", "line", "column", "message"),
    [
        ("linkc: 1", "linkc: 2", 1, 8, "'linkc' must be 1 (the format version)"),
        ("name: Full", "name: [x]", 2, 7, "expected a name (a string)"),
        ("{length: cm}", "{length: km}", 3, 17, "'length' must be one of mm, cm, m, in or ft"),
        ("ground: G", "ground: 'a b'", 4, 10, "'a b' is not a valid name"),
        ("workbench: W", "workbench: 3", 5, 12, "expected a name (a string)"),
        ("axis: z, angle: phi", "axis: w, angle: phi", 7, 21,
         "'axis' must be one of x, y, z or a vector [x, y, z]"),
        ("phi}, translate: [1, 0, 0]}", "phi}, translate: [1, 0]}", 7, 48,
         "expected a list of 3 numbers or expressions"),
        ("{origin: [2, 0, 0], z: [1, 1, 0]}", "{origin: [2, 0, 0]}", 8, 5,
         "a transform takes translate and/or rotate, or origin with z, or matrix"),
        ("[0, 0, 0, 1]]}", "[0, 0, 1]]}", 9, 14, "expected a 4x4 matrix"),
        ("l2: 10.5", "l2: true", 10, 36, "expected a number or an expression string"),
        ("{half: l1/2}", "{__x: l1/2}", 11, 11, "'__x' is not a valid name"),
        ("variables: [beta]", "variables: []", 13, 16, "expected at least 1 items"),
        ("freeze: [s1]", "freeze: s1", 15, 9, "expected a list"),
        ("type: revolute", "type: hinge", 17, 11, "'type' must be one of rotational"),
        ("    name: A\n", "    nam: A\n", 18, 5, "unknown key 'nam'; did you mean 'name'?"),
        ("variables: [q1]\n    lower: W", "variables: q1\n    lower: W", 19, 16, "expected a list"),
        ("lower: W\n    upper: {", "lower: 7\n    upper: {", 20, 12,
         "expected a link name or a mapping {link: name, marker: transform}"),
        ("limits: {q1: [-pi, pi]}", "limits: {q1: [-pi]}", 22, 18,
         "expected a list [min, max] of 2 numbers or expressions"),
        ("pose: {q1: 0.1}", "pose: {q1: [1]}", 23, 16, "expected a number or an expression"),
        ("locking: true", "locking: 1", 24, 14, "expected true or false"),
        ("rotation: 1, translation: 0", "rotation: 4, translation: 0", 25, 29, "must be <= 3"),
        ("dh: {a: l1, alpha: 0, theta: 0}", "dh: {a: l1, alpa: 0, theta: 0}", 30, 17,
         "unknown key 'alpa'; did you mean 'alpha'?"),
        ("joint: {translate: [half, 0, 0]}}", "joint: 5}", 36, 23,
         "expected a transform: a mapping such as {translate: [x, y, z]}, or a list of them"),
        ("loop_variables: [q1]", "loop_variables: [1]", 37, 22, "expected a name (a string)"),
        ("upper: L7}", "upper: L7, extra: 1}", 41, 41, "unknown key 'extra'"),
        ("color: yellow", "color: yelow", 48, 14, "unknown colour 'yelow'; did you mean 'yellow'?"),
        ("opacity: 0.5", "opacity: 1.5", 49, 16, "must be <= 1"),
        ("scale: 2\n", "scale: true\n", 51, 14, "expected a number or an expression"),
        ("{box: {size: [1, 2, 3]}, color", "{box: {size: [1, 2, 3]}, sphere: {radius: 1}, color",
         52, 7, "a geometry item needs exactly one of link_shape"),
        ("{cylinder: {radius: 1, height: 2}", "{cylinder: {radius: 1}", 53, 18,
         "missing required key 'height'"),
        ("color: [0.5, 0.5, 1]", "color: [0.5, 2, 1]", 53, 55, "must be <= 1"),
        ("[0, 1, 0]]}}", "[0, 1]]}}", 55, 49, "expected a list of 3 numbers or expressions"),
        ("{polyline: {points: [[0, 0, 0], [1, 0, 0]]}}", "{polyline: {points: [[0, 0, 0]]}}",
         56, 27, "expected at least 2 items"),
        ("{mesh: meshes/part.stl}", "{mesh: [a]}", 57, 14, "expected a string"),
        ("{marker: {size: 2}}", "{marker: {size: 2, color: red}}", 58, 26, "unknown key 'color'"),
        ("[{q1: 0deg}, {q1: 180deg}, {q1: 360deg}]", "[{q1: 0deg}]", 61, 16,
         "expected at least 2 items"),
        ("resolution: [10, 20]", "resolution: [10, 0]", 62, 22, "must be >= 1"),
        ("point: [0, 5, 0]}", "point: [0, 5, 0], pt: 1}", 63, 42, "unknown key 'pt'"),
        ("cycle_time: 2", "cycle_time: false", 64, 17, "expected a number or an expression"),
        ("model: piston.yaml", "model: 3", 67, 12, "expected a string"),
        ("as: piston1", "as: 'piston 1'", 68, 10, "'piston 1' is not a valid name"),
        ("absolute: false", "absolute: 'no'", 71, 16, "expected true or false"),
        ("common: [phi]", "common: phi", 72, 13, "expected a list"),
        ("parameters: {l1: 3}", "parameters: [l1]", 73, 17, "expected a mapping"),
        ("{mobility: 1,", "{mobility: one,", 74, 20, "expected an integer"),
        ("loops: 0,", "loops: -1,", 74, 30, "must be >= 0"),
    ],
)
def test_wrong_value_is_located(old: str, new: str, line: int, column: int, message: str) -> None:
    found = errors(replace(old, new))
    assert found[0][:2] == (line, column), found
    assert found[0][2].startswith(message), found


def test_unknown_top_level_key_with_suggestion() -> None:
    assert errors(FULL.replace("drive:", "driev:")) == [
        (44, 1, "unknown key 'driev'; did you mean 'drive'?")
    ]


def test_unknown_key_without_close_match_lists_allowed_keys() -> None:
    (found,) = errors("linkc: 1\nname: M\nzzzz: 1\n")
    assert found[:2] == (3, 1)
    assert "allowed: actuated, attach, derived, drive" in found[2]


def test_misspelled_required_key_gives_both_errors() -> None:
    assert errors(replace('equations: ["sin', 'equation: ["sin')) == [
        (13, 5, "missing required key 'equations'"),
        (14, 5, "unknown key 'equation'; did you mean 'equations'?"),
    ]
    assert errors(replace("{link: L1, marker:", "{lnk: L1, marker:")) == [
        (21, 12, "missing required key 'link'"),
        (21, 13, "unknown key 'lnk'; did you mean 'link'?"),
    ]


def test_all_errors_reported_in_file_order() -> None:
    text = "linkc: 1\nname: M\nparameters: {a: true}\npairs:\n  - {type: x, lower: a}\n"
    assert errors(text) == [
        (3, 17, "expected a number or an expression string"),
        (5, 5, "missing required key 'upper'"),
        (5, 12, "'type' must be one of rotational, translational, universal, planar, "
                "cylindrical, spherical, fixed, revolute or prismatic"),
    ]


def test_missing_required_top_level_keys() -> None:
    assert errors("units: {length: m}\n") == [
        (1, 1, "missing required key 'linkc'"),
        (1, 1, "missing required key 'name'"),
    ]


def test_strict_types_do_not_coerce() -> None:
    assert errors("linkc: '1'\nname: M\n") == [(1, 9, "'linkc' must be 1 (the format version)")]
    assert errors("linkc: 1\nname: M\nexpect: {mobility: 1.5}\n")[0][:2] == (3, 20)


def test_errors_are_linkc_errors() -> None:
    with pytest.raises(LinkcError):
        doc("linkc: 1\nname: M\npairs: 5\n")

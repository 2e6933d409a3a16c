"""The resolver: markers, DH and in-place conversion, defaults, and every semantic check."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy

from linkc.compiler import transforms
from linkc.compiler.load import resolve_source
from linkc.errors import SemanticError
from linkc.expr import symbol
from linkc.source import load_text

HEAD = "linkc: 1\nname: T\n"


def model(text: str, base_dir: Path | None = None):
    source = load_text(HEAD + text, "m.yaml")
    return resolve_source(source, base_dir=base_dir)


def problems(text: str, base_dir: Path | None = None) -> list[tuple[int, int, str]]:
    with pytest.raises(SemanticError) as info:
        model(text, base_dir)
    return [(d.location.line, d.location.column, d.message) for d in info.value.diagnostics]


def test_from_origin_z_reproduces_manual_example() -> None:
    r2 = sympy.sqrt(2) / 2
    assert transforms.from_origin_z([2, 0, 0], [1, 1, 0]) == sympy.Matrix(
        [[-r2, 0, r2, 2], [r2, 0, r2, 0], [0, 1, 0, 0], [0, 0, 0, 1]]
    )
    assert transforms.from_origin_z([0, 0, 5], [0, 0, -1]) == sympy.Matrix(
        [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 5], [0, 0, 0, 1]]
    )


def test_rotation_then_translation_in_one_mapping() -> None:
    m = model("parameters: {a: 2}\n"
              "placement: {rotate: {axis: z, angle: 90deg}, translate: [a, 0, 0]}\n"
              "pairs: [{type: fixed, lower: Workbench, upper: b}]\n")
    assert m.placement == sympy.Matrix([[0, -1, 0, symbol("a")], [1, 0, 0, 0], [0, 0, 1, 0],
                                        [0, 0, 0, 1]])


def test_list_of_transforms_composes_left_to_right() -> None:
    m = model("placement: [{translate: [1, 0, 0]}, {rotate: {axis: [0, 0, 2], angle: pi/2}},"
              " {translate: [1, 0, 0]}]\npairs: [{type: fixed, lower: Workbench, upper: b}]\n")
    assert m.placement == sympy.Matrix([[0, -1, 0, 1], [1, 0, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]])


def test_out_of_place_pair_markers_and_defaults() -> None:
    m = model("parameters: {l1: 5}\npairs:\n"
              "  - {type: revolute, variables: [q1], lower: Workbench,"
              " upper: {link: a, marker: {translate: [0, 0, l1]}}}\n"
              "  - {type: prismatic, variables: [s], lower: a, upper: b,"
              " limits: {s: [0, l1]}, pose: {s: 1}, loop_variables: [q1],"
              " enforce_dof: {rotation: 0, translation: 1}, locking: true}\n"
              "drive: {q1: 30deg}\nfreeze: [s]\nexpect: {mobility: 2}\n")
    first, second = m.pairs
    assert (first.name, first.type, first.lower, first.upper) == (
        "RotationalJoint-1", "rotational", "Workbench", "a")
    assert first.lower_marker == sympy.eye(4)
    assert first.upper_marker == transforms.translation([0, 0, symbol("l1")])
    assert second.name == "TranslationalJoint-2" and second.type == "translational"
    assert second.limits == {"s": (0, symbol("l1"))} and second.pose == {"s": 1}
    assert second.loop_variables == ("q1",) and second.locking
    assert second.enforce_dof == (0, 1)
    assert m.drive == {"q1": sympy.pi / 6} and m.freeze == ("s",)
    assert m.expect.mobility == 2 and m.expect.locations["mobility"].line == 9
    assert m.locations["pairs.1"].line == 6 and m.locations["drive.q1"].line == 7
    assert m.locations["variables.s"].line == 6
    assert second.locations["loop_variables"].line == 6
    assert (m.ground, m.workbench, m.length_unit, m.path) == ("Ground", "Workbench", "mm", "m.yaml")


def test_in_place_markers_are_converted() -> None:
    m = model("pairs:\n  - type: rotational\n    variables: [q1]\n    lower: Workbench\n"
              "    upper: link2\n    in_place:\n      lower_frame: {translate: [0, 0, 0]}\n"
              "      upper_frame: {origin: [0, 0, 6.2], z: [0, 0, -1]}\n"
              "      joint: {translate: [0, 0, 5]}\n")
    (pair,) = m.pairs
    assert pair.lower_marker == transforms.translation([0, 0, 5])
    # inv(upper_frame) * joint: the joint sits 1.2 below link2's LLRF, upside down
    expected = sympy.Matrix([[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 1.2], [0, 0, 0, 1]])
    assert (pair.upper_marker - expected).norm() < 1e-12


def test_dh_defaults_and_variable() -> None:
    m = model("pairs:\n  - {type: rotational, variables: [q1], lower: Workbench, upper: a,"
              " dh: {d: 6.2}}\n"
              "  - {type: translational, variables: [s], lower: a, upper: b,"
              " dh: {a: 1, alpha: 90deg}}\n"
              "  - {type: rotational, variables: [q2], lower: b, upper: c,"
              " dh: {theta: q2 + pi/2}}\n")
    one, two, three = (p.dh for p in m.pairs)
    assert (one.a, one.d, one.alpha, one.theta) == (0, sympy.Rational(31, 5), 0, symbol("q1"))
    assert (two.a, two.d, two.alpha, two.theta) == (1, symbol("s"), sympy.pi / 2, 0)
    assert three.theta == symbol("q2") + sympy.pi / 2
    assert m.pairs[0].lower_marker == sympy.eye(4)


def test_parameters_derived_implicit() -> None:
    m = model("parameters: {l1: 4, phi: 30deg}\nderived: {h: l1/2, g: 2*h}\n"
              "implicit: [{variables: [beta], equations: ['sin(beta) = q1 + h']}]\n"
              "pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a}]\n")
    assert m.parameters == {"l1": 4, "phi": sympy.pi / 6}
    assert m.derived == {"h": symbol("l1") / 2, "g": 2 * symbol("h")}
    assert m.implicit[0].variables == ("beta",)
    assert m.implicit[0].equations == (sympy.sin(symbol("beta")) - symbol("q1") - symbol("h"),)


PAIR = "pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a}]\n"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: Workbench}]\n",
         [(3, 70, "the two links of a pair must differ (both are 'Workbench')")]),
        ("pairs: [{type: universal, variables: [q1], lower: Workbench, upper: a}]\n",
         [(3, 38, "a universal pair takes 2 joint variables, got 1")]),
        ("pairs: [{type: fixed, variables: [q1], lower: Workbench, upper: a}]\n",
         [(3, 34, "a fixed pair takes 0 joint variables, got 1")]),
        ("pairs: [{type: spherical, lower: Workbench, upper: a}]\n",
         [(3, 16, "a spherical pair takes 3 joint variables, got 0")]),
        ("pairs:\n  - {type: rotational, variables: [q1], lower: Workbench, upper: a}\n"
         "  - {type: rotational, variables: [q1], lower: a, upper: b}\n",
         [(5, 36, "joint variable 'q1' is defined twice (first in pair 0)")]),
        ("parameters: {q1: 1}\n" + PAIR,
         [(4, 40, "joint variable 'q1' clashes with a parameter of that name")]),
        ("parameters: {h: 1}\nderived: {h: 2}\n" + PAIR,
         [(4, 11, "derived parameter 'h' is already a simple parameter")]),
        ("implicit: [{variables: [q1], equations: ['q1 = 0']}]\n" + PAIR,
         [(4, 40, "joint variable 'q1' clashes with an implicit variable")]),
        ("parameters: {sin: 1}\n" + PAIR,
         [(3, 19, "'sin' is a reserved name (a function or constant); rename the parameter")]),
        ("parameters: {a: 1, b: a}\n" + PAIR,
         [(3, 23, "parameter 'a' cannot be used in simple parameters (constants only; use "
                  "derived: for expressions of parameters)")]),
        ("derived: {h: 2*g, g: 1}\n" + PAIR,
         [(3, 16, "'g' is defined later in derived: (use only earlier derived names)")]),
        ("parameters: {length: 1}\nderived: {h: 2*lenght}\n" + PAIR,
         [(4, 16, "undefined name 'lenght' in derived parameters; did you mean 'length'?")]),
        ("derived: {h: 2*q1}\n" + PAIR,
         [(3, 16, "joint variable 'q1' cannot be used in derived parameters")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench,"
         " upper: {link: a, marker: {translate: [0, 0, 'q1 + 1']}}}]\n",
         [(3, 108, "joint variable 'q1' cannot be used in joint markers (only parameters "
                  "and derived names)")]),
        ("implicit: [{variables: [b], equations: ['b = q1 + zz']}]\n" + PAIR,
         [(3, 51, "undefined name 'zz' in implicit equations")]),
        ("parameters: {l: 1}\nderived: {h: l}\ndrive: {q1: h}\n" + PAIR,
         [(5, 13, "derived parameter 'h' cannot be used in drive values (only simple "
                  "parameters)")]),
        ("drive: {q2: 1}\n" + PAIR, [(3, 9, "drive: 'q2' is not a joint variable")]),
        ("freeze: [q1, x]\n" + PAIR, [(3, 14, "freeze: 'x' is not a joint variable")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a,"
         " limits: {q2: [0, 1]}}]\n", [(3, 82, "variable 'q2' is not a joint variable")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a,"
         " limits: {q1: [2, 1]}}]\n", [(3, 86, "limits of 'q1': min is larger than max")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a,"
         " pose: {q9: 1}}]\n", [(3, 80, "variable 'q9' is not a joint variable")]),
        ("pairs:\n  - {type: rotational, variables: [q1], lower: Workbench, upper: a}\n"
         "  - {type: rotational, variables: [q2], lower: a, upper: b, pose: {q1: 1}}\n",
         [(5, 68, "'q1' is not a variable of this pair (its variables: q2)")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a,"
         " loop_variables: [q1, qq, q1]}]\n",
         [(3, 94, "loop variable 'qq' is not a joint variable"),
          (3, 98, "loop variable 'q1' is listed twice")]),
        ("pairs: [{type: cylindrical, variables: [q1, s], lower: Workbench, upper: a,"
         " dh: {a: 1}}]\n", [(3, 77, "dh takes a rotational or translational pair, not "
                                      "cylindrical")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a,"
         " dh: {theta: 1}}]\n",
         [(3, 85, "dh theta of a rotational pair must contain its joint variable 'q1'")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a,"
         " dh: {d: q1}}]\n", [(3, 81, "joint variable 'q1' cannot be used in dh d "
                                       "(parameters and derived names)")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench,"
         " upper: {link: a, marker: {translate: [0, 0, 1]}}, dh: {a: 1}}]\n",
         [(3, 70, "with dh, 'upper' must be a plain link name (no marker)")]),
        ("pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a}]\n"
         "workbench: W\n", [(4, 1, "the workbench 'W' is used by no pair and no attachment")]),
        ("ground: X\nworkbench: X\n" + PAIR.replace("Workbench", "X"),
         [(4, 12, "ground and workbench must be different links (both 'X')")]),
        ("pairs:\n  - {type: rotational, variables: [q1], lower: Workbench, upper: a}\n"
         "  - {type: fixed, name: RotationalJoint-1, lower: a, upper: b}\n",
         [(5, 25, "pair name 'RotationalJoint-1' is used twice (first by pair 0)")]),
        (PAIR + "geometry:\n  b: [{sphere: {radius: 1}}]\n  a: [{sphere: {radius: r}}]\n",
         [(5, 3, "geometry for unknown link 'b'"),
          (6, 25, "undefined name 'r' in geometry (only parameters and derived names)")]),
        (PAIR + "motions:\n  m: {keyframes: [{q1: 0}, {q2: 1}], resolution: [1, 2],"
         " trace: [{link: zz, point: [0, 0, 0]}]}\n",
         [(5, 29, "keyframe variable 'q2' is not a joint variable"),
          (5, 50, "resolution lists 2 counts for 1 keyframe segment"),
          (5, 73, "trace of unknown link 'zz'")]),
        (PAIR + "expect: {driving_variables: [q1, q3]}\n",
         [(4, 34, "expected driving variable 'q3' is not a joint variable")]),
        ("placement: {origin: [0, 0, 0], z: [0, 0, 0]}\n" + PAIR,
         [(3, 35, "the z direction must not be the zero vector")]),
        ("placement: {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]}\n" + PAIR,
         [(3, 64, "the last row of a homogeneous matrix must be [0, 0, 0, 1]")]),
        ("derived: {h: '1 +* 2'}\n" + PAIR, None),
    ],
)
def test_semantic_checks(text: str, expected: list[tuple[int, int, str]] | None) -> None:
    found = problems(text)
    if expected is None:  # an expression syntax error: located on its line
        assert len(found) == 1 and found[0][0] == 3
    else:
        assert found == expected


def test_all_problems_reported_together() -> None:
    found = problems("drive: {zz: 1}\nfreeze: [yy]\n"
                     "pairs: [{type: rotational, variables: [q1, q2], lower: a, upper: a}]\n")
    assert found == [
        (3, 9, "drive: 'zz' is not a joint variable"),
        (4, 10, "freeze: 'yy' is not a joint variable"),
        (5, 1, "the workbench 'Workbench' is used by no pair and no attachment"),
        (5, 39, "a rotational pair takes 1 joint variable, got 2"),
        (5, 66, "the two links of a pair must differ (both are 'a')"),
    ]


def test_mesh_paths(tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "part.stl").write_text("solid x\nendsolid x\n")
    outside = tmp_path.parent / "outside.stl"
    outside.write_text("solid x\nendsolid x\n")
    ok = PAIR + "geometry:\n  a: [{mesh: meshes/part.stl}]\n"
    assert model(ok, tmp_path).pairs[0].upper == "a"
    found = problems(PAIR + "geometry:\n  a:\n    - {mesh: ../outside.stl}\n"
                     "    - {mesh: /etc/hostname}\n    - {mesh: meshes/none.stl}\n"
                     "    - {mesh: meshes/../../outside.stl}\n", tmp_path)
    assert [f[:2] for f in found] == [(6, 14), (7, 14), (8, 14), (9, 14)]
    assert found[0][2] == "mesh path '../outside.stl' leaves the model's folder"
    assert found[1][2] == "mesh paths must be relative to the model file"
    assert found[2][2].startswith("mesh file 'meshes/none.stl' does not exist")
    assert found[3][2] == "mesh path 'meshes/../../outside.stl' leaves the model's folder"


def test_workbench_used_by_attachment_only() -> None:
    models_dir = Path(__file__).resolve().parent.parent / "models"
    m = model("attach: [{model: piston.yaml, as: p1}]\n", models_dir)
    assert m.pairs[0].name == "p1.Base-0"  # the attachment is glued to the workbench
    assert problems("attach: [{model: piston.yaml, as: p1, base_link: other}]\n") == [
        (1, 1, "the workbench 'Workbench' is used by no pair and no attachment")]


def test_bundled_models_resolve() -> None:
    from linkc.compiler.load import load_model

    root = Path(__file__).resolve().parent.parent / "models"
    files = sorted(root.glob("*.yaml"))
    assert files, "no bundled models"
    for path in files:
        assert load_model(path).name

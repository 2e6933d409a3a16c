"""Composition (``attach:``): qualification, common names, placement, overrides, nesting,
located errors (missing file, cycle, missing common name, name clash), --name/--placement."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import sympy
from conftest import run_cli

import linkc
from linkc.errors import LinkcError
from linkc.expr import symbol

ARM = """linkc: 1
name: Arm
parameters: {l: 2, k: 1}
pairs:
  - type: rotational
    variables: [q]
    lower: Workbench
    upper: {link: Link, marker: {translate: [l, 0, 0]}}
drive: {q: 0}
geometry:
  Link: [{box: {size: [k, 1, 1]}}]
"""


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def host(folder: Path, body: str) -> Path:
    write(folder, "arm.yaml", ARM)
    return write(folder, "host.yaml", "linkc: 1\nname: Host\n" + body)


def error_of(path: Path) -> tuple[str, int, int, str]:
    with pytest.raises(LinkcError) as info:
        linkc.compile_linkage(linkc.load(path))
    d = info.value.diagnostics[0]
    return Path(d.location.file).name, d.location.line, d.location.column, d.message


TWO = """parameters: {l: 3, z0: 5}
attach:
  - model: arm.yaml
    as: a1
    common: [l]
  - model: arm.yaml
    as: a2
    placement: {translate: [0, 0, z0]}
    common: [l, q]
    parameters: {k: z0}
"""


def test_names_are_qualified_except_common_ones(tmp_path: Path) -> None:
    m = linkc.load(host(tmp_path, TWO))
    assert list(m.parameters) == ["a1.k", "l", "z0"]  # sorted by unqualified name
    assert m.derived == {"a2.k": symbol("z0")}  # an override using host names is derived
    assert [(p.name, p.variables, p.lower, p.upper, p.instance) for p in m.pairs] == [
        ("a1.Base-0", (), "Workbench", "a1.Workbench", "a1"),
        ("a1.RotationalJoint-1", ("a1.q",), "a1.Workbench", "a1.Link", "a1"),
        ("a2.Base-0", (), "Workbench", "a2.Workbench", "a2"),
        ("a2.RotationalJoint-1", ("q",), "a2.Workbench", "a2.Link", "a2"),
    ]
    # the common parameter l is the host's (3, not the arm's 2) in the marker
    assert m.pairs[1].lower_marker == sympy.eye(4)
    assert m.pairs[1].upper_marker[0, 3] == symbol("l")
    assert m.pairs[2].lower_marker[2, 3] == symbol("z0")
    lk = linkc.compile_linkage(m)
    assert lk.driving_variables == ("a1.q", "q") and lk.mobility == 2
    pose = linkc.solve_pose(lk, {"q": np.pi / 2, "a1.q": 0.0})
    t = pose.links[lk.link_index["a2.Link"]]
    # Rz(q) then the upper marker's inverse: Link origin at -l along the rotated x, z = z0
    np.testing.assert_allclose(t[:3, 3], [0.0, -3.0, 5.0], atol=1e-12)


def test_constant_override_and_absolute_placement(tmp_path: Path) -> None:
    write(tmp_path, "arm.yaml", ARM.replace("parameters: {l: 2, k: 1}",
                                            "parameters: {l: 2, k: 1}\n"
                                            "placement: {translate: [1, 0, 0]}"))
    path = write(tmp_path, "host.yaml", """linkc: 1
name: Host
attach:
  - model: arm.yaml
    as: rel
    placement: {translate: [0, 10, 0]}
    parameters: {k: 7}
  - model: arm.yaml
    as: abs
    absolute: true
    placement: {translate: [0, 10, 0]}
""")
    m = linkc.load(path)
    assert m.parameters["rel.k"] == 7 and m.parameters["abs.k"] == 1
    lk = linkc.compile_linkage(m)
    links = lk.link_transforms(lk.reference)
    np.testing.assert_allclose(links[lk.link_index["rel.Workbench"]][:3, 3], [1, 10, 0])
    np.testing.assert_allclose(links[lk.link_index["abs.Workbench"]][:3, 3], [0, 10, 0])


def test_nested_attachments_and_base_link(tmp_path: Path) -> None:
    write(tmp_path, "arm.yaml", ARM)
    write(tmp_path, "pair.yaml", """linkc: 1
name: Two
parameters: {l: 1}
attach:
  - model: arm.yaml
    as: first
    common: [l]
  - model: arm.yaml
    as: second
    base_link: first.Link
    common: [l]
""")
    path = write(tmp_path, "top.yaml", """linkc: 1
name: Top
attach:
  - {model: pair.yaml, as: left}
""")
    m = linkc.load(path)
    assert [p.name for p in m.pairs] == [
        "left.Base-0", "left.first.Base-0", "left.first.RotationalJoint-1", "left.second.Base-0",
        "left.second.RotationalJoint-1"]
    assert m.pairs[3].lower == "left.first.Link"
    assert m.pairs[3].instance == "left.second"
    assert [i.prefix for i in m.instances] == ["left", "left.first", "left.second"]
    assert list(m.parameters) == ["left.first.k", "left.second.k", "left.l"]
    lk = linkc.compile_linkage(m)
    assert lk.driving_variables == ("left.first.q", "left.second.q")
    from linkc.compiler.attach import attached_geometry
    from linkc.expr import evaluate

    geo = attached_geometry(m)
    assert sorted(geo) == ["left.first.Link", "left.second.Link"]
    (box,) = geo["left.second.Link"]
    assert box.kind == "box" and str(box.data["box"]["size"][0]) == "left.second.k"
    assert evaluate(box.data["box"]["size"][0], lk.expression_values()) == 1.0
    assert box.location.line == 11 and box.location.file.endswith("arm.yaml")


def test_missing_file_is_located(tmp_path: Path) -> None:
    path = host(tmp_path, "attach:\n  - as: a\n    model: nothere.yaml\n")
    file, line, col, message = error_of(path)
    assert (file, line, col) == ("host.yaml", 5, 12)
    assert message.startswith("attached model 'nothere.yaml' does not exist")


def test_leaving_the_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    write(tmp_path, "arm.yaml", ARM)
    path = write(tmp_path / "sub", "host.yaml",
                 "linkc: 1\nname: H\nattach: [{model: ../arm.yaml, as: a}]\n")
    assert error_of(path) == ("host.yaml", 3, 18, "attached model '../arm.yaml' leaves the "
                              "model's folder")


def test_cycle_is_located_where_it_closes(tmp_path: Path) -> None:
    write(tmp_path, "a.yaml", "linkc: 1\nname: A\nattach:\n  - {model: b.yaml, as: b}\n")
    write(tmp_path, "b.yaml", "linkc: 1\nname: B\n\nattach:\n  - model: a.yaml\n    as: a\n")
    file, line, col, message = error_of(tmp_path / "a.yaml")
    assert (file, line, col) == ("b.yaml", 5, 12)
    assert message == "attaching 'a.yaml' makes a cycle: a.yaml -> b.yaml -> a.yaml"
    write(tmp_path, "self.yaml", "linkc: 1\nname: S\nattach: [{model: self.yaml, as: me}]\n")
    assert error_of(tmp_path / "self.yaml")[:3] == ("self.yaml", 3, 18)


def test_common_name_one_side_lacks(tmp_path: Path) -> None:
    path = host(tmp_path, "parameters: {l: 1}\nattach:\n  - model: arm.yaml\n    as: a\n"
                "    common: [l, w]\n")
    assert error_of(path) == ("host.yaml", 7, 17,
                              "common name 'w' is not a parameter or joint variable of 'arm.yaml'")
    path = host(tmp_path, "attach:\n  - model: arm.yaml\n    as: a\n    common: [k]\n")
    assert error_of(path) == ("host.yaml", 6, 14, "common parameter 'k' of 'arm.yaml' is not a "
                              "parameter of this model: define it under parameters:")


def test_name_clashes_are_located(tmp_path: Path) -> None:
    path = host(tmp_path, "attach:\n  - {model: arm.yaml, as: a}\n  - model: arm.yaml\n"
                "    as: a\n")
    assert error_of(path) == ("host.yaml", 6, 9,
                              "instance name 'a' is used twice (first by attachment 0)")
    path = host(tmp_path, "pairs:\n  - type: fixed\n    name: a.RotationalJoint-1\n"
                "    lower: Workbench\n    upper: B\nattach:\n  - model: arm.yaml\n    as: a\n")
    file, line, col, message = error_of(path)
    assert (file, line, col) == ("host.yaml", 10, 9)
    assert message.startswith("name clash: the attached pair 'a.RotationalJoint-1'")
    path = host(tmp_path, "parameters: {q: 1}\nattach:\n  - model: arm.yaml\n    as: a\n"
                "    common: [q]\n")
    assert error_of(path) == ("host.yaml", 7, 14, "common name 'q' is a joint variable of "
                              "'arm.yaml' but a parameter of this model")


def test_override_errors(tmp_path: Path) -> None:
    path = host(tmp_path, "parameters: {l: 1}\nattach:\n  - model: arm.yaml\n    as: a\n"
                "    common: [l]\n    parameters: {l: 4, k: zz}\n")
    assert error_of(path) == ("host.yaml", 8, 18, "'l' is common: set its value in this "
                              "model, not as an override")
    path = host(tmp_path, "attach:\n  - model: arm.yaml\n    as: a\n    parameters: {k: zz}\n")
    assert error_of(path) == ("host.yaml", 6, 21, "undefined name 'zz' in parameter overrides "
                              "(only parameters and derived names of this model)")


def test_errors_inside_the_attached_file_point_into_it(tmp_path: Path) -> None:
    write(tmp_path, "arm.yaml", ARM.replace("upper: {link: Link, marker: {translate: [l, 0, 0]}}",
                                            "upper: {link: Link, marker: {translate: [ll, 0, 0]}}"))
    path = write(tmp_path, "host.yaml", "linkc: 1\nname: H\nattach: [{model: arm.yaml, as: a}]\n")
    file, line, col, message = error_of(path)
    assert (file, line, col) == ("arm.yaml", 8, 46)
    assert message.startswith("undefined name 'll'")


def _linkc(*args: str):
    """``linkc ARGS`` in-process."""
    return run_cli(list(args))


def test_cli_name_and_placement(tmp_path: Path) -> None:
    path = host(tmp_path, TWO)
    result = _linkc("compile", str(path), "--name", "Renamed")
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["name"] == "Renamed"
    result = _linkc("pose", str(path), "--json", "--placement",
                    "{rotate: {axis: z, angle: 90deg}, translate: [0, 0, z0]}")
    assert result.exit_code == 0, result.stderr
    links = json.loads(result.stdout)["links"]
    np.testing.assert_allclose(links["Workbench"], [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 5],
                                                    [0, 0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(np.array(links["a2.Workbench"])[:3, 3], [0, 0, 10], atol=1e-12)
    result = _linkc("pose", str(path), "--json", "--relative-placement", "--placement",
                    "{translate: [1, 0, 0]}")
    assert np.array(json.loads(result.stdout)["links"]["Workbench"])[0, 3] == 1.0
    result = _linkc("compile", str(path), "--placement", "{translate: [0, 0, zz]}")
    assert result.exit_code == 2  # a malformed option value is a usage error
    assert result.stderr.strip() == ("<--placement>:1:20: error: undefined name 'zz' in "
                                     "--placement (only parameters and derived names)")
    result = _linkc("compile", str(path), "--name", "bad name")
    assert result.exit_code == 2

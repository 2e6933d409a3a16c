"""``linkc pose --sets FILE.csv``: one pose per row by continuation in row order, checked
against an independent circle-intersection solution of a four-bar written here (another
formulation than the bundled one: two branches meeting at a pin), on its assembly branch,
with link lengths changing from row to row."""

from __future__ import annotations

import csv
import io
import json
import math

import pytest
from conftest import run_cli

PIN_FOURBAR = """\
linkc: 1
name: PinFourBar
workbench: base
parameters: {g: 10, crank: 3, coupler: 9, rocker: 7}
pairs:
  - {type: rotational, variables: [phi], lower: base, upper: crankLink}
  - type: rotational
    variables: [psi]
    lower: {link: base, marker: {translate: [g, 0, 0]}}
    upper: rockerLink
  - type: rotational
    variables: [mu]
    lower: {link: crankLink, marker: {translate: [crank, 0, 0]}}
    upper: couplerLink
  - type: rotational
    variables: [nu]
    lower: {link: rockerLink, marker: {translate: [rocker, 0, 0]}}
    upper: {link: couplerLink, marker: {translate: [coupler, 0, 0]}}
drive: {phi: 40deg, psi: 1.9, mu: -0.7}
"""


def pin_position(g: float, a: float, b: float, c: float, phi: float, up: bool) -> tuple:
    """The coupler-rocker pin: circle (crank tip, b) meets circle ((g, 0), c); ``up`` the
    intersection left of the line from the crank tip to the rocker pivot."""
    ax, ay = a * math.cos(phi), a * math.sin(phi)
    dx, dy = g - ax, -ay
    d2 = dx * dx + dy * dy
    k = (b * b - c * c + d2) / 2
    h = math.sqrt(b * b * d2 - k * k)
    sign = 1.0 if up else -1.0
    return ax + (k * dx - sign * h * dy) / d2, ay + (k * dy + sign * h * dx) / d2


@pytest.fixture
def model(tmp_path):
    path = tmp_path / "pin.yaml"
    path.write_text(PIN_FOURBAR)
    return path


ROWS = [("0.2", "3", "9"), ("40deg", "3", "9"), ("1.2", "3.5", "9"), ("2.0", "4", "9.5"),
        ("3.0", "4", "9.5"), ("-2.5", "3", "10"), ("-1", "3", "10")]


def _sets_file(tmp_path, rows=ROWS, header="phi,crank,coupler"):
    path = tmp_path / "sets.csv"
    path.write_text("# phi in radians or degrees\n" + header + "\n"
                    + "".join(",".join(r) + "\n" for r in rows))
    return path


def _pin_of(doc) -> tuple[float, float]:
    t = doc["links"]["rockerLink"]
    psi = math.atan2(t[1][0], t[0][0])
    return 10 + 7 * math.cos(psi), 7 * math.sin(psi)


def test_rows_follow_the_reference_branch_with_changing_lengths(model, tmp_path) -> None:
    res = run_cli(["pose", model, "--sets", _sets_file(tmp_path)])
    assert res.exit_code == 0, res.stderr
    docs = [json.loads(line) for line in res.stdout.splitlines()]
    assert [d["set"] for d in docs] == list(range(1, len(ROWS) + 1))
    # the model's assembly: which side of the crank-tip -> rocker-pivot line the pin is on
    ref = json.loads(run_cli(["pose", model, "--json"]).stdout)
    phi0 = ref["variables"]["phi"]
    up = (math.dist(pin_position(10, 3, 9, 7, phi0, True), _pin_of(ref))
          < math.dist(pin_position(10, 3, 9, 7, phi0, False), _pin_of(ref)))
    for (phi_text, a, b), doc in zip(ROWS, docs, strict=True):
        phi = math.radians(float(phi_text[:-3])) if phi_text.endswith("deg") else float(phi_text)
        assert doc["variables"]["phi"] == phi
        want = pin_position(10, float(a), float(b), 7, phi, up)
        assert math.dist(_pin_of(doc), want) < 1e-9
        # the coupler's far end (its marker) is the pin too
        c = doc["links"]["couplerLink"]
        tip = (c[0][3] + float(b) * c[0][0], c[1][3] + float(b) * c[1][0])
        assert math.dist(tip, want) < 1e-9
        assert doc["residual"] < 1e-10


def test_same_as_one_pose_per_call_and_csv_output(model, tmp_path) -> None:
    out = tmp_path / "poses.csv"
    res = run_cli(["pose", model, "--sets", _sets_file(tmp_path), "-o", out])
    assert res.exit_code == 0, res.stderr
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert list(rows[0]) == ["set", "crank", "coupler", "phi", "psi", "mu", "nu", "residual"]
    assert [float(r["crank"]) for r in rows] == [float(r[1]) for r in ROWS]
    # the second row alone (from the reference, which it is next to) gives the same pose
    one = json.loads(run_cli(["pose", model, "--set", "phi=40deg", "--json"]).stdout)
    for name in ("psi", "mu", "nu"):
        assert float(rows[1][name]) == pytest.approx(one["variables"][name], abs=1e-12)
    again = tmp_path / "again.csv"
    assert run_cli(["pose", model, "--sets", _sets_file(tmp_path), "-o", again]).exit_code == 0
    assert again.read_bytes() == out.read_bytes()  # deterministic
    jsonl = tmp_path / "poses.jsonl"
    assert run_cli(["pose", model, "--sets", _sets_file(tmp_path), "-o", jsonl]).exit_code == 0
    lines = jsonl.read_text().splitlines()
    assert len(lines) == len(ROWS) and json.loads(lines[3])["set"] == 4


def test_set_applies_to_every_row(model, tmp_path) -> None:
    sets = _sets_file(tmp_path, [("3",), ("4",)], header="crank")
    res = run_cli(["pose", model, "--sets", sets, "--set", "phi=1.0"])
    assert res.exit_code == 0, res.stderr
    docs = [json.loads(line) for line in res.stdout.splitlines()]
    assert [d["variables"]["phi"] for d in docs] == [1.0, 1.0]


@pytest.mark.parametrize(("header", "rows", "message"), [
    ("phi,crank,lenght", [("1", "3", "9")], ":2:11: error: column 'lenght' is neither a "
     "driving variable nor a simple parameter of PinFourBar"),
    ("phi,crank", [("1", "3"), ("1.1", "3*")], ":4:7: error: unexpected end of expression"),
    ("phi,crank", [("1", "3"), ("1.1",)], ":4:1: error: 1 values for 2 columns"),
    ("phi,crank", [], ":2:1: error: the sets file has a header but no rows"),
    ("phi,psi", [("1", "2")], "'psi' is neither a driving variable"),
])
def test_bad_sets_are_located(model, tmp_path, header, rows, message) -> None:
    res = run_cli(["pose", model, "--sets", _sets_file(tmp_path, rows, header)])
    assert res.exit_code == 1
    assert message in res.stderr
    assert "Traceback" not in res.stderr


def test_a_row_that_cannot_close_names_it_and_writes_nothing(model, tmp_path) -> None:
    out = tmp_path / "poses.csv"
    out.write_text("old\n")
    sets = _sets_file(tmp_path, [("1", "3"), ("1.1", "30")], header="phi,crank")
    res = run_cli(["pose", model, "--sets", sets, "-o", out])
    assert res.exit_code == 1
    assert "sets.csv:4:1: error: set 2: " in res.stderr
    assert out.read_text() == "old\n"


def test_sets_options_are_checked(model, tmp_path) -> None:
    sets = _sets_file(tmp_path)
    res = run_cli(["pose", model, "--sets", sets, "--json"])
    assert res.exit_code == 2 and "--sets cannot be combined" in res.stderr
    res = run_cli(["pose", model, "-o", tmp_path / "x.csv"])
    assert res.exit_code == 2 and "give --sets" in res.stderr
    res = run_cli(["pose", model, "--sets", sets, "-o", tmp_path / "x.txt"])
    assert res.exit_code == 2 and "-o must end in .csv or .jsonl" in res.stderr
    assert not (tmp_path / "x.txt").exists()

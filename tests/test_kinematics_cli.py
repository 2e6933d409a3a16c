"""The ``linkc kinematics`` command."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import pytest
from conftest import MODELS, run_cli
from test_cardan_kinematics import timed_cardan

CRANK = str(MODELS / "crank_slider.yaml")


def invoke(*args: str):
    return run_cli(["kinematics", *args])


def test_json_single_pose() -> None:
    res = invoke(CRANK, "--link", "Slider", "--order", "2", "--set", "theta1=30deg", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["link"] == "Slider" and doc["frame"] == "Ground" and len(doc["frames"]) == 1
    fr = doc["frames"][0]
    assert fr["time"] is None
    assert fr["rates"]["theta3"] == pytest.approx(1 / math.sqrt(5), abs=1e-12)
    assert fr["rates"]["theta2"] == pytest.approx(-1.4472136, abs=1e-7)
    assert fr["linear_velocity"][0] == pytest.approx(-3.6180340, abs=1e-7)
    assert fr["linear_velocity_magnitude"] == pytest.approx(3.6180340, abs=1e-7)
    assert fr["linear_acceleration"][0] == pytest.approx(-5.7502209, abs=1e-7)
    assert set(fr) >= {"variables", "rates", "time", "linear_velocity", "angular_velocity",
                       "linear_acceleration", "angular_acceleration", "variable_derivatives"}


def test_rate_option_scales_velocities() -> None:
    res = invoke(CRANK, "--link", "ConnectingRod", "--set", "theta1=30deg", "--rate",
                 "theta1=2", "--json", "--point", "10,0,0")
    assert res.exit_code == 0, res.output
    fr = json.loads(res.stdout)["frames"][0]
    assert fr["rates"]["theta1"] == 2.0
    # the rod turns with theta1' + theta2' = 2 (1 - 1.4472136) = -2/sqrt(5)
    assert fr["angular_velocity"][2] == pytest.approx(-2 / math.sqrt(5), abs=1e-9)
    # the rod's far end (10, 0, 0) is the wrist pin: it moves along x only
    assert fr["linear_velocity"][1] == pytest.approx(0.0, abs=1e-9)
    assert fr["linear_velocity"][0] == pytest.approx(-2 * 3.6180340, abs=1e-6)


def test_point_by_pair_or_joint_variable_name() -> None:
    """--point theta3 (the wrist pin's variable) is the pin on the rod, as 10,0,0 is."""
    common = ["--link", "ConnectingRod", "--set", "theta1=30deg", "--rate", "theta1=2",
              "--json"]
    by_xyz = json.loads(invoke(CRANK, *common, "--point", "10,0,0").stdout)["frames"][0]
    by_var = invoke(CRANK, *common, "--point", "theta3")
    assert by_var.exit_code == 0, by_var.output
    got = json.loads(by_var.stdout)["frames"][0]
    assert got["linear_velocity"] == pytest.approx(by_xyz["linear_velocity"], abs=1e-12)
    bad = invoke(CRANK, *common, "--point", "theta9")
    assert bad.exit_code == 2 and "or one of their joint variables" in bad.output


def test_csv_drive_rows() -> None:
    res = invoke(CRANK, "--link", "Slider", "--drive", "theta1=0..90deg", "--frames", "4",
                 "--csv")
    assert res.exit_code == 0, res.output
    rows = list(csv.reader(io.StringIO(res.stdout)))
    assert rows[0][:3] == ["theta1 (deg)", "time", "linear_velocity_x"]
    assert len(rows) == 5
    assert float(rows[1][0]) == pytest.approx(0.0) and float(rows[4][0]) == pytest.approx(90.0)
    # at theta1 = 90 deg the slider velocity is -l1 (theta3' = 0)
    assert float(rows[4][2]) == pytest.approx(-5.0, abs=1e-9)


def test_plot_png_is_written(tmp_path: Path) -> None:
    from PIL import Image

    model = timed_cardan(tmp_path)
    out = tmp_path / "cardan.png"
    res = invoke(str(model), "--link", "link3", "--frame", "link3", "--order", "2",
                 "--param", "phi2=30deg", "--param", "psi1=-31deg", "--time", "0..1",
                 "--frames", "26", "--quantity", "angular_velocity:y", "--quantity",
                 "angular_acceleration:y", "--plot", str(out), "--json")
    assert res.exit_code == 0, res.output
    frames = json.loads(res.stdout)["frames"]
    assert frames[0]["time"] == 0.0 and frames[-1]["time"] == 1.0
    assert frames[0]["angular_velocity"][1] == pytest.approx(6.3481167, abs=1e-6)
    with Image.open(out) as img:
        assert img.size == (800, 480)
        rgb = img.convert("RGB")
        colors = rgb.getcolors(maxcolors=1 << 20)
        assert colors is not None and len(colors) > 50  # curves, text and grid, not blank
        red = sum(n for n, (r, g, b) in colors if r > 180 and g < 80 and b < 80)
        blue = sum(n for n, (r, g, b) in colors if b > 150 and r < 80)
        assert red > 500 and blue > 500  # both curves drawn
    assert not list(tmp_path.glob(".cardan.png.*"))  # atomic write left no temp file


def test_usage_errors(tmp_path: Path) -> None:
    res = invoke(CRANK, "--link", "Nope")
    assert res.exit_code == 2 and "'Nope' is not a link" in res.stderr
    res = invoke(CRANK, "--link", "Slider", "--time", "0..1")
    assert res.exit_code == 2 and "time t" in res.stderr
    res = invoke(CRANK, "--link", "Slider", "--rate", "theta2=1")
    assert res.exit_code == 2 and "not a driving variable" in res.stderr
    res = invoke(CRANK, "--link", "Slider", "--plot", str(tmp_path / "x.jpg"))
    assert res.exit_code == 2 and ".png or .svg" in res.stderr
    res = invoke(CRANK, "--link", "Slider", "--quantity", "angular_acceleration")
    assert res.exit_code == 2 and "needs --order 2" in res.stderr
    res = invoke(str(timed_cardan(tmp_path)), "--link", "link3", "--drive", "q1=0..1")
    assert res.exit_code == 2 and "--time" in res.stderr


def test_table_output() -> None:
    res = invoke(CRANK, "--link", "Slider", "--drive", "theta1=0..90deg", "--frames", "3",
                 "--quantity", "theta3'")
    assert res.exit_code == 0, res.output
    assert "theta3'" in res.stdout and "0.5" in res.stdout

"""``linkc sweep``: tables of measured designs, the same from every scheduler, checked against
independent four-bar and crank-slider geometry written here (Grashof's rule, toggle and
dead-point angles, transmission angles, slider strokes), on the bundled four-bar and on
mechanisms written fresh for these tests."""

from __future__ import annotations

import csv
import io
import math
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS, run_cli

FOURBAR = MODELS / "fourbar.yaml"
GRID = ["--param", "l1=1.5..13.5:13", "--param", "l2=5..21:9"]
MEASURES = ["--measure", "full_rotation:theta1", "--measure", "range:theta3",
            "--measure", "dead_points:theta1", "--measure", "transmission:RotationalJoint-3"]


def read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return list(rows[0].keys()) if rows else [], rows


def number(text: str) -> float:
    return float(text) if text != "" else math.nan


def grashof_crank(l0: float, l1: float, l2: float, l3: float) -> bool:
    """Grashof: the crank l1 turns fully relative to the ground l0 when s + l < p + q and
    the shortest link is the crank (crank-rocker) or the ground (double crank)."""
    links = [l0, l1, l2, l3]
    s, big = min(links), max(links)
    return s + big < sum(links) - s - big and min(links) in (l1, l0)


def sweep(tmp_path: Path, name: str, *args: str) -> Path:
    out = tmp_path / name
    result = run_cli(["sweep", FOURBAR, *GRID, *MEASURES, "-o", out, *args])
    assert result.exit_code == 0, result.stderr
    return out


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory) -> Path:
    return sweep(tmp_path_factory.mktemp("sweep"), "serial.csv", "--scheduler", "serial")


def test_grid_full_rotation_is_grashof(serial_table: Path):
    names, rows = read_csv(serial_table)
    assert names == ["l1", "l2", "full_rotation:theta1", "range:theta3:min",
                     "range:theta3:max", "dead_points:theta1", "dead_points:theta1:min",
                     "dead_points:theta1:max", "transmission:RotationalJoint-3:min",
                     "transmission:RotationalJoint-3:max"]
    assert len(rows) == 13 * 9
    expected_order = [(1.5 + i, 5.0 + 2 * j) for i in range(13) for j in range(9)]
    assert [(float(r["l1"]), float(r["l2"])) for r in rows] == expected_order
    turning = 0
    for r in rows:
        l1, l2 = float(r["l1"]), float(r["l2"])
        want = grashof_crank(15.0, l1, l2, 15.0)
        assert r["full_rotation:theta1"] == ("1" if want else "0"), (l1, l2)
        turning += want
    assert 10 < turning < 100  # both kinds are in the grid


def test_dead_points_and_transmission_match_geometry(serial_table: Path):
    """Dead points of a rocker input: |BD| = l2 + l3 or |l2 - l3| (coupler and rocker in
    line); the transmission angle mu at C: |BD|^2 = l2^2 + l3^2 - 2 l2 l3 cos(mu), over the
    73 crank frames of the model's crank motion."""
    _, rows = read_csv(serial_table)
    l0 = l3 = 15.0
    checked = 0
    for r in rows:
        l1, l2 = float(r["l1"]), float(r["l2"])
        count = r["dead_points:theta1"]
        if r["full_rotation:theta1"] == "1":
            assert count == "0" and r["dead_points:theta1:min"] == ""
            th = np.radians(np.arange(73) * 5.0)
            bd2 = l0 * l0 + l1 * l1 - 2 * l0 * l1 * np.cos(th)
            mu = np.arccos((l2 * l2 + l3 * l3 - bd2) / (2 * l2 * l3))
            assert number(r["transmission:RotationalJoint-3:min"]) == pytest.approx(
                mu.min(), abs=1e-9)
            assert number(r["transmission:RotationalJoint-3:max"]) == pytest.approx(
                mu.max(), abs=1e-9)
            continue
        assert count == "2"
        angles = []
        for d in (l2 + l3, abs(l2 - l3)):
            c = (l1 * l1 + l0 * l0 - d * d) / (2 * l1 * l0)
            if abs(c) <= 1:
                angles += [math.acos(c), -math.acos(c)]
        for key in ("dead_points:theta1:min", "dead_points:theta1:max"):
            v = number(r[key])
            gap = min(abs(math.remainder(v - a, 2 * math.pi)) for a in angles)
            assert gap < 1e-9, (l1, l2, key, v, angles)
        lo, hi = number(r["dead_points:theta1:min"]), number(r["dead_points:theta1:max"])
        assert lo < math.radians(45) < hi and hi - lo < 2 * math.pi
        checked += 1
    assert checked > 10


@pytest.mark.parametrize("scheduler", ["processes", "dask-local"])
def test_schedulers_give_the_same_table(serial_table: Path, tmp_path: Path, scheduler: str):
    out = sweep(tmp_path, f"{scheduler}.csv", "--scheduler", scheduler, "--batch", "40")
    assert out.read_bytes() == serial_table.read_bytes()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_for_port(port: int, seconds: float = 60.0) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise TimeoutError(f"no Dask scheduler on port {port}")


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in reversed(procs):
        if p.poll() is None:
            p.terminate()
    for p in reversed(procs):
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_a_real_dask_cluster_gives_the_same_table(serial_table: Path, tmp_path: Path):
    pytest.importorskip("distributed")
    dask = Path(sys.executable).parent / "dask"
    if not dask.exists():
        pytest.skip("the dask command is not installed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = open(tmp_path / "cluster.log", "w")
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen(
            [str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
             "--no-dashboard"], stdout=logs, stderr=subprocess.STDOUT))
        _wait_for_port(port)
        for _ in range(2):
            procs.append(subprocess.Popen(
                [str(dask), "worker", address, "--nthreads", "1", "--no-nanny",
                 "--no-dashboard", "--host", "127.0.0.1"], stdout=logs,
                stderr=subprocess.STDOUT))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
            assert len(client.scheduler_info()["workers"]) == 2
        out = sweep(tmp_path, "tcp.csv", "--scheduler", address, "--batch", "30")
        assert out.read_bytes() == serial_table.read_bytes()
        env_out = tmp_path / "env.csv"
        result = run_cli(["sweep", FOURBAR, *GRID, *MEASURES, "-o", env_out, "--batch", "50"],
                         env={"DASK_SCHEDULER_ADDRESS": address})
        assert result.exit_code == 0, result.stderr
        assert address in result.stderr
        assert env_out.read_bytes() == serial_table.read_bytes()
    finally:
        _stop(procs)
        logs.close()
    assert all(p.poll() is not None for p in procs)


def test_range_matches_animate_with_the_same_parameters(tmp_path: Path):
    """A sweep row equals ``animate --param`` of that design, frame by frame."""
    import json

    out = tmp_path / "r.csv"
    result = run_cli(["sweep", FOURBAR, "--param", "l1=3..6:3", "--param", "l3=14",
                      "--measure", "range:theta3", "--measure", "range:theta4",
                      "--measure", "mean(theta2)+l3", "--scheduler", "serial", "-o", out])
    assert result.exit_code == 0, result.stderr
    _, rows = read_csv(out)
    assert [float(r["l1"]) for r in rows] == [3.0, 4.5, 6.0]
    for r in rows:
        doc = tmp_path / "a.json"
        res = run_cli(["animate", FOURBAR, "--motion", "crank", "--param", f"l1={r['l1']}",
                       "--param", "l3=14", "--json", doc])
        assert res.exit_code == 0, res.stderr
        frames = json.loads(doc.read_text())["frames"]
        th3 = [f["variables"]["theta3"] for f in frames]
        th4 = np.unwrap([f["variables"]["theta4"] for f in frames])
        th2 = [f["variables"]["theta2"] for f in frames]
        assert float(r["range:theta3:min"]) == pytest.approx(min(th3), abs=1e-10)
        assert float(r["range:theta3:max"]) == pytest.approx(max(th3), abs=1e-10)
        k = int(np.argmin(np.abs(np.radians(np.arange(73) * 5.0) - math.radians(45))))
        th4 = th4 - 2 * math.pi * round((th4[k] - frames[k]["variables"]["theta4"])
                                        / (2 * math.pi))
        assert float(r["range:theta4:max"]) - float(r["range:theta4:min"]) == pytest.approx(
            th4.max() - th4.min(), abs=1e-10)
        assert float(r["mean(theta2)+l3"]) == pytest.approx(np.mean(th2) + 14, abs=1e-10)


def test_latin_hypercube_is_seeded_and_stratified(tmp_path: Path):
    args = ["sweep", FOURBAR, "--param", "l1=2..6", "--param", "l2=8..12", "--samples", "40",
            "--measure", "assembles", "--measure", "full_rotation:theta1",
            "--scheduler", "serial"]
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    assert run_cli([*args, "--seed", "7", "-o", a]).exit_code == 0
    assert run_cli([*args, "--seed", "7", "-o", b, "--batch", "9"]).exit_code == 0
    assert run_cli([*args, "--seed", "8", "-o", c]).exit_code == 0
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()
    _, rows = read_csv(a)
    l1 = np.array([float(r["l1"]) for r in rows])
    l2 = np.array([float(r["l2"]) for r in rows])
    for v, lo in ((l1, 2.0), (l2, 8.0)):
        strata = np.floor((v - lo) / 4.0 * 40).astype(int)
        assert sorted(strata) == list(range(40))
    for r, x1, x2 in zip(rows, l1, l2, strict=True):
        assert r["assembles"] == "1"
        assert r["full_rotation:theta1"] == ("1" if grashof_crank(15, x1, x2, 15) else "0")


OFFSET_SLIDER = """\
linkc: 1
name: OffsetSlider
workbench: Frame
parameters:
  r: 3          # crank
  c: 11         # connecting rod
  e: 1.5        # offset of the guide
pairs:
  - {type: revolute, name: Pivot, variables: [phi], lower: Frame, upper: Crank}
  - type: revolute
    name: CrankPin
    variables: [beta]
    lower: {link: Crank, marker: {translate: [r, 0, 0]}}
    upper: Rod
  - type: revolute
    name: WristPin
    variables: [gamma]
    lower: {link: Rod, marker: {translate: [c, 0, 0]}}
    upper: Block
  - type: prismatic
    name: Guide
    variables: [u]
    lower: {link: Frame, marker: {origin: [0, e, 0], z: [1, 0, 0]}}
    upper: {link: Block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
drive: {phi: 60deg, beta: -1.0, gamma: 0.5}
motions:
  turn: {keyframes: [{phi: 0deg}, {phi: 360deg}], resolution: 360}
"""


def test_crank_slider_stroke_and_full_rotation(tmp_path: Path):
    """A crank-slider written here: the crank turns fully iff c > r + |e|; the stroke of
    the block is sqrt((c + r)^2 - e^2) - sqrt((c - r)^2 - e^2)."""
    model = tmp_path / "slider.yaml"
    model.write_text(OFFSET_SLIDER)
    out = tmp_path / "s.csv"
    result = run_cli(["sweep", model, "--param", "r=2..5:4", "--param", "c=4..10:4",
                      "--measure", "assembles", "--measure", "full_rotation:phi",
                      "--measure", "range:u", "--measure", "max(u)-min(u)",
                      "--measure", "mobility", "--scheduler", "serial", "-o", out])
    assert result.exit_code == 0, result.stderr
    _, rows = read_csv(out)
    assert len(rows) == 16
    e = 1.5
    for row in rows:
        r, c = float(row["r"]), float(row["c"])
        assert row["full_rotation:phi"] == ("1" if c > r + e else "0"), (r, c)
        assert row["mobility"] == "1"
        if c > r + e:
            stroke = math.sqrt((c + r) ** 2 - e * e) - math.sqrt((c - r) ** 2 - e * e)
            # the guide runs along the frame's x axis: u is the block's position along it
            span = number(row["range:u:max"]) - number(row["range:u:min"])
            assert span == pytest.approx(stroke, rel=2e-3)  # 1 deg frames near the ends
            assert number(row["max(u)-min(u)"]) == pytest.approx(span, abs=1e-12)


FOURBAR_Y = """\
linkc: 1
name: PivotsAlongY
workbench: Base
parameters: {g: 12, a: 3, b: 10, k: 9}
pairs:
  - type: revolute
    variables: [q1]
    lower: Base
    upper: {link: In, marker: {rotate: {axis: z, angle: 90deg}}}
  - type: revolute
    variables: [q2]
    lower: {link: In, marker: {translate: [0, a, 0]}}
    upper: {link: Link, marker: {rotate: {axis: z, angle: -90deg}}}
  - type: revolute
    variables: [q4]
    lower: {link: Base, marker: {translate: [0, g, 0]}}
    upper: {link: Out, marker: {translate: [k, 0, 0]}}
  - type: revolute
    name: Closing
    variables: [q3]
    lower: {link: Link, marker: {translate: [b, 0, 0]}}
    upper: Out
    loop_variables: [q2, q4]
drive: {q1: 20deg, q2: 0.6, q4: 2.0}
"""


def test_another_four_bar_formulation(tmp_path: Path):
    """Pivots along y, rotated markers, the loop closed at the coupler-output pair and no
    motions: full rotation of q1 by the turn walk, still Grashof's rule."""
    model = tmp_path / "fb.yaml"
    model.write_text(FOURBAR_Y)
    out = tmp_path / "f.csv"
    result = run_cli(["sweep", model, "--param", "a=1.5..10.5:4", "--param", "b=6..16:3",
                      "--measure", "assembles", "--measure", "full_rotation:q1",
                      "--scheduler", "serial", "-o", out])
    assert result.exit_code == 0, result.stderr
    _, rows = read_csv(out)
    for row in rows:
        a, b = float(row["a"]), float(row["b"])
        if row["assembles"] == "1":
            assert row["full_rotation:q1"] == ("1" if grashof_crank(12, a, b, 9) else "0")
        else:
            assert row["full_rotation:q1"] == ""
    assert sum(r["full_rotation:q1"] == "1" for r in rows) >= 2


def test_parquet_has_the_csv_values(serial_table: Path, tmp_path: Path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = sweep(tmp_path, "t.parquet", "--scheduler", "serial")
    table = pq.read_table(out).to_pydict()
    names, rows = read_csv(serial_table)
    assert list(table) == names
    for name in names:
        got = table[name]
        want = [number(r[name]) for r in rows]
        for g, w in zip(got, want, strict=True):
            assert (g is None and math.isnan(w)) or g == w
    again = sweep(tmp_path, "u.parquet", "--scheduler", "serial")
    assert again.read_bytes() == out.read_bytes()


def test_interrupt_keeps_finished_rows(tmp_path: Path, monkeypatch):
    from linkc.design import schedulers

    real = schedulers.run_chunk
    calls = []

    def flaky(job, first, stop):
        calls.append(first)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(job, first, stop)

    monkeypatch.setattr(schedulers, "run_chunk", flaky)
    out = tmp_path / "part.csv"
    result = run_cli(["sweep", FOURBAR, *GRID, "--measure", "full_rotation:theta1",
                      "--scheduler", "serial", "--batch", "20", "-o", out])
    assert result.exit_code == 130
    assert "interrupted" in result.stderr and "40 of 117" in result.stderr
    _, rows = read_csv(out)
    assert len(rows) == 40
    for r in rows:
        want = grashof_crank(15, float(r["l1"]), float(r["l2"]), 15)
        assert r["full_rotation:theta1"] == ("1" if want else "0")


def test_scheduler_choice(monkeypatch):
    from linkc.design.schedulers import DASK_MIN_DESIGNS, resolve
    from linkc.errors import ArgumentError

    assert resolve(None, 10, env={}).kind == "serial"
    assert resolve(None, DASK_MIN_DESIGNS, env={}).kind == "dask-local"
    env = {"DASK_SCHEDULER_ADDRESS": "tcp://127.0.0.1:8786"}
    got = resolve(None, 10, env=env)
    assert (got.kind, got.address) == ("dask", "tcp://127.0.0.1:8786")
    assert resolve("serial", 10**6, env=env).kind == "serial"
    assert resolve("scheduler-file:/tmp/s.json", 1, env={}).scheduler_file == "/tmp/s.json"
    with pytest.raises(ArgumentError):
        resolve("threads", 1, env={})


@pytest.mark.parametrize(("args", "message"), [
    (["--param", "l9=1..2:3", "--measure", "assembles"], "not a simple parameter"),
    (["--param", "l1=1..2", "--measure", "assembles"], "number of values"),
    (["--param", "l1=1..2:0", "--measure", "assembles"], "at least 1"),
    (["--param", "l1=1..2:3", "--measure", "range:theta9"], "not a variable"),
    (["--param", "l1=1..2:3", "--measure", "full_rotation:theta3"], "not a driving"),
    (["--param", "l1=1..2:3", "--measure", "theta3+1"], "aggregate"),
    (["--param", "l1=1..2:3", "--measure", "min(theta3"], "--measure"),
    (["--param", "l1=1..2:3", "--measure", "transmission:Nope"], "not a pair"),
    (["--param", "l1=1..2:3", "--measure", "assembles", "--scheduler", "gpu"],
     "not a scheduler"),
])
def test_bad_arguments_are_usage_errors(tmp_path: Path, args, message):
    out = tmp_path / "x.csv"
    result = run_cli(["sweep", FOURBAR, *args, "-o", out])
    assert result.exit_code == 2, result.stderr
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()


def test_csv_on_standard_output():
    result = run_cli(["sweep", FOURBAR, "--param", "l1=4..5:2", "--measure", "assembles",
                      "--measure", "mobility", "-o", "-"], env={"DASK_SCHEDULER_ADDRESS": ""})
    assert result.exit_code == 0, result.stderr
    rows = list(csv.reader(io.StringIO(result.stdout)))
    assert rows == [["l1", "assembles", "mobility"], ["4.0", "1", "1"], ["5.0", "1", "1"]]

"""``linkc view``: the self-contained page, driven in a real browser (chromium via
Playwright), checked against ``linkc pose`` on bundled and freshly written mechanisms.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from browser import chromium, open_page, requires_browser, screenshot_pixels
from conftest import MODELS, run_cli

#: a non-Grashof four-bar written for these tests (other names than the bundled one): the
#: crank reaches |alpha| < 137.9 deg; the loop is closed at the ground pivot D
ROCKER = """\
linkc: 1
name: Rocker
workbench: frame
parameters: {a: 10, b: 6, c: 7, d: 8}
pairs:
  - {type: rotational, name: A, variables: [alpha], lower: frame, upper: arm}
  - type: rotational
    name: B
    variables: [beta]
    lower: {link: arm, marker: {translate: [b, 0, 0]}}
    upper: bar
  - type: rotational
    name: C
    variables: [gamma]
    lower: {link: bar, marker: {translate: [c, 0, 0]}}
    upper: lever
  - type: rotational
    name: D
    variables: [delta]
    lower: {link: frame, marker: {translate: [a, 0, 0]}}
    upper: {link: lever, marker: {translate: [d, 0, 0]}}
    loop_variables: [beta, gamma]
drive: {alpha: 60deg, beta: -36.57deg, gamma: -109.29deg}
motions:
  swing: {keyframes: [{alpha: -120deg}, {alpha: 120deg}], resolution: 48}
"""

#: the same linkage with the loop closed between the coupler and the rocker instead
ROCKER_C = """\
linkc: 1
name: Rocker
workbench: frame
parameters: {a: 10, b: 6, c: 7, d: 8}
pairs:
  - {type: rotational, name: A, variables: [alpha], lower: frame, upper: arm}
  - type: rotational
    name: B
    variables: [beta]
    lower: {link: arm, marker: {translate: [b, 0, 0]}}
    upper: bar
  - type: rotational
    name: D
    variables: [delta]
    lower: {link: frame, marker: {translate: [a, 0, 0]}}
    upper: lever
  - type: rotational
    name: C
    variables: [gamma]
    lower: {link: bar, marker: {translate: [c, 0, 0]}}
    upper: {link: lever, marker: {translate: [d, 0, 0]}}
    loop_variables: [beta, delta]
drive: {alpha: 60deg, beta: -36.57deg, delta: 94.14deg}
motions:
  swing: {keyframes: [{alpha: -120deg}, {alpha: 120deg}], resolution: 48}
"""

#: an open chain written for these tests: a turntable, a slide along a tilted marker, a wrist
ARM = """\
linkc: 1
name: Arm
units: {length: cm}
parameters: {h: 30, r: 12}
pairs:
  - {type: rotational, variables: [q1], lower: Workbench, upper: column}
  - type: translational
    variables: [s]
    lower: {link: column, marker: {rotate: {axis: y, angle: 70deg}, translate: [0, 0, h]}}
    upper: slide
  - type: rotational
    variables: [q3]
    lower: {link: slide, marker: {rotate: {axis: x, angle: 90deg}, translate: [0, 0, r]}}
    upper: hand
drive: {q1: 10deg, s: 5, q3: 20deg}
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _view(model: Path, out: Path, *extra: str) -> Path:
    res = run_cli(["view", str(model), "-o", str(out), *extra])
    assert res.exit_code == 0, res.stderr
    return out


def _pose_links(model: Path, *args: str) -> dict[str, np.ndarray]:
    res = run_cli(["pose", str(model), "--json", *args])
    assert res.exit_code == 0, res.stderr
    return {k: np.array(v) for k, v in json.loads(res.stdout)["links"].items()}


def _difference(page_pose: dict, expected: dict[str, np.ndarray]) -> float:
    got = {k: np.array(v) for k, v in page_pose["links"].items()}
    assert set(got) == set(expected)
    return max(float(np.abs(got[k] - expected[k]).max()) for k in expected)


def _model_size(model: Path) -> float:
    import linkc

    return linkc.compile_file(model).length_scale


# --------------------------------------------------------------------------- no browser
def test_view_rejects_other_suffixes(tmp_path: Path) -> None:
    res = run_cli(["view", str(MODELS / "fourbar.yaml"), "-o", str(tmp_path / "page.txt")])
    assert res.exit_code == 2
    assert ".html" in res.stderr
    assert not (tmp_path / "page.txt").exists()


def test_view_page_is_deterministic_and_self_contained(tmp_path: Path) -> None:
    a = _view(MODELS / "fourbar.yaml", tmp_path / "a.html").read_bytes()
    b = _view(MODELS / "fourbar.yaml", tmp_path / "b.html").read_bytes()
    assert a == b
    text = a.decode()
    assert "connect-src 'none'" in text  # the page's CSP forbids every request
    assert "<script src" not in text and "<link" not in text
    assert 'data-variable' in text or "dataset.variable" in text
    data = json.loads(text.split('id="linkc-data" type="application/json">', 1)[1]
                      .split("</script>", 1)[0].replace("<\\/", "</"))
    assert data["solver"] == "closed-form"
    assert data["drivers"][0]["name"] == "theta1"
    assert math.isclose(data["drivers"][0]["value"], math.radians(45))
    assert data["motion"]["name"] == "crank" and len(data["table"]["x"]) >= 361


def test_emitted_javascript_equals_the_python_program(tmp_path: Path) -> None:
    """The closed form's JavaScript (run by node) and linkc's numpy interpretation of the
    same program agree on random inputs, every branch."""
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    import linkc
    from linkc.export.javascript import emit_function
    from linkc.symbolic.closed_form import ClosedFormLinkage
    from linkc.symbolic.program import evaluate_program

    linkage = linkc.compile_file(_write(tmp_path, "rocker.yaml", ROCKER))
    cf = ClosedFormLinkage(linkage)
    assert cf.available, cf.reason
    program = cf.units[0].program
    rng = np.random.default_rng(7)
    inputs = [{s.name: float(rng.uniform(2, 11)) if s.name in "abcd" else
               float(rng.uniform(-2.5, 2.5)) for s in program.inputs} for _ in range(25)]
    script = (f"const f = {emit_function(program)};\n"
              f"console.log(JSON.stringify({json.dumps(inputs)}.map((i) => f(i))));")
    out = subprocess.run([node, "-e", script], capture_output=True, text=True, timeout=60,
                         check=True).stdout
    got = np.array([[[math.nan if v is None else v for v in br] for br in row]
                    for row in json.loads(out)], dtype=float)  # JSON writes NaN as null
    want = np.stack([evaluate_program(program, None, i)[0] for i in inputs])
    assert got.shape == want.shape
    assert np.array_equal(np.isnan(got), np.isnan(want))
    finite = ~np.isnan(want)
    assert finite.sum() > 10
    assert np.abs(got[finite] - want[finite]).max() < 1e-12


# --------------------------------------------------------------------------- browser
@pytest.fixture(scope="module")
def browser():
    if (why := __import__("browser").missing()) is not None:
        pytest.skip(why)
    with chromium() as b:
        yield b


@requires_browser
@pytest.mark.parametrize("numeric", [False, True], ids=["closed-form", "numeric"])
def test_fourbar_page_poses_as_linkc_pose(browser, tmp_path: Path, numeric: bool) -> None:
    model = MODELS / "fourbar.yaml"
    page_file = _view(model, tmp_path / "fb.html", *(["--numeric"] if numeric else []))
    url = page_file.as_uri()
    page, log = open_page(browser, url)
    solver = page.evaluate("window.linkc.data.solver")
    assert solver == ("numeric" if numeric else "closed-form")
    answer = page.evaluate("window.linkc.set({theta1: 1.2345})")
    assert answer == {"ok": True}
    expected = _pose_links(model, "--set", "theta1=1.2345")
    # exact where the closed form is emitted; Newton from the last pose converges too
    assert _difference(page.evaluate("window.linkc.pose()"), expected) < \
        1e-9 * _model_size(model)
    assert log.requests == [url], "a request left the page"
    assert log.errors == []
    page.close()


@requires_browser
def test_moving_the_slider_changes_pose_and_picture(browser, tmp_path: Path) -> None:
    model = MODELS / "fourbar.yaml"
    page, log = open_page(browser, _view(model, tmp_path / "fb.html").as_uri())
    before_pose = page.evaluate("window.linkc.pose()")
    page.wait_for_timeout(200)
    before = screenshot_pixels(page)
    slider = page.locator('input[type=range][data-variable="theta1"]')
    assert slider.get_attribute("min") == "0" and slider.get_attribute("max") == "360"
    slider.fill("200")  # degrees: fires the input event as a user's drag does
    page.evaluate("window.linkc.idle()")  # wait until the queued move is drawn
    page.wait_for_timeout(200)
    after_pose = page.evaluate("window.linkc.pose()")
    after = screenshot_pixels(page)
    expected = _pose_links(model, "--set", "theta1=200deg")
    assert _difference(after_pose, expected) < 1e-9 * _model_size(model)
    assert _difference(before_pose, expected) > 1.0
    changed = np.any(np.abs(before.astype(int) - after.astype(int)) > 30, axis=2)
    assert changed.mean() > 0.005, "the picture did not change"
    assert "200.00" in page.locator("#value-0").inner_text()
    assert log.errors == []
    page.close()


@requires_browser
def test_an_idle_page_draws_no_frames(browser, tmp_path: Path) -> None:
    """Frames are drawn when something changes (pose, camera, toggles, size), not at every
    animation frame: an open page costs no CPU while nothing moves."""
    page, log = open_page(browser, _view(MODELS / "fourbar.yaml", tmp_path / "fb.html",
                                         "--motion", "crank").as_uri())
    page.wait_for_timeout(300)
    idle = page.evaluate("window.linkc.frames()")
    page.wait_for_timeout(500)
    assert page.evaluate("window.linkc.frames()") == idle
    page.evaluate("window.linkc.set({theta1: 1.0})")
    page.evaluate("window.linkc.idle()")
    page.wait_for_timeout(200)
    moved = page.evaluate("window.linkc.frames()")
    assert moved > idle
    page.locator("#toggle-markers").check()
    page.wait_for_timeout(200)
    assert page.evaluate("window.linkc.frames()") > moved
    page.locator("#linkc-play").click()  # playing draws every frame
    page.wait_for_timeout(500)
    page.locator("#linkc-play").click()
    assert page.evaluate("window.linkc.frames()") > moved + 5
    assert log.errors == []
    page.close()


@requires_browser
@pytest.mark.parametrize("text", [ROCKER, ROCKER_C], ids=["closed-at-D", "closed-at-C"])
def test_fresh_rocker_unreachable_value_keeps_last_pose(browser, tmp_path: Path,
                                                        text: str) -> None:
    model = _write(tmp_path, "rocker.yaml", text)
    page, log = open_page(browser, _view(model, tmp_path / "rocker.html").as_uri())
    assert page.evaluate("window.linkc.data.solver") in ("closed-form", "numeric")
    assert page.evaluate("window.linkc.set({alpha: -1.1})") == {"ok": True}
    good = page.evaluate("window.linkc.pose()")
    expected = _pose_links(model, "--set", "alpha=-1.1")
    assert _difference(good, expected) < 1e-9 * _model_size(model)
    answer = page.evaluate("window.linkc.set({alpha: 150 * Math.PI / 180})")
    assert answer["ok"] is False and "out of reach" in answer["message"]
    message = page.locator("#linkc-message")
    assert message.is_visible() and "cannot close" in message.inner_text()
    assert page.evaluate("window.linkc.pose()") == good
    assert page.evaluate("window.linkc.set({alpha: 0.5})") == {"ok": True}
    assert not message.is_visible()
    with pytest.raises(Exception, match="not a driving variable"):
        page.evaluate("window.linkc.set({beta: 0.1})")
    answer = page.evaluate("window.linkc.setParameters({a: 11})")
    assert answer["ok"] is False and "linkc serve" in answer["message"]
    assert log.errors == []
    page.close()


@requires_browser
def test_fresh_open_chain_page(browser, tmp_path: Path) -> None:
    model = _write(tmp_path, "arm.yaml", ARM)
    page, log = open_page(browser, _view(model, tmp_path / "arm.html").as_uri())
    data = page.evaluate("window.linkc.data")
    assert data["solver"] == "tree" and data["mobility"] == 3 and data["motion"] is None
    assert [d["name"] for d in data["drivers"]] == ["q1", "s", "q3"]
    assert page.evaluate("window.linkc.set({q1: -0.4, s: 9.5, q3: 2.0})") == {"ok": True}
    expected = _pose_links(model, "--set", "q1=-0.4", "--set", "s=9.5", "--set", "q3=2")
    assert _difference(page.evaluate("window.linkc.pose()"), expected) < 1e-12
    assert page.locator("#linkc-play").is_disabled()
    assert "cm" in page.locator("#linkc-drivers").inner_text()
    assert log.errors == []
    page.close()


def _hover_scan(pixels: np.ndarray) -> list[tuple[int, int]]:
    """The points of the hover scan (a 20 px grid over the middle of the page): first
    those where something is drawn (far from the page's background colour), then the
    rest, each part row by row."""
    grid = [(x, y) for y in range(120, 520, 20) for x in range(120, 700, 20)]
    drawn = np.abs(pixels.astype(int) - pixels[5, 5].astype(int)).max(axis=2) > 70
    return sorted(grid, key=lambda p: not drawn[p[1], p[0]])


@requires_browser
def test_play_hover_and_toggles(browser, tmp_path: Path) -> None:
    model = MODELS / "fourbar.yaml"
    page, log = open_page(browser, _view(model, tmp_path / "fb.html", "--motion",
                                         "quick_tour").as_uri())
    assert page.evaluate("window.linkc.data.traces.length") == 1  # the motion's trace point
    assert page.locator("#toggle-traces").is_checked()
    before = page.evaluate("window.linkc.pose().coordinates.theta1")
    page.locator("#linkc-play").click()
    page.wait_for_timeout(700)
    page.locator("#linkc-play").click()  # pause
    page.evaluate("window.linkc.idle()")
    playing = page.evaluate("window.linkc.pose()")
    theta1 = playing["coordinates"]["theta1"]
    assert theta1 != before
    # the drawn pose is the linkage's pose at the played driver value
    expected = _pose_links(model, "--set", f"theta1={theta1!r}")
    assert _difference(playing, expected) < 1e-9 * _model_size(model)
    slider = float(page.locator('input[data-variable="theta1"]').input_value())
    assert slider == pytest.approx(math.degrees(theta1) % 360, abs=0.1)
    # link names on hover
    names = set(page.evaluate("window.linkc.data.drawn"))
    found = None
    for x, y in _hover_scan(screenshot_pixels(page)):
        page.mouse.move(x, y)
        tip = page.locator("#linkc-hover")
        if tip.is_visible():
            found = tip.inner_text()
            break
    assert found in names
    page.locator("#toggle-markers").check()
    assert page.evaluate("window.linkc.data.markers.length") == 8  # 4 pairs, 2 markers each
    assert log.errors == []
    page.close()


#: a four-bar with an implicit derived parameter (solved with the loops): the page cannot
#: solve it itself and interpolates the dense table of its solved motion
IMPLICIT = ROCKER.replace("name: Rocker", "name: RockerImplicit").replace(
    "pairs:\n", "implicit:\n  - variables: [kappa]\n    equations: [\"sin(kappa) = 0.5*sin(beta)\"]"
    "\npairs:\n", 1)


@requires_browser
def test_table_page_interpolates_the_motion(browser, tmp_path: Path) -> None:
    model = _write(tmp_path, "implicit.yaml", IMPLICIT)
    page, log = open_page(browser, _view(model, tmp_path / "implicit.html").as_uri())
    assert page.evaluate("window.linkc.data.solver") == "table"
    assert len(page.evaluate("window.linkc.data.table.x")) >= 361
    for alpha in (-1.7, 0.3, 1.9):
        assert page.evaluate(f"window.linkc.set({{alpha: {alpha}}})") == {"ok": True}
        expected = _pose_links(model, "--set", f"alpha={alpha}")
        error = _difference(page.evaluate("window.linkc.pose()"), expected)
        assert error < 1e-4 * _model_size(model)
    # outside the solved motion (-120..120 deg) the table has nothing to offer
    answer = page.evaluate("window.linkc.set({alpha: 2.3})")
    assert answer["ok"] is False and "outside the solved motion" in answer["message"]
    assert log.errors == []
    page.close()

"""Every bundled model's page in a real browser: it loads without errors, its picture is
not blank and the mechanism fills a sensible part of the frame (what ``make pictures``
renders for README)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from browser import Tab, chromium, requires_browser, screenshot_pixels
from conftest import MODELS, run_cli

BACKGROUND = np.array([243, 244, 246])  # the page's background (viewer.js)
BUNDLED = sorted(p.stem for p in MODELS.glob("*.yaml"))


@pytest.fixture(scope="module")
def browser():
    if (why := __import__("browser").missing()) is not None:
        pytest.skip(why)
    with chromium() as b:
        yield b


@pytest.fixture(scope="module")
def shared_tab(browser):
    tab = Tab(browser)
    yield tab
    tab.close()


@pytest.fixture
def tab(shared_tab: Tab):
    """The module's tab: each page loaded afresh, unloaded after the test."""
    yield shared_tab
    shared_tab.blank()


def _mechanism(pixels: np.ndarray) -> np.ndarray:
    """Pixels far from the background (the floor grid's lines are not)."""
    return np.abs(pixels.astype(int) - BACKGROUND).max(axis=2) > 70


@requires_browser
@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_model_pictures(tab: Tab, tmp_path: Path, name: str) -> None:
    page_file = tmp_path / f"{name}.html"
    # --numeric: no closed-form search (the Delta's takes a minute); the page is the same
    res = run_cli(["view", str(MODELS / f"{name}.yaml"), "-o", str(page_file), "--numeric"])
    assert res.exit_code == 0, res.stderr
    page, log = tab.open(page_file.as_uri(), size=(640, 400))
    page.wait_for_timeout(150)
    with_panel = screenshot_pixels(page)
    assert page.locator("#linkc-panel").is_visible()
    assert _mechanism(with_panel).mean() > 0.01
    url = page_file.as_uri() + "#picture"
    page, picture_log = tab.open(url)
    page.wait_for_timeout(150)
    pixels = screenshot_pixels(page)
    height, width = pixels.shape[:2]
    drawn = _mechanism(pixels)
    assert drawn.mean() > 0.01, "the picture is blank"
    ys, xs = np.nonzero(drawn)
    box_w = (xs.max() - xs.min() + 1) / width
    box_h = (ys.max() - ys.min() + 1) / height
    assert max(box_w, box_h) >= 0.3 and min(box_w, box_h) >= 0.1, (box_w, box_h)
    # framed: the mechanism is inside the frame, not cut by two opposite edges
    assert not (xs.min() == 0 and xs.max() == width - 1)
    assert not (ys.min() == 0 and ys.max() == height - 1)
    assert log.errors == [] and picture_log.errors == []
    assert log.requests == [page_file.as_uri()]

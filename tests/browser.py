"""A real browser for the viewer-page tests: Debian's ``chromium`` driven by Playwright
(PyPI ``playwright``; browser downloads are impossible here, so it is launched with
``executable_path``). Both are installed by ``make test`` (tools/install-validators.sh and
the dev extra); tests marked ``requires_browser`` skip with the reason without them.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest

CHROMIUM = os.environ.get("LINKC_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def missing() -> str | None:
    """Why the browser tests cannot run, or None."""
    if importlib.util.find_spec("playwright") is None:
        return "the Python package playwright is not installed: pip install -e '.[dev]'"
    if not os.path.isfile(CHROMIUM) or not os.access(CHROMIUM, os.X_OK):
        return "Debian's chromium is not installed: run tools/install-validators.sh"
    return None


requires_browser = pytest.mark.skipif(missing() is not None, reason=str(missing()))


@contextlib.contextmanager
def chromium() -> Iterator[Any]:
    """A headless chromium (Playwright ``Browser``), closed on exit."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            yield browser
        finally:
            browser.close()


@dataclass
class PageLog:
    """What a page did: console ``errors`` and uncaught page errors, every ``request`` URL."""

    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)


def _same_origin(request: str, url: str) -> bool:
    """Whether the page at ``url`` may load ``request``: for a file only the file itself,
    otherwise anything of the same origin (scheme, host and port)."""
    if url.startswith("file:"):
        return request == url.split("#", 1)[0]
    return request.split("/", 3)[:3] == url.split("/", 3)[:3]


def open_page(browser: Any, url: str, *, block_other: bool = True,
              size: tuple[int, int] = (800, 600)) -> tuple[Any, PageLog]:
    """Open ``url`` in a new page and wait for ``window.linkc.ready``. Every request is
    logged; with ``block_other`` any request to another URL than the page's origin is
    aborted (and still logged)."""
    page = browser.new_page(viewport={"width": size[0], "height": size[1]})
    log = PageLog()
    page.on("console", lambda m: log.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: log.errors.append(f"page error: {e}"))

    def route(r: Any) -> None:
        log.requests.append(r.request.url)
        if block_other and not _same_origin(r.request.url, url):
            r.abort()
        else:
            r.continue_()

    page.route("**/*", route)
    page.goto(url)
    page.evaluate("window.linkc.ready")
    return page, log


class Tab:
    """One page (browser tab) reused for many documents: :meth:`open` loads each fresh
    (through ``about:blank``, so a fragment change is a new load too) with the same logging
    and blocking as :func:`open_page`; ``log`` is the current document's. Opening a page is
    a tenth of a second of chromium's time, so a module of page tests shares one (and
    blanks it after each test: an open viewer page draws every frame)."""

    def __init__(self, browser: Any) -> None:
        self.page = browser.new_page()
        self.log = PageLog()
        self._url = ""
        self.page.on("console",
                     lambda m: self.log.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.log.errors.append(f"page error: {e}"))
        self.page.route("**/*", self._route)

    def _route(self, r: Any) -> None:
        self.log.requests.append(r.request.url)
        if not _same_origin(r.request.url, self._url):
            r.abort()
        else:
            r.continue_()

    def open(self, url: str, size: tuple[int, int] = (800, 600)) -> tuple[Any, PageLog]:
        """Load ``url`` at viewport ``size`` and wait for ``window.linkc.ready``."""
        self.blank()
        self.log, self._url = PageLog(), url
        self.page.set_viewport_size({"width": size[0], "height": size[1]})
        self.page.goto(url)
        self.page.evaluate("window.linkc.ready")
        return self.page, self.log

    def blank(self) -> None:
        """Unload the document (a page draws continuously while it is open)."""
        self.page.goto("about:blank")

    def close(self) -> None:
        self.page.close()


def screenshot_pixels(page: Any) -> Any:
    """The page's screenshot as an (H, W, 3) uint8 array."""
    import io

    import numpy as np
    from PIL import Image

    image = Image.open(io.BytesIO(page.screenshot())).convert("RGB")
    return np.asarray(image)

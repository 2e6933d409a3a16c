"""Render every bundled model the way linkc shows it (``make pictures``).

For each ``models/*.yaml``: ``linkc view`` writes its page, Debian's chromium (through
Playwright, headless, no GPU) opens it without its control panel and the screenshot is
saved as ``docs/pictures/<model>.png`` (a small palette PNG, the pictures README shows).

    .venv/bin/python tools/pictures.py [--out docs/pictures] [--size 480x300] [MODEL ...]
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def write_page(model: Path, page: Path) -> None:
    """``linkc view MODEL -o PAGE`` in a subprocess (its errors end the run)."""
    subprocess.run([sys.executable, "-m", "linkc", "view", str(model), "-o", str(page)],
                   check=True)


def screenshot(browser, page_file: Path, size: tuple[int, int]) -> bytes:
    """The PNG of the page's picture (no panel), after the page is ready."""
    page = browser.new_page(viewport={"width": size[0], "height": size[1]})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(page_file.as_uri() + "#picture")
    page.evaluate("window.linkc.ready")
    page.wait_for_timeout(250)
    data = page.screenshot()
    page.close()
    if errors:
        raise RuntimeError(f"{page_file.name}: {errors[0]}")
    return data


def small_png(data: bytes) -> bytes:
    """``data`` as a 128-colour palette PNG (a few tens of kilobytes)."""
    from PIL import Image

    image = Image.open(io.BytesIO(data)).convert("RGB").quantize(128, dither=Image.Dither.NONE)
    out = io.BytesIO()
    image.save(out, format="PNG", optimize=True)
    return out.getvalue()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", type=Path)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "pictures")
    parser.add_argument("--size", default="480x300")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    width, height = (int(v) for v in args.size.split("x"))
    models = args.models or sorted((ROOT / "models").glob("*.yaml"))
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        for model in models:
            page_file = Path(tmp) / f"{model.stem}.html"
            write_page(model, page_file)
            target = args.out / f"{model.stem}.png"
            target.write_bytes(small_png(screenshot(browser, page_file, (width, height))))
            print(f"wrote {target.relative_to(ROOT) if target.is_relative_to(ROOT) else target}",
                  file=sys.stderr)
        browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

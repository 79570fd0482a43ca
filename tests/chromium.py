"""Headless Chromium for the browser tests: launch, load a page, read its frame back.

The browser is the system's Chromium (``apt-get install chromium``), driven by Playwright
from PyPI, drawing WebGL 2 with SwiftShader; nothing is downloaded. Where Playwright or
Chromium is missing the tests skip, except under CI (``$CI`` set), where they fail.

Run as a script, it writes the README's screenshot of the explorer::

    python tests/chromium.py docs/explorer.png
"""

from __future__ import annotations

import base64
import os
import shutil
import sys
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parents[1]
CHROMIUM_FLAGS = ("--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader")
CHROMIUM_CANDIDATES = ("/usr/lib/chromium/chromium", "chromium", "chromium-browser")


def chromium_path() -> str | None:
    """The Chromium executable (the binary itself where the Debian launcher script wraps it)."""
    override = os.environ.get("SPECSHADE_CHROMIUM")
    if override:
        return override
    for candidate in CHROMIUM_CANDIDATES:
        found = shutil.which(candidate) or (candidate if Path(candidate).is_file() else None)
        if found:
            return found
    return None


def missing(reason: str):
    """Skip the test, or fail it under CI, where every browser test must run."""
    import pytest

    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI must run the browser tests)")
    pytest.skip(reason)


def launch(playwright):
    """A headless Chromium with WebGL 2 on SwiftShader."""
    path = chromium_path()
    if path is None:
        raise FileNotFoundError("no Chromium here: apt-get install chromium")
    return playwright.chromium.launch(executable_path=path, args=list(CHROMIUM_FLAGS))


class Page:
    """A browser page that records console errors and uncaught exceptions."""

    def __init__(self, browser, width: int = 1400, height: int = 1000):
        self.page = browser.new_page(viewport={"width": width, "height": height})
        self.errors: list[str] = []
        self.warnings: list[str] = []
        self.page.on("console", self._console)
        self.page.on("pageerror", lambda error: self.errors.append(f"uncaught: {error}"))

    def _console(self, message):
        if message.type == "error":
            self.errors.append(message.text)
        elif message.type == "warning" and not (
            message.text.startswith("[.WebGL-")
            and "GL Driver Message (OpenGL, Performance" in message.text
        ):
            # Chromium's own performance notes ("GPU stall due to ReadPixels", when a busy
            # machine has not finished the frame that the page reads back) are not the
            # page's warnings; every other warning is.
            self.warnings.append(message.text)

    def close(self):
        self.page.close()


def frame_pixels(frame: dict) -> np.ndarray:
    """``(H, W, 3)`` uint8, row 0 at the top, from ``{"width", "height", "base64"}`` RGBA."""
    data = np.frombuffer(base64.b64decode(frame["base64"]), dtype=np.uint8)
    return data.reshape(frame["height"], frame["width"], 4)[:, :, :3].copy()


def open_explorer(page: Page, html_path: Path, query: str) -> dict:
    """Load the explorer from disk with ``query``; wait until it has drawn; its state."""
    page.page.goto(html_path.resolve().as_uri() + query)
    page.page.wait_for_function(
        "window.specshadeExplorer && window.specshadeExplorer.ready", timeout=60_000
    )
    return page.page.evaluate("specshadeExplorer.state")


def explorer_frame(page: Page) -> np.ndarray:
    """The explorer's current WebGL frame as 8-bit sRGB."""
    return frame_pixels(page.page.evaluate("specshadeExplorer.readPixels()"))


def share_within(a: np.ndarray, b: np.ndarray, steps: int) -> float:
    """The share of pixels whose channels all differ by at most ``steps`` of 255."""
    difference = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)
    return float(np.mean(difference <= steps))


def write_screenshot(out: Path) -> Path:
    """Write the explorer's screenshot (pow2-schlick on the teapot, n = 64) to ``out``."""
    import tempfile

    from playwright.sync_api import sync_playwright

    from specshade.analysis.explorer import write_explorer

    with tempfile.TemporaryDirectory() as folder, sync_playwright() as playwright:
        html = write_explorer(folder)
        browser = launch(playwright)
        page = Page(browser, 1280, 820)
        open_explorer(page, html, "?method=pow2-schlick&n=64&scene=teapot&view=approximation")
        if page.errors:
            raise RuntimeError(f"the explorer logged errors: {page.errors}")
        out.parent.mkdir(parents=True, exist_ok=True)
        page.page.screenshot(path=str(out), clip={"x": 0, "y": 0, "width": 1280, "height": 820})
        browser.close()
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else REPOSITORY / "docs" / "explorer.png"
    print(write_screenshot(target))

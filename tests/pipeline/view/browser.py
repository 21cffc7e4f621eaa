"""Headless Chromium (Debian's, driven by Playwright) for the view's tests and for the
documentation's screenshot: a page opened on a local address, its console errors collected, its
pixels read back."""

from __future__ import annotations

import contextlib
import io
import shutil
import time

import numpy as np

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
VIEWPORT = {"width": 1280, "height": 800}
SCENE = (slice(160, 800), slice(0, 860))
"""Rows and columns of the screenshot that show the 3-D scene only (left of the panel,
below the software-rendering notice)."""


@contextlib.contextmanager
def chromium_page(url: str):
    """A page of headless Chromium at ``url``, with ``page.errors``: console errors and
    uncaught exceptions, as text."""
    from playwright.sync_api import sync_playwright

    executable = shutil.which("chromium")
    assert executable, "the view's tests need Debian's chromium (tools/test installs it)"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport=VIEWPORT)
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.errors = errors
            page.goto(url)
            page.wait_for_selector("canvas", timeout=60_000)
            yield page
        finally:
            browser.close()


def pixels(page) -> np.ndarray:
    """The page as an (H, W, 3) array of RGB."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)


def settled(page, seconds: float = 1.5, timeout: float = 30.0) -> np.ndarray:
    """The page's pixels once two screenshots ``seconds`` apart agree in the scene (the
    renderer is software: a frame can take a while)."""
    deadline = time.monotonic() + timeout
    last = pixels(page)
    while time.monotonic() < deadline:
        page.wait_for_timeout(seconds * 1000)
        now = pixels(page)
        if changed(last, now) == 0:
            return now
        last = now
    return last


def changed(a: np.ndarray, b: np.ndarray) -> int:
    """Pixels of the scene that differ between two screenshots."""
    return int(np.count_nonzero(np.any(a[SCENE] != b[SCENE], axis=-1)))


def drawn(image: np.ndarray) -> int:
    """Distinct colours in the scene: a blank canvas has one."""
    scene = image[SCENE].reshape(-1, 3)
    return len(np.unique(scene[:, 0] * 65536 + scene[:, 1] * 256 + scene[:, 2]))


def coloured(image: np.ndarray, box: dict, rgb: tuple[int, int, int], within: int = 40) -> int:
    """Pixels inside ``box`` (a Playwright bounding box) within ``within`` of colour ``rgb``
    in every channel."""
    x0, y0 = int(box["x"]), int(box["y"])
    region = image[y0:y0 + int(box["height"]), x0:x0 + int(box["width"])]
    return int(np.count_nonzero(np.all(np.abs(region - np.array(rgb)) <= within, axis=-1)))

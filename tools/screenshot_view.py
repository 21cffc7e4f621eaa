"""The documentation's picture of the 3-D view, made with the view tests' own tooling: 12 s of the
take-off rotation recorded in this process, replayed in the view, the time set to 9 s (the
rotation), photographed in headless Chromium.

    .venv/bin/python tools/screenshot_view.py [--out docs/images/view.png] [--at S]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.chain.recorded_motion import read_motion  # noqa: E402
from pipeline.view.page import ViewPage  # noqa: E402
from pipeline.view.timeline import Timeline  # noqa: E402
from robot.cell import load_cell  # noqa: E402
from robot.link.ports import free_port  # noqa: E402
from tests.pipeline.view.browser import chromium_page, settled  # noqa: E402
from tests.pipeline.view.recorded import record  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images" / "view.png")
    parser.add_argument("--at", type=float, default=9.0, help="time shown [s]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        database = Path(directory) / "run.db"
        record(database, seconds=12.0)
        motion = read_motion(database)
    timeline = Timeline.of(motion.t, motion.axes, motion.sensed_aircraft, motion.sensed_simulator)
    with ViewPage(load_cell(), port=free_port()) as page:
        page.replay(timeline, "run 1: takeoff-rotation")
        page.slider.value = args.at
        page.show(args.at)
        with chromium_page(page.url) as browser:
            settled(browser, seconds=1.0, timeout=20.0)
            notice = browser.locator(".mantine-Notification-closeButton")
            if notice.count():
                notice.first.click()
            settled(browser, seconds=1.0, timeout=20.0)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            browser.screenshot(path=str(args.out))
            if browser.errors:
                raise SystemExit(f"console errors: {browser.errors}")
    print(f"view at t = {args.at:.1f} s -> {args.out}")


if __name__ == "__main__":
    main()

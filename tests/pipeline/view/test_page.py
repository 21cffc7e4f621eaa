"""The view's page in headless Chromium: a recorded run replayed (the 3-D scene draws, the
slider moves the robot, the plots show, no console error)."""

from __future__ import annotations

import pytest

from pipeline.chain.recorded_motion import read_motion
from pipeline.view.page import ViewPage
from pipeline.view.timeline import Timeline
from robot.cell import load_cell
from robot.link.launcher import free_port
from tests.pipeline.view.browser import changed, chromium_page, coloured, drawn, settled
from tests.pipeline.view.recorded import record

pytestmark = [pytest.mark.jsbsim, pytest.mark.browser]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("view") / "run.db"
    record(path, seconds=12.0)
    return read_motion(path)


def test_the_replay_draws_and_follows_the_slider(recording):
    timeline = Timeline.of(recording.t, recording.axes, recording.sensed_aircraft,
                           recording.sensed_simulator)
    with ViewPage(load_cell(), port=free_port()) as page:
        page.replay(timeline, "takeoff-rotation")
        with chromium_page(page.url) as browser:
            first = settled(browser)
            assert drawn(first) > 200, "the 3-D canvas draws"
            drawn_before = page.drawn
            slider = browser.locator("[role=slider]").first
            slider.focus()
            slider.press("End")  # the slider's end: the last frame
            browser.wait_for_function("() => true")
            for _ in range(100):
                if page.drawn > drawn_before and page._shown == pytest.approx(12.0, abs=0.02):
                    break
                browser.wait_for_timeout(100)
            assert float(page.slider.value) == pytest.approx(12.0, abs=0.02)
            last = settled(browser)
            # The robot moved: the cabin pitched by about 11 degrees over the take-off roll.
            assert changed(first, last) > 2000
            # The plots: the sensed channels in the open tab, the first two on screen, each
            # with its aircraft and simulator curves and the red line at the time shown.
            plots = browser.locator(".uplot canvas")
            assert plots.count() >= 6
            for k in range(2):
                box = plots.nth(k).bounding_box()
                assert box and box["width"] > 100 and box["height"] > 50
                for colour in ((76, 114, 176), (221, 132, 82), (214, 39, 40)):
                    assert coloured(last, box, colour, within=30) > 30, (k, colour)
            assert browser.errors == []

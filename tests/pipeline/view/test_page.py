"""The view's page in headless Chromium: a recorded run replayed (the 3-D scene draws, the
slider moves the robot, the plots show, no console error)."""

from __future__ import annotations

import pytest

from pipeline.chain.recorded_motion import read_motion
from pipeline.view.page import ViewPage
from pipeline.view.timeline import Timeline
from robot.cell import load_cell
from robot.link.ports import free_port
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


def _wait(condition, seconds: float = 10.0) -> bool:
    import time

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return False


def test_play_runs_at_the_wall_clocks_speed(recording):
    """Playing, the time shown is the wall time since play began (a clock the test sets),
    from where the slider was put, before playing or while; at the end it stops."""
    timeline = Timeline.of(recording.t, recording.axes, recording.sensed_aircraft,
                           recording.sensed_simulator)
    wall = [100.0]
    with ViewPage(load_cell(), port=free_port()) as page:
        page.replay(timeline, "takeoff-rotation")
        page._clock = lambda: wall[0]
        page.playing = True
        assert _wait(lambda: page.anchor == (0.0, 100.0))
        wall[0] = 102.5
        assert _wait(lambda: page._played == pytest.approx(2.5))
        assert float(page.slider.value) == pytest.approx(2.5, abs=1 / 60)
        page.playing = False  # paused, moved by hand, played again: from there
        assert _wait(lambda: page.anchor is None)
        page.slider.value = 6.0
        page.playing = True
        assert _wait(lambda: page.anchor == (6.0, 102.5))
        wall[0] = 103.5
        assert _wait(lambda: page._played == pytest.approx(7.0))
        with page._playing:  # moved by hand while playing (between two of the player's steps)
            page.slider.value = 3.0
        assert _wait(lambda: page.anchor == (3.0, 103.5))
        wall[0] = 104.0
        assert _wait(lambda: page._played == pytest.approx(3.5))
        wall[0] = 200.0
        assert _wait(lambda: not page.playing)
        assert page._played == pytest.approx(12.0)

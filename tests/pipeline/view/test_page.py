"""The view's page in headless Chromium: a recorded run replayed (the 3-D scene draws, the
slider moves the robot, the plots show, no console error)."""

from __future__ import annotations

import pytest

from pipeline.chain.recorded_motion import read_motion
from pipeline.view.page import ViewPage
from pipeline.view.timeline import Timeline
from robot.cell import load_cell
from robot.link.launcher import free_port
from tests.pipeline.view.browser import changed, chromium_page, drawn, pixels, settled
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
            # The plots: six sensed channels in the open tab, each drawn.
            plots = browser.locator(".uplot canvas")
            assert plots.count() >= 6
            for k in range(6):
                box = plots.nth(k).bounding_box()
                assert box and box["width"] > 100 and box["height"] > 50
            assert browser.errors == []


@pytest.mark.hil
def test_the_live_page_follows_a_scripted_flight(tmp_path):
    """A 12 s live flight with a scripted pilot feeding the page: once the page has loaded,
    the robot drawn in the browser moves while the flight runs."""
    import threading

    from pipeline.chain.live import live
    from pipeline.chain.motion_chain import MotionChain
    from pipeline.chain.scripted_pilot import ScriptedPilot
    from pipeline.cli.view import follower
    from pipeline.cueing.config import load_config
    from pipeline.cueing.washouts.registry import make_stage
    from robot.model.kinematics import RobotModel
    from robot.motion.stage import RobotMotionStage

    cell = load_cell()
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(RobotModel(cell)))
    pilots, outcomes, failures = [], [], []
    with ViewPage(cell, port=free_port()) as page:
        on_frame = follower(page, "live")

        def fly() -> None:
            try:
                outcomes.append(live(chain, "c172p", "LROP/08R", 12.0, tmp_path,
                                     threading.Event(), on_frame=on_frame,
                                     on_started=lambda link: pilots.append(
                                         ScriptedPilot(link, commands=()).start())))
            except Exception as exc:  # reported by the test's thread
                failures.append(exc)
            finally:
                for pilot in pilots:
                    pilot.stop()

        flight = threading.Thread(target=fly, name="live-flight")
        try:
            with chromium_page(page.url) as browser:

                def at(t: float):
                    while page.timeline.span()[1] < t and flight.is_alive():
                        browser.wait_for_timeout(100)
                    return page.drawn, pixels(browser)

                # Loaded and drawn at neutral before the flight starts (a software
                # renderer's first frames take a while).
                assert drawn(settled(browser, seconds=1.0, timeout=20.0)) > 200
                flight.start()
                drawn_early, early = at(4.0)
                drawn_late, late = at(9.0)
                assert drawn_late > drawn_early and changed(early, late) > 2000
                assert browser.errors == []
        finally:
            if flight.ident is not None:
                flight.join(timeout=60)
    assert not failures and outcomes and outcomes[0].controller_faults == 0

"""A flight followed in the view from a process of its own: every frame written reaches
the page in order, the page in headless Chromium moves with a scripted live flight, and
the view's process ends with the view."""

from __future__ import annotations

import threading
import time
import types

import numpy as np
import pytest

from pipeline.errors import ViewError
from pipeline.view.live_feed import LiveView, _Ring
from robot.cell import load_cell
from robot.link.ports import free_port
from tests.pipeline.view.browser import changed, chromium_page, drawn, pixels, settled


def test_the_ring_wraps_and_a_slow_reader_skips_ahead():
    """The writer's rows read back in order; a reader more than the ring behind gets the
    newest frames, then everything new."""
    from multiprocessing import shared_memory

    view = LiveView.__new__(LiveView)  # the writer's side alone, no process
    view._capacity, view.lost = 5, None
    view._process = types.SimpleNamespace(is_alive=lambda: True)
    shm = shared_memory.SharedMemory(create=True, size=16 + 8 * 20 * 5)
    try:
        view._ring, view._written = _Ring(shm, 5), 0
        view._ring.header[:] = 0
        for k in range(12):
            view.append(k / 60, np.full(7, k), np.full(6, -k), np.full(6, 2 * k))
        ring = view._ring
        assert ring.header[0] == 12
        rows, read = ring.take(0)  # twelve written, five slots: the newest four
        assert read == 12 and (rows[:, 0] * 60).round().tolist() == [8, 9, 10, 11]
        for row in rows:
            k = round(row[0] * 60)
            assert (row[1:8] == k).all() and (row[8:14] == -k).all() and (row[14:20] == 2 * k).all()
        view.append(12 / 60, np.full(7, 12), np.full(6, -12), np.full(6, 24))
        view.append(13 / 60, np.full(7, 13), np.full(6, -13), np.full(6, 26))
        rows, read = ring.take(read)
        assert read == 14 and (rows[:, 1]).tolist() == [12, 13]
        assert ring.take(read)[0].shape == (0, 20)
        ring.release()
    finally:
        shm.close()
        shm.unlink()


def test_a_view_whose_process_is_killed_mid_flight_is_said_once_and_left(capsys):
    """The view's process killed while frames are written: within a second of frames the
    flight's side sees it, says so on one line of stderr, keeps the reason as an event for
    the recording and writes no more; the flight's frames go on being taken."""
    from pipeline.cli.view import follower

    cell = load_cell()
    with LiveView(cell, "127.0.0.1", free_port(), "live") as view:
        feed = follower(view)
        view._process.kill()
        view._process.join(timeout=10)
        for k in range(130):
            view.append(k / 60, cell.neutral, np.zeros(6), np.zeros(6))
        written = int(view._ring.header[0])
        events = feed.events()
    lines = [line for line in capsys.readouterr().err.splitlines() if "view" in line]
    assert len(lines) == 1 and "3-D view's process ended (exit -9)" in lines[0]
    assert written <= 61  # nothing written for a process that is gone
    assert len(events) == 1 and events[0][1] == "view" and "exit -9" in events[0][2]


def test_an_address_the_view_cannot_serve_is_a_view_error():
    with pytest.raises(ViewError, match="cannot serve the view on no-such-host.invalid"):
        LiveView(load_cell(), "no-such-host.invalid", free_port(), "live")


@pytest.mark.jsbsim
@pytest.mark.hil
@pytest.mark.browser
def test_the_live_page_follows_a_scripted_flight(tmp_path):
    """A 12 s live flight with a scripted pilot feeding the view's process: once the page
    has loaded at neutral, the robot drawn in the browser moves with the flight."""
    from pipeline.chain.motion_chain import MotionChain
    from pipeline.cli.view import follower
    from pipeline.cueing.config import load_config
    from pipeline.cueing.washouts.registry import make_stage
    from pipeline.live.flight import live
    from pipeline.live.scripted_pilot import ScriptedPilot
    from robot.model.kinematics import RobotModel
    from robot.motion.stage import RobotMotionStage

    cell = load_cell()
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(RobotModel(cell)))
    pilots, outcomes, failures, flown = [], [], [], []
    with LiveView(cell, "127.0.0.1", free_port(), "live") as view:
        feed = follower(view)

        def on_frame(frame) -> None:
            feed(frame)
            flown.append(frame.t)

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
            with chromium_page(view.url) as browser:

                def at(t: float):
                    while (not flown or flown[-1] < t) and flight.is_alive():
                        browser.wait_for_timeout(100)
                    return pixels(browser)

                # Loaded and drawn at neutral before the flight starts (a software
                # renderer's first frames take a while).
                neutral = settled(browser, seconds=1.0, timeout=20.0)
                assert drawn(neutral) > 200
                flight.start()
                moved = at(6.0)  # the aircraft accelerating down the runway: the robot moves
                # A busy host's software renderer can be seconds behind: look again, for up
                # to a minute (the page keeps the flight's last frame after it has ended).
                deadline = time.monotonic() + 60
                while changed(neutral, moved) <= 2000 and time.monotonic() < deadline:
                    browser.wait_for_timeout(500)
                    moved = pixels(browser)
                assert changed(neutral, moved) > 2000
                assert browser.errors == []
        finally:
            if flight.ident is not None:
                flight.join(timeout=60)
        process = view._process
    assert not process.is_alive()
    assert not failures and outcomes and outcomes[0].controller_faults == 0

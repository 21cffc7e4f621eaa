"""``robocue live``: a pilot-in-the-loop flight in real time through the whole chain.

JSBSim at 60 Hz of wall time, the pilot's controls from a source of
:mod:`pipeline.live.control_sources`; cueing and robot motion in this process; the bridge
and the mock controller as their own processes (the real controller's 4 ms clock). Commands
in the controls message:

- ``pause``: the aircraft freezes; the head is brought back to neutral by the robot stage
  (IK, collision filter, Ruckig: a smooth, limited motion);
- ``resume``: the flight goes on, the washout starting again in the steady state of the
  frozen aircraft (no jump);
- ``reset``: back to the runway threshold, the head to neutral, paused until ``resume``.

A sample the input guard refuses (NaN or an absurd value from the flight model) is never
flown on: the aircraft is held at its last good sample, paused, the event recorded, and
only ``reset`` (a fresh flight model) lets the flight go on.

Controls that do not decode or arrive out of range are refused (counted, the last good
ones stay); without any, the aircraft sits on the runway at idle with the brakes on.

Frame 0 is the aircraft at the threshold as the flight model starts it; a flight of S
seconds has ``S × 60 + 1`` frames. Each frame's sample carries the live flight's clock
(``frame / 60`` [s] from the start, pauses and resets included) as its time, so that
everything recorded or shown of a live flight runs on one clock; the aircraft's own state
stands still while paused. Each frame goes to ``on_frame`` as a :class:`LiveFrame` (the 3-D
view and the recording take it there) before the next is flown.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aircraft.errors import FlightDiverged
from aircraft.flight_model import FRAME_DT, Controls, InitialCondition
from aircraft.frame_clock import FrameClock
from aircraft.guard import SampleGuard
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.runway import runway
from aircraft.sample import AircraftSample
from pipeline.chain.motion_chain import ChainFrame, MotionChain, observer_events
from pipeline.cueing.head_cue import HeadCue
from pipeline.live.control_sources import ZenohControls
from robot.link.command_publisher import JointCommandPublisher
from robot.link.launcher import LaunchSettings, LinkProcesses
from robot.link.realtime import favoured, release_realtime, request_realtime

LIVE_PRIORITY = 40
"""SCHED_FIFO priority of the live frame loop where allowed (the EGM threads run at 50)."""
LIVE_NICE = -10
"""Nice value of the flight process's other threads during the loop, where allowed: with a
browser drawing the 3-D view on the same two CPUs, 2 and 3 late frames in 60 s (worst
2.5 ms) against 4 and 11 (worst 7.8 and 116.8 ms) without (``tools/bench_live.py``)."""


@dataclass
class LiveOutcome:
    frames: int
    late_frames: int
    worst_late_s: float
    controls_received: int
    controls_refused: int
    pauses: int
    resets: int
    controller_faults: int
    bridge_state: str
    divergences: int = 0
    diverged: bool = False
    """Whether the flight ended held after a divergence (never reset)."""


@dataclass(frozen=True, slots=True)
class LiveFrame:
    """One frame of a live flight: its index and time on the flight's clock [s], whether
    it was paused, the controls it was flown with (None for frame 0 and paused frames:
    the aircraft was not flown), and the frame through the chain (while paused, the
    neutral head cue the robot stage was given, nothing sensed of the simulator)."""

    index: int
    t: float
    paused: bool
    controls: Controls | None
    chain: ChainFrame


_ZERO = np.zeros(3)
_UNSENSED = np.full(6, np.nan)


def held_cue(t: float) -> HeadCue:
    """The cue of a paused frame: the neutral head, no motion, the frozen aircraft sensing
    nothing; what the simulator's pilot senses on the way back is not modelled (NaN)."""
    return HeadCue(t, _ZERO, _ZERO, _ZERO, _ZERO, _ZERO, _ZERO, _ZERO, _ZERO,
                   _ZERO, _ZERO, _ZERO, _ZERO, np.zeros(6), _UNSENSED, True)


class _Aircraft:
    """The flight model of a live flight, reset to the threshold on demand; every sample
    through the input guard (:class:`aircraft.guard.SampleGuard`)."""

    def __init__(self, aircraft: str, initial: InitialCondition, factory):
        self.name, self.initial, self._factory = aircraft, initial, factory
        self.guard = SampleGuard()
        self.model = factory(aircraft)
        try:
            self.sample = self.guard.check(self.model.start(initial))
        except BaseException:
            self.model.close()
            raise

    def reset(self) -> None:
        # A fresh flight model at the threshold (JSBSim does not trim again in place).
        self.model.close()
        self.model = self._factory(self.name)
        self.sample = self.guard.check(self.model.start(self.initial))

    def step(self, controls: Controls) -> float:
        """Flies one frame; returns what it cost [s]. A sample the guard refuses raises
        :class:`FlightDiverged` and leaves the last good one as the sample."""
        started = time.perf_counter()
        sample = self.model.step(controls)
        cost = time.perf_counter() - started
        self.sample = self.guard.check(sample)
        return cost


@dataclass
class _State:
    """What the pilot's commands and the guard have made of the flight so far."""

    paused: bool = False
    diverged: bool = False
    pauses: int = 0
    resets: int = 0
    divergences: int = 0


def _command(command: str, state: _State, flight: _Aircraft, chain: MotionChain, t: float,
             recording) -> None:
    """One of the pilot's commands at ``t`` [s]; those that apply recorded as events."""
    if command == "pause" and not state.paused:
        state.paused, state.pauses = True, state.pauses + 1
    elif command == "resume" and state.paused and state.diverged:
        command = "resume refused: the flight model diverged; reset to fly on"
    elif command == "resume" and state.paused:
        state.paused = False
        chain.resume(dataclasses.replace(flight.sample, t=t))
    elif command == "reset":
        state.paused, state.resets = True, state.resets + 1
        try:
            flight.reset()
            state.diverged = False
        except FlightDiverged as exc:  # the fresh model's first sample refused: still held
            state.diverged, state.divergences = True, state.divergences + 1
            command = f"reset, refused: {exc}"
    else:
        return
    if recording is not None:
        recording.event(t, "pilot", command)


def live(chain: MotionChain, aircraft: str, runway_ident: str, seconds: float | None,
         directory: Path, stop: threading.Event, controls_source=None,
         on_frame: Callable[[LiveFrame], None] | None = None, on_started=None,
         link_file: Path | None = None, recording=None,
         model_factory=JSBSimFlightModel) -> LiveOutcome:
    """Flies live until ``stop`` is set or ``seconds`` have passed. ``on_started(link)``
    is called once the bridge and the controller serve (a scripted pilot starts there); they
    start from the link file ``link_file`` (None: the shipped one). ``recording``
    (a :class:`pipeline.live.recording.LiveRecording`) records the flight, ended as
    failed with the reason whatever goes wrong once it has begun. ``model_factory`` makes
    the flight model for an aircraft name (JSBSim; tests give a mock)."""
    rw = runway(runway_ident)
    lat, lon = rw.to_geodetic(0.0, 0.0)
    initial = InitialCondition(lat=lat, lon=lon, terrain_msl=rw.elevation, heading=rw.course)
    clock = FrameClock(FRAME_DT, realtime=True)
    last = None if seconds is None else int(np.ceil(seconds / FRAME_DT - 1e-9))
    # The bridge guards, and the mock controller plays, the cell the chain plans for.
    settings = LaunchSettings(link=link_file, cell=Path(chain.robot.model.cell.source).resolve(),
                              lockstep=False)
    with LinkProcesses(directory, settings) as link:
        flight = _Aircraft(aircraft, initial, model_factory)
        state, frames, publisher, prioritised = _State(), 0, None, False
        stack = contextlib.ExitStack()
        publishing = chain.publish
        try:
            source = controls_source or ZenohControls(flight.model.engines)
            link.watch(link.keys.pilot_controls, source.on_sample)
            if recording is not None:
                recording.begin(f"live {runway_ident}", aircraft, link)
            publisher = JointCommandPublisher(link.open_session("motion"), link.keys, "live")
            chain.publish = publisher.put  # inside the chain: its cost is the frame's
            chain.reset(flight.sample)
            if on_started is not None:
                on_started(link)
            # The frame loop before every ordinary thread (below the EGM threads, at 50).
            prioritised = request_realtime(LIVE_PRIORITY, "live")
            # The threads that share the interpreter's lock with it, ahead of other programs.
            stack.enter_context(favoured(LIVE_NICE))
            while not stop.is_set() and (last is None or frames <= last):
                clock.wait()
                t, flown, cost = frames * FRAME_DT, None, 0.0
                if frames:
                    controls, commands = source.take()
                    for command in commands:
                        _command(command, state, flight, chain, t, recording)
                    if not state.paused:
                        try:
                            cost, flown = flight.step(controls), controls
                        except FlightDiverged as exc:
                            state.paused, state.diverged = True, True
                            state.divergences += 1
                            if recording is not None:
                                recording.event(t, "diverged", f"{exc}; held and paused "
                                                "until reset")
                sample: AircraftSample = dataclasses.replace(flight.sample, t=t)
                # Frozen: the head goes back to neutral through the robot stage.
                frame = chain.hold(sample, held_cue(t)) if state.paused else chain.step(sample, cost)
                live_frame = LiveFrame(frames, t, state.paused, flown, frame)
                if recording is not None:
                    recording.frame(live_frame)
                if on_frame is not None:
                    on_frame(live_frame)
                frames += 1
                link.check_alive()
        except BaseException as exc:
            if recording is not None:
                recording.fail(frames * FRAME_DT, exc)
            raise
        finally:
            stack.close()
            if prioritised:
                release_realtime()
            chain.publish = publishing
            if publisher is not None:
                publisher.undeclare()
            flight.model.close()
        time.sleep(0.3)
        report = clock.report()
        controller = link.controller_status
        outcome = LiveOutcome(frames, report.late, report.worst_late, source.received,
                              source.refused, state.pauses, state.resets,
                              controller.faults if controller else -1,
                              link.bridge_status.state if link.bridge_status else "?",
                              state.divergences, state.diverged)
        if recording is not None:
            recording.finish(outcome, chain.robot.events, observer_events(on_frame))
        return outcome

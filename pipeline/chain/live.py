"""``robocue live``: a pilot-in-the-loop flight in real time through the whole chain.

JSBSim at 60 Hz of wall time, the pilot's controls from the Zenoh key ``pilot/controls``
(any cockpit hardware can publish them), from a joystick (SDL2 through pygame) or the
keyboard; cueing and robot motion in this process; the bridge and the mock controller as
their own processes (the real controller's 4 ms clock). Commands in the controls message:

- ``pause``: the aircraft freezes; the head is brought back to neutral by the robot stage
  (IK, collision filter, Ruckig: a smooth, limited motion);
- ``resume``: the flight goes on, the washout starting again in the steady state of the
  frozen aircraft (no jump);
- ``reset``: back to the runway threshold, the head to neutral, paused until ``resume``.

Controls that do not decode or arrive out of range are refused (counted, the last good
ones stay); without any, the aircraft sits on the runway at idle with the brakes on.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aircraft.flight_model import FRAME_DT, Controls, InitialCondition
from aircraft.frame_clock import FrameClock
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.runway import runway
from pipeline.chain.motion_chain import MotionChain
from pipeline.errors import ControlsError
from robot.errors import MessageError
from robot.link.command_publisher import JointCommandPublisher
from robot.link.launcher import LaunchSettings, LinkProcesses
from robot.link.messages import PilotControls, decode
from robot.link.realtime import release_realtime, request_realtime

LIVE_PRIORITY = 40
"""SCHED_FIFO priority of the live frame loop where allowed (the EGM threads run at 50)."""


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


class ZenohControls:
    """The newest pilot controls from ``pilot/controls``; commands queued in order."""

    def __init__(self, engines: int):
        self.engines = engines
        self.controls = Controls(throttle=(0.0,) * engines, brakes=1.0)
        self.commands: list[str] = []
        self.received = 0
        self.refused = 0
        self._lock = threading.Lock()

    def on_sample(self, sample) -> None:
        try:
            message = decode(PilotControls, sample.payload.to_bytes())
            throttle = tuple(message.throttle) or (0.0,)
            if len(throttle) == 1 and self.engines > 1:
                throttle = throttle * self.engines
            controls = Controls(elevator=message.elevator, aileron=message.aileron,
                                rudder=message.rudder, steer=message.steer,
                                throttle=throttle[: self.engines], flaps=message.flaps,
                                gear_down=message.gear_down, brakes=message.brakes)
        except (MessageError, ValueError, TypeError):
            with self._lock:
                self.refused += 1
            return
        with self._lock:
            self.received += 1
            self.controls = controls
            if message.command in ("pause", "resume", "reset"):
                self.commands.append(message.command)

    def take(self) -> tuple[Controls, list[str]]:
        with self._lock:
            commands, self.commands = self.commands, []
            return self.controls, commands


def live(chain: MotionChain, aircraft: str, runway_ident: str, seconds: float | None,
         directory: Path, stop: threading.Event, controls_source=None,
         on_frame=None, on_started=None, link_file: Path | None = None) -> LiveOutcome:
    """Flies live until ``stop`` is set or ``seconds`` have passed. ``on_started(link)``
    is called once the bridge and the controller serve (a scripted pilot starts there); they
    start from the link file ``link_file`` (None: the shipped one)."""
    rw = runway(runway_ident)
    lat, lon = rw.to_geodetic(0.0, 0.0)
    initial = InitialCondition(lat=lat, lon=lon, terrain_msl=rw.elevation, heading=rw.course)
    clock = FrameClock(FRAME_DT, realtime=True)
    model = JSBSimFlightModel(aircraft)
    with LinkProcesses(directory, LaunchSettings(link=link_file, lockstep=False)) as link:
        sample = model.start(initial)
        source = controls_source or ZenohControls(model.engines)
        link.watch(link.keys.pilot_controls, source.on_sample)
        publisher = JointCommandPublisher(link.session, link.keys, "live")
        paused, pauses, resets, frames = False, 0, 0, 0
        chain.reset(sample)
        if on_started is not None:
            on_started(link)
        # The frame loop before every ordinary thread (below the EGM threads, at 50).
        prioritised = request_realtime(LIVE_PRIORITY, "live")
        try:
            while not stop.is_set() and (seconds is None or frames * FRAME_DT < seconds):
                clock.wait()
                controls, commands = source.take()
                for command in commands:
                    if command == "pause" and not paused:
                        paused, pauses = True, pauses + 1
                    elif command == "resume" and paused:
                        paused = False
                        chain.resume(sample)
                    elif command == "reset":
                        # A fresh flight model at the threshold (JSBSim does not trim again
                        # in place); paused until resumed.
                        model.close()
                        model = JSBSimFlightModel(aircraft)
                        sample, paused, resets = model.start(initial), True, resets + 1
                started = time.perf_counter()
                if not paused:
                    sample = model.step(controls)
                t = frames * FRAME_DT
                flight = time.perf_counter() - started
                if paused:
                    # Frozen: the head goes back to neutral through the robot stage.
                    motion = chain.robot.step(t, np.zeros(3), np.eye(3))
                else:
                    motion = chain.step(sample, flight).motion
                publisher.put(motion.command)
                if on_frame is not None:
                    on_frame(frames, paused)
                frames += 1
                link.check_alive()
        finally:
            if prioritised:
                release_realtime()
            publisher.undeclare()
            model.close()
        time.sleep(0.3)
        report = clock.report()
        controller = link.controller_status
        return LiveOutcome(frames, report.late, report.worst_late, source.received,
                           source.refused, pauses, resets,
                           controller.faults if controller else -1,
                           link.bridge_status.state if link.bridge_status else "?")




class PygameControls:
    """Pilot controls from a joystick (SDL2 through pygame) or, without one, the keyboard
    (arrows: elevator and aileron; A/D: rudder; W/S: throttle up/down; B: brakes held;
    F: flaps step; P: pause, R: resume, X: reset). Polled once a frame."""

    def __init__(self, engines: int):
        try:
            import pygame
        except ImportError:
            raise ControlsError("--controls joystick/keyboard needs pygame "
                               "(pip install pygame)") from None
        self._pygame = pygame
        pygame.init()
        pygame.joystick.init()
        self.engines = engines
        self._stick = pygame.joystick.Joystick(0) if pygame.joystick.get_count() else None
        if self._stick is None:
            pygame.display.set_mode((320, 80))
            pygame.display.set_caption("robocue live: keyboard controls")
        self._throttle, self._flaps = 0.0, 0.0
        self.received, self.refused = 0, 0

    def on_sample(self, _sample) -> None:
        """Controls come from the device; Zenoh controls are ignored."""

    def take(self) -> tuple[Controls, list[str]]:
        pygame = self._pygame
        commands = []
        for event in pygame.event.get():
            if event.type == pygame.KEYDOWN:
                key = {pygame.K_p: "pause", pygame.K_r: "resume", pygame.K_x: "reset"}.get(event.key)
                if key:
                    commands.append(key)
                if event.key == pygame.K_f:
                    self._flaps = 0.0 if self._flaps >= 1.0 else min(1.0, self._flaps + 0.25)
        if self._stick is not None:
            axis = self._stick.get_axis
            elevator, aileron = axis(1), axis(0)
            rudder = -axis(3) if self._stick.get_numaxes() > 3 else 0.0
            self._throttle = (1.0 - axis(2)) / 2 if self._stick.get_numaxes() > 2 else self._throttle
            brakes = 1.0 if self._stick.get_numbuttons() and self._stick.get_button(0) else 0.0
        else:
            keys = pygame.key.get_pressed()
            elevator = (keys[pygame.K_UP] - keys[pygame.K_DOWN]) * 0.5
            aileron = (keys[pygame.K_RIGHT] - keys[pygame.K_LEFT]) * 0.5
            rudder = (keys[pygame.K_a] - keys[pygame.K_d]) * 0.5
            self._throttle = min(1.0, max(0.0, self._throttle
                                          + (keys[pygame.K_w] - keys[pygame.K_s]) * 0.01))
            brakes = 1.0 if keys[pygame.K_b] else 0.0
        self.received += 1
        clip = lambda v: max(-1.0, min(1.0, float(v)))  # noqa: E731 - one line, used four times
        return Controls(elevator=clip(elevator), aileron=clip(aileron), rudder=clip(rudder),
                        throttle=(self._throttle,) * self.engines, flaps=self._flaps,
                        brakes=brakes), commands

"""Where a live flight's pilot controls come from: the Zenoh key ``pilot/controls`` (any
cockpit hardware can publish them) or a joystick or the keyboard (SDL2 through pygame).
Each source keeps the newest controls and queues the commands (pause, resume, reset) in
order; the live loop takes both once a frame."""

from __future__ import annotations

import threading

from aircraft.flight_model import Controls
from pipeline.errors import ControlsError
from robot.errors import MessageError
from robot.link.messages import PilotControls, decode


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

"""Keyboard controls of robocue live through pygame (SDL2), on SDL's dummy video driver:
the keys map to the controls and to pause, resume and reset."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import pygame  # noqa: E402

from pipeline.live.control_sources import PygameControls  # noqa: E402


def test_keys_become_commands_and_controls():
    controls = PygameControls(engines=1)
    try:
        for key in (pygame.K_p, pygame.K_r, pygame.K_x, pygame.K_f):
            pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=key))
        values, commands = controls.take()
        assert commands == ["pause", "resume", "reset"]
        assert values.flaps == 0.25 and values.throttle == (0.0,) and values.brakes == 0.0
        assert -1 <= values.elevator <= 1 and controls.received == 1
    finally:
        pygame.quit()

"""Runs the phases of a scenario one after the other."""

from __future__ import annotations

from aircraft.flight_model import Controls
from aircraft.guidance.base import GuidanceContext, Phase
from aircraft.sample import AircraftSample


class Guidance:
    """Runs the phases of a scenario in order; ``done`` once the last one has finished."""

    def __init__(self, ctx: GuidanceContext, phases: list[Phase]):
        self.ctx = ctx
        self.phases = phases
        self._index = -1
        self._controls: Controls | None = None
        self.log: list[tuple[float, str]] = []
        """(time [s], phase name) of every phase start."""

    @property
    def done(self) -> bool:
        return self._index >= len(self.phases)

    @property
    def phase(self) -> Phase | None:
        return self.phases[self._index] if 0 <= self._index < len(self.phases) else None

    def start(self, s: AircraftSample, trim: Controls) -> None:
        self._controls = trim
        self._next(s)

    def _next(self, s: AircraftSample) -> None:
        self._index += 1
        if self._index < len(self.phases):
            phase = self.phases[self._index]
            phase.begin(self.ctx, s, self._controls)
            self.log.append((s.t, phase.name))

    def step(self, s: AircraftSample) -> Controls:
        """Controls for the next frame; advances to the next phase when one finishes."""
        while not self.done and self.phases[self._index].finished(self.ctx, s):
            self._next(s)
        if self.done:
            return self._controls
        self._controls = self.phases[self._index].step(self.ctx, s)
        return self._controls

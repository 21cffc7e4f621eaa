"""Flies a scenario: flight model, guidance, input guard, pacing and recording in one loop."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from aircraft.autopilot import Autopilot
from aircraft.catalog import aircraft_profile
from aircraft.errors import AircraftError, FlightDiverged
from aircraft.flight_model import FRAME_DT, FRAME_RATE, FlightModel
from aircraft.frame_clock import FrameClock, PacingReport
from aircraft.guard import SampleGuard
from aircraft.guidance import Guidance, GuidanceContext
from aircraft.recording import RunRecorder
from aircraft.sample import AircraftSample
from aircraft.scenario import Scenario


@dataclass(frozen=True, slots=True)
class FlightResult:
    """What a flight produced: its samples, the phase log [(t [s], name)], pacing and events."""

    scenario: str
    aircraft: str
    samples: list[AircraftSample]
    phase_log: list[tuple[float, str]]
    pacing: PacingReport
    run_id: int | None

    @property
    def duration(self) -> float:
        """Simulated time from the first to the last sample [s]."""
        return self.samples[-1].t - self.samples[0].t if self.samples else 0.0


class ScenarioTimeout(AircraftError):
    """The scenario's phases did not finish within its ``max_duration_s``."""


def fly(scenario: Scenario, model_factory: Callable[[str], FlightModel], *,
        recorder: RunRecorder | None = None, realtime: bool = False,
        on_frame: Callable[[AircraftSample, str], None] | None = None,
        until: float | None = None,
        integration_rate: float = 2 * FRAME_RATE,
        clock: FrameClock | None = None) -> FlightResult:
    """Flies ``scenario`` to the end of its last phase.

    model_factory: makes the flight model for an aircraft name (JSBSim or a mock).
    recorder: where samples and events go (nothing is recorded when None).
    realtime: pace frames at 60 Hz of wall time instead of as fast as possible.
    on_frame: called after each frame with the sample and the active phase name.
    until: stop after this much simulated time [s] (the run is still 'completed').
    clock: the frame pacing, ``FrameClock(FRAME_DT, realtime)`` when None (a caller that
    times the frames passes its own, to tell the pacing wait from the work).

    Raises :class:`FlightDiverged` (after recording every valid frame) when a sample fails
    the input guard, :class:`ScenarioTimeout` when the phases do not finish in time.
    """
    profile = aircraft_profile(scenario.aircraft)
    guard = SampleGuard()
    clock = clock if clock is not None else FrameClock(FRAME_DT, realtime)
    samples: list[AircraftSample] = []
    with model_factory(scenario.aircraft) as model:
        sample = guard.check(model.start(scenario.initial))
        ctx = GuidanceContext(scenario.runway, profile, Autopilot(profile.gains, FRAME_DT),
                              FRAME_DT, model.engines)
        guidance = Guidance(ctx, scenario.build_phases())
        run_id = None
        if recorder is not None:
            run_id = recorder.begin(scenario.name, scenario.aircraft, FRAME_RATE,
                                    integration_rate, realtime)
        logged, flown = 0, None
        try:
            guidance.start(sample, model.trim_controls())
            while True:
                clock.wait()
                samples.append(sample)
                if recorder is not None:
                    if flown is not None:  # the controls this sample was flown with
                        recorder.controls(flown)
                    recorder.append(sample)
                    for t, name in guidance.log[logged:]:
                        recorder.event(t, "phase", name)
                    logged = len(guidance.log)
                phase = guidance.phase
                if on_frame is not None:
                    on_frame(sample, phase.name if phase else "done")
                controls = guidance.step(sample)
                if guidance.done or (until is not None and sample.t >= until - 1e-9):
                    break
                for failure in ctx.failures:
                    model.fail_engine(failure)
                    if recorder is not None:
                        recorder.event(sample.t, "failure", f"engine {failure.index} stopped")
                ctx.failures.clear()
                if sample.t >= scenario.max_duration:
                    raise ScenarioTimeout(
                        f"scenario '{scenario.name}' did not finish within {scenario.max_duration:g} s "
                        f"(still in phase '{phase.name if phase else '?'}')")
                sample = guard.check(model.step(controls))
                flown = controls
        except FlightDiverged as exc:
            if recorder is not None:
                recorder.event(exc.t, "diverged", str(exc))
                recorder.finish("diverged", str(exc), clock.report().late)
            raise
        except AircraftError as exc:
            if recorder is not None:
                recorder.finish("failed", str(exc), clock.report().late)
            raise
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM where the caller raises it so
            if recorder is not None:
                recorder.finish("interrupted", str(exc) or "stopped by the user",
                                clock.report().late)
            raise
    pacing = clock.report()
    if recorder is not None:
        recorder.finish("completed", "", pacing.late)
    return FlightResult(scenario.name, scenario.aircraft, samples, guidance.log, pacing, run_id)

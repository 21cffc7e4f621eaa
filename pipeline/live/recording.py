"""``robocue live --out RUN.db``: a live flight recorded as ``robocue run`` records a run.

The same tables in the same database format: the aircraft samples (on the live flight's
clock, see :mod:`pipeline.live.flight`) and the controls each was flown with, the cues, the
joint commands, the controller's feedback, the stage costs, and the events (the pilot's
pause, resume and reset; what the robot stage refused; controls refused; feedback that
could not be read). Batches commit every second, so a killed flight loses at most that;
a flight that fails is recorded up to its failure with the reason, one stopped by the pilot
(Ctrl-C, SIGTERM, ``--seconds`` elapsed) as completed, or as diverged when it ended held
after a divergence it was never reset from. The run's scenario reads ``live AIRPORT/RUNWAY``.
"""

from __future__ import annotations

from pathlib import Path

from aircraft.flight_model import FRAME_RATE
from aircraft.recording import RunRecorder
from pipeline.chain.feedback import ControllerFeedback
from pipeline.chain.recording import MotionRecorder

INTEGRATION_RATE = 2 * FRAME_RATE
"""The flight model's integration rate [Hz] (JSBSim: two steps a frame)."""


class LiveRecording:
    """Records one live flight into the run database at ``path``."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.runs = RunRecorder(self.path)
        self.motion = MotionRecorder(self.runs)
        self.feedback = ControllerFeedback(self.motion)
        self._link = None
        self._listening = None
        self._finished = False

    @property
    def run_id(self) -> int | None:
        return self.runs.run_id

    def begin(self, name: str, aircraft: str, link) -> None:
        """Opens the run and takes the controller's feedback from ``link``."""
        self.runs.begin(name, aircraft, FRAME_RATE, INTEGRATION_RATE, True)
        self._link = link
        self._listening = link.watch(link.keys.joint_state, self.feedback.on_sample)

    def frame(self, frame) -> None:
        """One :class:`pipeline.live.flight.LiveFrame`."""
        if frame.controls is not None:
            self.runs.controls(frame.controls)
        self.runs.append(frame.chain.sample)
        self.motion.frame(frame.chain)

    def event(self, t: float, kind: str, message: str) -> None:
        self.runs.event(t, kind, message)

    def _stop_feedback(self) -> None:
        try:
            if self._listening is not None:
                listening, self._listening = self._listening, None
                self._link.unwatch(listening)
        except Exception:  # noqa: BLE001 - the link's session gone already: nothing to stop
            pass
        finally:
            self.motion.flush()

    def fail(self, t: float, exc: BaseException) -> None:
        """The flight ended in ``exc`` at ``t`` [s]: recorded so, everything taken kept."""
        if self._finished or self.run_id is None:
            return
        self._finished = True
        try:
            self._stop_feedback()
        finally:
            if isinstance(exc, KeyboardInterrupt):
                self.runs.finish("interrupted", str(exc) or "stopped by the user")
            else:
                why = f"{type(exc).__name__}: {exc}"
                self.runs.event(t, "live", why)
                self.runs.finish("failed", why)

    def finish(self, outcome, robot_events, other_events=()) -> None:
        """The flight ended as planned: its last events (the robot stage's; ``other_events``
        as (t [s], kind, message)) and its end recorded."""
        if self._finished or self.run_id is None:
            return
        self._stop_feedback()
        t = max(outcome.frames - 1, 0) / FRAME_RATE
        for event in robot_events:
            self.runs.event(event.t, f"robot-{event.layer}", event.message)
        for at, kind, message in other_events:
            self.runs.event(at, kind, message)
        if outcome.controls_refused:
            self.runs.event(t, "controls", f"{outcome.controls_refused} controls messages "
                            "refused (did not decode or out of range)")
        if self.feedback.unreadable:
            self.runs.event(t, "feedback", f"{self.feedback.unreadable} controller state "
                            "messages could not be read (not recorded); the first: "
                            f"{self.feedback.first_fault}")
        if outcome.controller_faults > 0:
            self.runs.event(t, "controller", f"{outcome.controller_faults} controller faults")
        if outcome.diverged:
            self.runs.finish("diverged", "the flight model diverged and the flight was not "
                             "reset", outcome.late_frames)
        else:
            self.runs.finish("completed", "", outcome.late_frames)
        self._finished = True

    def close(self) -> None:
        """Closes the database; a run begun and not ended (an error while stopping the
        flight) is ended as failed, so that none is left 'running'."""
        try:
            if self.run_id is not None and not self._finished:
                self.fail(self.runs.last_t, RuntimeError("the flight stopped without ending "
                                                         "its recording"))
        finally:
            self._close()

    def _close(self) -> None:
        try:
            if self._listening is not None:
                self._link.unwatch(self._listening)
                self._listening = None
        finally:
            try:
                self.motion.close()
            finally:
                self.runs.close()

    def __enter__(self) -> "LiveRecording":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

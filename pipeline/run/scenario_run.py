"""``robocue run``: a scenario through the whole chain, recorded, summarised and reported.

JSBSim → cueing → robot motion (in this process, :mod:`pipeline.chain.motion_chain`) → Zenoh → the EGM
bridge → the mock controller (each its own process, on loopback, with embedded defaults).
Offline (the default) the bridge and the mock controller run in lockstep, on simulated time:
the controller asks for its next cycle when the last was answered and the bridge answers
when the commands cover it, so an offline run is as fast as the loop allows and its result
does not depend on the host's load. ``realtime`` paces the flight at 60 Hz and the controller
on its own 4 ms clock, as on the real cell. Both ways the two link processes share one CPU
and the flight's thread runs on the others (:mod:`robot.link.realtime`).

Everything goes into the run database as it happens (aircraft samples and events, cues,
joint commands, controller feedback, stage costs: a batch a second, so a killed run loses at
most about that); the summary and the HTML report are made from it. A run fails (exit 1)
when the controller faulted or stopped playing the commands (which ends the run at once),
the delivered setpoints left the working limits or came inside the collision margin, or the
bridge's guards had to stop the robot or refuse a command.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aircraft.errors import AircraftError
from aircraft.flight import fly
from aircraft.flight_model import FRAME_DT
from aircraft.frame_clock import FrameClock
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.recording import RunRecorder
from aircraft.scenario import Scenario, load_scenario
from pipeline.chain.algorithms import label, make_cueing
from pipeline.chain.feedback import ControllerFeedback
from pipeline.chain.motion_chain import MotionChain, observer_events
from pipeline.chain.recording import MotionRecorder
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.stage import CueSeries
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.errors import ControllerStopped, RunError
from pipeline.run.analysis import FlownRun, controller_stop, summarise
from pipeline.run.directory import run_directory
from pipeline.run.summary import RunSummary
from robot.cell import Cell
from robot.errors import LinkProcessError, LinkTimeout
from robot.link.command_publisher import JointCommandPublisher
from robot.link.launcher import LaunchSettings, LinkProcesses
from robot.link.messages import BridgeStatus
from robot.link.realtime import link_split, pinned
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


class _TimedModel:
    """The flight model with the cost of its last step kept [s] (the flight stage's cost,
    without the frame pacing around it)."""

    def __init__(self, model):
        self._model = model
        self.last_step = 0.0

    def step(self, controls):
        start = time.perf_counter()
        sample = self._model.step(controls)
        self.last_step = time.perf_counter() - start
        return sample

    def __getattr__(self, name):
        return getattr(self._model, name)

    def __enter__(self):
        self._model.__enter__()
        return self

    def __exit__(self, *exc):
        return self._model.__exit__(*exc)


class _PacedClock(FrameClock):
    """The frame pacing with the wall time of its last wait kept [s]: a frame's idle time,
    none offline."""

    def __init__(self, realtime: bool):
        super().__init__(FRAME_DT, realtime)
        self.waited = 0.0

    def wait(self) -> None:
        start = time.perf_counter()
        super().wait()
        self.waited = time.perf_counter() - start


DRAIN_TIMEOUT = 120.0
"""Longest the run waits [s] for the controller to play the last commands."""


@dataclass
class RunOutcome:
    """A finished run: its id in ``database``, its summary, and for the report the frames,
    the cost of each whole frame [s], the cues and the controller's feedback (N, 8)."""

    run_id: int
    database: Path
    summary: RunSummary
    frames: list = field(default_factory=list, repr=False)
    frame_costs: np.ndarray | None = field(default=None, repr=False)
    series: CueSeries | None = field(default=None, repr=False)
    feedback: np.ndarray | None = field(default=None, repr=False)

    @property
    def failures(self) -> list[str]:
        """Why the run failed, one phrase each (empty: it passed)."""
        return self.summary.failures


class _FrameLoop:
    """The per-frame work of a run, as :func:`aircraft.flight.fly` calls it: the frame
    through the chain (the command published), into the recording, the progress shown, the
    link's processes checked; the wall time of each whole frame kept [s], from the second
    on: from the end of one frame to the end of the next (the autopilot, the flight model,
    the input guard, the aircraft recording, cueing, robot, publish, the motion recording),
    less the pacing."""

    def __init__(self, chain: MotionChain, motion: MotionRecorder, link: LinkProcesses,
                 pacing: _PacedClock, progress=None, on_frame=None):
        self.chain, self._motion, self._link = chain, motion, link
        self.pacing, self._progress, self._on_frame = pacing, progress, on_frame
        self.frames: list = []
        self.frame_costs: list[float] = []
        self._models: list[_TimedModel] = []
        self._last_end: float | None = None

    def model(self, name: str) -> _TimedModel:
        """The flight model factory for :func:`aircraft.flight.fly`."""
        self._models.append(_TimedModel(JSBSimFlightModel(name)))
        return self._models[-1]

    def played(self) -> float | None:
        """How far [s] the controller has played, offline (its cycles on simulated time, at
        most the flight's time); None in real time, where it plays as the flight goes."""
        if self.pacing.realtime:
            return None
        status = self._link.controller_status  # None before its first status: nothing yet
        cycles = 0 if status is None else status.cycles
        return min(cycles * self._link.config.mock.cycle, self.t)

    def report_played(self) -> None:
        """The progress once the flight is flown: the controller playing the last commands."""
        if self._progress is not None:
            self._progress(self.t, self.played())

    def __call__(self, sample, _phase) -> None:
        frame = self.chain.step(sample, self._models[-1].last_step if self._models else 0.0)
        self.frames.append(frame)
        self._motion.frame(frame)
        if self._on_frame is not None:
            self._on_frame(frame)
        if self._progress is not None:
            self._progress(sample.t, self.played())
        try:
            self._link.check_alive()
        except LinkProcessError as exc:
            raise RunError(f"{exc} during the run") from None
        stop = controller_stop(self._link.controller_status)
        if stop:
            raise ControllerStopped(stop, sample.t)
        end = time.perf_counter()
        if self._last_end is not None:
            self.frame_costs.append(end - self._last_end - self.pacing.waited)
        self._last_end = end

    @property
    def t(self) -> float:
        """Simulated time of the last frame [s] (0 before the first)."""
        return self.frames[-1].sample.t if self.frames else 0.0


def _fly(scenario: Scenario, loop: _FrameLoop, link: LinkProcesses, recorder: RunRecorder,
         realtime: bool) -> str:
    """Flies ``scenario`` frame by frame through ``loop``, then lets the controller play the
    last commands; a failure or an interrupt on the way is recorded as the run's end. A
    controller that stops playing (:func:`controller_stop`) ends the flight, or the wait for
    the last commands, at once: an event, the run recorded failed, and its reason returned
    (the run is judged on what was played); "" when the controller played to the end."""
    try:
        try:
            fly(scenario, loop.model, recorder=recorder, realtime=realtime,
                on_frame=loop, clock=loop.pacing)
            _drain(link, loop, recorder, realtime)
        except ControllerStopped as exc:
            recorder.event(exc.t, "controller", exc.reason)
            recorder.finish("failed", str(exc))
            return str(exc)
        except RunError as exc:
            recorder.event(loop.t, "run", str(exc))
            recorder.finish("failed", str(exc))
            raise RunError(f"{exc} at t={loop.t:.1f} s; the run stopped there (the recording "
                           "up to that point is kept)") from None
        except AircraftError:
            raise  # fly() has recorded how the flight ended
        except Exception as exc:  # a fault of the chain itself: recorded, then raised as it is
            why = f"{type(exc).__name__}: {exc}"
            recorder.event(loop.t, "run", why)
            recorder.finish("failed", why)
            raise
    except KeyboardInterrupt as exc:
        # Also while the controller plays the last commands, after the flight recorded
        # itself completed.
        if recorder.run_id is not None:
            recorder.finish("interrupted", str(exc) or "stopped by the user")
        raise
    return ""


def _drain(link: LinkProcesses, loop: _FrameLoop, recorder: RunRecorder, realtime: bool) -> None:
    """Waits for the controller to play the last commands and the bridge to bring it to
    rest (:class:`ControllerStopped` at once if the controller stops instead)."""
    frames = len(loop.frames)

    def played(c: LinkProcesses) -> bool:
        loop.report_played()
        c.check_alive()
        stop = controller_stop(c.controller_status)
        if stop:
            raise ControllerStopped(stop, loop.t)
        return drained(c.bridge_status, frames, realtime)

    try:
        link.wait_for(played, DRAIN_TIMEOUT, "the controller to play the last commands")
    except LinkTimeout:
        why = f"the controller did not play the last commands ({_link_state(link, frames)})"
        recorder.event(loop.t, "run", why)
        recorder.finish("failed", why)
        raise RunError(f"{why} within {DRAIN_TIMEOUT:.0f} s (the recording is kept)") from None
    except LinkProcessError as exc:
        recorder.event(loop.t, "run", str(exc))
        recorder.finish("failed", str(exc))
        raise RunError(f"{exc} while the controller played the last commands (the "
                       "recording is kept)") from None
    time.sleep(0.3)  # the last statuses and feedback
    untaken = untaken_commands(link.bridge_status, frames)
    if untaken:  # real time only: its commands are sent best effort
        recorder.event(loop.t, "run", untaken)


def untaken_commands(status: BridgeStatus, sent: int) -> str:
    """What became of the run's ``sent`` joint commands that the bridge (its ``status``) did
    not take, in a phrase ("" if it took them all): those that reached it late and were
    dropped (numbered below one already taken), those refused, and the rest, which never
    reached it. The bridge counts every source: commands from a second one are named apart."""
    missing = sent - status.commands
    if missing <= 0:
        return ""
    late = min(status.commands_late, missing)
    refused = min(status.commands_refused, missing - late)
    never = missing - late - refused
    parts = [f"{late} reached it late (dropped)" if late else "",
             f"{refused} refused" if refused else "",
             f"{never} never reached it" if never else ""]
    foreign = getattr(status, "commands_foreign", 0)
    also = f" (it refused {foreign} from a second source besides)" if foreign else ""
    return (f"{missing} of {sent} joint commands were not taken by the bridge: "
            + ", ".join(p for p in parts if p) + also)


def _link_state(link: LinkProcesses, frames: int) -> str:
    """The bridge's and the controller's last account, in a phrase, for a run that waited in
    vain."""
    bridge, controller = link.bridge_status, link.controller_status
    parts = ["no bridge status" if bridge is None else
             f"the bridge {bridge.state}, {bridge.commands} of {frames} commands taken"]
    parts.append("no controller status" if controller is None else
                 f"the controller's MCI {controller.mci_state or 'undefined'}"
                 + (f", {controller.fault}" if controller.fault else ""))
    return "; ".join(parts)


QUIET_AFTER = 1.0
"""How long [s] a bridge at rest must have had no command for a real-time run's last
commands to count as played although some never arrived."""


def drained(status, frames: int, realtime: bool) -> bool:
    """Whether the bridge (its ``status``) has played the run's ``frames`` commands and
    brought the robot to rest. Offline every command arrives (the publisher waits for the
    bridge). In real time a command may be dropped on the way (a late one is worth less than
    the next frame), so a bridge at rest with no command for :data:`QUIET_AFTER` has played
    all that will come."""
    if status is None or status.state != "holding":
        return False
    if status.commands >= frames:
        return True
    return realtime and status.command_age_ms > QUIET_AFTER * 1000


def _record_unreadable(recorder: RunRecorder, feedback: ControllerFeedback, t: float) -> None:
    if feedback.unreadable:
        recorder.event(t, "feedback", f"{feedback.unreadable} controller state messages could "
                       f"not be read (not recorded); the first: {feedback.first_fault}")


def run(scenario_name: str, config: CueingConfig, cell: Cell, out: Path, algo: str = "optimal",
        filters: FilterSet | None = None, realtime: bool = False, progress=None,
        on_started=None, link_file: Path | None = None,
        known_future: bool = False, on_frame=None) -> RunOutcome:
    """Flies ``scenario_name`` through the whole chain into the run database ``out``; the
    bridge and the mock controller start from the link file ``link_file`` (None: the shipped
    one). ``progress(t, played)`` is called every frame with its simulated time [s] and how
    far the controller has played it (offline; None in real time), and while the controller
    plays the last commands;
    ``on_started(link)`` once the processes serve (tests inject faults with it);
    ``known_future`` (``--algo mpc`` only) flies the scenario once beforehand and gives the
    MPC its samples as the known future; ``on_frame(frame)`` takes each
    :class:`~pipeline.chain.motion_chain.ChainFrame` once recorded (the 3-D view)."""
    scenario = load_scenario(scenario_name)
    model = RobotModel(cell)
    future = None
    if known_future:
        future = []
        fly(scenario, JSBSimFlightModel, on_frame=lambda sample, _phase: future.append(sample))
    # The link's two processes take turns on one CPU, the flight's thread on the others.
    split = link_split()
    # The bridge guards, and the mock controller plays, the cell the chain plans for.
    settings = LaunchSettings(link=link_file, cell=Path(cell.source).resolve(),
                              lockstep=not realtime,
                              link_cpu=None if split is None else split[0])
    with contextlib.ExitStack() as stack:
        directory = stack.enter_context(run_directory("robocue-run-"))
        with LinkProcesses(directory, settings) as link:
            # Closed after the link's processes: the run is judged, and its end recorded,
            # once they have stopped.
            recorder = stack.enter_context(RunRecorder(out))
            # Offline, no command may be lost (the controller waits for them); live, a late
            # one is worth less than the next frame.
            publisher = JointCommandPublisher(link.open_session("motion"), link.keys, "run",
                                              lossless=not realtime)
            motion = MotionRecorder(recorder)
            feedback = ControllerFeedback(motion)
            listening = link.watch(link.keys.joint_state, feedback.on_sample)
            if on_started is not None:
                on_started(link)
            chain = MotionChain(make_cueing(algo, config, model, filters=filters,
                                            realtime=realtime, future=future),
                                RobotMotionStage(model), publisher.put)
            loop = _FrameLoop(chain, motion, link, _PacedClock(realtime), progress, on_frame)
            try:
                with pinned(None if split is None else split[1]):
                    stopped = _fly(scenario, loop, link, recorder, realtime)
            finally:
                # However the run ended: no more feedback, then everything taken is written.
                try:
                    link.unwatch(listening)
                    publisher.undeclare()
                finally:
                    motion.close()
                    _record_unreadable(recorder, feedback, loop.t)
                    for event in chain.robot.events:
                        recorder.event(event.t, f"robot-{event.layer}", event.message)
                    for t, kind, message in observer_events(on_frame):
                        recorder.event(t, kind, message)
            named = label(algo, known_future)
            flown = FlownRun(scenario_name, named, recorder.run_id, realtime, loop.frames,
                             CueSeries.of([f.cue for f in loop.frames], chain.cueing.events),
                             np.array(loop.frame_costs), link.bridge_status,
                             link.controller_status, len(chain.robot.events),
                             feedback.unreadable, feedback.positions(),
                             link.config.bridge.lead, stopped, link.config.bridge.max_lead)
        summary = _judged(recorder, flown, config, cell, model)
    return RunOutcome(flown.run_id, out, summary, flown.frames, frame_costs=flown.frame_costs,
                      series=flown.series, feedback=feedback.positions())


def _judged(recorder: RunRecorder, flown: FlownRun, config: CueingConfig, cell: Cell,
            model: RobotModel) -> RunSummary:
    """The summary of ``flown``, and the run's end recorded by it: each time the robot
    stopped following its commands an event (``following``), and a run whose summary names
    failures ``failed`` with them as its message (its flight recorded it completed). An
    error or an interrupt while summarising is the run's end too."""
    try:
        summary = summarise(flown, config, cell, model)
    except KeyboardInterrupt as exc:
        recorder.finish("interrupted", f"{exc or 'stopped by the user'} while summarising")
        raise
    except Exception as exc:
        recorder.finish("failed", f"summarising the run: {type(exc).__name__}: {exc}")
        raise
    following = summary.following
    for lapse in following.lapses:
        recorder.event(lapse.start_s, "following", lapse.describe(following.to_end(lapse)))
    if summary.failures:
        recorder.finish("failed", summary.failure)
    return summary

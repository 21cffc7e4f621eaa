"""``robocue run``: a scenario through the whole chain, recorded, summarised and reported.

JSBSim → cueing → robot motion (in this process, :mod:`pipeline.chain.motion_chain`) → Zenoh → the EGM
bridge → the mock controller (each its own process, on loopback, with embedded defaults).
Offline (the default) the bridge and the mock controller run in lockstep, on simulated time:
the controller asks for its next cycle when the last was answered and the bridge answers
when the commands cover it, so an offline run is as fast as the loop allows and its result
does not depend on the host's load. ``realtime`` paces the flight at 60 Hz and the controller
on its own 4 ms clock, as on the real cell.

Everything goes into the run database as it happens (aircraft samples and events, cues,
joint commands, controller feedback, stage costs: a batch a second, so a killed run loses at
most about that); the summary and the HTML report are made from it. A run fails (exit 1)
when the controller faulted, the delivered setpoints left the working limits or came inside
the collision margin, or the bridge's guards had to stop the robot or refuse a command.
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aircraft.flight import fly
from aircraft.flight_model import FRAME_DT
from aircraft.frame_clock import FrameClock
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.recording import RunRecorder
from aircraft.scenario import load_scenario
from pipeline.chain.motion_chain import STAGES, MotionChain
from pipeline.chain.recording import MotionRecorder
from pipeline.chain.run_summary import (
    BridgeSummary,
    ChannelFidelity,
    ControllerSummary,
    Cost,
    LimitApproach,
    RunSummary,
)
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.metrics import evaluate
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.cueing.washouts.registry import make_stage
from pipeline.errors import RunError
from robot.cell import Cell
from robot.errors import LinkTimeout
from robot.link.launcher import LaunchSettings, LinkProcesses
from robot.link.messages import JointState, Stamper, decode, encode_joint_command
from robot.model.clearance_anchor import ClearanceAnchor, chain_levers
from robot.model.collision import CollisionFilter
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
    run_id: int
    database: Path
    summary: RunSummary
    frames: list = field(default_factory=list, repr=False)
    frame_costs: np.ndarray | None = field(default=None, repr=False)
    series: object = field(default=None, repr=False)
    feedback: np.ndarray | None = field(default=None, repr=False)

    @property
    def failures(self) -> list[str]:
        """Why the run failed, one phrase each (empty: it passed)."""
        return self.summary.failures


def _near_obstacles(collision: CollisionFilter, levers: np.ndarray,
                    frames: list) -> tuple[int, float]:
    """The setpoints of the frames' commands that come inside the collision margin, and the
    closest approach of any of them to an obstacle [m] (inf if none was measured), to within
    the filter's distance tolerance. A clearance anchor vouches for most setpoints at once,
    both that they keep the margin and that none comes closer than the closest distance
    measured so far; the others are measured one by one."""
    anchor, inside, closest = ClearanceAnchor(collision, levers), 0, math.inf
    tolerance = collision.DISTANCE_TOLERANCE
    for frame in frames:
        positions = frame.motion.command.positions
        # Certified with ``extra``: every setpoint keeps the margin plus the tolerance plus
        # extra, that is more than the margin and more than closest less the tolerance.
        extra = max(0.0, closest - collision.margin - 2 * tolerance)
        if not anchor.cover(positions, extra):
            distances = [collision.clearance(q).distance for q in positions
                         if not anchor.certifies(np.abs(q - anchor.q), extra)]
            inside += sum(d < collision.margin for d in distances)
            closest = min((closest, *distances))
    return inside, closest


def run(scenario_name: str, config: CueingConfig, cell: Cell, out: Path, algo: str = "optimal",
        filters: FilterSet | None = None, realtime: bool = False, progress=None,
        on_started=None, link_file: Path | None = None) -> RunOutcome:
    """Flies ``scenario_name`` through the whole chain into the run database ``out``; the
    bridge and the mock controller start from the link file ``link_file`` (None: the shipped
    one).
    ``on_started(link)`` is called once the processes serve (tests inject faults with it)."""
    scenario = load_scenario(scenario_name)
    model = RobotModel(cell)
    feedback_rows: list[list[float]] = []  # (t [s], track [m], q1..q6 [rad]) for the report
    with tempfile.TemporaryDirectory(prefix="robocue-run-") as directory, \
            LinkProcesses(Path(directory), LaunchSettings(link=link_file, lockstep=not realtime)) as link, \
            RunRecorder(out) as recorder:
        # Offline, no command may be lost (the controller waits for them); live, a late one
        # is worth less than the next frame.
        import zenoh

        congestion = zenoh.CongestionControl.DROP if realtime else zenoh.CongestionControl.BLOCK
        publisher = link.session.declare_publisher(link.keys.joint_command, express=True,
                                                   congestion_control=congestion)
        stamper, source = Stamper(), f"run-{time.time_ns()}"
        motion = MotionRecorder(out, -1)  # run id set once the flight has begun

        def on_state(sample) -> None:
            try:
                state = decode(JointState, sample.payload.to_bytes())
            except Exception:
                return
            if len(state.positions) == 7:
                motion.feedback(state.controller_time, state.positions, state.motors_on,
                                state.mci_state)
                feedback_rows.append([state.controller_time, *state.positions])

        link.watch(link.keys.joint_state, on_state)
        if on_started is not None:
            on_started(link)
        chain = MotionChain(make_stage(algo, config, filters=filters), RobotMotionStage(model),
                            lambda command: publisher.put(encode_joint_command(command, stamper,
                                                                               source)))
        frames = []
        timed: list[_TimedModel] = []
        # Wall time of each whole frame [s], from the second on: from the end of one on_frame
        # to the end of the next (the autopilot, the flight model, the input guard, the
        # aircraft recording, cueing, robot, publish, the motion recording), less the pacing.
        frame_costs: list[float] = []
        pacing = _PacedClock(realtime)
        last_end: float | None = None

        def model_factory(name: str) -> _TimedModel:
            timed.append(_TimedModel(JSBSimFlightModel(name)))
            return timed[-1]

        def on_frame(sample, _phase) -> None:
            nonlocal last_end
            if motion.run_id < 0:
                motion.run_id = recorder.run_id
            frame = chain.step(sample, timed[-1].last_step if timed else 0.0)
            frames.append(frame)
            motion.frame(frame)
            if progress is not None:
                progress(sample.t)
            for process in (link.bridge, link.controller):
                if process.popen.poll() is not None:
                    raise RunError(f"the {process.name} process ended during the run")
            end = time.perf_counter()
            if last_end is not None:
                frame_costs.append(end - last_end - pacing.waited)
            last_end = end

        try:
            try:
                result = fly(scenario, model_factory, recorder=recorder, realtime=realtime,
                             on_frame=on_frame, clock=pacing)
            except RunError as exc:
                t = frames[-1].sample.t if frames else 0.0
                recorder.event(t, "run", str(exc))
                recorder.finish("failed", str(exc))
                raise RunError(f"{exc} at t={t:.1f} s; the run stopped there (the recording up "
                               "to that point is kept)") from None
            # The controller plays the last commands, then the bridge brings it to rest.
            try:
                link.wait_for(lambda c: c.bridge_status.state == "holding"
                              and c.bridge_status.commands >= len(frames), DRAIN_TIMEOUT,
                              "the controller to play the last commands")
            except LinkTimeout:
                recorder.finish("failed", "the controller did not play the last commands")
                raise RunError("the controller did not play the last commands within "
                               f"{DRAIN_TIMEOUT:.0f} s (the recording is kept)") from None
            time.sleep(0.3)
            bridge, controller = link.bridge_status, link.controller_status
        except KeyboardInterrupt as exc:
            # Also while the controller plays the last commands, after the flight recorded
            # itself completed.
            if recorder.run_id is not None:
                recorder.finish("interrupted", str(exc) or "stopped by the user")
            raise
        finally:
            publisher.undeclare()
            motion.close()
        for event in chain.robot.events:
            recorder.event(event.t, f"robot-{event.layer}", event.message)
        run_id = recorder.run_id
    series = make_stage(algo, config, filters=filters).run(result.samples)
    dt = 1 / 60
    metrics = evaluate(series, config.vestibular.thresholds, config.budget,
                       config.tilt_rate_limit, dt)
    positions = np.vstack([f.motion.command.positions for f in frames])
    span = cell.upper - cell.lower
    margin = np.minimum(positions - cell.lower, cell.upper - positions) / span
    closest_limit = int(np.argmin(margin.min(axis=0)))
    collision = CollisionFilter(model)
    inside_margin, closest_obstacle = _near_obstacles(collision, chain_levers(model), frames)
    costs = np.array([f.costs for f in frames])
    summary = RunSummary(
        scenario=scenario_name, algorithm=algo, run_id=run_id, frames=len(frames),
        duration_s=result.samples[-1].t, realtime=realtime,
        fidelity={axis: ChannelFidelity(c.perceived_correlation, c.perceived_rms_error)
                  for axis, c in metrics.channels.items()},
        total_perceived_rms_error=metrics.total_perceived_rms_error,
        workspace=metrics.workspace,
        closest_to_a_limit=LimitApproach(closest_limit, float(margin.min())),
        closest_to_an_obstacle_m=float(closest_obstacle),
        inside_collision_margin=inside_margin,
        limit_violations=int(np.sum((positions < cell.lower) | (positions > cell.upper))),
        controller=ControllerSummary(controller.faults, controller.fault,
                                     controller.missed_replies, controller.cycles),
        bridge=BridgeSummary(bridge.limit_stops, bridge.clearance_stops, bridge.watchdog_stops,
                             bridge.underruns, bridge.commands_refused, bridge.commands_late,
                             bridge.commands_lost, bridge.internal_errors, bridge.fault,
                             bridge.reply_p99_us),
        stage_latency={name: Cost.of(costs[:, k]) for k, name in enumerate(STAGES)}
        | {"whole_frame": Cost.of(frame_costs)},
        robot_events=len(chain.robot.events),
    )
    feedback = np.array(feedback_rows) if feedback_rows else None
    return RunOutcome(run_id, out, summary, frames, frame_costs=np.array(frame_costs),
                      series=series, feedback=feedback)

"""What a flown run amounts to: :func:`summarise` makes the :class:`RunSummary` of a
:class:`FlownRun` (the frames through the chain and what the link reported): what the robot
delivered, from the controller's feedback (:mod:`pipeline.run.following`), beside what its
setpoints asked for; and the setpoints measured against the working limits and the obstacles
once more, independently of the layers that filtered them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft.flight_model import FRAME_DT
from pipeline.chain.motion_chain import STAGES, ChainFrame
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.metrics import evaluate
from pipeline.cueing.stage import CueSeries
from pipeline.run.delivered import DeliveredMotion, commanded_motion, delivered_motion
from pipeline.run.following import REALTIME_TOLERANCE, feedback_track, follow, played_motion
from pipeline.run.summary import (
    BridgeSummary,
    ChannelFidelity,
    ControllerSummary,
    Cost,
    LimitApproach,
    RunSummary,
)
from robot.cell import Cell
from robot.link.messages import BridgeStatus, ControllerStatus
from robot.model.clearance_anchor import ClearanceAnchor, chain_levers
from robot.model.collision import CollisionFilter
from robot.model.head_motion import HeadMotion
from robot.model.kinematics import RobotModel


@dataclass(frozen=True)
class FlownRun:
    """A run as flown: its frames through the chain and the cues they make, the cost of each
    whole frame [s] from the second on, the link's last statuses, the robot stage's events,
    the controller messages that could not be read, the controller's feedback as taken (N,
    8: controller time [s], track [m], q1..q6 [rad]; None if none came) and the playback's
    lead [s] (the link's ``[bridge] lead_s``) and the furthest behind the stream it may play
    (``max_lead_s``) [s]."""

    scenario: str
    algorithm: str
    run_id: int
    realtime: bool
    frames: list[ChainFrame]
    series: CueSeries
    frame_costs: np.ndarray
    bridge: BridgeStatus
    controller: ControllerStatus
    robot_events: int
    unreadable_feedback: int
    feedback: np.ndarray | None
    lead_s: float
    controller_stop: str = ""
    """Why the controller stopped playing the commands during the run ("" if it did not)."""
    max_lead_s: float | None = None


def controller_stop(status: ControllerStatus | None) -> str:
    """Why the controller no longer plays the commands ("" while it does, and before its
    first status): EGM stopped (RAPID stopped, or the sensor silent beyond the controller's
    communication timeout), in error (a motion fault), or its motors off."""
    if status is None or (status.mci_state == "running" and status.motors_on):
        return ""
    state = f"MCI {status.mci_state or 'undefined'}, motors {'on' if status.motors_on else 'off'}"
    return (f"the controller stopped playing the commands: {status.fault} ({state})"
            if status.fault else f"the controller stopped playing the commands ({state})")


def near_obstacles(collision: CollisionFilter, levers: np.ndarray,
                   frames: list[ChainFrame]) -> tuple[int, float]:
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


def range_use(positions: np.ndarray, cell: Cell) -> tuple[float, ...]:
    """Each axis's peak excursion from neutral in ``positions`` (rows of seven axes), as a
    share of the way from neutral to its working limit on that side (an axis whose neutral
    is at a limit counts its excursion toward it as used up, 1.0)."""
    def share(excursion: np.ndarray, room: np.ndarray) -> np.ndarray:
        safe = np.where(room > 0, room, 1.0)
        return np.where(room > 0, excursion / safe, np.where(excursion > 0, 1.0, 0.0))

    above = share(np.maximum(positions - cell.neutral, 0.0), cell.upper - cell.neutral)
    below = share(np.maximum(cell.neutral - positions, 0.0), cell.neutral - cell.lower)
    return tuple(float(v) for v in np.maximum(above, below).max(axis=0))


def summarise(flown: FlownRun, config: CueingConfig, cell: Cell, model: RobotModel) -> RunSummary:
    """The summary of ``flown``: sensed fidelity from its cues; of the motion the robot
    delivered (its feedback through the forward kinematics of ``model``), and beside it of
    the one its setpoints asked for; how the robot followed them; workspace use, the
    setpoints' approach to the limits of ``cell`` and to the obstacles of ``model``, what
    the controller and the bridge counted, and the costs per stage."""
    frames = flown.frames
    metrics = evaluate(flown.series, config.vestibular.thresholds, config.budget,
                       config.tilt_rate_limit, FRAME_DT)
    commands = [f.motion.command for f in frames]
    positions = np.vstack([c.positions for c in commands])
    command_t = np.concatenate([c.t + np.arange(len(c)) * c.cycle for c in commands])
    track = feedback_track(flown.feedback)
    speeds = np.array([a.speed for a in cell.axes])
    following = (follow(track, command_t, positions, speeds, flown.lead_s, REALTIME_TOLERANCE,
                        window=flown.max_lead_s) if flown.realtime
                 else follow(track, command_t, positions, speeds, flown.lead_s))
    played = played_motion(model, track, following, command_t[0], command_t[-1])
    span = cell.upper - cell.lower
    margin = np.minimum(positions - cell.lower, cell.upper - positions) / span
    inside_margin, closest_obstacle = near_obstacles(CollisionFilter(model), chain_levers(model),
                                                     frames)
    costs = np.array([f.costs for f in frames])
    controller, bridge = flown.controller, flown.bridge
    return RunSummary(
        scenario=flown.scenario, algorithm=flown.algorithm, run_id=flown.run_id,
        frames=len(frames), duration_s=frames[-1].sample.t, realtime=flown.realtime,
        fidelity={axis: ChannelFidelity.of(c) for axis, c in metrics.channels.items()},
        total_perceived_rms_error=metrics.total_perceived_rms_error,
        delivered=_delivered(played, flown.series, config),
        setpoints=delivered_motion(commanded_motion(model, commands), flown.series, config),
        following=following,
        workspace=metrics.workspace,
        closest_to_a_limit=LimitApproach(int(np.argmin(margin.min(axis=0))),
                                         float(margin.min()), range_use(positions, cell)),
        closest_to_an_obstacle_m=float(closest_obstacle),
        inside_collision_margin=inside_margin,
        limit_violations=int(np.sum((positions < cell.lower) | (positions > cell.upper))),
        controller=ControllerSummary(controller.faults, controller.fault,
                                     controller.missed_replies, controller.cycles,
                                     flown.unreadable_feedback,
                                     flown.controller_stop or controller_stop(controller)),
        bridge=BridgeSummary(bridge.limit_stops, bridge.clearance_stops, bridge.watchdog_stops,
                             bridge.underruns, bridge.commands_refused, bridge.commands_late,
                             bridge.commands_lost, getattr(bridge, "commands_foreign", 0),
                             bridge.internal_errors, bridge.fault, bridge.reply_p99_us,
                             tuple(bridge.events)),
        stage_latency={name: Cost.of(costs[:, k]) for k, name in enumerate(STAGES)}
        | {"whole_frame": Cost.of(flown.frame_costs)},
        robot_events=flown.robot_events,
    )


def _delivered(played: HeadMotion | None, series: CueSeries,
               config: CueingConfig) -> DeliveredMotion | None:
    """What the robot's own motion ``played`` delivered against ``series`` (None without
    feedback over at least two of its frames)."""
    if played is None or np.count_nonzero((series.t >= played.t[0])
                                          & (series.t <= played.t[-1])) < 2:
        return None
    return delivered_motion(played, series, config)

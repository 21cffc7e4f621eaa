"""What ``robocue run`` found: one typed value that the command prints, the report shows and
:meth:`RunSummary.to_json` gives as plain data."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from pipeline.cueing.metrics import WorkspaceUse
from pipeline.run.delivered import DeliveredMotion
from pipeline.run.following import Following


@dataclass(frozen=True, slots=True)
class ChannelFidelity:
    """One channel's sensed correlation and sensed RMS error [the channel's unit], and its
    perception counts at the vestibular threshold: false, missed and reversed cues as
    episodes and seconds (:mod:`pipeline.cueing.metrics`)."""

    perceived_correlation: float
    perceived_rms_error: float
    false_cues: int
    false_cue_s: float
    missing_cues: int
    missing_cue_s: float
    reversals: int
    reversed_cue_s: float

    @classmethod
    def of(cls, c) -> ChannelFidelity:
        """From a :class:`pipeline.cueing.metrics.ChannelMetrics`."""
        return cls(c.perceived_correlation, c.perceived_rms_error, c.false_cues, c.false_cue_s,
                   c.missing_cues, c.missing_cue_s, c.reversals, c.reversed_cue_s)


@dataclass(frozen=True, slots=True)
class LimitApproach:
    """The axis (0 track, 1-6 joints) that came closest to a working limit, and how close
    (fraction of its range); and each axis's peak use of its range: its largest excursion
    from neutral as a share of the way from neutral to the limit on that side (1.0: at the
    limit), the measure of the workspace for cueing that plans in the axes (the MPC)."""

    axis: int
    fraction_of_range: float
    range_use: tuple[float, ...] = ()

    def describe_use(self) -> str:
        """'track 47 %, q1 12 %, ...'."""
        return ", ".join(f"{'track' if k == 0 else f'q{k}'} {use * 100:.0f} %"
                         for k, use in enumerate(self.range_use))


@dataclass(frozen=True, slots=True)
class ControllerSummary:
    """The mock controller's supervision: faults (and the last), cycles without a reply,
    cycles in all; the controller's state messages that could not be read (not recorded);
    and why it stopped playing the commands before the run's end ("" if it did not)."""

    faults: int
    fault: str
    missed_replies: int
    cycles: int
    unreadable_feedback: int
    stopped: str = ""


@dataclass(frozen=True, slots=True)
class BridgeSummary:
    """The bridge's counters at the end of the run: its stops (limit guard, clearance guard,
    watchdog on stale commands, setpoint buffer run dry: the last command's end is one),
    commands refused, late (dropped), lost on the way, from a second source (refused while
    the run's stream was followed), internal errors and the last fault; its reply latency
    p99 [us]; its most recent events, newest last."""

    limit_stops: int
    clearance_stops: int
    watchdog_stops: int
    underruns: int
    commands_refused: int
    commands_late: int
    commands_lost: int
    commands_foreign: int
    internal_errors: int
    fault: str
    reply_p99_us: float
    events: tuple[str, ...] = ()

    def describe(self) -> str:
        """Its stops and commands in a phrase."""
        return (f"{self.limit_stops} limit, {self.clearance_stops} clearance, "
                f"{self.watchdog_stops} watchdog and {self.underruns} dry-buffer stops (the "
                f"last command's end makes one); commands {self.commands_refused} refused, "
                f"{self.commands_late} late, {self.commands_lost} lost, "
                f"{self.commands_foreign} from a second source; "
                f"{self.internal_errors} internal errors")


@dataclass(frozen=True, slots=True)
class Cost:
    """A per-frame cost's median, 99th percentile and maximum [us]."""

    p50_us: float
    p99_us: float
    max_us: float

    @classmethod
    def of(cls, seconds: np.ndarray) -> Cost:
        """Of the costs ``seconds`` [s]; NaN for none (a run stopped on its first frame)."""
        us = np.asarray(seconds, dtype=float) * 1e6
        if us.size == 0:
            return cls(math.nan, math.nan, math.nan)
        return cls(float(np.median(us)), float(np.percentile(us, 99)), float(us.max()))


@dataclass(frozen=True, slots=True)
class RunSummary:
    """A run through the whole chain: what was flown, what the pilot would sense of the cue
    and of the motion the robot delivered (``delivered``: the controller's feedback through
    the forward kinematics; None when it reported too little), beside it of the motion its
    setpoints asked for (``setpoints``), how the robot followed them, how the cell was used,
    and what the controller and the bridge saw; costs per stage and of the whole frame."""

    scenario: str
    algorithm: str
    run_id: int
    frames: int
    duration_s: float
    realtime: bool
    fidelity: dict[str, ChannelFidelity]
    total_perceived_rms_error: float
    delivered: DeliveredMotion | None
    setpoints: DeliveredMotion
    following: Following
    workspace: WorkspaceUse
    closest_to_a_limit: LimitApproach
    closest_to_an_obstacle_m: float
    inside_collision_margin: int
    limit_violations: int
    controller: ControllerSummary
    bridge: BridgeSummary
    stage_latency: dict[str, Cost]
    robot_events: int

    def to_json(self) -> dict:
        """Plain data (tuples as lists), the fields in their order."""
        return json.loads(json.dumps(asdict(self)))

    @property
    def failures(self) -> list[str]:
        """Why the run failed, one phrase each (empty: it passed): the controller stopped
        playing the commands, the robot stopped following them for longer than the lead, or
        a count that should be 0 is not. The bridge's own guards stopping the robot or
        refusing a command mean the chain sent what it should not, and a command from a
        second source, that something else tried to move the robot; its watchdog stops and
        dry buffers fail a run only where the robot then stopped following."""
        bridge = self.bridge
        counts = ((self.controller.faults, "controller faults"),
                  (self.limit_violations, "setpoints beyond a working limit"),
                  (self.inside_collision_margin, "setpoints inside the collision margin"),
                  (bridge.limit_stops, "stops by the bridge's limit guard"),
                  (bridge.clearance_stops, "stops by the bridge's clearance guard"),
                  (bridge.commands_refused, "joint commands refused by the bridge"),
                  (bridge.commands_foreign,
                   "joint commands from a second source refused by the bridge"),
                  (bridge.internal_errors, "internal errors in the bridge"),
                  (self.controller.unreadable_feedback,
                   "controller state messages that could not be read"))
        named = [self.controller.stopped, self.following.failure]
        return [why for why in named if why] + [f"{n} {what}" for n, what in counts if n]

    @property
    def failure(self) -> str:
        """Why the run failed, on one line ("" if it passed)."""
        return "; ".join(self.failures)

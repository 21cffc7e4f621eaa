"""What reaches the pilot: the head motion the robot performs for a run's frames (forward
kinematics, :mod:`robot.model.head_motion`, of the controller's feedback in ``robocue run``,
:mod:`pipeline.run.following`; of the commanded setpoints on the 4 ms grid where no
controller plays them, and beside the feedback's as the setpoints' figure), run through the
same vestibular model at that rate, against the cue that was asked for and against the
aircraft.

Per channel (x, y, z specific force; roll, pitch, yaw rate): the sensed correlation of the
delivered motion with the requested cue and with the aircraft, the RMS difference of the raw
signals delivered less requested [m/s², rad/s], and the perception counts of the delivered
motion against the aircraft (:func:`pipeline.cueing.metrics.channel_metrics`): false cues,
missed cues and reversals, of which those the requested cue did not have are the robot
stage's own. Beside them: the RMS of the specific-force difference over the three axes
[m/s²], the largest deviation of the delivered head position from the requested one [m] and
the total sensed error against the aircraft (threshold units, as the cue's in
:func:`pipeline.cueing.metrics.evaluate`).
The delivered signals are compared at the frames' times (the setpoint nearest each frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aircraft.units import G0
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.metrics import channel_metrics
from pipeline.cueing.stage import CueSeries
from pipeline.cueing.vestibular import AXES, VestibularModel
from robot.joint_command import JointCommand
from robot.model.head_motion import HeadMotion, head_motion
from robot.model.kinematics import RobotModel

_GRAVITY = np.array((0.0, 0.0, G0))


@dataclass(frozen=True, slots=True)
class DeliveredChannel:
    """One channel of the delivered motion (see the module docstring); perceived_rms_error
    against the aircraft, in the channel's units."""

    correlation_with_cue: float
    correlation_with_aircraft: float
    perceived_rms_error: float
    rms_difference_from_cue: float
    false_cues: int
    missing_cues: int
    reversals: int
    false_cue_s: float
    reversed_cue_s: float


@dataclass(frozen=True, slots=True)
class DeliveredMotion:
    """The delivered motion of a run: per channel, and over the head."""

    channels: dict[str, DeliveredChannel]
    specific_force_difference_rms_m_s2: float
    largest_position_deviation_m: float
    total_perceived_rms_error: float

    def against_cue(self) -> str:
        """Its sensed correlation with the cue per channel, and how far apart the two are, in
        a phrase."""
        return ("sensed correlation " + ", ".join(f"{a} {c.correlation_with_cue:.2f}"
                                                  for a, c in self.channels.items())
                + f"; specific force differs by {self.specific_force_difference_rms_m_s2:.3f} "
                f"m/s² RMS, head by {self.largest_position_deviation_m * 1000:.1f} mm at most")


def commanded_motion(model: RobotModel, commands: list[JointCommand]) -> HeadMotion:
    """The head motion of the setpoints of ``commands``, in their order."""
    times = np.concatenate([c.t + np.arange(len(c)) * c.cycle for c in commands])
    return head_motion(model, times, np.vstack([c.positions for c in commands]))


def sensed_motion(motion: HeadMotion, config: CueingConfig) -> np.ndarray:
    """The vestibular outputs (N, 6) of the head motion, at its own rate."""
    dt = float(motion.t[1] - motion.t[0])
    vestibular = VestibularModel(config.vestibular, dt)
    u = np.hstack([motion.specific_force + _GRAVITY, motion.body_rates])
    vestibular.reset(u[0])
    return vestibular.run(u)


def delivered_motion(motion: HeadMotion, series: CueSeries, config: CueingConfig) -> DeliveredMotion:
    """``motion`` (what the robot delivered for ``series``) against ``series``."""
    sensed = sensed_motion(motion, config)
    # The delivered sample nearest each frame; frames before the first inner sample are left
    # out (the first setpoint comes a cycle after the first frame).
    keep = (series.t >= motion.t[0]) & (series.t <= motion.t[-1])
    index = np.clip(np.searchsorted(motion.t, series.t[keep]), 0, len(motion.t) - 1)
    earlier = np.clip(index - 1, 0, None)
    nearer = np.abs(motion.t[earlier] - series.t[keep]) < np.abs(motion.t[index] - series.t[keep])
    index = np.where(nearer, earlier, index)
    raw_delivered = np.hstack([motion.specific_force[index] + _GRAVITY, motion.body_rates[index]])
    raw_aircraft, raw_cue = (r[keep] for r in series.raw_signals())
    sensed_delivered = sensed[index]
    sensed_cue, sensed_aircraft = series.sensed_simulator[keep], series.sensed_aircraft[keep]
    thresholds = config.vestibular.thresholds
    dt = float(np.median(np.diff(series.t))) if len(series) > 1 else 1.0
    channels = {}
    for k, axis in enumerate(AXES):
        against_aircraft = channel_metrics(raw_aircraft[:, k], raw_delivered[:, k],
                                           sensed_aircraft[:, k], sensed_delivered[:, k],
                                           float(thresholds[k]), dt)
        against_cue = channel_metrics(raw_cue[:, k], raw_delivered[:, k], sensed_cue[:, k],
                                      sensed_delivered[:, k], float(thresholds[k]), dt)
        channels[axis] = DeliveredChannel(
            correlation_with_cue=against_cue.perceived_correlation,
            correlation_with_aircraft=against_aircraft.perceived_correlation,
            perceived_rms_error=against_aircraft.perceived_rms_error,
            rms_difference_from_cue=against_cue.rms_error,
            false_cues=against_aircraft.false_cues, missing_cues=against_aircraft.missing_cues,
            reversals=against_aircraft.reversals, false_cue_s=against_aircraft.false_cue_s,
            reversed_cue_s=against_aircraft.reversed_cue_s)
    force_difference = raw_delivered[:, :3] - raw_cue[:, :3]
    deviation = np.linalg.norm(motion.displacement[index] - series.position[keep], axis=1)
    total = float(np.sqrt(sum((channels[a].perceived_rms_error / thresholds[k]) ** 2
                              for k, a in enumerate(AXES))))
    return DeliveredMotion(channels,
                           float(np.sqrt(np.mean(np.sum(force_difference**2, axis=1)))),
                           float(deviation.max()) if len(deviation) else 0.0, total)

"""Joint-space motion cueing as a cueing stage (``--algo mpc``): aircraft samples in, the
robot's target configuration and the head cue it makes out, streaming or over a recording.

Per frame: the input conditioning every algorithm has (:mod:`pipeline.cueing.conditioning`:
the guard against non-finite and implausible samples with its hold and return to neutral, the
spike pre-filter, the band limit), then one frame of :class:`pipeline.mpc.problem.JointSpaceMpc`
on the conditioned input, unscaled (the MPC keeps the limits itself; the scaling of the
washouts does not apply). Its target configuration goes to the robot stage without IK
(:meth:`robot.motion.stage.RobotMotionStage.step_joints`: the collision filter, then the
trajectory limiter); when those change it, :meth:`adopt` plans the next frame from what they
passed. The head cue is what the target does to the head (pose, motion, the simulator pilot's
specific force and rates), so that recordings, reports and the fidelity measures read an MPC
run as they read a washout's. The MPC does not separate tilt from rotation: ``tilt`` and
``tilt_rate`` carry the head's roll and pitch and their rates.

A solve that fails, or runs past the deadline in a real-time run, continues the last plan for
the frame (to its end, then braking) and is an event ('mpc-braking'; one per episode, its
frames counted in :attr:`MpcCueingStage.braked`).

The known future (:class:`KnownFuture`): for a scripted flight flown beforehand, the
conditioned input at the start of each horizon step instead of the current one held; the bound
a causal algorithm can approach, reported beside it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aircraft.flight_model import FRAME_DT
from aircraft.sample import AircraftSample
from aircraft.units import G0
from pipeline.cueing.conditioning import CueEvent, InputConditioner
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.head_cue import HeadCue
from pipeline.cueing.stage import CueSeries
from pipeline.cueing.vestibular import VestibularModel
from pipeline.mpc.plans import step_frames
from pipeline.mpc.problem import STEPS, JointSpaceMpc
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel

_ONE_G = np.array((0.0, 0.0, G0))


def _conditioner(config: CueingConfig) -> InputConditioner:
    return InputConditioner(FRAME_DT, config.hold_s, config.recover_frames,
                            config.spike_threshold, config.band_limit)


class KnownFuture:
    """The conditioned inputs of a whole flight (one sample a frame), looked up by frame
    over the horizon's steps: each step's mean of the inputs it covers (the horizon holds an
    input constant over a step, and a step's first input alone lags a changing input by half
    the step); beyond the flight's end its last input held."""

    def __init__(self, samples: list[AircraftSample], config: CueingConfig,
                 steps: tuple[float, ...] = STEPS):
        conditioner = _conditioner(config)
        conditioner.reset(samples[0])
        self.inputs, _, _ = conditioner.run(samples)
        frames = step_frames(steps)
        self.offsets = np.concatenate(([0], np.cumsum(frames)[:-1]))
        self._frames = frames
        # Sums of the inputs up to each frame, the last input repeated past the end.
        padded = np.vstack((self.inputs, np.repeat(self.inputs[-1:], frames.sum(), axis=0)))
        self._sums = np.vstack((np.zeros((1, self.inputs.shape[1])), np.cumsum(padded, axis=0)))

    def at(self, k: int) -> np.ndarray:
        """One input row per horizon step for the flight's frame k (its k-th sample)."""
        k = min(max(k, 0), len(self.inputs) - 1)
        first = k + self.offsets
        return (self._sums[first + self._frames] - self._sums[first]) / self._frames[:, None]


class MpcCueingStage:
    """The joint-space MPC for the robot of ``model``, configured by ``config`` (its
    conditioning, vestibular models and ``[mpc]`` table); ``realtime`` applies the
    configuration's deadline; ``future`` the known future of a scripted flight."""

    plans_joints = True
    """The robot stage takes :attr:`joint_target`, not the head cue, for this stage."""

    def __init__(self, model: RobotModel, config: CueingConfig, *, realtime: bool = False,
                 future: KnownFuture | None = None):
        params = config.mpc if realtime else replace(config.mpc, deadline_s=None)
        self.model = model
        self.dt = FRAME_DT
        self.mpc = JointSpaceMpc(model, params, config.vestibular,
                                 collision=CollisionFilter(model))
        self.conditioner = _conditioner(config)
        self.vestibular = VestibularModel(config.vestibular, FRAME_DT, pilots=2)
        self.future = future
        self._warm = False
        self.braked = 0
        self.solve_times: list[float] = []
        """Per frame: the MPC's whole frame and its QP solve [s]."""
        self._events: list[CueEvent] = []
        self._braking = False
        self._frame = 0
        self._previous = np.zeros(3)
        self._target = model.cell.neutral.copy()

    @property
    def events(self) -> list[CueEvent]:
        """The conditioner's events and the MPC's, in time order."""
        return sorted(self.conditioner.events + self._events, key=lambda e: e.t)

    @property
    def joint_target(self) -> np.ndarray:
        """The last frame's target configuration (7,) [m, rad]."""
        return self._target

    def reset(self, first: AircraftSample, q: np.ndarray | None = None) -> None:
        """At rest at q (neutral by default), the filters in the steady state of ``first``."""
        start = self.conditioner.reset(first)
        q = self.model.cell.neutral if q is None else np.asarray(q, float)
        # At the first reset, one frame solved and thrown away: the solver's first call (its
        # import, its workspace) happens here, not in the first frame a real-time run times
        # (a live resume resets too, inside a 60 Hz frame: it need not solve twice).
        self.mpc.reset(q, start.cue_input)
        if not self._warm:
            self.mpc.step(start.cue_input)
            self.mpc.reset(q, start.cue_input)
            self._warm = True
        self._target = self.mpc.positions.copy()
        head = self.mpc.sensing.state(self.mpc.positions, self.mpc.velocities, np.zeros(7))
        self.vestibular.reset(np.concatenate((start.reference, head.f + _ONE_G, head.omega)))
        self._previous = self._euler_rates(head.attitude, head.omega)
        self._events.clear()
        self._frame = 0
        self._braking = False
        self.braked = 0
        self.solve_times = []

    def adopt(self, target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> None:
        """The robot stage passed ``target`` (7,) for this frame, its setpoints ending at
        ``velocity`` and ``acceleration``; where the collision filter or the limiter's
        braking changed the MPC's target, the next frame plans from there."""
        if np.array_equal(target, self._target):
            return
        self.mpc.adopt(target, velocity, acceleration)
        self._target = self.mpc.positions.copy()

    def step(self, s: AircraftSample) -> HeadCue:
        """The cue for sample ``s`` (after :meth:`reset`); the target in :attr:`joint_target`."""
        c = self.conditioner.step(s)
        future = None if self.future is None else self.future.at(self._frame)
        self._frame += 1
        frame = self.mpc.step(c.cue_input, future)
        self.solve_times.append((frame.solve_s, frame.qp_s))
        if not frame.solved:
            self.braked += 1
            if not self._braking:
                why = "ran past its deadline" if frame.late else "found no solution"
                self._events.append(CueEvent(s.t, "mpc-braking", (
                    f"t={s.t:.3f} s: the MPC's solve {why}; braking")))
        self._braking = not frame.solved
        self._target = frame.positions
        head = self.mpc.sensing.state(frame.positions, frame.velocities,
                                        frame.accelerations)
        sensed = self.vestibular.step(np.concatenate((c.reference, head.f + _ONE_G, head.omega)))
        rates = self._euler_rates(head.attitude, head.omega)
        previous, self._previous = self._previous, rates
        return HeadCue(
            t=s.t, position=head.displacement, velocity=head.velocity,
            acceleration=head.acceleration, attitude=head.attitude, angular_velocity=rates,
            angular_acceleration=(rates - previous) / self.dt, tilt=head.attitude[:2].copy(),
            tilt_rate=rates[:2].copy(), f_aircraft=c.reference[:3] - _ONE_G,
            omega_aircraft=c.reference[3:].copy(), f_simulator=head.f,
            omega_simulator=head.omega, sensed_aircraft=sensed[:6],
            sensed_simulator=sensed[6:], held=c.held)

    def run(self, samples: list[AircraftSample]) -> CueSeries:
        """Cues for a whole recording from a fresh :meth:`reset` on its first sample, the
        targets in the series' ``joints``."""
        self.reset(samples[0])
        cues, targets = [], []
        for s in samples:
            cues.append(self.step(s))
            targets.append(self._target.copy())
        series = CueSeries.of(cues, self.events)
        series.joints = np.array(targets)
        return series

    @staticmethod
    def _euler_rates(attitude: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Euler angle rates [rad/s] of body rates ω (p, q, r) at ``attitude`` (roll, pitch)."""
        phi, theta = attitude[0], attitude[1]
        p, q, r = omega
        sf, cf, ct = np.sin(phi), np.cos(phi), np.cos(theta)
        return np.array((p + (q * sf + r * cf) * np.tan(theta), q * cf - r * sf,
                         (q * sf + r * cf) / ct))

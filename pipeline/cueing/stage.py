"""The cueing stage: aircraft samples in, head cues out, streaming or over a whole recording.

Per frame: input conditioning (guard, gravity, spike pre-filter, scaling), the washout, the
tilt coordinator, the head kinematics (the simulator pilot's specific force and body rates
from the head's acceleration and attitude), and the vestibular model of both pilots.

:meth:`CueingStage.step` is the streaming form (constant time, state kept in the stage);
:meth:`CueingStage.run` the batch form. Both use the same conditioner, the same discrete
systems with the same arithmetic and the same tilt coordinator, so they give the same numbers.
Indices into a washout output ``w`` follow the layout of :mod:`pipeline.cueing.washouts.base`: 0-2 head
position, 3-5 velocity, 6-8 acceleration, 9-11 attitude, 12-14 its rates, 15-16 tilt targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aircraft.flight_model import FRAME_DT
from aircraft.sample import AircraftSample
from aircraft.units import G0
from pipeline.cueing.conditioning import CueEvent, InputConditioner
from pipeline.cueing.head_cue import CUEING_TO_CELL, HeadCue
from pipeline.cueing.scaling import AxisScaling
from pipeline.cueing.tilt import TiltCoordinator
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularModel, VestibularParams
from pipeline.cueing.washouts.base import (
    ACCELERATION,
    PITCH_TILT,
    POSITION,
    ROLL_TILT,
    TILT_TARGET,
    VELOCITY,
    Washout,
)
from pipeline.errors import WashoutOverflow

_GRAVITY = np.array((0.0, 0.0, G0))  # in the cueing frame (z down)
_TO_CELL = CUEING_TO_CELL.diagonal().copy()


@dataclass
class CueSeries:
    """A batch of cues: each field of :class:`HeadCue` as an array with the frame first."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    attitude: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    tilt: np.ndarray
    tilt_rate: np.ndarray
    f_aircraft: np.ndarray
    omega_aircraft: np.ndarray
    f_simulator: np.ndarray
    omega_simulator: np.ndarray
    sensed_aircraft: np.ndarray
    sensed_simulator: np.ndarray
    held: np.ndarray
    events: list[CueEvent] = field(default_factory=list)
    joints: np.ndarray | None = None
    """The target configurations (N, 7) of a joint-space cueing; None from a washout."""

    def __len__(self) -> int:
        return len(self.t)

    def raw_signals(self) -> tuple[np.ndarray, np.ndarray]:
        """(aircraft, simulator) raw signals per channel, (N, 6): specific force less the 1 g
        of level flight [m/s²], then body rates [rad/s] (the order of the vestibular axes)."""
        return (np.hstack([self.f_aircraft + _GRAVITY, self.omega_aircraft]),
                np.hstack([self.f_simulator + _GRAVITY, self.omega_simulator]))

    def cue(self, k: int) -> HeadCue:
        return HeadCue(*(getattr(self, name)[k] for name in HeadCue.__dataclass_fields__))

    @classmethod
    def of(cls, cues: list[HeadCue], events: list[CueEvent] = ()) -> CueSeries:
        """The series of cues streamed frame by frame (by :meth:`CueingStage.step`)."""
        return cls(*(np.array([getattr(c, name) for c in cues])
                     for name in HeadCue.__dataclass_fields__), events=list(events))


class CueingStage:
    """One washout with its conditioning, tilt coordination and vestibular models.

    Its cue is a head pose for the robot stage's IK (``plans_joints`` False).

    dt: frame period [s]; tilt_rate_limit [rad/s]; tilt_acceleration_limit [rad/s²]; hold_s
    [s]; spike_threshold [m/s²] or None; band_limit [rad/s] or None (see
    :mod:`pipeline.cueing.conditioning`).
    """

    plans_joints = False

    def __init__(self, washout: Washout, scaling: AxisScaling, dt: float = FRAME_DT, *,
                 tilt_rate_limit: float = math.radians(3.0),
                 tilt_acceleration_limit: float = math.radians(6.0),
                 vestibular: VestibularParams = DEFAULT_VESTIBULAR,
                 hold_s: float = 0.5, recover_frames: int = 30,
                 spike_threshold: float | None = None, band_limit: float | None = 25.0):
        self.washout = washout
        self.dt = dt
        self.scaling = scaling
        self.conditioner = InputConditioner(dt, hold_s, recover_frames, spike_threshold,
                                            band_limit)
        self.system = washout.system(dt)
        self.tilt = TiltCoordinator(tilt_rate_limit, dt, tilt_acceleration_limit)
        self.vestibular = VestibularModel(vestibular, dt, pilots=2)
        self._rates = (0.0, 0.0, 0.0)

    @property
    def events(self) -> list[CueEvent]:
        return self.conditioner.events

    def reset(self, first: AircraftSample) -> None:
        """Starts the filters in the steady state of ``first`` (a run that starts in cruise
        does not jump) and the cabin level: the head starts at neutral, where the robot is,
        and the tilt the steady state asks for (11° for the take-off power of a ground start)
        comes in at the tilt coordinator's rate and acceleration limits, not as a lurch."""
        start = self.conditioner.reset(first)
        u0 = self.scaling.apply(start.cue_input)
        self.system.reset(u0)
        w = (self.system.dc_gain() @ u0).tolist()
        self.tilt.reset(0.0, 0.0)
        attitude, rates, f_sim, omega_sim = _pose(w, (0.0, 0.0, 0.0, 0.0))
        self._rates = rates
        self.vestibular.reset(np.array((*start.reference.tolist(), f_sim[0], f_sim[1],
                                        f_sim[2] + G0, *omega_sim)))

    def step(self, s: AircraftSample) -> HeadCue:
        """The cue for sample ``s`` (after :meth:`reset`)."""
        c = self.conditioner.step(s)
        # Python floats from here on: scalar arithmetic on them is several times cheaper than
        # on numpy scalars, and gives the same IEEE results.
        w = self.system.step(self.scaling.apply_frame(c.cue_input.tolist())).tolist()
        # The conditioner lets only finite values in: a non-finite sum is the filter's own.
        if not math.isfinite(sum(w)):
            raise WashoutOverflow(self.washout.name, s.t)
        tilt = self.tilt.step(w[ROLL_TILT], w[PITCH_TILT])
        attitude, rates, f_sim, omega_sim = _pose(w, tilt)
        reference = c.reference.tolist()
        sensed = self.vestibular.step(np.array((*reference, f_sim[0], f_sim[1], f_sim[2] + G0,
                                                *omega_sim)))
        previous, self._rates = self._rates, rates
        dt = self.dt
        # One buffer for every vector of the cue (sliced below); cueing frame to cell frame
        # is T = diag(1, -1, -1), as _TO_CELL in the batch form.
        b = np.array((
            w[0], -w[1], -w[2], w[3], -w[4], -w[5], w[6], -w[7], -w[8],
            *attitude, *rates,
            (rates[0] - previous[0]) / dt, (rates[1] - previous[1]) / dt,
            (rates[2] - previous[2]) / dt,
            *tilt, reference[0], reference[1], reference[2] - G0, *reference[3:],
            *f_sim, *omega_sim,
        ))
        return HeadCue(
            t=s.t, position=b[0:3], velocity=b[3:6], acceleration=b[6:9], attitude=b[9:12],
            angular_velocity=b[12:15], angular_acceleration=b[15:18], tilt=b[18:20],
            tilt_rate=b[20:22], f_aircraft=b[22:25], omega_aircraft=b[25:28],
            f_simulator=b[28:31], omega_simulator=b[31:34],
            sensed_aircraft=sensed[:6], sensed_simulator=sensed[6:], held=c.held,
        )

    def run(self, samples: list[AircraftSample]) -> CueSeries:
        """Cues for a whole recording, from a fresh :meth:`reset` on its first sample."""
        self.reset(samples[0])
        cue_input, reference, held = self.conditioner.run(samples)
        w = self.system.run(self.scaling.apply(cue_input))
        overflow = ~np.isfinite(w).all(axis=1)
        if overflow.any():
            raise WashoutOverflow(self.washout.name, samples[int(np.argmax(overflow))].t)
        tilt = self.tilt.run(w[:, TILT_TARGET])
        attitude, rates, f_sim, omega_sim = _pose_batch(w, tilt)
        sensed = self.vestibular.run(np.hstack([reference, f_sim + _GRAVITY, omega_sim]))
        previous = np.vstack([self._rates, rates[:-1]])
        self._rates = tuple(rates[-1].tolist())
        return CueSeries(
            t=np.array([s.t for s in samples]),
            position=w[:, POSITION] * _TO_CELL,
            velocity=w[:, VELOCITY] * _TO_CELL,
            acceleration=w[:, ACCELERATION] * _TO_CELL,
            attitude=attitude,
            angular_velocity=rates,
            angular_acceleration=(rates - previous) / self.dt,
            tilt=tilt[:, :2],
            tilt_rate=tilt[:, 2:],
            f_aircraft=reference[:, :3] - _GRAVITY,
            omega_aircraft=reference[:, 3:],
            f_simulator=f_sim,
            omega_simulator=omega_sim,
            sensed_aircraft=sensed[:, :6],
            sensed_simulator=sensed[:, 6:],
            held=held,
            events=list(self.events),
        )


def _pose(w: list[float], tilt: tuple[float, ...]) -> tuple[tuple[float, float, float], ...]:
    """Attitude, Euler rates, specific force and body rates of the simulator pilot for one
    washout output ``w`` and tilt (roll, pitch, roll rate, pitch rate), as tuples of floats:
    the formulas of :func:`_pose_batch` on scalars."""
    phi, theta, psi = w[9] + tilt[0], w[10] + tilt[1], w[11]
    dphi, dtheta, dpsi = w[12] + tilt[2], w[13] + tilt[3], w[14]
    sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    ax, ay, az = w[6], w[7], w[8] - G0
    f_sim = (
        ct * cp * ax + ct * sp * ay - st * az,
        (sf * st * cp - cf * sp) * ax + (sf * st * sp + cf * cp) * ay + sf * ct * az,
        (cf * st * cp + sf * sp) * ax + (cf * st * sp - sf * cp) * ay + cf * ct * az,
    )
    omega = (dphi - dpsi * st, dtheta * cf + dpsi * sf * ct, -dtheta * sf + dpsi * cf * ct)
    return (phi, theta, psi), (dphi, dtheta, dpsi), f_sim, omega


def _pose_batch(w: np.ndarray, tilt: np.ndarray) -> tuple[np.ndarray, ...]:
    """:func:`_pose` for N frames at once: w (N, 17), tilt (N, 4)."""
    phi, theta, psi = w[:, 9] + tilt[:, 0], w[:, 10] + tilt[:, 1], w[:, 11]
    dphi, dtheta, dpsi = w[:, 12] + tilt[:, 2], w[:, 13] + tilt[:, 3], w[:, 14]
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    ax, ay, az = w[:, 6], w[:, 7], w[:, 8] - G0
    f_sim = np.stack([
        ct * cp * ax + ct * sp * ay - st * az,
        (sf * st * cp - cf * sp) * ax + (sf * st * sp + cf * cp) * ay + sf * ct * az,
        (cf * st * cp + sf * sp) * ax + (cf * st * sp - sf * cp) * ay + cf * ct * az,
    ], axis=1)
    omega = np.stack([dphi - dpsi * st, dtheta * cf + dpsi * sf * ct, -dtheta * sf + dpsi * cf * ct],
                     axis=1)
    return np.stack([phi, theta, psi], axis=1), np.stack([dphi, dtheta, dpsi], axis=1), f_sim, omega

"""A scripted flight model: specific force and body rates as functions of time.

It stands in for JSBSim wherever the aircraft itself is not under test: the cueing and
robot stages, the recording, the input guard. Controls are accepted and ignored. Attitude
is integrated from the body rates (ZYX Euler kinematics); angular accelerations are the
frame-to-frame difference of the rates; position, height and airspeed stay as the initial
condition sets them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from aircraft.flight_model import (
    FRAME_DT,
    Controls,
    EngineFailure,
    FlightModel,
    InitialCondition,
)
from aircraft.sample import AircraftSample, FlightPhase
from aircraft.units import G0

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class MotionScript:
    """What the mock flies: ``motion(t)`` returns (specific force [m/s²], body rates [rad/s]),
    both in body axes, at time t [s]."""

    motion: Callable[[float], tuple[Vector3, Vector3]]

    @staticmethod
    def level() -> "MotionScript":
        """Straight and level flight: f = (0, 0, -g), no rotation."""
        return MotionScript(lambda t: ((0.0, 0.0, -G0), (0.0, 0.0, 0.0)))

    @staticmethod
    def surge_step(amplitude: float, start: float) -> "MotionScript":
        """A step of ``amplitude`` [m/s²] in fx at ``start`` [s], on top of level flight."""
        return MotionScript(lambda t: ((amplitude if t >= start else 0.0, 0.0, -G0),
                                       (0.0, 0.0, 0.0)))

    @staticmethod
    def sine(axis: int, amplitude: float, frequency: float, rotational: bool = False) -> "MotionScript":
        """A sinusoid on one axis (0, 1, 2 = x, y, z) of the specific force [m/s²] or, with
        ``rotational``, of the body rates [rad/s]; frequency in [Hz]."""

        def motion(t: float) -> tuple[Vector3, Vector3]:
            f = [0.0, 0.0, -G0]
            w = [0.0, 0.0, 0.0]
            value = amplitude * math.sin(2 * math.pi * frequency * t)
            if rotational:
                w[axis] += value
            else:
                f[axis] += value
            return tuple(f), tuple(w)

        return MotionScript(motion)

    @staticmethod
    def from_arrays(t: np.ndarray, f: np.ndarray, omega: np.ndarray) -> "MotionScript":
        """Linear interpolation of sampled series: t (N,) [s], f (N, 3), omega (N, 3)."""
        t = np.asarray(t, dtype=float)
        f = np.asarray(f, dtype=float)
        omega = np.asarray(omega, dtype=float)

        def motion(time: float) -> tuple[Vector3, Vector3]:
            fi = tuple(float(np.interp(time, t, f[:, k])) for k in range(3))
            wi = tuple(float(np.interp(time, t, omega[:, k])) for k in range(3))
            return fi, wi

        return MotionScript(motion)


class MockFlightModel(FlightModel):
    """Replays a :class:`MotionScript` at 60 Hz. engines: length of the throttle tuple."""

    def __init__(self, script: MotionScript, engines: int = 1):
        self._script = script
        self._engines = engines
        self._initial: InitialCondition | None = None
        self._frame = 0
        self._euler = np.zeros(3)
        self._rates = np.zeros(3)
        self.failed_engines: list[int] = []

    @property
    def engines(self) -> int:
        return self._engines

    def start(self, initial: InitialCondition) -> AircraftSample:
        self._initial = initial
        self._frame = 0
        self._euler = np.array([0.0, initial.climb_angle, initial.heading])
        _, rates = self._script.motion(0.0)
        self._rates = np.array(rates)
        return self._sample(np.zeros(3))

    def step(self, controls: Controls) -> AircraftSample:
        if self._initial is None:
            raise RuntimeError("MockFlightModel.step before start")
        self._frame += 1
        t = self._frame * FRAME_DT
        _, rates = self._script.motion(t)
        rates = np.array(rates)
        phi, theta, _ = self._euler
        p, q, r = (self._rates + rates) / 2.0
        # ZYX Euler-angle kinematics, integrated with the mid-frame rates.
        c_theta = max(math.cos(theta), 1e-6)
        euler_rate = np.array((
            p + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta),
            q * math.cos(phi) - r * math.sin(phi),
            (q * math.sin(phi) + r * math.cos(phi)) / c_theta,
        ))
        self._euler = self._euler + euler_rate * FRAME_DT
        self._euler[2] %= 2 * math.pi
        accel = (rates - self._rates) / FRAME_DT
        self._rates = rates
        return self._sample(accel)

    def fail_engine(self, failure: EngineFailure) -> None:
        self.failed_engines.append(failure.index)

    def _sample(self, accel: np.ndarray) -> AircraftSample:
        ic = self._initial
        t = self._frame * FRAME_DT
        f, _ = self._script.motion(t)
        on_ground = ic.ground
        return AircraftSample(
            t=t, fx=f[0], fy=f[1], fz=f[2],
            p=float(self._rates[0]), q=float(self._rates[1]), r=float(self._rates[2]),
            pdot=float(accel[0]), qdot=float(accel[1]), rdot=float(accel[2]),
            phi=float(self._euler[0]), theta=float(self._euler[1]), psi=float(self._euler[2]),
            lat=ic.lat, lon=ic.lon, alt_msl=ic.terrain_msl + ic.alt_agl, alt_agl=ic.alt_agl,
            climb_rate=0.0, airspeed=ic.airspeed, groundspeed=ic.airspeed,
            mach=ic.airspeed / 340.29, nz=-f[2] / G0, wow=on_ground,
            phase=FlightPhase.GROUND if on_ground else FlightPhase.CRUISE,
        )

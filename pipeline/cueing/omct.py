"""The Objective Motion Cueing Test (ICAO 9625 Ed. 4, docs/explanation/fidelity.md): sinusoidal aircraft
inputs at twelve frequencies, and the gain and phase of the simulator pilot's response
relative to the aircraft pilot's, measured at steady state.

Ten tests. The direct ones compare like with like: roll, pitch, yaw (aircraft body rate in,
simulator body rate out [rad/s per rad/s]), surge, sway, heave (aircraft specific force in,
simulator specific force out [m/s² per m/s²]). The cross-couplings compare the simulator's
response with what a rotation or a tilt would give:

- ``pitch-surge`` and ``roll-sway``: the aircraft rotates (body rate in); the output is the
  simulator's specific force in x (y), referred to g·θ (−g·φ), the specific force a platform
  that copied the aircraft's attitude would leak. Gain 1: the whole tilt leaks; 0: none.
- ``surge-pitch`` and ``sway-roll``: the aircraft accelerates (specific force in); the output
  is the simulator's pitch (roll) attitude, referred to fx/g (−fy/g), the tilt that would
  give the same sustained specific force. Gain 1: full tilt coordination.

Phases are of the output relative to the reference [deg], in (−180, 180]. Amplitudes are
small enough to stay on the linear part of the scaling and, up to 2.5 rad/s, under the tilt
coordinator's limits (:data:`AMPLITUDES`; above, the tilt of the coordination tests reaches
its acceleration limit, and those points are flagged); the response is fitted (sine,
cosine, offset, least squares) over the last whole periods of a run long enough for the
washout's slowest mode to settle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft.flight_model import FRAME_DT
from aircraft.sample import AircraftSample, FlightPhase
from aircraft.units import G0

FREQUENCIES = (0.100, 0.158, 0.251, 0.398, 0.631, 1.000, 1.585, 2.512, 3.981, 6.310, 10.00,
               15.85)
"""The OMCT frequencies [rad/s]."""

AMPLITUDES = {"rotation": math.radians(2.0), "translation": 0.2}
"""Input amplitudes: body rate [rad/s] and specific force [m/s²]."""

SETTLE_S = 40.0
"""Least time [s] a run settles before the fit (and at least two periods)."""

MEASURED_PERIODS = 3
"""Whole periods the response is fitted over (at least 4 s)."""

HIGH = (0.8, 20.0)
MEDIUM = (0.5, 40.0)
"""Fidelity class boundaries at 1 rad/s (after Sinacori and Schroeder, chosen for robocue):
high = gain ≥ 0.8 and |phase| ≤ 20°; medium = gain ≥ 0.5 and |phase| ≤ 40°; low otherwise."""

BOUNDARIES = ("high: gain >= 0.8 and |phase| <= 20 deg; medium: gain >= 0.5 and |phase| <= 40 "
              "deg; low otherwise (at 1 rad/s, after Sinacori and Schroeder)")


@dataclass(frozen=True, slots=True)
class OmctTest:
    """One test: the aircraft input (index into fx, fy, fz, p, q, r), and the simulator
    output and the reference it is compared with (see the module docstring)."""

    name: str
    input: int
    output: str  # "omega", "f" or "attitude": the simulator pilot's body rates, specific force,
    #              or Euler attitude
    axis: int  # of the output
    reference: str  # "input", "tilt-leak" (g·angle of the aircraft) or "tilt" (input / g)
    sign: float = 1.0  # of the reference

    @property
    def rotational_input(self) -> bool:
        return self.input >= 3

    @property
    def amplitude(self) -> float:
        return AMPLITUDES["rotation" if self.rotational_input else "translation"]


TESTS = (
    OmctTest("roll", 3, "omega", 0, "input"),
    OmctTest("pitch", 4, "omega", 1, "input"),
    OmctTest("yaw", 5, "omega", 2, "input"),
    OmctTest("surge", 0, "f", 0, "input"),
    OmctTest("sway", 1, "f", 1, "input"),
    OmctTest("heave", 2, "f", 2, "input"),
    OmctTest("pitch-surge", 4, "f", 0, "tilt-leak"),
    OmctTest("roll-sway", 3, "f", 1, "tilt-leak", -1.0),
    OmctTest("surge-pitch", 0, "attitude", 1, "tilt"),
    OmctTest("sway-roll", 1, "attitude", 0, "tilt", -1.0),
)
DIRECT = ("roll", "pitch", "yaw", "surge", "sway", "heave")
TEST_NAMES = tuple(t.name for t in TESTS)


def omct_test(name: str) -> OmctTest:
    return next(t for t in TESTS if t.name == name)


def _measured_span(omega: float) -> float:
    """Whole periods [s] the fit covers: at least MEASURED_PERIODS and 4 s."""
    period = 2 * math.pi / omega
    return period * math.ceil(max(MEASURED_PERIODS * period, 4.0) / period - 1e-9)


def duration(omega: float) -> float:
    """Seconds a test at ``omega`` [rad/s] runs: the settling, then the measured periods."""
    return max(SETTLE_S, 4 * math.pi / omega) + _measured_span(omega)


def measured_from(omega: float) -> float:
    """Time [s] from which the response is fitted: a whole number of periods before the end."""
    return duration(omega) - _measured_span(omega)


def input_signal(test: OmctTest, omega: float, t: np.ndarray) -> np.ndarray:
    """The input's deviation from level flight at times ``t`` [s]."""
    return test.amplitude * np.sin(omega * t)


def samples(test: OmctTest, omega: float) -> list[AircraftSample]:
    """The aircraft samples of ``test`` at ``omega`` [rad/s]: level flight (f = (0, 0, −g))
    with the sinusoid on the test's input, from t = 0 (where it is zero: the run starts in
    the steady state of level flight)."""
    t = np.arange(int(round(duration(omega) / FRAME_DT)) + 1) * FRAME_DT
    values = np.zeros((len(t), 6))
    values[:, 2] = -G0
    values[:, test.input] += input_signal(test, omega, t)
    rates = values[:, 3:]
    accelerations = np.vstack([np.zeros(3), np.diff(rates, axis=0) / FRAME_DT])
    attitude = np.cumsum(rates, axis=0) * FRAME_DT  # small angles: enough for the record
    return [AircraftSample(t=float(t[k]), fx=v[0], fy=v[1], fz=v[2], p=v[3], q=v[4], r=v[5],
                           pdot=a[0], qdot=a[1], rdot=a[2], phi=e[0], theta=e[1], psi=e[2],
                           lat=0.0, lon=0.0, alt_msl=1000.0, alt_agl=1000.0, climb_rate=0.0,
                           airspeed=50.0, groundspeed=50.0, mach=0.15, nz=1.0, wow=False,
                           phase=FlightPhase.CRUISE)
            for k, (v, a, e) in enumerate(zip(values.tolist(), accelerations.tolist(),
                                              attitude.tolist(), strict=True))]


def reference_signal(test: OmctTest, omega: float, t: np.ndarray) -> np.ndarray:
    """What the output is compared with, at times ``t`` [s]."""
    u = input_signal(test, omega, t)
    if test.reference == "input":
        return u
    if test.reference == "tilt":
        return test.sign * u / G0
    # The aircraft's attitude about the rotated axis: the integral of its body rate.
    angle = test.amplitude / omega * (1.0 - np.cos(omega * t))
    return test.sign * G0 * angle


def phasor(t: np.ndarray, y: np.ndarray, omega: float) -> complex:
    """The complex amplitude of ``y`` at ``omega``: y ≈ Re(c·e^{iωt}) + offset, least squares."""
    basis = np.column_stack([np.cos(omega * t), -np.sin(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)


@dataclass(frozen=True, slots=True)
class Response:
    """Gain (output over reference) and phase [deg] of the output relative to the reference."""

    gain: float
    phase_deg: float

    @classmethod
    def of(cls, t: np.ndarray, output: np.ndarray, reference: np.ndarray,
           omega: float) -> Response:
        out, ref = phasor(t, output, omega), phasor(t, reference, omega)
        ratio = out / ref
        phase = math.degrees(math.atan2(ratio.imag, ratio.real))
        return cls(abs(ratio), 180.0 if phase == -180.0 else phase)

    @property
    def fidelity(self) -> str:
        """high, medium or low (:data:`BOUNDARIES`)."""
        for name, (gain, phase) in (("high", HIGH), ("medium", MEDIUM)):
            if self.gain >= gain and abs(self.phase_deg) <= phase:
                return name
        return "low"


def output_signal(test: OmctTest, f: np.ndarray, omega_body: np.ndarray,
                  attitude: np.ndarray) -> np.ndarray:
    """The test's output from the simulator pilot's specific force and body rates (N, 3, body
    axes) and Euler attitude (N, 3: roll, pitch, yaw)."""
    return {"f": f, "omega": omega_body, "attitude": attitude}[test.output][:, test.axis]


def respond(test: OmctTest, omega: float, t: np.ndarray, f: np.ndarray,
            omega_body: np.ndarray, attitude: np.ndarray) -> Response:
    """The response of one run, fitted over its measured periods."""
    keep = t >= measured_from(omega) - 1e-9
    return Response.of(t[keep], output_signal(test, f, omega_body, attitude)[keep],
                       reference_signal(test, omega, t[keep]), omega)

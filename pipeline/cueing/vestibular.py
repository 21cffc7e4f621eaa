"""The human vestibular model (Telban & Cardullo, NASA CR-2005-213747; thesis Tables 6.1, 6.2).

Otolith, per axis, specific force f [m/s²] to sensed specific force [m/s²]:

    f̂/f = K·(τ_L s + 1) / ((τ_1 s + 1)(τ_2 s + 1))                   steady-state gain K = 0.4

Semicircular canal, per axis, angular rate ω [rad/s] to sensed rate:

    ω̂/ω = k·τ_a·τ_1·s²·(τ_L s + 1) / ((τ_a s + 1)(τ_1 s + 1)(τ_2 s + 1))

with k = 28.6479 (roll, pitch) and 35.8099 (yaw), that is 0.5·180/π and 0.625·180/π: between
the corners the sensed output is 0.5 (0.625) times the rate in deg/s. Sensed rates are in
those units ("sensed deg/s"), and so are the canal thresholds 2.0, 2.0, 1.6. The otolith
thresholds 0.17, 0.17, 0.28 m/s² apply to the sensed specific force.

These are the corrected forms (docs, cueing models: vestibular; the thesis prints the otolith
gain inverted and the canal denominator as a sum). The otoliths are driven by the specific force
less the 1 g of level flight, f - (0, 0, -g), so that a sensed value is a deviation from
sitting still and the thresholds apply to it directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import block_diag
from scipy.signal import tf2ss

from aircraft.motion_axes import MOTION_AXES
from pipeline.cueing.lti import DiscreteLTI

AXES = MOTION_AXES
"""The vestibular channels: otoliths x, y, z, then canals roll, pitch, yaw."""
"""The six vestibular channels: otoliths x, y, z, then canals roll, pitch, yaw."""


@dataclass(frozen=True, slots=True)
class OtolithParams:
    """gain K (dimensionless), time constants tau_1, tau_2, tau_l [s], threshold [m/s²]."""

    gain: float = 0.4
    tau_1: float = 5.0
    tau_2: float = 0.016
    tau_l: float = 10.0
    threshold: float = 0.17

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """(numerator, denominator) coefficients in descending powers of s."""
        num = self.gain * np.array([self.tau_l, 1.0])
        den = np.polymul([self.tau_1, 1.0], [self.tau_2, 1.0])
        return num, den


@dataclass(frozen=True, slots=True)
class CanalParams:
    """gain k [sensed deg/s per rad/s], time constants tau_a, tau_1, tau_2, tau_l [s],
    threshold [sensed deg/s]."""

    gain: float = 28.6479
    tau_a: float = 80.0
    tau_1: float = 5.73
    tau_2: float = 0.005
    tau_l: float = 0.06
    threshold: float = 2.0

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        num = self.gain * self.tau_a * self.tau_1 * np.polymul([1.0, 0.0, 0.0], [self.tau_l, 1.0])
        den = np.polymul(np.polymul([self.tau_a, 1.0], [self.tau_1, 1.0]), [self.tau_2, 1.0])
        return num, den


def siso_ss(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...]:
    """A state-space realisation (A, B, C, D) of num/den."""
    return tf2ss(num, den)


@dataclass(frozen=True, slots=True)
class VestibularParams:
    """Otoliths x, y, z and canals roll, pitch, yaw."""

    otoliths: tuple[OtolithParams, OtolithParams, OtolithParams] = (
        OtolithParams(), OtolithParams(), OtolithParams(threshold=0.28))
    canals: tuple[CanalParams, CanalParams, CanalParams] = (
        CanalParams(), CanalParams(), CanalParams(gain=35.8099, threshold=1.6))

    def channel(self, axis: int) -> OtolithParams | CanalParams:
        """Parameters of channel ``axis`` (0..5 in the order of :data:`AXES`)."""
        return self.otoliths[axis] if axis < 3 else self.canals[axis - 3]

    @property
    def thresholds(self) -> np.ndarray:
        """Perception thresholds of the six channels (m/s² for x, y, z; sensed deg/s after)."""
        return np.array([self.channel(k).threshold for k in range(6)])

    def continuous(self) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) of the six channels side by side: 6 inputs, 6 outputs."""
        blocks = [siso_ss(*self.channel(k).transfer_function()) for k in range(6)]
        a = block_diag(*[blk[0] for blk in blocks])
        b = block_diag(*[blk[1] for blk in blocks])
        c = block_diag(*[blk[2] for blk in blocks])
        d = block_diag(*[blk[3] for blk in blocks])
        return a, b, c, d


DEFAULT_VESTIBULAR = VestibularParams()
"""The Telban & Cardullo parameters of the thesis."""


class VestibularModel:
    """The six channels discretised at ``dt`` [s] (first-order hold); input (fx, fy, fz + g,
    p, q, r), output the sensed signals in the order of :data:`AXES`. ``pilots`` copies run
    side by side (the aircraft pilot and the simulator pilot), inputs and outputs
    concatenated."""

    def __init__(self, params: VestibularParams, dt: float, pilots: int = 1):
        self.params = params
        a, b, c, d = params.continuous()
        if pilots > 1:
            a, b, c, d = (block_diag(*([m] * pilots)) for m in (a, b, c, d))
        # First-order hold: the canals' fastest pole (1/tau_2 = 200 rad/s) lies above the
        # 60 Hz Nyquist frequency, and a zero-order hold turns each frame's step of the input
        # into a spike of sensed rate (24 sensed deg/s at the circuit's sharpest roll input
        # where the continuous response to the interpolated input peaks at 9.0); with the
        # input linear between samples the discrete model is exact for that input, at any
        # frame rate.
        self.system = DiscreteLTI.from_continuous(a, b, c, d, dt, method="foh")

    def reset(self, u0: np.ndarray | None = None) -> None:
        self.system.reset(u0)

    def step(self, u: np.ndarray) -> np.ndarray:
        return self.system.step(u)

    def run(self, u: np.ndarray) -> np.ndarray:
        return self.system.run(u)

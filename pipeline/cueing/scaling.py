"""Input scaling and limiting: the third-order polynomial of the thesis (§5.2), per axis.

x_z = sign(x_a) · P(|x_a|) with P(x) = p3·x³ + p2·x² + p1·x, P(0) = 0, P(x_amax) = x_zmax,
P'(0) = s0 and P'(x_amax) = s1; above x_amax the output is held at x_zmax. Applied
odd-symmetrically: as printed, the x² term would make P(-6) differ from -P(6). The parameters
are rejected when P is not increasing on [0, x_amax] (the output would fold back).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.errors import CueingConfigError


@dataclass(frozen=True, slots=True)
class PolynomialScaling:
    """One axis. x_amax: input at which the output saturates; x_zmax: the output there (in the
    axis's unit: m/s² or rad/s); s0, s1: slopes at 0 and at x_amax (dimensionless)."""

    x_amax: float
    x_zmax: float
    s0: float
    s1: float

    def __post_init__(self) -> None:
        if not (self.x_amax > 0 and self.x_zmax > 0):
            raise CueingConfigError(
                f"scaling needs x_amax > 0 and x_zmax > 0 (got {self.x_amax}, {self.x_zmax})")
        if self.s0 < 0 or self.s1 < 0:
            raise CueingConfigError(f"scaling slopes must not be negative (got {self.s0}, {self.s1})")
        if not self.is_monotonic():
            raise CueingConfigError(
                f"scaling x_amax={self.x_amax:g}, x_zmax={self.x_zmax:g}, s0={self.s0:g}, "
                f"s1={self.s1:g} is not increasing on [0, x_amax]")

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        """(p0, p1, p2, p3) of P."""
        a, z, s0, s1 = self.x_amax, self.x_zmax, self.s0, self.s1
        p2 = (3 * z - 2 * s0 * a - s1 * a) / a**2
        p3 = (s0 * a - 2 * z + s1 * a) / a**3
        return 0.0, s0, p2, p3

    def is_monotonic(self) -> bool:
        """True when P' > 0 on the open interval (0, x_amax) (checked at its extremum)."""
        _, p1, p2, p3 = self.coefficients
        # P'(x) = p1 + 2 p2 x + 3 p3 x²: a quadratic, so its minimum on [0, a] is at an end or
        # at the vertex.
        candidates = [0.0, self.x_amax]
        if p3 != 0.0:
            vertex = -p2 / (3 * p3)
            if 0.0 < vertex < self.x_amax:
                candidates.append(vertex)
        slopes = [p1 + 2 * p2 * x + 3 * p3 * x * x for x in candidates]
        interior = [s for x, s in zip(candidates, slopes, strict=True) if 0.0 < x < self.x_amax]
        return all(s > 0 for s in interior) and min(slopes) >= 0.0

    @property
    def largest_slope(self) -> float:
        """The largest P' on [0, x_amax]: above s0, mid-range inputs come out amplified more
        than small ones (P' is a quadratic: its maximum is at an end or at the vertex)."""
        _, p1, p2, p3 = self.coefficients
        candidates = [0.0, self.x_amax]
        if p3 != 0.0 and 0.0 < -p2 / (3 * p3) < self.x_amax:
            candidates.append(-p2 / (3 * p3))
        return max(p1 + 2 * p2 * x + 3 * p3 * x * x for x in candidates)

    def apply(self, x: np.ndarray | float) -> np.ndarray:
        """Scaled and limited x (same shape as x)."""
        _, p1, p2, p3 = self.coefficients
        magnitude = np.minimum(np.abs(x), self.x_amax)
        return np.copysign(((p3 * magnitude + p2) * magnitude + p1) * magnitude, x)


@dataclass(frozen=True)
class AxisScaling:
    """The six axes: translational x, y, z [m/s²] and rotational roll, pitch, yaw [rad/s]."""

    axes: tuple[PolynomialScaling, ...]

    def __post_init__(self) -> None:
        if len(self.axes) != 6:
            raise CueingConfigError(f"scaling needs 6 axes, got {len(self.axes)}")
        coefficients = np.array([axis.coefficients for axis in self.axes])
        object.__setattr__(self, "_p", coefficients[:, 1:].T.copy())
        object.__setattr__(self, "_amax", np.array([axis.x_amax for axis in self.axes]))
        object.__setattr__(self, "_rows", tuple(
            (axis.x_amax, *axis.coefficients[1:]) for axis in self.axes))

    def apply(self, u: np.ndarray) -> np.ndarray:
        """Scales u of shape (..., 6): (ax, ay, az, p, q, r), all axes in one pass."""
        p1, p2, p3 = self._p
        magnitude = np.minimum(np.abs(u), self._amax)
        return np.copysign(((p3 * magnitude + p2) * magnitude + p1) * magnitude, u)

    def apply_frame(self, u: list[float]) -> np.ndarray:
        """:meth:`apply` for one frame of six Python floats: the same arithmetic on scalars,
        which costs less than six-element array operations in a 60 Hz loop."""
        out = []
        for x, (amax, p1, p2, p3) in zip(u, self._rows, strict=True):
            m = min(abs(x), amax)
            out.append(math.copysign(((p3 * m + p2) * m + p1) * m, x))
        return np.array(out)

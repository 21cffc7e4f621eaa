"""A washout realised from a filter set (the GA-tuned optimal washout, or any W_ij(s)).

Each W_ij drives its simulator input; the platform states follow by integration, as in the
LQR design: an angle is the integral of its rate, a velocity the integral of its
acceleration and a displacement the integral of that, each realised as W/s or W/s² so that
the washout's zeros at the origin cancel the integrators. The rate of the specific-force column
of surge/pitch and sway/roll is the tilt: its angle goes to the tilt target, rate limited
downstream (as for :class:`pipeline.cueing.washouts.optimal.OptimalWashout`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.linalg import block_diag
from scipy.signal import tf2ss

from aircraft.flight_model import FRAME_DT, FRAME_RATE
from pipeline.cueing.lti import DiscreteLTI
from pipeline.cueing.washouts.base import OUTPUTS, PITCH_TILT, ROLL_TILT, Washout
from pipeline.cueing.washouts.filter_set import INPUTS, FilterSet, load_filter_set
from pipeline.errors import CueingConfigError

INPUT_INDEX = {"ax": 0, "ay": 1, "az": 2, "p": 3, "q": 4, "r": 5}
# Per (channel, output row, input): the washout outputs of the signal, its integral and the
# integral of that (None: not an output).
_ROUTES = {
    ("surge-pitch", 0, "q"): (13, 10), ("surge-pitch", 0, "ax"): (None, PITCH_TILT),
    ("surge-pitch", 1, "q"): (6, 3, 0), ("surge-pitch", 1, "ax"): (6, 3, 0),
    ("sway-roll", 0, "p"): (12, 9), ("sway-roll", 0, "ay"): (None, ROLL_TILT),
    ("sway-roll", 1, "p"): (7, 4, 1), ("sway-roll", 1, "ay"): (7, 4, 1),
    ("heave", 0, "az"): (8, 5, 2), ("yaw", 0, "r"): (14, 11),
}


def _ss(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...]:
    if len(den) == 1:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1] / den[0]]])
    return tf2ss(num, den)


def _integrated(num: np.ndarray, den: np.ndarray, times: int) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of W/s^times. A zero of W at the origin cancels an integrator exactly
    (the washout's zeros there are exact zeros of its numerator), so that the platform
    states have a steady state; only what is left is realised as pure integrators."""
    cancelled = 0
    while cancelled < times and len(num) > 1 and num[-1] == 0.0:
        num = num[:-1]
        cancelled += 1
    a, b, c, d = _ss(num, den)
    for _ in range(times - cancelled):
        n = a.shape[0]
        big_a = np.zeros((n + 1, n + 1))
        big_a[:n, :n] = a
        big_a[n, :n] = c[0]
        big_b = np.vstack([b, d])
        big_c = np.zeros((1, n + 1))
        big_c[0, n] = 1.0
        a, b, c, d = big_a, big_b, big_c, np.zeros((1, 1))
    return a, b, c, d


class TunedWashout(Washout):
    """The washout of ``filters``, with the output layout of :mod:`pipeline.cueing.washouts.base`."""

    name = "ga"

    def __init__(self, filters: FilterSet):
        self.filters = filters

    def continuous(self) -> tuple[np.ndarray, ...]:
        # One SISO block per washout output a W_ij feeds: W, W/s, W/s².
        blocks = []
        for channel, i, j, tf in self.filters.cells():
            source = INPUTS[channel][j]
            for times, output in enumerate(_ROUTES[(channel, i, source)]):
                if output is not None:
                    blocks.append((_integrated(tf.num, tf.den, times), INPUT_INDEX[source], output))
        a = block_diag(*[blk[0][0] for blk in blocks])
        n = a.shape[0]
        b = np.zeros((n, 6))
        c = np.zeros((OUTPUTS, n))
        d = np.zeros((OUTPUTS, 6))
        offset = 0
        for (ai, bi, ci, di), source, output in blocks:
            size = ai.shape[0]
            b[offset:offset + size, source] = bi[:, 0]
            c[output, offset:offset + size] += ci[0]
            d[output, source] += di[0, 0]
            offset += size
        return a, b, c, d

    def system(self, dt: float) -> DiscreteLTI:
        return DiscreteLTI.from_continuous(*self.continuous(), dt, method="foh")


def load_tuned_filters(path: Path) -> FilterSet:
    """The filter file at ``path`` (:func:`pipeline.cueing.washouts.filter_set.load_filter_set`), refused
    with :class:`CueingConfigError` if it cannot be run as a washout."""
    filters = load_filter_set(path)
    _check_realisation(path, filters)
    return filters


def _check_realisation(path: Path, filters: FilterSet) -> None:
    """Refuses filters that are stable one by one but cannot be run as a washout: a matrix
    that is not finite once discretised, a pole on or outside the unit circle (an integrator
    that no zero at the origin cancels, so the platform never returns to neutral and the steady
    state of the first sample does not exist)."""
    with np.errstate(all="ignore"):
        try:
            system = TunedWashout(filters).system(FRAME_DT)
            matrices = (system.a, system.b, system.c, system.d)
            finite = all(np.isfinite(m).all() for m in matrices)
            radius = float(np.abs(np.linalg.eigvals(system.a)).max()) if finite else math.inf
            gain = system.dc_gain() if radius < 1 else None
        except (ValueError, np.linalg.LinAlgError):
            finite, radius, gain = False, math.inf, None
    if not finite:
        raise CueingConfigError(f"{path}: the filters are not finite once discretised at "
                                f"{FRAME_RATE} Hz (coefficients too extreme)")
    if radius >= 1:
        raise CueingConfigError(f"{path}: the washout does not return to neutral: a platform "
                                "state integrates without a zero at the origin to cancel it "
                                "(or a pole is too close to the origin to discretise)")
    if not np.isfinite(gain).all():
        raise CueingConfigError(f"{path}: the washout's steady-state gain is not finite "
                                "(coefficients too extreme)")

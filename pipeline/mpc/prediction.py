"""The aircraft's input over the MPC's horizon when its future is not known: the present
input carried forward with its trend, each channel decaying toward rest.

Per channel c and horizon step i starting t_i after now [s]:

    u_i = e^(−t_i/decay_c) · (u₀ + u̇₀ · trend_c · (1 − e^(−t_i/trend_c)))

u₀ the present input, u̇₀ its rate of change (the slope of a least-squares line through the
last :data:`SLOPE_FRAMES` frames' inputs, so that one noisy frame does not swing it), decay_c
and trend_c the ``[mpc]`` keys ``reference_decay_s`` and ``trend_s`` [s]. The trend term
extrapolates the present slope for about trend_c and then levels off: it takes away most of
the phase lag a held input leaves against a sinusoid, and, bounded by u̇₀·trend_c, it cannot
run away on a ramp. A trend of 0 holds the input (decaying).

A channel with an identification window (``[mpc] identify_s`` > 0) is forecast instead by a
model identified on its own recent past (:mod:`pipeline.mpc.identified`), each step's mean,
decaying as above.
"""

from __future__ import annotations

import numpy as np

from aircraft.flight_model import FRAME_DT
from pipeline.mpc.identified import IdentifiedForecast

SLOPE_FRAMES = 4
"""Frames the input's slope is fitted over (the present one included)."""


class InputPredictor:
    """The input over the horizon of ``steps`` [s] with per-channel ``decay_s`` and
    ``trend_s`` [s] (six each; see the module); channels with a positive ``identify_s`` [s]
    forecast by the model identified over that window."""

    def __init__(self, steps: np.ndarray, decay_s: tuple[float, ...], trend_s: tuple[float, ...],
                 identify_s: tuple[float, ...] = (0.0,) * 6):
        starts = np.concatenate(([0.0], np.cumsum(steps)[:-1]))[:, None]
        trend = np.array(trend_s, float)
        self._decay = np.exp(-starts / np.array(decay_s, float))
        with np.errstate(divide="ignore", invalid="ignore"):
            lead = np.where(trend > 0, trend * (1 - np.exp(-starts / np.where(trend > 0, trend, 1))),
                            0.0)
        self._lead = lead  # (steps, 6) [s]: how far the slope is carried at each step's start
        ages = -FRAME_DT * np.arange(SLOPE_FRAMES)[::-1]
        centred = ages - ages.mean()
        self._slope_weights = centred / (centred @ centred)  # least-squares slope of a line
        self._history = np.zeros((SLOPE_FRAMES, 6))
        self._identified = IdentifiedForecast(steps, identify_s, trend_s)

    def reset(self, u: np.ndarray | None) -> None:
        """The input has been ``u`` (rest if None) for a while: no trend."""
        self._history[:] = 0.0 if u is None else np.asarray(u, float)
        self._identified.reset(u)

    def over_horizon(self, u: np.ndarray, future: np.ndarray | None) -> np.ndarray:
        """The input over the horizon given this frame's ``u`` (one call a frame): ``future``
        where it is known (``u`` only taken in, no forecast made), else :meth:`rows`."""
        if future is None:
            return self.rows(u)
        self.observe(u)
        return future

    def observe(self, u: np.ndarray) -> None:
        """This frame's input ``u`` taken in without a forecast (once a frame)."""
        history = self._history
        history[:-1] = history[1:]
        history[-1] = u
        if len(self._identified.channels):
            self._identified.push(u)

    def rows(self, u: np.ndarray) -> np.ndarray:
        """The predicted input (steps, 6) at each step's start, given this frame's ``u`` (one
        call a frame)."""
        self.observe(u)
        rows = u + self._lead * (self._slope_weights @ self._history)
        channels = self._identified.channels
        if len(channels):
            rows[:, channels] = self._identified.forecast()
        return self._decay * rows

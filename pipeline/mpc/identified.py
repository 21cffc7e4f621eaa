"""The aircraft's input over the MPC's horizon from a model of each channel identified on its
own recent past: a sinusoid goes on, a ramp levels off, a steady input is held.

Per channel, every :data:`SAMPLE_FRAMES` frames (Δ = 0.1 s) back over the channel's window,
the input's increments d_n = x_n − x_{n−1} are fitted by least squares with a second-order
autoregression, d_n = a₁·d_{n−1} + a₂·d_{n−2} (the increments remove the channel's level,
which the fit then need not know; two terms are what a sinusoid needs, whose increments obey
it exactly with a₁ = 2·cos(ωΔ), a₂ = −1), with a ridge of :data:`RIDGE` of the data's own
weight for the numerics, and its roots kept where a forecast stays bounded (below). How
far the forecast trusts the kept model is its share w of the increments' mean square it
explains (counting its two parameters against the samples,
so that a window with few changes in it explains little), times r²/(r² + :data:`FLOOR`²)
with r the increments' RMS: the forecast is the held input plus w times what the model adds
to it, and that addition at most the input's span over the window (max − min), and less the
fewer samples carry the window's changes (:data:`EVIDENCE_SAMPLES`), so that noise (which
the model cannot explain), an input changing by less than its floor and a jump are held or
nearly so. The fitted model's two roots z (z² = a₁·z + a₂) are kept where a forecast
stays bounded:

- a pair of complex roots (an oscillation) within a magnitude of e^(−Δ/:data:`MEMORY_S`),
  so that an oscillation is carried on for several seconds, fading;
- real roots (a trend) within [0, e^(−Δ/trend)], trend the channel's ``[mpc] trend_s``
  [s], so that a ramp's slope is carried for about that long and levels off (a negative
  root, an alternation at the sampling's Nyquist rate, is no motion of an aircraft: 0).

The increments are run forward from the last two on the kept model and summed onto the
present input; between the samples the forecast is linear, and each horizon step gets the
mean of the forecast over the frames it covers (as the known future's steps do).
"""

from __future__ import annotations

import math

import numpy as np

from aircraft.flight_model import FRAME_DT
from pipeline.mpc.plans import step_frames

SAMPLE_FRAMES = 6
"""Frames between the fit's samples (Δ = 0.1 s)."""

MEMORY_S = 4.0
"""How long an identified oscillation is carried on [s]: its roots' magnitude at most
e^(−Δ/MEMORY_S)."""

EVIDENCE_SAMPLES = 4.0
"""How many samples' changes a model needs behind it: the trust falls by n⁴/(n⁴ + this⁴),
n = (Σd²)²/Σd⁴ the number of samples that carry the window's changes (1 for a jump, about
two thirds of the window for a sinusoid or a ramp)."""

RIDGE = 1e-6
"""The fit's regularisation, as a share of the data's own weight (numerics only)."""

FLOOR = np.array((3e-3, 3e-3, 3e-3, 3e-4, 3e-4, 3e-4))
"""Per channel, the RMS change per sample [m/s², rad/s] below which the input is held rather
than modelled (about a sixtieth of the otoliths' thresholds, a hundredth of the canals')."""


def _kept(a1: np.ndarray, a2: np.ndarray, real_radius: np.ndarray,
          complex_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(a₁, a₂) per channel with the roots of z² = a₁·z + a₂ moved inside the radii (see
    the module)."""
    disc = a1 * a1 + 4 * a2
    oscillating = disc < 0
    # A complex pair has magnitude √(−a₂): shrunk to the radius, a₁ by the factor, a₂ by its
    # square.
    shrink = np.minimum(1.0, complex_radius / np.sqrt(np.maximum(-a2, 1e-300)))
    root = np.sqrt(np.maximum(disc, 0.0))
    r1 = np.clip((a1 + root) / 2, 0.0, real_radius)
    r2 = np.clip((a1 - root) / 2, 0.0, real_radius)
    return (np.where(oscillating, a1 * shrink, r1 + r2),
            np.where(oscillating, a2 * shrink * shrink, -r1 * r2))


class IdentifiedForecast:
    """Forecasts over the horizon of ``steps`` [s] for the channels whose ``window_s`` [s] is
    positive (six, 0: not identified), their ramps carried for ``trend_s`` [s]."""

    def __init__(self, steps: np.ndarray, window_s: tuple[float, ...],
                 trend_s: tuple[float, ...]):
        window = np.asarray(window_s, float)
        self.channels = np.flatnonzero(window > 0)
        dt = SAMPLE_FRAMES * FRAME_DT
        samples = {int(c): max(int(round(window[c] / dt)), 4) for c in self.channels}
        # The channels in groups of one window length, each group's columns in the output.
        self._groups = [(n, np.array([c for c in self.channels if samples[int(c)] == n]),
                         np.array([j for j, c in enumerate(self.channels)
                                   if samples[int(c)] == n]))
                        for n in sorted(set(samples.values()))]
        longest = max(samples.values(), default=0)
        self._history = np.zeros((longest * SAMPLE_FRAMES + 1, 6))
        self._real_radius = np.array([math.exp(-dt / t) if t > 0 else 0.0 for t in trend_s])
        self._complex_radius = math.exp(-dt / MEMORY_S)
        frames = step_frames(steps)
        total = int(frames.sum())
        self._ahead = -(-total // SAMPLE_FRAMES)  # samples forecast
        # Each step's mean over its frames of the forecast, linear between the samples:
        # rows = means @ samples (the present input first).
        frame_weights = np.zeros((total, self._ahead + 1))
        for k in range(total):
            position = k / SAMPLE_FRAMES  # frame k from now (0: this one), in samples
            low = int(position)
            share = position - low
            frame_weights[k, low] += 1 - share
            if share:
                frame_weights[k, low + 1] += share
        starts = np.concatenate(([0], np.cumsum(frames)[:-1]))
        self._means = np.array([frame_weights[s:s + n].mean(axis=0)
                                for s, n in zip(starts, frames, strict=True)])

    def reset(self, u: np.ndarray | None) -> None:
        """The input has been ``u`` (rest if None) for a while: a steady input."""
        self._history[:] = 0.0 if u is None else np.asarray(u, float)

    def push(self, u: np.ndarray) -> None:
        """This frame's input ``u`` (6,), once a frame."""
        history = self._history
        history[:-1] = history[1:]
        history[-1] = u

    def forecast(self) -> np.ndarray:
        """(steps, k) the forecast step means of the identified channels (in the order of
        :attr:`channels`) after the inputs pushed so far."""
        out = np.empty((self._ahead + 1, len(self.channels)))
        recent = self._history[::-1]
        for n, channels, columns in self._groups:
            x = recent[:n * SAMPLE_FRAMES + 1:SAMPLE_FRAMES, channels][::-1]  # (n+1, k)
            d = np.diff(x, axis=0)
            r1, r2, target = d[1:-1], d[:-2], d[2:]
            g11, g12, g22 = (r1 * r1).sum(0), (r1 * r2).sum(0), (r2 * r2).sum(0)
            b1, b2 = (r1 * target).sum(0), (r2 * target).sum(0)
            squares = target * target
            power = squares.sum(0)
            ridge = RIDGE * (g11 + g22)
            g11r, g22r = g11 + ridge, g22 + ridge
            det = g11r * g22r - g12 * g12
            usable = det > 0
            safe = np.where(usable, det, 1.0)
            a1 = np.where(usable, (g22r * b1 - g12 * b2) / safe, 0.0)
            a2 = np.where(usable, (g11r * b2 - g12 * b1) / safe, 0.0)
            samples = len(target)
            # What the model kept (its roots moved inside the radii) explains of the window:
            # a fit that needs roots outside them (as a jump read off noise does) explains
            # little once they are moved.
            a1, a2 = _kept(a1, a2, self._real_radius[channels], self._complex_radius)
            errors = target - a1 * r1 - a2 * r2
            residual = (errors ** 2).sum(0) / max(samples - 2, 1)
            some = power > 0
            explained = np.where(some, 1.0 - residual * samples / np.where(some, power, 1.0), 0.0)
            mean_square = power / samples
            floor = FLOOR[channels] ** 2
            trust = np.maximum(explained, 0.0) * mean_square / (mean_square + floor)
            # A model read off one or two changes (a jump, a manoeuvre's first moments) is
            # not trusted: the samples that carry the window's changes, counted.
            carrying = power * power / np.maximum((squares * squares).sum(0), 1e-300)
            trust *= carrying ** 4 / (carrying ** 4 + EVIDENCE_SAMPLES ** 4)
            span = x.max(axis=0) - x.min(axis=0)
            steps = np.empty((self._ahead + 2, len(channels)))
            steps[0], steps[1] = d[-2], d[-1]
            for k in range(2, self._ahead + 2):
                np.add(a1 * steps[k - 1], a2 * steps[k - 2], out=steps[k])
            added = np.clip(trust * np.cumsum(steps[2:], axis=0), -span, span)
            out[0, columns] = x[-1]
            out[1:, columns] = x[-1] + added
        return self._means @ out

"""Input conditioning: from an aircraft sample to the washout's input, guarded.

1. Guard: a sample with a non-finite value, a specific force beyond 15 g or a body rate beyond
   10 rad/s is rejected. The stage then holds the last good input for ``hold_s`` and after
   that feeds the input of steady level flight, so the washout brings the head smoothly back
   to neutral; it resumes once ``recover_frames`` good samples in a row have arrived. Each
   rejection and each resumption is an event.
2. Gravity: the 1 g of level flight is removed from the vertical channel, a = f + (0, 0, g).
3. Spike pre-filter (optional): a one-sample jump of the specific force by more than
   ``spike_threshold`` [m/s²] (touchdown produces 3 to 4.5 g for one frame) is replaced by
   the previous value unless the next sample confirms it.
4. Band limit (optional): the cue input (not the reference) passes a critically damped
   second-order low-pass at ``band_limit`` [rad/s] (two first-order stages with matched
   poles), so that what the washout asks of the robot stays within the jerk the robot's axes
   have: touchdown puts 0.06 rad/s of roll rate and 1.3 m/s² of heave into a frame or two,
   which the axes' jerk limits cannot follow and the setpoints would deliver late. At
   25 rad/s it costs 3.7° of phase at 1 rad/s (the discrete filter's). Every input the
   washout gets passes it, the substitutes of a fault included; it starts settled on the
   first sample.
The stage then scales and limits the cue input per axis (:mod:`pipeline.cueing.scaling`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from aircraft.sample import AircraftSample
from aircraft.units import G0

MAX_SPECIFIC_FORCE = 15 * G0
MAX_BODY_RATE = 10.0


@dataclass(frozen=True, slots=True)
class CueEvent:
    """Something the cueing stage did on its own. t [s]; kind: 'input-rejected',
    'input-resumed' or 'spike-removed'."""

    t: float
    kind: str
    message: str


@dataclass(frozen=True, slots=True)
class Conditioned:
    """One conditioned frame. cue_input: (ax, ay, az, p, q, r) for the washout, before
    scaling; reference: the aircraft pilot's (ax, ay, az, p, q, r), gravity removed; held: the
    input was replaced (rejected sample, hold or return to neutral)."""

    cue_input: np.ndarray
    reference: np.ndarray
    held: bool


def raw_vector(s: AircraftSample) -> tuple[float, ...]:
    """(fx, fy, fz, p, q, r) of a sample."""
    return (s.fx, s.fy, s.fz, s.p, s.q, s.r)


def _valid(v: tuple[float, ...]) -> str | None:
    """None when v is usable, else why not."""
    # Fast path: NaN fails every comparison, so one chain of comparisons accepts only
    # finite values inside the bounds; the reasons are worked out only for a bad sample.
    if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] <= MAX_SPECIFIC_FORCE**2
            and abs(v[3]) <= MAX_BODY_RATE and abs(v[4]) <= MAX_BODY_RATE
            and abs(v[5]) <= MAX_BODY_RATE):
        return None
    for name, value in zip(("fx", "fy", "fz", "p", "q", "r"), v, strict=True):
        if not math.isfinite(value):
            return f"{name} is not finite"
    force = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if force > MAX_SPECIFIC_FORCE:
        return f"|f| = {force:.1f} m/s² is beyond 15 g"
    for name, value in zip(("p", "q", "r"), v[3:], strict=True):
        if abs(value) > MAX_BODY_RATE:
            return f"{name} = {value:.2f} rad/s is beyond {MAX_BODY_RATE:g} rad/s"
    return None


class InputConditioner:
    """Streaming conditioner; dt is the frame period [s]."""

    def __init__(self, dt: float, hold_s: float = 0.5, recover_frames: int = 30,
                 spike_threshold: float | None = None, band_limit: float | None = None):
        self.dt = dt
        self.band_limit = band_limit
        self._alpha = 1.0 - math.exp(-band_limit * dt) if band_limit is not None else 1.0
        self._band = (np.zeros(6), np.zeros(6))  # the two low-pass stages' outputs
        self.hold_frames = int(round(hold_s / dt))
        self.recover_frames = recover_frames
        self.spike_threshold = spike_threshold
        self.events: list[CueEvent] = []
        self._last_good = np.zeros(6)
        self._bad_frames = 0
        self._good_run = 0
        self._faulted = False
        self._previous = np.zeros(6)
        self._pending: np.ndarray | None = None

    def reset(self, first: AircraftSample) -> Conditioned:
        """Starts from ``first`` as if it had always been so (the trimmed steady state)."""
        self.events.clear()
        self._bad_frames = self._good_run = 0
        self._faulted = False
        self._pending = None
        v = raw_vector(first)
        a = np.array(v, dtype=float) if _valid(v) is None else np.array((0.0, 0.0, -G0, 0, 0, 0))
        a[2] += G0
        self._last_good = a
        self._previous = a
        self._band = (a.copy(), a.copy())
        return Conditioned(a, a.copy(), False)

    def step(self, s: AircraftSample) -> Conditioned:
        c = self._step(s)
        if self.band_limit is None:
            return c
        return Conditioned(self._band_step(c.cue_input), c.reference, c.held)

    def _band_step(self, x: np.ndarray) -> np.ndarray:
        # y = α·x + (1 − α)·y⁻ per stage: the arithmetic of lfilter in run().
        alpha, beta = self._alpha, 1.0 - self._alpha
        first = alpha * x + beta * self._band[0]
        second = alpha * first + beta * self._band[1]
        self._band = (first, second)
        return second.copy()

    def _band_run(self, x: np.ndarray) -> np.ndarray:
        """The band limit over a whole series (N, 6), continuing the streaming state."""
        if self.band_limit is None or not len(x):
            return x
        alpha = self._alpha
        b, a = [alpha], [1.0, -(1.0 - alpha)]
        first = lfilter(b, a, x, axis=0, zi=((1.0 - alpha) * self._band[0])[None, :])[0]
        second = lfilter(b, a, first, axis=0, zi=((1.0 - alpha) * self._band[1])[None, :])[0]
        self._band = (first[-1].copy(), second[-1].copy())
        return second

    def _step(self, s: AircraftSample) -> Conditioned:
        v = raw_vector(s)
        why = _valid(v)
        if why is not None:
            if not self._faulted:
                self.events.append(CueEvent(s.t, "input-rejected", f"t={s.t:.3f} s: {why}; "
                                            "holding, then returning to neutral"))
            self._faulted = True
            self._good_run = 0
            self._bad_frames += 1
            return self._substitute()
        a = np.array((v[0], v[1], v[2] + G0, v[3], v[4], v[5]))
        if self._faulted:
            self._good_run += 1
            if self._good_run < self.recover_frames:
                self._last_good = a
                return self._substitute()
            self._faulted = False
            self._bad_frames = 0
            self._previous = a
            self.events.append(CueEvent(s.t, "input-resumed", f"t={s.t:.3f} s: input valid again"))
        cue_input = self._despike(s.t, a)
        self._last_good = cue_input
        return Conditioned(cue_input, a, False)

    def run(self, samples: list[AircraftSample]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cue inputs, references, held) of shapes (N, 6), (N, 6), (N,): N calls of
        :meth:`step`. A recording with only good samples and no spike filter takes a
        vectorised path with the same arithmetic (the band limit by lfilter)."""
        raw = np.array([raw_vector(s) for s in samples], dtype=float)
        with np.errstate(invalid="ignore"):
            good = (np.isfinite(raw).all()
                    and np.sqrt(np.sum(raw[:, :3] ** 2, axis=1)).max() <= MAX_SPECIFIC_FORCE
                    and np.abs(raw[:, 3:]).max() <= MAX_BODY_RATE)
        if good and self.spike_threshold is None and not self._faulted:
            raw[:, 2] += G0
            self._last_good = raw[-1].copy()
            return self._band_run(raw), raw.copy(), np.zeros(len(raw), dtype=bool)
        steps = [self.step(s) for s in samples]
        return (np.array([c.cue_input for c in steps]), np.array([c.reference for c in steps]),
                np.array([c.held for c in steps]))

    def _substitute(self) -> Conditioned:
        if self._bad_frames and self._bad_frames <= self.hold_frames and not self._good_run:
            a = self._last_good
        else:
            a = np.zeros(6)
        return Conditioned(a, a.copy(), True)

    def _despike(self, t: float, a: np.ndarray) -> np.ndarray:
        if self.spike_threshold is None:
            return a
        prev = self._previous
        if self._pending is not None:
            # The frame before jumped; this one confirms the jump (accept both) or not.
            pending, self._pending = self._pending, None
            if np.max(np.abs(a[:3] - pending[:3])) <= self.spike_threshold:
                self._previous = a
                return a
            self.events.append(CueEvent(t, "spike-removed",
                                        f"t={t - self.dt:.3f} s: one-sample spike removed"))
        if np.max(np.abs(a[:3] - prev[:3])) > self.spike_threshold:
            self._pending = a
            held = a.copy()
            held[:3] = prev[:3]
            return held
        self._previous = a
        return a

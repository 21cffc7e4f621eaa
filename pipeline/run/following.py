"""How the robot followed its commands in a run: the controller's feedback (the joint states
the bridge reported, as recorded) set on the setpoints' clock, and the lapses in which the
robot was not where its commands were.

The controller stamps its states on its own clock (simulated offline, its own in real time),
so the feedback is first put on a uniform grid of the controller's cycle, a state a cycle in
the order they came (a gap of :data:`GAP_CYCLES` or more left unknown, the positions across
it interpolated), then aligned with the setpoints at the offset that best matches their
velocities (a cross-correlation summed over the axes, each in units of its speed limit; the
feedback starting before the first setpoint, as the controller reports from its start), then
moved to where, nearby, the most setpoints were played: the offset between the two clocks,
with the playback's and the servo's lag in it.

A setpoint is played when, within the playback's lead of its time (in real time, within its
band: the bridge's ``max_lead_s``), the robot reported a position within
:data:`FOLLOWING_TOLERANCE` (:data:`REALTIME_TOLERANCE`) of it on every axis, half the
setpoint's step to its neighbours aside (the feedback's grid is aligned by whole cycles, so
a fast axis that follows exactly is up to half a step off); setpoints not played for
longer than the lead make a lapse (the robot stopped, was held or went elsewhere, or the
controller reported nothing). A robot at rest where its commands rest is following them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.signal import correlate

from robot.model.head_motion import HeadMotion, head_motion
from robot.model.kinematics import RobotModel

FOLLOWING_TOLERANCE = 1e-3
"""How far [m on the track, rad on a joint] the robot may be from a setpoint and still have
played it. Offline the aligned feedback of the shipped servo stays within 0.17 mrad of the
setpoints (landing-2a); a stopped robot leaves this within a few cycles of a moving command."""
REALTIME_TOLERANCE = 5e-3
"""The same in real time [m, rad], where the bridge joins the stream with a jerk-limited
motion at the start and after a dry buffer and its playback wanders within the lead band:
within the bridge's ``max_lead_s`` of their time, landing-2a, takeoff-rotation and
manoeuvre-turn-30 flown in real time came within 1 to 4.8 mrad of their setpoints for up to
0.55 s (2026-12-22, this 2-core machine), never further than 3 mrad for longer than the lead;
with the 1 mrad of offline runs every one of them failed."""
GAP_CYCLES = 2.5
"""A step of the controller's clock longer than this many cycles is a gap in the feedback
(states missing, not one sent late): the grid gets the cycles it missed, unknown."""
SPAN_MARGIN = 1.0
"""Feedback kept around the setpoints' span [s] for the delivered motion."""
SETPOINT_CYCLE = 0.004
"""The step [s] a run of a single setpoint takes it to stand for (more give their own)."""
REFINE_S = 0.5
"""How far [s] from the velocities' best match the offset is looked for at which the most
setpoints were played."""
_STRIDE = 4
"""Every this many setpoints are counted when refining the offset."""
_CHUNK = 8192
"""Setpoints measured against the feedback at a time (bounds the memory of the window)."""


@dataclass(frozen=True)
class FeedbackTrack:
    """The controller's feedback on a uniform grid of its cycle: times ``t`` (N,) on the
    controller's clock [s], ``positions`` (N, 7) track [m] and joints [rad], ``known`` (N,)
    whether the controller reported that cycle (the others interpolated across a gap)."""

    t: np.ndarray
    positions: np.ndarray
    known: np.ndarray

    @property
    def cycle(self) -> float:
        """The grid's step [s]."""
        return float(self.t[1] - self.t[0])


def feedback_track(rows: np.ndarray | None) -> FeedbackTrack | None:
    """The track of the feedback ``rows`` (N, 8): controller time [s], track [m], q1..q6
    [rad], in the order they came; None for fewer than three."""
    if rows is None or len(rows) < 3:
        return None
    rows = np.asarray(rows, dtype=float)
    steps = np.diff(rows[:, 0])
    cycle = float(np.median(steps))
    if not cycle > 0.0:
        return None
    cycles = np.where(steps > GAP_CYCLES * cycle, np.rint(steps / cycle), 1).astype(int)
    index = np.concatenate([[0], np.cumsum(cycles)])
    grid = np.arange(index[-1] + 1)
    positions = np.column_stack([np.interp(grid, index, rows[:, 1 + a])
                                 for a in range(rows.shape[1] - 1)])
    known = np.zeros(len(grid), dtype=bool)
    known[index] = True
    return FeedbackTrack(rows[0, 0] + grid * cycle, positions, known)


@dataclass(frozen=True, slots=True)
class Lapse:
    """Setpoints the robot did not play for longer than the lead: from ``start_s`` on the
    flight's clock, for ``duration_s`` [s]; ``deviation``, the farthest the robot was from
    them where the controller reported [m or rad, on its worst axis] (None: it reported
    nothing near any of them), and ``silent_s``, the time of those near which it reported
    nothing [s]."""

    start_s: float
    duration_s: float
    deviation: float | None
    silent_s: float = 0.0

    def describe(self, until_end: bool = False) -> str:
        """The lapse in a phrase (``until_end``: it lasted to the run's last setpoint)."""
        how = []
        if self.deviation is not None:
            how.append(f"{self.deviation:.4f} m or rad from them at most")
        if self.silent_s > 0.0:
            how.append("the controller reported nothing" if self.deviation is None
                       else f"the controller reported nothing for {self.silent_s:.2f} s of it")
        end = " (to the end of the run)" if until_end else ""
        return (f"the robot stopped following its commands at t={self.start_s:.2f} s for "
                f"{self.duration_s:.2f} s{end}: {'; '.join(how)}")


@dataclass(frozen=True, slots=True)
class Following:
    """How the robot followed its setpoints: ``offset_s``, the controller's clock less the
    flight's at which its feedback best matches them [s]; ``lead_s``, the playback's lead
    (how long a setpoint may wait to be played) [s]; ``tolerance`` [m, rad]
    (:data:`FOLLOWING_TOLERANCE`); the ``lapses``, and the last setpoint's time [s]."""

    offset_s: float
    lead_s: float
    tolerance: float
    lapses: tuple[Lapse, ...]
    end_s: float

    @property
    def unplayed_s(self) -> float:
        """Time [s] of setpoints in lapses."""
        return float(sum(lapse.duration_s for lapse in self.lapses))

    def to_end(self, lapse: Lapse) -> bool:
        """Whether ``lapse`` lasted to the last setpoint."""
        return lapse.start_s + lapse.duration_s >= self.end_s - 1e-9

    def describe(self) -> str:
        """How the robot followed, in a phrase."""
        return self.failure or (f"followed its setpoints throughout (within {self.tolerance:g} "
                                f"m or rad, the {self.lead_s * 1000:.0f} ms lead; feedback "
                                f"offset {self.offset_s * 1000:.0f} ms)")

    @property
    def failure(self) -> str:
        """The lapses in a phrase ("" for none)."""
        if not self.lapses:
            return ""
        first = self.lapses[0]
        return (f"the robot stopped following its commands for longer than the "
                f"{self.lead_s * 1000:.0f} ms lead {len(self.lapses)} time(s), "
                f"{self.unplayed_s:.2f} s in all, the first at t={first.start_s:.2f} s")


def follow(track: FeedbackTrack | None, t: np.ndarray, q: np.ndarray, speeds: np.ndarray,
           lead: float, tolerance: float = FOLLOWING_TOLERANCE,
           window: float | None = None) -> Following:
    """How the robot of ``track`` followed the setpoints ``q`` (M, 7) at times ``t`` (M,)
    [s, evenly spaced], ``speeds`` (7,) the axes' speed limits [m/s, rad/s], ``lead`` the
    playback's lead [s] (a lapse lasts longer); ``window`` [s]: how far from its aligned
    time the robot may have played a setpoint (None: ``lead``; a run passes the playback's
    ``max_lead``, the furthest the bridge lets it wander behind the stream)."""
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    dt = float(t[1] - t[0]) if len(t) > 1 else SETPOINT_CYCLE
    if track is None:
        lapses = _lapses(t, np.full(len(t), np.inf), tolerance, lead, dt)
        return Following(0.0, lead, tolerance, lapses, float(t[-1]))
    grid = np.arange(track.t[0], track.t[-1] + dt / 2, dt)
    positions = np.column_stack([np.interp(grid, track.t, track.positions[:, a])
                                 for a in range(track.positions.shape[1])])
    nearest = np.clip(np.rint((grid - track.t[0]) / track.cycle).astype(int), 0,
                      len(track.t) - 1)
    known = track.known[nearest]
    window = int(round((lead if window is None else max(window, lead)) / dt))
    coarse = _best_shift(positions, q, np.asarray(speeds, dtype=float), window)
    shift = _refined_shift(positions, q, coarse, window, int(round(REFINE_S / dt)), tolerance)
    offset = float(grid[0] + shift * dt - t[0])
    deviation = _deviation(positions, known, q, shift, window)
    return Following(offset, lead, tolerance, _lapses(t, deviation, tolerance, lead, dt),
                     float(t[-1]))


def _best_shift(positions: np.ndarray, q: np.ndarray, speeds: np.ndarray, window: int) -> int:
    """The shift k [samples] at which feedback sample j + k best matches setpoint j (both on
    one grid): the peak of the velocities' cross-correlation. The feedback is taken from
    before the first setpoint (the controller reports from its start), so no shift that
    puts its first sample more than ``window`` samples after the first setpoint is looked
    at; without motion in the feedback, their starts aligned (k = 0)."""
    feedback_v = np.diff(positions, axis=0) / speeds
    command_v = np.diff(q, axis=0) / speeds
    if not len(feedback_v) or not len(command_v) or not np.any(feedback_v) or not np.any(command_v):
        return 0
    score = sum(correlate(feedback_v[:, a], command_v[:, a], mode="full", method="fft")
                for a in range(q.shape[1]))
    first = max(len(command_v) - 1 - window, 0)  # the index of shift -window
    if not score[first:].max() > 0.0:
        return 0
    return first + int(np.argmax(score[first:])) - (len(command_v) - 1)


def _refined_shift(positions: np.ndarray, q: np.ndarray, coarse: int, window: int, reach: int,
                   tolerance: float) -> int:
    """The shift within ``reach`` samples of ``coarse`` (and no less than −``window``) at
    which most setpoints (every :data:`_STRIDE`-th) have the feedback within ``tolerance``
    of them; of equals, the nearest to ``coarse``. The velocities' correlation alone leans
    toward where the setpoints move faster when the feedback stops partway."""
    taken = np.arange(0, len(q), _STRIDE)
    best, most = coarse, -1
    for shift in sorted(range(max(coarse - reach, -window), coarse + reach + 1),
                        key=lambda k: abs(k - coarse)):
        rows = taken + shift
        inside = (rows >= 0) & (rows < len(positions))
        near = np.abs(positions[rows[inside]] - q[taken[inside]]).max(axis=1) <= tolerance
        if np.count_nonzero(near) > most:
            best, most = shift, int(np.count_nonzero(near))
    return best


def _deviation(positions: np.ndarray, known: np.ndarray, q: np.ndarray, shift: int,
               window: int) -> np.ndarray:
    """Per setpoint, the smallest distance [m or rad, its worst axis] of a reported feedback
    sample within ``window`` samples of its aligned time (inf if none was reported). The
    feedback is sampled on a grid a cycle apart and aligned by whole cycles, so a moving
    robot that follows exactly is up to half a cycle off its setpoints' times: on each axis,
    half the setpoint's step (its distance to the neighbouring setpoints) is not counted."""
    half_step = np.zeros_like(q)
    if len(q) > 1:
        half_step = 0.5 * np.abs(np.gradient(q, axis=0))
    rows = np.arange(len(q) + 2 * window) + shift - window
    inside = (rows >= 0) & (rows < len(positions))
    aligned = np.zeros((len(rows), q.shape[1]))
    aligned[inside] = positions[rows[inside]]
    reported = np.zeros(len(rows), dtype=bool)
    reported[inside] = known[rows[inside]]
    best = np.empty(len(q))
    for start in range(0, len(q), _CHUNK):
        stop = min(start + _CHUNK, len(q))
        near = sliding_window_view(aligned[start:stop + 2 * window], 2 * window + 1, axis=0)
        distance = np.maximum(np.abs(near - q[start:stop, :, None])
                              - half_step[start:stop, :, None], 0.0).max(axis=1)
        heard = sliding_window_view(reported[start:stop + 2 * window], 2 * window + 1)
        best[start:stop] = np.where(heard, distance, np.inf).min(axis=1)
    return best


def _lapses(t: np.ndarray, deviation: np.ndarray, tolerance: float, lead: float,
            dt: float) -> tuple[Lapse, ...]:
    """The runs of setpoints farther than ``tolerance`` that last longer than ``lead``."""
    missed = np.concatenate([[0], (deviation > tolerance).astype(np.int8), [0]])
    edges = np.flatnonzero(np.diff(missed))
    lapses = []
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        duration = (stop - start) * dt
        if duration > lead + 1e-9:
            worst = deviation[start:stop]
            heard = worst[np.isfinite(worst)]
            lapses.append(Lapse(float(t[start]), float(duration),
                                float(heard.max()) if len(heard) else None,
                                float((len(worst) - len(heard)) * dt)))
    return tuple(lapses)


def played_motion(model: RobotModel, track: FeedbackTrack | None, following: Following,
                  start: float, end: float) -> HeadMotion | None:
    """The head motion of the feedback on the flight's clock (its times less the offset),
    over [``start`` − :data:`SPAN_MARGIN`, ``end`` + :data:`SPAN_MARGIN`] [s]; None where
    fewer than three states fall there."""
    if track is None:
        return None
    t = track.t - following.offset_s
    keep = (t >= start - SPAN_MARGIN) & (t <= end + SPAN_MARGIN)
    if keep.sum() < 3:
        return None
    return head_motion(model, t[keep], track.positions[keep])

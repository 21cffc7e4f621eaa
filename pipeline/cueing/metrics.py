"""Fidelity and workspace metrics of a cue series (docs, cueing models: evaluation metrics).

Per channel (x, y, z specific force; roll, pitch, yaw rate), comparing the aircraft pilot
with the simulator pilot, raw and after the vestibular model:

- RMS error, and the same normalised by the RMS of the aircraft signal;
- Pearson correlation;
- estimated delay: the lag of the simulator signal [s] that maximises the cross-correlation
  (searched within ±2 s; positive: the simulator lags);
- perception counts, in the thresholds of the vestibular model: false cues (the simulator's
  sensed signal above threshold while the aircraft's is below), missing cues (the reverse)
  and reversals (both above threshold with opposite signs), each as a count of episodes (a
  run of frames in a row is one) and as seconds.

Workspace: peak and RMS head displacement per axis [m] and rotation per axis [rad] against
the workspace budget, peak tilt rate [rad/s] and time above its limit [s].
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from pipeline.cueing.stage import CueSeries
from pipeline.cueing.vestibular import AXES

_DEG = math.pi / 180


@dataclass(frozen=True, slots=True)
class WorkspaceBudget:
    """Largest head displacement from neutral per axis (x, y, z) [m] and rotation per axis
    (roll, pitch, yaw) [rad] the cueing may ask for."""

    displacement: tuple[float, float, float] = (0.5, 1.35, 0.5)
    rotation: tuple[float, float, float] = (45 * _DEG, 18 * _DEG, 45 * _DEG)


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    sa, sb = a.std(), b.std()
    if sa < 1e-12 or sb < 1e-12:
        return float("nan")
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))


def _delay(reference: np.ndarray, signal: np.ndarray, dt: float, max_lag_s: float = 2.0) -> float:
    a = reference - reference.mean()
    b = signal - signal.mean()
    n = len(a)
    max_lag = min(int(max_lag_s / dt), n - 1)
    if max_lag <= 0 or a.std() < 1e-12 or b.std() < 1e-12:
        return 0.0
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(b, size) * np.conj(np.fft.rfft(a, size))
    corr = np.fft.irfft(spectrum, size)
    lags = np.concatenate([corr[-max_lag:], corr[: max_lag + 1]])
    overlap = n - np.abs(np.arange(-max_lag, max_lag + 1))
    return float((np.argmax(lags / overlap) - max_lag) * dt)


@dataclass(frozen=True, slots=True)
class ChannelMetrics:
    """One channel: RMS errors raw and sensed [the channel's unit: m/s², rad/s] and normalised
    by the aircraft's RMS, Pearson correlations raw and sensed, the delay [s], and the false,
    missing and reversed cues as episodes (counts) and seconds."""

    rms_error: float
    rms_error_normalised: float
    perceived_rms_error: float
    perceived_rms_error_normalised: float
    correlation: float
    perceived_correlation: float
    delay_s: float
    false_cue_s: float
    missing_cue_s: float
    reversed_cue_s: float
    false_cues: int
    missing_cues: int
    reversals: int


def channel_metrics(reference: np.ndarray, simulator: np.ndarray, sensed_ref: np.ndarray,
                    sensed_sim: np.ndarray, threshold: float, dt: float) -> ChannelMetrics:
    """Metrics of one channel; signals of shape (N,)."""
    raw_err = simulator - reference
    per_err = sensed_sim - sensed_ref
    ref_rms = float(np.sqrt(np.mean(reference**2)))
    per_ref_rms = float(np.sqrt(np.mean(sensed_ref**2)))
    above_ref = np.abs(sensed_ref) > threshold
    above_sim = np.abs(sensed_sim) > threshold
    reversed_ = above_ref & above_sim & (np.sign(sensed_ref) != np.sign(sensed_sim))
    false_, missing = above_sim & ~above_ref, above_ref & ~above_sim
    raw_rms = float(np.sqrt(np.mean(raw_err**2)))
    per_rms = float(np.sqrt(np.mean(per_err**2)))
    return ChannelMetrics(
        rms_error=raw_rms,
        rms_error_normalised=raw_rms / ref_rms if ref_rms > 0 else float("nan"),
        perceived_rms_error=per_rms,
        perceived_rms_error_normalised=per_rms / per_ref_rms if per_ref_rms > 0 else float("nan"),
        correlation=_pearson(reference, simulator),
        perceived_correlation=_pearson(sensed_ref, sensed_sim),
        delay_s=_delay(sensed_ref, sensed_sim, dt),
        false_cue_s=float(np.sum(false_) * dt),
        missing_cue_s=float(np.sum(missing) * dt),
        reversed_cue_s=float(np.sum(reversed_) * dt),
        false_cues=_episodes(false_),
        missing_cues=_episodes(missing),
        reversals=_episodes(reversed_),
    )


def _episodes(mask: np.ndarray) -> int:
    """Runs of True frames in ``mask`` (a run of frames in a row is one episode)."""
    if not len(mask):
        return 0
    return int(mask[0]) + int(np.count_nonzero(mask[1:] & ~mask[:-1]))


@dataclass(frozen=True, slots=True)
class WorkspaceUse:
    """The head's excursions: peak and RMS displacement per axis (x, y, z) [m] and rotation
    (roll, pitch, yaw) [rad], the budget, whether the peaks stay inside it, and the tilt rate
    [rad/s] against its limit (seconds above it)."""

    peak_displacement_m: tuple[float, float, float]
    rms_displacement_m: tuple[float, float, float]
    peak_rotation_rad: tuple[float, float, float]
    rms_rotation_rad: tuple[float, float, float]
    budget_displacement_m: tuple[float, float, float]
    budget_rotation_rad: tuple[float, float, float]
    inside_budget: bool
    peak_tilt_rate_rad_s: float
    tilt_rate_limit_rad_s: float
    time_above_tilt_rate_limit_s: float


@dataclass(frozen=True, slots=True)
class CueMetrics:
    """What :func:`evaluate` measures of a cue series; :meth:`to_json` is what ``robocue
    cue`` writes and ``robocue run`` summarises."""

    frames: int
    duration_s: float
    channels: dict[str, ChannelMetrics]
    total_perceived_rms_error: float
    workspace: WorkspaceUse
    held_frames: int
    events: tuple[dict, ...]

    def to_json(self) -> dict:
        """A JSON-ready dict (tuples as lists), the fields in their order."""
        return json.loads(json.dumps(asdict(self)))

    def mean_perceived_correlation(self) -> float:
        """The mean over the channels of the sensed correlation (NaN channels left out)."""
        return float(np.nanmean([c.perceived_correlation for c in self.channels.values()]))


def evaluate(series: CueSeries, thresholds: np.ndarray, budget: WorkspaceBudget,
             tilt_rate_limit: float, dt: float) -> CueMetrics:
    """The metrics of a cue series. thresholds: the six perception thresholds."""
    raw_ref, raw_sim = series.raw_signals()
    channels = {axis: channel_metrics(raw_ref[:, k], raw_sim[:, k], series.sensed_aircraft[:, k],
                                      series.sensed_simulator[:, k], float(thresholds[k]), dt)
                for k, axis in enumerate(AXES)}
    disp = series.position
    rot = series.attitude
    tilt_rate = np.max(np.abs(series.tilt_rate), axis=1) if len(series) else np.zeros(0)

    def per_axis(values) -> tuple[float, float, float]:
        return tuple(float(v) for v in values)

    workspace = WorkspaceUse(
        peak_displacement_m=per_axis(np.max(np.abs(disp), axis=0)),
        rms_displacement_m=per_axis(np.sqrt(np.mean(disp**2, axis=0))),
        peak_rotation_rad=per_axis(np.max(np.abs(rot), axis=0)),
        rms_rotation_rad=per_axis(np.sqrt(np.mean(rot**2, axis=0))),
        budget_displacement_m=per_axis(budget.displacement),
        budget_rotation_rad=per_axis(budget.rotation),
        inside_budget=bool(np.all(np.max(np.abs(disp), axis=0) <= budget.displacement)
                           and np.all(np.max(np.abs(rot), axis=0) <= budget.rotation)),
        peak_tilt_rate_rad_s=float(tilt_rate.max()) if len(tilt_rate) else 0.0,
        tilt_rate_limit_rad_s=tilt_rate_limit,
        time_above_tilt_rate_limit_s=float(np.sum(tilt_rate > tilt_rate_limit * (1 + 1e-9)) * dt),
    )
    # The total weighs each channel's perceived error by its threshold: the same measure the
    # LQR design minimises, and one in which a channel with almost no motion (the lateral
    # channel of a coordinated flight) does not dominate.
    total = float(np.sqrt(sum((channels[a].perceived_rms_error / thresholds[k]) ** 2
                              for k, a in enumerate(AXES))))
    return CueMetrics(
        frames=len(series),
        duration_s=float(series.t[-1] - series.t[0]) if len(series) else 0.0,
        channels=channels,
        total_perceived_rms_error=total,
        workspace=workspace,
        held_frames=int(np.sum(series.held)),
        events=tuple(asdict(e) for e in series.events),
    )

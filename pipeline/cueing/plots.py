"""The figures engineers look at after a cueing run, one PNG per channel.

For each channel: the aircraft pilot's and the simulator pilot's raw and sensed signals, the
head displacement (translational channels) or rotation with its tilt part (rotational
channels), and the tilt angle and rate against the limit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pipeline.cueing.figure_file import save_figure
from pipeline.cueing.stage import CueSeries
from pipeline.cueing.vestibular import AXES

_LABELS = {"x": "surge", "y": "sway", "z": "heave", "roll": "roll", "pitch": "pitch", "yaw": "yaw"}


def plot_channels(series: CueSeries, out_dir: Path, title: str, tilt_rate_limit: float,
                  thresholds: np.ndarray) -> list[Path]:
    """Writes ``<channel>.png`` for the six channels into ``out_dir``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    t = series.t
    raw_ac, raw_sim = series.raw_signals()
    paths = []
    for k, axis in enumerate(AXES):
        rotational = k >= 3
        fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
        unit = "rad/s" if rotational else "m/s²"
        axes[0].plot(t, raw_ac[:, k], label="aircraft", lw=0.9)
        axes[0].plot(t, raw_sim[:, k], label="simulator", lw=0.9)
        axes[0].set_ylabel(f"{'rate' if rotational else 'specific force - 1 g'} [{unit}]")
        axes[1].plot(t, series.sensed_aircraft[:, k], label="aircraft pilot", lw=0.9)
        axes[1].plot(t, series.sensed_simulator[:, k], label="simulator pilot", lw=0.9)
        for sign in (1, -1):
            axes[1].axhline(sign * thresholds[k], color="grey", ls=":", lw=0.8)
        axes[1].set_ylabel("sensed [deg/s]" if rotational else "sensed [m/s²]")
        if rotational:
            j = k - 3
            axes[2].plot(t, np.degrees(series.attitude[:, j]), label="head attitude", lw=0.9)
            if j < 2:
                axes[2].plot(t, np.degrees(series.tilt[:, j]), label="of which tilt", lw=0.9)
            axes[2].set_ylabel("rotation [deg]")
        else:
            axes[2].plot(t, series.position[:, k], label="head displacement (cell frame)", lw=0.9)
            axes[2].set_ylabel("displacement [m]")
        tilt_axis = {"roll": 0, "pitch": 1, "y": 0, "x": 1}.get(axis)
        if tilt_axis is not None:
            axes[3].plot(t, np.degrees(series.tilt_rate[:, tilt_axis]), label="tilt rate", lw=0.9)
            for sign in (1, -1):
                axes[3].axhline(sign * math.degrees(tilt_rate_limit), color="red", ls="--", lw=0.8,
                                label="limit" if sign == 1 else None)
            axes[3].set_ylabel("tilt rate [deg/s]")
        else:
            axes[3].plot(t, series.held.astype(float), label="input held", lw=0.9)
            axes[3].set_ylabel("held")
        axes[3].set_xlabel("t [s]")
        for ax in axes:
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        paths.append(save_figure(fig, f"{title}: {_LABELS[axis]} channel",
                                 out_dir / f"{axis}.png"))
    return paths

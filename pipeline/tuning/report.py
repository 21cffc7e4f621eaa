"""The comparison the thesis shows after tuning (its chapter 6): for every tuning input and
the held-out one, figures of the surge specific force and the roll and pitch rates (aircraft
pilot, LQR filter, GA-tuned filter), and a table of metrics of both filters.

Writes ``<input>.png`` per input, ``metrics.json`` and ``report.md`` into the directory.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from pipeline.cueing.config import CueingConfig
from pipeline.cueing.figure_file import save_figure
from pipeline.cueing.metrics import evaluate
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.cueing.washouts.registry import make_stage
from pipeline.tuning.tune import TuningInput, summary

_PANELS = ((0, "surge specific force [m/s²]", 1.0), (3, "roll rate [deg/s]", 180 / math.pi),
           (4, "pitch rate [deg/s]", 180 / math.pi))


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", name).strip("-").lower() or "input"


def write_report(directory: Path, inputs: list[TuningInput], holdout: TuningInput | None,
                 base: FilterSet, tuned: FilterSet, config: CueingConfig) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    written, table = [], {}
    items = [(item, "tuning") for item in inputs] + ([(holdout, "held out")] if holdout else [])
    for item, role in items:
        series = {}
        for label, algo, filters in (("LQR", "optimal", None), ("GA", "ga", tuned)):
            stage = make_stage(algo, config, item.dt, filters=filters)
            series[label] = stage.run(item.samples)
        metrics = {label: summary(evaluate(s, config.vestibular.thresholds, config.budget,
                                           config.tilt_rate_limit, item.dt))
                   for label, s in series.items()}
        table[item.name] = {"role": role, **metrics}
        figure, axes = plt.subplots(len(_PANELS), 1, figsize=(10, 8), sharex=True)
        for ax, (channel, title, scale) in zip(axes, _PANELS, strict=True):
            reference, _ = series["LQR"].raw_signals()
            t = series["LQR"].t
            ax.plot(t, reference[:, channel] * scale, color="black", lw=1.0, label="aircraft")
            for label, style in (("LQR", "tab:blue"), ("GA", "tab:red")):
                ax.plot(t, series[label].raw_signals()[1][:, channel] * scale, color=style,
                        lw=1.0, label=f"simulator, {label} filter")
            ax.set_ylabel(title)
            ax.grid(alpha=0.3)
        axes[0].legend(loc="upper right", fontsize=8)
        axes[-1].set_xlabel("time [s]")
        written.append(save_figure(figure, f"{item.name} ({role})",
                                   directory / f"{_slug(item.name)}.png", dpi=110))
    (directory / "metrics.json").write_text(json.dumps(table, indent=2))
    written.append(directory / "metrics.json")
    lines = ["# GA-tuned against LQR optimal washout", "",
             "| input | role | metric | LQR | GA | change |", "|---|---|---|---|---|---|"]
    for name, row in table.items():
        for key in row["LQR"]:
            before, after = row["LQR"][key], row["GA"][key]
            change = (after - before) / abs(before) * 100 if before else 0.0
            lines.append(f"| {name} | {row['role']} | {key} | {before:.5g} | {after:.5g} | "
                         f"{change:+.1f} % |")
    (directory / "report.md").write_text("\n".join(lines) + "\n")
    written.append(directory / "report.md")
    return written

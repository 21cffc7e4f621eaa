"""The HTML report of a run: the summary table and the figures, in one self-contained file
(the figures are PNGs embedded as data URIs, so the file can be mailed or archived alone).

The table: the verdict; what the robot delivered (the controller's feedback through the
forward kinematics) and beside it what its setpoints asked for; how the robot followed them
and every lapse; the cell's use; the controller's and the bridge's account. Figures: aircraft
against simulator sensed signals per channel; the head pose (displacement and rotation);
every axis's setpoints against its limits with the controller's feedback (on the setpoints'
clock) and the lapses shaded; the latency histograms per stage and of the whole frame.
"""

from __future__ import annotations

import base64
import collections
import html
import io
import json
import math
from pathlib import Path

import numpy as np

from pipeline.chain.motion_chain import STAGES
from pipeline.cueing.vestibular import AXES
from pipeline.run.following import SPAN_MARGIN
from robot.cell import Cell

_AXIS_NAMES = ("track [m]", "q1 [deg]", "q2 [deg]", "q3 [deg]", "q4 [deg]", "q5 [deg]", "q6 [deg]")


def _png(figure) -> str:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    plt.close(figure)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _figures(outcome, cell: Cell) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series, frames = outcome.series, outcome.frames
    t = series.t
    figures = []
    figure, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    for k, (ax, axis) in enumerate(zip(axes.T.ravel(), AXES, strict=True)):
        ax.plot(t, series.sensed_aircraft[:, k], color="black", lw=0.8, label="aircraft pilot")
        ax.plot(t, series.sensed_simulator[:, k], color="tab:red", lw=0.8, label="simulator pilot")
        ax.set_title(f"sensed {axis}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    figure.tight_layout()
    figures.append(("Sensed signals, aircraft against simulator", _png(figure)))

    figure, (top, bottom) = plt.subplots(2, 1, figsize=(12, 6), sharex=True)
    for k, name in enumerate("xyz"):
        top.plot(t, series.position[:, k], lw=0.8, label=name)
    top.set_ylabel("head displacement [m]")
    for k, name in enumerate(("roll", "pitch", "yaw")):
        bottom.plot(t, np.degrees(series.attitude[:, k]), lw=0.8, label=name)
    bottom.set_ylabel("head rotation [deg]")
    bottom.set_xlabel("time [s]")
    for ax in (top, bottom):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    figure.tight_layout()
    figures.append(("Head pose", _png(figure)))

    commands = np.vstack([f.motion.command.positions for f in frames])
    command_t = np.concatenate([f.motion.command.t + np.arange(len(f.motion.command))
                                * f.motion.command.cycle for f in frames])
    following = outcome.summary.following
    figure, axes = plt.subplots(7, 1, figsize=(12, 14), sharex=True)
    for k, ax in enumerate(axes):
        scale = 1.0 if k == 0 else 180 / math.pi
        ax.plot(command_t, commands[:, k] * scale, lw=0.8, label="setpoint")
        if outcome.feedback is not None and len(outcome.feedback):
            # On the flight's clock at its best-matching offset, over the setpoints' span.
            t_feedback = outcome.feedback[:, 0] - following.offset_s
            shown = ((t_feedback >= command_t[0] - SPAN_MARGIN)
                     & (t_feedback <= command_t[-1] + SPAN_MARGIN))
            ax.plot(t_feedback[shown], outcome.feedback[shown, 1 + k] * scale, lw=0.6,
                    alpha=0.7, label="controller feedback")
        for lapse in following.lapses:
            ax.axvspan(lapse.start_s, lapse.start_s + lapse.duration_s, color="tab:red",
                       alpha=0.15, lw=0, label="not following" if lapse is following.lapses[0]
                       else None)
        for limit in (cell.lower[k], cell.upper[k]):
            ax.axhline(limit * scale, color="tab:red", lw=0.8, ls="--")
        ax.set_ylabel(_AXIS_NAMES[k], fontsize=8)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time [s]")
    figure.tight_layout()
    figures.append(("Axes against their limits", _png(figure)))

    costs = np.array([f.costs for f in frames]) * 1e6
    figure, ax = plt.subplots(figsize=(12, 4))
    bins = np.logspace(0, 5, 60)
    for k, name in enumerate(STAGES):
        ax.hist(np.maximum(costs[:, k], 1.0), bins=bins, histtype="step", label=name)
    ax.hist(np.maximum(outcome.frame_costs * 1e6, 1.0), bins=bins, histtype="step",
            color="black", lw=1.5, label="whole frame")
    ax.set_xscale("log")
    ax.set_xlabel("cost per frame [us]")
    ax.set_ylabel("frames")
    ax.legend(fontsize=8)
    figure.tight_layout()
    figures.append(("Latency per stage", _png(figure)))
    return figures


def _comparison_table(runs) -> str:
    """The algorithms compared on the run's flight (:mod:`pipeline.evaluate.comparison`)."""
    if not runs:
        return ""
    head = ("algorithm", "delivered total sensed error", "vs optimal", "sensed correlation",
            "reversals", "limit violations", "inside margin", "frame p99")
    body = []
    for r in runs:
        ratio = "" if r.ratio_to_optimal is None else f"{r.ratio_to_optimal:.2f}"
        cells = (r.algorithm, f"{r.total_sensed_error:.3f}", ratio,
                 ", ".join(f"{a} {c:.2f}" for a, c in r.correlation.items()),
                 str(sum(r.reversals.values())), str(r.limit_violations),
                 str(r.inside_collision_margin), f"{r.frame_ms['p99']:.2f} ms")
        body.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    return ("<h2>Cueing algorithms on this flight (delivered motion, one process)</h2>"
            "<table class=\"comparison\"><tr>" + "".join(f"<th>{h}</th>" for h in head)
            + "</tr>" + "".join(body) + "</table>")


LAPSES_LISTED = 20
"""Lapses of the robot's following listed one by one in the report (the rest counted)."""


def _summary_rows(summary) -> list[tuple[str, str]]:
    """The summary table of a :class:`pipeline.run.summary.RunSummary`: what the robot
    delivered is the controller's feedback; the setpoints' figure stands beside it."""
    delivered, following = summary.delivered, summary.following
    nothing = "nothing measured: the controller reported too little"
    rows = [
        ("scenario", summary.scenario), ("cueing", summary.algorithm),
        ("duration", f"{summary.duration_s:.1f} s, {summary.frames} frames"),
        ("verdict", f"failed: {summary.failure}" if summary.failures else "passed"),
        ("total sensed error", f"{summary.total_perceived_rms_error:.3f} on the cue, "
         + (f"{delivered.total_perceived_rms_error:.3f} delivered, " if delivered else "")
         + f"{summary.setpoints.total_perceived_rms_error:.3f} by the setpoints (threshold "
         "units)"),
        ("delivered vs cue (the controller's feedback)",
         delivered.against_cue() if delivered else nothing),
        ("setpoints vs cue", summary.setpoints.against_cue()),
        ("robot following its setpoints", following.describe()),
    ]
    for lapse in following.lapses[:LAPSES_LISTED]:
        rows.append(("", lapse.describe(following.to_end(lapse))))
    if len(following.lapses) > LAPSES_LISTED:
        rows.append(("", f"and {len(following.lapses) - LAPSES_LISTED} more"))
    rows += [
        ("peak head displacement", ", ".join(f"{v:.3f}" for v in
                                             summary.workspace.peak_displacement_m) + " m"),
        ("peak use of each axis's range", summary.closest_to_a_limit.describe_use()),
        ("closest approach to a limit",
         f"axis {summary.closest_to_a_limit.axis}, "
         f"{summary.closest_to_a_limit.fraction_of_range * 100:.1f} % of its range"),
        ("closest approach to an obstacle", f"{summary.closest_to_an_obstacle_m:.3f} m"),
        ("limit violations", str(summary.limit_violations)),
        ("controller faults", str(summary.controller.faults)
         + (f"; {summary.controller.stopped}" if summary.controller.stopped else "")),
        ("bridge", summary.bridge.describe()),
    ]
    if summary.bridge.events:
        rows.append(("bridge's last events", _counted(summary.bridge.events)))
    rows.append(("whole-frame cost p99", f"{summary.stage_latency['whole_frame'].p99_us:.0f} us"))
    return rows


def _counted(events: tuple[str, ...]) -> str:
    """``events`` each once, in the order first seen, with how many times when more."""
    counts = collections.Counter(events)
    return "; ".join(f"{e} (×{counts[e]})" if counts[e] > 1 else e for e in dict.fromkeys(events))


def write_run_report(path: Path, outcome, cell: Cell, comparison=None) -> Path:
    """Writes the report of ``outcome`` (a :class:`pipeline.run.scenario_run.RunOutcome`) to
    ``path``; ``comparison``, the runs of :func:`pipeline.evaluate.comparison.compare` on its
    flight, as a table when given."""
    summary = outcome.summary
    table = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                      for k, v in _summary_rows(summary))
    figures = "\n".join(
        f'<figure><img alt="{html.escape(title)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{html.escape(title)}</figcaption></figure>"
        for title, data in _figures(outcome, cell))
    document = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>robocue run {outcome.run_id}</title>
<style>body{{font-family:sans-serif;margin:2em}}th{{text-align:left;padding-right:2em}}
img{{max-width:100%}}figure{{margin:2em 0}}</style></head>
<body><h1>robocue run {outcome.run_id}: {html.escape(summary.scenario)}</h1>
<table>{table}</table>
{_comparison_table(comparison)}
{figures}
<h2>Summary (JSON)</h2><pre>{html.escape(json.dumps(summary.to_json(), indent=2))}</pre>
<script>
// Counts the figures that decoded, for anyone (or any test) checking the report renders.
window.addEventListener("load", () => {{
  const images = [...document.images];
  document.body.dataset.figures = images.length;
  document.body.dataset.figuresLoaded = images.filter(i => i.complete && i.naturalWidth > 0).length;
}});
</script>
</body></html>
"""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(document, encoding="utf-8")
    return path

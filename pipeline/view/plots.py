"""The plots beside the 3-D view (uPlot, in viser's panel), following the view's time: the
sensed signals of the aircraft's pilot against the simulator's, each axis against its
working limits, and the clearance to the closest object against the cell's margin, with the
run's closest approach marked. Each shows a window of the run around the time shown, at
most :data:`POINTS` points a series; the time shown is a red line rising from the plot's
foot (the closest approach a black one). uPlot draws NaN as a value, not as a gap: what a
frame did not record (the simulator's sensed signals in a live flight's pauses) plots as
zero."""

from __future__ import annotations

import math

import numpy as np
from viser import uplot

from pipeline.view.timeline import Timeline
from robot.cell import Cell

POINTS = 400
"""Points a series at most (the window is decimated to it)."""
BEFORE, AFTER = 20.0, 5.0
"""The window around the time shown [s]."""

SENSED = (("otolith x", "m/s²"), ("otolith y", "m/s²"), ("otolith z", "m/s²"),
          ("canal roll", "sensed °/s"), ("canal pitch", "sensed °/s"), ("canal yaw", "sensed °/s"))
AXES = ("track [m]", *(f"joint {k} [°]" for k in range(1, 7)))

_X = uplot.Series(label="t [s]")
_SCALES = {"x": uplot.Scale(time=False, auto=True), "mark": uplot.Scale(auto=False, range=(0.02, 1))}


def _mark(label: str, stroke: str) -> uplot.Series:
    """A series on the ``mark`` scale: zero, just below the plot's foot (out of sight), but
    for one point, a spike to the top there."""
    return uplot.Series(label=label, stroke=stroke, width=1.5, scale="mark",
                        points=uplot.Series_Points(show=False))


_DOT = _mark("now", "#d62728")


def _line(label: str, stroke: str, dash: tuple[float, ...] = ()) -> uplot.Series:
    series = uplot.Series(label=label, stroke=stroke, width=1.5,
                          points=uplot.Series_Points(show=False))
    if dash:
        series["dash"] = dash
    return series


class Plots:
    """The plots in ``gui`` (a viser GUI API) for ``cell``'s axes and margin."""

    def __init__(self, gui, cell: Cell, margin: float):
        self._cell, self._margin = cell, margin
        to_shown = np.array([1.0, *([180 / math.pi] * 6)])
        self._axis_scale = to_shown
        self._lower, self._upper = np.asarray(cell.lower) * to_shown, np.asarray(cell.upper) * to_shown
        self.closest: tuple[float, float, str] | None = None  # t [s], distance [m], pair
        empty = (np.zeros(1),) * 4
        tabs = gui.add_tab_group()
        with tabs.add_tab("Sensed"):
            self.sensed = [gui.add_uplot(empty, (_X, _line("aircraft", "#4c72b0"),
                                                  _line("simulator", "#dd8452"), _DOT),
                                         title=f"{name} [{unit}]", scales=_SCALES, aspect=2.6)
                           for name, unit in SENSED]
        with tabs.add_tab("Axes"):
            self.axes = [gui.add_uplot((np.zeros(1),) * 5,
                                       (_X, _line("commanded", "#2ca02c"),
                                        _line("lower limit", "#c44e52", (6, 4)),
                                        _line("upper limit", "#c44e52", (6, 4)), _DOT),
                                       title=name, scales=_SCALES, aspect=2.6)
                         for name in AXES]
        with tabs.add_tab("Clearance"):
            self.clearance = gui.add_uplot((np.zeros(1),) * 5,
                                           (_X, _line("closest object", "#8172b2"),
                                            _line("margin", "#c44e52", (6, 4)), _DOT,
                                            _mark("closest approach", "#000")),
                                           title="distance to the closest object [m]",
                                           scales=_SCALES, aspect=2.0)
            self.closest_text = gui.add_markdown("")

    def mark_closest(self, t: float, distance: float, pair: tuple[str, str]) -> None:
        self.closest = (t, distance, " and ".join(pair))
        self.closest_text.content = (f"Closest approach: **{distance:.3f} m** between "
                                     f"{' and '.join(pair)} at t = {t:.2f} s (margin "
                                     f"{self._margin:.2f} m)")

    def show(self, timeline: Timeline, now: float) -> None:
        """Every plot over the window around ``now`` [s]."""
        t, rows, clearance = timeline.window(now - BEFORE, now + AFTER)
        if not len(t):
            return
        stride = max(1, math.ceil(len(t) / POINTS))
        k_now = int(np.clip(np.searchsorted(t, now), 0, len(t) - 1))
        picked = np.unique(np.r_[np.arange(0, len(t), stride), k_now])
        x = t[picked]
        marker = np.zeros(len(picked))
        marker[int(np.searchsorted(picked, k_now))] = 1.0
        rows = np.nan_to_num(rows[picked], nan=0.0)
        for k, handle in enumerate(self.sensed):
            handle.data = (x, rows[:, 7 + k], rows[:, 13 + k], marker)
        for k, handle in enumerate(self.axes):
            handle.data = (x, rows[:, k] * self._axis_scale[k], np.full(len(x), self._lower[k]),
                           np.full(len(x), self._upper[k]), marker)
        self._show_clearance(clearance, now)

    def _show_clearance(self, clearance: np.ndarray, now: float) -> None:
        if not len(clearance):
            return
        x, d = clearance[:, 0], clearance[:, 1]
        marker = np.zeros(len(x))
        marker[int(np.clip(np.searchsorted(x, now), 0, len(x) - 1))] = 1.0
        closest = np.zeros(len(x))
        if self.closest is not None:
            j = int(np.argmin(np.abs(x - self.closest[0])))
            if abs(x[j] - self.closest[0]) < 1.0:
                closest[j] = 1.0
        self.clearance.data = (x, d, np.full(len(x), self._margin), marker, closest)

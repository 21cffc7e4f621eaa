"""The view's page: a viser server on a local port with the cell's scene and the plots, fed
by a replay (:meth:`ViewPage.replay`: a time slider, play and pause at real speed) or by a
live flight (:meth:`ViewPage.follow`: the newest frame, redrawn at :data:`LIVE_RATE`).

The page draws from its own thread: a live flight only appends to the timeline (a few
microseconds a frame) and never waits for the browser.
"""

from __future__ import annotations

import contextlib
import io
import socket
import threading
import time

import numpy as np

from pipeline.errors import ViewError
from pipeline.view.plots import Plots
from pipeline.view.scene import CellScene
from pipeline.view.timeline import Timeline
from robot.cell import Cell
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel

LIVE_RATE = 20.0
"""How often [Hz] a live view redraws the robot (plots: :data:`PLOT_RATE`)."""
PLOT_RATE = 4.0
"""How often [Hz] the plots follow a live flight or a playing replay."""
PLAY_RATE = 30.0
"""Frames [Hz] a playing replay draws (real speed: each the newest frame by the wall clock)."""
CAMERA = ((5.6, 4.6, 3.3), (1.6, 0.0, 1.5))
"""Where the camera starts and what it looks at [m, cell frame]: beside the track, on the
side away from the wall."""
CLEARANCE_STEP = 1 / 10
"""Spacing [s] of a replay's clearance samples (each refined to every frame around the
closest approach)."""


def _check_host(host: str) -> None:
    """:class:`ViewError` unless this machine can serve on ``host`` (viser, given an address
    it cannot bind, tries port after port and never returns)."""
    try:
        info = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)[0]
        with socket.socket(info[0], socket.SOCK_STREAM) as probe:
            probe.bind(info[4])
    except (OSError, UnicodeError) as exc:  # unknown, unbindable, malformed
        raise ViewError(f"cannot serve the view on {host}: "
                        f"{getattr(exc, 'strerror', None) or exc}") from None


class ViewPage:
    """The page for ``cell`` served on ``host``:``port``. It has a robot model of its own:
    the kinematics' working data is not shared with a chain running beside it."""

    def __init__(self, cell: Cell, host: str = "127.0.0.1", port: int = 8080,
                 title: str = "robocue"):
        import viser

        _check_host(host)
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: robocue prints
            self.server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        camera = self.server.initial_camera
        camera.position, camera.look_at = CAMERA
        self.url = f"http://{f'[{host}]' if ':' in host else host}:{self.server.get_port()}"
        try:
            model = RobotModel(cell)
            self.collision = CollisionFilter(model)
            gui = self.server.gui
            gui.configure_theme(control_width="large", dark_mode=False)
            self.title = title
            self.status = gui.add_markdown(f"**{title}**")
            self.scene = CellScene(self.server, self.collision)
            self.timeline = Timeline()
            self._controls = gui.add_folder("Time")
            self.plots = Plots(gui, model.cell, self.collision.margin)
        except BaseException:
            with contextlib.redirect_stdout(io.StringIO()):
                self.server.stop()
            raise
        self._stop = threading.Event()
        self._drawing = threading.Lock()  # the GUI's callbacks and the page's thread
        self._playing = threading.RLock()  # the player's state, against the buttons
        self._clock = time.monotonic  # the player's wall clock [s]
        self._thread: threading.Thread | None = None
        self.drawn = 0  # robot poses sent

    def _draw(self, t: float) -> None:
        q = self.timeline.axes_at(t)
        if q is None:
            return
        with self._drawing:
            self.scene.place(q)
        self.drawn += 1
        c = self.scene.closest
        self.status.content = (f"**{self.title}** · t = {t:.2f} s · closest: "
                               f"{c.distance:.3f} m ({' and '.join(c.pair)})")

    # -- replay ------------------------------------------------------------------------

    def replay(self, timeline: Timeline, title: str) -> None:
        """Shows ``timeline`` (whole) with a slider, play/pause and a jump to the closest
        approach; the clearance over the run is measured first."""
        self.timeline = timeline
        start, end = timeline.span()
        self._measure_clearance(timeline, start, end)
        gui = self.server.gui
        with self._controls:
            self.slider = gui.add_slider("t [s]", min=start, max=max(end, start + 1e-3),
                                         step=1 / 60, initial_value=start)
            self.play = gui.add_button("Play")
            closest = gui.add_button("Go to the closest approach")
        self.playing = False
        self._shown = None
        self._played = start
        self.anchor: tuple[float, float] | None = None  # (time shown, wall time) play began

        @self.slider.on_update
        def _(_event) -> None:
            self.show(float(self.slider.value))

        @self.play.on_click
        def _(_event) -> None:
            with self._playing:
                self.playing = not self.playing
                self.play.label = "Pause" if self.playing else "Play"

        @closest.on_click
        def _(_event) -> None:
            if self.plots.closest is not None:
                with self._playing:
                    self.playing = False
                    self.play.label = "Play"
                    self.slider.value = self.plots.closest[0]
                self.show(self.plots.closest[0])

        self.title = title
        self.status.content = f"**{title}**"
        self.show(start)
        self._thread = threading.Thread(target=self._player, name="view-player", daemon=True)
        self._thread.start()

    def show(self, t: float) -> None:
        """The robot and the plots at ``t`` [s] of the replay."""
        if self._shown == t:
            return
        self._shown = t
        self._draw(t)
        with self._drawing:
            self.plots.show(self.timeline, t)

    def _player(self) -> None:
        """Plays at real speed: the time shown is where play started (or the slider was
        last moved by hand) plus the wall time since, drawn :data:`PLAY_RATE` times a
        second, whatever a drawing costs."""
        last_plot = 0.0
        while not self._stop.wait(1 / PLAY_RATE):
            with self._playing:  # a click between reading and moving the slider waits
                if not self.playing:
                    self.anchor = None
                    continue
                start, end = self.timeline.span()
                now, value = self._clock(), float(self.slider.value)
                if self.anchor is None or abs(value - self._played) > 1 / 60:  # or moved
                    self.anchor = (start if value >= end else value, now)
                t = min(self.anchor[0] + (now - self.anchor[1]), end)
                self._played = self._shown = t
                self.slider.value = t
            self._draw(t)
            if now - last_plot > 1 / PLOT_RATE or t >= end:
                with self._drawing:
                    self.plots.show(self.timeline, t)
                last_plot = now
            if t >= end:
                with self._playing:
                    self.playing = False
                    self.play.label = "Play"

    def _measure_clearance(self, timeline: Timeline, start: float, end: float) -> None:
        t, rows, _ = timeline.window(start, end)
        if not len(t):
            return
        stride = max(1, int(round(CLEARANCE_STEP * 60)))
        picks = list(range(0, len(t), stride))
        distances = [self.collision.clearance(rows[k, :7]).distance for k in picks]
        best = picks[int(np.argmin(distances))]
        # Every frame around the coarse minimum.
        around = range(max(0, best - stride), min(len(t), best + stride + 1))
        refined = {k: self.collision.clearance(rows[k, :7]) for k in around}
        k_min = min(refined, key=lambda k: refined[k].distance)
        samples = dict(zip(picks, distances, strict=True))
        samples[k_min] = refined[k_min].distance
        for k in sorted(samples):
            timeline.add_clearance(float(t[k]), samples[k])
        self.plots.mark_closest(float(t[k_min]), refined[k_min].distance, refined[k_min].pair)

    # -- live --------------------------------------------------------------------------

    def follow(self, title: str) -> Timeline:
        """Starts following a live flight; returns the timeline its frames go into."""
        self.title = f"{title} (live)"
        self.status.content = f"**{self.title}**"
        self._thread = threading.Thread(target=self._follower, name="view-live", daemon=True)
        self._thread.start()
        return self.timeline

    def _follower(self) -> None:
        last_plot, last_n = 0.0, 0
        while not self._stop.wait(1 / LIVE_RATE):
            n = len(self.timeline)
            if n == last_n:
                continue
            last_n = n
            _, t = self.timeline.span()
            self._draw(t)
            self.timeline.add_clearance(t, self.scene.closest.distance)
            now = time.monotonic()
            if now - last_plot > 1 / PLOT_RATE:
                with self._drawing:
                    self.plots.show(self.timeline, t)
                last_plot = now

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        with contextlib.redirect_stdout(io.StringIO()):  # viser's "server stopped"
            self.server.stop()

    def __enter__(self) -> "ViewPage":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

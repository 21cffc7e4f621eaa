"""``robocue view RUN.db``: a recorded run replayed in 3-D in the browser, and the
``--view`` option of ``live`` and ``run`` that follows a flight as it runs."""

from __future__ import annotations

import argparse
import contextlib
import webbrowser
from pathlib import Path

from pipeline.cli.link import stop_on_signals
from pipeline.cli.options import add_cell, positive_seconds
from robot.joint_command import in_force
from robot.model.neutral_check import load_checked_cell

DEFAULT_PORT = 8080


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{port}: a port is 1 to 65535")
    return port


def add_serving(parser: argparse.ArgumentParser) -> None:
    """``--port``, ``--host`` and ``--no-browser``, for every command that serves the view."""
    parser.add_argument("--port", type=_port, default=DEFAULT_PORT,
                        help=f"the view's port (default {DEFAULT_PORT}; the next free one if "
                        "taken, the address printed)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="the address to serve on (default 127.0.0.1: this machine only)")
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser")


def add_view(parser: argparse.ArgumentParser) -> None:
    """``--view`` and the page's options, for the commands that fly."""
    parser.add_argument("--view", action="store_true",
                        help="follow the flight in the 3-D view in the browser, served by a "
                        "process of its own (the robot redrawn 20 times a second, the plots 4; "
                        "--port, --host, --no-browser)")
    add_serving(parser)


def _announce(args: argparse.Namespace, url: str) -> None:
    """The page's address printed and, unless ``--no-browser``, opened."""
    print(f"view: {url}", flush=True)
    if not args.no_browser:
        webbrowser.open(url)


def open_page(args: argparse.Namespace, cell, title: str):
    """The view's page for ``cell`` served as ``args`` say, its address printed and, unless
    ``--no-browser``, opened in the browser."""
    from pipeline.view.page import ViewPage

    page = ViewPage(cell, args.host, args.port, title)
    _announce(args, page.url)
    return page


@contextlib.contextmanager
def open_live(args: argparse.Namespace, cell, title: str):
    """The view of a flight (:class:`pipeline.view.live_feed.LiveView`: served by a process
    of its own) as ``args`` say, closed however the block ends; its address printed and,
    unless ``--no-browser``, opened."""
    from pipeline.view.live_feed import LiveView

    with LiveView(cell, args.host, args.port, title) as view:
        _announce(args, view.url)
        yield view


class ViewFollower:
    """The ``on_frame`` of a live flight or a run that feeds ``view`` (a
    :class:`~pipeline.view.live_feed.LiveView`, or anything with its ``append``): the
    frame's time, the setpoint in force then (as a replay takes it:
    :func:`robot.joint_command.in_force`) and the sensed signals. :meth:`events` says what
    became of the view for the recording (its process gone mid-flight)."""

    def __init__(self, view):
        self._view = view
        self._previous: list = []

    def __call__(self, frame) -> None:
        chain = getattr(frame, "chain", frame)  # a live frame, or a run's chain frame
        cue, command = chain.cue, chain.motion.command
        self._view.append(chain.sample.t, in_force(chain.sample.t, [*self._previous, command]),
                          cue.sensed_aircraft, cue.sensed_simulator)
        self._previous[:] = [command]

    def events(self) -> list[tuple[float, str, str]]:
        """(t [s], kind, message) of each event of the view: its process seen gone."""
        lost = getattr(self._view, "lost", None)
        return [] if lost is None else [(self._view.lost_at, "view", lost)]


def follower(view) -> ViewFollower:
    """The :class:`ViewFollower` of ``view``."""
    return ViewFollower(view)


def _cmd_view(args: argparse.Namespace) -> int:
    from pipeline.chain.recorded_motion import read_motion
    from pipeline.view.timeline import Timeline

    motion = read_motion(Path(args.database), args.run)
    cell = load_checked_cell(args.cell)
    info = motion.run
    title = f"run {info.id}: {info.scenario} ({info.status}, {info.duration_s:.1f} s)"
    timeline = Timeline.of(motion.t, motion.axes, motion.sensed_aircraft,
                           motion.sensed_simulator)
    stop = stop_on_signals()
    with open_page(args, cell, title) as page:
        page.replay(timeline, title)
        print(f"  {title}; closest approach {page.plots.closest[1]:.3f} m at "
              f"t = {page.plots.closest[0]:.2f} s; Ctrl-C to stop", flush=True)
        stop.wait(args.seconds)
    return 0


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
    p = sub.add_parser("view", help="replay a recorded run in 3-D in the browser",
                       description="Serve a local web page that replays a run recorded by "
                       "robocue run or robocue live --out: the robot on its track with the "
                       "collision filter's shapes, the cabin, the pilot's head and the "
                       "obstacles, a time slider and play/pause at real speed, and beside it "
                       "the sensed signals (aircraft against simulator), each axis against its "
                       "limits and the clearance with the closest approach marked.")
    p.add_argument("database", metavar="RUN.db")
    p.add_argument("--run", type=int, metavar="ID", help="run id (default: the latest)")
    add_serving(p)
    p.add_argument("--seconds", type=positive_seconds, metavar="S",
                   help="stop serving after S seconds (default: until Ctrl-C)")
    add_cell(p)
    p.set_defaults(func=_cmd_view)

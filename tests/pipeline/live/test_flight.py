"""robocue live in real time (20 s; ROBOCUE_SOAK_SECONDS longer) with a scripted pilot over
Zenoh, through the bridge and the mock controller, recorded: no fault, pause and resume
honoured, every frame in the run database. (How many frames come late is the host's as much
as the code's: tools/bench_live.py measures it.)"""

import math
import sqlite3
import tempfile
import threading
from pathlib import Path

import pytest

from aircraft.flight_model import FRAME_DT
from aircraft.recording import read_controls, read_events, read_run
from pipeline.chain.motion_chain import MotionChain
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from pipeline.live.flight import live
from pipeline.live.recording import LiveRecording
from pipeline.live.scripted_pilot import ScriptedPilot
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage
from tests.soak import soak_seconds

SOAK_SECONDS = soak_seconds(20.0)

pytestmark = [pytest.mark.jsbsim, pytest.mark.hil]


def test_a_live_flight_with_a_scripted_pilot(tmp_path):
    """SOAK_SECONDS live (20 s bounded, ROBOCUE_SOAK_SECONDS=60 the full minute): a take-off
    with a pause of a tenth of the flight from half-way."""
    seconds = SOAK_SECONDS
    pause = (seconds / 2, "pause"), (seconds / 2 + seconds / 10, "resume")
    paused = seconds / 10 * 60  # frames
    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    class Frames(list):  # the frames handed on, and an observer's event to record
        def __call__(self, frame) -> None:
            self.append(frame)

        def events(self):
            return [(1.0, "view", "the 3-D view's process ended (exit -9) at t = 1.0 s")]

    pilots, frames = [], Frames()
    database = tmp_path / "live.db"
    with tempfile.TemporaryDirectory() as directory, LiveRecording(database) as recording:
        try:
            outcome = live(chain, "c172p", "LROP/08R", seconds, Path(directory), threading.Event(),
                           on_started=lambda link: pilots.append(
                               ScriptedPilot(link, commands=pause).start()),
                           on_frame=frames, recording=recording)
        finally:
            for pilot in pilots:
                pilot.stop()  # its Zenoh session closed before the test ends
    paused_frames = [f.paused for f in frames]
    assert outcome.frames == len(frames) == math.ceil(seconds * 60 - 1e-9) + 1
    assert [f.index for f in frames] == list(range(len(frames)))
    assert [f.chain.sample.t for f in frames] == [k * FRAME_DT for k in range(len(frames))]
    # Late frames are wall-clock time on a shared machine: tools/bench_live.py measures them.
    assert outcome.controller_faults == 0 and outcome.controls_refused == 0
    # The pause's edges move with delivery delays and host stalls: at least 40 frames of slack.
    slack = max(0.17 * paused, 40)
    assert outcome.pauses == 1 and paused - slack <= sum(paused_frames) <= paused + slack
    assert outcome.controls_received > 33 * seconds  # the pilot's 50 Hz, most of it

    # The recording: every frame, on the flight's clock, with what the loop handed on.
    info, samples = read_run(database)
    assert info.status == "completed" and info.frames == outcome.frames
    assert info.realtime and info.scenario == "live LROP/08R"
    assert samples == [f.chain.sample for f in frames]
    flown = [(f.index, f.controls) for f in frames if f.controls is not None]
    assert read_controls(database, info.id) == flown
    assert len(flown) == outcome.frames - 1 - sum(paused_frames)
    events = [(kind, message) for _, kind, message in read_events(database, info.id)]
    assert ("pilot", "pause") in events and ("pilot", "resume") in events
    assert ("view", "the 3-D view's process ended (exit -9) at t = 1.0 s") in events
    db = sqlite3.connect(database)
    try:
        cues = db.execute("SELECT frame, x, roll, sim_x FROM cues ORDER BY frame").fetchall()
        commands = db.execute("SELECT COUNT(*) FROM joint_commands").fetchone()[0]
        feedback = db.execute("SELECT COUNT(*), MAX(t) - MIN(t) FROM controller_feedback").fetchone()
        costs = db.execute("SELECT COUNT(*) FROM stage_costs").fetchone()[0]
    finally:
        db.close()
    assert [c[0] for c in cues] == list(range(outcome.frames)) and costs == outcome.frames
    for (_, x, roll, sim_x), f in zip(cues, frames, strict=True):
        assert (x, roll) == (f.chain.cue.position[0], f.chain.cue.attitude[0])
        assert (sim_x is None) == f.paused  # nothing modelled of the pilot's senses in a pause
    assert commands == sum(len(f.chain.motion.command) for f in frames)
    # The controller's 4 ms states over most of the flight (best effort: some may drop).
    assert feedback[0] > 0.8 * seconds * 250 and feedback[1] > 0.9 * seconds


class _Commands:
    """A pilot's commands at given frames, no controls (idle, brakes on)."""

    def __init__(self, at: dict[int, str]):
        from aircraft.flight_model import Controls

        self.at, self.frame, self.received, self.refused = at, 0, 0, 0
        self.controls = Controls(throttle=(0.0,), brakes=1.0)

    def on_sample(self, _sample) -> None:
        """Controls come from the script; Zenoh's are ignored."""

    def take(self):
        self.frame += 1
        command = self.at.get(self.frame)
        return self.controls, [command] if command else []


def test_a_diverging_flight_model_is_held_until_reset(tmp_path):
    """NaN from the flight model 0.5 s in: never flown on or recorded; the aircraft held at
    its last good sample and paused, resume refused, a reset whose fresh model is refused
    still held, a good reset flies on; a pause in the last frame, after the last batch, is
    recorded with everything else (an event then must not lock the motion tables out)."""
    import numpy as np

    from aircraft.mock_model import MockFlightModel, MotionScript

    def diverging(t):
        return (((np.nan if t >= 0.5 else 0.0), 0.0, -9.80665), (0.0, 0.0, 0.0))

    def refused(_t):
        return ((np.nan, 0.0, -9.80665), (0.0, 0.0, 0.0))

    scripts = [MotionScript(diverging), MotionScript(refused), MotionScript.level()]
    models = []

    def factory(_name):
        models.append(MockFlightModel(scripts[len(models)]))
        return models[-1]

    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    source = _Commands({60: "resume", 90: "reset", 100: "reset", 120: "resume", 180: "pause"})
    frames = []
    with LiveRecording(tmp_path / "live.db") as recording:
        outcome = live(chain, "c172p", "LROP/08R", 3.0, tmp_path, threading.Event(), source,
                       on_frame=frames.append, recording=recording, model_factory=factory)
    assert outcome.divergences == 2 and outcome.resets == 2 and len(models) == 3
    assert not outcome.diverged
    paused = [f.index for f in frames if f.paused]
    assert paused == [*range(30, 120), 180]
    assert all(math.isfinite(v) for f in frames for v in (f.chain.sample.fx, f.chain.sample.fz))
    info, samples = read_run(tmp_path / "live.db")
    assert info.status == "completed" and len(samples) == outcome.frames == 181
    events = [(kind, message) for _, kind, message in read_events(tmp_path / "live.db", info.id)]
    kinds = [kind for kind, _ in events]
    assert "diverged" in kinds and "fx" in events[kinds.index("diverged")][1]
    assert ("pilot", "resume refused: the flight model diverged; reset to fly on") in events
    assert any(kind == "pilot" and message.startswith("reset, refused: ")
               for kind, message in events)
    assert ("pilot", "reset") in events and events.count(("pilot", "pause")) == 1
    db = sqlite3.connect(tmp_path / "live.db")
    try:
        assert db.execute("SELECT COUNT(*) FROM cues").fetchone()[0] == 181
        assert db.execute("SELECT COUNT(*) FROM stage_costs").fetchone()[0] == 181
    finally:
        db.close()


class _Link:
    """What a recording needs of the link: a subscription to the joint state."""

    class keys:
        joint_state = "joints/state"

    def watch(self, _key, _callback):
        return object()

    def unwatch(self, _subscriber):
        pass


def test_a_flight_left_diverged_or_unended_is_recorded_so(tmp_path):
    from pipeline.live.flight import LiveOutcome

    with LiveRecording(tmp_path / "a.db") as recording:
        recording.begin("live LROP/08R", "c172p", _Link())
        recording.finish(LiveOutcome(1, 0, 0.0, 0, 0, 0, 0, 0, "holding", 1, True), [])
    with LiveRecording(tmp_path / "b.db") as recording:
        recording.begin("live LROP/08R", "c172p", _Link())  # and never ended
    assert read_run(tmp_path / "a.db")[0].status == "diverged"
    info = read_run(tmp_path / "b.db")[0]
    assert info.status == "failed" and "without ending its recording" in info.message

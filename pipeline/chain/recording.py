"""The motion side of a run database: cues, joint commands, controller feedback and stage
costs, next to the aircraft samples and events, written in batches (a crash loses at most a
second) through the connection of the :class:`aircraft.recording.RunRecorder` that owns
the file.
"""

from __future__ import annotations

import threading

import numpy as np

from aircraft.recording import RunRecorder
from pipeline.chain.motion_chain import ChainFrame

_SCHEMA = """
CREATE TABLE IF NOT EXISTS cues (
    run_id INTEGER NOT NULL, frame INTEGER NOT NULL, t REAL NOT NULL,
    x REAL, y REAL, z REAL, roll REAL, pitch REAL, yaw REAL,
    ac_x REAL, ac_y REAL, ac_z REAL, ac_roll REAL, ac_pitch REAL, ac_yaw REAL,
    sim_x REAL, sim_y REAL, sim_z REAL, sim_roll REAL, sim_pitch REAL, sim_yaw REAL,
    PRIMARY KEY (run_id, frame)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS joint_commands (
    run_id INTEGER NOT NULL, t REAL NOT NULL,
    track REAL, q1 REAL, q2 REAL, q3 REAL, q4 REAL, q5 REAL, q6 REAL);
CREATE TABLE IF NOT EXISTS controller_feedback (
    run_id INTEGER NOT NULL, t REAL NOT NULL,
    track REAL, q1 REAL, q2 REAL, q3 REAL, q4 REAL, q5 REAL, q6 REAL,
    motors_on INTEGER, mci_state TEXT);
CREATE TABLE IF NOT EXISTS stage_costs (
    run_id INTEGER NOT NULL, frame INTEGER NOT NULL,
    flight_s REAL, cueing_s REAL, robot_s REAL, publish_s REAL,
    PRIMARY KEY (run_id, frame)) WITHOUT ROWID;
"""


class MotionRecorder:
    """Appends the motion side of the run that ``runs`` records, into the same database
    (nothing is written before that run has begun: its id is taken from ``runs``)."""

    def __init__(self, runs: RunRecorder, batch: int = 60):
        self._runs = runs
        runs.add_tables(_SCHEMA)
        self._batch = batch
        self._cues: list[tuple] = []
        self._commands: list[tuple] = []
        self._feedback: list[tuple] = []
        self._feedback_lock = threading.Lock()  # feedback comes from another thread
        self._costs: list[tuple] = []
        self._frame = 0
        self._closed = False

    @property
    def run_id(self) -> int | None:
        return self._runs.run_id

    def frame(self, frame: ChainFrame) -> None:
        cue, run = frame.cue, self.run_id
        self._cues.append((run, self._frame, frame.sample.t, *cue.position.tolist(),
                           *cue.attitude.tolist(), *cue.sensed_aircraft.tolist(),
                           *cue.sensed_simulator.tolist()))
        command = frame.motion.command
        for k, q in enumerate(command.positions.tolist()):
            self._commands.append((run, command.t + k * command.cycle, *q))
        self._costs.append((run, self._frame, *frame.costs))
        self._frame += 1
        if len(self._cues) >= self._batch:
            self.flush()

    def feedback(self, t: float, positions: np.ndarray, motors_on: bool, mci_state: str) -> None:
        """One controller message as the bridge reported it (any thread): committed with the
        next batch of frames, under the run id then set (messages from before the run began
        belong to it too)."""
        row = (t, *np.asarray(positions, float).tolist(), int(motors_on), mci_state)
        with self._feedback_lock:
            self._feedback.append(row)

    def flush(self) -> None:
        if self.run_id is None:
            return  # no run begun: nothing to attach the controller's messages to
        feedback: list[tuple] = []
        try:
            with self._feedback_lock:
                feedback, self._feedback = self._feedback, []
            # One transaction: an interrupt (Ctrl-C, SIGTERM) anywhere in it rolls it back
            # and leaves the batch to be written whole by the flush of the clean stop.
            with self._runs.transaction() as db:
                db.executemany(f"INSERT INTO cues VALUES ({', '.join('?' * 21)})", self._cues)
                db.executemany(f"INSERT INTO joint_commands VALUES ({', '.join('?' * 9)})",
                               self._commands)
                db.executemany(f"INSERT INTO controller_feedback VALUES ({', '.join('?' * 11)})",
                               [(self.run_id, *row) for row in feedback])
                db.executemany("INSERT INTO stage_costs VALUES (?, ?, ?, ?, ?, ?)", self._costs)
        except BaseException:
            if self._committed():
                self._clear()  # the interrupt came just after the commit: the batch is in
            else:
                with self._feedback_lock:
                    self._feedback[:0] = feedback
            raise
        self._clear()

    def _clear(self) -> None:
        self._cues.clear()
        self._commands.clear()
        self._costs.clear()

    def _committed(self) -> bool:
        """Whether the batch being flushed is in the database already: an interrupt can
        arrive just after the commit, before the flush has taken note (its first cue tells;
        a batch of feedback alone, the clean stop's, cannot tell and is written again)."""
        if not self._cues:
            return False
        return self._runs.query_one("SELECT 1 FROM cues WHERE run_id = ? AND frame = ?",
                                    (self.run_id, self._cues[0][1])) is not None

    def close(self) -> None:
        """Writes what is left (the run recorder closes the file)."""
        if not self._closed:
            self.flush()
            self._closed = True

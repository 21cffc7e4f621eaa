"""Frame pacing: absolute deadlines without drift, late frames counted (on a fake clock)."""

import pytest

from aircraft.frame_clock import FrameClock


class FakeTime:
    """A clock that only moves when slept on or when work is simulated."""

    def __init__(self):
        self.now = 100.0

    def clock(self):
        return self.now

    def sleep(self, seconds):
        self.now += max(seconds, 1e-5)


def test_offline_never_sleeps():
    fake = FakeTime()
    clock = FrameClock(1 / 60, realtime=False, clock=fake.clock, sleep=fake.sleep)
    for _ in range(100):
        clock.wait()
    assert fake.now == 100.0
    assert clock.report().frames == 100


def test_realtime_keeps_the_schedule_without_drift():
    """With 5 ms of work a frame, frame k starts at start + k/60 s (no accumulated error)."""
    fake = FakeTime()
    clock = FrameClock(1 / 60, realtime=True, clock=fake.clock, sleep=fake.sleep)
    starts = []
    for _ in range(600):
        clock.wait()
        starts.append(fake.now)
        fake.now += 0.005
    errors = [s - (starts[0] + k / 60) for k, s in enumerate(starts)]
    assert max(errors) < 2e-4 and min(errors) >= 0.0
    assert clock.report().late == 0


def test_late_frames_are_counted_and_the_schedule_catches_up():
    fake = FakeTime()
    clock = FrameClock(1 / 60, realtime=True, clock=fake.clock, sleep=fake.sleep)
    starts = []
    for k in range(20):
        clock.wait()
        starts.append(fake.now)
        fake.now += 0.040 if k == 5 else 0.002  # one frame overruns by 23 ms
    report = clock.report()
    assert report.late == 2  # frames 6 and 7 start late, frame 8 is back on schedule
    assert report.worst_late == pytest.approx(0.040 - 1 / 60 + 0.0, abs=2e-3)
    assert starts[8] - starts[0] == pytest.approx(8 / 60, abs=2e-4)

"""The guidance runs a scenario's phases in order: each begins where the last finished, with
the controls the last one left, and the scenario is done after the last."""

from types import SimpleNamespace

from aircraft.flight_model import Controls
from aircraft.guidance.base import Slew
from aircraft.guidance.sequencer import Guidance


class _Phase:
    """Finishes once the sample's t reaches ``until``; its controls carry its throttle."""

    def __init__(self, name, until, throttle):
        self.name, self.until, self.throttle = name, until, throttle
        self.began_with = None

    def begin(self, ctx, s, controls):
        self.began_with = (s.t, controls)

    def finished(self, ctx, s):
        return s.t >= self.until

    def step(self, ctx, s):
        return Controls(throttle=(self.throttle,))


def test_phases_run_in_order_each_from_where_the_last_ended():
    trim = Controls(throttle=(0.1,))
    phases = [_Phase("takeoff", 2.0, 0.9), _Phase("climb", 2.0, 0.8), _Phase("cruise", 5.0, 0.6)]
    guidance = Guidance(SimpleNamespace(), phases)
    guidance.start(SimpleNamespace(t=0.0), trim)
    throttles = [guidance.step(SimpleNamespace(t=float(t))).throttle[0] for t in range(7)]
    # A phase that is finished when it begins hands over in the same frame.
    assert throttles == [0.9, 0.9, 0.6, 0.6, 0.6, 0.6, 0.6]
    assert phases[0].began_with == (0.0, trim)
    assert phases[1].began_with[0] == 2.0 and phases[1].began_with[1].throttle == (0.9,)
    assert phases[2].began_with[0] == 2.0
    assert guidance.log == [(0.0, "takeoff"), (2.0, "climb"), (2.0, "cruise")]
    assert guidance.done and guidance.phase is None


def test_a_slewed_command_moves_toward_its_target_no_faster_than_its_rate():
    slew = Slew(0.0, rate=2.0)
    assert [round(slew.toward(1.0, 0.1), 9) for _ in range(7)] == [0.2, 0.4, 0.6, 0.8, 1.0,
                                                                   1.0, 1.0]
    assert slew.toward(-1.0, 0.25) == 0.5

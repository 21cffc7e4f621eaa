"""The OMCT bound: the head motion that senses as the aircraft's does, and where the
workspace budget stops it."""

import math
from dataclasses import replace

import pytest

from aircraft.units import G0
from pipeline.cueing.config import load_config
from pipeline.cueing.omct import AMPLITUDES
from pipeline.evaluate.omct_bound import omct_bound

CONFIG = load_config()


def _bound(test, omega, budget=CONFIG.budget):
    return omct_bound(test, omega, budget, CONFIG.vestibular, CONFIG.mpc.sensed)


@pytest.mark.parametrize("test", ["roll", "pitch", "yaw", "surge", "sway", "heave"])
def test_at_one_radian_per_second_the_budget_lets_every_direct_test_be_met(test):
    point = _bound(test, 1.0)
    assert point.gain == pytest.approx(1.0, abs=1e-6)
    assert point.phase_deg == pytest.approx(0.0, abs=1e-4)
    assert point.remaining < 1e-6 and point.binding == ()


def test_a_roll_is_met_with_the_sway_that_cancels_the_gravity_its_tilt_leaks():
    """2° of roll at 1 rad/s and g·φ/ω² of sway against it, in phase with the tilt."""
    point = _bound("roll", 1.0)
    tilt = AMPLITUDES["rotation"] / 1.0
    assert point.amplitudes[3] == pytest.approx(tilt, rel=1e-6)
    # Rolled right, gravity leaves −g·φ of lateral specific force; the head accelerates
    # right by g·φ to cancel it: in a sinusoid, sway of −g/ω² times the roll.
    assert point.motion[1] / point.motion[3] == pytest.approx(-G0, rel=1e-6)


def test_a_pitch_is_met_with_the_surge_that_cancels_the_gravity_its_tilt_leaks():
    """Pitched up, gravity leaves +g·θ of longitudinal specific force; the head accelerates
    back by g·θ: in a sinusoid, surge of +g/ω² times the pitch."""
    point = _bound("pitch", 1.0)
    assert point.motion[0] / point.motion[4] == pytest.approx(G0, rel=1e-6)


def test_below_the_frequency_the_sway_budget_can_cancel_the_roll_shrinks():
    """At 0.5 rad/s cancelling the roll's gravity would take g·φ/ω² = 2.74 m of sway, over
    the 1.35 m budget: the sway runs at its budget and the roll is cut to what it cancels,
    about 1.35/2.74."""
    point = _bound("roll", 0.5)
    assert point.binding == ("y",)
    assert point.amplitudes[1] == pytest.approx(CONFIG.budget.displacement[1], rel=1e-6)
    needed = G0 * AMPLITUDES["rotation"] / 0.5 / 0.25
    assert point.gain == pytest.approx(CONFIG.budget.displacement[1] / needed, abs=0.03)
    assert point.remaining == pytest.approx(1 - point.gain, abs=0.01)


def test_a_larger_budget_never_gives_a_worse_bound():
    wide = replace(CONFIG.budget, displacement=(1.0, 3.0, 1.0))
    for test in ("roll", "pitch", "heave"):
        assert _bound(test, 0.5, wide).remaining <= _bound(test, 0.5).remaining - 0.1


def test_the_cross_couplings_have_no_bound_here():
    with pytest.raises(ValueError, match="only the direct tests"):
        _bound("roll-sway", 1.0)


def test_no_budget_left_is_no_motion():
    none = replace(CONFIG.budget, displacement=(0.0, 0.0, 0.0),
                   rotation=(0.0, 0.0, 0.0))
    point = _bound("roll", 1.0, none)
    assert point.gain == pytest.approx(0.0, abs=1e-6) and math.isclose(point.remaining, 1.0,
                                                                      abs_tol=1e-6)

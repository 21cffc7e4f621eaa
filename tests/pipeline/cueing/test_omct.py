"""The OMCT: the fit recovers known gains and phases, the classes follow their boundaries,
and the shipped optimal washout measures as an independent model measured it."""

import dataclasses
import math

import numpy as np
import pytest

from aircraft.units import G0
from pipeline.cueing import omct
from pipeline.cueing.config import load_config
from pipeline.cueing.scaling import AxisScaling, PolynomialScaling
from pipeline.cueing.washouts.registry import make_stage


@pytest.mark.parametrize("gain, phase", [(0.5, 30.0), (1.2, -75.0), (0.01, 179.0)])
def test_the_fit_recovers_gain_and_phase_over_an_offset(gain, phase):
    omega = 0.631
    t = np.arange(0.0, 60.0, 1 / 60)
    reference = 3.0 * np.sin(omega * t)
    output = 3.0 * gain * np.sin(omega * t + math.radians(phase)) + 0.7
    response = omct.Response.of(t, output, reference, omega)
    assert response.gain == pytest.approx(gain, rel=1e-6)
    assert response.phase_deg == pytest.approx(phase, abs=1e-4)


@pytest.mark.parametrize("gain, phase, fidelity", [
    (0.8, 20.0, "high"), (0.8, -20.0, "high"), (0.79, 0.0, "medium"), (1.5, 20.1, "medium"),
    (0.5, 40.0, "medium"), (0.49, 0.0, "low"), (0.9, 40.1, "low"),
])
def test_the_classes_follow_their_boundaries(gain, phase, fidelity):
    assert omct.Response(gain, phase).fidelity == fidelity


def test_a_simulator_that_copies_the_aircraft_scores_one_everywhere():
    """Outputs equal to what each reference describes: gain 1, phase 0, for every test."""
    omega = 1.0
    for test in omct.TESTS:
        samples = omct.samples(test, omega)
        t = np.array([s.t for s in samples])
        f = np.array([(s.fx, s.fy, s.fz) for s in samples])
        rates = np.array([(s.p, s.q, s.r) for s in samples])
        attitude = np.cumsum(rates, axis=0) / 60
        if test.reference == "tilt-leak":  # a platform that copies the attitude leaks g·angle
            f = f.copy()
            f[:, 0] += G0 * np.sin(attitude[:, 1])
            f[:, 1] -= G0 * np.sin(attitude[:, 0])
        if test.reference == "tilt":  # full tilt coordination
            attitude = np.column_stack([-f[:, 1] / G0, f[:, 0] / G0, np.zeros(len(t))])
        response = omct.respond(test, omega, t, f, rates, attitude)
        assert response.gain == pytest.approx(1.0, abs=0.01), test.name
        assert response.phase_deg == pytest.approx(0.0, abs=1.0), test.name


def test_the_inputs_start_level_and_settle_before_the_fit():
    for omega in omct.FREQUENCIES:
        start = omct.measured_from(omega)
        period = 2 * math.pi / omega
        assert start >= max(omct.SETTLE_S, 2 * period) - 1e-9
        fitted = omct.duration(omega) - start
        assert fitted >= 4.0 - 1e-9 and fitted / period == pytest.approx(round(fitted / period))
    first = omct.samples(omct.omct_test("heave"), 1.0)[0]
    assert (first.fx, first.fy, first.fz, first.p, first.q, first.r) == (0, 0, -G0, 0, 0, 0)


def test_the_shipped_optimal_washout_at_1_rad_s():
    """With the thesis's scaling and no band limit, as an independent measurement found it:
    roll 0.08 with 82 deg of lead, surge 0.71 at -14 deg, yaw 0.53 at +28 deg, heave almost
    nothing. The band limit (two first-order stages, poles matched at
    25 rad/s) adds its own gain and phase, those of its discrete transfer function at 1 rad/s
    (-3.7 deg), and nothing else, where the response is linear (surge, yaw; the roll
    response carries the tilt coordinator's, limited, share). The shipped set (re-tuned
    scaling, band limit) keeps surge and yaw medium."""
    config = load_config()
    thesis = dataclasses.replace(config, band_limit=None, scaling=AxisScaling((
        *(PolynomialScaling(6.0, 6.0, 1.0, 0.1), PolynomialScaling(6.0, 0.8, 0.2, 0.1),
          PolynomialScaling(6.0, 0.8, 0.2, 0.1)), *config.scaling.axes[3:])))
    found, limited, shipped = {}, {}, {}
    for name in ("roll", "surge", "yaw", "heave"):
        test = omct.omct_test(name)
        for into, used in ((found, thesis), (limited, dataclasses.replace(thesis, band_limit=25.0)),
                           (shipped, config)):
            series = make_stage("optimal", used).run(omct.samples(test, 1.0))
            into[name] = omct.respond(test, 1.0, series.t, series.f_simulator,
                                      series.omega_simulator, series.attitude)
    assert found["roll"].gain == pytest.approx(0.08, abs=0.01)
    assert found["roll"].phase_deg == pytest.approx(82.0, abs=3.0)
    assert found["surge"].gain == pytest.approx(0.72, abs=0.02)
    assert found["surge"].phase_deg == pytest.approx(-14.0, abs=2.0)
    assert found["yaw"].gain == pytest.approx(0.53, abs=0.02)
    assert found["yaw"].phase_deg == pytest.approx(28.0, abs=2.0)
    assert found["heave"].gain < 0.02
    beta, step = math.exp(-25 / 60), 1 / 60
    stage = (1 - beta) / (1 - beta * complex(math.cos(step), -math.sin(step)))
    band = 2 * math.degrees(math.atan2(stage.imag, stage.real))
    for name in ("surge", "yaw"):
        assert limited[name].gain == pytest.approx(found[name].gain * abs(stage) ** 2, rel=0.01)
        assert limited[name].phase_deg - found[name].phase_deg == pytest.approx(band, abs=0.5)
        assert shipped[name].fidelity == "medium"
    assert band - 0.5 <= limited["roll"].phase_deg - found["roll"].phase_deg < 0

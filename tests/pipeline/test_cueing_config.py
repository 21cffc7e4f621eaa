"""The cueing configuration: defaults, partial overrides, errors naming file, key and line."""

import math

import pytest

from pipeline.cueing_config import load_config
from pipeline.errors import CueingConfigError


def test_defaults():
    c = load_config()
    assert c.tilt_rate_limit == pytest.approx(math.radians(3.0))
    assert c.scaling.axes[0].coefficients == pytest.approx((0.0, 1.0, 0.15, -0.025))
    assert c.classical.translational_gain == (0.6, 0.6, 0.5)
    assert c.spike_threshold is None


def test_partial_override(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[tilt]\nrate_limit_dps = 2.0\n[conditioning]\nspike_filter = true\n")
    c = load_config(path)
    assert c.tilt_rate_limit == pytest.approx(math.radians(2.0))
    assert c.spike_threshold == 15.0
    assert c.budget.displacement == (0.5, 0.4, 0.3)


@pytest.mark.parametrize("text, message", [
    ("[tilt]\nrate_limt_dps = 2.0\n", "mine.toml: tilt.rate_limt_dps: unknown key"),
    ("[tilt]\nrate_limit_dps = 500\n", "mine.toml:2: tilt.rate_limit_dps: 500 is outside"),
    ("[scaling.y]\ns0 = 1.0\n", "not increasing"),
    ("[classical]\nrotational_wn = [1.0, 2.0]\n", "expected an array of 3 numbers"),
    ("[tilt\n", "mine.toml:1: invalid TOML"),
])
def test_errors(tmp_path, text, message):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    with pytest.raises(CueingConfigError, match=message):
        load_config(path)

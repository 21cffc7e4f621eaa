"""The cueing configuration: defaults, partial overrides, errors naming file, key and line;
the shipped values against their published sources, and the code defaults against the file."""

import inspect
import math

import pytest

from pipeline.cueing.config import load_config
from pipeline.cueing.metrics import WorkspaceBudget
from pipeline.cueing.stage import CueingStage
from pipeline.cueing.tilt import TiltCoordinator
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularParams
from pipeline.cueing.washouts.classical import ClassicalParams
from pipeline.cueing.washouts.optimal import OptimalParams
from pipeline.errors import CueingConfigError
from pipeline.tuning.objective import PopulationObjective


def test_defaults():
    c = load_config()
    assert c.tilt_rate_limit == pytest.approx(math.radians(3.0))
    # x_amax 6, x_zmax 3, s0 0.74, s1 0.1: p2 = (3·3 − 2·0.74·6 − 0.6)/36, p3 = (0.74·6 − 6 + 0.6)/216
    assert c.scaling.axes[0].coefficients == pytest.approx((0.0, 0.74, -0.48 / 36, -0.96 / 216))
    assert c.classical.translational_gain == (0.6, 0.6, 0.5)
    assert c.spike_threshold is None


def test_partial_override(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[tilt]\nrate_limit_dps = 2.0\n[conditioning]\nspike_filter = true\n")
    c = load_config(path)
    assert c.tilt_rate_limit == pytest.approx(math.radians(2.0))
    assert c.spike_threshold == 15.0
    assert c.budget.displacement == (0.5, 1.35, 0.5)


@pytest.mark.parametrize("text, message", [
    ("[tilt]\nrate_limt_dps = 2.0\n", "mine.toml: tilt.rate_limt_dps: unknown key"),
    ("[tilt]\nrate_limit_dps = 500\n", "mine.toml:2: tilt.rate_limit_dps: 500 is outside"),
    ("[scaling.y]\ns0 = 3.0\n", "not increasing"),
    ("[classical]\nrotational_wn = [1.0, 2.0]\n", "expected an array of 3 numbers"),
    ("[tilt\n", "mine.toml:1: invalid TOML"),
    ("[mpc]\nidentify_s = [3.0, 3.0, 3.0, 0.5, 3.0, 3.0]\n",
     "mine.toml:2: mpc.identify_s: a window is 0 \\(off\\) or 1 s and longer"),
])
def test_errors(tmp_path, text, message):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    with pytest.raises(CueingConfigError, match=message):
        load_config(path)


# What the pipeline reads (load_config() of the shipped pipeline/data/cueing.toml) against the
# published values, written out here as numbers with their sources, so that a changed value in
# the shipped file fails.


@pytest.fixture(scope="module")
def shipped():
    return load_config()


def test_otoliths_are_telban_and_cardullo(shipped):
    """Otolith x, y, z: K = 0.4, τ_1 = 5 s, τ_2 = 0.016 s, τ_L = 10 s; thresholds 0.17,
    0.17, 0.28 m/s² (Telban & Cardullo, NASA CR-2005-213747; thesis Tables 6.1, 6.2; the
    corrected form of docs, cueing models: vestibular, steady-state gain K = 0.4)."""
    otoliths = shipped.vestibular.otoliths
    assert [(o.gain, o.tau_1, o.tau_2, o.tau_l) for o in otoliths] == [(0.4, 5.0, 0.016, 10.0)] * 3
    assert [o.threshold for o in otoliths] == [0.17, 0.17, 0.28]
    for o in otoliths:
        num, den = o.transfer_function()
        assert num[-1] / den[-1] == pytest.approx(0.4)  # steady state K, not the inverted form


def test_canals_are_telban_and_cardullo(shipped):
    """Canals roll, pitch, yaw: τ_a = 80 s, τ_1 = 5.73 s, τ_2 = 0.005 s, τ_L = 0.06 s;
    k_sc = 28.6479, 28.6479, 35.8099 (= 0.5·180/π, 0.625·180/π); thresholds 2.0, 2.0, 1.6
    sensed deg/s (Telban & Cardullo; thesis Tables 6.1, 6.2; docs, cueing models: vestibular)."""
    canals = shipped.vestibular.canals
    assert [(c.tau_a, c.tau_1, c.tau_2, c.tau_l) for c in canals] == [(80.0, 5.73, 0.005, 0.06)] * 3
    assert [c.gain for c in canals] == [28.6479, 28.6479, 35.8099]
    assert [c.gain for c in canals] == pytest.approx(
        [0.5 * 180 / math.pi, 0.5 * 180 / math.pi, 0.625 * 180 / math.pi], abs=5e-5)
    assert [c.threshold for c in canals] == [2.0, 2.0, 1.6]
    assert shipped.vestibular.thresholds.tolist() == [0.17, 0.17, 0.28, 2.0, 2.0, 1.6]


def test_tilt_rate_limit_is_3_deg_per_s(shipped):
    """3°/s, below the canal threshold (docs, cueing models: tilt coordination; the SIMONA set)."""
    assert shipped.tilt_rate_limit == pytest.approx(math.radians(3.0), rel=1e-15)


def test_scaling_is_the_thesis_set_re_tuned_in_translation(shipped):
    """The thesis's set (§5.2; docs, cueing models: input scaling), X 6, 6, 1, 0.1 and Y, Z 6, 0.8, 0.2, 0.1,
    gives its worked coefficients p2 = 0.15, p3 = -0.025 (X), p2 = -0.016667, p3 = 0.000926
    (Y, Z). The shipped rotational axes are the thesis's (3.14, 1.57, 0.785, 0.1); the
    translational ones are re-tuned for this robot: X 6, 3, 0.74, 0.1 (no mid-range
    amplification, no reversal at sustained accelerations), Y 6, 1.8, 0.55, 0.1 and Z 6, 2,
    0.7, 0.1 (sway and heave kept)."""
    from pipeline.cueing.scaling import PolynomialScaling

    assert PolynomialScaling(6.0, 6.0, 1.0, 0.1).coefficients == pytest.approx(
        (0.0, 1.0, 0.15, -0.025))
    assert PolynomialScaling(6.0, 0.8, 0.2, 0.1).coefficients == pytest.approx(
        (0.0, 0.2, -0.016667, 0.000926), abs=1e-6)
    axes = [(a.x_amax, a.x_zmax, a.s0, a.s1) for a in shipped.scaling.axes]
    assert axes == [(6.0, 3.0, 0.74, 0.1), (6.0, 1.8, 0.55, 0.1), (6.0, 2.0, 0.7, 0.1),
                    (3.14, 1.57, 0.785, 0.1), (3.14, 1.57, 0.785, 0.1), (3.14, 1.57, 0.785, 0.1)]


def test_classical_is_the_simona_set(shipped):
    """TU Delft SIMONA (docs, cueing models: classical): gains 0.6, 0.6, 0.5 (f) and 0.6 (p, q, r); ω_n 0.8,
    1.0, 1.0 (x, y, z) and 1.0, 0.8, 1.0 (roll, pitch, yaw) rad/s; first-order 0.2 rad/s on
    z (0.3 on x and y is this project's choice); tilt low-pass 2.0 rad/s; damping 1.0."""
    c = shipped.classical
    assert c.translational_gain == (0.6, 0.6, 0.5)
    assert c.rotational_gain == (0.6, 0.6, 0.6)
    assert c.translational_wn == (0.8, 1.0, 1.0)
    assert c.rotational_wn == (1.0, 0.8, 1.0)
    assert c.translational_wb == (0.3, 0.3, 0.2)
    assert c.translational_zeta == c.rotational_zeta == (1.0, 1.0, 1.0)
    assert (c.tilt_wn, c.tilt_zeta) == (2.0, 1.0)


def test_optimal_weights_are_inverse_square_thresholds(shipped):
    """The LQR weights of the sensed errors are 1/threshold² (docs, cueing models: optimal): canal roll,
    pitch 1/2.0², otolith x, y 1/0.17², heave 1/0.28², yaw 1/1.6² (the file rounds them)."""
    w = shipped.optimal.weights
    for channel in ("surge-pitch", "sway-roll"):
        assert w[channel].q == pytest.approx((1 / 2.0**2, 1 / 0.17**2), rel=1e-5)
    assert w["heave"].q == pytest.approx((1 / 0.28**2,), rel=1e-5)
    assert w["yaw"].q == pytest.approx((1 / 1.6**2,), rel=1e-5)
    assert shipped.optimal.vestibular == shipped.vestibular


def test_code_defaults_equal_the_shipped_file(shipped):
    """The defaults written in the code (used where no configuration is passed: the vestibular
    model, the classical washout, the budget, the LQR weights, the tilt coordinator, the
    cueing stage's conditioning, the GA objective) are the shipped file's values."""
    assert VestibularParams() == DEFAULT_VESTIBULAR == shipped.vestibular
    assert ClassicalParams() == shipped.classical
    assert WorkspaceBudget().displacement == shipped.budget.displacement
    assert WorkspaceBudget().rotation == pytest.approx(shipped.budget.rotation, rel=1e-15)
    defaults = OptimalParams()
    assert defaults.weights.keys() == shipped.optimal.weights.keys()
    for channel, weights in defaults.weights.items():
        loaded = shipped.optimal.weights[channel]
        # The file writes 1/threshold² rounded to five significant digits.
        assert weights.q == pytest.approx(loaded.q, rel=1e-5), channel
        assert (weights.r_d, weights.r, weights.gamma, weights.rotation_q_scale) == \
            (loaded.r_d, loaded.r, loaded.gamma, loaded.rotation_q_scale), channel
    assert defaults.vestibular == shipped.vestibular
    assert TiltCoordinator().rate_limit == pytest.approx(shipped.tilt_rate_limit, rel=1e-15)
    stage = inspect.signature(CueingStage).parameters
    objective = inspect.signature(PopulationObjective).parameters
    assert stage["tilt_rate_limit"].default == pytest.approx(shipped.tilt_rate_limit, rel=1e-15)
    assert objective["tilt_rate_limit"].default == pytest.approx(shipped.tilt_rate_limit, rel=1e-15)
    assert (stage["hold_s"].default, stage["recover_frames"].default,
            stage["spike_threshold"].default) == (shipped.hold_s, shipped.recover_frames,
                                                  shipped.spike_threshold)
    assert stage["band_limit"].default == shipped.band_limit == 25.0


# Every numeric key of the cueing file with the range it must keep, as the error states it.
RANGES = [
    *[(f"scaling.{axis}", key, None, text) for axis in ("x", "y", "z", "roll", "pitch", "yaw")
      for key, text in (("x_amax", "[1e-06, 1000]"), ("x_zmax", "[1e-06, 1000]"),
                        ("s0", "[0, 100]"), ("s1", "[0, 100]"))],
    ("conditioning", "hold_s", None, "[0, 60]"),
    ("conditioning", "recover_frames", None, "[1, 6000]"),
    ("conditioning", "spike_threshold", None, "[0.1, 1000]"),
    ("conditioning", "band_limit_rad_s", None, "[1, 1000]"),
    ("tilt", "rate_limit_dps", None, "[0.01, 90]"),
    ("vestibular.otolith", "gain", None, "[1e-06, 100]"),
    ("vestibular.otolith", "tau_1", None, "[0.0001, 1000]"),
    ("vestibular.otolith", "tau_2", None, "[0.0001, 1000]"),
    ("vestibular.otolith", "tau_l", None, "[0.0001, 1000]"),
    ("vestibular.otolith", "thresholds", 3, "[1e-06, 100]"),
    ("vestibular.canal", "gains", 3, "[1e-06, 1000]"),
    ("vestibular.canal", "tau_a", None, "[0.001, 10000]"),
    ("vestibular.canal", "tau_1", None, "[0.0001, 1000]"),
    ("vestibular.canal", "tau_2", None, "[1e-05, 1000]"),
    ("vestibular.canal", "tau_l", None, "[1e-05, 1000]"),
    ("vestibular.canal", "thresholds", 3, "[1e-06, 100]"),
    *[("classical", key, 3, text) for key, text in (
        ("translational_gain", "[0, 10]"), ("translational_wn", "[0.001, 100]"),
        ("translational_zeta", "[0.05, 10]"), ("translational_wb", "[0, 100]"),
        ("rotational_gain", "[0, 10]"), ("rotational_wn", "[0.001, 100]"),
        ("rotational_zeta", "[0.05, 10]"))],
    ("classical", "tilt_wn", None, "[0.001, 100]"),
    ("classical", "tilt_zeta", None, "[0.05, 10]"),
    *[(f"optimal.{channel}", key, n, text)
      for channel, sizes in (("surge-pitch", (2, 4, 2)), ("sway-roll", (2, 4, 2)),
                             ("heave", (1, 3, 1)), ("yaw", (1, 2, 1)))
      for key, n, text in (("q", sizes[0], "[0, 1e+09]"), ("r_d", sizes[1], "[0, 1e+09]"),
                           ("r", sizes[2], "[1e-09, 1e+09]"), ("gamma", None, "[0.0001, 1000]"))],
    *[(f"optimal.{channel}", "rotation_q_scale", None, "[1e-06, 1e+06]")
      for channel in ("surge-pitch", "sway-roll")],
    ("budget", "displacement_m", 3, "[0.001, 10]"),
    ("budget", "rotation_deg", 3, "[0.1, 180]"),
]


@pytest.mark.parametrize("table, key, length, allowed", RANGES,
                         ids=[f"{r[0]}.{r[1]}" for r in RANGES])
def test_every_number_outside_its_range_is_refused_naming_the_range(tmp_path, table, key,
                                                                     length, allowed):
    """Far below and far above: one line naming the file, the line, the key and the range;
    for arrays, one bad element among good ones is enough."""
    for absurd in (-1e12, 1e12):
        if key == "recover_frames":
            absurd = int(absurd)
        value = str(absurd) if length is None else str([1.0] * (length - 1) + [absurd])
        path = tmp_path / "mine.toml"
        path.write_text(f"[{table}]\n{key} = {value}\n")
        with pytest.raises(CueingConfigError) as info:
            load_config(path)
        assert str(info.value) == (f"{path}:2: {table}.{key}: {absurd!r} "
                                   f"is outside the allowed range {allowed}")


def test_a_scaling_that_does_not_increase_is_refused_at_its_s0(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[scaling.pitch]\ns0 = 1.0\ns1 = 0.0\n")
    with pytest.raises(CueingConfigError, match=rf"^{path}:2: scaling.pitch.s0: .*not increasing"):
        load_config(path)


def _floats(value):
    """Every float in a configuration value, depth first (dataclasses, tuples, dicts)."""
    import dataclasses

    if isinstance(value, float):
        yield value
    elif dataclasses.is_dataclass(value):
        for field in dataclasses.fields(value):
            yield from _floats(getattr(value, field.name))
    elif isinstance(value, dict):
        for key in sorted(value):
            yield from _floats(value[key])
    elif isinstance(value, (tuple, list)):
        for item in value:
            yield from _floats(item)


def test_every_value_of_a_user_file_reaches_the_configuration(tmp_path):
    """A user file that changes every number of the vestibular, tilt, classical, optimal and
    budget tables by 1 %: each of the configuration's numbers there changes by exactly that
    (none keeps a code default, none is dropped)."""
    import tomllib

    from pipeline.cueing.config import DEFAULT_FILE

    shipped = tomllib.loads(DEFAULT_FILE.read_text())
    lines = []
    for table in ("vestibular", "tilt", "classical", "optimal", "budget"):
        stack = [(table, shipped[table])]
        while stack:
            name, content = stack.pop()
            values = {k: v for k, v in content.items() if not isinstance(v, dict)}
            if values:
                lines.append(f"[{name}]")
                for key, value in values.items():
                    scaled = ([v * 1.01 for v in value] if isinstance(value, list)
                              else value * 1.01)
                    lines.append(f"{key} = {scaled}")
            stack += [(f"{name}.{k}", v) for k, v in content.items() if isinstance(v, dict)]
    path = tmp_path / "mine.toml"
    path.write_text("\n".join(lines) + "\n")
    default, mine = load_config(), load_config(path)
    for field in ("tilt_rate_limit", "vestibular", "classical", "budget"):
        before = list(_floats(getattr(default, field)))
        after = list(_floats(getattr(mine, field)))
        assert len(after) == len(before) > 0, field
        assert after == pytest.approx([1.01 * v for v in before], rel=1e-12), field
    for channel, weights in mine.optimal.weights.items():
        base = default.optimal.weights[channel]
        for name in ("q", "r_d", "r"):
            assert getattr(weights, name) == pytest.approx([1.01 * v for v in getattr(base, name)])
        assert weights.gamma == pytest.approx(1.01 * base.gamma)
        # Only the two-column channels have a rotational column to scale; elsewhere 1.
        two = channel in ("surge-pitch", "sway-roll")
        assert weights.rotation_q_scale == pytest.approx(1.01 if two else 1.0)
    assert mine.optimal.vestibular == mine.vestibular
    assert mine.scaling == default.scaling and mine.hold_s == default.hold_s

"""The washout as transfer functions: the LQR design's W_ij, the chromosome on them, the
tuned washout realised from them, and filter files."""

import numpy as np
import pytest
from scipy.signal import cont2discrete, tf2ss

from pipeline.cueing.washouts.filter_set import FilterSet, load_filter_set
from pipeline.cueing.washouts.ga import TunedWashout, load_tuned_filters
from pipeline.cueing.washouts.optimal import OptimalWashout
from pipeline.errors import CueingConfigError
from pipeline.tuning.objective import _filter_batch, _sections


@pytest.fixture(scope="module")
def optimal():
    return OptimalWashout()


@pytest.fixture(scope="module")
def filters(optimal):
    return FilterSet.from_optimal(optimal)


def _input(n=1800, dt=1 / 60):
    t = np.arange(n) * dt
    u = np.zeros((n, 6))
    u[:, 0] = np.sin(0.7 * t) * np.exp(-0.05 * t)
    u[:, 1] = 0.3 * np.sin(0.4 * t)
    u[:, 2] = 0.5 * np.sin(2 * t)
    u[:, 3] = 0.02 * np.sin(0.9 * t)
    u[:, 4] = 0.05 * np.sin(1.3 * t)
    u[:, 5] = 0.03 * np.sin(0.5 * t)
    return u


def test_the_tuned_washout_with_unit_genes_is_the_lqr_washout(optimal, filters):
    tuned = TunedWashout(filters.with_genes(np.ones(filters.genes)))
    u = _input()
    a, b = optimal.system(1 / 60), tuned.system(1 / 60)
    a.reset(u[0])
    b.reset(u[0])
    ya, yb = a.run(u), b.run(u)
    scale = np.abs(ya).max(axis=0) + 1e-9
    assert np.all(np.abs(ya - yb).max(axis=0) / scale < 1e-6)


def test_genes_leave_constant_terms_and_zeros_alone(filters):
    rng = np.random.default_rng(4)
    genes = rng.uniform(0.81, 1 / 0.81, filters.genes)
    changed = filters.with_genes(genes)
    for (_, _, _, before), (_, _, _, after) in zip(filters.cells(), changed.cells(), strict=True):
        for p, q in ((before.num, after.num), (before.den, after.den)):
            assert q[-1] == p[-1]  # a0' = b0' = 1: the steady-state gain is kept
            assert np.all((p == 0) == (q == 0))  # zeros at the origin stay
    assert filters.genes == sum(np.count_nonzero(tf.num[:-1]) + np.count_nonzero(tf.den[:-1])
                                for _, _, _, tf in filters.cells())


def test_biquad_cascades_match_a_state_space_simulation(filters):
    dt = 1 / 60
    x = _input()[:, 0] + 0.3 * np.sin(3 * np.arange(1800) * dt)
    for _, _, _, tf in filters.cells():
        order = len(tf.den) - 1
        num = np.concatenate([np.zeros(order + 1 - len(tf.num)), tf.num])
        sos, stable = _sections(num[None], tf.den[None], dt)
        assert stable[0]
        ours = _filter_batch(sos, x)[0]
        a, b, c, d, _ = cont2discrete(tf2ss(tf.num, tf.den), dt, method="bilinear")
        state, reference = np.zeros(a.shape[0]), np.empty(len(x))
        for k, value in enumerate(x):
            reference[k] = (c @ state)[0] + d[0, 0] * value
            state = a @ state + b[:, 0] * value
        assert np.abs(ours - reference).max() < 1e-9 * max(np.abs(reference).max(), 1.0)


def test_filter_file_round_trip(filters, tmp_path):
    path = tmp_path / "f.toml"
    changed = filters.with_genes(np.full(filters.genes, 0.9))
    path.write_text(changed.to_toml("test"))
    loaded = load_filter_set(path)
    for (_, _, _, a), (_, _, _, b) in zip(changed.cells(), loaded.cells(), strict=True):
        # The file keeps the transfer function; the loader makes its denominator monic.
        assert np.allclose(a.num / a.den[0], b.num, rtol=1e-14)
        assert np.allclose(a.den / a.den[0], b.den, rtol=1e-14)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("format = 1", "format = 7"), "format"),
    (lambda t: t.replace('channel = "heave"', 'channel = "warp"'), "unknown channel"),
    (lambda t: t.replace("den = [1.0,", 'den = ["x",', 1), "finite numbers"),
    (lambda t: t.replace("den = [1.0,", "den = [-1.0,", 1), "unstable"),
    (lambda t: t[: t.rindex("[[filter]]")], "missing the filter"),
])
def test_malformed_filter_files_are_refused(filters, tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(edit(filters.to_toml()))
    with pytest.raises(CueingConfigError, match=message):
        load_filter_set(path)


def _heave(edit):
    """Applies ``edit`` to the text of the heave filter only."""
    def apply(text):
        start = text.index('channel = "heave"')
        end = text.index("[[filter]]", start)
        return text[:start] + edit(text[start:end]) + text[end:]
    return apply


def _replace_list(part, values):
    def edit(block):
        lines = [f"{part} = [{values}]" if line.startswith(f"{part} = [") else line
                 for line in block.splitlines()]
        return "\n".join(lines) + "\n"
    return _heave(edit)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("[[filter]]", "filter = [1, 2]\n[[filter]]", 1)
     .split("[[filter]]")[0], "filter: expected an array of tables"),
    (lambda t: t + t[t.rindex("[[filter]]"):], "a second filter yaw r -> yaw_rate"),
    (lambda t: t.replace('input = "az"', 'input = "az"\ngain = 2'), "gain: unknown key"),
    (lambda t: t.replace("format = 1", "format = 1\nformta = 1"), "formta: unknown key"),
    # Finite in the file, not once the denominator is made monic.
    (_replace_list("den", "1e-300, 1e10, 1.0, 1.0, 1.0, 1.0"),
     "not finite once the denominator is made monic"),
    # Finite and stable, but too extreme to discretise.
    (_replace_list("num", "-1.6e307, 20.7, 4.1, 0.0, 0.0, 0.0"), "not finite once discretised"),
    # Stable, but heave position integrates: no steady state (the DC gain is singular).
    (_replace_list("num", "-1.6, 20.7, 4.1, 1.0, 1.0, 1.0"), "does not return to neutral"),
])
def test_filter_files_that_cannot_run_are_refused(filters, tmp_path, edit, message):
    """Malformed, duplicated, misspelt and unrunnable filter files: CueingConfigError."""
    path = tmp_path / "bad.toml"
    path.write_text(edit(filters.to_toml()))
    with pytest.raises(CueingConfigError, match=message):
        load_tuned_filters(path)


def test_a_filter_file_that_is_not_utf8_is_refused(filters, tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(filters.to_toml("r\u00e9gl\u00e9").encode("latin-1"))
    with pytest.raises(CueingConfigError, match="latin1.toml:1: not UTF-8 text"):
        load_filter_set(path)

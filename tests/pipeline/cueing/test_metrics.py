"""Fidelity metrics on signals whose answers are known."""

import numpy as np
import pytest

from pipeline.cueing.metrics import channel_metrics

DT = 1 / 60
T = np.arange(0, 60, DT)


def test_identical_signals():
    x = np.sin(0.7 * T)
    m = channel_metrics(x, x, x, x, 0.5, DT)
    assert m.rms_error == 0 and m.perceived_rms_error == 0
    assert m.correlation == pytest.approx(1.0) and m.delay_s == 0.0
    assert m.false_cue_s == m.missing_cue_s == m.reversed_cue_s == 0.0
    assert m.false_cues == m.missing_cues == m.reversals == 0


def test_delay_is_estimated():
    x = np.sin(0.7 * T) + 0.3 * np.sin(2.3 * T)
    lagged = np.concatenate([np.zeros(30), x[:-30]])
    assert channel_metrics(x, lagged, x, lagged, 0.5, DT).delay_s == pytest.approx(0.5)


def test_false_missing_and_reversed_cues():
    ref = np.where(T < 10, 1.0, 0.0)  # above a 0.5 threshold for the first 10 s
    sim = np.where(T < 10, -1.0, 0.0) + np.where((T >= 20) & (T < 23), 1.0, 0.0)
    m = channel_metrics(ref, sim, ref, sim, 0.5, DT)
    assert m.reversed_cue_s == pytest.approx(10.0, abs=DT)
    assert m.false_cue_s == pytest.approx(3.0, abs=DT)
    assert m.missing_cue_s == 0.0
    assert (m.reversals, m.false_cues, m.missing_cues) == (1, 1, 0)
    m = channel_metrics(ref, np.zeros_like(ref), ref, np.zeros_like(ref), 0.5, DT)
    assert m.missing_cue_s == pytest.approx(10.0, abs=DT) and m.missing_cues == 1
    assert m.rms_error_normalised == pytest.approx(1.0)


def test_each_run_of_frames_is_one_episode_from_the_first_frame_to_the_last():
    """Three false cues (one at the very start, one a single frame, one to the very end) and
    two missed ones: counted as episodes, timed frame by frame."""
    ref = np.zeros_like(T)
    sim = np.zeros_like(T)
    sim[:5] = 1.0
    sim[100] = -1.0
    sim[-7:] = 1.0
    ref[200:260] = 1.0
    ref[300:301] = -1.0
    m = channel_metrics(ref, sim, ref, sim, 0.5, DT)
    assert (m.false_cues, m.missing_cues, m.reversals) == (3, 2, 0)
    assert m.false_cue_s == pytest.approx(13 * DT) and m.missing_cue_s == pytest.approx(61 * DT)
    sim[200:260:2] = -1.0  # every other frame reversed: 30 episodes
    m = channel_metrics(ref, sim, ref, sim, 0.5, DT)
    assert m.reversals == 30 and m.missing_cues == 31


def test_the_metrics_of_a_series_are_typed_and_their_json_is_plain():
    """evaluate returns typed values; to_json is the same numbers as plain lists and dicts in
    the documented order, with the per-channel and workspace figures under their names."""
    import json

    from aircraft.mock_model import MotionScript
    from pipeline.cueing.config import load_config
    from pipeline.cueing.metrics import ChannelMetrics, CueMetrics, WorkspaceUse, evaluate
    from pipeline.cueing.washouts.registry import make_stage
    from tests.pipeline.cueing.test_stage import _manoeuvres, _samples

    config = load_config()
    series = make_stage("optimal", config).run(_samples(MotionScript(_manoeuvres), 5))
    metrics = evaluate(series, config.vestibular.thresholds, config.budget,
                       config.tilt_rate_limit, 1 / 60)
    assert isinstance(metrics, CueMetrics) and isinstance(metrics.workspace, WorkspaceUse)
    assert all(isinstance(c, ChannelMetrics) for c in metrics.channels.values())
    plain = metrics.to_json()
    assert list(plain) == ["frames", "duration_s", "channels", "total_perceived_rms_error",
                           "workspace", "held_frames", "events"]
    assert json.loads(json.dumps(plain)) == plain
    assert plain["workspace"]["peak_displacement_m"] == list(metrics.workspace.peak_displacement_m)
    assert plain["channels"]["roll"]["delay_s"] == metrics.channels["roll"].delay_s
    assert plain["frames"] == len(series) == 301

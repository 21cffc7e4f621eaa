"""The run summary: typed, its failures named from its own counts, its JSON plain."""

import json

from pipeline.chain.delivered import DeliveredChannel, DeliveredMotion
from pipeline.chain.run_summary import (
    BridgeSummary,
    ChannelFidelity,
    ControllerSummary,
    Cost,
    LimitApproach,
    RunSummary,
)
from pipeline.cueing.metrics import WorkspaceUse


def _summary(faults=0, refused=0, inside=0, unreadable=0):
    workspace = WorkspaceUse((0.1, 0.0, 0.0), (0.05, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                             (0.5, 0.4, 0.3), (0.26, 0.26, 0.35), True, 0.01, 0.05, 0.0)
    return RunSummary(
        "lrop-08r-circuit", "optimal", 1, 10, 0.15, False,
        {"x": ChannelFidelity(0.9, 0.1, 2, 0.5, 1, 0.25, 0, 0.0)}, 1.2,
        DeliveredMotion({"x": DeliveredChannel(0.99, 0.9, 0.2, 0.01, 1, 2, 0, 0.1, 0.0)}, 0.02, 0.001,
                        1.1),
        workspace,
        LimitApproach(5, 0.127), 0.269, inside,
        0, ControllerSummary(faults, "", 0, 40, unreadable),
        BridgeSummary(0, 0, 0, 0, refused, 0, 0, 0, "", 12.0),
        {"robot": Cost.of([1e-4, 2e-4]), "whole_frame": Cost.of([3e-4])}, 0)


def test_a_clean_run_has_no_failures_and_each_count_names_one():
    assert _summary().failures == []
    assert _summary(faults=2, refused=1, inside=3, unreadable=4).failures == [
        "2 controller faults", "3 setpoints inside the collision margin",
        "1 joint commands refused by the bridge",
        "4 controller state messages that could not be read"]


def test_the_json_is_plain_data_in_field_order():
    plain = _summary().to_json()
    assert list(plain)[:6] == ["scenario", "algorithm", "run_id", "frames", "duration_s", "realtime"]
    assert json.loads(json.dumps(plain)) == plain
    assert plain["workspace"]["peak_displacement_m"] == [0.1, 0.0, 0.0]
    assert plain["stage_latency"]["robot"] == {"p50_us": 150.0, "p99_us": 199.0, "max_us": 200.0}
    assert plain["closest_to_a_limit"] == {"axis": 5, "fraction_of_range": 0.127}
    assert plain["delivered"]["channels"]["x"]["correlation_with_cue"] == 0.99
    assert plain["delivered"]["largest_position_deviation_m"] == 0.001
    assert plain["fidelity"]["x"] == {
        "perceived_correlation": 0.9, "perceived_rms_error": 0.1, "false_cues": 2,
        "false_cue_s": 0.5, "missing_cues": 1, "missing_cue_s": 0.25, "reversals": 0,
        "reversed_cue_s": 0.0}

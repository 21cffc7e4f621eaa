"""The run summary: typed, its failures named from its own counts, its JSON plain."""

import json

import numpy as np
import pytest

from pipeline.cueing.metrics import WorkspaceUse
from pipeline.run.delivered import DeliveredChannel, DeliveredMotion
from pipeline.run.following import Following, Lapse
from pipeline.run.summary import (
    BridgeSummary,
    ChannelFidelity,
    ControllerSummary,
    Cost,
    LimitApproach,
    RunSummary,
)


def _delivered(correlation: float) -> DeliveredMotion:
    return DeliveredMotion({"x": DeliveredChannel(correlation, 0.9, 0.2, 0.01, 1, 2, 0, 0.1, 0.0)},
                           0.02, 0.001, 1.1)


def _summary(faults=0, refused=0, inside=0, unreadable=0, stopped="", lapses=(), watchdog=0,
             foreign=0):
    workspace = WorkspaceUse((0.1, 0.0, 0.0), (0.05, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                             (0.5, 0.4, 0.3), (0.26, 0.26, 0.35), True, 0.01, 0.05, 0.0)
    return RunSummary(
        "lrop-08r-circuit", "optimal", 1, 10, 0.15, False,
        {"x": ChannelFidelity(0.9, 0.1, 2, 0.5, 1, 0.25, 0, 0.0)}, 1.2,
        _delivered(0.97), _delivered(0.99), Following(0.016, 0.05, 1e-3, tuple(lapses), 0.15),
        workspace,
        LimitApproach(5, 0.127), 0.269, inside,
        0, ControllerSummary(faults, "", 0, 40, unreadable, stopped),
        BridgeSummary(0, 0, watchdog, 1, refused, 0, 0, foreign, 0, "", 12.0),
        {"robot": Cost.of([1e-4, 2e-4]), "whole_frame": Cost.of([3e-4])}, 0)


def test_a_clean_run_has_no_failures_and_each_count_names_one():
    assert _summary().failures == [] and _summary().failure == ""
    assert _summary(faults=2, refused=1, inside=3, unreadable=4).failures == [
        "2 controller faults", "3 setpoints inside the collision margin",
        "1 joint commands refused by the bridge",
        "4 controller state messages that could not be read"]


def test_a_robot_that_stopped_following_or_a_stopped_controller_fails_the_run():
    """Named first, before the counts; commands from a second source fail it too, a watchdog
    stop alone does not (where it cost the robot its commands, it stopped following)."""
    lapse = Lapse(0.05, 0.1, 0.2)
    summary = _summary(refused=1, stopped="the controller stopped playing the commands: x",
                       lapses=[lapse], foreign=5)
    assert summary.failures == [
        "the controller stopped playing the commands: x",
        "the robot stopped following its commands for longer than the 50 ms lead 1 time(s), "
        "0.10 s in all, the first at t=0.05 s",
        "1 joint commands refused by the bridge",
        "5 joint commands from a second source refused by the bridge"]
    assert summary.failure == "; ".join(summary.failures)
    assert _summary(watchdog=2).failures == []


def test_the_json_is_plain_data_in_field_order():
    plain = _summary().to_json()
    assert list(plain)[:6] == ["scenario", "algorithm", "run_id", "frames", "duration_s", "realtime"]
    assert json.loads(json.dumps(plain)) == plain
    assert plain["workspace"]["peak_displacement_m"] == [0.1, 0.0, 0.0]
    assert plain["stage_latency"]["robot"] == {"p50_us": 150.0, "p99_us": 199.0, "max_us": 200.0}
    assert plain["closest_to_a_limit"] == {"axis": 5, "fraction_of_range": 0.127,
                                           "range_use": []}
    assert plain["delivered"]["channels"]["x"]["correlation_with_cue"] == 0.97
    assert plain["setpoints"]["channels"]["x"]["correlation_with_cue"] == 0.99
    assert plain["delivered"]["largest_position_deviation_m"] == 0.001
    assert plain["following"] == {"offset_s": 0.016, "lead_s": 0.05, "tolerance": 1e-3,
                                  "lapses": [], "end_s": 0.15}
    assert plain["bridge"]["commands_foreign"] == 0 and plain["bridge"]["events"] == []
    assert plain["fidelity"]["x"] == {
        "perceived_correlation": 0.9, "perceived_rms_error": 0.1, "false_cues": 2,
        "false_cue_s": 0.5, "missing_cues": 1, "missing_cue_s": 0.25, "reversals": 0,
        "reversed_cue_s": 0.0}


def test_each_axis_reports_its_peak_use_of_its_range():
    """An axis's peak excursion from neutral is read against the limit on its own side:
    the track 0.3 m above a neutral 0.5 m below a limit is 60 % used, joint 2 a quarter of
    the way down to its lower limit 25 %; axes at neutral use none."""
    from pipeline.run.analysis import range_use
    from robot.cell import load_cell

    cell = load_cell()
    positions = np.tile(cell.neutral, (3, 1))
    positions[1, 0] = cell.neutral[0] + 0.6 * (cell.upper[0] - cell.neutral[0])
    positions[2, 2] = cell.neutral[2] - 0.25 * (cell.neutral[2] - cell.lower[2])
    use = range_use(positions, cell)
    assert use == pytest.approx((0.6, 0.0, 0.25, 0.0, 0.0, 0.0, 0.0))
    assert LimitApproach(0, 0.2, use).describe_use().startswith("track 60 %, q1 0 %, q2 25 %")

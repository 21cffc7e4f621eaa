"""The cueing algorithms by name, and the stage built from a configuration."""

from __future__ import annotations

from pipeline.classical import ClassicalWashout
from pipeline.cueing_config import CueingConfig
from pipeline.cueing_stage import CueingStage
from pipeline.filter_set import FilterSet
from pipeline.optimal import OptimalWashout
from pipeline.tuned import TunedWashout
from pipeline.washout import Washout

ALGORITHMS = ("classical", "optimal", "ga")


def make_washout(algo: str, config: CueingConfig, filters: FilterSet | None = None) -> Washout:
    """The washout named ``algo`` with the parameters of ``config``; "ga" runs the filter
    set ``filters`` (from a filter file written by ``robocue tune``), or without one the LQR
    design's own transfer functions (an untuned start)."""
    if algo == "classical":
        return ClassicalWashout(config.classical)
    if algo == "optimal":
        return OptimalWashout(config.optimal)
    if algo == "ga":
        if filters is None:
            filters = FilterSet.from_optimal(OptimalWashout(config.optimal))
        return TunedWashout(filters)
    raise ValueError(f"unknown cueing algorithm '{algo}' (known: {', '.join(ALGORITHMS)})")


def make_stage(algo: str, config: CueingConfig, dt: float = 1 / 60,
               filters: FilterSet | None = None) -> CueingStage:
    """A cueing stage for ``algo`` configured by ``config``; dt the frame period [s]."""
    return CueingStage(make_washout(algo, config, filters), config.scaling, dt,
                       tilt_rate_limit=config.tilt_rate_limit, vestibular=config.vestibular,
                       hold_s=config.hold_s, recover_frames=config.recover_frames,
                       spike_threshold=config.spike_threshold)

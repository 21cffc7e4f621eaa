"""The cueing algorithms by name, and the stage built from a configuration."""

from __future__ import annotations

from pipeline.classical import ClassicalWashout
from pipeline.cueing_config import CueingConfig
from pipeline.cueing_stage import CueingStage
from pipeline.optimal import OptimalWashout
from pipeline.washout import Washout

ALGORITHMS = ("classical", "optimal")


def make_washout(algo: str, config: CueingConfig) -> Washout:
    """The washout named ``algo`` with the parameters of ``config``."""
    if algo == "classical":
        return ClassicalWashout(config.classical)
    if algo == "optimal":
        return OptimalWashout(config.optimal)
    raise ValueError(f"unknown cueing algorithm '{algo}' (known: {', '.join(ALGORITHMS)})")


def make_stage(algo: str, config: CueingConfig, dt: float = 1 / 60) -> CueingStage:
    """A cueing stage for ``algo`` configured by ``config``; dt the frame period [s]."""
    return CueingStage(make_washout(algo, config), config.scaling, dt,
                       tilt_rate_limit=config.tilt_rate_limit, vestibular=config.vestibular,
                       hold_s=config.hold_s, recover_frames=config.recover_frames,
                       spike_threshold=config.spike_threshold)

"""The washout algorithms by name (the registry the command line reads its choices from),
and the cueing stage built from a configuration. A new algorithm is one module in this
package and one entry in :data:`REGISTRY`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from aircraft.flight_model import FRAME_DT

if TYPE_CHECKING:  # the algorithms are imported when built: the names are light to read
    from pipeline.cueing.config import CueingConfig
    from pipeline.cueing.stage import CueingStage
    from pipeline.cueing.washouts.base import Washout
    from pipeline.cueing.washouts.filter_set import FilterSet


@dataclass(frozen=True)
class Algorithm:
    """One washout algorithm: its name, one line for a person, whether it runs a filter
    file written by ``robocue tune`` (``--filter``), and how it is built from a cueing
    configuration and that filter set."""

    name: str
    summary: str
    needs_filter: bool
    build: Callable[[CueingConfig, FilterSet | None], Washout]


def _classical(config: CueingConfig, _filters: FilterSet | None) -> Washout:
    from pipeline.cueing.washouts.classical import ClassicalWashout

    return ClassicalWashout(config.classical)


def _optimal(config: CueingConfig, _filters: FilterSet | None) -> Washout:
    from pipeline.cueing.washouts.optimal import OptimalWashout

    return OptimalWashout(config.optimal)


def _ga(config: CueingConfig, filters: FilterSet | None) -> Washout:
    from pipeline.cueing.washouts.filter_set import FilterSet
    from pipeline.cueing.washouts.ga import TunedWashout
    from pipeline.cueing.washouts.optimal import OptimalWashout

    # Without a filter set: the LQR design's own transfer functions (the GA's untuned start).
    return TunedWashout(filters if filters is not None
                        else FilterSet.from_optimal(OptimalWashout(config.optimal)))


REGISTRY: dict[str, Algorithm] = {a.name: a for a in (
    Algorithm("classical", "the classical washout (high-pass filters, tilt coordination)", False,
              _classical),
    Algorithm("optimal", "the LQR optimal washout with the vestibular model (the default)", False,
              _optimal),
    Algorithm("ga", "the optimal washout tuned by the genetic algorithm (needs --filter)", True, _ga),
)}

ALGORITHMS = tuple(REGISTRY)
"""The algorithms' names, in the order the command line offers them."""


def make_washout(algo: str, config: CueingConfig, filters: FilterSet | None = None) -> Washout:
    """The washout named ``algo`` with the parameters of ``config``; "ga" runs the filter
    set ``filters`` (from a filter file written by ``robocue tune``), or without one the LQR
    design's own transfer functions (an untuned start)."""
    if algo not in REGISTRY:
        raise ValueError(f"unknown cueing algorithm '{algo}' (known: {', '.join(ALGORITHMS)})")
    return REGISTRY[algo].build(config, filters)


def make_stage(algo: str, config: CueingConfig, dt: float = FRAME_DT,
               filters: FilterSet | None = None) -> CueingStage:
    """A cueing stage for ``algo`` configured by ``config``; dt the frame period [s]."""
    from pipeline.cueing.stage import CueingStage

    return CueingStage(make_washout(algo, config, filters), config.scaling, dt,
                       tilt_rate_limit=config.tilt_rate_limit,
                       tilt_acceleration_limit=config.tilt_acceleration_limit,
                       vestibular=config.vestibular,
                       hold_s=config.hold_s, recover_frames=config.recover_frames,
                       spike_threshold=config.spike_threshold,
                       band_limit=config.band_limit)

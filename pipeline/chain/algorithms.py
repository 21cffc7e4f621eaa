"""Every cueing algorithm a command can choose: the washouts of the registry
(:mod:`pipeline.cueing.washouts.registry`) and the joint-space MPC, which needs the robot's
model and so lives in the chain; one factory for their stages."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pipeline.cueing.washouts.registry import ALGORITHMS as WASHOUTS
from pipeline.cueing.washouts.registry import REGISTRY, make_stage

if TYPE_CHECKING:
    from aircraft.sample import AircraftSample
    from pipeline.cueing.config import CueingConfig
    from pipeline.cueing.stage import CueingStage
    from pipeline.cueing.washouts.filter_set import FilterSet
    from pipeline.mpc.stage import MpcCueingStage
    from robot.model.kinematics import RobotModel

MPC = "mpc"
ALGORITHMS = (*WASHOUTS, MPC)
"""The algorithms' names, in the order the command line offers them."""

FUTURE = "+future"
"""The suffix of a label that names the MPC run on the flight's known future."""

LABELS = (*ALGORITHMS, MPC + FUTURE)
"""Every label a comparison or an evaluation can run, what ``run --compare`` runs (ga: with
the filter file given, else the untuned LQR design): the algorithms and ``mpc+future``."""


def label(algo: str, known_future: bool = False) -> str:
    """How records and comparisons name ``algo`` (run on the known future when asked)."""
    return algo + FUTURE if known_future else algo


def parse_label(text: str) -> tuple[str, bool]:
    """The algorithm a label names and whether it runs on the known future; ValueError for
    a label of none of :data:`LABELS`."""
    if text not in LABELS:
        raise ValueError(f"unknown algorithm '{text}' (choose from {', '.join(LABELS)})")
    return text.removesuffix(FUTURE), text.endswith(FUTURE)

SUMMARIES = {**{a.name: a.summary for a in REGISTRY.values()},
             MPC: "model predictive cueing in the robot's joint space (limits inside the "
                  "optimisation)"}


def describe(algo: str) -> str:
    """How a report names ``algo``: "optimal washout", "mpc cueing"."""
    return f"{algo} cueing" if algo == MPC else f"{algo} washout"


def needs_filter(algo: str) -> bool:
    """Whether ``algo`` runs a filter file written by ``robocue tune``."""
    return algo in REGISTRY and REGISTRY[algo].needs_filter


def make_cueing(algo: str, config: CueingConfig, model: RobotModel | None = None, *,
                filters: FilterSet | None = None, realtime: bool = False,
                future: list[AircraftSample] | None = None) -> CueingStage | MpcCueingStage:
    """The cueing stage of ``algo``: a washout's (``filters`` for "ga"), or the MPC's for the
    robot of ``model`` (its deadline applied when ``realtime``; ``future``, the samples of
    the whole flight, given to it as the known future). Only the MPC uses the model."""
    if algo != MPC:
        if future is not None:
            raise ValueError(f"the known future is an option of --algo {MPC} only")
        return make_stage(algo, config, filters=filters)
    from pipeline.mpc.stage import KnownFuture, MpcCueingStage

    if model is None:
        raise ValueError(f"--algo {MPC} needs the robot's model")
    return MpcCueingStage(model, config, realtime=realtime,
                          future=None if future is None else KnownFuture(future, config))

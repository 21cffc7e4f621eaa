"""The cueing configuration: one TOML file, loaded into typed parameters and validated.

The defaults ship as ``pipeline/data/cueing.toml``. A user file passed with ``--cueing``
overrides any subset of its keys; the merged result is validated, with errors naming the file,
the key and the line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from aircraft.motion_axes import MOTION_AXES
from aircraft.toml_table import Table, load_layered
from pipeline.cueing.metrics import WorkspaceBudget
from pipeline.cueing.mpc_params import SOLVER_NAMES, MpcParams
from pipeline.cueing.scaling import AxisScaling, PolynomialScaling
from pipeline.cueing.vestibular import CanalParams, OtolithParams, VestibularParams
from pipeline.cueing.washouts.base import CHANNELS
from pipeline.cueing.washouts.classical import ClassicalParams
from pipeline.cueing.washouts.optimal import ChannelWeights, OptimalParams
from pipeline.errors import CueingConfigError

DEFAULT_FILE = Path(str(resources.files("pipeline") / "data" / "cueing.toml"))


@dataclass(frozen=True)
class CueingConfig:
    """Everything the cueing stage and its metrics need. tilt_rate_limit in [rad/s],
    tilt_acceleration_limit in [rad/s²], band_limit [rad/s] or None."""

    scaling: AxisScaling
    hold_s: float
    recover_frames: int
    spike_threshold: float | None
    band_limit: float | None
    tilt_rate_limit: float
    tilt_acceleration_limit: float
    vestibular: VestibularParams
    classical: ClassicalParams
    optimal: OptimalParams
    budget: WorkspaceBudget
    mpc: MpcParams


def _mpc(t: Table) -> MpcParams:
    solver = t.string("solver", SOLVER_NAMES)
    identify = tuple(t.numbers("identify_s", 6, 0, 30))
    if any(0 < w < 1 for w in identify):
        raise t.error("identify_s", "a window is 0 (off) or 1 s and longer (a model needs "
                      "several samples of changes behind it)")
    params = MpcParams(sensed=tuple(t.numbers("sensed", 6, 0, 1e6)),
                       neutral=t.number("neutral", 0, 1e6),
                       neutral_band=t.number("neutral_band", 0, 1), velocity=t.number("velocity", 0, 1e6),
                       acceleration=t.number("acceleration", 1e-9, 1e6),
                       reference_decay_s=tuple(t.numbers("reference_decay_s", 6, 0.01, 1e6)),
                       trend_s=tuple(t.numbers("trend_s", 6, 0, 100)),
                       identify_s=identify,
                       confidence_s=t.number("confidence_s", 0.01, 1e6),
                       terminal=t.number("terminal", 0, 1e6),
                       solver=solver,
                       deadline_s=t.number("deadline_ms", 0.1, 1000) / 1000)
    t.finish()
    return params


def _scaling(t: Table) -> AxisScaling:
    axes = []
    for name in MOTION_AXES:
        a = t.table(name)
        numbers = (a.number("x_amax", 1e-6, 1e3), a.number("x_zmax", 1e-6, 1e3),
                   a.number("s0", 0, 100), a.number("s1", 0, 100))
        try:
            axes.append(PolynomialScaling(*numbers))
        except CueingConfigError as exc:  # the curve itself: named at its slope s0
            raise a.error("s0", str(exc)) from None
        a.finish()
    t.finish()
    return AxisScaling(tuple(axes))


def _vestibular(t: Table) -> VestibularParams:
    o = t.table("otolith")
    o_thr = o.numbers("thresholds", 3, 1e-6, 100)
    otoliths = tuple(OtolithParams(o.number("gain", 1e-6, 100), o.number("tau_1", 1e-4, 1e3),
                                   o.number("tau_2", 1e-4, 1e3), o.number("tau_l", 1e-4, 1e3), thr)
                     for thr in o_thr)
    o.finish()
    c = t.table("canal")
    gains = c.numbers("gains", 3, 1e-6, 1e3)
    c_thr = c.numbers("thresholds", 3, 1e-6, 100)
    canals = tuple(CanalParams(g, c.number("tau_a", 1e-3, 1e4), c.number("tau_1", 1e-4, 1e3),
                               c.number("tau_2", 1e-5, 1e3), c.number("tau_l", 1e-5, 1e3), thr)
                   for g, thr in zip(gains, c_thr, strict=True))
    c.finish()
    t.finish()
    return VestibularParams(otoliths, canals)


def _classical(t: Table) -> ClassicalParams:
    def triple(key, lo, hi):
        return t.numbers(key, 3, lo, hi)

    params = ClassicalParams(
        translational_gain=triple("translational_gain", 0, 10),
        translational_wn=triple("translational_wn", 1e-3, 100),
        translational_zeta=triple("translational_zeta", 0.05, 10),
        translational_wb=triple("translational_wb", 0, 100),
        rotational_gain=triple("rotational_gain", 0, 10),
        rotational_wn=triple("rotational_wn", 1e-3, 100),
        rotational_zeta=triple("rotational_zeta", 0.05, 10),
        tilt_wn=t.number("tilt_wn", 1e-3, 100),
        tilt_zeta=t.number("tilt_zeta", 0.05, 10),
    )
    t.finish()
    return params


_SIZES = {"surge-pitch": (2, 4, 2), "sway-roll": (2, 4, 2), "heave": (1, 3, 1), "yaw": (1, 2, 1)}


def _optimal(t: Table, vestibular: VestibularParams) -> OptimalParams:
    weights = {}
    for channel in CHANNELS:
        c = t.table(channel)
        nq, nd, nr = _SIZES[channel]
        weights[channel] = ChannelWeights(
            q=c.numbers("q", nq, 0, 1e9), r_d=c.numbers("r_d", nd, 0, 1e9),
            r=c.numbers("r", nr, 1e-9, 1e9), gamma=c.number("gamma", 1e-4, 1e3),
            rotation_q_scale=c.number("rotation_q_scale", 1e-6, 1e6, default=1.0))
        c.finish()
    t.finish()
    return OptimalParams(weights=weights, vestibular=vestibular)


def load_config(path: Path | None = None) -> CueingConfig:
    """The defaults, overridden by the file at ``path`` when given."""
    root = load_layered(DEFAULT_FILE, path, CueingConfigError)
    scaling = _scaling(root.table("scaling"))
    cond = root.table("conditioning")
    hold_s = cond.number("hold_s", 0, 60)
    recover = cond.integer("recover_frames", 1, 6000)
    spike = cond.number("spike_threshold", 0.1, 1000) if cond.boolean("spike_filter") else None
    cond.number("spike_threshold", 0.1, 1000)
    band = cond.number("band_limit_rad_s", 1, 1000) if cond.boolean("band_limit") else None
    cond.number("band_limit_rad_s", 1, 1000)
    cond.finish()
    tilt = root.table("tilt")
    rate = math.radians(tilt.number("rate_limit_dps", 0.01, 90))
    tilt_acceleration = math.radians(tilt.number("acceleration_limit_dps2", 0.01, 1000))
    tilt.finish()
    vestibular = _vestibular(root.table("vestibular"))
    classical = _classical(root.table("classical"))
    optimal = _optimal(root.table("optimal"), vestibular)
    b = root.table("budget")
    budget = WorkspaceBudget(b.numbers("displacement_m", 3, 1e-3, 10),
                             tuple(math.radians(v) for v in b.numbers("rotation_deg", 3, 0.1, 180)))
    b.finish()
    mpc = _mpc(root.table("mpc"))
    root.finish()
    return CueingConfig(scaling, hold_s, recover, spike, band, rate, tilt_acceleration, vestibular,
                        classical, optimal, budget, mpc)

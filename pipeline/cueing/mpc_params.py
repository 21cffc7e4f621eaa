"""The parameters of joint-space motion cueing (``--algo mpc``): the weights of its cost, its
solver and its deadline, read from the ``[mpc]`` table of the cueing configuration (the
shipped values and their sources are in ``pipeline/data/cueing.toml``).

The cost per second of horizon is Σ sensed_i·(e_i / threshold_i)² over the six vestibular
channels (e_i the sensed error of channel i, threshold_i its perception threshold, so a unit
weight makes one threshold of error on any channel cost the same), plus neutral·|q − q₀|²
(beyond a band around neutral), velocity·|v|² and acceleration·|a|² over the seven axes
(track [m], joints [rad]), and a terminal cost.
"""

from __future__ import annotations

from dataclasses import dataclass

SOLVER_NAMES = ("daqp", "osqp", "proxqp", "clarabel")
"""The QP solvers the MPC can use (:mod:`pipeline.mpc.solvers`)."""


@dataclass(frozen=True, slots=True)
class MpcParams:
    """The ``[mpc]`` table (docs: the file reference).

    sensed: weights of the squared sensed error in threshold units per channel, in the order
    of :data:`pipeline.cueing.vestibular.AXES` [1/s]; neutral: of the squared distance from
    neutral [1/(m² s) or 1/(rad² s)] beyond a band around it, neutral_band: the share of the
    way from neutral to each working limit that the pull leaves free (0: none); velocity,
    acceleration: of the squared axis velocity and acceleration; reference_decay_s: per
    channel, the time constant with which the aircraft's current input is assumed to decay
    to rest over the horizon [s] (a large value holds it); trend_s: per channel, how long
    the input's present rate of change is carried forward [s] (0: not at all;
    :mod:`pipeline.mpc.prediction`); identify_s: per channel, the window over which a model
    of the input is identified and forecast instead [s] (0: not at all;
    :mod:`pipeline.mpc.identified`); confidence_s: the sensed error at a step starting t
    ahead is weighted by e^(−t/confidence_s), the prediction's falling confidence [s];
    terminal: the weight of the terminal cost, what the neutral, velocity and acceleration
    terms cost from the horizon's end on (0 leaves the end free inside its terminal set);
    solver: one of :data:`SOLVER_NAMES`; deadline_s: a solve that takes longer in a
    real-time run brakes instead [s] (None: no deadline)."""

    sensed: tuple[float, ...]
    neutral: float
    neutral_band: float
    velocity: float
    acceleration: float
    reference_decay_s: tuple[float, ...]
    trend_s: tuple[float, ...]
    identify_s: tuple[float, ...]
    confidence_s: float
    terminal: float
    solver: str
    deadline_s: float | None

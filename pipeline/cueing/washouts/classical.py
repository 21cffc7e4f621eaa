"""The classical washout filter (Reid & Nahon), the baseline, with TU Delft SIMONA parameters.

Translational, per axis: gain K, a second-order high-pass (ω_n, ζ) and a first-order high-pass
(ω_b), then double integration: p(s)/u(s) = K·s / ((s + ω_b)(s² + 2ζω_n s + ω_n²)). With
ω_b > 0 a sustained specific force leaves no displacement; the tilt renders it instead.
Rotational, per axis: gain K, a second-order high-pass, integration:
θ(s)/ω(s) = K·s / (s² + 2ζω_n s + ω_n²). Tilt coordination: the scaled surge and sway specific
force through a second-order low-pass, divided by g: pitch = +f_x/g, roll = -f_y/g.

SIMONA set (docs, cueing models: classical): gains 0.6 (f_x, f_y), 0.5 (f_z), 0.6 (p, q, r); translational
ω_n 0.8, 1.0, 1.0 rad/s; first-order 0.2 rad/s on z; rotational ω_n 1.0 (roll), 0.8 (pitch),
1.0 (yaw); tilt low-pass 2.0 rad/s; damping 1.0. The first-order high-pass on x and y
(0.3 rad/s) is chosen here so that the head returns to neutral after a step.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.signal import tf2ss

from aircraft.units import G0
from pipeline.cueing.lti import DiscreteLTI
from pipeline.cueing.washouts.base import INPUT_NAMES, OUTPUT_NAMES, Washout


@dataclass(frozen=True, slots=True)
class ClassicalParams:
    """Gains (dimensionless), natural frequencies [rad/s], damping ratios (dimensionless).
    Tuples are per axis: translational (x, y, z), rotational (roll, pitch, yaw)."""

    translational_gain: tuple[float, float, float] = (0.6, 0.6, 0.5)
    translational_wn: tuple[float, float, float] = (0.8, 1.0, 1.0)
    translational_zeta: tuple[float, float, float] = (1.0, 1.0, 1.0)
    translational_wb: tuple[float, float, float] = (0.3, 0.3, 0.2)
    rotational_gain: tuple[float, float, float] = (0.6, 0.6, 0.6)
    rotational_wn: tuple[float, float, float] = (1.0, 0.8, 1.0)
    rotational_zeta: tuple[float, float, float] = (1.0, 1.0, 1.0)
    tilt_wn: float = 2.0
    tilt_zeta: float = 1.0


def _with_derivatives(num, den) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of num/den with outputs y, ẏ, ÿ (relative degree at least 2 needed for ẏ
    to have no direct term; ÿ may have one)."""
    a, b, c, d = tf2ss(num, den)
    c1 = c @ a
    c2 = c1 @ a
    d2 = c1 @ b
    return a, b, np.vstack([c, c1, c2]), np.vstack([d, np.zeros((1, 1)), d2])


def _with_rate(num, den) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of num/den with outputs y and ẏ (relative degree at least 1)."""
    a, b, c, d = tf2ss(num, den)
    return a, b, np.vstack([c, c @ a]), np.vstack([d, c @ b])


class ClassicalWashout(Washout):
    """The classical washout with parameters ``params``."""

    name = "classical"

    def __init__(self, params: ClassicalParams = ClassicalParams()):
        self.params = params

    def continuous(self) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) with 6 inputs and the 17 outputs of :mod:`pipeline.cueing.washouts.base`:
        one named block per axis and per tilt target, joined by python-control's
        interconnection on the signals' names (an input feeds every block that names it)."""
        p = self.params
        blocks = []
        for k, axis in enumerate("xyz"):
            wn, zeta, wb, gain = (p.translational_wn[k], p.translational_zeta[k],
                                  p.translational_wb[k], p.translational_gain[k])
            den = np.polymul([1.0, wb], [1.0, 2 * zeta * wn, wn * wn])
            blocks.append(control.ss(*_with_derivatives([gain, 0.0], den), name=f"{axis}-axis",
                                     inputs=f"f_{axis}", outputs=[axis, f"v_{axis}", f"a_{axis}"]))
        for k, (axis, rate) in enumerate(zip(("roll", "pitch", "yaw"), "pqr", strict=True)):
            wn, zeta, gain = p.rotational_wn[k], p.rotational_zeta[k], p.rotational_gain[k]
            blocks.append(control.ss(*_with_rate([gain, 0.0], [1.0, 2 * zeta * wn, wn * wn]),
                                     name=f"{axis}-axis", inputs=rate,
                                     outputs=[axis, f"{axis}_rate"]))
        wn, zeta = p.tilt_wn, p.tilt_zeta
        # Tilt targets: roll from sway (-f_y / g), pitch from surge (+f_x / g). The scaled
        # specific force carries the translational gain, as in the translational channel.
        for tilt, source, sign, gain in (("roll_tilt", "f_y", -1.0, p.translational_gain[1]),
                                         ("pitch_tilt", "f_x", 1.0, p.translational_gain[0])):
            blocks.append(control.ss(*tf2ss([sign * gain * wn * wn / G0],
                                            [1.0, 2 * zeta * wn, wn * wn]),
                                     name=tilt, inputs=source, outputs=tilt))
        washout = control.interconnect(blocks, inplist=list(INPUT_NAMES),
                                       outlist=list(OUTPUT_NAMES))
        return washout.A, washout.B, washout.C, washout.D

    def system(self, dt: float) -> DiscreteLTI:
        return DiscreteLTI.from_continuous(*self.continuous(), dt, method="foh")

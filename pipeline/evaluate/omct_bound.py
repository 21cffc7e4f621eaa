"""The bound of the OMCT's direct tests: what the best steady sinusoidal motion of the
simulator pilot's head inside the workspace budget delivers, judged by the vestibular model.

At one frequency ω the aircraft input of a test is a sinusoid on one channel (a body rate
[rad/s] or a specific force [m/s²], :data:`pipeline.cueing.omct.AMPLITUDES`), everything else
level flight. The head moves sinusoidally at the same ω in six degrees of freedom, complex
amplitudes X = (x, y, z [m], φ, θ, ψ [rad]) about neutral. Assumptions (what the bound
leaves out):

- small angles: the head's body rates are jω·(φ, θ, ψ), and the gravity its tilt leaves in
  the specific force is g·θ along x and −g·φ along y (the cues' convention, f = (0, 0, −g)
  level); the specific force of translation is −ω²·(x, y, z);
- steady state: no start, no drift, zero mean; the budget bounds each amplitude (the cueing
  configuration's ``[budget]``: |x|, |y|, |z| within its displacements, |φ|, |θ|, |ψ| within its
  rotations), and nothing else: joint limits, the robot's speeds and accelerations, collisions
  and several axes sharing the envelope are left out, so the bound is optimistic;
- the cost is the MPC's: per vestibular channel the squared sensed error (the simulator
  pilot's sensation less the aircraft pilot's, each channel's transfer function at ω) over
  its threshold, weighted by ``[mpc] sensed``. False cues on the other channels count.

The bound's point of a test is the gain and phase of that motion's output (the test's own
channel) over the aircraft's input, and its remaining error |1 − H| (0: the aircraft's motion
itself; 1: no motion at all), the score the delivered OMCT is compared with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from aircraft.units import G0
from pipeline.cueing import omct
from pipeline.cueing.metrics import WorkspaceBudget
from pipeline.cueing.vestibular import VestibularParams

DOF = ("x", "y", "z", "roll", "pitch", "yaw")
"""The head's degrees of freedom, in the order of the amplitudes."""

_TIGHT = 1e-6
"""An amplitude this close (relative) to its budget is reported as binding."""


@dataclass(frozen=True, slots=True)
class BoundPoint:
    """The bound of one direct test at ``omega`` [rad/s]: gain, phase [deg] and remaining
    error |1 − H| of its output; ``motion``: the head motion's complex amplitudes per
    :data:`DOF` [m, rad] (the phasors U of Re(U·e^{jωt}), the input's being −j·A);
    ``binding``: the degrees of freedom at their budget; ``cost``: the
    weighted sensed error left (threshold units squared)."""

    test: str
    omega: float
    gain: float
    phase_deg: float
    remaining: float
    motion: tuple[complex, ...]
    binding: tuple[str, ...]
    cost: float

    @property
    def amplitudes(self) -> tuple[float, ...]:
        """The head motion's amplitude per :data:`DOF` [m, rad]."""
        return tuple(abs(x) for x in self.motion)


def _sensing(omega: float) -> np.ndarray:
    """The vestibular input (f less 1 g, body rates) per unit amplitude of each degree of
    freedom at ``omega``: a 6×6 complex matrix."""
    s = 1j * omega
    m = np.zeros((6, 6), complex)
    m[0, 0] = m[1, 1] = m[2, 2] = s * s
    m[0, 4] = G0
    m[1, 3] = -G0
    m[3, 3] = m[4, 4] = m[5, 5] = s
    return m


def _channels(vestibular: VestibularParams, omega: float) -> np.ndarray:
    """Each vestibular channel's transfer function at ``omega`` (sensed per input)."""
    s = 1j * omega
    values = []
    for k in range(6):
        num, den = vestibular.channel(k).transfer_function()
        values.append(np.polyval(num, s) / np.polyval(den, s))
    return np.array(values)


def omct_bound(test: str, omega: float, budget: WorkspaceBudget,
               vestibular: VestibularParams, sensed: tuple[float, ...]) -> BoundPoint:
    """The bound of direct test ``test`` (one of :data:`pipeline.cueing.omct.DIRECT`) at
    ``omega`` [rad/s] for the workspace ``budget``, the ``vestibular`` model and the
    channels' weights ``sensed`` (``[mpc] sensed``)."""
    if test not in omct.DIRECT:
        raise ValueError(f"no bound for {test!r}: only the direct tests {', '.join(omct.DIRECT)}")
    spec = omct.omct_test(test)
    # The input sinusoid A·sin(ωt) is Re(−jA·e^{jωt}); every phasor below is of that form.
    reference = np.zeros(6, complex)
    reference[spec.input] = -1j * spec.amplitude
    weighted = np.sqrt(np.asarray(sensed, float)) / vestibular.thresholds * _channels(
        vestibular, omega)  # each channel's sensed error per input error, over its threshold
    error = weighted[:, None] * _sensing(omega)
    # Real form: X = a + jb, z = (a, b); the weighted sensed error is E z − r.
    e = np.vstack((np.hstack((error.real, -error.imag)), np.hstack((error.imag, error.real))))
    target = weighted * reference
    r = np.concatenate((target.real, target.imag))
    limits = np.concatenate((budget.displacement, budget.rotation))
    # A whisper of amplitude cost picks one optimum where several motions sense alike.
    ridge = 1e-12 * np.trace(e.T @ e) / 12
    hessian = 2 * (e.T @ e + ridge * np.eye(12))
    gradient0 = -2 * e.T @ r

    def cost(z):
        return float(0.5 * z @ hessian @ z + gradient0 @ z + r @ r)

    def jac(z):
        return hessian @ z + gradient0

    free = np.linalg.solve(hessian, -gradient0)
    start = free
    amplitude = np.hypot(free[:6], free[6:])
    if (amplitude > limits).any():
        shrink = np.minimum(1.0, limits / np.maximum(amplitude, 1e-300))
        start = free * np.tile(shrink, 2)
        constraints = [{"type": "ineq",
                        "fun": lambda z, i=i: limits[i] ** 2 - z[i] ** 2 - z[i + 6] ** 2,
                        "jac": lambda z, i=i: -2 * _unit(i, z)} for i in range(6)]
        result = minimize(cost, start, jac=jac, constraints=constraints, method="SLSQP",
                          options={"ftol": 1e-14, "maxiter": 500})
        if not result.success:
            raise ArithmeticError(f"the OMCT bound of {test} at {omega:g} rad/s: {result.message}")
        z = result.x
    else:
        z = free
    x = z[:6] + 1j * z[6:]
    output = (_sensing(omega) @ x)[spec.input]  # the test's output is its input's channel
    h = output / reference[spec.input]
    amplitudes = np.abs(x)
    binding = tuple(DOF[i] for i in range(6) if amplitudes[i] >= limits[i] * (1 - _TIGHT))
    return BoundPoint(test, omega, float(abs(h)), float(np.degrees(np.angle(h))),
                      float(abs(1 - h)), tuple(complex(v) for v in x), binding,
                      max(cost(z) - float(ridge * z @ z), 0.0))


def _unit(i: int, z: np.ndarray) -> np.ndarray:
    grad = np.zeros_like(z)
    grad[i], grad[i + 6] = z[i], z[i + 6]
    return grad

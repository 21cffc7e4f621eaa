"""The objective the genetic algorithm minimises, evaluated for a whole population at once
(docs, cueing models: GA tuning, thesis eq. 5.47).

For each candidate filter set and each channel, the simulator inputs are the W_ij applied to
the conditioned, scaled aircraft input; the platform states follow by integration; the
simulator pilot's specific force includes gravity through the channel's angle (the LQR
design's model). Then, per channel:

- O_sener: k_f·∫(e_f/θ_f)² + k_ω·∫(e_ω/θ_ω)², e the aircraft pilot's sensed signal minus the
  simulator pilot's (vestibular model), θ the perception thresholds;
- O_cor: k_f,cor·|1 − ρ_f| + k_ω,cor·|1 − ρ_ω|, ρ the Pearson coefficient of the sensed signals;
- O_var: k_var·∫(ė/θ)², the variation of the sensation error;
- O_lim: k_x·∫(x/x_max)² + k_v·∫v² + k_a·∫a² + k_θ·∫(θ/θ_max)² + k_θ̇·∫θ̇², against the
  workspace budget.

Integrals by Simpson's rule, divided by the duration (so inputs of any length compare). A
candidate whose displacement or angle leaves the workspace budget (or, when tuning, whose
displacement reaches further than the starting filter's) scores INFEASIBLE plus
how far it leaves it (in units of the budget), so it ranks behind every candidate inside the
budget but the GA can still climb back into it (the LQR filter itself leaves the budget on
some inputs); a candidate with an unstable W_ij scores +inf.

Speed: every W_ij is discretised by the bilinear transform, a fixed linear map of its
coefficients (one matrix product for the whole population), and run as biquads; the
vestibular models, the same for every candidate, filter the whole population in one call;
the cascades and the tilt's rate limit run in compiled loops (:mod:`pipeline.tuning.kernels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import simpson
from scipy.signal import bilinear_zpk, lfilter, tf2zpk, zpk2sos

from aircraft.units import G0
from pipeline.cueing.metrics import WorkspaceBudget
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularParams
from pipeline.cueing.washouts.base import CHANNELS
from pipeline.cueing.washouts.filter_set import INPUTS, FilterSet
from pipeline.cueing.washouts.ga import INPUT_INDEX
from pipeline.tuning.kernels import rate_limit_batch, sos_batch


@dataclass(frozen=True, slots=True)
class ObjectiveWeights:
    sensation_force: float = 5.0
    sensation_rate: float = 5.0
    correlation_force: float = 1.0
    correlation_rate: float = 1.0
    variation: float = 0.01
    displacement: float = 1.0
    velocity: float = 0.1
    acceleration: float = 0.01
    angle: float = 1.0
    angular_rate: float = 0.1


INFEASIBLE = 1e6
"""Objectives from here up belong to candidates outside the workspace budget."""


def bilinear_matrix(order: int, dt: float) -> np.ndarray:
    """M such that the z-domain coefficients (descending) of a polynomial of degree ≤ order
    in s, after s = (2/dt)(z−1)/(z+1) and multiplying by (z+1)^order, are M @ c."""
    k = 2.0 / dt
    m = np.zeros((order + 1, order + 1))
    for index in range(order + 1):
        power = order - index  # c[index] multiplies s^power
        poly = np.array([k**power])
        for _ in range(power):
            poly = np.polymul(poly, [1.0, -1.0])
        for _ in range(order - power):
            poly = np.polymul(poly, [1.0, 1.0])
        m[:, index] = poly
    return m


def _discrete(num: np.ndarray, den: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear discretisation of a batch: num, den (P, order + 1), same order (low orders
    only: the vestibular models; the washout's W_ij go through :func:`_sections`)."""
    m = bilinear_matrix(num.shape[1] - 1, dt)
    b, a = num @ m.T, den @ m.T
    scale = a[:, :1]
    return b / scale, a / scale


def _roots(poly: np.ndarray) -> np.ndarray:
    """Row-wise roots of polynomials (descending coefficients, leading one non-zero) as
    companion-matrix eigenvalues: (P, degree) complex, one batched call."""
    n = poly.shape[1] - 1
    if n == 0:
        return np.zeros((poly.shape[0], 0), dtype=complex)
    companion = np.zeros((poly.shape[0], n, n))
    companion[:, 0, :] = -poly[:, 1:] / poly[:, :1]
    if n > 1:
        companion[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    with np.errstate(all="ignore"):
        return np.linalg.eigvals(companion)


def _quadratics(roots: np.ndarray, sections: int) -> tuple[np.ndarray, np.ndarray]:
    """Real quadratics (P, sections, 3) in s whose roots are ``roots`` (P, n): complex
    conjugates paired, then the real roots two by two; missing roots are padded as
    factors of 1. Also, per row, whether its roots paired up (the others take the slow
    path)."""
    count, n = roots.shape
    real = np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots))
    order = np.lexsort((roots.imag, roots.real, real), axis=-1)
    r = np.take_along_axis(roots, order, axis=-1)
    is_real = np.take_along_axis(real, order, axis=-1)
    if n % 2:
        r = np.concatenate([r, np.full((count, 1), np.nan + 0j)], axis=-1)
        is_real = np.concatenate([is_real, np.ones((count, 1), dtype=bool)], axis=-1)
    first, second = r[:, 0::2], r[:, 1::2]
    both_real = is_real[:, 0::2] & is_real[:, 1::2]
    conjugate = (~is_real[:, 0::2]) & (~is_real[:, 1::2]) & np.isclose(first, np.conj(second))
    paired = np.all(both_real | conjugate, axis=-1) & np.all(np.isfinite(first), axis=-1)
    single = np.isnan(second.real)
    quad = np.zeros((count, sections, 3))
    quad[..., 2] = 1.0  # padding: the factor 1
    k = first.shape[1]
    s1 = np.where(single, 0.0, -(first + np.nan_to_num(second)).real)
    s0 = np.where(single, -first.real, (first * np.nan_to_num(second)).real)
    quad[:, :k, 0] = np.where(single, 0.0, 1.0)
    quad[:, :k, 1] = np.where(single, 1.0, s1)
    quad[:, :k, 2] = s0
    return quad, paired


def _sections(num: np.ndarray, den: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Second-order sections (P, sections, 6) of the bilinear discretisations of num/den
    (P, order + 1 each, num padded to den's length), and whether each row's poles are all in
    the open left half-plane: the direct form of an order-9 washout filter is numerically
    useless, its cascade of biquads is not."""
    count = num.shape[0]
    lead = np.argmax(num != 0, axis=1)
    sections = (den.shape[1] - 1 + 1) // 2
    zeros_q = np.zeros((count, sections, 3))
    zeros_q[..., 2] = 1.0
    gain = np.zeros(count)
    ok = np.ones(count, dtype=bool)
    for start in np.unique(lead):
        rows = np.flatnonzero(lead == start)
        trimmed = num[rows, start:]
        q, paired = _quadratics(_roots(trimmed), sections)
        ok[rows] &= paired
        zeros_q[rows] = q
        gain[rows] = trimmed[:, 0] / den[rows, 0]
    poles = _roots(den)
    stable = np.all(poles.real < 0, axis=-1) & np.all(np.isfinite(poles), axis=-1)
    poles_q, paired = _quadratics(poles, sections)
    ok &= paired
    m = bilinear_matrix(2, dt)
    b = zeros_q @ m.T
    a = poles_q @ m.T
    b[:, 0, :] *= gain[:, None]
    sos = np.concatenate([b / a[..., :1], a / a[..., :1]], axis=-1)
    for row in np.flatnonzero(~ok):  # roots that do not pair up: scipy's own pairing
        sos[row] = 0.0
        sos[row, :, 0] = sos[row, :, 3] = 1.0
        if not stable[row]:
            continue  # scored +inf whatever it does
        z, p, k = tf2zpk(num[row], den[row])
        found = zpk2sos(*bilinear_zpk(z, p, k, 1.0 / dt))
        sos[row, :len(found)] = found
    return sos, stable


def _filter_batch(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Each candidate's cascade (sos[p]) on the same input x (N,): (P, N)."""
    return sos_batch(np.ascontiguousarray(sos), np.ascontiguousarray(x, dtype=float))


def _integral(x: np.ndarray, dt: float) -> np.ndarray:
    """Running integral along the last axis (trapezoidal), starting at zero."""
    out = np.zeros_like(x)
    out[..., 1:] = np.cumsum((x[..., 1:] + x[..., :-1]) * (dt / 2), axis=-1)
    return out


def _pearson(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise Pearson coefficient of a (P, N) against b (N,); 0 where either is constant."""
    a0 = a - a.mean(axis=-1, keepdims=True)
    b0 = b - b.mean()
    sa, sb = np.sqrt((a0 * a0).mean(axis=-1)), math.sqrt(float((b0 * b0).mean()))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (a0 * b0).mean(axis=-1) / (sa * sb)
    return np.where((sa > 1e-12) & (sb > 1e-12), rho, 0.0)


class PopulationObjective:
    """The objective of many candidate filter sets on one input.

    u: conditioned, scaled aircraft input (N, 6): ax, ay, az [m/s², less the 1 g of level
    flight], p, q, r [rad/s]; dt [s]. base: the filter set the genes multiply.
    """

    def __init__(self, base: FilterSet, u: np.ndarray, dt: float,
                 weights: ObjectiveWeights = ObjectiveWeights(),
                 budget: WorkspaceBudget | None = None,
                 vestibular: VestibularParams = DEFAULT_VESTIBULAR,
                 tilt_rate_limit: float = math.radians(3.0)):
        self.base = base
        self.dt = dt
        self.weights = weights
        self.budget = budget or WorkspaceBudget()
        self.vestibular = vestibular
        self.tilt_rate_limit = tilt_rate_limit
        self.displacement_cap = np.array(self.budget.displacement, dtype=float)
        """Per axis, the largest displacement [m] a feasible candidate may reach: the budget,
        or less (see :meth:`cap_displacement`)."""
        # Deviations from the first sample: every filter starts at rest (its steady state
        # for the starting input is the same for every candidate, a0′ = b0′ = 1).
        self.u = np.asarray(u, dtype=float) - np.asarray(u, dtype=float)[0]
        self.t = np.arange(len(self.u)) * dt
        self.duration = max(self.t[-1], dt)
        self._cells = base.cells()
        self._slots = base.gene_slots()
        self._padded = []
        for _, _, _, tf in self._cells:
            order = len(tf.den) - 1
            num = np.concatenate([np.zeros(order + 1 - len(tf.num)), tf.num])
            self._padded.append((num, tf.den.copy()))
        self._sensors = {axis: _discrete(*(np.atleast_2d(p) for p in
                                           self._sensor_tf(axis)), dt) for axis in range(6)}
        self._reference = {axis: lfilter(*(c[0] for c in self._sensors[axis]), self.u[:, axis])
                           for axis in range(6)}

    def _sensor_tf(self, axis: int) -> tuple[np.ndarray, np.ndarray]:
        num, den = self.vestibular.channel(axis).transfer_function()
        num = np.concatenate([np.zeros(len(den) - len(num)), num])
        return num, den

    @property
    def genes(self) -> int:
        return len(self._slots)

    def _integrate(self, x: np.ndarray) -> np.ndarray:
        return simpson(x, dx=self.dt, axis=-1) / self.duration

    def _sense(self, axis: int, x: np.ndarray) -> np.ndarray:
        b, a = self._sensors[axis]
        return lfilter(b[0], a[0], x, axis=-1)

    def coefficients(self, population: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per W_ij, the candidates' numerators and denominators (P, order + 1)."""
        population = np.atleast_2d(np.asarray(population, dtype=float))
        count = population.shape[0]
        nums = [np.tile(num, (count, 1)) for num, _ in self._padded]
        dens = [np.tile(den, (count, 1)) for _, den in self._padded]
        for gene, (cell, part, k) in enumerate(self._slots):
            polys = nums if part == "num" else dens
            length = len(self._cells[cell][3].num if part == "num" else self._cells[cell][3].den)
            polys[cell][:, polys[cell].shape[1] - length + k] *= population[:, gene]
        return nums, dens

    def evaluate(self, population: np.ndarray) -> np.ndarray:
        """Objective of each row of ``population`` (P, genes): (P,), +inf when infeasible."""
        nums, dens = self.coefficients(population)
        feasible = np.ones(nums[0].shape[0], dtype=bool)
        outputs: dict[tuple[str, int, int], np.ndarray] = {}
        for cell, (channel, i, j, _) in enumerate(self._cells):
            x = self.u[:, INPUT_INDEX[INPUTS[channel][j]]]
            sos, stable = _sections(nums[cell], dens[cell], self.dt)
            feasible &= stable
            outputs[(channel, i, j)] = _filter_batch(sos, x)
        return self.score(outputs, feasible, self._sense)

    def cap_displacement(self, margin: float = 0.01) -> None:
        """No feasible candidate may reach further on any axis than the starting filter set
        (all genes 1) does, less ``margin`` (so that a tuned filter's head displacement does
        not grow; the margin covers the difference of discretisations with the cueing
        stage). Axes the start does not use keep the budget."""
        self.evaluate(np.ones((1, self.genes)))
        start = self.last_peaks[:, 0]
        budget = np.array(self.budget.displacement, dtype=float)
        self.displacement_cap = np.where(start > 1e-6, np.minimum(budget, start * (1 - margin)),
                                         budget)

    def _tilt(self, target: np.ndarray) -> np.ndarray:
        """The tilt coordinator on a batch of tilt targets (P, N), from zero: its rate limit
        only (the stage's coordinator also limits the tilt's acceleration; the candidates
        the GA keeps are checked in the stage itself before they are accepted)."""
        return rate_limit_batch(np.ascontiguousarray(target), self.tilt_rate_limit * self.dt)

    def score(self, outputs: dict[tuple[str, int, int], np.ndarray], feasible: np.ndarray,
              sense) -> np.ndarray:
        """The objective from the simulator inputs of every candidate, ``outputs[(channel,
        row, column)]`` (P, N); ``sense(axis, signal)`` applies an axis's vestibular model."""
        w = self.weights
        budget = self.budget
        total = np.zeros(len(feasible))
        excess = np.zeros(len(feasible))  # how far outside the budget, in budget units
        self.last_peaks = np.zeros((3, len(feasible)))
        for channel in CHANNELS:
            if channel in ("surge-pitch", "sway-roll"):
                # The rotational column's rate is the attitude's; the specific-force
                # column's, integrated, is the tilt target, under the stage's rate limit.
                attitude_rate = outputs[(channel, 0, 0)]
                tilt = self._tilt(_integral(outputs[(channel, 0, 1)], self.dt))
                tilt_rate = np.diff(tilt, axis=-1, prepend=0.0) / self.dt
                rate = attitude_rate + tilt_rate
                angle = _integral(attitude_rate, self.dt) + tilt
                accel = outputs[(channel, 1, 0)] + outputs[(channel, 1, 1)]
                rot_axis, tr_axis, sign = (4, 0, 1.0) if channel == "surge-pitch" else (3, 1, -1.0)
                force = accel + sign * G0 * angle
                terms = [(tr_axis, force), (rot_axis, rate)]
                angle_limit = budget.rotation[1 if channel == "surge-pitch" else 0]
            elif channel == "heave":
                accel, rate, angle = outputs[(channel, 0, 0)], None, None
                terms, tr_axis = [(2, accel)], 2
            else:
                rate, accel = outputs[(channel, 0, 0)], None
                angle = _integral(rate, self.dt)
                terms, angle_limit = [(5, rate)], budget.rotation[2]
            for axis, signal in terms:
                threshold = self.vestibular.thresholds[axis]
                sensed = sense(axis, signal)
                reference = self._reference[axis]
                error = (reference - sensed) / threshold
                k_sense, k_cor = ((w.sensation_force, w.correlation_force) if axis < 3
                                  else (w.sensation_rate, w.correlation_rate))
                total += k_sense * self._integrate(error * error)
                total += k_cor * np.abs(1.0 - _pearson(sensed, reference))
                slope = np.diff(error, axis=-1, prepend=error[:, :1]) / self.dt
                total += w.variation * self._integrate(slope * slope)
            if accel is not None:
                velocity = _integral(accel, self.dt)
                displacement = _integral(velocity, self.dt)
                limit = budget.displacement[tr_axis]
                total += (w.displacement * self._integrate((displacement / limit) ** 2)
                          + w.velocity * self._integrate(velocity**2)
                          + w.acceleration * self._integrate(accel**2))
                peak = np.abs(displacement).max(axis=-1)
                self.last_peaks[tr_axis] = peak
                excess += np.maximum(peak / self.displacement_cap[tr_axis] - 1.0, 0.0)
            if angle is not None:
                total += (w.angle * self._integrate((angle / angle_limit) ** 2)
                          + w.angular_rate * self._integrate(rate**2))
                excess += np.maximum(np.abs(angle).max(axis=-1) / angle_limit - 1.0, 0.0)
        feasible = feasible & np.isfinite(total) & np.isfinite(excess)
        return np.where(feasible, np.where(excess > 0, INFEASIBLE + excess, total), np.inf)

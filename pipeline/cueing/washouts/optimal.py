"""The optimal washout filter based on LQR (Sivan, Ish-Shalom & Huang 1982; Telban & Cardullo).

Each channel (surge/pitch, sway/roll, heave, yaw) is designed on its own. The augmented state
is x = [x_e; x_d; x_n]:

- x_e, the vestibular error states: the vestibular model of the channel driven by
  (what the simulator pilot's vestibular system receives) - (what the aircraft pilot's does);
- x_d, the platform states: tilt angle, velocity, displacement and the integral of the
  displacement (so that no displacement is left in the steady state);
- x_n, the input model: the aircraft input is filtered white noise, x_n' = -γ·x_n + w.

The simulator pilot receives u_sim plus, in the tilt-coordinated channels, gravity through the
tilt angle: for surge/pitch [θ̇_s, a_s + g·θ_s], for sway/roll [φ̇_s, a_s - g·φ_s]. The cost
J = ∫ eᵀQe + x_dᵀR_d x_d + u_simᵀR u_sim dt, with e the sensed error, is a standard LQR with a
cross term (the canal model has a direct feed-through); python-control solves the Riccati
equation. With u_sim = -K·x and x_n the measured aircraft input, the closed loop from u_ac to
u_sim and x_d is the washout W(s): stable, realisable, and available both as a state space
and as the thesis's transfer-function matrix of polynomial ratios W_ij.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
from scipy.linalg import block_diag

from aircraft.units import G0
from pipeline.cueing.lti import DiscreteLTI
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularParams, siso_ss
from pipeline.cueing.washouts.base import Washout
from pipeline.errors import FilterDesignError


@dataclass(frozen=True, slots=True)
class ChannelWeights:
    """Weights of one channel.

    q: weight of each sensed error (canal first, then otolith, where both exist), per
       (sensed unit)²; the default is 1/threshold².
    r_d: weights of the platform states (tilt [rad], velocity [m/s], displacement [m],
         integral of displacement [m·s]; yaw: angle [rad], its integral [rad·s]).
    r: weights of the simulator inputs (rates [rad/s], accelerations [m/s²]).
    gamma: bandwidth of the input model [rad/s].
    rotation_q_scale: factor on the canal weight for the design of the column that takes
        the aircraft's angular rate (surge/pitch and sway/roll only).
    """

    q: tuple[float, ...]
    r_d: tuple[float, ...]
    r: tuple[float, ...]
    gamma: float = 1.0
    rotation_q_scale: float = 1.0

    def for_rotation(self) -> "ChannelWeights":
        """The weights of the rotational column's design (canal weight scaled)."""
        return ChannelWeights((self.q[0] * self.rotation_q_scale, *self.q[1:]), self.r_d, self.r,
                              self.gamma, 1.0)


def _default_weights() -> dict[str, ChannelWeights]:
    """The default weights (chosen; the thesis does not publish its own).

    Every sensed error is weighted by 1/threshold² (docs, cueing models: optimal): with these weights a
    sustained 1 m/s² surge comes out as a tilt of about 5° that renders most of it, the
    displacement washed back to zero. The platform weights keep the LROP circuit inside the
    default workspace budget. ``rotation_q_scale`` (1 here) raises the canal weight of the
    design of the rotational column alone: it buys rotational cues (their correlation with
    the aircraft's) at the price of the false specific force that rotating the cabin tilts
    into the otoliths. On the LROP circuit, 10 raises the sensed roll correlation from 0.31
    to 0.58 but gives 19 s of false lateral cues (none at 1).
    """
    otolith_xy = 1 / 0.17**2
    canal_rp = 1 / 2.0**2
    tilted = ChannelWeights(q=(canal_rp, otolith_xy), r_d=(4.0, 8.0, 30.0, 4.0), r=(1.0, 1.0),
                            gamma=1.0)
    return {
        "surge-pitch": tilted,
        "sway-roll": tilted,
        "heave": ChannelWeights(q=(1 / 0.28**2,), r_d=(8.0, 50.0, 6.0), r=(1.0,), gamma=1.0),
        "yaw": ChannelWeights(q=(1 / 1.6**2,), r_d=(30.0, 3.0), r=(1.0,), gamma=1.0),
    }


@dataclass(frozen=True)
class OptimalParams:
    """Weights per channel (see :class:`ChannelWeights`) and the vestibular model used."""

    weights: dict[str, ChannelWeights] = field(default_factory=_default_weights)
    vestibular: VestibularParams = DEFAULT_VESTIBULAR


@dataclass(frozen=True)
class ChannelDesign:
    """The designed washout of one channel.

    a, b: closed-loop washout dynamics (inputs: the aircraft inputs of the channel).
    c_u, d_u: simulator inputs u_sim = c_u·z + d_u·u_ac.
    c_d: platform states x_d = c_d·z.
    gain: the LQR gain K on [x_e; x_d; x_n]; poles: closed-loop poles of the full design.
    """

    channel: str
    a: np.ndarray
    b: np.ndarray
    c_u: np.ndarray
    d_u: np.ndarray
    c_d: np.ndarray
    gain: np.ndarray
    poles: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.all(np.linalg.eigvals(self.a).real < 0))

    def transfer_matrix(self) -> list[list[tuple[np.ndarray, np.ndarray]]]:
        """W_ij = num/den (descending powers of s) from aircraft input j to simulator input i,
        minimal (cancelled pole-zero pairs removed): the form the genetic algorithm tunes."""
        sys = control.ss(self.a, self.b, self.c_u, self.d_u)
        out = []
        for i in range(self.c_u.shape[0]):
            row = []
            for j in range(self.b.shape[1]):
                tf = control.minreal(control.ss2tf(sys[i, j]), tol=1e-7, verbose=False)
                num = np.atleast_1d(np.squeeze(tf.num[0][0]))
                den = np.atleast_1d(np.squeeze(tf.den[0][0]))
                row.append((num / den[0], den / den[0]))
            out.append(row)
        return out


def _platform(channel: str) -> tuple[np.ndarray, ...]:
    """(A_d, B_d, E_u, E_d) of a channel: platform dynamics and the simulator's vestibular
    input E_u·u_sim + E_d·x_d."""
    if channel in ("surge-pitch", "sway-roll"):
        # x_d = [angle, v, p, ∫p]; u_sim = [angle rate, a].
        a_d = np.zeros((4, 4))
        a_d[2, 1] = 1.0
        a_d[3, 2] = 1.0
        b_d = np.zeros((4, 2))
        b_d[0, 0] = 1.0
        b_d[1, 1] = 1.0
        e_u = np.eye(2)
        e_d = np.zeros((2, 4))
        e_d[1, 0] = G0 if channel == "surge-pitch" else -G0
        return a_d, b_d, e_u, e_d
    if channel == "heave":
        # x_d = [v, p, ∫p]; u_sim = [a].
        a_d = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
        b_d = np.array([[1.0], [0], [0]])
        return a_d, b_d, np.eye(1), np.zeros((1, 3))
    # yaw: x_d = [ψ, ∫ψ]; u_sim = [ψ̇].
    a_d = np.array([[0.0, 0], [1, 0]])
    b_d = np.array([[1.0], [0]])
    return a_d, b_d, np.eye(1), np.zeros((1, 2))


def _vestibular(channel: str, params: VestibularParams) -> tuple[np.ndarray, ...]:
    """(A_v, B_v, C_v, D_v) of the channel's sensors, inputs in the order of u_sim."""
    index = {"surge-pitch": (4, 0), "sway-roll": (3, 1), "heave": (2,), "yaw": (5,)}[channel]
    blocks = [siso_ss(*params.channel(k).transfer_function()) for k in index]
    return tuple(block_diag(*[blk[m] for blk in blocks]) for m in range(4))


def design_channel(channel: str, weights: ChannelWeights,
                   vestibular: VestibularParams = DEFAULT_VESTIBULAR) -> ChannelDesign:
    """Solves the LQR problem of one channel; raises :class:`FilterDesignError` on failure."""
    a_v, b_v, c_v, d_v = _vestibular(channel, vestibular)
    a_d, b_d, e_u, e_d = _platform(channel)
    ne, nd, m = a_v.shape[0], a_d.shape[0], b_d.shape[1]
    if len(weights.q) != c_v.shape[0] or len(weights.r_d) != nd or len(weights.r) != m:
        raise FilterDesignError(
            f"{channel}: weights need q×{c_v.shape[0]}, r_d×{nd}, r×{m} "
            f"(got {len(weights.q)}, {len(weights.r_d)}, {len(weights.r)})")
    n = ne + nd + m
    a = np.zeros((n, n))
    a[:ne, :ne] = a_v
    a[:ne, ne:ne + nd] = b_v @ e_d
    a[:ne, ne + nd:] = -b_v
    a[ne:ne + nd, ne:ne + nd] = a_d
    a[ne + nd:, ne + nd:] = -weights.gamma * np.eye(m)
    b = np.vstack([b_v @ e_u, b_d, np.zeros((m, m))])
    # Sensed error e = C_e x + D_e u.
    c_e = np.hstack([c_v, d_v @ e_d, -d_v])
    d_e = d_v @ e_u
    q = np.diag(weights.q)
    q_aug = c_e.T @ q @ c_e
    q_aug[ne:ne + nd, ne:ne + nd] += np.diag(weights.r_d)
    r_aug = d_e.T @ q @ d_e + np.diag(weights.r)
    n_aug = c_e.T @ q @ d_e
    q_aug = (q_aug + q_aug.T) / 2  # exactly symmetric, as the Riccati solver demands
    r_aug = (r_aug + r_aug.T) / 2
    try:
        gain, _, poles = control.lqr(a, b, q_aug, r_aug, n_aug)
    except Exception as exc:  # python-control raises several types; none may leak
        raise FilterDesignError(f"{channel}: the Riccati equation has no solution: {exc}") from None
    gain = np.asarray(gain)
    k_z, k_n = gain[:, :ne + nd], gain[:, ne + nd:]
    b_u = np.vstack([b_v @ e_u, b_d])
    a_z = a[:ne + nd, :ne + nd] - b_u @ k_z
    b_z = np.vstack([-b_v, np.zeros((nd, m))]) - b_u @ k_n
    c_d = np.hstack([np.zeros((nd, ne)), np.eye(nd)])
    design = ChannelDesign(channel, a_z, b_z, -k_z, -k_n, c_d, gain, np.asarray(poles))
    if not design.stable:
        raise FilterDesignError(f"{channel}: the designed washout is not stable")
    return design


class OptimalWashout(Washout):
    """The LQR optimal washout of all four channels, with the output layout of
    :mod:`pipeline.cueing.washouts.base`.

    The surge/pitch and sway/roll channels are realised column by column (a design for the
    rotational input and one for the specific-force input, the same unless
    ``rotation_q_scale`` differs from 1) so that the tilt, the part of the attitude driven by
    specific force, can be rate limited on its own downstream.
    """

    name = "optimal"

    def __init__(self, params: OptimalParams | None = None):
        self.params = params or OptimalParams()
        vest = self.params.vestibular
        weights = self.params.weights
        self.designs: dict[str, tuple[ChannelDesign, ...]] = {}
        """Per channel, the design of each input column (one design for heave and yaw)."""
        for ch in ("surge-pitch", "sway-roll"):
            self.designs[ch] = (design_channel(ch, weights[ch].for_rotation(), vest),
                                design_channel(ch, weights[ch], vest))
        for ch in ("heave", "yaw"):
            self.designs[ch] = (design_channel(ch, weights[ch], vest),)

    def transfer_matrix(self, channel: str) -> list[list[tuple[np.ndarray, np.ndarray]]]:
        """W_ij of ``channel`` as (num, den): column j from the design of that column."""
        columns = [design.transfer_matrix() for design in self.designs[channel]]
        if len(columns) == 1:
            return columns[0]
        return [[columns[j][i][j] for j in range(len(columns))] for i in range(len(columns[0]))]

    def continuous(self) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) with 6 inputs (ax, ay, az, p, q, r) and the 17 outputs."""
        # Each part: (design, column, input index, rotational axis, translational axis, tilt);
        # the specific-force column's angle is the tilt, the rotational column's the attitude.
        parts = []
        for channel, axis_rot, axis_tr in (("surge-pitch", 1, 0), ("sway-roll", 0, 1)):
            rotation, force = self.designs[channel]
            parts.append((rotation, 0, 3 + axis_rot, axis_rot, axis_tr, False))
            parts.append((force, 1, axis_tr, axis_rot, axis_tr, True))
        heave, yaw = self.designs["heave"][0], self.designs["yaw"][0]
        n_total = sum(p[0].a.shape[0] for p in parts) + heave.a.shape[0] + yaw.a.shape[0]
        a = np.zeros((n_total, n_total))
        b = np.zeros((n_total, 6))
        c = np.zeros((17, n_total))
        d = np.zeros((17, 6))
        offset = 0

        def place(design, column, source):
            nonlocal offset
            size = design.a.shape[0]
            sl = slice(offset, offset + size)
            a[sl, sl] = design.a
            b[sl, source] = design.b[:, column]
            offset += size
            return sl

        for design, column, source, axis_rot, axis_tr, tilt in parts:
            sl = place(design, column, source)
            # u_sim = [angle rate, a]; x_d = [angle, v, p, ∫p].
            angle_row = (16 if axis_rot == 1 else 15) if tilt else 9 + axis_rot
            c[angle_row, sl] += design.c_d[0]
            if not tilt:
                c[12 + axis_rot, sl] += design.c_u[0]
                d[12 + axis_rot, source] += design.d_u[0, column]
            c[axis_tr, sl] += design.c_d[2]
            c[3 + axis_tr, sl] += design.c_d[1]
            c[6 + axis_tr, sl] += design.c_u[1]
            d[6 + axis_tr, source] += design.d_u[1, column]
        sl = place(heave, 0, 2)
        c[2, sl] += heave.c_d[1]
        c[5, sl] += heave.c_d[0]
        c[8, sl] += heave.c_u[0]
        d[8, 2] += heave.d_u[0, 0]
        sl = place(yaw, 0, 5)
        c[11, sl] += yaw.c_d[0]
        c[14, sl] += yaw.c_u[0]
        d[14, 5] += yaw.d_u[0, 0]
        return a, b, c, d

    def system(self, dt: float) -> DiscreteLTI:
        return DiscreteLTI.from_continuous(*self.continuous(), dt, method="foh")

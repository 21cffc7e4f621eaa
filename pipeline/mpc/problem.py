"""Model predictive motion cueing in the robot's joint space (``--algo mpc``; the cueing stage
around it is :mod:`pipeline.mpc.stage`).

Each 60 Hz frame solves one quadratic programme over a horizon of non-uniform steps (a frame
first, then longer ones to 4 s; :data:`STEPS`) for the seven axes' accelerations, piecewise
constant over the steps, that make the simulator pilot's sensations follow the aircraft
pilot's:

- **prediction**: the axes integrate their accelerations exactly (positions and velocities
  are linear in them); the head's specific force and angular velocity are linearised along
  the nominal trajectory (the last solved plan from now on, resampled on the steps) with
  :class:`robot.model.head_sensing.HeadSensingModel`, once a frame (real-time iteration);
  both pilots' otoliths and canals (:mod:`pipeline.cueing.vestibular`) run on them, the
  simulator's from its current state, the aircraft's on its input predicted from the present
  one (:mod:`pipeline.mpc.prediction`: held or decaying per channel, its trend carried
  forward), or on its known future;
- **cost**: the sensed error of every channel over its threshold, squared and weighted by
  the step's length, the channel's weight and the prediction's confidence there
  (``confidence_s``); small terms pull the axes toward neutral and penalise velocity and
  acceleration (:class:`pipeline.cueing.mpc_params.MpcParams`), and a terminal cost counts
  what those terms cost after the horizon's end (:func:`terminal_value`). Tilt
  coordination is not coded: gravity in the head's specific force is part of the model, so
  tilting is what the optimum does when it pays, and the canals sense the tilting (the
  tilt-rate perception limit is that channel's threshold in the cost, not a post-limiter);
- **constraints**: every axis's position at every step's end inside the working limits less
  two frames of travel at full speed (:data:`LIMIT_FRAMES`) and less what it can pass them
  by between step ends (a·h²/8 of the longer neighbouring step); its velocity within
  :data:`PLAN_SHARE` of the cell's; its acceleration within :data:`PLAN_ACCELERATION` and
  its change within :data:`PLAN_JERK` of the cell's jerk (the trajectory limiter after the
  MPC follows such targets smoothly); the terminal set: every axis, braking from the
  horizon's end within the plan's acceleration and jerk, comes to rest inside those position
  bounds (a linear bound on its stop point, :meth:`JointSpaceMpc._stopping_time`); and every
  collision pair near its required clearance kept clear, its FCL distance linearised at the
  current configuration, at every step's end and at the trajectory limiter's stop point of
  the first steps' ends (:mod:`pipeline.mpc.clearance`). Position, velocity and
  clearance bounds are softened by a shift each (a quadratic penalty of
  :data:`SLACK_QUADRATIC`), so that a state the discretisation
  cannot bring back inside them still has a plan; the robot stage after the MPC (collision
  filter, trajectory limiter) keeps the hard limits and the margin;
- **solver**: one of :data:`pipeline.mpc.solvers.SOLVERS` (DAQP by default: the
  fastest on these problems, ``tools/bench_mpc.py``), given the last plan from now on as a
  start (OSQP and ProxQP use it; DAQP and Clarabel start cold).

The first step's end state is the frame's target configuration. A solve that fails, or runs
past the deadline, is counted and the last solved plan goes on to its end and brakes there
(its terminal set lets every axis come to rest inside the limits from there); the next frame
solves again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_are
from scipy.signal import cont2discrete

from aircraft.flight_model import FRAME_DT
from aircraft.units import G0
from pipeline.cueing.mpc_params import MpcParams
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularParams
from pipeline.mpc.clearance import MpcClearance
from pipeline.mpc.prediction import InputPredictor
from pipeline.mpc.solvers import SOLVERS, QuadraticProgram
from robot.model.collision import CollisionFilter
from robot.model.head_sensing import HeadSensingModel
from robot.model.kinematics import RobotModel

_EYE7 = np.eye(7)

PLAN_ACCELERATION = 0.85
"""The share of each axis's acceleration limit a plan may use."""

PLAN_JERK = 0.5
"""The share of each axis's jerk limit a plan may use: the trajectory limiter's spline through
the targets turns the plan's jerk round smoothly, and overshoots it on the way."""

PLAN_SHARE = 0.95
"""The share of each axis's speed limit a plan may use."""

_SLACKS = 15
"""The slack variables: position and velocity bound shifts per axis, one for clearance."""

SLACK_QUADRATIC = 1e6
"""The cost of shifting a softened bound, per squared metre or radian."""

LIMIT_FRAMES = 2
"""A plan keeps off each position limit by what the axis covers in this many frames at full
speed."""

STEPS = (FRAME_DT,) * 4 + (0.05,) * 6 + (0.15,) * 6 + (0.3,) * 2 + (0.55,) * 4
"""The horizon's steps [s]: four frames, then 50, 150, 300 and 550 ms (4.07 s in all)."""


@dataclass(frozen=True, slots=True)
class MpcFrame:
    """One frame: the target configuration (7,), the axes' velocity and acceleration there,
    the predicted head specific force and angular velocity (pilot's axes), the solve time
    [s] (the whole frame: linearisation, condensing, QP) and the QP solver's alone (qp_s),
    whether the solve succeeded and whether it was late (past the deadline: braked)."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    specific_force: np.ndarray
    omega: np.ndarray
    solve_s: float
    solved: bool
    late: bool = False
    qp_s: float = 0.0


def terminal_value(params: MpcParams) -> np.ndarray:
    """P (2×2) of the cost x'Px [per axis] of bringing one axis from x = (q − q₀, v) back to
    neutral at rest, optimally, under the cost per second neutral·(q − q₀)² + velocity·v² +
    acceleration·a² (the double integrator's continuous Riccati solution); zero without a
    neutral pull (nothing then brings it back)."""
    if params.neutral <= 0:
        return np.zeros((2, 2))
    a = np.array(((0.0, 1.0), (0.0, 0.0)))
    b = np.array(((0.0,), (1.0,)))
    q = np.diag((params.neutral, params.velocity))
    return solve_continuous_are(a, b, q, np.array(((params.acceleration,),)))


def _upper_factor(p: np.ndarray) -> np.ndarray:
    """U upper triangular with U'U = p (2×2, positive semi-definite)."""
    u_qq = np.sqrt(max(p[0, 0], 0.0))
    u_qv = p[0, 1] / u_qq if u_qq > 0 else 0.0
    return np.array(((u_qq, u_qv), (0.0, np.sqrt(max(p[1, 1] - u_qv * u_qv, 0.0)))))


_REST = np.array((0.0, 0.0, G0, 0.0, 0.0, 0.0))
"""Added to (f, ω): a pilot's vestibular input is the specific force less the 1 g of rest."""


def _vestibular_input(f: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """The vestibular input of a pilot: specific force less the 1 g of rest, body rates."""
    return np.concatenate((f, omega)) + _REST


class JointSpaceMpc:
    """Joint-space cueing for the robot of ``model`` with the weights, solver and deadline
    of ``params`` (the cueing configuration's ``[mpc]``); ``steps`` [s] the horizon."""

    def __init__(self, model: RobotModel, params: MpcParams,
                 vestibular: VestibularParams = DEFAULT_VESTIBULAR,
                 steps: tuple[float, ...] = STEPS, collision: CollisionFilter | None = None):
        if abs(steps[0] - FRAME_DT) > 1e-12:
            raise ValueError("the horizon's first step must be the frame")
        self.model = model
        self.solve = SOLVERS[params.solver]
        self.deadline = params.deadline_s
        self.last_problem: QuadraticProgram | None = None
        self.clearance = None if collision is None else MpcClearance(collision)
        self.sensing = HeadSensingModel(model)
        self.weights = params
        self.steps = np.array(steps)
        cell = model.cell
        self.lower, self.upper = cell.lower, cell.upper
        self.v_max = np.array([a.speed for a in cell.axes])
        # The plan keeps off the limits by what its axes cover in LIMIT_FRAMES frames at
        # full speed, and within PLAN_SHARE of each speed: the trajectory limiter after it
        # brakes an axis as if it were a frame further on, and gives up following the targets
        # smoothly (all axes at once) when one leaves its window.
        self._plan_lower = self.lower + LIMIT_FRAMES * FRAME_DT * self.v_max
        self._plan_upper = self.upper - LIMIT_FRAMES * FRAME_DT * self.v_max
        self._v_plan = PLAN_SHARE * self.v_max
        self.a_max = np.array([a.acceleration for a in cell.axes])
        self.neutral = cell.neutral
        a_plan = PLAN_ACCELERATION * self.a_max
        longer = np.maximum(self.steps, np.append(self.steps[1:], 0.0))
        self._edges = np.concatenate(([0.0], np.cumsum(self.steps)))
        n_steps = len(self.steps)
        self._difference = np.eye(7 * n_steps) - np.eye(7 * n_steps, k=-7)
        j_plan = PLAN_JERK * np.array([a.jerk for a in cell.axes])
        spacing = np.concatenate(([self.steps[0]], (self.steps[1:] + self.steps[:-1]) / 2))
        self._jerk_room = spacing[:, None] * j_plan
        self._overshoot = [a_plan * h * h / 8 for h in longer]
        a, b, c, d = vestibular.continuous()
        self._c, self._d = c, d
        self._discrete = {h: cont2discrete((a, b, c, d), h)[:2] for h in set(steps)}
        self._frame = self._discrete[steps[0]]  # the first step is the frame
        self._scale = np.sqrt(np.array(params.sensed)) / vestibular.thresholds
        self._constant_parts(params)
        self.failures = self.late = 0
        self.reset(cell.neutral)

    def _constant_parts(self, params: MpcParams) -> None:
        """What does not change from frame to frame: the axes' positions and velocities at
        the steps' ends are q + t·v + Q z and v + V z with constant Q, V; so are the cost's
        velocity and acceleration terms (a constant Hessian part, a gradient linear in v)
        and every constraint row (only the bounds move). The neutral pull and the terminal
        cost depend on where the nominal plan runs (:meth:`_neutral_pull`)."""
        h_all, n_steps = self.steps, len(self.steps)
        nz = 7 * n_steps
        q_lin, v_lin = np.zeros((7, nz)), np.zeros((7, nz))
        ends_q, ends_v = [], []
        for i, h in enumerate(h_all):
            cols = slice(7 * i, 7 * i + 7)
            q_lin = q_lin + h * v_lin
            q_lin[:, cols] += 0.5 * h * h * _EYE7
            v_lin = v_lin.copy()
            v_lin[:, cols] += h * _EYE7
            ends_q.append(q_lin)
            ends_v.append(v_lin)
        self._ends_t = self._edges[1:]
        # At each step's start (the linearisation points): the previous step's end.
        self._starts_q = [np.zeros((7, nz))] + ends_q[:-1]
        self._starts_v = [np.zeros((7, nz))] + ends_v[:-1]
        hessian = np.zeros((nz, nz))
        grad_v = np.zeros((nz, 7))
        for h, ve in zip(h_all, ends_v, strict=True):
            hessian += 2 * h * params.velocity * ve.T @ ve
            grad_v += 2 * h * params.velocity * ve.T
        hessian[np.diag_indices(nz)] += np.repeat(2 * h_all * params.acceleration, 7)
        t_end, qn, vn = self._edges[-1], ends_q[-1], ends_v[-1]
        self._hessian_axes, self._grad_v = hessian, grad_v
        # The neutral pull acts beyond a band around neutral (a share ``neutral_band`` of
        # the way to each limit), decided per step and axis on the nominal trajectory.
        self._band_low = self.neutral - params.neutral_band * (self.neutral - self.lower)
        self._band_high = self.neutral + params.neutral_band * (self.upper - self.neutral)
        self._neutral_weight = np.sqrt(2 * params.neutral * h_all)[:, None]  # (steps, 1)
        # The terminal cost, terminal·x'Px = ½|√(2·terminal)·U x|² with P = U'U, per axis.
        (u_qq, u_qv), (_, u_vv) = np.sqrt(2 * params.terminal) * _upper_factor(
            terminal_value(params))
        self._terminal_factor = u_qq, u_qv, u_vv
        # Rows: the jerk (differences of accelerations); the softened position and velocity
        # bounds at every step's end, shifted by s_q, s_v; and the terminal set: each axis's
        # stop point from the horizon's end, q + τ·v (:meth:`_stopping_time`), inside the
        # position bounds, shifted by s_q.
        soft = np.vstack([m for pair in zip(ends_q, ends_v, strict=True) for m in pair])
        tau = self._stopping_time()
        soft = np.vstack((soft, qn + tau[:, None] * vn))
        shifts = np.zeros((len(soft), _SLACKS))
        shifts[:-7, :7] = np.tile(np.vstack((-_EYE7, np.zeros((7, 7)))), (n_steps, 1))
        shifts[:-7, 7:14] = np.tile(np.vstack((np.zeros((7, 7)), -_EYE7)), (n_steps, 1))
        shifts[-7:, :7] = -_EYE7
        self._terminal_offset = t_end + tau  # the stop point is q + (T + τ)·v + (Qₙ + τVₙ) z
        hard = self._difference
        self._rows = np.vstack((np.hstack((hard, np.zeros((len(hard), _SLACKS)))),
                                np.hstack((soft, shifts))))
        a_plan = np.tile(PLAN_ACCELERATION * self.a_max, n_steps)
        free = np.full(_SLACKS, np.inf)
        self._z_lower = np.concatenate((-a_plan, -free))
        self._z_upper = np.concatenate((a_plan, free))
        self._room = np.array(self._overshoot)  # (steps, 7)
        self._slack_hessian = 2 * SLACK_QUADRATIC * np.eye(_SLACKS)
        self._ends_q = np.array(ends_q)  # (steps, 7, nz)
        self._ends_v = np.array(ends_v)
        self._step_a = [np.eye(7, nz, 7 * i) for i in range(n_steps)]  # each step's a
        self._confidence = np.exp(-self._edges[:-1] / params.confidence_s)
        self.predictor = InputPredictor(self.steps, params.reference_decay_s, params.trend_s)
        # Linearised afresh at every step but the second of each pair of frame-long steps.
        self._relinearise = [not (0 < i < 4 and i % 2 == 1) for i in range(n_steps)]

    def reset(self, q: np.ndarray, first: np.ndarray | None = None) -> None:
        """At rest at q; the aircraft pilot's vestibular model settled on the input ``first``
        (see :meth:`step`; at rest if None), the simulator pilot's on what the robot's rest
        gives, 1 g (at a configuration other than neutral, the gravity its tilt leaves)."""
        self.positions, self.velocities = np.array(q, float), np.zeros(7)
        steps = len(self.steps)
        f, omega = self.sensing.at(self.positions, self.velocities, np.zeros(7))
        self.x_sim = self._settled(_vestibular_input(f, omega))
        self.x_ref = self._settled(first)
        self.predictor.reset(first)
        self.plan = self._solved = np.zeros((steps, 7))
        self._age = 0.0
        self.a_last = np.zeros(7)
        self.failures = self.late = 0

    def adopt(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
        """The axes are at q moving at v with acceleration a, not where the last plan put
        them (a safety layer after the MPC changed the target); the next frame plans from
        there, and the plan a failed solve continues is one that brakes from there."""
        self.positions = np.clip(np.array(q, float), self.lower, self.upper)
        self.velocities = np.clip(np.array(v, float), -self.v_max, self.v_max)
        self.a_last = np.clip(np.array(a, float), -self.a_max, self.a_max)
        self._brake_from_here()

    def _brake_from_here(self) -> None:
        """The stored plan becomes braking from the current state: each step's acceleration
        takes the velocity toward zero within the plan's acceleration (the trajectory
        limiter after the MPC bounds the jerk), starting now."""
        v, a_plan = self.velocities.copy(), PLAN_ACCELERATION * self.a_max
        plan = np.zeros((len(self.steps), 7))
        for i, h in enumerate(self.steps):
            plan[i] = np.clip(-v / h, -a_plan, a_plan)
            v = v + h * plan[i]
        self._solved, self._age = plan, -FRAME_DT  # read from its start at the next frame

    def _settled(self, u: np.ndarray | None) -> np.ndarray:
        a_d, b_d = self._frame
        if u is None:
            return np.zeros(a_d.shape[0])
        return np.linalg.lstsq(np.eye(a_d.shape[0]) - a_d, b_d @ u, rcond=None)[0]

    def step(self, u_ref: np.ndarray, future: np.ndarray | None = None) -> MpcFrame:
        """The next frame toward the sensations of the aircraft pilot's vestibular input
        ``u_ref`` (specific force less the 1 g of rest [m/s²], body rates [rad/s]; the
        pilot's axes), held over the horizon, or with ``future`` (one row per step) the
        input at the start of each step (the known future of a scripted flight)."""
        started = time.perf_counter()
        u_ref = np.asarray(u_ref, float)
        h_all, n_steps = self.steps, len(self.steps)
        # The reference over the horizon: the known future, or the prediction from the
        # present input (:mod:`pipeline.mpc.prediction`).
        predicted = self.predictor.rows(u_ref)
        u_steps = predicted if future is None else future
        # The nominal trajectory: the last solved plan from now on, resampled.
        nominal_a = self._shifted(self._solved, self._age + FRAME_DT)
        q_nom, v_nom = [self.positions], [self.velocities]
        for h, acc in zip(h_all, nominal_a, strict=True):
            q_nom.append(q_nom[-1] + h * v_nom[-1] + 0.5 * h * h * acc)
            v_nom.append(v_nom[-1] + h * acc)
        nz = 7 * n_steps
        q, v = self.positions, self.velocities
        x_off, x_lin = self.x_sim.copy(), np.zeros((len(self.x_sim), nz))
        x_ref = self.x_ref.copy()
        # The sensed error's part of the cost is ½|M z + r|², M and r stacked over the steps.
        cost_rows, cost_offsets = [], []
        scale = self._scale
        t_start = 0.0
        for i, h in enumerate(h_all):
            cols = slice(7 * i, 7 * i + 7)
            if self._relinearise[i]:
                # Where the nominal moves little from one step to the next (the first
                # frames), one linearisation serves two steps.
                point = i
                lin = self.sensing.linearised(q_nom[i], v_nom[i], nominal_a[i])
                jq = np.concatenate((lin.df_dq, lin.domega_dq))
                jv = np.concatenate((lin.df_dv, lin.domega_dv))
                y0 = np.concatenate((lin.f, lin.omega))
            # y = y0 + Fq (q - qn) + Fv (v - vn) + Fa (a - an), with q, v affine in z, about
            # the linearisation point's nominal state.
            y_off = y0 + jq @ (q + t_start * v - q_nom[point]) + jv @ (v - v_nom[point])
            y_off[:3] -= lin.df_da @ nominal_a[point]
            y_lin = jq @ self._starts_q[i] + jv @ self._starts_v[i]
            y_lin[:3, cols] += lin.df_da
            u_off = y_off + _REST
            a_d, b_d = self._discrete[h]
            x_off = a_d @ x_off + b_d @ u_off
            x_lin = a_d @ x_lin + b_d @ y_lin
            u_step = u_steps[i]
            x_ref = a_d @ x_ref + b_d @ u_step
            sensed_off = self._c @ x_off + self._d @ u_off
            sensed_lin = self._c @ x_lin + self._d @ y_lin
            reference = self._c @ x_ref + self._d @ u_step
            weight = np.sqrt(2 * h * self._confidence[i]) * scale
            cost_rows.append(sensed_lin * weight[:, None])
            cost_offsets.append((sensed_off - reference) * weight)
            t_start += h
        m, r = np.vstack(cost_rows), np.concatenate(cost_offsets)
        pull_rows, pull_offsets = self._neutral_pull(q, v, np.array(q_nom[1:]))
        m, r = np.vstack((m, pull_rows)), np.concatenate((r, pull_offsets))
        hessian = m.T @ m + self._hessian_axes
        gradient = m.T @ r + self._grad_v @ v
        # Bounds: at rest, the jerk from the last frame's acceleration, and the softened
        # position (less a·h²/8 of the longer neighbouring step: the overshoot between step
        # ends) and velocity bounds at each step's end.
        q_ends = q + self._ends_t[:, None] * v
        room = self._room
        v_rows = np.broadcast_to(v, q_ends.shape)
        soft_low = np.stack((self._plan_lower + room - q_ends, -self._v_plan - v_rows), axis=1)
        soft_high = np.stack((self._plan_upper - room - q_ends, self._v_plan - v_rows), axis=1)
        stop = q + self._terminal_offset * v
        jerk = self._jerk_room
        # The first step's acceleration within a frame's jerk of the last, met with the
        # plan's acceleration box (a safety layer may have left the axes accelerating harder
        # than a plan may: the first step then returns to the box at once).
        a_plan = self._z_upper[:7]
        first_low = np.minimum(self.a_last - jerk[0], a_plan)
        first_high = np.maximum(self.a_last + jerk[0], -a_plan)
        low = np.concatenate((first_low, -jerk[1:].ravel(), soft_low.ravel(),
                              self._plan_lower - stop))
        high = np.concatenate((first_high, jerk[1:].ravel(), soft_high.ravel(),
                               self._plan_upper - stop))
        rows = self._rows
        if self.clearance is not None:
            extra, extra_low = self.clearance.rows_for(q, v, self._ends_t, self._ends_q)
            k = range(self.clearance.stop_steps)
            if k:
                stop, stop_low = self.clearance.stop_rows(
                    [(q_nom[i + 1], v_nom[i + 1], nominal_a[i]) for i in k],
                    [(q + self._ends_t[i] * v, self._ends_q[i]) for i in k],
                    [(v, self._ends_v[i]) for i in k], [self._step_a[i] for i in k])
                extra, extra_low = np.vstack((extra, stop)), np.concatenate((extra_low, stop_low))
            if len(extra):
                slack = np.zeros((len(extra), _SLACKS))
                slack[:, 14] = 1.0  # s_c
                rows = np.vstack((rows, np.hstack((extra, slack))))
                low = np.concatenate((low, extra_low))
                high = np.concatenate((high, np.full(len(extra_low), np.inf)))
        n = nz + _SLACKS
        full = np.zeros((n, n))
        full[:nz, :nz] = hessian
        full[nz:, nz:] = self._slack_hessian
        qp = QuadraticProgram(full, np.concatenate((gradient, np.zeros(_SLACKS))), self._z_lower,
                              self._z_upper, rows, low, high)
        self.last_problem = qp
        self.last_start = np.concatenate((nominal_a.ravel(), np.zeros(_SLACKS)))
        solving = time.perf_counter()
        try:
            z, solved = self.solve(qp, self.last_start)
            solved = solved and bool(np.isfinite(z).all())
            z = z[:nz]
        except (ValueError, ArithmeticError, RuntimeError):
            solved = False
        qp_s = time.perf_counter() - solving
        late = (solved and self.deadline is not None
                and time.perf_counter() - started > self.deadline)
        if late:
            self.late += 1
            solved = False
        if solved:
            self.plan = self._solved = z.reshape(n_steps, 7)
            self._age = 0.0
        else:
            # The last solved plan goes on to its end, from where its terminal set lets
            # every axis brake to rest inside the limits, and brakes there.
            self.failures += 1
            self.plan = self._braking_after(nominal_a, self._edges[-1] - self._age - FRAME_DT)
            self._age += FRAME_DT
        h = h_all[0]
        a0 = np.clip(self.plan[0], -self.a_max, self.a_max)
        self.a_last = a0
        f, omega = self.sensing.at(self.positions, self.velocities, a0)
        u_sim = _vestibular_input(f, omega)
        a_d, b_d = self._frame
        self.x_sim = a_d @ self.x_sim + b_d @ u_sim
        self.x_ref = a_d @ self.x_ref + b_d @ u_ref
        q = self.positions + h * self.velocities + 0.5 * h * h * a0
        self.positions = np.clip(q, self.lower, self.upper)
        moving = np.where(q == self.positions, self.velocities + h * a0, 0.0)
        self.velocities = np.clip(moving, -self.v_max, self.v_max)
        if not np.array_equal(q, self.positions):
            self._brake_from_here()  # an axis at its limit stops: the plan no longer holds
        return MpcFrame(self.positions.copy(), self.velocities.copy(), a0, f, omega,
                        time.perf_counter() - started, solved, late, qp_s)

    def _neutral_pull(self, q: np.ndarray, v: np.ndarray,
                      nominal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The neutral pull as ½|M z + r|² rows: at each step's end, each axis whose nominal
        position (``nominal``, steps × 7) is beyond its band is pulled toward the band's
        edge on that side, neutral·h·(q − edge)²; inside the band it is free. With no band
        every axis is pulled toward neutral."""
        high = nominal >= self._band_high
        low = nominal <= self._band_low
        edge = np.where(high, self._band_high, self._band_low)
        weight = self._neutral_weight * (high | low)  # (steps, 7)
        offsets = (q + self._ends_t[:, None] * v - edge) * weight
        rows = self._ends_q * weight[:, :, None]
        # The terminal cost on x = (q − edge, v) at the horizon's end, its position part
        # beyond the band only (with no band: about neutral).
        u_qq, u_qv, u_vv = self._terminal_factor
        beyond = (high[-1] | low[-1]) * u_qq
        qn, vn = self._ends_q[-1], self._ends_v[-1]
        first = beyond[:, None] * qn + u_qv * vn
        first_off = beyond * (q + self._ends_t[-1] * v - edge[-1]) + u_qv * v
        rows = np.vstack((rows.reshape(-1, rows.shape[-1]), first, u_vv * vn))
        return rows, np.concatenate((offsets.ravel(), first_off, u_vv * v))

    def _stopping_time(self) -> np.ndarray:
        """Per axis, τ [s] such that q + τ·v bounds where the axis comes to rest braking
        from v at no acceleration, within the plan's speed, acceleration and jerk:
        v²/(2a) + v·a/(2j) ≤ v·(v_max/(2a) + a/(2j)) for |v| ≤ v_max."""
        a_plan = PLAN_ACCELERATION * self.a_max
        j_plan = PLAN_JERK * np.array([a.jerk for a in self.model.cell.axes])
        return self._v_plan / (2 * a_plan) + a_plan / (2 * j_plan)

    def _braking_after(self, plan: np.ndarray, remaining: float) -> np.ndarray:
        """``plan`` (one row per step from now) where it runs ``remaining`` [s] more, and
        from the first step that starts after that, braking each axis to rest within the
        plan's acceleration."""
        a_plan = PLAN_ACCELERATION * self.a_max
        plan, v = plan.copy(), self.velocities.copy()
        for i, h in enumerate(self.steps):
            if self._edges[i] >= remaining - 1e-9:
                plan[i] = np.clip(-v / h, -a_plan, a_plan)
            v = v + h * plan[i]
        return plan

    def _shifted(self, plan: np.ndarray, delay: float) -> np.ndarray:
        """The piecewise-constant ``plan`` (one row of accelerations per step) from
        ``delay`` [s] after its start, on the horizon's steps: each step's mean of it (zero
        beyond its end), so that the velocity it gives at every step's end is the plan's."""
        edges, h = self._edges, self.steps
        integral = np.vstack((np.zeros(7), np.cumsum(h[:, None] * plan, axis=0)))
        later = edges + delay
        k = np.clip(np.searchsorted(edges, later, side="right") - 1, 0, len(h) - 1)
        share = np.clip((later - edges[k]) / h[k], 0.0, 1.0)[:, None]
        moved = integral[k] + share * (integral[k + 1] - integral[k])
        return np.diff(moved, axis=0) / h[:, None]

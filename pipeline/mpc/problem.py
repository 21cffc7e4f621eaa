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
  simulator's from its current state, the aircraft's on its input forecast from its own
  recent past (:mod:`pipeline.mpc.prediction`: per channel a model identified over a window,
  :mod:`pipeline.mpc.identified`, or the present input held or decaying with its trend),
  or on its known future;
- **cost**: the sensed error of every channel over its threshold, squared and weighted by
  the step's length, the channel's weight and the prediction's confidence there
  (``confidence_s``); small terms pull the axes toward neutral and penalise velocity and
  acceleration (:class:`pipeline.cueing.mpc_params.MpcParams`), and a terminal cost counts
  what those terms cost after the horizon's end (:mod:`pipeline.mpc.pull`). Tilt
  coordination is not coded: gravity in the head's specific force is part of the model, so
  tilting is what the optimum does when it pays, and the canals sense the tilting (the
  tilt-rate perception limit is that channel's threshold in the cost, not a post-limiter);
- **constraints**: every axis's position at every step's end inside the working limits less
  two frames of travel at full speed (:data:`LIMIT_FRAMES`) and less what it can pass them
  by between step ends (a·h²/8 of the longer neighbouring step); its velocity within
  :data:`PLAN_SHARE` of the cell's; its acceleration within :data:`PLAN_ACCELERATION` and
  its change within :data:`PLAN_JERK` of the cell's jerk (the trajectory limiter after the
  MPC follows such targets smoothly); the terminal set: from the horizon's end the
  trajectory limiter's stop point of every axis (the robot stage's and the clearance rows'
  definition, :func:`robot.speed_window.stopping_offset`, the end's acceleration included
  where it pushes toward a limit) lies inside those position bounds (linear bounds on it,
  :mod:`pipeline.mpc.terminal_set`); and every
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

import numpy as np
from scipy.signal import cont2discrete

from aircraft.flight_model import FRAME_DT
from aircraft.units import G0
from pipeline.cueing.mpc_params import MpcParams
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularParams
from pipeline.mpc.clearance import MpcClearance
from pipeline.mpc.frame import MpcFrame
from pipeline.mpc.plans import braking_after, shifted
from pipeline.mpc.prediction import InputPredictor
from pipeline.mpc.pull import NeutralPull
from pipeline.mpc.solvers import SOLVERS, QuadraticProgram
from pipeline.mpc.terminal_set import terminal_rows
from robot.model.collision import CollisionFilter
from robot.model.head_sensing import HeadSensingModel
from robot.model.kinematics import RobotModel
from robot.motion.trajectory import braking_limits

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
        self._a_plan = a_plan = PLAN_ACCELERATION * self.a_max
        longer = np.maximum(self.steps, np.append(self.steps[1:], 0.0))
        self._edges = np.concatenate(([0.0], np.cumsum(self.steps)))
        n_steps = len(self.steps)
        self._difference = np.eye(7 * n_steps) - np.eye(7 * n_steps, k=-7)
        self._j_plan = j_plan = PLAN_JERK * np.array([a.jerk for a in cell.axes])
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
        cost depend on where the nominal plan runs (:mod:`pipeline.mpc.pull`)."""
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
        # Rows: the jerk (differences of accelerations); the softened position and velocity
        # bounds at every step's end, shifted by s_q, s_v; and the terminal set's two rows per
        # axis (pipeline.mpc.terminal_set), inside the position bounds, shifted by s_q.
        soft = np.vstack([m for pair in zip(ends_q, ends_v, strict=True) for m in pair])
        terminal, tau = terminal_rows(qn, vn, np.eye(7, nz, nz - 7), self._v_plan, self._a_plan,
                                      *braking_limits(self.model.cell))
        soft = np.vstack((soft, terminal))
        shifts = np.zeros((len(soft), _SLACKS))
        shifts[:-14, :7] = np.tile(np.vstack((-_EYE7, np.zeros((7, 7)))), (n_steps, 1))
        shifts[:-14, 7:14] = np.tile(np.vstack((np.zeros((7, 7)), -_EYE7)), (n_steps, 1))
        shifts[-14:-7, :7] = shifts[-7:, :7] = -_EYE7
        self._terminal_offset = t_end + tau  # the stop point is q + (T + τ)·v + (Qₙ + τVₙ) z
        hard = self._difference
        self._rows = np.vstack((np.hstack((hard, np.zeros((len(hard), _SLACKS)))),
                                np.hstack((soft, shifts))))
        a_plan = np.tile(self._a_plan, n_steps)
        free = np.full(_SLACKS, np.inf)
        self._z_lower = np.concatenate((-a_plan, -free))
        self._z_upper = np.concatenate((a_plan, free))
        self._room = np.array(self._overshoot)  # (steps, 7)
        self._slack_hessian = 2 * SLACK_QUADRATIC * np.eye(_SLACKS)
        self._ends_q = np.array(ends_q)  # (steps, 7, nz)
        self._ends_v = np.array(ends_v)
        self._step_a = [np.eye(7, nz, 7 * i) for i in range(n_steps)]  # each step's a
        self._confidence = np.exp(-self._edges[:-1] / params.confidence_s)
        self.pull = NeutralPull(params, self.neutral, self.lower, self.upper, h_all,
                                self._ends_t, self._ends_q, self._ends_v)
        self.predictor = InputPredictor(self.steps, params.reference_decay_s, params.trend_s,
                                        params.identify_s)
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
        """The stored plan becomes braking from the current state, starting now (the
        trajectory limiter after the MPC bounds the jerk)."""
        plan = np.zeros((len(self.steps), 7))
        self._solved = braking_after(plan, self.steps, self.velocities, 0.0,
                                     self._a_plan)
        self._age = -FRAME_DT  # read from its start at the next frame

    def _settled(self, u: np.ndarray | None) -> np.ndarray:
        a_d, b_d = self._frame
        if u is None:
            return np.zeros(a_d.shape[0])
        return np.linalg.lstsq(np.eye(a_d.shape[0]) - a_d, b_d @ u, rcond=None)[0]

    def step(self, u_ref: np.ndarray, future: np.ndarray | None = None) -> MpcFrame:
        """The next frame toward the sensations of the aircraft pilot's vestibular input
        ``u_ref`` (specific force less the 1 g of rest [m/s²], body rates [rad/s]; the
        pilot's axes), held over the horizon, or with ``future`` (one row per step) the
        input over each step (the known future of a scripted flight, each step's mean)."""
        started = time.perf_counter()
        u_ref = np.asarray(u_ref, float)
        h_all, n_steps = self.steps, len(self.steps)
        # The reference over the horizon: the known future, or the input's forecast.
        u_steps = self.predictor.over_horizon(u_ref, future)
        # The nominal trajectory: the last solved plan from now on, resampled.
        nominal_a = shifted(self._solved, self.steps, self._age + FRAME_DT)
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
        pull_hessian, pull_gradient = self.pull.terms(q, v, np.array(q_nom[1:]))
        hessian = m.T @ m + pull_hessian + self._hessian_axes
        gradient = m.T @ r + pull_gradient + self._grad_v @ v
        # Bounds: the jerk from the last frame's acceleration, the softened
        # position (less a·h²/8 of the longer neighbouring step: the overshoot between step
        # ends) and velocity bounds at each step's end, and the terminal set.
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
        first_low = np.minimum(self.a_last - jerk[0], self._a_plan)
        first_high = np.maximum(self.a_last + jerk[0], -self._a_plan)
        low = np.concatenate((first_low, -jerk[1:].ravel(), soft_low.ravel(),
                              self._plan_lower - stop, self._plan_lower - stop))
        high = np.concatenate((first_high, jerk[1:].ravel(), soft_high.ravel(),
                               self._plan_upper - stop, self._plan_upper - stop))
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
            self.plan = braking_after(nominal_a, self.steps, self.velocities,
                                      self._edges[-1] - self._age - FRAME_DT,
                                      self._a_plan)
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

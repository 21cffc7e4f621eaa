"""Model predictive motion cueing in the robot's joint space: the core, run offline.

Each 60 Hz frame solves one quadratic programme over a horizon of non-uniform steps (a frame
first, then longer ones to 2 s; :data:`STEPS`) for the seven axes' accelerations, piecewise
constant over the steps, that make the simulator pilot's sensations follow the aircraft
pilot's:

- **prediction**: the axes integrate their accelerations exactly (positions and velocities
  are linear in them); the head's specific force and angular velocity are linearised along
  the nominal trajectory (the last plan's accelerations from the current state) with
  :class:`robot.model.head_sensing.HeadSensingModel`, once a frame (real-time iteration);
  both pilots' otoliths and canals (:mod:`pipeline.cueing.vestibular`) run on them, the
  simulator's from its current state, the aircraft's on its current input held;
- **cost**: the sensed error of every channel over its threshold, squared and weighted by
  the step's length; small terms pull the axes toward neutral and penalise velocity and
  acceleration (:class:`MpcWeights`); tilt coordination is not coded: gravity in the head's
  specific force is part of the model, so tilting is what the optimum does when it pays;
- **constraints**: every axis's position at every step's end inside the working limits,
  less what it can pass them by between step ends (a·h²/8 of the longer neighbouring step),
  its velocity within the cell's, its acceleration within :data:`PLAN_ACCELERATION` of the
  cell's, and every axis at rest at the horizon's end: each plan brakes to rest inside the
  limits with acceleration to spare, so that the fallback, braking at the cell's full
  acceleration, can stop from where a plan left the axes. The horizon's steps do not shift
  onto themselves from frame to frame, so a problem can still have no solution near a limit
  (hostile input: 18 frames in 840); those frames brake;
- **solver**: one of :data:`pipeline.chain.mpc_solvers.SOLVERS` (DAQP by default: the
  fastest on these problems, ``tools/bench_mpc.py``), given the last plan shifted a frame as
  a start (OSQP and ProxQP use it; DAQP and Clarabel start cold).

The first step's end state is the frame's target configuration. A solve that fails is
counted and every axis brakes toward rest at the cell's full acceleration for the frame (the
plan's 15 % reserve leaves the room); the next frame solves again from there.
What this module does not yet do: the robot stage's collision filter and trajectory limiter
after it, and the commands (`--algo mpc`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.signal import cont2discrete

from aircraft.flight_model import FRAME_DT
from aircraft.sample import AircraftSample
from aircraft.units import G0
from pipeline.chain.mpc_solvers import SOLVERS, QuadraticProgram
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularParams
from robot.model.head_sensing import HeadSensingModel
from robot.model.kinematics import RobotModel

_EYE7 = np.eye(7)

PLAN_ACCELERATION = 0.85
"""The share of each axis's acceleration limit a plan may use."""

STEPS = (FRAME_DT,) * 4 + (0.05,) * 6 + (0.15,) * 6 + (0.3,) * 2
"""The horizon's steps [s]: four frames, then 50, 150 and 300 ms (2.17 s in all)."""


@dataclass(frozen=True, slots=True)
class MpcWeights:
    """sensed: weight of the squared sensed error in threshold units [1/s]; neutral: of the
    squared distance from neutral [1/(m² s) or 1/(rad² s)]; velocity, acceleration: of the
    squared axis velocity and acceleration."""

    sensed: float = 1.0
    neutral: float = 2.0
    velocity: float = 0.2
    acceleration: float = 0.02


@dataclass(frozen=True, slots=True)
class MpcFrame:
    """One frame: the target configuration (7,), the axes' velocity and acceleration there,
    the predicted head specific force and angular velocity (pilot's axes), the solve time
    [s] and whether the solve succeeded."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    f: np.ndarray
    omega: np.ndarray
    solve_s: float
    solved: bool


_REST = np.array((0.0, 0.0, G0, 0.0, 0.0, 0.0))
"""Added to (f, ω): a pilot's vestibular input is the specific force less the 1 g of rest."""


def _vestibular_input(f: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """The vestibular input of a pilot: specific force less the 1 g of rest, body rates."""
    return np.concatenate((f, omega)) + _REST


class JointSpaceMpc:
    """Joint-space cueing for the robot of ``model``; ``steps`` [s] the horizon."""

    def __init__(self, model: RobotModel, weights: MpcWeights = MpcWeights(),
                 vestibular: VestibularParams = DEFAULT_VESTIBULAR,
                 steps: tuple[float, ...] = STEPS, solver: str = "daqp"):
        if abs(steps[0] - FRAME_DT) > 1e-12:
            raise ValueError("the horizon's first step must be the frame")
        self.model = model
        self.solve = SOLVERS[solver]
        self.last_problem: QuadraticProgram | None = None
        self.sensing = HeadSensingModel(model)
        self.weights = weights
        self.steps = np.array(steps)
        cell = model.cell
        self.lower, self.upper = cell.lower, cell.upper
        self.v_max = np.array([a.speed for a in cell.axes])
        self.a_max = np.array([a.acceleration for a in cell.axes])
        self.neutral = cell.neutral
        a_plan = PLAN_ACCELERATION * self.a_max
        longer = np.maximum(self.steps, np.append(self.steps[1:], 0.0))
        self._overshoot = [a_plan * h * h / 8 for h in longer]
        a, b, c, d = vestibular.continuous()
        self._c, self._d = c, d
        self._discrete = {h: cont2discrete((a, b, c, d), h)[:2] for h in set(steps)}
        self._frame = self._discrete[steps[0]]  # the first step is the frame
        self._scale = 1.0 / vestibular.thresholds
        self.failures = 0
        self.reset(cell.neutral)

    def reset(self, q: np.ndarray, first: AircraftSample | None = None) -> None:
        """At rest at q; both pilots' vestibular models settled on ``first`` (at rest if
        None): the simulator pilot's on what the robot's rest gives, 1 g."""
        self.q, self.v = np.array(q, float), np.zeros(7)
        n, steps = self._c.shape[1], len(self.steps)
        self.x_sim = np.zeros(n)
        self.x_ref = self._settled(first)
        self.plan = np.zeros((steps, 7))
        self.failures = 0

    def _settled(self, sample: AircraftSample | None) -> np.ndarray:
        a_d, b_d = self._frame
        if sample is None:
            return np.zeros(a_d.shape[0])
        u = _vestibular_input(np.array((sample.fx, sample.fy, sample.fz)),
                            np.array((sample.p, sample.q, sample.r)))
        return np.linalg.lstsq(np.eye(a_d.shape[0]) - a_d, b_d @ u, rcond=None)[0]

    def step(self, sample: AircraftSample) -> MpcFrame:
        """The next frame toward the sensations of ``sample`` (the aircraft pilot's)."""
        started = time.perf_counter()
        u_ref = _vestibular_input(np.array((sample.fx, sample.fy, sample.fz)),
                                np.array((sample.p, sample.q, sample.r)))
        h_all, n_steps = self.steps, len(self.steps)
        # The nominal trajectory: the last plan's accelerations, shifted a frame.
        nominal_a = np.vstack((self.plan[1:], self.plan[-1:] * 0.0))
        q_nom, v_nom = [self.q], [self.v]
        for h, acc in zip(h_all, nominal_a, strict=True):
            q_nom.append(q_nom[-1] + h * v_nom[-1] + 0.5 * h * h * acc)
            v_nom.append(v_nom[-1] + h * acc)
        nz = 7 * n_steps
        # Affine maps of the decision z = (a_0 .. a_N-1): q_i = q0[i] + Qz[i] z, and so on.
        q_off, v_off = self.q.copy(), self.v.copy()
        q_lin, v_lin = np.zeros((7, nz)), np.zeros((7, nz))
        x_off, x_lin = self.x_sim.copy(), np.zeros((len(self.x_sim), nz))
        x_ref = self.x_ref.copy()
        hessian = np.zeros((nz, nz))
        gradient = np.zeros(nz)
        rows, lows, highs = [], [], []
        w = self.weights
        scale = self._scale
        for i, h in enumerate(h_all):
            cols = slice(7 * i, 7 * i + 7)
            lin = self.sensing.linearised(q_nom[i], v_nom[i], nominal_a[i])
            # y = y0 + Fq (q - qn) + Fv (v - vn) + Fa (a - an), with q, v affine in z.
            y_off = np.concatenate((lin.f, lin.omega))
            jq = np.concatenate((lin.df_dq, lin.domega_dq))
            jv = np.concatenate((lin.df_dv, lin.domega_dv))
            y_off = (y_off + jq @ (q_off - q_nom[i]) + jv @ (v_off - v_nom[i])
                     - np.concatenate((lin.df_da @ nominal_a[i], np.zeros(3))))
            y_lin = jq @ q_lin + jv @ v_lin
            y_lin[:3, cols] += lin.df_da
            u_off = y_off + _REST
            a_d, b_d = self._discrete[h]
            x_off = a_d @ x_off + b_d @ u_off
            x_lin = a_d @ x_lin + b_d @ y_lin
            x_ref = a_d @ x_ref + b_d @ u_ref
            sensed_off = self._c @ x_off + self._d @ u_off
            sensed_lin = self._c @ x_lin + self._d @ y_lin
            reference = self._c @ x_ref + self._d @ u_ref
            error_off = (sensed_off - reference) * scale
            error_lin = sensed_lin * scale[:, None]
            hessian += 2 * h * w.sensed * error_lin.T @ error_lin
            gradient += 2 * h * w.sensed * error_lin.T @ error_off
            # The axes after this step.
            q_off = q_off + h * v_off
            q_lin = q_lin + h * v_lin
            q_lin[:, cols] += 0.5 * h * h * _EYE7
            v_lin = v_lin.copy()
            v_lin[:, cols] += h * _EYE7
            hessian += 2 * h * (w.neutral * q_lin.T @ q_lin + w.velocity * v_lin.T @ v_lin)
            gradient += 2 * h * (w.neutral * q_lin.T @ (q_off - self.neutral)
                                 + w.velocity * v_lin.T @ v_off)
            hessian[cols, cols] += 2 * h * w.acceleration * _EYE7
            rows += [q_lin, v_lin]
            # Between step ends the position is quadratic and can pass a bound by up to
            # a·h²/8: the bounds at a step's end are tightened by that of both its steps.
            room = self._overshoot[i]
            lows += [self.lower + room - q_off, -self.v_max - v_off]
            highs += [self.upper - room - q_off, self.v_max - v_off]
        # At rest at the horizon's end.
        rows.append(v_lin)
        lows.append(-v_off)
        highs.append(-v_off)
        a_plan = PLAN_ACCELERATION * self.a_max
        qp = QuadraticProgram((hessian + hessian.T) / 2, gradient,
                              -np.tile(a_plan, n_steps), np.tile(a_plan, n_steps),
                              np.vstack(rows), np.concatenate(lows), np.concatenate(highs))
        self.last_problem = qp
        try:
            z, solved = self.solve(qp, nominal_a.ravel())
            solved = solved and bool(np.isfinite(z).all())
        except (ValueError, ArithmeticError, RuntimeError):
            solved = False
        if solved:
            self.plan = z.reshape(n_steps, 7)
        else:
            self.failures += 1
            self.plan = np.vstack((self._braking(), np.zeros((n_steps - 1, 7))))
        h = h_all[0]
        a0 = np.clip(self.plan[0], -self.a_max, self.a_max)
        f, omega = self.sensing.at(self.q, self.v, a0)
        u_sim = _vestibular_input(f, omega)
        a_d, b_d = self._frame
        self.x_sim = a_d @ self.x_sim + b_d @ u_sim
        self.x_ref = a_d @ self.x_ref + b_d @ u_ref
        q = self.q + h * self.v + 0.5 * h * h * a0
        self.q = np.clip(q, self.lower, self.upper)
        self.v = np.where(q == self.q, self.v + h * a0, 0.0)  # an axis at its limit stops
        return MpcFrame(self.q.copy(), self.v.copy(), a0, f, omega,
                        time.perf_counter() - started, solved)

    def _braking(self) -> np.ndarray:
        """The acceleration that brings each axis to rest within the frame, within limits."""
        return np.clip(-self.v / FRAME_DT, -self.a_max, self.a_max)

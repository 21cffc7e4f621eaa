"""Inverse kinematics: a desired head (or flange) pose to seven axis positions.

Damped least squares on Pinocchio's frame Jacobian, warm-started from the previous frame:

- the error is the SE(3) logarithm of (current⁻¹ · target) in the frame's own axes;
- the step is weighted so that the track, cheap to move, takes the surge travel;
- a posture term toward the neutral pose acts in the null space of the task: one step a
  solve, at the start, for a start near the target (tracking, frame to frame), so that the
  share of the motion the track takes is a smooth function of the motion (no switch that
  kinks the axes' velocities); on every iteration for a start far from it (a jump);
- the damping grows near the q5 = 0 wrist singularity;
- every iterate is projected onto the working limits, so no result is ever outside them.

An unreachable pose returns the closest configuration found, flagged, with the residual in
millimetres and degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from robot.model.kinematics import RobotModel


def _solve_spd(gram: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """gram⁻¹ · rhs for the damped, symmetric positive definite Gram matrix: LAPACK's
    Cholesky solve, a quarter of numpy's general solve's cost on 6×6."""
    _, solution, info = dposv(gram, rhs)
    return solution if info == 0 else np.linalg.solve(gram, rhs)


@dataclass(frozen=True, slots=True)
class IKResult:
    """q: axis positions (track [m], joints [rad]); reached: the tolerances were met;
    position_error_mm, rotation_error_deg: the residual; iterations used."""

    q: np.ndarray
    reached: bool
    position_error_mm: float
    rotation_error_deg: float
    iterations: int


FAR_TARGET = 1000.0
"""Distance from the cell origin [m] beyond which a target is out of reach of any cell."""


@dataclass(frozen=True, slots=True)
class IKSettings:
    """Tolerances [m], [rad]; damping λ (dimensionless); wrist_zone: |q5| below which the
    damping rises [rad]; track_weight: cost of track motion relative to a joint (below 1:
    the track moves first); posture_gain: pull toward neutral in the null space per iteration."""

    position_tolerance: float = 1e-5
    rotation_tolerance: float = math.radians(0.001)
    max_iterations: int = 60
    damping: float = 1e-4
    wrist_zone: float = math.radians(10.0)
    wrist_damping: float = 0.05
    track_weight: float = 0.2
    posture_gain: float = 0.05
    max_step: float = 0.3
    far_start: float = 0.05
    """Start error [m, or rad] above which the posture pull acts on every iteration (a jump,
    not frame-to-frame tracking)."""


class HeadIK:
    """IK for one frame of ``model`` ('head' or 'flange')."""

    def __init__(self, model: RobotModel, frame: str = "head", settings: IKSettings = IKSettings()):
        self.model = model
        self.frame = frame
        self.settings = settings
        self._fid = model.frame_ids[frame]
        self._lower = model.cell.lower
        self._upper = model.cell.upper
        self._neutral = model.cell.neutral
        weights = np.ones(model.nq)
        weights[0] = settings.track_weight
        self._w_inv = 1.0 / weights  # the diagonal of W⁻¹
        self._eye6 = np.eye(6)
        self._eye_n = np.eye(model.nq)
        self._rhs = np.empty((6, 1 + model.nq))

    def _error(self, q: np.ndarray, target: pin.SE3) -> tuple[np.ndarray, pin.SE3]:
        """The SE(3) error at q (forward kinematics only: a converged solve needs no
        Jacobian) and the relative transform it came from."""
        m, d = self.model.model, self.model.data
        pin.forwardKinematics(m, d, q)
        relative = pin.updateFramePlacement(m, d, self._fid).actInv(target)
        return pin.log6(relative).vector, relative

    def _jacobian(self, q: np.ndarray, relative: pin.SE3) -> np.ndarray:
        m, d = self.model.model, self.model.data
        # computeFrameJacobian reuses the kinematics of the last _error call at this q.
        jac = pin.computeFrameJacobian(m, d, q, self._fid, pin.ReferenceFrame.LOCAL)
        # The log's Jacobian corrects the local Jacobian for large errors.
        return pin.Jlog6(relative) @ jac

    def solve(self, target: np.ndarray, q_start: np.ndarray | None = None,
              track: float | None = None) -> IKResult:
        """Axis positions that put the frame at ``target`` (4×4 in the cell frame), starting
        from ``q_start`` (the neutral pose by default). With ``track`` [m] the carriage stays
        there and only the six joints move. A non-finite target, or one farther than
        :data:`FAR_TARGET` from the cell origin, returns the start unchanged, not reached,
        with an infinite residual."""
        s = self.settings
        lower, upper = self._lower.copy(), self._upper.copy()
        w_inv = self._w_inv
        if track is not None:
            lower[0] = upper[0] = min(max(track, lower[0]), upper[0])
            w_inv = w_inv.copy()
            w_inv[0] = 0.0  # the carriage is held: the step must not count on it
        q = np.minimum(np.maximum(np.array(self._neutral if q_start is None else q_start,
                                           dtype=float), lower), upper)
        # Beyond FAR_TARGET the damped steps overflow before they could tell: not reached.
        if (not np.isfinite(target).all() or not np.isfinite(q).all()
                or np.abs(target[:3, 3]).max() > FAR_TARGET):
            safe = q if np.isfinite(q).all() else np.clip(self._neutral, lower, upper)
            return IKResult(safe, False, math.inf, math.inf, 0)
        target_se3 = pin.SE3(np.ascontiguousarray(target[:3, :3]), np.ascontiguousarray(target[:3, 3]))
        # The start's error, measured once: whether it is a jump, the posture step's Jacobian
        # (from the same kinematics), and the fallback below.
        start_error, relative = self._error(q, target_se3)
        start_pos = float(np.linalg.norm(start_error[:3]))
        start_rot = float(np.linalg.norm(start_error[3:]))
        far = start_pos > s.far_start or start_rot > s.far_start
        start = q
        if not far:
            # Tracking: one null-space posture step, the same law every frame (also when the
            # start already meets the target), and at least one task step after it: accepting
            # the pulled pose whenever it happened to be within tolerance would make the head
            # jitter at tolerance level from frame to frame.
            q = np.minimum(np.maximum(q + self._null_space_pull(q, relative, w_inv), lower),
                           upper)
        # A target whose error is not finite never improves on the start.
        best_q, best_cost, best = q.copy(), math.inf, (math.inf, math.inf)
        # Each pass measures the iterate; all but the last then step from it (so the last
        # step taken is measured too).
        for iteration in range(1, s.max_iterations + 2):
            error, relative = self._error(q, target_se3)
            e = error.tolist()
            pos = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
            rot = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
            cost = pos + rot * 0.5
            if cost < best_cost:
                best_q, best_cost, best = q.copy(), cost, (pos, rot)
            if (pos <= s.position_tolerance and rot <= s.rotation_tolerance
                    and (far or iteration > 1)):
                return IKResult(q, True, pos * 1000, math.degrees(rot), iteration - 1)
            if iteration > s.max_iterations:
                break
            jac = self._jacobian(q, relative)
            jw = jac * w_inv
            gram = jw @ jac.T + self._damping(q) * self._eye6
            if far and (pos > 1e-3 or rot > 1e-3):
                # A jump: the posture pull on every iteration while far from the target (near
                # it, with an axis pressed against a limit, it would fight the last
                # millimetre of the task). One factorisation for the task step and the
                # null-space projector.
                rhs = self._rhs
                rhs[:, 0], rhs[:, 1:] = error, jac
                solved = _solve_spd(gram, rhs)
                pinv = jw.T @ solved[:, 1:]
                pull = w_inv * (s.posture_gain * (self._neutral - q))
                step = jw.T @ solved[:, 0] + (self._eye_n - pinv) @ pull
            else:
                step = jw.T @ _solve_spd(gram, error)
            largest = float(np.abs(step).max())
            if largest > s.max_step:
                step *= s.max_step / largest
            q = np.minimum(np.maximum(q + step, lower), upper)
        if not far:
            # The start itself stays a candidate: a pull clamped at a limit must not leave a
            # failed solve worse than where it began.
            if start_pos + start_rot * 0.5 < best_cost:
                best_q, best = start.copy(), (start_pos, start_rot)
        pos, rot = best
        return IKResult(best_q, pos <= s.position_tolerance and rot <= s.rotation_tolerance,
                        pos * 1000, math.degrees(rot), s.max_iterations)

    def _damping(self, q: np.ndarray) -> float:
        s = self.settings
        wrist = abs(q[5])
        if wrist < s.wrist_zone:
            return s.damping + s.wrist_damping * (1.0 - wrist / s.wrist_zone) ** 2
        return s.damping

    def _null_space_pull(self, q: np.ndarray, relative: pin.SE3, w_inv: np.ndarray) -> np.ndarray:
        """The posture step toward neutral projected into the null space of the task at q
        (weighted, damped): it moves the axes without moving the frame, to first order.
        ``relative`` is the error transform of the last :meth:`_error` call, at this q."""
        jac = self._jacobian(q, relative)
        jw = jac * w_inv
        pinv = jw.T @ _solve_spd(jw @ jac.T + self._damping(q) * self._eye6, jac)
        pull = w_inv * (self.settings.posture_gain * (self._neutral - q))
        return (self._eye_n - pinv) @ pull

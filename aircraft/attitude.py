"""Euler angles ZYX (yaw ψ, then pitch θ, then roll φ), the attitude convention of the
aircraft and of everything robocue orients: the cueing frame, the head cue, the cabin's mount
on the flange, the synthetic and benchmark motions (thesis eq. 3.2). Angles in [rad].

:func:`dcm` maps reference coordinates to body coordinates; :func:`rotation` is its
transpose, the body's orientation in the reference frame, Rz(ψ)·Ry(θ)·Rx(φ).
"""

from __future__ import annotations

import math

import numpy as np


def dcm(phi: float, theta: float, psi: float) -> np.ndarray:
    """Direction cosine matrix body ← reference for roll ``phi``, pitch ``theta`` and yaw
    ``psi`` [rad] (thesis eq. 3.2)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    return np.array([
        [ct * cp, ct * sp, -st],
        [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
        [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
    ])


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Orientation reference ← body, Rz(yaw)·Ry(pitch)·Rx(roll) [rad]: :func:`dcm`
    transposed."""
    return dcm(roll, pitch, yaw).T


def euler(rotation_matrix: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of orientations reference ← body, (3, 3) or (N, 3, 3): the
    inverse of :func:`rotation`, pitch in [−π/2, π/2]."""
    r = np.asarray(rotation_matrix, dtype=float)
    roll = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    pitch = -np.arcsin(np.clip(r[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)

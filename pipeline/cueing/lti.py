"""Discrete linear time-invariant systems run one frame at a time or over a whole series.

:meth:`DiscreteLTI.step` and :meth:`DiscreteLTI.run` perform the same arithmetic in the same
order: one product of the stacked matrix [[C, D], [A, B]] with [x; u] gives y and the next x,
so a streaming stage and a batch run give the same numbers. Continuous models are discretised
with a zero-order hold (the input constant over a frame) or a first-order hold (the input
linear between samples): the washouts and the vestibular models use the first-order hold,
whose outputs are the continuous system's at the sample times with no step at each new
input (their fastest poles lie above the 60 Hz Nyquist frequency).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete


class DiscreteLTI:
    """x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]; dt is the sample period [s]."""

    def __init__(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, dt: float):
        self.a = np.ascontiguousarray(a, dtype=float)
        self.b = np.ascontiguousarray(b, dtype=float)
        self.c = np.ascontiguousarray(c, dtype=float)
        self.d = np.ascontiguousarray(d, dtype=float)
        self.dt = dt
        self.x = np.zeros(self.a.shape[0])
        self._stacked = np.ascontiguousarray(np.block([[self.c, self.d], [self.a, self.b]]))
        self._ny = self.c.shape[0]

    @classmethod
    def from_continuous(cls, a, b, c, d, dt: float, method: str = "zoh") -> "DiscreteLTI":
        """The continuous system (a, b, c, d) discretised at ``dt`` [s]: "zoh" (the input
        held over each step) or "foh" (the input linear between samples)."""
        ad, bd, cd, dd, _ = cont2discrete((np.atleast_2d(a), np.atleast_2d(b), np.atleast_2d(c),
                                           np.atleast_2d(d)), dt, method=method)
        return cls(ad, bd, cd, dd, dt)

    @property
    def inputs(self) -> int:
        return self.b.shape[1]

    @property
    def outputs(self) -> int:
        return self.c.shape[0]

    def steady_state(self, u: np.ndarray) -> np.ndarray:
        """The state that a constant input u holds still: (I - A) x = B u."""
        n = self.a.shape[0]
        try:
            return np.linalg.solve(np.eye(n) - self.a, self.b @ u)
        except np.linalg.LinAlgError:
            # A pure integrator: the smallest state that holds still.
            return np.linalg.lstsq(np.eye(n) - self.a, self.b @ u, rcond=None)[0]

    def reset(self, u0: np.ndarray | None = None) -> None:
        """Starts at rest, or in the steady state of the constant input ``u0``."""
        self.x = np.zeros(self.a.shape[0]) if u0 is None else self.steady_state(np.asarray(u0, float))

    def step(self, u: np.ndarray) -> np.ndarray:
        """Output for input u at this frame; then advances the state one frame."""
        result = self._stacked @ np.concatenate((self.x, u))
        self.x = result[self._ny:]
        return result[:self._ny]

    def run(self, u: np.ndarray) -> np.ndarray:
        """Outputs (N, outputs) for inputs u (N, inputs), from the current state; the state
        advances past the last input, exactly as N calls of :meth:`step` would leave it."""
        u = np.asarray(u, dtype=float)
        n, nx, ny = len(u), self.a.shape[0], self._ny
        m = self._stacked
        xu = np.empty((n, nx + u.shape[1]))
        xu[:, nx:] = u
        outputs = np.empty((n, ny))
        x = self.x
        for k in range(n):
            xu[k, :nx] = x
            result = m @ xu[k]
            outputs[k] = result[:ny]
            x = result[ny:]
        self.x = x
        return outputs

    def dc_gain(self) -> np.ndarray:
        """Steady-state gain from input to output, (outputs, inputs)."""
        n = self.a.shape[0]
        return self.c @ np.linalg.solve(np.eye(n) - self.a, self.b) + self.d

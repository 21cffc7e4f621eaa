"""Compiled loops for the genetic algorithm's population evaluation (numba): the few
recursions that cannot be vectorised over time.

- :func:`sos_batch`: every candidate's cascade of biquads (its own coefficients) on the same
  input, transposed direct form II, as ``scipy.signal.sosfilt`` does it one filter at a time;
- :func:`rate_limit_batch`: the tilt coordinator's rate limit on a batch of targets.

Compiled on first use and cached on disk in the user's cache folder (``NUMBA_CACHE_DIR``,
else ``$XDG_CACHE_HOME/robocue/numba`` or ``~/.cache/robocue/numba``), never in the source tree.
"""

from __future__ import annotations

import os
from pathlib import Path

import numba
import numpy as np

if not numba.config.CACHE_DIR:  # before the cached functions are defined
    numba.config.CACHE_DIR = str(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
                                 / "robocue" / "numba")


@numba.njit(cache=True)
def sos_batch(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """sos (P, sections, 6) as b0 b1 b2 a0 a1 a2 with a0 = 1; x (N,): outputs (P, N)."""
    count, sections = sos.shape[0], sos.shape[1]
    n = x.shape[0]
    out = np.empty((count, n))
    for p in range(count):
        z1 = np.zeros(sections)
        z2 = np.zeros(sections)
        for k in range(n):
            value = x[k]
            for s in range(sections):
                b0, b1, b2 = sos[p, s, 0], sos[p, s, 1], sos[p, s, 2]
                a1, a2 = sos[p, s, 4], sos[p, s, 5]
                y = b0 * value + z1[s]
                z1[s] = b1 * value - a1 * y + z2[s]
                z2[s] = b2 * value - a2 * y
                value = y
            out[p, k] = value
    return out


@numba.njit(cache=True)
def rate_limit_batch(target: np.ndarray, step: float) -> np.ndarray:
    """Each row of ``target`` (P, N) followed from zero by at most ``step`` per sample."""
    count, n = target.shape
    out = np.empty((count, n))
    for p in range(count):
        value = 0.0
        for k in range(n):
            change = target[p, k] - value
            if change > step:
                change = step
            elif change < -step:
                change = -step
            value += change
            out[p, k] = value
    return out

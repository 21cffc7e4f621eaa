"""The QP solvers the joint-space MPC can use, one interface: minimise ½ zᵀHz + gᵀz subject
to lower ≤ z ≤ upper (the simple bounds) and rows_lower ≤ A z ≤ rows_upper, from a warm start.

OSQP (ADMM, sparse), DAQP (dual active set, dense), ProxQP (proximal augmented Lagrangian,
dense, from proxsuite) and Clarabel (interior point, sparse); `tools/bench_mpc.py` measures
them on the MPC's own problems.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class QuadraticProgram:
    """H (n, n) symmetric positive definite, g (n,), simple bounds (n,), the constraint rows
    A (m, n) and their bounds (m,); an equality where a row's lower bound is its upper."""

    hessian: np.ndarray
    gradient: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    rows: np.ndarray
    rows_lower: np.ndarray
    rows_upper: np.ndarray

    def objective(self, z: np.ndarray) -> float:
        return float(0.5 * z @ self.hessian @ z + self.gradient @ z)

    def violation(self, z: np.ndarray) -> float:
        """The largest constraint violation of z."""
        rows = self.rows @ z
        return float(max(np.max(self.lower - z, initial=0.0), np.max(z - self.upper, initial=0.0),
                         np.max(self.rows_lower - rows, initial=0.0),
                         np.max(rows - self.rows_upper, initial=0.0)))


def solve_osqp(qp: QuadraticProgram, start: np.ndarray) -> tuple[np.ndarray, bool]:
    import osqp
    from scipy import sparse

    n = len(qp.gradient)
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(np.triu(qp.hessian)), qp.gradient,
                 sparse.csc_matrix(np.vstack((np.eye(n), qp.rows))),
                 np.concatenate((qp.lower, qp.rows_lower)), np.concatenate((qp.upper, qp.rows_upper)),
                 verbose=False, eps_abs=1e-6, eps_rel=1e-6, max_iter=4000, polishing=True)
    solver.warm_start(x=start)
    result = solver.solve()
    return result.x, result.info.status_val in (1, 2)


_DAQP_INF = 1e30  # DAQP's infinity


def solve_daqp(qp: QuadraticProgram, start: np.ndarray) -> tuple[np.ndarray, bool]:
    import daqp

    m = len(qp.rows_lower)
    sense = np.zeros(len(qp.gradient) + m, dtype=np.int32)
    sense[len(qp.gradient):][qp.rows_lower == qp.rows_upper] = 5  # equality (DAQP's flag)
    upper = np.minimum(np.concatenate((qp.upper, qp.rows_upper)), _DAQP_INF)
    lower = np.maximum(np.concatenate((qp.lower, qp.rows_lower)), -_DAQP_INF)
    x, _, exitflag, _ = daqp.solve(np.ascontiguousarray(qp.hessian), qp.gradient,
                                   np.ascontiguousarray(qp.rows), upper, lower, sense)
    return np.asarray(x), exitflag >= 1


def solve_proxqp(qp: QuadraticProgram, start: np.ndarray) -> tuple[np.ndarray, bool]:
    from proxsuite import proxqp

    n, m = len(qp.gradient), len(qp.rows_lower)
    solver = proxqp.dense.QP(n, 0, m, True)  # with box constraints
    solver.settings.eps_abs = 1e-7
    solver.settings.initial_guess = proxqp.InitialGuess.WARM_START
    solver.init(qp.hessian, qp.gradient, None, None, qp.rows, qp.rows_lower, qp.rows_upper,
                qp.lower, qp.upper)
    solver.solve(start, None, None)
    return solver.results.x.copy(), solver.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED


def solve_clarabel(qp: QuadraticProgram, start: np.ndarray) -> tuple[np.ndarray, bool]:
    import clarabel
    from scipy import sparse

    n = len(qp.gradient)
    equal = qp.rows_lower == qp.rows_upper
    rows = [qp.rows[equal], np.eye(n), -np.eye(n), qp.rows[~equal], -qp.rows[~equal]]
    bounds = [qp.rows_upper[equal], qp.upper, -qp.lower, qp.rows_upper[~equal], -qp.rows_lower[~equal]]
    # Clarabel's cones take finite bounds only: an infinite one is no constraint.
    finite = [np.isfinite(b) for b in bounds]
    rows = [r[f] for r, f in zip(rows, finite, strict=True)]
    bounds = [b[f] for b, f in zip(bounds, finite, strict=True)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sparse.csc_matrix(np.triu(qp.hessian)), qp.gradient,
                                    sparse.csc_matrix(np.vstack(rows)), np.concatenate(bounds),
                                    [clarabel.ZeroConeT(int(equal.sum())),
                                     clarabel.NonnegativeConeT(sum(len(b) for b in bounds[1:]))],
                                    settings)
    result = solver.solve()
    return np.array(result.x), str(result.status) == "Solved"


SOLVERS = {"daqp": solve_daqp, "osqp": solve_osqp, "proxqp": solve_proxqp,
           "clarabel": solve_clarabel}

"""The MPC's clearance rows against the distances they stand for: a row's linearised distance
at a perturbed plan is FCL's distance at the point it describes."""

import numpy as np
import pytest

from pipeline.mpc.clearance import MpcClearance
from robot.cell import load_cell
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.motion.trajectory import LIMIT_SHARE
from robot.speed_window import stopping_offset

H = 1 / 60


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def _stop(cell, q, v, a):
    return np.clip([x + stopping_offset(vj, aj, LIMIT_SHARE * ax.acceleration,
                                        LIMIT_SHARE * ax.jerk)
                    for x, vj, aj, ax in zip(q, v, a, cell.axes, strict=True)],
                   cell.lower, cell.upper)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_stop_row_is_the_distance_at_the_stop_point_it_describes(model, seed):
    """One step of acceleration z from a moving state: each row's G z − low + required is
    the linearised distance at the stop point of (q + h v + h²z/2, v + h z, z); for z near
    the nominal it matches FCL's distance there to second order."""
    cell = model.cell
    rng = np.random.default_rng(0)  # a state whose stop point swings the cabin down
    speed = np.array([a.speed for a in cell.axes])
    accel = np.array([a.acceleration for a in cell.axes])
    q = cell.neutral + rng.uniform(-0.05, 0.05, 7)
    v = rng.uniform(-0.4, 0.4, 7) * speed
    a_n = rng.uniform(-0.5, 0.5, 7) * accel
    clearance = MpcClearance(CollisionFilter(model))
    q_end = (q + H * v, 0.5 * H * H * np.eye(7))
    v_end = (v, H * np.eye(7))
    nominal = (q_end[0] + q_end[1] @ a_n, v + H * a_n, a_n)
    rows, low = clearance.stop_rows([nominal], [q_end], [v_end], [np.eye(7)])
    assert len(rows) > 0
    check = CollisionFilter(model)
    stop_n = _stop(cell, *nominal)
    # The rows are the pairs near the nominal stop point that some axis moves, in order.
    d_n, g_n = check.separation_gradients(stop_n)
    pairs = np.flatnonzero((d_n < clearance.required + 0.5) & (np.linalg.norm(g_n, axis=1) > 1e-3))
    assert len(rows) == len(pairs)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        z = a_n + rng.uniform(-0.02, 0.02, 7) * accel
        stop = _stop(cell, q_end[0] + q_end[1] @ z, v + H * z, z)
        true = check.separations(stop)[pairs]
        predicted = rows @ z - low + clearance.required
        assert np.allclose(predicted, true, atol=2e-3), (predicted, true)

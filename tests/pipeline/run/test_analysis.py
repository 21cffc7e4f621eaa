"""What a flown run amounts to: the delivered setpoints measured against the obstacles."""

import math
from types import SimpleNamespace

import numpy as np

from pipeline.run.analysis import near_obstacles
from robot.cell import load_cell
from robot.model.clearance_anchor import chain_levers
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel


def test_closest_approach_to_an_obstacle_is_over_every_setpoint():
    """Setpoints that sway by the neutral pose and, for one frame, dip toward the track (its
    closest setpoint not one of every 50th): the closest approach and the count inside the
    margin are those of every setpoint measured, the approach to within the filter's
    distance tolerance."""
    cell = load_cell()
    model = RobotModel(cell)
    collision = CollisionFilter(model)
    s = np.linspace(0.0, 1.0, 2400)
    q = np.tile(cell.neutral, (len(s), 1))
    q[:, 1] += 0.05 * np.sin(2 * math.pi * 3 * s)
    q[:, 2] += math.radians(23.0) * np.exp(-(((np.arange(len(s)) - 1237) / 6.0) ** 2))
    frames = [SimpleNamespace(motion=SimpleNamespace(command=SimpleNamespace(positions=q[k:k + 4])))
              for k in range(0, len(q), 4)]
    distances = np.array([collision.clearance(x).distance for x in q])
    assert int(np.argmin(distances)) % 50 != 0
    assert collision.margin < distances.min() < distances[::50].min() - 0.05
    inside, closest = near_obstacles(collision, chain_levers(model), frames)
    assert inside == 0
    assert distances.min() <= closest <= distances.min() + collision.DISTANCE_TOLERANCE
    q[1236:1239, 2] += math.radians(8.0)  # the frames share q: the dip goes into the margin
    inside, closest = near_obstacles(collision, chain_levers(model), frames)
    distances = np.array([collision.clearance(x).distance for x in q])
    assert inside == int(np.sum(distances < collision.margin)) > 0
    assert distances.min() <= closest <= distances.min() + collision.DISTANCE_TOLERANCE

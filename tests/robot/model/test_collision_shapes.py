"""The collision filter's moving shapes: a capsule posed along its segment."""

import numpy as np
import pytest

from robot.model.collision_shapes import segment_pose


def test_a_capsule_is_posed_along_its_segment_by_a_rotation():
    """For segments in every direction (along the axes, near x where the helper axis
    changes, random): a proper rotation whose z axis runs from a to b, the midpoint, the
    length; a segment of no length is posed by the identity at its point."""
    rng = np.random.default_rng(2)
    directions = [*np.eye(3), *-np.eye(3), np.array([0.95, 0.3, 0.1]),
                  np.array([-0.89, 0.2, -0.4]), *rng.normal(size=(40, 3))]
    for d in directions:
        a = rng.normal(size=3)
        b = a + d * rng.uniform(0.1, 3.0)
        rotation, middle, length = segment_pose(a, b)
        assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
        assert np.allclose(rotation[:, 2], (b - a) / np.linalg.norm(b - a), atol=1e-12)
        assert np.allclose(middle, (a + b) / 2) and length == pytest.approx(np.linalg.norm(b - a))
    point = np.array([0.3, -1.0, 2.0])
    rotation, middle, length = segment_pose(point, point.copy())
    assert np.array_equal(rotation, np.eye(3)) and np.array_equal(middle, point) and length == 0.0

"""The neutral pose against the cell's own collision model: every motion starts and ends
there, and the collision filter takes it as its first safe configuration (a filter started
in collision can only hold the robot where it is). A cell file whose neutral pose collides
or comes inside the collision margin is refused on load, naming the pair and the distance.
"""

from __future__ import annotations

from pathlib import Path

from robot.cell import Cell, load_cell
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel


def neutral_problem(cell: Cell) -> str | None:
    """None when ``cell``'s neutral pose keeps the collision margin, else why not."""
    clearance = CollisionFilter(RobotModel(cell)).clearance(cell.neutral)
    margin = cell.collision.margin
    if clearance.distance >= margin:
        return None
    first, second = clearance.pair
    # FCL reports objects in contact as -1, without a penetration depth.
    where = ("intersect" if clearance.distance < 0 else
             f"are {clearance.distance:.3f} m apart, inside the {margin:g} m margin")
    return f"the neutral pose is in collision: {first} and {second} {where}"


def load_checked_cell(path: Path | None = None) -> Cell:
    """The cell at ``path`` (the shipped cell by default), its neutral pose checked."""
    return load_cell(path, check_neutral=neutral_problem)

"""The cell description: the shipped cell loads; a malformed one names the key."""

import math

import pytest

from robot.cell import DEFAULT_CELL, load_cell
from robot.errors import CellConfigError
from robot.model.neutral_check import load_checked_cell


def test_shipped_cell():
    cell = load_cell()
    assert cell.name == "ABB IRB 7600-500/2.55"
    assert len(cell.dh) == 6 and len(cell.axes) == 7
    assert cell.axes[3].working == pytest.approx((math.radians(-180), math.radians(40)))
    assert cell.axes[0].working == pytest.approx((0.0, 1.0))
    assert cell.axes[0].speed == pytest.approx(1.5)
    assert cell.axes[6].speed == pytest.approx(math.radians(160))


@pytest.mark.parametrize("old, new, message", [
    ("speed_dps = [75, 50, 55, 100, 100, 160]", "speed_dps = [75, 50, 55, 100, 100]",
     "joints.speed_dps: expected an array of 6 numbers"),
    ("[-180, 40]", "[-180, 70]", r"joint 3: \[-180.0, 70.0\] is outside the hardware limits"),
    ("neutral_mm = 500", "neutral_mm = 5000", "track.neutral_mm: 5000 is outside the usable range"),
    ("joints_deg = [0.0, 10.0, -10.0, 0.0, 45.0, 0.0]", "joints_deg = [0.0, 10.0, -10.0, 0.0, 95.0, 0.0]",
     "neutral.joints_deg: joint 5: 95° is outside its working limits"),
    ("head_xyz_m", "head_xyz", "cabin.head_xyz_m: missing"),
    ("usable_range_mm = [0, 1000]", "usable_range_mm = [1000, 0]", "the minimum must be below"),
])
def test_malformed_cell_names_the_key(tmp_path, old, new, message):
    text = DEFAULT_CELL.read_text()
    assert old in text
    path = tmp_path / "cell.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(CellConfigError, match=message):
        load_cell(path)


@pytest.mark.parametrize("q2, message", [
    (40.0, r"neutral.joints_deg: the neutral pose is in collision: track and cabin intersect"),
    (35.0, r"neutral.joints_deg: the neutral pose is in collision: track and cabin are 0.043 m "
           r"apart, inside the 0.05 m margin"),
], ids=("in contact", "inside the margin"))
def test_neutral_pose_in_collision_names_the_pair(tmp_path, q2, message):
    """A neutral pose in collision, or inside the margin, is refused on load: the motion
    starts and ends there, and the collision filter takes it as safe."""
    old = "joints_deg = [0.0, 10.0, -10.0, 0.0, 45.0, 0.0]"
    path = tmp_path / "cell.toml"
    path.write_text(DEFAULT_CELL.read_text().replace(old, old.replace("10.0,", f"{q2},", 1)))
    with pytest.raises(CellConfigError, match=message) as info:
        load_checked_cell(path)
    assert str(info.value).startswith(f"{path}:") and "\n" not in str(info.value)

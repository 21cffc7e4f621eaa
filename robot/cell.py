"""The cell description: robot kinematics and limits, track, cabin, head point, neutral pose.

Loaded from TOML (``robot/data/irb7600-cell.toml`` by default) into typed values, validated
with errors that name the file, the key and the line. Inside the program angles are in
[rad], lengths in [m]; the file uses degrees and millimetres where people do.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from aircraft.attitude import rotation
from aircraft.toml_table import Table, load_toml
from robot.errors import CellConfigError

DEFAULT_CELL = Path(str(resources.files("robot") / "data" / "irb7600-cell.toml"))


@dataclass(frozen=True, slots=True)
class DHRow:
    """Standard Denavit-Hartenberg parameters of one link: a, d [m]; alpha, offset [rad]."""

    a: float
    alpha: float
    d: float
    offset: float

    def transform(self, theta: float) -> np.ndarray:
        """T = Rz(θ + offset)·Tz(d)·Tx(a)·Rx(α) as a 4×4 matrix."""
        ct, st = math.cos(theta + self.offset), math.sin(theta + self.offset)
        ca, sa = math.cos(self.alpha), math.sin(self.alpha)
        return np.array([
            [ct, -st * ca, st * sa, self.a * ct],
            [st, ct * ca, -ct * sa, self.a * st],
            [0.0, sa, ca, self.d],
            [0.0, 0.0, 0.0, 1.0],
        ])


@dataclass(frozen=True, slots=True)
class AxisLimits:
    """Limits of one axis: hardware and working (software) position range, speed,
    acceleration, jerk. Revolute axes in [rad], [rad/s]...; the track in [m], [m/s]..."""

    hardware: tuple[float, float]
    working: tuple[float, float]
    speed: float
    acceleration: float
    jerk: float


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A fixed box of the scene: center and size [m] in the cell frame (axis-aligned)."""

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class CollisionGeometry:
    """margin [m]; link_radii: capsule radii of base, upper arm, elbow, forearm, wrist [m];
    cabin box center and size in the cabin frame [m]; pilot sphere radius [m]; obstacles;
    base_stands_on: names of the obstacles the base is not checked against (it rests on them)."""

    margin: float
    link_radii: tuple[float, ...]
    cabin_center: tuple[float, float, float]
    cabin_size: tuple[float, float, float]
    pilot_radius: float
    obstacles: tuple[Obstacle, ...]
    base_stands_on: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class Cell:
    """A motion cell. axes: the track first, then joints 1..6. neutral: the neutral
    configuration (track [m], joints [rad]). mount: cabin frame relative to the flange and
    head: head point in the cabin frame, both 4×4 / (3,) in [m]."""

    name: str
    dh: tuple[DHRow, ...]
    axes: tuple[AxisLimits, ...]
    track_neutral: float
    neutral: np.ndarray
    mount: np.ndarray
    head: np.ndarray
    collision: CollisionGeometry
    source: str

    @property
    def lower(self) -> np.ndarray:
        """Working lower limits of the seven axes (track [m], joints [rad])."""
        return np.array([a.working[0] for a in self.axes])

    @property
    def upper(self) -> np.ndarray:
        return np.array([a.working[1] for a in self.axes])


def _check_pair(t: Table, key: str, pair: object, lo: float, hi: float) -> tuple[float, float]:
    if not isinstance(pair, list) or len(pair) != 2:
        raise t.error(key, f"expected [min, max], got {pair!r}")
    for v in pair:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise t.error(key, f"{v!r} is outside the allowed range [{lo:g}, {hi:g}]")
    if not pair[0] < pair[1]:
        raise t.error(key, f"{pair}: the minimum must be below the maximum")
    return float(pair[0]), float(pair[1])


def _pair(t: Table, key: str, lo: float, hi: float) -> tuple[float, float]:
    """A [min, max] range."""
    return _check_pair(t, key, t.raw(key), lo, hi)


def _pairs(t: Table, key: str, n: int, lo: float, hi: float) -> list[tuple[float, float]]:
    """``n`` [min, max] ranges."""
    value = t.raw(key)
    if not isinstance(value, list) or len(value) != n:
        raise t.error(key, f"expected {n} ranges [min, max]")
    return [_check_pair(t, key, pair, lo, hi) for pair in value]


def load_cell(path: Path | None = None,
              check_neutral: Callable[[Cell], str | None] | None = None) -> Cell:
    """The cell described by the TOML file at ``path`` (the shipped cell by default).
    ``check_neutral`` judges the neutral pose of the cell (None when it is fine, else why
    not): its answer is reported against the file's ``neutral.joints_deg`` line
    (:func:`robot.model.neutral_check.load_checked_cell` checks it against the collision model)."""
    path = Path(path) if path is not None else DEFAULT_CELL
    root = load_toml(path, error=CellConfigError)
    rad = math.radians
    robot = root.table("robot")
    name = robot.string("model")
    rows = []
    for t in robot.tables("dh"):
        rows.append(DHRow(t.number("a_m", -10, 10), rad(t.number("alpha_deg", -360, 360)),
                          t.number("d_m", -10, 10), rad(t.number("offset_deg", -360, 360))))
        t.finish()
    if len(rows) != 6:
        raise robot.error("dh", f"expected 6 links, got {len(rows)}")
    robot.finish()

    j = root.table("joints")
    hardware = _pairs(j, "hardware_limits_deg", 6, -720, 720)
    working = _pairs(j, "optimised_limits_deg", 6, -720, 720)
    speed = j.numbers("speed_dps", 6, 1e-3, 1000)
    accel = j.numbers("acceleration_dps2", 6, 1e-3, 100000)
    jerk = j.numbers("jerk_dps3", 6, 1e-3, 1e7)
    j.finish()
    for k, (hw, wk) in enumerate(zip(hardware, working, strict=True)):
        if wk[0] < hw[0] or wk[1] > hw[1]:
            raise j.error("optimised_limits_deg",
                          f"joint {k + 1}: {list(wk)} is outside the hardware limits {list(hw)}")

    tr = root.table("track")
    tr_hw = _pair(tr, "hardware_range_mm", -1e6, 1e6)
    tr_use = _pair(tr, "usable_range_mm", -1e6, 1e6)
    neutral_mm = tr.number("neutral_mm", -1e6, 1e6)
    track = AxisLimits((tr_hw[0] / 1000, tr_hw[1] / 1000), (tr_use[0] / 1000, tr_use[1] / 1000),
                       tr.number("speed_mm_s", 1e-3, 1e5) / 1000,
                       tr.number("acceleration_mm_s2", 1e-3, 1e6) / 1000,
                       tr.number("jerk_mm_s3", 1e-3, 1e8) / 1000)
    if tr_use[0] < tr_hw[0] or tr_use[1] > tr_hw[1]:
        raise tr.error("usable_range_mm", "is outside the hardware range")
    if not tr_use[0] <= neutral_mm <= tr_use[1]:
        raise tr.error("neutral_mm", f"{neutral_mm:g} is outside the usable range {list(tr_use)}")
    tr.finish()

    cab = root.table("cabin")
    roll, pitch, yaw = (rad(v) for v in cab.numbers("mount_rpy_deg", 3, -360, 360))
    mount = np.eye(4)
    mount[:3, :3] = rotation(roll, pitch, yaw)
    mount[:3, 3] = cab.numbers("mount_xyz_m", 3, -10, 10)
    head = np.array(cab.numbers("head_xyz_m", 3, -10, 10))
    cab.finish()

    neu = root.table("neutral")
    neutral_deg = neu.numbers("joints_deg", 6, -720, 720)
    neu.finish()
    axes = (track, *(AxisLimits((rad(h[0]), rad(h[1])), (rad(w[0]), rad(w[1])), rad(v), rad(a),
                                rad(jk))
                     for h, w, v, a, jk in zip(hardware, working, speed, accel, jerk, strict=True)))
    neutral = np.array([neutral_mm / 1000, *(rad(v) for v in neutral_deg)])
    for k in range(1, 7):
        lo, hi = axes[k].working
        if not lo <= neutral[k] <= hi:
            raise neu.error("joints_deg", f"joint {k}: {neutral_deg[k - 1]:g}° is outside its "
                            f"working limits [{math.degrees(lo):g}, {math.degrees(hi):g}]")
    col = root.table("collision")
    obstacles = []
    for t in col.tables("obstacle"):
        obstacles.append(Obstacle(t.string("name"), t.numbers("center_m", 3, -1e3, 1e3),
                                  t.numbers("size_m", 3, 1e-3, 1e3)))
        t.finish()
    geometry = CollisionGeometry(
        margin=col.number("margin_m", 0.0, 1.0),
        link_radii=col.numbers("link_radii_m", 5, 0.01, 2.0),
        cabin_center=col.numbers("cabin_center_m", 3, -10, 10),
        cabin_size=col.numbers("cabin_size_m", 3, 0.01, 10),
        pilot_radius=col.number("pilot_radius_m", 0.01, 2.0),
        obstacles=tuple(obstacles),
        base_stands_on=tuple(col.raw("base_stands_on", [])),
    )
    obstacle_names = {o.name for o in obstacles}
    for carrier in geometry.base_stands_on:
        if carrier not in obstacle_names:
            raise col.error("base_stands_on", f"'{carrier}' is not an obstacle")
    col.finish()
    root.finish()
    cell = Cell(name, tuple(rows), axes, neutral_mm / 1000, neutral, mount, head, geometry,
                str(path))
    problem = check_neutral(cell) if check_neutral is not None else None
    if problem is not None:
        raise neu.error("joints_deg", problem)
    return cell

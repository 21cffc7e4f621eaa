"""The OMCT of an algorithm (:mod:`pipeline.cueing.omct`), measured twice: on the cueing
stage's output (the head cue the washout asks for) and on what the robot delivers (each cue
through the robot motion stage, IK, collision filter and Ruckig, and the head's motion from
the forward kinematics of the commanded 4 ms setpoints, :mod:`robot.model.head_motion`)."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from pipeline.cueing import omct
from pipeline.cueing.stage import CueingStage, CueSeries
from robot.model.head_motion import head_motion
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


@dataclass(frozen=True, slots=True)
class OmctPoint:
    """One frequency [rad/s] of one test: the cue's response and the delivered one (None when
    the robot was left out); ``tilt_limited``: the tilt coordinator's rate or acceleration
    limit bound during the fitted periods, so the point measures the limiter's non-linear
    response as much as the washout's."""

    omega: float
    cue: omct.Response
    delivered: omct.Response | None
    tilt_limited: bool


@dataclass(frozen=True)
class OmctResult:
    """The tests of one algorithm, each a list of points in the order of the frequencies."""

    algorithm: str
    amplitudes: dict[str, float]
    tests: dict[str, list[OmctPoint]]

    def at(self, test: str, omega: float = 1.0) -> OmctPoint:
        return min(self.tests[test], key=lambda p: abs(p.omega - omega))

    def to_json(self) -> dict:
        """Plain data: the algorithm, the amplitudes, the class boundaries, and per test its
        points and the fidelity class at 1 rad/s (direct tests only) of the cue and of the
        delivered motion."""
        tests = {}
        for name, points in self.tests.items():
            entry: dict = {"points": [asdict(p) for p in points]}
            if name in omct.DIRECT and any(abs(p.omega - 1.0) < 1e-9 for p in points):
                point = self.at(name)
                entry["fidelity_at_1_rad_s"] = {
                    "cue": point.cue.fidelity,
                    "delivered": point.delivered.fidelity if point.delivered else None}
            tests[name] = entry
        return json.loads(json.dumps({"algorithm": self.algorithm, "amplitudes": self.amplitudes,
                                      "boundaries": omct.BOUNDARIES, "tests": tests}))


def _tilt_limited(series: CueSeries, stage: CueingStage, start: float) -> bool:
    """Whether the tilt ran at its rate or acceleration limit after ``start`` [s]."""
    keep = series.t >= start - 1e-9
    rates = series.tilt_rate[keep]
    tilt = stage.tilt
    accelerations = np.diff(rates, axis=0) / stage.dt
    return bool(np.abs(rates).max(initial=0.0) >= tilt.rate_limit * (1 - 1e-9)
                or np.abs(accelerations).max(initial=0.0) >= tilt.acceleration_limit * (1 - 1e-6))


def delivered_response(test: omct.OmctTest, omega: float, series: CueSeries,
                       model: RobotModel) -> omct.Response:
    """The response of the head motion the robot delivers for ``series``."""
    stage = RobotMotionStage(model)
    times, positions = [], []
    for k in range(len(series)):
        if series.joints is not None:
            command = stage.step_joints(float(series.t[k]), series.joints[k]).command
        else:
            command = stage.step(float(series.t[k]), series.position[k],
                                 series.cue(k).rotation()).command
        times.extend(command.t + j * command.cycle for j in range(len(command)))
        positions.append(command.positions)
    motion = head_motion(model, np.array(times), np.vstack(positions))
    return omct.respond(test, omega, motion.t, motion.specific_force, motion.body_rates,
                        motion.attitude)


def run_omct(algorithm: str, make_stage: Callable[[], CueingStage], model: RobotModel | None,
             tests: tuple[str, ...] = omct.TEST_NAMES,
             frequencies: tuple[float, ...] = omct.FREQUENCIES,
             progress: Callable[[str, float], None] | None = None) -> OmctResult:
    """Every test of ``tests`` at every frequency [rad/s] through a fresh stage from
    ``make_stage``; through the robot of ``model`` too unless it is None.
    ``progress(test, omega)`` is called after each point."""
    results: dict[str, list[OmctPoint]] = {}
    for name in tests:
        test = omct.omct_test(name)
        points = []
        for omega in frequencies:
            stage = make_stage()
            series = stage.run(omct.samples(test, omega))
            cue = omct.respond(test, omega, series.t, series.f_simulator,
                               series.omega_simulator, series.attitude)
            delivered = None if model is None else delivered_response(test, omega, series, model)
            limited = (not stage.plans_joints  # the MPC has no tilt coordinator to limit
                       and _tilt_limited(series, stage, omct.measured_from(omega)))
            points.append(OmctPoint(omega, cue, delivered, limited))
            if progress is not None:
                progress(name, omega)
        results[name] = points
    return OmctResult(algorithm, dict(omct.AMPLITUDES), results)

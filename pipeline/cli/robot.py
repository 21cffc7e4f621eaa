"""The robot commands: ``robocue robot fk`` and ``robot ik`` (kinematics for people and
scripts) and ``robocue workspace``."""

from __future__ import annotations

import argparse
import json
import math
import warnings
from pathlib import Path

import numpy as np

from aircraft.output_path import check_outputs
from pipeline.cli.options import Parser, add_cell, add_cueing, cueing_config, finite, in_range


def _cmd_robot_fk(args: argparse.Namespace) -> int:
    from scipy.spatial.transform import Rotation

    from robot.model.kinematics import RobotModel
    from robot.model.neutral_check import load_checked_cell

    cell = load_checked_cell(args.cell)
    track = cell.track_neutral if args.track is None else args.track / 1000
    q = np.array([track, *(math.radians(v) for v in args.joints)])
    pose = RobotModel(cell).pose(q, args.frame)
    rotation = Rotation.from_matrix(pose[:3, :3])
    x, y, z, w = rotation.as_quat()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock at pitch ±90°: the roll is then set to 0
        yaw, pitch, roll = rotation.as_euler("ZYX", degrees=True)
    print(json.dumps({
        "frame": args.frame, "track_mm": track * 1000, "joints_deg": list(args.joints),
        "position_mm": (pose[:3, 3] * 1000).tolist(),
        "quaternion_wxyz": [w, x, y, z],
        "euler_zyx_deg": {"yaw": yaw, "pitch": pitch, "roll": roll},
    }, indent=2))
    return 0


def _cmd_robot_ik(args: argparse.Namespace) -> int:
    from aircraft.attitude import rotation as zyx_rotation
    from robot.errors import UnreachablePose
    from robot.model.kinematics import RobotModel
    from robot.model.neutral_check import load_checked_cell
    from robot.motion.ik import HeadIK

    cell = load_checked_cell(args.cell)
    x, y, z, roll, pitch, yaw = args.pose
    target = np.eye(4)
    target[:3, :3] = zyx_rotation(*np.radians((roll, pitch, yaw)))
    target[:3, 3] = np.array((x, y, z)) / 1000
    result = HeadIK(RobotModel(cell), args.frame).solve(
        target, track=None if args.track is None else args.track / 1000)
    if not result.reached:
        raise UnreachablePose(result.position_error_mm, result.rotation_error_deg)
    print(json.dumps({
        "frame": args.frame, "track_mm": result.q[0] * 1000,
        "joints_deg": [math.degrees(v) for v in result.q[1:]],
        "residual_mm": result.position_error_mm, "residual_deg": result.rotation_error_deg,
        "iterations": result.iterations,
    }, indent=2))
    return 0


def _cmd_workspace(args: argparse.Namespace) -> int:
    from robot.cell import load_cell
    from robot.model.collision import CollisionFilter
    from robot.model.kinematics import RobotModel
    from robot.motion.workspace import (
        AXES,
        envelope_score,
        free_wrist_ranges,
        head_envelope,
        recommend_neutral,
        wrist_space,
    )

    check_outputs([args.cell, args.cueing], dirs=[args.out])
    # Unchecked: the workspace is where a new neutral pose is looked for.
    cell = load_cell(args.cell)
    model = RobotModel(cell)
    budget_cfg = cueing_config(args).budget
    budget = np.array([*budget_cfg.displacement, *budget_cfg.rotation])
    envelope = head_envelope(model, cell.neutral)
    neutral, best_envelope, best_score = recommend_neutral(model, budget)
    space = wrist_space(model, CollisionFilter(model), args.step)
    ranges = free_wrist_ranges(space, cell.neutral, math.radians(args.window))
    deg = np.degrees
    wrist = None
    if ranges.block is not None:
        wrist = {"q4_deg": [float(deg(v)) for v in ranges.q4],
                 "q5_deg": [float(deg(v)) for v in ranges.q5]}

    def reach(env):
        return {a: {"minus": float(env.minus[k] if k < 3 else deg(env.minus[k])),
                    "plus": float(env.plus[k] if k < 3 else deg(env.plus[k]))}
                for k, a in enumerate(AXES)}

    report = {
        "neutral_deg": [float(v) for v in deg(cell.neutral[1:])], "neutral_track_mm": cell.neutral[0] * 1000,
        "envelope": reach(envelope), "score": envelope_score(envelope, budget),
        "recommended_neutral_deg": [float(v) for v in deg(neutral[1:])],
        "recommended_envelope": reach(best_envelope), "recommended_score": best_score,
        "wrist_step_deg": args.step, "wrist_free_fraction": float(space.free.mean()),
        "wrist_window_deg": args.window, "wrist_rectangle": wrist,
    }
    if args.out:
        from robot.motion.workspace_plots import plot_workspace

        plots = plot_workspace(Path(args.out), space, ranges.everywhere, ranges.block, envelope,
                               best_envelope, budget)
        report["plots"] = [str(p) for p in plots]
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"head envelope around the neutral pose {np.round(report['neutral_deg'], 1).tolist()} deg "
          "(m for x, y, z; deg for roll, pitch, yaw)")
    print(f"  {'axis':6} {'minus':>8} {'plus':>8} {'budget':>8}   recommended: {'minus':>8} {'plus':>8}")
    for k, axis in enumerate(AXES):
        b = budget[k] if k < 3 else deg(budget[k])
        e, r = report["envelope"][axis], report["recommended_envelope"][axis]
        print(f"  {axis:6} {e['minus']:8.3f} {e['plus']:8.3f} {b:8.3f}                {r['minus']:8.3f} "
              f"{r['plus']:8.3f}")
    print(f"  score {report['score']:.2f} (smallest reach over budget); recommended neutral "
          f"{np.round(report['recommended_neutral_deg'], 1).tolist()} deg, score {best_score:.2f}")
    where = f"q2/q3 within {args.window:g} deg of neutral, step {args.step:g} deg"
    if wrist:
        print(f"wrist ranges free of collision for every {where}: "
              f"q4 {wrist['q4_deg']} deg, q5 {wrist['q5_deg']} deg")
    else:
        print(f"no q4/q5 range is free of collision for every {where}")
    for path in report.get("plots", []):
        print(f"  plot {path}")
    return 0


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
    robot = sub.add_parser("robot", help="robot kinematics for people and scripts",
                           description="Forward and inverse kinematics of the cell's robot.")
    robot_sub = robot.add_subparsers(dest="robot_command", required=True, parser_class=Parser,
                                     metavar="COMMAND")
    p = robot_sub.add_parser("fk", help="pose of a frame for six joint angles",
                             description="Print the pose of the flange (or another frame) for "
                             "joint angles in degrees, as JSON: position in mm, quaternion, "
                             "ZYX Euler angles in degrees.")
    p.add_argument("joints", nargs=6, type=finite, metavar="Q", help="joint angles q1..q6 [deg]")
    p.add_argument("--track", type=finite, metavar="MM", help="carriage position (default: neutral)")
    p.add_argument("--frame", choices=("flange", "cabin", "head"), default="flange")
    add_cell(p)
    p.set_defaults(func=_cmd_robot_fk)
    p = robot_sub.add_parser("ik", help="joint angles for a pose",
                             description="Print the axis positions that put the head (or the "
                             "flange) at a pose: X Y Z in mm in the cell frame, ROLL PITCH YAW "
                             "in degrees (ZYX).")
    p.add_argument("pose", nargs=6, type=finite, metavar="V", help="X Y Z [mm] ROLL PITCH YAW [deg]")
    p.add_argument("--frame", choices=("flange", "head"), default="head")
    p.add_argument("--track", type=finite, metavar="MM", help="hold the carriage at MM")
    add_cell(p)
    p.set_defaults(func=_cmd_robot_ik)
    p = sub.add_parser("workspace", help="workspace of the cell: wrist space, head envelope",
                       description="Compute the collision-free q4/q5 space over q2/q3, the "
                       "largest q4/q5 rectangle free for every q2/q3, the reachable head envelope "
                       "around the neutral pose and the neutral pose that maximises it.")
    p.add_argument("--step", type=in_range(0, 90, "deg", open_lo=True), default=10.0,
                   metavar="DEG", help="grid step of the wrist space (default 10)")
    p.add_argument("--window", type=in_range(0, 180, "deg"), default=20.0, metavar="DEG",
                   help="q2/q3 around neutral over which a wrist range must be free (default 20)")
    p.add_argument("--out", metavar="DIR", help="write PNG plots into DIR")
    add_cell(p)
    add_cueing(p)  # its workspace budget is the one scored against
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=_cmd_workspace)

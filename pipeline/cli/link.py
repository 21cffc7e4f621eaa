"""The link's commands: ``robocue bridge``, ``mock-robot``, ``motion`` and ``publish-joints``.

Each runs until interrupted (SIGINT or SIGTERM: a clean stop, exit 0; the bridge first brings
the robot to rest on a jerk-limited stop, for at most a few seconds), prints one line when it
is serving (what the hardware-in-the-loop harness waits for) and, at the end, its counters as
one JSON line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pipeline.cli.options import (
    add_algorithm,
    add_cell,
    add_cueing,
    add_link,
    cueing_config,
    finite,
    link_config,
    positive_seconds,
    tuned_filters,
)
from robot.link.serving import stop_on_signals
from robot.model.neutral_check import load_checked_cell


def _cpu_number(text: str) -> int:
    """``--cpu``'s value: a CPU of this machine (0 to its count less one)."""
    import os

    try:
        number = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a CPU number: {text!r}") from None
    count = os.cpu_count() or 1
    if not 0 <= number < count:
        raise argparse.ArgumentTypeError(f"{number}: this machine's CPUs are 0 to {count - 1}")
    return number


def cmd_bridge(args: argparse.Namespace) -> int:
    from robot.link.serving import serve_bridge

    return serve_bridge(link_config(args), load_checked_cell(args.cell), args.cpu)


def cmd_mock_robot(args: argparse.Namespace) -> int:
    from robot.link.serving import serve_mock

    return serve_mock(link_config(args), load_checked_cell(args.cell), args.cpu, args.start)


def cmd_publish_joints(args: argparse.Namespace) -> int:
    from pipeline.chain.synthetic_publisher import publish_synthetic

    config, cell = link_config(args), load_checked_cell(args.cell)
    stop = stop_on_signals()
    print(f"publish-joints: synthetic motion on {config.prefix}/{config.cell}/joints/command",
          flush=True)
    frames = publish_synthetic(config, cell, stop, args.seconds, args.amplitude)
    print(json.dumps({"frames": frames}), flush=True)
    return 0


def cmd_motion(args: argparse.Namespace) -> int:
    from pipeline.chain.algorithms import describe, make_cueing
    from pipeline.chain.motion_chain import MotionChain
    from pipeline.chain.motion_service import serve_motion
    from robot.model.kinematics import RobotModel
    from robot.motion.stage import RobotMotionStage

    filters = tuned_filters(args)
    config, cell = link_config(args), load_checked_cell(args.cell)
    cueing = cueing_config(args)
    model = RobotModel(cell)
    chain = MotionChain(make_cueing(args.algo, cueing, model, filters=filters, realtime=True),
                        RobotMotionStage(model))
    stop = stop_on_signals()
    counts = serve_motion(config, chain, stop, ready=lambda: print(
        f"motion: {describe(args.algo)}, aircraft state in, joint commands out on "
        f"{config.prefix}/{config.cell}", flush=True))
    print(json.dumps(counts), flush=True)
    return 0


def cmd_link_setup(args: argparse.Namespace) -> int:
    from robot.link.site_setup import load_site, write_site

    site = load_site(Path(args.site))
    folders = write_site(site, Path(args.out))
    print(f"link-setup: {site.name}: certificate authority {Path(args.out) / 'ca.pem'} "
          f"(its key ca-key.pem: keep it off the hosts)")
    for host, folder in zip(site.hosts, folders, strict=True):
        print(f"  {host.name} ({host.address}): copy {folder}/ to the host")
        for role in host.roles:
            link = f"{folder.name}/link-{role}.toml"
            what = _ROLE_USES[role]
            print(f"    {role}: " + (f"robocue {what} --link {link}" if what[0] != "("
                                     else f"{link} {what}"))
    return 0


_ROLE_USES = {"bridge": "bridge", "controller": "mock-robot", "motion": "motion",
              "flight": "fly SCENARIO --publish --realtime",
              "pilot": "(for a process publishing pilot/controls)",
              "supervisor": "(for a process watching the link's states and statuses)"}
"""What each role's link file is for on its host (shown by link-setup)."""


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
    def common(p) -> None:
        add_link(p, former="--config")
        add_cell(p)

    def cpu(p) -> None:
        p.add_argument("--cpu", type=_cpu_number, metavar="N",
                       help="run on CPU N only (robocue run gives the bridge and the mock "
                       "controller one CPU to share)")

    p = sub.add_parser("bridge", help="serve the robot controller over EGM from Zenoh joint commands",
                       description="The EGM bridge: subscribes to joint commands on Zenoh and "
                       "answers the controller's EGM messages over UDP, with a watchdog, its own "
                       "limit check and status on Zenoh. Runs until interrupted.")
    common(p)
    cpu(p)
    p.set_defaults(func=cmd_bridge)

    p = sub.add_parser("mock-robot", help="a mock IRC5 controller speaking EGM",
                       description="Stand in for the robot controller: send EgmRobot every "
                       "cycle, follow the references with a servo model, supervise them like the "
                       "controller, publish statistics on Zenoh. Runs until interrupted.")
    common(p)
    cpu(p)
    p.add_argument("--start", metavar="T,Q1,..,Q6",
                   help="where the robot stands at start: track [m] and joints 1-6 [rad], "
                   "comma-separated (default: the cell's neutral pose)")
    p.set_defaults(func=cmd_mock_robot)

    p = sub.add_parser("motion", help="cueing and robot motion as a process of its own",
                       description="Subscribe to aircraft states on Zenoh, run each through "
                       "the cueing and robot-motion stages and publish the joint commands (the "
                       "middle host of a distributed chain). Runs until interrupted.")
    common(p)
    add_algorithm(p)
    add_cueing(p)
    p.set_defaults(func=cmd_motion)

    p = sub.add_parser("link-setup", help="write a secure link for several hosts (mTLS)",
                       description="From a short description of the hosts (SITE.toml: the "
                       "site, the controller's address, each host's address and roles), write "
                       "a certificate authority, a certificate and key per role on each host, "
                       "the Zenoh files with mutual TLS and the access control, and the link "
                       "files: one folder per host to copy there.")
    p.add_argument("site", metavar="SITE.toml", help="the description of the hosts")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="where to write (a new or empty folder)")
    p.set_defaults(func=cmd_link_setup)

    p = sub.add_parser("publish-joints", help="publish a synthetic joint-command stream",
                       description="Publish joint commands for a synthetic head motion through "
                       "the robot motion stage at 60 Hz in real time (bring-up and soak tests).")
    common(p)
    p.add_argument("--seconds", type=positive_seconds, metavar="S", help="stop after S seconds")
    p.add_argument("--amplitude", type=finite, default=1.0, metavar="A",
                   help="scale of the motion (default 1)")
    p.set_defaults(func=cmd_publish_joints)

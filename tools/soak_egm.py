"""Soak benchmark: the bridge and the mock controller in separate processes at 250 Hz,
driven by the synthetic joint-command stream, for N minutes (10 by default).

Prints the controller's faults and cycles without a reply, and the bridge's reply latency
from the kernel's receipt of each datagram to the reply leaving (p50, p99, max; target p99
below 1 ms).

    .venv/bin/python tools/soak_egm.py [--minutes M] [--loss P]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from pipeline.chain.synthetic_publisher import start_synthetic
from robot.link.launcher import LaunchSettings, LinkProcesses
from robot.link.udp_impairment import Impairment


def main() -> None:
    parser = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    parser.add_argument("--minutes", type=float, default=10.0, help="how long (default 10)")
    parser.add_argument("--loss", type=float, default=0.0, help="EGM packet loss (0..1)")
    args = parser.parse_args()
    settings = LaunchSettings(impairment=Impairment(loss=args.loss, seed=1) if args.loss else None)
    with tempfile.TemporaryDirectory() as directory, LinkProcesses(Path(directory), settings) as cell:
        start_synthetic(cell)
        end = time.monotonic() + args.minutes * 60
        while time.monotonic() < end:
            time.sleep(min(10.0, max(0.0, end - time.monotonic())))
            c = cell.controller_status
            print(f"  {args.minutes * 60 - (end - time.monotonic()):6.0f} s  cycles {c.cycles}  "
                  f"faults {c.faults}  missed {c.missed_replies}", flush=True)
        time.sleep(0.3)
        bridge, controller = cell.bridge_status, cell.controller_status
    print(f"duration            {args.minutes:g} min at {1 / 0.004:.0f} Hz, loss {args.loss:.0%}")
    print(f"controller cycles   {controller.cycles}, replies {controller.replies}")
    print(f"faults              {controller.faults} {controller.fault}")
    print(f"cycles w/o reply    {controller.missed_replies} "
          f"({controller.missed_replies / max(controller.cycles, 1):.4%}); late {controller.late_replies}")
    print(f"tracking error max  {controller.max_tracking_error * 1000:.3f} mm or mrad")
    print(f"bridge              state {bridge.state}, limit stops {bridge.limit_stops}, underruns "
          f"{bridge.underruns}, watchdog stops {bridge.watchdog_stops}")
    print(f"reply latency       p50 {bridge.reply_p50_us:.0f} us  p99 {bridge.reply_p99_us:.0f} us  "
          f"max {bridge.reply_max_us:.0f} us  (target p99 below 1000 us)")


if __name__ == "__main__":
    main()

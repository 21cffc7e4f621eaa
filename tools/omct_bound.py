"""The OMCT bound of the direct tests (:mod:`pipeline.evaluate.omct_bound`: the best steady
sinusoidal head motion inside the workspace budget, judged by the vestibular model with the
MPC's channel weights; small angles; joint limits, speeds, accelerations and collisions left
out), and beside it, given an OMCT result, each delivered point's remaining error |1 − H|
and how far above the bound's it is.

    .venv/bin/python tools/omct_bound.py [--cueing FILE] [--tests roll,pitch]
        [--frequencies 0.398,0.631,1,1.585,2.512] [--delivered omct-mpc.json] [--allowance 0.3] [--json]

``--delivered``: the JSON ``robocue omct --json`` prints (or ``--out DIR`` writes); a point
is ``over`` when its delivered |1 − H| exceeds the bound's by more than ``--allowance``.
Exit 0; 1 if a delivered point is over; 2 on a bad file or argument (a result without the
delivered motion included), or a bound that could not be solved.
"""

from __future__ import annotations

import argparse
import cmath
import json
import math
import sys
from pathlib import Path

from pipeline.cueing.config import load_config
from pipeline.cueing.omct import DIRECT
from pipeline.errors import PipelineError
from pipeline.evaluate.omct_bound import omct_bound


def _delivered(path: Path) -> dict[tuple[str, float], complex]:
    """(test, ω) → the delivered response as a complex gain, from an OMCT JSON."""
    try:
        plain = json.loads(path.read_text())
        out = {}
        for name, entry in plain["tests"].items():
            for p in entry["points"]:
                d = p["delivered"]
                if d is None:  # a result made without the robot: no delivered motion
                    continue
                out[(name, round(float(p["omega"]), 3))] = (float(d["gain"]),
                                                           float(d["phase_deg"]))
        return out
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"omct_bound: {path}: not an OMCT result "
                         f"({type(exc).__name__}: {exc})") from None


def _numbers(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: expected numbers separated by commas") from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cueing", type=Path, help="cueing configuration over the shipped one")
    p.add_argument("--tests", default=",".join(DIRECT))
    p.add_argument("--frequencies", type=_numbers, default=[0.398, 0.631, 1.0, 1.585, 2.512])
    p.add_argument("--delivered", type=Path, help="an OMCT result (robocue omct --json)")
    p.add_argument("--allowance", type=float, default=0.3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    tests = args.tests.split(",")
    unknown = [t for t in tests if t not in DIRECT]
    if unknown:
        print(f"omct_bound: no bound for {', '.join(unknown)} (direct tests only: "
              f"{', '.join(DIRECT)})", file=sys.stderr)
        return 2
    try:
        config = load_config(args.cueing)
    except PipelineError as exc:
        print(f"omct_bound: {exc}", file=sys.stderr)
        return 2
    if any(not omega > 0 for omega in args.frequencies):
        print("omct_bound: --frequencies must be positive [rad/s]", file=sys.stderr)
        return 2
    try:
        delivered = _delivered(args.delivered) if args.delivered else {}
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    if args.delivered and not delivered:
        print(f"omct_bound: {args.delivered}: no delivered motion in it (made with "
              "--no-delivered?)", file=sys.stderr)
        return 2
    rows, over = [], 0
    for test in tests:
        for omega in args.frequencies:
            try:
                b = omct_bound(test, omega, config.budget, config.vestibular, config.mpc.sensed)
            except ArithmeticError as exc:
                print(f"omct_bound: {exc}", file=sys.stderr)
                return 2
            row = {"test": test, "omega": omega, "bound_gain": b.gain,
                   "bound_phase_deg": round(b.phase_deg, 6) + 0.0, "bound_remaining": b.remaining,
                   "binding": list(b.binding),
                   "amplitudes": dict(zip(("x_m", "y_m", "z_m", "roll_rad", "pitch_rad",
                                           "yaw_rad"), b.amplitudes, strict=True))}
            key = (test, round(omega, 3))
            if key in delivered:
                gain, phase = delivered[key]
                h = cmath.rect(gain, math.radians(phase))
                row.update(delivered_gain=gain, delivered_phase_deg=phase,
                           delivered_remaining=abs(1 - h),
                           above_bound=abs(1 - h) - b.remaining)
                row["over"] = row["above_bound"] > args.allowance
                over += row["over"]
            rows.append(row)
    if args.json:
        print(json.dumps({"allowance": args.allowance, "points": rows}, indent=2))
        return 1 if over else 0
    print("OMCT bound: the best steady sinusoidal head motion inside the workspace budget "
          f"{tuple(config.budget.displacement)} m, {tuple(round(r, 3) for r in config.budget.rotation)} rad "
          "(small angles; joint limits, speeds and collisions left out), judged by the "
          "vestibular model with [mpc] sensed weights; |1 - H| 0 = the aircraft's motion, "
          "1 = none")
    head = f"{'test':<7}{'w rad/s':>8}  {'bound gain/phase':>17}  {'|1-H|':>6}  binding"
    if delivered:
        head += f"  {'delivered':>15}  {'|1-H|':>6}  {'above':>6}"
    print(head)
    for r in rows:
        line = (f"{r['test']:<7}{r['omega']:>8g}  {r['bound_gain']:>9.3f}/{r['bound_phase_deg']:+6.1f}"
                f"°  {r['bound_remaining']:>6.3f}  {','.join(r['binding']) or '-':<7}")
        if "delivered_gain" in r:
            line += (f"  {r['delivered_gain']:>8.3f}/{r['delivered_phase_deg']:+5.0f}°"
                     f"  {r['delivered_remaining']:>6.3f}  {r['above_bound']:>+6.3f}"
                     + ("  over" if r["over"] else ""))
        elif delivered:
            line += "  (not in the result)"
        print(line)
    if delivered:
        print(f"{over} point(s) more than {args.allowance:g} above the bound")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())

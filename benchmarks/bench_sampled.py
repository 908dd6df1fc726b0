"""Speed of the sampled loop: 10 s simulated, 1 kHz control, RK4, physics step = control step.

Prints the real-time factor (simulated time / wall time of the compiled loop, compile time
excluded: a first run warms the cache) of planar2 and the UR5 in contact, with the paper's
controller (known and unknown stiffness) and the plain joint PD, against the targets of the
issue "One loop for every controller" (UR5 >= 140x for known and unknown stiffness and for
pd, planar2 >= 400x, on one core).

Usage: python benchmarks/bench_sampled.py [--duration 10] [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

from _util import load_with

from adcc.run import run_setup
from adcc.scenario import build_setup

CASES = {
    "planar2": ("planar2-line-known-stiffness", {}, 400.0),
    "ur5": ("ur5-plane-known-stiffness", {}, 140.0),
    "ur5-pd": ("ur5-plane-known-stiffness", {"controller": {"type": "pd"}}, 140.0),
    "ur5-unknown": ("ur5-plane-unknown-stiffness", {}, 140.0),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    ap.add_argument("--repeat", type=int, default=1, help="runs per robot (best is kept)")
    args = ap.parse_args(argv)
    print(f"{'case':12s} {'sim [s]':>8s} {'wall [s]':>9s} {'RTF':>8s} {'target':>7s}  contact")
    for robot, (scn_name, extra, target) in CASES.items():
        scn = load_with(
            scn_name,
            task={"duration": args.duration},
            simulation={"mode": "sampled", "control_rate": 1000.0, "physics_dt": 0.001,
                        "integrator": "rk4"},
            **extra,
        )  # fmt: skip
        run_setup(build_setup(scn))  # warm-up: compile or load the cached loop
        best = None
        for _ in range(args.repeat):
            res = run_setup(build_setup(scn))
            wall = res.record.info["wall_time"]
            best = wall if best is None else min(best, wall)
        in_contact = bool((res.record.delta > 0).all())
        rtf = args.duration / best
        flag = "ok" if rtf >= target else "BELOW TARGET"
        print(f"{robot:12s} {args.duration:8.1f} {best:9.3f} {rtf:8.1f} {target:7.0f}x  "
              f"{'yes' if in_contact else 'no'}  {flag}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())

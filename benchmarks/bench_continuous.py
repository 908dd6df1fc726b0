"""Speed of the continuous mode on the shipped scenario (UR5, 4 s, Radau).

Prints the solver's wall time, the number of right-hand side and Jacobian evaluations, and
the final force error. The compiled forward-difference Jacobian (adcc.sim.closed_loop) is what
makes the difference: before it, 74 % of the right-hand side calls were SciPy's own
finite-difference columns (23,032 calls, 3.2 s on this machine).

Usage: python benchmarks/bench_continuous.py [--repeat 1]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from adcc.run import run_setup
from adcc.scenario import build_setup, load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "ur5-plane-known-stiffness-continuous.yaml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="timed runs (best is kept)")
    args = ap.parse_args(argv)
    scn = load_scenario(SCENARIO)
    run_setup(build_setup(scn))  # warm-up: compile or load the cached laws
    best = None
    for _ in range(args.repeat):
        res = run_setup(build_setup(scn))
        if best is None or res.record.info["wall_time"] < best.record.info["wall_time"]:
            best = res
    info = best.record.info
    print(f"wall {info['wall_time']:.2f} s, {info['rhs_evaluations']} right-hand sides, "
          f"{info['jacobian_evaluations']} compiled Jacobians, force final error "
          f"{best.metrics['force_final_error']:.4g} N, status {best.record.status}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Every shipped scenario on both engines: how far apart the Pinocchio and MuJoCo runs are.

For each scenario of ``scenarios/`` (as shipped: its mode, rates, integrator and duration),
the run on ``simulation.engine: pinocchio`` and on ``mujoco`` (contact ``law``), then, sample by
sample, the largest difference of the contact force [N] and of the joint angles [rad], and
each loop's wall time (the compiled loop alone, after a warm-up run). Issue 22's tolerances:
1e-6 N and 1e-8 rad at the same integrator and step (sampled mode); a continuous run's
difference is the solver's (its tolerances), not the engines'.

Usage: python benchmarks/engines_agree.py [--only WORD]
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

import numpy as np
from _util import ROOT, load_with

from adcc.run import run_setup
from adcc.scenario import build_setup


def _record(name: str, engine: str):
    scn = load_with(name, simulation={"engine": engine})
    run_setup(build_setup(scn))  # warm-up: compile or load the cached laws
    return run_setup(build_setup(scn)).record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="scenarios whose name contains this")
    args = ap.parse_args(argv)
    names = sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml") if args.only in p.stem)
    print(f"{'scenario':40s} {'mode':10s} {'max |Δf| [N]':>13s} {'max |Δq| [rad]':>15s} "
          f"{'pin [s]':>8s} {'mujoco [s]':>10s} {'ratio':>6s}")  # fmt: skip
    for name in names:
        a, b = _record(name, "pinocchio"), _record(name, "mujoco")
        if a.t.size != b.t.size:
            print(f"{name:40s} samples differ: {a.t.size} vs {b.t.size}")
            continue
        df = float(np.abs(a.contact_force - b.contact_force).max())
        dq = float(np.abs(a.q - b.q).max())
        wa, wb = a.info["wall_time"], b.info["wall_time"]
        mode = a.info.get("mode", "")
        print(f"{name:40s} {mode:10s} {df:13.2e} {dq:15.2e} {wa:8.3f} {wb:10.3f} "
              f"{wb / wa:6.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())

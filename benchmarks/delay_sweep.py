"""The exported servo behind a link delay (``controller.link_delay``): how many control
periods between the computer that runs the servos and the drives the design tolerates.

Exports the UR5 scenario (``--scenario``), then runs it with ``controller: {type: exported,
link_delay: d}`` for each d of ``--delays``: the torque computed from the sample at t_k is
applied from t_k+d (a servo run centrally, as a ros2_control controller, with a command link
of d periods). Prints per d: the run's status, the final and rms force error, the force peak,
the largest torque step per period in the run's second half (chatter), and the time at the
drives' limits; beside it the prediction of docs/hardware.md §4: the fast damping mode of the
servos, v_{k+1} = v_k − ν v_{k−d}, is stable for ν < 2 sin(π/(4d + 2)), ν from the coupling
check over the run's planned postures.

Usage: python benchmarks/delay_sweep.py [--duration 3] [--delays 0,1,2,4,8,12,16,24]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from adcc.export import export_scenario
from adcc.run import run_setup
from adcc.scenario import load_scenario, parse_scenario
from adcc.scenario.build import build_setup

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios/ur5-plane-known-stiffness.yaml"))
    ap.add_argument("--duration", type=float, default=3.0, help="task.duration [s]")
    ap.add_argument("--delays", default="0,1,2,4,8,12,16,24", help="link delays [periods]")
    args = ap.parse_args(argv)
    data = load_scenario(args.scenario).model_dump(by_alias=True, exclude_none=True)
    data["task"]["duration"] = args.duration
    setup = build_setup(parse_scenario(data))
    nu = setup.coupling.damping if setup.coupling is not None else float("nan")
    period = 1.0 / setup.scenario.simulation.control_rate
    print(f"{setup.scenario.name}, {args.duration:g} s, T = {period * 1e3:g} ms, "
          f"nu = {nu:.3g} (coupling check over the planned postures)")  # fmt: skip
    print(
        "| link delay [periods] | [ms] | predicted (nu < 2 sin(pi/(4d+2))) | status | "
        "force final error [N] | force rms [N] | force peak [N] | max torque step, 2nd half "
        "[N·m] | at the limits [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "export"
        export_scenario(setup, folder)
        for d in (int(x) for x in args.delays.split(",")):
            run = dict(data)
            old = data["controller"]
            run["controller"] = {"type": "exported", "from": str(folder), "link_delay": d,
                                 "stiffness": old.get("stiffness", "known")}  # fmt: skip
            if "generator" in old:
                run["controller"]["generator"] = old["generator"]
            result = run_setup(build_setup(parse_scenario(run)))
            rec, m = result.record, result.metrics
            bound = 2.0 * math.sin(math.pi / (4 * d + 2))
            half = rec.tau[rec.t.size // 2 :]
            step = float(np.abs(np.diff(half, axis=0)).max()) if len(half) > 1 else float("nan")
            cells = [m.get(k, float("nan")) for k in ("force_final_error", "force_rms_error",
                                                       "force_peak")]  # fmt: skip
            print(f"| {d} | {d * period * 1e3:g} | {'stable' if nu < bound else 'unstable'} "
                  f"({bound:.3g}) | {rec.status} | "
                  + " | ".join(f"{c:.3g}" for c in cells)
                  + f" | {step:.3g} | {m.get('saturation_time', float('nan')):.3g} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())

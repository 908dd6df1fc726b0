"""Force accuracy of the known-stiffness scheme in a sampled loop vs k_f and control rate.

The force loop of Theorem 3.1 is open: f_n − f_nd = k_f (δ − δ*_d), so the force error is k_f
times the normal position error the servos leave. In a sampled loop the boundary-layer gain is
capped by the sample time (docs/derivation.md §6–7), so with the paper's sliding variable
(κ_I = 0) the static error grows with k_f and with the control period; the integral sliding
variable of the default sampled law removes the static part. This script measures the steady
force error of planar2 holding 10 N on the line scenario's surface for a grid of k_f and control
rates, with and without the integral, and writes a CSV table and docs/figures/sampled_accuracy.png.

Usage: python benchmarks/sampled_accuracy.py [--duration 3] [--out docs/figures]
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _util import ROOT, load_with

from adcc.run import run_setup
from adcc.scenario import build_setup

STIFFNESS = (1.0e3, 3.0e3, 1.0e4, 3.0e4)
RATES = (500.0, 1000.0, 2000.0, 4000.0)


def steady_force_error(k_f: float, rate: float, duration: float, integral: bool) -> float:
    """Mean |f_n − f_nd| [N] over the last 10 % of a hold at 10 N (planar2, sampled, RK4)."""
    gains = {} if integral else {"integral_rate": 0.0}
    scn = load_with(
        "planar2-line-known-stiffness",
        surface={"stiffness": k_f},
        task={"duration": duration, "force": {"profile": "constant", "value": 10.0},
              "path": {"profile": "hold", "at": [0.05]}},
        plant={"disturbance": {"constant": 0.0, "position": 0.0, "velocity": 0.0}},
        simulation={"mode": "sampled", "control_rate": rate, "physics_dt": 1.0 / rate},
        controller={"gains": gains, "start": "zero"},  # the law converges on its own
    )  # fmt: skip
    return run_setup(build_setup(scn)).metrics["force_final_error"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s]")
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"), help="output folder")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    err = {}
    for integral in (False, True):
        e = np.zeros((len(STIFFNESS), len(RATES)))
        for i, k in enumerate(STIFFNESS):
            for j, rate in enumerate(RATES):
                e[i, j] = steady_force_error(k, rate, args.duration, integral)
                print(
                    f"integral {'on ' if integral else 'off'}  k_f = {k:8.0f} N/m  "
                    f"rate = {rate:6.0f} Hz  force error = {e[i, j]:.5f} N",
                    flush=True,
                )
        err[integral] = e
    with open(out / "sampled_accuracy.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["integral", "k_f [N/m]", *[f"{r:g} Hz" for r in RATES]])
        for integral in (False, True):
            for i, k in enumerate(STIFFNESS):
                w.writerow(
                    ["on" if integral else "off", f"{k:g}", *[f"{x:.5g}" for x in err[integral][i]]]
                )
    # log-log slopes without the integral: in k_f at 1 kHz, in T at 1e3 N/m
    e0 = err[False]
    j1 = RATES.index(1000.0)
    s_k = np.polyfit(np.log(STIFFNESS[:3]), np.log(e0[:3, j1]), 1)[0]
    s_T = np.polyfit(np.log(1.0 / np.array(RATES)), np.log(e0[0]), 1)[0]
    print(
        f"without integral: slope vs k_f (1 kHz, k_f <= 1e4): {s_k:.2f}; slope vs control "
        f"period T (1e3 N/m): {s_T:.2f}"
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, integral in zip(axes, (False, True), strict=True):
        for j, rate in enumerate(RATES):
            ax.loglog(STIFFNESS, np.maximum(err[integral][:, j], 1e-6), "o-", label=f"{rate:g} Hz")
        ax.set_xlabel("environment stiffness $k_f$ [N/m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(
            "paper's z ($\\kappa_I = 0$)" if not integral else "default sampled law (integral z)"
        )
    axes[0].set_ylabel("steady force error [N] (of 10 N)")
    axes[0].legend(title="control rate", fontsize=8)
    axes[0].text(
        0.03,
        0.03,
        f"slopes: {s_k:.2f} in $k_f$, {s_T:.2f} in T",
        transform=axes[0].transAxes,
        fontsize=8,
    )
    fig.suptitle("known stiffness, sampled loop: planar2 holding 10 N")
    fig.tight_layout()
    fig.savefig(out / "sampled_accuracy.png", dpi=110)
    print(f"wrote {out / 'sampled_accuracy.png'} and {out / 'sampled_accuracy.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

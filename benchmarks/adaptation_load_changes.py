"""Adaptation on and off in the scenario family where the load changes during the run.

Three shipped UR5 scenarios (8 s, 10 N wanted on a plane, k_f known):

* ``ur5-plane-payload-pickup``: the payload goes from 0.5 to 3.5 kg at t = 4 s;
* ``ur5-plane-long-stroke``: a 40 cm stroke that moves the gravity load with the posture;
* ``ur5-plane-sine-disturbance``: a 4 N·m / 2.5 N·m sine on the shoulder / elbow (period 2 s).

Each runs with the default (adaptive) servo, with adaptation off (the same gains, the estimates
frozen at their bumpless initial values) and with adaptation off but β̂₁ frozen at each drive's
rated torque (a fixed, generous compensation ceiling). Prints the Markdown table of
docs/adaptation.md.

Usage: python benchmarks/adaptation_load_changes.py
"""

from __future__ import annotations

from _util import load_with

from adcc.run import run_setup
from adcc.scenario import build_setup

SCENARIOS = ("ur5-plane-payload-pickup", "ur5-plane-long-stroke", "ur5-plane-sine-disturbance")


def main() -> None:
    print("| scenario | servo | force rms error [N] | max error after 2 s [N] | final error [N] |"
          " max ρ̂ / rated |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for name in SCENARIOS:
        adaptive = run_setup(build_setup(load_with(name)))
        rated = adaptive.setup.robot.rated_torque
        ceiling = {"adaptation": "off", "start": "zero",
                   "gains": {"beta0": [[float(r), 0.0, 0.0] for r in rated]}}  # fmt: skip
        cases = {
            "adaptive (default)": adaptive,
            "adaptation off": run_setup(
                build_setup(load_with(name, controller={"adaptation": "off"}))
            ),
            "off, β̂₁ = rated": run_setup(build_setup(load_with(name, controller=ceiling))),
        }
        for label, res in cases.items():
            r, m = res.record, res.metrics
            late = abs(r.f_n - r.f_nd)[r.t >= 2.0].max()
            rho = (r.signals["adaptive.rho"] / rated).max()
            print(f"| {name} | {label} | {m['force_rms_error']:.3g} | {late:.3g} | "
                  f"{m['force_final_error']:.3g} | {rho:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()

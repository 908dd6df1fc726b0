"""What adaptation (and the integral term) change: a UR5 picks up 3 kg at t = 4 s.

Runs the shipped scenario ``ur5-plane-payload-pickup`` (8 s, the payload changes at 4 s) under:

* ``adaptive``: the default sampled law;
* ``frozen``: the same gains, adaptation off, the estimates frozen at the values the adaptive
  run had learned just before the pickup (t = 3.9 s): what adaptation adds after learning;
* ``off``: adaptation off, the estimates frozen at their (bumpless) initial values;
* ``off, beta1 = rated``: adaptation off, β̂_1 frozen at each drive's rated torque (a fixed,
  generous compensation ceiling);
* ``no integral``: the adaptive law without the integral sliding variable (κ_I = 0).

Prints a Markdown table (force error before the pickup, peak and final error after it, final
estimate magnitude) and writes docs/figures/adaptation-ablation.png.

Usage: python benchmarks/adaptation_ablation.py [--out docs/figures/adaptation-ablation.png]
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import numpy as np

from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario

ROOT = Path(__file__).resolve().parent.parent
PICKUP, DURATION, PAYLOAD = 4.0, 8.0, 3.5


def _scenario(**updates):
    data = load_yaml((ROOT / "scenarios" / "ur5-plane-payload-pickup.yaml").read_text())
    return parse_scenario(merge_updates(data, copy.deepcopy(updates)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "adaptation-ablation.png"))
    args = ap.parse_args(argv)
    runs = {"adaptive": run_setup(build_setup(_scenario()))}
    rec = runs["adaptive"].record
    k = int(np.searchsorted(rec.t, PICKUP - 0.1))
    learned = {"beta0": rec.signals["adaptive.beta_hat"][k].tolist(),
               "d0": rec.signals["adaptive.d_hat"][k].tolist()}  # fmt: skip
    runs["frozen"] = run_setup(build_setup(_scenario(
        controller={"adaptation": "off", "gains": learned, "start": "zero"})))  # fmt: skip
    runs["off"] = run_setup(build_setup(_scenario(controller={"adaptation": "off"})))
    rated = runs["adaptive"].setup.robot.rated_torque
    high = {"beta0": [[float(r), 0.0, 0.0] for r in rated]}
    runs["off, beta1 = rated"] = run_setup(build_setup(_scenario(
        controller={"adaptation": "off", "gains": high, "start": "zero"})))  # fmt: skip
    runs["no integral"] = run_setup(build_setup(_scenario(
        controller={"gains": {"integral_rate": 0.0}})))  # fmt: skip
    print(f"UR5, known stiffness, payload 0.5 → {PAYLOAD:g} kg at t = {PICKUP:g} s "
          "(f_nd = 10 N)\n")  # fmt: skip
    print("| case | mean error 3–4 s [N] | peak error after pickup [N] | final error [N] | "
          "max ρ̂ / rated torque |")  # fmt: skip
    print("|---|---|---|---|---|")
    for name, res in runs.items():
        r = res.record
        err = np.abs(r.f_n - r.f_nd)
        before = err[(r.t >= PICKUP - 1.0) & (r.t < PICKUP)].mean()
        after = err[r.t >= PICKUP].max()
        rho = r.signals["adaptive.rho"][-1] / res.setup.controller.gains.torque_limit
        print(f"| {name} | {before:.3g} | {after:.3g} | {res.metrics['force_final_error']:.3g} "
              f"| {rho.max():.2f} |")  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from adcc.compare import line_style
    from adcc.drawing import legend_outside

    fig, ax = plt.subplots(figsize=(9, 4))
    for i, (name, res) in enumerate(runs.items()):  # a style each: coinciding curves both show
        r = res.record
        ax.plot(r.t, r.f_n, label=name, **line_style(i))
    ax.plot(rec.t, rec.f_nd, "k--", lw=1.2, label="wanted $f_{nd}$")
    ax.axvline(PICKUP, color="0.5", lw=0.8)
    top = max(float(np.nanmax(res.record.f_n)) for res in runs.values())
    ax.set_ylim(0, 1.05 * top)  # every curve whole (no integral: about 40 N after the pickup)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("normal force [N]")
    ax.set_title(f"UR5: payload 0.5 → {PAYLOAD:g} kg at t = {PICKUP:g} s")
    legend_outside(ax, fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

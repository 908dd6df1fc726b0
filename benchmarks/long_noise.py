"""Long runs with sensor noise: do β̂, d̂ and ε stay away from their guards? (issue #9 item 4)

Runs shipped scenarios for 120 s (``--long``: one 300 s run as well) with the force sensor's
noise at 0.5 N, with ideal encoders and with noisy ones (σ_q = 1e-4 rad, velocity from
differenced positions, no filter: a coarse encoder), each with the adaptation's noise dead zone
Δ of (S10) at its default (``auto``: 3 σ of the noise each joint's own encoder puts on z) and
off (``controller.gains.dead_zone: 0``). The path is the shipped line, stretched over the
longer run (its speed drops; the tool still crosses the soft patch of the unknown-stiffness
scenario). Every random draw is the scenario's seed.

Prints a Markdown table per run: time at which a component first reaches its bound, the
largest estimate over the last half as a fraction of its bound, its growth over the last half,
the boundary-layer width in use ε_eff = max(ε, ρ̂²/k_max) at t0 and at the end, the final force
and position errors; writes docs/figures/practice-adaptation-<case>.png (β̂, d̂ and ε_eff over
time, Δ off against on, the bounds drawn) and docs/figures/practice-adaptation.csv.

Usage: python benchmarks/long_noise.py [--duration 120] [--long] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

from adcc.controllers.gains import noise_dead_zone
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario

ROOT = Path(__file__).resolve().parent.parent
FIG = ROOT / "docs" / "figures"
NOISY_ENCODERS = {"noise_std": 1.0e-4, "velocity": "differenced"}
FORCE_NOISE = 0.5  # [N]

#: (figure/case name, scenario, encoders, duration [s] or None: --duration) of the study. The
#: payload pickup (8 s, 3 kg at 4 s) is where adaptation has to act: the dead zone must not stop
#: it.
CASES = [
    ("ur5-unknown-force-noise", "ur5-plane-unknown-stiffness", None, None),
    ("ur5-unknown", "ur5-plane-unknown-stiffness", NOISY_ENCODERS, None),
    ("ur5-known", "ur5-plane-known-stiffness", NOISY_ENCODERS, None),
    ("panda-unknown", "panda-plane-unknown-stiffness", NOISY_ENCODERS, None),
    ("panda-sphere-known", "panda-sphere-known-stiffness", NOISY_ENCODERS, None),
    ("ur5-pickup", "ur5-plane-payload-pickup", NOISY_ENCODERS, 8.0),
    ("ur5-pickup-no-noise", "ur5-plane-payload-pickup", None, 8.0),
]


def scenario(name: str, duration: float, encoders: dict | None, dead_zone) -> object:
    """A shipped scenario run for ``duration`` [s] with the noise of the study."""
    data = load_yaml((ROOT / "scenarios" / f"{name}.yaml").read_text())
    sensors = {"force": {"noise_std": FORCE_NOISE}}
    if encoders:
        sensors["encoders"] = dict(encoders)
    upd = {"task": {"duration": duration}, "sensors": sensors}
    if dead_zone is not None:
        upd["controller"] = {"gains": {"dead_zone": dead_zone}}
    return parse_scenario(merge_updates(data, upd))


def estimate_history(res) -> dict:
    """β̂/bound, d̂/bound (t, n·3) and ε_eff (t, n) [N·m·rad] of one run, and its summary."""
    r = res.record
    g = res.setup.controller.gains
    b = r.signals["adaptive.beta_hat"] / g.upper_beta[None]
    d = r.signals["adaptive.d_hat"] / g.upper_d[None]
    eps = np.maximum(r.signals["adaptive.epsilon"], r.signals["adaptive.rho"] ** 2
                     / g.gain_limit[None])  # fmt: skip
    frac = np.concatenate([b.reshape(len(r.t), -1), d.reshape(len(r.t), -1)], axis=1)
    on = np.flatnonzero((frac >= 0.999).any(axis=1))
    half = r.t >= 0.5 * r.t[-1]
    k_half = int(np.argmax(half))
    return {
        "t": r.t, "beta": b.reshape(len(r.t), -1), "d": d.reshape(len(r.t), -1), "eps": eps,
        "first_on_bound": float(r.t[on[0]]) if on.size else None,
        "on_bound_end": int((frac[-1] >= 0.999).sum()),
        "max_frac_last_half": float(frac[half].max()),
        "growth_last_half": float((frac[-1] - frac[k_half]).max()),
        "eps0": float(eps[0].max()), "eps_end": float(eps[-1].max()),
        "eps_growth": float((eps[-1] / eps[0]).max()),
        "dead_zone": [float(x) for x in g.dead_zone],
        "force_final_error": res.metrics["force_final_error"],
        "position_final_error": res.metrics["position_final_error"],
        "force_rms_error": res.metrics["force_rms_error"],
    }  # fmt: skip


def plot_case(name: str, runs: dict, out: Path) -> None:
    """β̂/bound, d̂/bound and ε_eff over time, one column per variant (Δ off, Δ on)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, len(runs), figsize=(5.2 * len(runs), 7.5), sharex=True,
                             squeeze=False)  # fmt: skip
    for col, (label, h) in enumerate(runs.items()):
        t = h["t"]
        step = max(1, len(t) // 4000)
        for row, key, title in ((0, "beta", "β̂ / bound"), (1, "d", "d̂ / bound")):
            ax = axes[row, col]
            ax.plot(t[::step], h[key][::step], lw=0.8)
            ax.axhline(1.0, color="r", ls="--", lw=1.0, label="projection bound")
            ax.axhline(0.0, color="k", lw=0.6)
            ax.set_ylim(-0.05, 1.1)
            ax.set_ylabel(title)
            if row == 0:
                ax.set_title(f"{name}: {label}", fontsize=9)
                ax.legend(loc="upper left", fontsize=7)
        ax = axes[2, col]
        ax.semilogy(t[::step], h["eps"][::step], lw=0.8)
        ax.set_ylabel("ε in use, ε_eff [N·m·rad]")
        ax.set_xlabel("time [s]")
    lo = min(h["eps"].min() for h in runs.values())
    hi = max(h["eps"].max() for h in runs.values())
    for ax in axes[2]:
        ax.set_ylim(0.7 * lo, 1.4 * hi)  # the same scale for both variants
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--long", action="store_true", help="also one 300 s UR5 run, Δ off and on")
    ap.add_argument("--quick", action="store_true", help="only the first two cases")
    args = ap.parse_args(argv)
    cases = CASES[:2] if args.quick else CASES
    rows = []
    plans = [(c[:3], c[3] or args.duration) for c in cases]
    if args.long:
        plans.append((("ur5-unknown-300s", "ur5-plane-unknown-stiffness", NOISY_ENCODERS),
                      300.0))  # fmt: skip
    print(f"force noise {FORCE_NOISE} N; noisy encoders: {NOISY_ENCODERS}\n")
    print("| case | T [s] | Δ | Δ max [rad] | first on bound [s] | on bound at end | "
          "max est./bound, last half | growth, last half | ε_eff t0 → end [N·m·rad] | "
          "final force error [N] | final position error [m] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, base, enc), duration in plans:
        runs = {}
        variants = [("Δ off (dead_zone: 0)", 0.0), ("Δ on (default)", None)]
        if enc is None:  # ideal encoders: the default Δ is 0; show what a coarse encoder's Δ does
            dz = float(noise_dead_zone(0.04, 1.0e-3, NOISY_ENCODERS["noise_std"], 0.0,
                                       "differenced"))  # γ = 0.04 s at 1 kHz  # fmt: skip
            variants[1] = (f"Δ = {dz:.3g} rad (the coarse encoder's)", dz)
        for label, dz in variants:
            t0 = time.perf_counter()
            res = run_setup(build_setup(scenario(base, duration, enc, dz)))
            h = estimate_history(res)
            h["wall"] = time.perf_counter() - t0
            runs[label] = h
            first = "never" if h["first_on_bound"] is None else f"{h['first_on_bound']:.1f}"
            print(f"| {name} | {duration:g} | {label} | {max(h['dead_zone']):.3g} | {first} | "
                  f"{h['on_bound_end']} | {h['max_frac_last_half']:.3f} | "
                  f"{h['growth_last_half']:+.4f} | {h['eps0']:.3g} → {h['eps_end']:.3g} | "
                  f"{h['force_final_error']:.3g} | {h['position_final_error']:.3g} |",
                  flush=True)  # fmt: skip
            rows.append({"case": name, "duration": duration, "variant": label,
                         **{k: v for k, v in h.items()
                            if k not in ("t", "beta", "d", "eps", "dead_zone")},
                         "dead_zone_max": max(h["dead_zone"])})  # fmt: skip
        plot_case(name, runs, FIG / f"practice-adaptation-{name}.png")
    with (FIG / "practice-adaptation.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\nwrote {FIG}/practice-adaptation-*.png and practice-adaptation.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())

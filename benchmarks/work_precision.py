"""Work against precision: every engine and fixed-step integrator, at several steps, on six
cases, against a converged reference (issue 22, item 4).

Cases (the shipped scenarios as shipped, but as noted): the UR5 main job; the Panda on the
sphere; the UR5 main job on a stiff surface (k_f = 1e5 N/m); the gap (contact lost and
regained: ``ur5-plane-gap``); the payload pickup; the UR5 main job approaching from 2 cm above
the surface (``task.approach: {height: 0.02, speed: 0.02}``: the contact starts inside a step).
Reference: RK4 at 0.05 ms on the Pinocchio engine. Per run: the contact force's difference
from it sample by sample (RMS, largest, final [N]) and the real-time factor of the compiled
loop (the run's duration over its wall time, after a warm-up run of the case).

Writes the block ``work-precision`` of docs/engines.md and docs/figures/work-precision.png.

Usage: python benchmarks/work_precision.py [--quick] [--figure-only]
  (--quick: RK4 and Euler only; --figure-only: redraw the figure from runs/work-precision.json)
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from _doc_blocks import ROOT, write_block

from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario

PAGE = ROOT / "docs" / "engines.md"
FIGURE = ROOT / "docs" / "figures" / "work-precision.png"
CASES = {
    "ur5 main job": ("ur5-plane-known-stiffness", {}),
    "panda sphere": ("panda-sphere-known-stiffness", {}),
    "ur5 stiff (1e5 N/m)": ("ur5-plane-known-stiffness", {"surface": {"stiffness": 1.0e5}}),
    "ur5 gap": ("ur5-plane-gap", {}),
    "ur5 payload pickup": ("ur5-plane-payload-pickup", {}),
    "ur5 approach": ("ur5-plane-known-stiffness",
                     {"task": {"approach": {"height": 0.02, "speed": 0.02}}}),
}  # fmt: skip
STEPS = (2.5e-4, 5e-4, 1e-3)  # [s]
ADCC = ("rk4", "rk3", "heun", "euler")
MUJOCO = ("mujoco_rk4", "mujoco_euler")


def _setup(name: str, updates: dict, engine: str, integrator: str, h: float):
    data = load_yaml((ROOT / "scenarios" / f"{name}.yaml").read_text())
    sim = {"engine": engine, "integrator": integrator, "physics_dt": h}
    return build_setup(parse_scenario(merge_updates(data, {**updates, "simulation": sim})))


def _run(name, updates, engine, integrator, h):
    rec = run_setup(_setup(name, updates, engine, integrator, h)).record
    return rec


def measure(quick: bool) -> list[dict]:
    rows = []
    for case, (name, updates) in CASES.items():
        ref = _run(name, updates, "pinocchio", "rk4", 5e-5)
        for engine, methods in (("pinocchio", ADCC), ("mujoco", ADCC + MUJOCO)):
            for integrator in methods:
                if quick and integrator not in ("rk4", "euler"):
                    continue
                _run(name, updates, engine, integrator, 1e-3)  # warm-up (compile or load)
                for h in STEPS:
                    rec = _run(name, updates, engine, integrator, h)
                    if rec.status != "ok" or rec.t.size != ref.t.size:
                        rows.append({"case": case, "engine": engine, "integrator": integrator,
                                     "h": h, "status": rec.status})  # fmt: skip
                        continue
                    gap = np.abs(rec.f_n - ref.f_n)
                    rows.append({
                        "case": case, "engine": engine, "integrator": integrator, "h": h,
                        "status": "ok", "rms": float(np.sqrt(np.mean(gap**2))),
                        "max": float(gap.max()), "final": float(gap[-1]),
                        "rtf": float(rec.info["duration"] / rec.info["wall_time"]),
                    })  # fmt: skip
                    print(f"{case:22s} {engine:9s} {integrator:12s} {h * 1e3:5.2f} ms "
                          f"rms {rows[-1]['rms']:.2e} max {rows[-1]['max']:.2e} "
                          f"rtf {rows[-1]['rtf']:.0f}", flush=True)  # fmt: skip
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| case | engine | integrator | step [ms] | rms \\|Δf_n\\| [N] | max \\|Δf_n\\| [N] | "
             "final \\|Δf_n\\| [N] | real-time factor |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"| {r['case']} | {r['engine']} | {r['integrator']} | "
                         f"{r['h'] * 1e3:g} | {r['status']} | | | |")  # fmt: skip
            continue
        lines.append(
            f"| {r['case']} | {r['engine']} | {r['integrator']} | {r['h'] * 1e3:g} | "
            f"{r['rms']:.2g} | {r['max']:.2g} | {r['final']:.2g} | {r['rtf']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def figure(rows: list[dict]) -> None:
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    from adcc.plots import new_figure, save_figure

    fig = new_figure((11.0, 7.5))
    axes = fig.subplots(2, 3, sharex=False)
    fig.subplots_adjust(hspace=0.45, wspace=0.32)
    styles = {"rk4": "o", "rk3": "s", "heun": "^", "euler": "v", "mujoco_rk4": "D",
              "mujoco_euler": "x"}  # fmt: skip
    for ax, case in zip(axes.flat, CASES, strict=True):
        for engine, dash in (("pinocchio", "-"), ("mujoco", ":")):
            for integrator, marker in styles.items():
                pts = [(r["rtf"], r["rms"]) for r in rows if r["case"] == case
                       and r["engine"] == engine and r["integrator"] == integrator
                       and r["status"] == "ok"]  # fmt: skip
                if not pts:
                    continue
                x, y = np.array(pts).T
                ax.loglog(x, np.maximum(y, 1e-12), dash, marker=marker, ms=4,
                          label=f"{integrator} ({engine})")  # fmt: skip
        ax.axhline(1e-3, color="0.5", lw=0.8)
        ax.set_title(case, fontsize=9)
        ax.set_xlabel("real-time factor [-]", fontsize=8)
        ax.set_ylabel("rms |Δf_n| [N]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.xaxis.set_major_locator(FixedLocator([20, 50, 100, 200, 400]))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    axes.flat[0].legend(fontsize=6, ncol=2)
    save_figure(fig, FIGURE)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="RK4 and Euler only (a quick look)")
    ap.add_argument("--figure-only", action="store_true", help="redraw from the last rows")
    args = ap.parse_args(argv)
    if args.figure_only:
        figure(json.loads((ROOT / "runs" / "work-precision.json").read_text()))
        return 0
    rows = measure(args.quick)
    write_block(PAGE, "work-precision", table(rows))
    (ROOT / "runs").mkdir(exist_ok=True)
    (ROOT / "runs" / "work-precision.json").write_text(json.dumps(rows, indent=1))
    figure(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())

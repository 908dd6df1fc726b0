"""From theorem to practice: what imperfect sensors and sensor faults do to four controllers.

Runs the shipped planar-arm scenario ``planar2-line-known-stiffness`` (2 s of its task: the
wanted force ramps from 2 to 10 N in the first second while the tool slides along the line)
under the paper's ``adaptive_decentralized`` servo, ``pd_gravity``, ``impedance`` and
``hybrid``, with the non-idealities of ``sensors:`` and the faults of ``faults:`` one at a
time. Numbers are taken over the second half (t >= 1 s, the force at its 10 N plateau):

* force RMS error |f_n − f_nd| [N] and position RMS error |x_c − x_cd| [mm];
* torque chatter: the RMS of the change of τ from one control period to the next [N·m]
  (what noise does to the drives, even where the mean error does not move).

Writes docs/figures/practice-sensors-noise.png (force error and chatter against encoder noise
and against force noise), docs/figures/practice-sensors-dropout.png (a 0.2 s force dropout, NaN
and frozen, for hybrid and for the adaptive servo with unknown stiffness) and prints Markdown
tables of the measured numbers.

Usage: python benchmarks/practice_sensors.py [--out-dir docs/figures] [--quick]
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import time
from pathlib import Path

import numpy as np

from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario

ROOT = Path(__file__).resolve().parent.parent
KNOWN = "planar2-line-known-stiffness"
UNKNOWN = "planar2-line-unknown-stiffness"
CONTROLLERS = ("adaptive_decentralized", "pd_gravity", "impedance", "hybrid")
DURATION = 2.0  # [s]
STEADY = 1.0  # [s]: metrics over t >= STEADY
DROP = {"start": 0.5, "duration": 0.2}  # [s], while the wanted force ramps up
LONG = {"start": 0.5, "duration": 1.0}  # [s]

#: One non-ideality at a time, at a level a real arm has (table rows).
CASES = {
    "ideal": {},
    "encoders 14 bit, velocity differenced": {
        "sensors": {"encoders": {"resolution": 2 * math.pi / 2**14, "velocity": "differenced"}}},
    "encoders 14 bit, differenced, 200 Hz low-pass": {
        "sensors": {"encoders": {"resolution": 2 * math.pi / 2**14, "velocity": "differenced",
                                 "velocity_cutoff_hz": 200.0}}},
    "encoder noise 1e-4 rad, differenced, 200 Hz": {
        "sensors": {"encoders": {"noise_std": 1e-4, "velocity": "differenced",
                                 "velocity_cutoff_hz": 200.0}}},
    "force noise 0.5 N": {"sensors": {"force": {"noise_std": 0.5}}},
    "force bias +0.5 N": {"sensors": {"force": {"bias": 0.5}}},
    "force 100 Hz low-pass": {"sensors": {"force": {"cutoff_hz": 100.0}}},
    "force delay 5 ms": {"sensors": {"force": {"delay_steps": 5}}},
    "force sensor at 100 Hz": {"sensors": {"force": {"rate": 100.0}}},
    "encoder glitch 0.05 rad (joint 2, t = 1.5 s)": {
        "faults": {"encoder_glitch": [{"time": 1.5, "joint": 1, "jump": 0.05}]}},
    "encoder glitch, guard's check off": {
        "faults": {"encoder_glitch": [{"time": 1.5, "joint": 1, "jump": 0.05}],
                   "guard": {"encoder_check": "off"}}},
}  # fmt: skip

ENCODER_NOISE = (0.0, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3)  # [rad]
FORCE_NOISE = (0.0, 0.1, 0.3, 1.0, 3.0)  # [N]


def scenario(base: str, ctype: str, **updates):
    data = load_yaml((ROOT / "scenarios" / f"{base}.yaml").read_text())
    path = data["task"]["path"]
    scale = DURATION / data["task"]["duration"]  # the shipped speed along the line
    path["end"] = [a + scale * (b - a) for a, b in zip(path["start"], path["end"], strict=True)]
    data = merge_updates(data, {"task": {"duration": DURATION}})
    data = merge_updates(data, {"controller": {"type": ctype}})
    return parse_scenario(merge_updates(data, copy.deepcopy(updates)))


def measure(result) -> dict:
    rec = result.record
    if rec.status != "ok":
        return {"status": rec.status, "force": math.nan, "position": math.nan,
                "chatter": math.nan, "events": len(result.events)}  # fmt: skip
    w = rec.t >= STEADY
    ef = rec.f_n - rec.f_nd
    ex = np.linalg.norm(np.atleast_2d(rec.x_c - rec.x_cd).reshape(rec.t.size, -1), axis=1)
    dtau = np.diff(rec.tau[w], axis=0)
    return {"status": result.status, "force": float(np.sqrt(np.mean(ef[w] ** 2))),
            "position": 1e3 * float(np.sqrt(np.mean(ex[w] ** 2))),
            "chatter": float(np.sqrt(np.mean(dtau**2))), "events": len(result.events)}  # fmt: skip


def run(base: str, ctype: str, **updates) -> dict:
    return measure(run_setup(build_setup(scenario(base, ctype, **updates))))


def table(rows: dict[str, dict[str, dict]], key: str, fmt: str) -> str:
    head = "| case | " + " | ".join(CONTROLLERS) + " |"
    lines = [head, "|---" * (len(CONTROLLERS) + 1) + "|"]
    for case, per in rows.items():
        cells = []
        for c in CONTROLLERS:
            m = per[c]
            cells.append(
                m["status"]
                if m["status"] not in ("ok", "implausible") or math.isnan(m[key])
                else format(m[key], fmt) + ("*" if m["status"] == "implausible" else "")
            )
        lines.append(f"| {case} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def noise_figure(enc: dict, force: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    for col, (data, levels, label) in enumerate((
            (enc, ENCODER_NOISE, "encoder noise σ [rad] (velocity differenced, 200 Hz)"),
            (force, FORCE_NOISE, "force sensor noise σ_f [N]"))):  # fmt: skip
        x = np.array(levels, float)
        xplot = np.where(x > 0, x, x[1] / 3)  # the ideal point on the log axis
        for c in CONTROLLERS:
            f = [data[(c, lv)]["force"] for lv in levels]
            ch = [data[(c, lv)]["chatter"] for lv in levels]
            axes[0, col].plot(xplot, f, "o-", label=c)
            axes[1, col].plot(xplot, ch, "o-", label=c)
        for row, ylabel in enumerate(("force RMS error, t ≥ 1 s [N]",
                                      "torque chatter RMS Δτ per period [N·m]")):  # fmt: skip
            ax = axes[row, col]
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(label + " (leftmost point: none)")
            ax.set_ylabel(ylabel)
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend()
    fig.suptitle("planar2, known stiffness, f_nd = 10 N: one sensor non-ideality at a time")
    fig.savefig(out, dpi=120)
    plt.close(fig)


def dropout_figure(runs: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), constrained_layout=True, sharex=True)
    for col, (title, cases) in enumerate(runs.items()):
        for label, res in cases.items():
            if "1 s" in label:
                continue
            rec = res.record
            if rec.status != "ok":
                label += f" ({rec.status} at {rec.stop_time:.3f} s)"
            axes[0, col].plot(rec.t, rec.f_n, label=label, lw=1.2)
            axes[1, col].semilogy(rec.t, np.abs(rec.f_n - rec.f_nd) + 1e-4, lw=1.0)
        first = next(iter(cases.values())).record
        axes[0, col].plot(first.t, first.f_nd, "k--", lw=0.8, label="f_nd")
        axes[0, col].set_title(title)
        axes[1, col].set_xlabel("t [s]")
        for ax in axes[:, col]:
            ax.axvspan(DROP["start"], DROP["start"] + DROP["duration"], color="0.88")
            ax.grid(True, alpha=0.3)
            ax.set_xlim(0.2, DURATION)
    axes[0, 0].set_ylabel("normal force f_n [N] (grey: dropout)")
    axes[1, 0].set_ylabel("|f_n − f_nd| [N]")
    axes[0, 0].legend(fontsize=8)
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--quick", action="store_true", help="fewer levels (a smoke test)")
    args = ap.parse_args(argv)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    global ENCODER_NOISE, FORCE_NOISE
    if args.quick:
        ENCODER_NOISE, FORCE_NOISE = ENCODER_NOISE[::3], FORCE_NOISE[::2]

    rows = {case: {c: run(KNOWN, c, **upd) for c in CONTROLLERS} for case, upd in CASES.items()}
    print(f"planar2-line-known-stiffness, {DURATION:g} s, metrics over t >= {STEADY:g} s "
          "(* = implausible)\n")  # fmt: skip
    print("Force RMS error [N]\n")
    print(table(rows, "force", ".3f"))
    print("\nPosition RMS error [mm]\n")
    print(table(rows, "position", ".3f"))
    print("\nTorque chatter, RMS of Δτ per period [N·m]\n")
    print(table(rows, "chatter", ".4f"))
    print("\nGuard events\n")
    print(table(rows, "events", "d"))

    enc = {(c, s): run(KNOWN, c, sensors={"encoders": {
        "noise_std": s, "velocity": "differenced", "velocity_cutoff_hz": 200.0}})
        for c in CONTROLLERS for s in ENCODER_NOISE}  # fmt: skip
    force = {(c, s): run(KNOWN, c, sensors={"force": {"noise_std": s}})
             for c in CONTROLLERS for s in FORCE_NOISE}  # fmt: skip
    print("\nForce RMS error [N] / torque chatter [N·m] against encoder noise σ [rad] "
          "(differenced, 200 Hz)\n")  # fmt: skip
    print("| σ [rad] | " + " | ".join(CONTROLLERS) + " |")
    print("|---" * (len(CONTROLLERS) + 1) + "|")
    for s in ENCODER_NOISE:
        print(f"| {s:g} | " + " | ".join(
            f"{enc[(c, s)]['force']:.3g} / {enc[(c, s)]['chatter']:.3g}" for c in CONTROLLERS)
            + " |")  # fmt: skip
    print("\nForce RMS error [N] / torque chatter [N·m] against force noise σ_f [N]\n")
    print("| σ_f [N] | " + " | ".join(CONTROLLERS) + " |")
    print("|---" * (len(CONTROLLERS) + 1) + "|")
    for s in FORCE_NOISE:
        print(f"| {s:g} | " + " | ".join(
            f"{force[(c, s)]['force']:.3g} / {force[(c, s)]['chatter']:.3g}"
            for c in CONTROLLERS) + " |")  # fmt: skip
    noise_figure(enc, force, out / "practice-sensors-noise.png")

    gen = {"controller": {"generator": {"variant": "estimated_stiffness"}}}
    cases = (("no fault", {}),
             ("NaN 0.2 s", {"faults": {"force_dropout": [DROP]}}),
             ("frozen 0.2 s", {"faults": {"force_dropout": [{**DROP, "reading": "frozen"}]}}),
             ("NaN 1 s", {"faults": {"force_dropout": [LONG]}}),
             ("NaN, guard off", {"faults": {"force_dropout": [DROP],
                                            "guard": {"enabled": False}}}))  # fmt: skip
    drops = {
        "hybrid, known stiffness": {
            label: run_setup(build_setup(scenario(KNOWN, "hybrid", **upd)))
            for label, upd in cases},
        "adaptive_decentralized, unknown stiffness": {
            label: run_setup(build_setup(scenario(UNKNOWN, "adaptive_decentralized",
                                                  **merge_updates(copy.deepcopy(gen), upd))))
            for label, upd in cases},
    }  # fmt: skip
    print(f"\nForce dropout at t = {DROP['start']:g} s for {DROP['duration']:g} s\n")
    print("| controller | case | status | max abs(f_n − f_nd) in the dropout [N] | "
          "max after it [N] | RMS from 0.4 s after [N] | max path error after [mm] | "
          "max tool speed after [m/s] | NaN in τ applied | events |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for title, cases in drops.items():
        for label, res in cases.items():
            rec = res.record
            ef = np.abs(rec.f_n - rec.f_nd)
            if rec.status != "ok":
                print(
                    f"| {title} | {label} | {rec.status} at {rec.stop_time:.3f} s "
                    f"({rec.reason}) | | | | | | {int(np.isnan(rec.tau_applied).sum())} | |"
                )
                continue
            d = LONG if "1 s" in label else DROP
            inside = (rec.t >= d["start"]) & (rec.t < d["start"] + d["duration"])
            after = rec.t >= d["start"] + d["duration"]
            late = rec.t >= d["start"] + d["duration"] + 0.4
            ex = 1e3 * np.abs(rec.x_c - rec.x_cd).max(axis=1)
            speed = np.linalg.norm(np.diff(rec.position, axis=0), axis=1) / np.diff(rec.t)
            kinds = ", ".join(f"{e['kind']} {e['duration']:.3f} s" for e in res.events) or "-"
            print(f"| {title} | {label} | {res.status} | {ef[inside].max():.3f} | "
                  f"{ef[after].max():.3f} | {np.sqrt(np.mean(ef[late] ** 2)):.3f} | "
                  f"{ex[after].max():.2f} | {speed[after[1:]].max():.3f} | "
                  f"{int(np.isnan(rec.tau_applied).sum())} | "
                  f"{kinds} |")  # fmt: skip
    dropout_figure(drops, out / "practice-sensors-dropout.png")
    print(
        f"\nfigures: {out / 'practice-sensors-noise.png'}, "
        f"{out / 'practice-sensors-dropout.png'}; wall {time.perf_counter() - wall:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

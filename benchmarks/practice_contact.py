"""Contact transitions (issue 9, item 3): a gap in the surface, and a wanted force to zero and back.

Runs, on the UR5 pressing 10 N on a plane with a 2 cm gap across its 10 cm path
(``surface.gaps: [{from: 0.04, to: 0.06}]``):

1. every controller of the registry with k_f known (the planned reference goes on through the
   gap as if the surface did), and every controller with a force loop with k_f unknown (the
   online planner's generator and its no-contact rule): contact lost time, losses, re-contact
   peak, final force error, status;
2. the adaptive servo with k_f unknown, the no-contact rule on (default) and off
   (``search_force`` so large the hold never binds), at path speeds of 1–8 cm/s (mean speed
   over the run): re-contact peak and the generator's largest depth in the gap;
3. the re-contact peak against the surface stiffness (k_f unknown, rule on, and known);
4. a wanted force 10 → 0 → 10 N on the plane without gap (four controllers, k_f known and
   unknown): the loss while f_nd = 0 is planned, and the force must come back.

The plane's stiffness is 10⁴ N/m unless said (``scenarios/ur5-plane-gap.yaml``); 5 s runs (the
shipped scenario takes 10 s: 1 cm/s).

Prints Markdown tables, writes ``docs/figures/practice-contact.csv`` and the figures
``docs/figures/practice-contact-force.png`` (force through the gap, several controllers, and
the generator's depth with the rule on and off) and
``docs/figures/practice-contact-speed.png`` (re-contact peak vs path speed).

Usage: python benchmarks/practice_contact.py [--quick]
"""

from __future__ import annotations

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _util import ROOT, load_with

from adcc.controllers import CONTROLLERS
from adcc.exceptions import AdccError
from adcc.run import run_setup
from adcc.scenario import build_setup

GAP = [{"from": 0.04, "to": 0.06}]
FIG = ROOT / "docs" / "figures"
K_DEFAULT = 1.0e4  # N/m, as scenarios/ur5-plane-gap.yaml
NO_RULE = 1.0e9  # search_force [N]: the hold never binds (the generator as before the rule)
#: Controllers drawn in the force figure (hybrid's spikes, ~4 kN, are in the table only).
TRACED = ("adaptive_decentralized", "dob_decentralized", "pid", "impedance", "pd_gravity")


def _gap_run(stiffness: str, controller: str, duration: float = 5.0, k: float | None = None,
             search_force: float | None = None, gaps=GAP, force=None):  # fmt: skip
    """One UR5 gap run; (result or None, message)."""
    base = "ur5-plane-known-stiffness" if stiffness == "known" else "ur5-plane-gap"
    ctrl: dict = {"type": controller, "stiffness": stiffness}
    if stiffness == "unknown":
        gen = {"lambda_f": 1.0, "variant": "estimated_stiffness", "stiffness_guess": 1.0e4}
        if search_force is not None:
            gen["search_force"] = search_force
        ctrl["generator"] = gen
    surface = {"gaps": gaps, "stiffness": K_DEFAULT if k is None else k}
    task = {"duration": duration}
    if force is not None:
        task["force"] = force
    try:
        scn = load_with(base, surface=surface, controller=ctrl, task=task)
        return run_setup(build_setup(scn)), ""
    except AdccError as err:
        return None, str(err).splitlines()[0]


def _gap_window(res) -> np.ndarray:
    """Samples while the wanted path is over the gap."""
    x = res.record.x_cd[:, 0]
    return (x > GAP[0]["from"]) & (x < GAP[0]["to"])


def _row(label: str, res, msg: str) -> dict:
    if res is None:
        return {"case": label, "status": "refused", "message": msg}
    m, r = res.metrics, res.record
    gap = _gap_window(res)
    dd = r.signals.get("generator.depth_d")
    if not gap.any():
        dd = None
    return {
        "case": label,
        "status": res.status,
        "planned_gap_time": float(np.count_nonzero(gap) * (r.t[1] - r.t[0])),
        "contact_lost_time": m["contact_lost_time"],
        "contact_lost_unplanned_time": m["contact_lost_unplanned_time"],
        "contact_losses": m["contact_losses"],
        "recontact_force_peak": m["recontact_force_peak"],
        "force_final_error": m["force_final_error"],
        "max_depth_d_in_gap_mm": float(1e3 * dd[gap].max()) if dd is not None else float("nan"),
        "message": (r.reason or "; ".join(res.implausible))[:80],
    }


def _print(rows: list[dict], keys: tuple[str, ...]) -> None:
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for row in rows:
        cells = []
        for k in keys:
            v = row.get(k, "")
            cells.append(f"{v:.3g}" if isinstance(v, float) else str(v))
        print("| " + " | ".join(cells) + " |")


def main(quick: bool = False) -> None:
    rows: list[dict] = []
    traces = {}
    # 1. every controller
    for name in sorted(CONTROLLERS):
        res, msg = _gap_run("known", name)
        rows.append(_row(f"{name}, k_f known", res, msg))
        if res is not None and name in TRACED:
            traces[f"{name} (known)"] = res.record
    for name in sorted(CONTROLLERS):
        if not CONTROLLERS[name].has("plans_contact"):
            continue
        res, msg = _gap_run("unknown", name)
        rows.append(_row(f"{name}, k_f unknown", res, msg))
    keys = ("case", "status", "planned_gap_time", "contact_lost_time", "contact_losses",
            "recontact_force_peak", "force_final_error", "max_depth_d_in_gap_mm",
            "message")  # fmt: skip
    print("\n### Every controller through the gap (UR5, 10 N, 2 cm gap, 5 s)\n")
    _print(rows, keys)
    # 2. the rule on and off, against the path speed
    durations = (2.5, 5.0) if quick else (1.25, 2.5, 5.0, 10.0)
    speed_rows = []
    rule = {}
    for dur in durations:
        for label, sf in (("rule on", None), ("rule off", NO_RULE)):
            res, msg = _gap_run("unknown", "adaptive_decentralized", dur, search_force=sf)
            row = _row(f"adaptive, k_f unknown, {label}", res, msg)
            row["speed_cm_s"] = 10.0 / dur
            speed_rows.append(row)
            if dur == 5.0 and res is not None:
                rule[label] = res.record
        res, msg = _gap_run("known", "adaptive_decentralized", dur)
        row = _row("adaptive, k_f known", res, msg)
        row["speed_cm_s"] = 10.0 / dur
        speed_rows.append(row)
    print("\n### Re-contact against path speed (adaptive servo; mean speed over the 10 cm)\n")
    _print(speed_rows, ("case", "speed_cm_s", "status", "contact_lost_time",
                        "recontact_force_peak", "max_depth_d_in_gap_mm"))  # fmt: skip
    # 3. stiffness
    k_rows = []
    for k in (3.0e3, 2.0e4) if quick else (3.0e3, 2.0e4, 1.0e5):
        res, msg = _gap_run("unknown", "adaptive_decentralized", k=k)
        row = _row(f"adaptive, k_f unknown = {k:.0e} N/m", res, msg)
        row["stiffness"] = k
        k_rows.append(row)
        res, msg = _gap_run("known", "adaptive_decentralized", k=k)
        row = _row(f"adaptive, k_f known = {k:.0e} N/m", res, msg)
        row["stiffness"] = k
        k_rows.append(row)
    print("\n### Re-contact against stiffness (adaptive servo, 2 cm/s)\n")
    _print(k_rows, ("case", "status", "contact_lost_time", "recontact_force_peak",
                    "max_depth_d_in_gap_mm"))  # fmt: skip
    # 4. a wanted force to zero and back, no gap
    pulse = {"profile": "steps", "times": [0.0, 1.5, 3.0], "values": [10.0, 0.0, 10.0],
             "smoothing": 0.2}  # fmt: skip
    p_rows = []
    for name in ("adaptive_decentralized", "pid", "impedance", "dob_decentralized"):
        for stiffness in ("known", "unknown"):
            res, msg = _gap_run(stiffness, name, gaps=[], force=pulse)
            p_rows.append(_row(f"{name}, k_f {stiffness}, f_nd 10 → 0 → 10 N", res, msg))
    print("\n### A wanted force to zero and back (UR5, no gap, 5 s)\n")
    _print(p_rows, ("case", "status", "contact_lost_time", "contact_lost_unplanned_time",
                    "contact_losses", "recontact_force_peak", "force_final_error"))  # fmt: skip
    _write_csv(rows + speed_rows + k_rows + p_rows)
    _figures(traces, rule, speed_rows)


def _write_csv(rows: list[dict]) -> None:
    keys = sorted({k for r in rows for k in r})
    keys.remove("case")
    with open(FIG / "practice-contact.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, ["case", *keys])
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _figures(traces: dict, rule: dict, speed_rows: list[dict]) -> None:
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    ax = axes[0]
    for label, r in traces.items():
        ax.plot(r.t, r.f_n, label=label, lw=1.0)
    if traces:
        r = next(iter(traces.values()))
        ax.plot(r.t, r.f_nd, "k--", lw=0.8, label="wanted")
        x = r.x_cd[:, 0]
        gap = (x > GAP[0]["from"]) & (x < GAP[0]["to"])
        ax.fill_between(r.t, 0, 1, where=gap, color="0.85", transform=ax.get_xaxis_transform(),
                        label="path over the gap")  # fmt: skip
    ax.set_ylabel("normal force f_n [N]")
    ax.set_ylim(0.0, 40.0)
    ax.set_title("UR5, 10 N on a plane with a 2 cm gap (k_f known)")
    ax.legend(fontsize=7, ncol=3)
    ax = axes[1]
    for label, r in rule.items():
        ax.plot(r.t, 1e3 * r.signals["generator.depth_d"], label=f"δ_d, {label}")
        ax.plot(r.t, 1e3 * np.where(r.f_n > 0, r.delta, np.nan), ":", lw=0.8,
                label=f"tool depth in contact, {label}")  # fmt: skip
    ax.set_ylabel("depth [mm]")
    ax.set_xlabel("t [s]")
    ax.set_title("k_f unknown: the generator's depth with the no-contact rule on and off")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(FIG / "practice-contact-force.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    for case in sorted({r["case"] for r in speed_rows}):
        pts = [(r["speed_cm_s"], r["recontact_force_peak"]) for r in speed_rows
               if r["case"] == case and "recontact_force_peak" in r]  # fmt: skip
        if pts:
            v, p = zip(*pts, strict=True)
            ax.plot(v, p, "o-", label=case)
    ax.axhline(1.25 * 10 + 1, color="k", ls=":", lw=0.8, label="1.25 f_d + 1 N")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks([1, 2, 4, 8], ["1", "2", "4", "8"])
    ax.minorticks_off()
    ax.set_xlabel("mean path speed [cm/s]")
    ax.set_ylabel("re-contact force peak [N]")
    ax.set_title("Re-contact after a 2 cm gap (UR5, f_d = 10 N)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(FIG / "practice-contact-speed.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)

"""Every controller of the registry under each non-ideality of docs/practice.md, on one scenario.

The UR5 presses 10 N on a plane (``scenarios/ur5-plane-known-stiffness.yaml``, 5 s, k_f known,
payload 0.5 kg, the (2.2) disturbance) and slides 10 cm. Each row changes one thing:

* ``ideal``: the shipped scenario;
* ``encoders 16 bit``: 2π/2¹⁶ rad resolution, 1e-5 rad noise, velocity differenced and
  low-passed at 200 Hz;
* ``force sensor``: 0.5 N noise, +0.5 N bias, 100 Hz low-pass, 250 Hz rate;
* ``Coulomb 4 %``: joint friction f_c = 4 % of each rated torque, b = 0.1 N·m·s/rad;
* ``links × 1.3``: every link's mass and inertia × 1.3;
* ``pickup 3 kg``: the payload goes from 0.5 to 3.5 kg at t = 2.5 s;
* ``gap 2 cm``: no surface for 4–6 cm along the path (the re-contact peak is printed too);
* ``dropout 0.2 s``: the force sensor reads NaN for 0.2 s from t = 2 s (the input guard).

Cells: final force error [N] (mean |f_n − f_nd| over the last 10 %), with the run's status when
it is not ``ok``; for the gap the re-contact peak [N] follows a slash. Writes
``docs/figures/practice-summary.csv`` and the table of docs/practice.md (a generated block,
``benchmarks/_doc_blocks.py``), which ``tests/test_docs_figures.py`` checks against the csv and
against fresh runs of some rows.

Usage: python benchmarks/practice_summary.py [--check]
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

from _doc_blocks import read_block, write_block
from _util import ROOT, load_with

from adcc.compare import build_for
from adcc.controllers import CONTROLLERS
from adcc.exceptions import AdccError
from adcc.parts import FROM_FILES
from adcc.run import run_setup

BASE = "ur5-plane-known-stiffness"
PAGE = ROOT / "docs" / "practice.md"
BLOCK = "practice-summary"
CSV = ROOT / "docs" / "figures" / "practice-summary.csv"
RATED = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]  # [N·m] the UR5's effort limits (URDF)
ROWS = {
    "ideal": {},
    "encoders 16 bit": {"sensors": {"encoders": {"resolution": 2 * math.pi / 2**16,
                                                 "noise_std": 1.0e-5,
                                                 "velocity": "differenced",
                                                 "velocity_cutoff_hz": 200.0}}},
    "force sensor": {"sensors": {"force": {"noise_std": 0.5, "bias": 0.5, "cutoff_hz": 100.0,
                                           "rate": 250.0}}},
    "Coulomb 4 %": {"plant": {"friction": {"coulomb": [0.04 * r for r in RATED],
                                           "viscous": 0.1}}},
    "links × 1.3": {"plant": {"link_mass_scale": 1.3}},
    "pickup 3 kg": {"plant": {"payload_changes": [{"time": 2.5, "payload": 3.5}]}},
    "gap 2 cm": {"surface": {"gaps": [{"from": 0.04, "to": 0.06}]}},
    "dropout 0.2 s": {"faults": {"force_dropout": [{"start": 2.0, "duration": 0.2,
                                                    "reading": "nan"}]}},
}  # fmt: skip


def cell_text(row: str, out: dict) -> str:
    """The table's cell of one run's csv row (3 significant digits)."""
    status = out["status"]
    if status == "refused":
        return "refused"
    text = f"{float(out['force_final_error']):.3g}"
    if row.startswith("gap"):
        text += f" / {float(out['recontact_force_peak']):.3g}"
    if status != "ok":
        text += " (impl.)" if status == "implausible" else f" ({status})"
    return text


def run_cell(row: str, kind: str) -> dict:
    """One run: its csv row."""
    out = {"row": row, "controller": kind}
    try:
        setup, _ = build_for(load_with(BASE, **ROWS[row]), kind)
    except AdccError as err:
        out["status"] = "refused"
        out["message"] = str(err).splitlines()[0]
        return out
    res = run_setup(setup)
    m = res.metrics
    status = res.record.status if res.record.status != "ok" else (
        "implausible" if res.implausible else "ok")  # fmt: skip
    out.update(status=status, force_final_error=m["force_final_error"],
               force_peak=m["force_peak"], recontact_force_peak=m.get("recontact_force_peak"),
               max_torque=m["max_torque"], fault_events=m.get("fault_events"))  # fmt: skip
    return out


def kinds() -> list[str]:
    """The table's columns: the paper's servo and its per-joint relatives first, then the
    centralized laws, then the two servos without a force goal; any other registered
    controller after them."""
    order = ("adaptive_decentralized", "pid", "dob_decentralized", "pd_gravity", "computed_torque",
             "impedance", "hybrid", "parallel", "admittance", "pd",
             "adaptive_position")  # fmt: skip
    built = {k for k in CONTROLLERS if not CONTROLLERS[k].has(FROM_FILES)}  # not exported
    return [k for k in order if k in built] + sorted(built - set(order))


def table(rows: list[dict]) -> str:
    """The Markdown table (the page's block) of the csv rows."""
    by = {(r["row"], r["controller"]): r for r in rows}
    cols = kinds()
    lines = ["| | " + " | ".join(f"`{k}`" for k in cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for row in ROWS:
        lines.append(f"| {row} | " + " | ".join(cell_text(row, by[row, k]) for k in cols) + " |")
    return "\n".join(lines) + "\n"


def read_csv(path: Path = CSV) -> list[dict]:
    """The csv rows the script wrote."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--check",
        action="store_true",
        help="run, and print the cells that differ from the page (exit 1 if any)",
    )
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = [run_cell(row, kind) for row in ROWS for kind in kinds()]
    print(f"{len(rows)} runs in {time.perf_counter() - t0:.0f} s\n")
    text = table(rows)
    print(text)
    if args.check:
        same = text == read_block(PAGE, BLOCK)
        print("the page's table reproduces" if same else "the page's table differs")
        sys.exit(0 if same else 1)
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("row", "controller"), k))
    with open(CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)
    write_block(PAGE, BLOCK, text)
    print(f"wrote {CSV.relative_to(ROOT)} and the table of {PAGE.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

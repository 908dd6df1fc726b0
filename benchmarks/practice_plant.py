"""Plant changes against controllers: joint friction and link masses off by a factor.

The shipped ``ur5-plane-known-stiffness`` scenario (5 s, 10 N wanted on a plane, payload
0.5 kg and the (2.2) disturbance in the plant) is run

* with Coulomb friction f_c,i = c × rated torque of joint i, c = 0 … 6 % (v_s = 0.01 rad/s,
  no viscous part), and once with viscous friction b_i = 1 % of the rated torque per rad/s;
* with every link's mass and inertia × 0.5 … 2 (``plant.link_mass_scale``; the payload kept),

under the paper's servo (adaptation on, and off: the same gains with the estimates frozen;
and with its rough inertias from the unscaled model, ``rough_inertia: model``, instead of the
drives' identification of the real arm),
``pd_gravity``, ``computed_torque`` and ``impedance`` (both with their default nominal model:
the unscaled arm ×0.9, no payload, no friction) and ``dob_decentralized``. Each run's final
force error (mean |f − f_d| over the last 10 %), peak torque relative to the rating and status
are printed as a Markdown table and drawn in ``docs/figures/practice-plant-friction.png`` and
``docs/figures/practice-plant-mass.png``. A setup that cannot be built (the drives cannot
identify their inertia, or the coupling check refuses) is a row ``refused``.

Usage: python benchmarks/practice_plant.py [--out docs/figures]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from _util import ROOT, load_with

from adcc.compare import build_for
from adcc.exceptions import AdccError
from adcc.run import run_setup

BASE = "ur5-plane-known-stiffness"
#: (label, controller type, controller overrides)
CASES = (
    ("adaptive (default)", "adaptive_decentralized", {}),
    ("adaptive, adaptation off", "adaptive_decentralized", {"adaptation": "off"}),
    ("adaptive, m̄ = model", "adaptive_decentralized", {"gains": {"rough_inertia": "model"}}),
    ("dob_decentralized", "dob_decentralized", {}),
    ("pd_gravity", "pd_gravity", {}),
    ("computed_torque (nominal)", "computed_torque", {}),
    ("impedance (nominal)", "impedance", {}),
)
COULOMB = (0.0, 0.01, 0.02, 0.04, 0.06)  # × rated torque [N·m]
VISCOUS = 0.01  # × rated torque per rad/s [N·m·s/rad]
MASS = (0.5, 0.7, 1.0, 1.3, 1.6, 2.0)
RATED = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])  # the UR5's (robots registry)


def run_case(kind: str, controller: dict, plant: dict) -> dict:
    """One run: metrics, or status ``refused`` with the reason."""
    scn = load_with(BASE, controller={"type": kind, **controller}, plant=plant)
    try:
        setup, _ = build_for(scn, kind)
    except AdccError as err:
        return {"status": "refused", "reason": str(err).splitlines()[0],
                "force_final_error": math.nan, "torque_ratio": math.nan}  # fmt: skip
    result = run_setup(setup)
    m, rec = result.metrics, result.record
    reason = rec.reason or "; ".join(result.implausible)
    return {"status": result.status, "reason": reason,
            "force_final_error": m["force_final_error"],
            "torque_ratio": float((np.abs(rec.tau) / setup.robot.rated_torque).max()),
            "force_rms_error": m["force_rms_error"],
            "position_final_error": m["position_final_error"],
            }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    args = parser.parse_args()
    friction = {}
    for c in COULOMB:
        plant = {"friction": {"coulomb": (c * RATED).tolist()}}
        friction[c] = {label: run_case(kind, ctrl, plant) for label, kind, ctrl in CASES}
    viscous = {label: run_case(kind, ctrl, {"friction": {"viscous": (VISCOUS * RATED).tolist()}})
               for label, kind, ctrl in CASES}  # fmt: skip
    mass = {}
    for f in MASS:
        mass[f] = {label: run_case(kind, ctrl, {"link_mass_scale": f})
                   for label, kind, ctrl in CASES}  # fmt: skip

    def cell(r):
        if r["status"] == "refused":
            return "refused"
        tag = "" if r["status"] == "ok" else f" ({r['status']})"
        return f"{r['force_final_error']:.3g} / {r['torque_ratio']:.2f}{tag}"

    labels = [c[0] for c in CASES]
    print("Final force error [N] / peak |τ_i|/τ_rated,i, UR5, 10 N wanted\n")
    print("| plant | " + " | ".join(labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    for c, rows in friction.items():
        print(f"| Coulomb {100 * c:g} % rated | " + " | ".join(cell(rows[k]) for k in labels)
              + " |")  # fmt: skip
    print(f"| viscous {100 * VISCOUS:g} % rated·s/rad | "
          + " | ".join(cell(viscous[k]) for k in labels) + " |")  # fmt: skip
    for f, rows in mass.items():
        print(f"| link masses × {f:g} | " + " | ".join(cell(rows[k]) for k in labels) + " |")
    print()
    for name, d in (
        *((f"Coulomb {100 * c:g} %", v) for c, v in friction.items()),
        ("viscous", viscous),
        *((f"masses × {f:g}", v) for f, v in mass.items()),
    ):
        for label, r in d.items():
            if r["status"] != "ok":
                print(f"- {name}, {label}: {r['status']}: {r['reason']}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, data, xs, xlabel in (
        ("friction", friction, [100 * c for c in COULOMB], "Coulomb friction f_c,i [% of rated]"),
        ("mass", mass, list(MASS), "link mass and inertia factor [-]"),
    ):
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
        for label in labels:
            err = [data[k][label]["force_final_error"] for k in data]
            tau = [data[k][label]["torque_ratio"] for k in data]
            ax1.plot(xs, err, "o-", label=label)
            ax2.plot(xs, tau, "o-", label=label)
        ax1.set_yscale("log")
        ax1.set_xlabel(xlabel)
        ax1.set_ylabel("final force error [N] (10 N wanted)")
        ax2.set_xlabel(xlabel)
        ax2.set_ylabel("peak |τ_i| / τ_rated,i [-]")
        ax1.grid(True, which="both", alpha=0.3)
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize=8)
        fig.suptitle(f"UR5 on a plane ({BASE}): {name} in the plant; missing points: refused")
        fig.tight_layout()
        path = out / f"practice-plant-{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        print(f"\nwrote {path}")


if __name__ == "__main__":
    main()

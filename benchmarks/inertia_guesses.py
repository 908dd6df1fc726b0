"""How the default design fares with a user's inertia guess instead of the drives' measurement.

For four shipped scenarios (5 s each), the measured inertias are replaced by guesses: scaled
on every joint, one number for all joints, or scaled per joint by 10^U(−1, 1) (three seeded
draws). Each cell gives the final force error [N] and, where the coupling check's (S8) fails
(sampled damping ν = T λ_max(M⁻¹C) ≥ 2, docs/derivation.md §8), "ν = …, chatters": such runs
are refused by default and run here with ``controller.coupling_check: warn``.

Prints the Markdown table of docs/derivation.md §8.

Usage: python benchmarks/inertia_guesses.py
"""

from __future__ import annotations

import numpy as np
from _util import load_with

from adcc.procedures.identification import identify_joints
from adcc.run import run_setup
from adcc.scenario import build_setup

SCENARIOS = {"UR5": "ur5-plane-known-stiffness", "planar2": "planar2-line-known-stiffness",
             "planar3": "planar3-line-known-stiffness",
             "Panda": "panda-sphere-known-stiffness"}  # fmt: skip


def guesses(true: np.ndarray) -> dict[str, list[np.ndarray]]:
    rng = np.random.default_rng(0)
    draws = [true * 10.0 ** rng.uniform(-1.0, 1.0, true.size) for _ in range(3)]
    return {
        "measured (default)": [true],
        "×0.1": [0.1 * true],
        "×0.3": [0.3 * true],
        "×3": [3.0 * true],
        "×10": [10.0 * true],
        "one number: the mean": [np.full_like(true, true.mean())],
        "one number: 1 kg·m²": [np.ones_like(true)],
        "×10^U(−1,1) per joint (3 draws)": draws,
    }


def cell(name: str, value: np.ndarray) -> tuple[float, float]:
    """(final force error [N], ν) of one run."""
    scn = load_with(name, controller={"coupling_check": "warn",
                                      "gains": {"rough_inertia": value.tolist()}})  # fmt: skip
    setup = build_setup(scn)
    result = run_setup(setup)
    assert result.record.status == "ok", (name, result.record.reason)
    return result.metrics["force_final_error"], setup.coupling.damping


def main() -> None:
    columns = {}
    for label, name in SCENARIOS.items():
        setup = build_setup(load_with(name, task={"duration": 0.05}))
        true = identify_joints(setup.robot, setup.q0, 1.0e-3).inertia
        columns[label] = {row: [cell(name, v) for v in values]
                          for row, values in guesses(true).items()}  # fmt: skip
    print("| guess | " + " | ".join(columns) + " |")
    print("|---|" + "---|" * len(columns))
    for row in next(iter(columns.values())):
        out = []
        for label in columns:
            runs = columns[label][row]
            errs = [e for e, _ in runs]
            text = (f"{errs[0]:.2g} N" if len(errs) == 1
                    else f"{min(errs):.2g}–{max(errs):.2g} N")  # fmt: skip
            bad = [nu for _, nu in runs if nu >= 2.0]
            if bad:
                share = "" if len(runs) == 1 else f": {len(bad)} of {len(runs)}"
                text += f" (ν = {max(bad):.2g}, chatters{share})"
            out.append(text)
        print(f"| {row} | " + " | ".join(out) + " |")


if __name__ == "__main__":
    main()

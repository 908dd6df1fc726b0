"""The tables of docs/practice.md's section "Friction at the tool": every controller, μ = 0, 0.1,
0.3, 0.6, on the UR5 and the Panda.

For each arm (the shipped ``ur5-plane-known-stiffness`` and ``panda-plane-known-stiffness``,
as shipped but for ``surface.friction: {mu, smoothing_velocity: 1 mm/s}``) and each μ, one
``adcc compare`` of every controller of the registry; the block ``tool-friction-<arm>`` of
the page gets, per controller, the RMS force error, the final position error and the largest
joint torque over its rating at each μ, and the status at the largest μ.

Usage: python benchmarks/docs_tool_friction.py [--check]
  (--check: print the cells that differ from the page and exit 1 if any does)
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from _doc_blocks import ROOT, check_or_write

from adcc.compare import run_comparison
from adcc.controllers import CONTROLLERS
from adcc.scenario import load_yaml, merge_updates, parse_scenario

PAGE = ROOT / "docs" / "practice.md"
ARMS = {"ur5": "ur5-plane-known-stiffness", "panda": "panda-plane-known-stiffness"}
MUS = (0.0, 0.1, 0.3, 0.6)
SMOOTHING = 1.0e-3  # [m/s]


def scenario(arm: str, mu: float):
    data = load_yaml((ROOT / "scenarios" / f"{ARMS[arm]}.yaml").read_text())
    return parse_scenario(merge_updates(data, {"surface": {"friction": {
        "mu": mu, "smoothing_velocity": SMOOTHING}}}))  # fmt: skip


def _g(value: float | None, digits: int = 3) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def _torque_ratio(row) -> float | None:
    if row.result is None:
        return None
    setup = row.result.setup
    rated = np.asarray(setup.gains.get("rated_torque", setup.robot.rated_torque), dtype=float)
    return float(np.max(np.abs(row.result.record.tau) / rated))


def table(arm: str) -> str:
    """The block's text for one arm (every controller, every μ)."""
    names = CONTROLLERS.names()
    runs = {mu: {row.controller: row for row in run_comparison(scenario(arm, mu), names).rows}
            for mu in MUS}  # fmt: skip
    mus = " / ".join(f"{mu:g}" for mu in MUS)
    lines = [f"| controller | status at μ = {MUS[-1]:g} | force rms error [N], μ = {mus} | "
             f"final position error [mm], μ = {mus} | max \\|τ_i\\|/τ_rated,i, μ = {mus} |",
             "|---|---|---|---|---|"]  # fmt: skip
    for name in names:
        rows = [runs[mu][name] for mu in MUS]
        finished = [r.status in ("ok", "implausible") for r in rows]
        force = " / ".join(_g(r.metrics.get("force_rms_error")) if ok else "—"
                           for r, ok in zip(rows, finished, strict=True))  # fmt: skip
        pos = " / ".join(_g(r.metrics.get("position_final_error", math.nan) * 1e3) if ok
                         else "—" for r, ok in zip(rows, finished, strict=True))  # fmt: skip
        tau = " / ".join(_g(_torque_ratio(r), 2) if ok else "—"
                         for r, ok in zip(rows, finished, strict=True))  # fmt: skip
        lines.append(f"| {name} | {rows[-1].status} | {force} | {pos} | {tau} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the page, write nothing")
    args = ap.parse_args(argv)
    bad = 0
    for arm in ARMS:
        bad += check_or_write(PAGE, f"tool-friction-{arm}", table(arm), args.check)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

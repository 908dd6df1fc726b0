"""The tables and figures of docs/comparison.md, from ``adcc compare`` on five shipped scenarios.

Each table of the page is a generated block (``benchmarks/_doc_blocks.py``) keyed by its
scenario: every controller of the registry, one run each, on the same arm, surface, task and
seed. The deterministic columns (status, forces, position error) are checked against a fresh
comparison by ``tests/test_docs_figures.py``; the step column is a timing and says the commit
and the machine it was measured on.

Usage: python benchmarks/docs_comparison.py [--scenarios a,b] [--check]
  (default: run all five, rewrite the page's tables and copy the three overlays to
  docs/figures/; --check: print the cells that differ from the page and exit 1 if any does)
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
from pathlib import Path

from _doc_blocks import ROOT, measured_on, read_block, write_block

from adcc.compare import plot_comparison, run_comparison
from adcc.controllers import CONTROLLERS
from adcc.parts import FROM_FILES
from adcc.scenario import load_scenario

PAGE = ROOT / "docs" / "comparison.md"
SCENARIOS = ("ur5-plane-known-stiffness", "ur5-plane-payload-pickup", "ur5-plane-long-stroke",
             "ur5-plane-unknown-stiffness", "panda-plane-known-stiffness")  # fmt: skip
#: Which scenario's force overlay goes where in docs/figures/.
FIGURES = {"ur5-plane-known-stiffness": "compare-ur5-force.png",
           "ur5-plane-payload-pickup": "compare-pickup-force.png",
           "ur5-plane-long-stroke": "compare-stroke-force.png"}  # fmt: skip
HEAD = ("| controller | status | needs | final force error [N] | rms [N] | peak [N] "
        "| final position error [mm] | step [µs] |")  # fmt: skip
#: The columns a fresh run must reproduce exactly (all but the step's timing).
DETERMINISTIC = 7


def _g(value: float, digits: int = 3) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def cells(row) -> list[str]:
    """The page's cells of one :class:`~adcc.compare.ComparisonRow` (3 significant digits)."""
    m = row.metrics
    if row.status in ("refused", "diverged"):
        numbers = ["—"] * 4
    else:
        numbers = [_g(m["force_final_error"]), _g(m["force_rms_error"]), _g(m["force_peak"]),
                   _g(m["position_final_error"] * 1e3)]  # fmt: skip
    return [row.controller, row.status, str(row.model_knowledge).split(":")[0], *numbers,
            _g(row.step_cost_us, 2)]  # fmt: skip


def table(comparison, where: str) -> str:
    """The block's text: the table and the line that says where the step column was timed."""
    lines = [HEAD, "|---" * 8 + "|"]
    lines += ["| " + " | ".join(cells(row)) + " |" for row in comparison.rows]
    return "\n".join([*lines, "", f"`step [µs]` measured at {where}."]) + "\n"


def parse(text: str) -> dict[str, list[str]]:
    """The rows of a block's table, by controller: its cells."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| controller"):
            cells_ = [c.strip() for c in line.strip().strip("|").split("|")]
            rows[cells_[0]] = cells_
    return rows


def differences(name: str, comparison) -> list[str]:
    """The deterministic cells where the page's block ``name`` differs from ``comparison``."""
    page = parse(read_block(PAGE, name))
    fresh = {row.controller: cells(row) for row in comparison.rows}
    out = []
    for kind in sorted(set(page) | set(fresh)):
        a, b = page.get(kind), fresh.get(kind)
        if a is None or b is None:
            out.append(f"{name}: {kind}: {'missing on the page' if a is None else 'not run'}")
            continue
        for col, (x, y) in enumerate(zip(a[:DETERMINISTIC], b[:DETERMINISTIC], strict=True)):
            if x != y:
                out.append(f"{name}: {kind}: column {HEAD.split('|')[col + 1].strip()!r}: "
                           f"page {x}, run {y}")  # fmt: skip
    return out


def compare(name: str):
    """``adcc compare`` of every registered controller on the shipped scenario ``name``."""
    scn = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    return run_comparison(scn, [k for k in CONTROLLERS if not CONTROLLERS[k].has(FROM_FILES)])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    where = measured_on()
    bad = []
    for name in args.scenarios.split(","):
        comparison = compare(name)
        if args.check:
            bad += differences(name, comparison)
            continue
        write_block(PAGE, name, table(comparison, where))
        if name in FIGURES:
            with tempfile.TemporaryDirectory() as tmp:
                plot_comparison(comparison, tmp)
                shutil.copy(Path(tmp) / "compare-force.png", ROOT / "docs/figures" / FIGURES[name])
        print(f"{name}: {len(comparison.rows)} controllers written")
    print("\n".join(bad) or ("the page's tables reproduce" if args.check else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

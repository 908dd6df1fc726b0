"""The docs' deterministic figures against the scripts that make them (issue 21, item 9).

Each table of docs/comparison.md and the summary table of docs/practice.md is a generated block
(``benchmarks/_doc_blocks.py``) written by its script; here a fresh run of the script's own
code must give every status, force and position cell as printed (timings excepted: they name
the commit and the machine they were measured on). The README's and docs/derivation.md's start
figures are read from the text and checked against runs of the shipped scenarios.
"""

from __future__ import annotations

import re
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "benchmarks"))

import docs_comparison
import practice_summary
from _doc_blocks import read_block
from _util import load_with

from adcc.run import run_setup
from adcc.scenario import build_setup

README = (REPO / "README.md").read_text(encoding="utf-8")
DERIVATION = (REPO / "docs" / "derivation.md").read_text(encoding="utf-8")


def test_every_generated_block_names_its_timing_source():
    """A timing column in a generated table says the commit and the machine it was measured on."""
    for name in docs_comparison.SCENARIOS:
        text = read_block(docs_comparison.PAGE, name)
        assert re.search(r"`step \[µs\]` measured at commit [0-9a-f]{7,} on .+, \d+ cores\.", text)
    centralization = (REPO / "docs" / "centralization.md").read_text(encoding="utf-8")
    block = centralization.split("<!-- BEGIN MEASURED (benchmarks/bench_centralization.py) -->")[1]
    assert re.match(r"\s*Measured at commit [0-9a-f]{7,} on .+, \d+ cores, \d{4}-\d\d-\d\d:", block)


@pytest.mark.parametrize("scenario", docs_comparison.SCENARIOS)
def test_comparison_table_reproduces(scenario):
    """Every status, force and position cell of the page's table, from a fresh ``adcc compare``."""
    comparison = docs_comparison.compare(scenario)
    assert docs_comparison.differences(scenario, comparison) == []


def test_comparison_check_fails_on_a_changed_cell():
    """The comparison check is not blind: one changed digit on the page is reported."""
    page = docs_comparison.parse(read_block(docs_comparison.PAGE, "ur5-plane-known-stiffness"))
    row = page["pd"]
    m = {"force_final_error": float(row[3]) * 1.01, "force_rms_error": float(row[4]),
         "force_peak": float(row[5]), "position_final_error": float(row[6]) * 1e-3}  # fmt: skip
    fake = SimpleNamespace(controller="pd", status=row[1], model_knowledge=row[2],
                           step_cost_us=0.1, metrics=m)  # fmt: skip
    out = docs_comparison.differences("ur5-plane-known-stiffness", SimpleNamespace(rows=(fake,)))
    assert any("pd: column 'final force error [N]'" in line for line in out)


def test_practice_summary_table_is_its_csv():
    """The page's summary table is what the script renders from the csv it wrote."""
    rows = practice_summary.read_csv()
    assert len(rows) == len(practice_summary.ROWS) * len(practice_summary.kinds())
    text = read_block(practice_summary.PAGE, practice_summary.BLOCK)
    assert practice_summary.table(rows) == text


@pytest.mark.parametrize("row", ["ideal", "gap 2 cm", "dropout 0.2 s"])
def test_practice_summary_rows_reproduce(row):
    """Three rows of the summary (every controller) from fresh runs: the page's cells exactly."""
    page = {}
    for line in read_block(practice_summary.PAGE, practice_summary.BLOCK).splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        page[cells[0]] = cells[1:]
    fresh = [practice_summary.cell_text(row, practice_summary.run_cell(row, kind))
             for kind in practice_summary.kinds()]  # fmt: skip
    assert fresh == page[row]


def _first_peak(name: str, **updates) -> tuple[float, float, float]:
    """(peak normal force [N], its time [s], the wanted force then [N]) within the first 0.3 s."""
    rec = run_setup(build_setup(load_with(name, **updates))).record
    k = int(np.argmax(rec.f_n[: np.searchsorted(rec.t, 0.3)]))
    return float(rec.f_n[k]), float(rec.t[k]), float(rec.f_nd[k])


def test_readme_zero_start_spike():
    """README and docs/derivation.md §8: the force spike of a start from zero torque (UR5)."""
    said = re.search(r"spike to (\d+) N \(at (\d+) ms, where (\d+) N is wanted\) that a start "
                     r"from zero torque gives", README)  # fmt: skip
    assert said, "the README's sentence on the zero start moved; update this test"
    peak, t, wanted = _first_peak("ur5-plane-known-stiffness", controller={"start": "zero"})
    assert (round(peak), round(t * 1e3), round(wanted)) == tuple(map(int, said.groups()))
    again = re.search(r"\(UR5:\s+(\d+) N at (\d+) ms where (\d+) N was wanted\)", DERIVATION)
    assert again and again.groups() == said.groups()


def test_readme_bumpless_peak():
    """docs/derivation.md §8: with the bumpless start the UR5's peak is 10.5 N for 10 N wanted."""
    said = re.search(r"\(UR5 ([\d.]+) N for 10 N wanted", DERIVATION)
    assert said
    rec = run_setup(build_setup(load_with("ur5-plane-known-stiffness"))).record
    assert f"{rec.f_n.max():.3g}" == said.group(1)


def test_readme_continuous_sag():
    """README: in continuous mode the pure law, from zero torque, sags into the surface (8.8 N
    at 85 ms where 2 N is wanted)."""
    said = re.search(r"\(([\d.]+) N at (\d+) ms where (\d+) N is wanted\)", README)
    assert said
    peak, t, wanted = _first_peak("ur5-plane-known-stiffness-continuous")
    assert (f"{peak:.2g}", f"{t * 1e3:.0f}", f"{wanted:.0f}") == said.groups()


def test_the_tool_friction_tables_are_what_their_script_runs():
    """docs/practice.md "Friction at the tool": the paper's servo's row of the UR5 table (force
    RMS error and final position error at every μ) against fresh runs of the script's own
    scenario (the other rows: ``python benchmarks/docs_tool_friction.py --check``)."""
    import docs_tool_friction as dtf

    row = next(line for line in read_block(dtf.PAGE, "tool-friction-ur5").splitlines()
               if line.startswith("| adaptive_decentralized |"))  # fmt: skip
    cells = [c.strip() for c in row.strip("|").split("|")]
    force, position = cells[2].split(" / "), cells[3].split(" / ")
    for k, mu in enumerate(dtf.MUS):
        result = run_setup(build_setup(dtf.scenario("ur5", mu)))
        assert dtf._g(result.metrics["force_rms_error"]) == force[k], mu
        assert dtf._g(result.metrics["position_final_error"] * 1e3) == position[k], mu


def test_the_native_contact_tables_are_what_their_script_runs():
    """docs/engines.md "MuJoCo's own contact": the UR5 main job's row of the native-vs-law table
    (the force differences and both force errors; not the wall times) and the UR5 μ = 0.3 row
    of the friction table against fresh runs of the script's scenarios (all rows: ``python
    benchmarks/native_contact.py --check``)."""
    import native_contact as nc

    name = "ur5-plane-known-stiffness"
    row = next(line for line in read_block(nc.PAGE, "native-vs-law").splitlines()
               if line.startswith(f"| {name} |"))  # fmt: skip
    cells = [c.strip() for c in row.strip("|").split("|")]
    law = nc._run(name, nc._contact("law"), warm=False)
    native = nc._run(name, nc._contact("native"), warm=False)
    gap = native.record.f_n - law.record.f_n
    assert f"{np.abs(gap).max():.2g}" == cells[1]
    assert f"{np.sqrt(np.mean(gap**2)):.2g}" == cells[2]
    errors = f"{law.metrics['force_rms_error']:.4g} / {native.metrics['force_rms_error']:.4g}"
    assert errors == cells[4]
    row = next(line for line in read_block(nc.PAGE, "native-friction").splitlines()
               if line.startswith("| ur5 | 0.3 |"))  # fmt: skip
    cells = [c.strip() for c in row.strip("|").split("|")]
    extra = {"friction": {"mu": 0.3, "smoothing_velocity": 1.0e-3}}
    runs = [nc._run(name, nc._contact(m, extra), warm=False) for m in ("law", "native")]
    assert " / ".join(f"{r.metrics['force_rms_error']:.3g}" for r in runs) == cells[2]
    assert " / ".join(f"{r.metrics['force_peak']:.3g}" for r in runs) == cells[3]

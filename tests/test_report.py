"""The run's report is composed from the parts' hooks (adcc.report), and the generic layers
that show a run name no part's signal."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from adcc.controllers import CONTROLLERS
from adcc.parts import Figure, Overlay
from adcc.planning.offline import PlannedReference
from adcc.planning.online import UnknownStiffnessPlanner
from adcc.report import RunReport
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.sensors.suite import SensorSuite
from conftest import short_scenario

SRC = Path(__file__).resolve().parents[1] / "src" / "adcc"
#: The generic layers (issue 21, item 5): they read the RunReport, never a part's signal.
GENERIC = ("plots.py", "plausibility.py", "run.py", "cli.py", "report.py", "metrics.py")


def _namespaces() -> set[str]:
    names = {CONTROLLERS.resolve(k).namespace for k in CONTROLLERS}
    names |= {UnknownStiffnessPlanner.namespace, PlannedReference.namespace,
              SensorSuite.namespace}  # fmt: skip
    return names - {"controller", "part", "reference", "engine"}  # (base classes' defaults)


@pytest.mark.parametrize("module", GENERIC)
def test_generic_layers_name_no_part_signal(module):
    text = (SRC / module).read_text()
    namespaces = _namespaces()
    assert {"adaptive", "generator", "sensor"} <= namespaces  # the check sees the real names
    for ns in sorted(namespaces):
        found = re.findall(rf"[\"']{re.escape(ns)}\.(?!png[\"'])[a-z_]+[\"']", text)
        assert not found, f"{module} names {found} of the part {ns!r}"


def _run(edits, duration=0.3):
    return run_setup(build_setup(parse_scenario(short_scenario(edits=edits, duration=duration))))


def test_the_paper_generator_reports_its_residual_summary_and_overlay():
    result = _run({"controller.stiffness": "unknown",
                   "controller.generator": {"variant": "paper", "lambda_f": 1.0}})  # fmt: skip
    report = result.report
    assert isinstance(report, RunReport)
    residual = report.metrics["force_residual_predicted"]
    f_end = result.setup.force.compute(result.setup.duration)
    k_f = float(result.setup.contact.stiffness)
    gen = result.setup.reference.generator
    assert residual == pytest.approx(f_end * 1.0 / (1.0 + gen.gain * k_f), rel=1e-12)
    assert any(f"{residual:.4g} N by design" in line for line in report.summary)
    # on force.png: the planner's predicted force, and the sensors' measured force
    planner, sensors = [o for o in report.overlays if o.figure == "force.png"]
    assert sensors.label.startswith("measured by the sensor")
    np.testing.assert_array_equal(sensors.y, result.record.signal("sensor.f_n"))
    overlay = planner
    assert isinstance(overlay, Overlay)
    ratio = 1.0 - residual / result.record.f_nd[-1]
    np.testing.assert_allclose(overlay.y, ratio * result.record.f_nd, rtol=1e-12)
    names = [f.name for f in report.figures]
    assert names == ["adaptive_estimates.png", "generator.png"]  # controller first, then planner
    assert all(isinstance(f, Figure) for f in report.figures)


def test_a_known_stiffness_pd_run_has_no_part_figures_or_summary():
    report = _run({"controller.type": "pd"}).report
    assert report.figures == ()
    assert report.summary == ()
    assert "force_residual_predicted" not in report.metrics
    assert report.metrics["fault_events"] == len(report.events) == 0


def test_the_sensors_report_the_input_guards_events():
    """A frozen force reading is found by the guard: the sensor suite's hook lists it and the
    generic metric counts it."""
    report = _run({"faults.force_dropout": [{"start": 0.1, "duration": 0.05, "reading": "nan"}]})
    report = report.report
    assert report.events, report
    assert report.metrics["fault_events"] == len(report.events)
    assert abs(report.events[0]["time"] - 0.1) < 2e-3


def test_the_engine_warns_of_python_dynamics():
    result = _run({})
    record = result.record
    engine = result.setup.engine
    assert engine.compute_warnings(record, result.metrics) == [] or \
        record.info.get("dynamics") == "python"  # fmt: skip
    record.info["dynamics"] = "python"
    (line,) = engine.compute_warnings(record, result.metrics)
    assert "Python bindings" in line


def test_a_librarys_warning_during_a_run_is_a_note_not_a_raw_line(monkeypatch, capsys):
    """A warning a library raises while the loop runs (a scipy RuntimeWarning, say) is caught:
    it becomes a note of the run, once with its count, and nothing reaches the terminal."""
    import warnings

    import adcc.sim.sampled as sampled

    original = sampled.simulate_sampled

    def noisy(**kwargs):
        for _ in range(3):
            warnings.warn("invalid value encountered in divide", RuntimeWarning, stacklevel=1)
        return original(**kwargs)

    monkeypatch.setattr(sampled, "simulate_sampled", noisy)
    setup = build_setup(parse_scenario(short_scenario("planar2-line-known-stiffness", {}, 0.1)))
    result = run_setup(setup)
    assert result.record.status == "ok"
    want = "RuntimeWarning from test_report: invalid value encountered in divide (3 times)"
    assert want in result.notes
    assert want in result.metrics_json()["notes"]
    captured = capsys.readouterr()
    assert "RuntimeWarning" not in captured.err + captured.out

"""Tests of ``adcc compare``: one row per controller, diverged and refused rows, the files.

The comparison's numbers are checked against separate ``adcc run`` runs of the same scenario
and controller (same seed: the same numbers), the two tables against each other, and the
output folder against the contract (one comparison as a whole, nothing written on bad input).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import re

import numpy as np
import pytest

from adcc import compare
from adcc.cli import main
from adcc.compare import COLUMNS, DATA_FILES, FIGURES, TABLE_COLUMNS
from adcc.controllers import CONTROLLERS, PDController
from adcc.exceptions import ConfigError
from adcc.metrics import METRIC_NAMES
from conftest import PLANAR2, short_scenario, write_yaml

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
DURATION = 0.3  # [s]
#: The controllers every test compares (both exist from the start of the registry).
PAIR = ("adaptive_decentralized", "pid")
#: Statuses of a run that went to its end (a PD is "implausible": it misses the force).
FINISHED = ("ok", "implausible")
#: Gains that make planar2 blow up within a few periods, without the drives' limits and the
#: coupling check (as in tests/test_cli.py).
DIVERGING = {"controller.type": "pd", "controller.gains": {"kp": 1.0e9, "kd": 1.0e3},
             "actuators": {"torque_limit": None}, "controller.coupling_check": "off"}  # fmt: skip
#: Metrics that measure the machine, not the run.
TIMING = ("wall_time", "realtime_factor")


def call(argv: list[str]) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def read_csv(folder) -> list[dict[str, str]]:
    with open(folder / "comparison.csv", newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames[: len(COLUMNS)]) == COLUMNS
        assert set(reader.fieldnames[len(COLUMNS) :]) <= {"fault_events", "adaptive.adapting_time",
                                                          "adaptive.at_bound_time",
                                                          "force_residual_predicted"}  # fmt: skip
        return list(reader)


def read_md_table(folder) -> list[dict[str, str]]:
    """The table of comparison.md as dicts by bare column name (units stripped)."""
    lines = [ln for ln in (folder / "comparison.md").read_text(encoding="utf-8").splitlines()
             if ln.startswith("|")]  # fmt: skip
    head = [c.strip().split(" [")[0] for c in lines[0].strip("|").split("|")]
    assert tuple(head) == TABLE_COLUMNS
    assert set(lines[1]) <= set("|-")
    return [dict(zip(head, (c.strip() for c in ln.strip("|").split(" | ")), strict=True))
            for ln in lines[2:]]  # fmt: skip


def progress_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("adcc compare ")]


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """``adcc compare`` of the short planar2 scenario with both controllers, and the scenario."""
    root = tmp_path_factory.mktemp("compare")
    data = short_scenario(PLANAR2, duration=DURATION)
    path = write_yaml(root / "scenario.yaml", data)
    out = root / "out"
    rc, stdout, stderr = call(["compare", str(path), "--controllers", ",".join(PAIR),
                               "--out", str(out)])  # fmt: skip
    return rc, stdout, stderr, out, data, root


def test_one_row_per_controller_with_finite_numbers(pair):
    rc, _, stderr, out, _, _ = pair
    assert rc == 0, stderr
    assert "Traceback" not in stderr
    rows = read_csv(out)
    assert [r["controller"] for r in rows] == list(PAIR)
    for row in rows:
        assert row["status"] == "ok", row
        assert row["message"] == ""
        assert row["model_knowledge"] == CONTROLLERS[row["controller"]].model_knowledge
        for name in METRIC_NAMES:
            assert math.isfinite(float(row[name])), (row["controller"], name)
        cost = float(row["step_cost_us"])
        assert math.isfinite(cost) and cost > 0.0
    # the two controllers are different laws: their runs differ
    assert rows[0]["force_rms_error"] != rows[1]["force_rms_error"]


def test_prints_one_line_per_controller_then_the_folder(pair):
    _, stdout, stderr, out, _, _ = pair
    lines = progress_lines(stderr)
    assert len(lines) == len(PAIR)
    for i, (line, name) in enumerate(zip(lines, PAIR, strict=True)):
        assert f"[{i + 1}/{len(PAIR)}] {name}: ok" in line
    assert stdout.strip().splitlines()[-1] == f"wrote {out}/"


def test_writes_the_tables_and_the_overlay_figures(pair):
    _, _, _, out, _, root = pair
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *FIGURES, "report.html"}
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC, name
    # nothing left beside the folder (the temporary folder is gone)
    assert sorted(p.name for p in root.iterdir()) == ["out", "scenario.yaml"]


def test_markdown_agrees_with_the_csv(pair):
    _, _, _, out, _, _ = pair
    rows = {r["controller"]: r for r in read_csv(out)}
    table = read_md_table(out)
    assert [r["controller"] for r in table] == list(rows)
    for cells in table:
        row = rows[cells["controller"]]
        assert cells["status"] == row["status"]
        assert cells["model_knowledge"] == row["model_knowledge"]
        for name in TABLE_COLUMNS[3:]:
            # 4 significant digits in the table
            assert float(cells[name]) == pytest.approx(float(row[name]), rel=6e-4, abs=1e-12), (
                cells["controller"], name)  # fmt: skip


def test_numbers_are_those_of_a_separate_run(pair, tmp_path):
    """Same scenario, controller and seed: ``adcc run`` gives the very same metrics."""
    _, _, _, out, data, _ = pair
    rows = {r["controller"]: r for r in read_csv(out)}
    for name in PAIR:
        edited = {**data, "controller": {**data["controller"], "type": name}}
        scenario = write_yaml(tmp_path / f"run-{name}.yaml", edited)
        run_out = tmp_path / f"run-{name}"
        rc, _, stderr = call(["run", str(scenario), "--out", str(run_out), "--no-plots",
                              "--quiet"])  # fmt: skip
        assert rc == 0, stderr
        metrics = json.loads((run_out / "metrics.json").read_text())
        assert metrics["controller"] == name
        assert metrics["model_knowledge"] == rows[name]["model_knowledge"]
        for key in METRIC_NAMES:
            if key not in TIMING:
                assert float(rows[name][key]) == metrics[key], (name, key)


def test_a_diverging_controller_is_a_row_and_the_others_run(tmp_path):
    path = write_yaml(tmp_path / "div.yaml", short_scenario(PLANAR2, DIVERGING, duration=0.1))
    out = tmp_path / "out"
    rc, _, stderr = call(["compare", str(path), "--controllers", "pd,adaptive_decentralized",
                          "--out", str(out)])  # fmt: skip
    assert rc == 0, stderr
    assert "Traceback" not in stderr
    rows = {r["controller"]: r for r in read_csv(out)}
    div, ok = rows["pd"], rows["adaptive_decentralized"]
    assert div["status"] == "diverged"
    assert re.search(r"at t = 0\.\d{4} s$", div["message"]), div["message"]
    assert math.isfinite(float(div["step_cost_us"])) and float(div["step_cost_us"]) > 0
    # the scenario's pd gains are pd's own; the adaptive servo runs on its default design
    assert ok["status"] == "ok", ok
    assert "kp, kd" in ok["message"]
    for name in METRIC_NAMES:
        assert math.isfinite(float(ok[name])), name
    table = {r["controller"]: r for r in read_md_table(out)}
    assert table["pd"]["status"] == f"diverged: {div['message']}"
    assert table["pd"]["force_final_error"] == "—"
    assert any("pd: diverged: " in ln for ln in progress_lines(stderr))
    # the diverged series are drawn too
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *FIGURES, "report.html"}


class _Refuses(PDController):
    """A controller type that refuses every scenario while it is built."""

    name = "test_refuses"
    model_knowledge = "full model"

    @classmethod
    def from_gains(cls, gains):
        raise ConfigError("controller.type", cls.name, "a controller this test does not refuse")


class _PDAgain(PDController):
    """PD under another name: a controller added to the registry after import."""

    name = "test_pd_again"


def test_refused_row_and_controllers_taken_from_the_registry(tmp_path, monkeypatch):
    monkeypatch.setitem(CONTROLLERS, _Refuses.name, _Refuses)
    monkeypatch.setitem(CONTROLLERS, _PDAgain.name, _PDAgain)
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.1))
    out = tmp_path / "out"
    names = [_Refuses.name, "pd", _PDAgain.name]
    rc, _, stderr = call(["compare", str(path), "--controllers", ",".join(names), "--out",
                          str(out), "--no-plots", "--quiet"])  # fmt: skip
    assert rc == 0, stderr
    assert stderr == ""
    rows = read_csv(out)
    assert [r["controller"] for r in rows] == names
    refused, pd, again = rows
    assert refused["status"] == "refused"
    assert refused["message"].startswith("controller.type: got 'test_refuses', expected")
    assert refused["model_knowledge"] == "full model"
    assert all(refused[k] == "" for k in (*METRIC_NAMES, "step_cost_us"))
    # the same law under another name: the same run
    assert pd["status"] == again["status"] and pd["status"] in FINISHED
    for key in METRIC_NAMES:
        if key not in TIMING:
            assert pd[key] == again[key], key
    cells = read_md_table(out)[0]
    assert cells["status"].startswith("refused: controller.type: got")
    assert cells["step_cost_us"] == "—"


def test_adaptation_off_is_reset_for_a_type_that_refuses_it(tmp_path):
    data = short_scenario(PLANAR2, {"controller.adaptation": "off",
                                    "controller.gains": {"gamma": 0.05}}, duration=0.1)  # fmt: skip
    path = write_yaml(tmp_path / "s.yaml", data)
    out = tmp_path / "out"
    rc, _, stderr = call(["compare", str(path), "--controllers", "adaptive_decentralized,pd",
                          "--out", str(out), "--no-plots", "--quiet"])  # fmt: skip
    assert rc == 0, stderr
    own, pd = read_csv(out)
    assert own["status"] == "ok" and own["message"] == ""
    assert pd["status"] in FINISHED
    assert "controller.adaptation: 'off' dropped (pd has no such setting)" in pd["message"]
    assert "gamma" in pd["message"]


def test_a_model_is_dropped_for_a_type_without_one(tmp_path):
    """``controller.model: exact`` is for the centralized controllers; pd runs without it."""
    if "computed_torque" not in CONTROLLERS:  # pragma: no cover - issue #8's registry name
        pytest.skip("no computed_torque controller")
    data = short_scenario(PLANAR2, {"controller.type": "computed_torque",
                                    "controller.model": "exact"}, duration=0.1)  # fmt: skip
    out = tmp_path / "out"
    rc, _, stderr = call(["compare", str(write_yaml(tmp_path / "s.yaml", data)),
                          "--controllers", "computed_torque,pd", "--out", str(out), "--no-plots",
                          "--quiet"])  # fmt: skip
    assert rc == 0, stderr
    own, pd = read_csv(out)
    assert own["status"] == "ok" and pd["status"] in FINISHED, (own, pd)
    assert own["message"] == ""
    assert pd["message"].endswith("controller.model: 'exact' dropped (pd has no such setting)")


@pytest.mark.parametrize(
    "controllers", ["pd,no_such_controller", "", " , ", "pd,,adaptive_decentralized", "pd,pd"]
)
def test_bad_controller_list_is_one_line_and_writes_nothing(tmp_path, controllers):
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.1))
    out = tmp_path / "out"
    rc, stdout, stderr = call(["compare", str(path), "--controllers", controllers, "--out",
                               str(out)])  # fmt: skip
    assert rc == 2
    assert stdout == ""
    assert stderr.startswith("adcc: error: --controllers: got ")
    assert stderr.count("\n") == 1 and "Traceback" not in stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_nothing_that_can_run_is_bad_input(tmp_path, monkeypatch):
    monkeypatch.setitem(CONTROLLERS, _Refuses.name, _Refuses)
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.1))
    rc, _, stderr = call(["compare", str(path), "--controllers", _Refuses.name, "--out",
                          str(tmp_path / "out"), "--quiet"])  # fmt: skip
    assert rc == 2
    assert stderr.startswith("adcc: error: --controllers: got ") and stderr.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_rerun_replaces_the_whole_set(tmp_path):
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.1))
    out = tmp_path / "out"
    rc, _, _ = call(["compare", str(path), "--controllers", ",".join(PAIR), "--out", str(out),
                     "--quiet"])  # fmt: skip
    assert rc == 0
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *FIGURES, "report.html"}
    rc, _, _ = call(["compare", str(path), "--controllers", "pd", "--out", str(out),
                     "--no-plots", "--quiet"])  # fmt: skip
    assert rc == 0
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, "report.html"}
    assert [r["controller"] for r in read_csv(out)] == ["pd"]
    assert [r["controller"] for r in read_md_table(out)] == ["pd"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "s.yaml"]


def test_set_overrides_the_scenario_for_every_controller(tmp_path):
    """compare --set is run --set: the same numbers as a file with the field edited; a bad
    override is one line, exit 2, nothing written."""
    data = short_scenario(PLANAR2, duration=0.1)
    path = write_yaml(tmp_path / "s.yaml", data)
    out = tmp_path / "out"
    rc, _, err = call(["compare", str(path), "--controllers", ",".join(PAIR), "--out", str(out),
                       "--no-plots", "--quiet", "--set", "surface.stiffness=5.0e3"])  # fmt: skip
    assert rc == 0, err
    surface = {**data["surface"], "stiffness": 5.0e3}
    edited = write_yaml(tmp_path / "e.yaml", {**data, "surface": surface})
    ref = tmp_path / "ref"
    rc, _, err = call(["compare", str(edited), "--controllers", ",".join(PAIR), "--out",
                       str(ref), "--no-plots", "--quiet"])  # fmt: skip
    assert rc == 0, err
    for a, b in zip(read_csv(out), read_csv(ref), strict=True):
        assert a["force_rms_error"] == b["force_rms_error"] and a["force_peak"] == b["force_peak"]
    bad = tmp_path / "bad"
    rc, _, err = call(["compare", str(path), "--controllers", "pd", "--out", str(bad),
                       "--set", "surface.stiffness=-1"])  # fmt: skip
    assert rc == 2 and err.startswith("adcc: error: surface.stiffness: got -1")
    assert err.count("\n") == 1 and not bad.exists()


def test_default_folder_is_named_after_the_scenario(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.1))
    rc, stdout, _ = call(["compare", str(path), "--controllers", "pd", "--no-plots", "--quiet"])
    assert rc == 0
    out = tmp_path / "runs" / f"{PLANAR2}-compare"
    assert stdout.strip() == f"wrote {out.relative_to(tmp_path)}/"
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, "report.html"}


# ------------------------------------------------------------------------- the step cost


def _counting_step(p, s, obs, ref, dt, tau, sig):
    s[0] += 1.0
    tau[0] = s[0]
    return 0


def test_the_timing_kernel_calls_the_law_count_times():
    from adcc._jit import Kernel
    from adcc.signatures import (
        CONTROL_DERIVATIVE,
        CONTROL_OUTPUT,
        CONTROL_STEP,
        NO_DERIVATIVE,
        NO_STEP,
    )

    law = Kernel(CONTROL_STEP, _counting_step)
    output = Kernel(CONTROL_OUTPUT, _counting_output)
    rate = Kernel(CONTROL_DERIVATIVE, _unit_rate)
    s, tau = np.zeros(1), np.zeros(1)
    run = compare._REPEAT.dispatcher
    e = np.zeros(1)
    laws = (law.dispatcher, output.dispatcher, NO_DERIVATIVE.dispatcher, False)
    assert run(*laws, e, s, e, e, 1e-3, tau, np.zeros(0), 0) == 0
    assert s[0] == 0.0
    run(*laws, e, s, e, e, 1e-3, tau, np.zeros(0), 237)
    assert s[0] == 237.0 and tau[0] == 237.0
    # a law without a step of its own: its output, then an Euler step of its derivative
    s[0], tau[0] = 0.0, 0.0
    run(NO_STEP.dispatcher, output.dispatcher, rate.dispatcher, True, e, s, e, e, 0.5, tau,
        np.zeros(0), 10)  # fmt: skip
    assert s[0] == 5.0 and tau[0] == 10.0


def _counting_output(p, s, obs, ref, tau, sig):
    tau[0] += 1.0
    return 0


def _unit_rate(p, s, obs, ref, ds):
    ds[0] = 1.0
    return 0


def _obs_counting_step(p, s, obs, ref, dt, tau, sig):
    obs[0] += 1.0  # the fake clock below reads it: one call = 1 µs
    return 0


def test_step_cost_is_per_call_without_the_cost_of_calling_from_python(monkeypatch):
    """With a clock on which every step takes 1 µs and every clock reading 20 µs (the cost of
    calling compiled code from Python), the step cost is 1 µs."""
    from adcc._jit import Kernel
    from adcc.signatures import CONTROL_STEP
    from adcc.types import observation_size, reference_size

    class Counting(PDController):
        step_kernel = Kernel(CONTROL_STEP, _obs_counting_step)

    obs = np.zeros(observation_size(2))
    reads = []

    def clock():
        reads.append(None)
        return obs[0] * 1e-6 + len(reads) * 20e-6

    monkeypatch.setattr(compare, "perf_counter", clock)
    cost = compare.measure_step_cost(Counting([1.0, 1.0], [1.0, 1.0]), obs,
                                     np.zeros(reference_size(2)), 1e-3)  # fmt: skip
    assert cost == pytest.approx(1.0, rel=1e-9)
    assert obs[0] >= compare.STEP_BATCHES * compare.STEP_CALLS  # every batch ran the law


def test_step_cost_leaves_the_controller_alone():
    from adcc.types import observation_size, reference_size

    pd = PDController([100.0, 50.0], [10.0, 5.0])
    params = pd.params.copy()
    obs, ref = np.full(observation_size(2), 0.1), np.zeros(reference_size(2))
    cost = compare.measure_step_cost(pd, obs, ref, 1e-3, batches=3, min_batch_time=1e-4)
    assert math.isfinite(cost) and cost > 0.0
    np.testing.assert_array_equal(pd.params, params)


def test_sampled_inputs_are_the_recorded_instant():
    """The Observation and Reference timed are those the record holds at the middle."""
    from adcc.run import run_setup
    from adcc.scenario import build_setup, parse_scenario
    from adcc.types import observation_fields, unpack_reference

    data = short_scenario(PLANAR2, duration=0.05)
    setup = build_setup(parse_scenario(data))
    rec = run_setup(setup).record
    obs, ref = compare.sample_inputs(setup, rec)
    k = rec.t.size // 2
    n = setup.robot.nq
    o = observation_fields(n)
    assert obs[o["t"]] == rec.t[k]
    np.testing.assert_array_equal(obs[o["q"]], rec.q[k])
    np.testing.assert_array_equal(obs[o["qdot"]], rec.qdot[k])
    assert obs[o["depth"]] == rec.delta[k] and obs[o["f_n"]] == rec.f_n[k]
    np.testing.assert_allclose(obs[o["x_c"]][setup.coordinate_index], rec.x_c[k], atol=1e-12)
    frame = obs[o["frame"]].reshape(3, 3)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    r = unpack_reference(ref, n)
    np.testing.assert_array_equal(r.q_d, rec.q_d[k])
    assert r.f_nd == rec.f_nd[k] and r.depth_d == rec.depth_d[k]


@pytest.mark.parametrize("status", ["ok", "implausible"])
def test_the_progress_line_says_the_rows_status(status):
    # an implausible row is not announced as ok (its table says implausible)
    metrics = {"force_final_error": 16.84, "force_rms_error": 9.0, "force_peak": 12.0,
               "position_final_error": 1e-4, "max_torque": 20.0}  # fmt: skip
    row = compare.ComparisonRow("pd", status, "the force ends 16.84 N off" if status != "ok"
                                else "", metrics, "nothing", 1.0)  # fmt: skip
    line = compare.format_row(row)
    assert line.startswith(f"pd: {status}, force final error 16.84 N")
    assert (status == "ok") != ("off" in line)


def test_the_per_joint_servos_share_the_papers_gains():
    """An ablation keeps the gains: pid, dob and adaptive_position run on the adaptive servo's
    tuned gains; a centralized law gets only the design keys (and the note says so)."""
    from adcc.scenario import parse_scenario

    gains = {"integral_rate": 3.0, "kp": 900.0, "rough_inertia": 0.4}
    scn = parse_scenario(short_scenario(PLANAR2, {"controller.gains": gains}, duration=0.1))
    for kind in ("pid", "dob_decentralized", "adaptive_position"):
        setup, note = compare.build_for(scn, kind)
        assert note == "", (kind, note)
        assert np.all(np.asarray(setup.gains["integral_rate"]) == 3.0), kind
        assert np.all(np.asarray(setup.gains["kp"]) == 900.0), kind
    setup, note = compare.build_for(scn, "parallel")
    assert note == "controller.gains kp, integral_rate of adaptive_decentralized not used"
    assert np.all(np.asarray(setup.gains["rough_inertia"]) == 0.4)


def test_a_rows_message_carries_its_runs_warnings_and_a_model_based_row_names_its_model():
    from adcc.compare import _row_for
    from adcc.scenario import parse_scenario

    scn = parse_scenario(short_scenario(PLANAR2, duration=1.0))
    row = _row_for(scn, "adaptive_position")
    assert row.status == "ok" and "the task's force was missed" in row.message
    assert all(w in row.message for w in row.result.warnings)
    ct = _row_for(scn, "computed_torque")
    assert ct.model_knowledge == "full model: nominal (no payload, link masses ×0.9)"


def test_engines_put_each_controller_on_each_engine_in_one_table(tmp_path):
    """compare --engines pinocchio,mujoco: every controller on each engine, rows named by
    both in comparison.md and in the progress lines, the engine in comparison.csv's last
    column; the same controller agrees across the engines (the same plant: 1e-6 N)."""
    pytest.importorskip("mujoco")
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.2))
    out = tmp_path / "out"
    rc, stdout, stderr = call(["compare", str(path), "--controllers", ",".join(PAIR),
                               "--engines", "pinocchio,mujoco", "--out", str(out),
                               "--no-plots"])  # fmt: skip
    assert rc == 0, stderr
    assert stdout.startswith("wrote ")
    rows = read_csv(out)
    assert [(r["controller"], r["engine"]) for r in rows] == [
        (c, e) for e in ("pinocchio", "mujoco") for c in PAIR
    ]
    labels = [r["controller"] for r in read_md_table(out)]
    assert labels == [f"{c} on {e}" for e in ("pinocchio", "mujoco") for c in PAIR]
    assert "[4/4] pid on mujoco: " in stderr
    for a, b in zip(rows[:2], rows[2:], strict=True):
        for name in ("force_rms_error", "force_peak", "position_final_error"):
            assert float(a[name]) == pytest.approx(float(b[name]), abs=1e-6)
    # without --controllers: the scenario's own controller on each engine
    rc, _, _ = call(["compare", str(path), "--engines", "mujoco", "--out", str(out),
                     "--no-plots", "--quiet"])  # fmt: skip
    assert rc == 0
    assert [(r["controller"], r["engine"]) for r in read_csv(out)] == [
        ("adaptive_decentralized", "mujoco")
    ]


@pytest.mark.parametrize("engines", ["pinocchio,bullet", "", "mujoco,mujoco"])
def test_a_bad_engine_list_is_one_line_and_writes_nothing(tmp_path, engines):
    path = write_yaml(tmp_path / "s.yaml", short_scenario(PLANAR2, duration=0.1))
    rc, stdout, stderr = call(["compare", str(path), "--engines", engines, "--out",
                               str(tmp_path / "out")])  # fmt: skip
    assert rc == 2 and stdout == ""
    assert stderr.startswith("adcc: error: --engines: got ") and stderr.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]

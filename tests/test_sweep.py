"""Tests of ``adcc sweep`` and ``adcc run --set``: the sweep file, stable ids, resume (also
after ``kill -9``), failed runs as rows, the summaries against numpy, and the Dask path.

The runs are planar2 runs of 0.2 s (a few milliseconds each); the sweeps use at most two
workers. Tables are compared without the columns that time the machine
(:data:`adcc.sweep.TIMING_COLUMNS`).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from adcc.cli import main
from adcc.exceptions import ConfigError
from adcc.metrics import METRIC_NAMES
from adcc.scenario import load_yaml
from adcc.sweep import (
    TIMING_COLUMNS,
    apply_overrides,
    expand,
    load_sweep,
    parse_assignment,
    read_table,
    run_id,
    run_sweep,
    set_field,
)
from adcc.sweep.execute import failed_row, run_task, task_of
from adcc.sweep.spec import Draw
from adcc.sweep.summary import HIGHER_IS_BETTER, SIGNED, figure_name, statistics
from conftest import PLANAR2, REPO, short_scenario, write_yaml

DURATION = 0.2  # [s]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Gains that make planar2 blow up within a few periods (tests/test_cli.py), without the
#: drives' limits and the coupling check.
DIVERGING = {"kp": 1.0e9, "kd": 1.0e3}
NO_LIMITS = {"actuators": {"torque_limit": None}, "controller.coupling_check": "off"}
#: The main sweep: 2 grid values × 2 draws × 2 controllers = 8 runs.
MAIN = {
    "base": "base.yaml",
    "grid": {"surface.stiffness": [3.0e3, 1.0e4]},
    "random": {"samples": 2, "seed": 3, "draws": {"robot.payload": {"uniform": [0.0, 1.0]}}},
    "controllers": ["adaptive_decentralized", "pd"],
}

#: The shipped planar2 surface point, and one out of the arm's reach (a build refuses it).
NEAR = [0.45, 0.0, -0.45]
FAR = [5.0, 0.0, -5.0]


def call(argv: list[str]) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def make_sweep(folder: Path, sweep: dict, base: dict | None = None,
               name: str = "sweep.yaml") -> Path:  # fmt: skip
    """Write a base scenario (planar2, 0.2 s unless given) and a sweep file into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    write_yaml(folder / "base.yaml", base or short_scenario(PLANAR2, duration=DURATION))
    return write_yaml(folder / name, sweep)


def without_timing(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=[c for c in TIMING_COLUMNS if c in df.columns])


# ------------------------------------------------------------------------------ overrides


@pytest.mark.parametrize(
    ("text", "field", "value"),
    [
        ("task.duration=2", "task.duration", 2),
        ("surface.stiffness=3.0e3", "surface.stiffness", 3000.0),
        ("actuators.torque_limit=null", "actuators.torque_limit", None),
        ("controller.type=pd", "controller.type", "pd"),
        ("plant.disturbance.constant=[0.1, 0.2]", "plant.disturbance.constant", [0.1, 0.2]),
        ("task.force={profile: constant, value: 5}", "task.force",
         {"profile": "constant", "value": 5}),
        ("name=a=b", "name", "a=b"),
    ],
)  # fmt: skip
def test_parse_assignment_reads_the_value_as_yaml(text, field, value):
    assert parse_assignment(text) == (field, value)


@pytest.mark.parametrize("text", ["task.duration", "task.duration=", "=3", "task..x=1",
                                  ".a=1", "a b=1", "x=[1, 2"])  # fmt: skip
def test_parse_assignment_refuses_malformed_text(text):
    with pytest.raises(ConfigError) as err:
        parse_assignment(text)
    assert err.value.field == "--set"


def test_set_field_merges_mappings_replaces_profiles_and_indexes_lists():
    base = short_scenario(PLANAR2)
    out = apply_overrides(base, {
        "surface.point.2": -0.5,
        "task.force": {"profile": "constant", "value": 4.0},
        "plant.disturbance": {"constant": 0.0},
        "controller.gains.kp": 7.0,
        "sensors.force.noise_std": 0.1,
    })  # fmt: skip
    assert out["surface"]["point"] == [0.45, 0.0, -0.5]
    assert out["task"]["force"] == {"profile": "constant", "value": 4.0}  # replaced whole
    # merged key by key: the other disturbance terms stay
    assert out["plant"]["disturbance"]["position"] == base["plant"]["disturbance"]["position"]
    assert out["plant"]["disturbance"]["constant"] == 0.0
    assert out["controller"]["gains"] == {"kp": 7.0}  # created on the way
    assert out["sensors"] == {"force": {"noise_std": 0.1}}
    assert base == short_scenario(PLANAR2)  # the input is not changed
    with pytest.raises(ConfigError, match=r"an index 0\.\.2 into surface\.point"):
        set_field(apply_overrides(base, {}), "surface.point.3", 1.0)
    with pytest.raises(ConfigError, match=r"a field of a mapping \(task.duration is float"):
        set_field(apply_overrides(base, {}), "task.duration.x", 1.0)
    # an index into a list that is not set, or empty: said so, not taken as a mapping key
    for data in (apply_overrides(base, {}), apply_overrides(base, {"plant.payload_changes": []})):
        with pytest.raises(ConfigError) as err:
            set_field(data, "plant.payload_changes.0.payload", 2.0)
        assert err.value.field == "plant.payload_changes.0.payload"
        assert "an index into plant.payload_changes, which is" in str(err.value)
        assert "set the whole list: plant.payload_changes=[...]" in str(err.value)


# ------------------------------------------------------------------------------ adcc run --set


def test_run_with_set_equals_the_edited_file(tmp_path):
    base = write_yaml(tmp_path / "base.yaml", short_scenario(PLANAR2, duration=DURATION))
    edited = short_scenario(PLANAR2, {"surface.stiffness": 5.0e3, "controller.type": "pd",
                                      "task.duration": 0.25}, duration=DURATION)  # fmt: skip
    direct = write_yaml(tmp_path / "edited.yaml", edited)
    rc1, _, err1 = call(["run", str(base), "--set", "surface.stiffness=5.0e3", "--set",
                         "controller.type=pd", "--set", "task.duration=0.1", "--set",
                         "task.duration=0.25", "--out", str(tmp_path / "a"), "--no-plots",
                         "--quiet"])  # fmt: skip
    rc2, _, _ = call(["run", str(direct), "--out", str(tmp_path / "b"), "--no-plots", "--quiet"])
    assert rc1 == rc2 and rc1 in (0, 4), err1  # 4: implausible (a status of its own)
    a = json.loads((tmp_path / "a" / "metrics.json").read_text())
    b = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert a["controller"] == "pd"
    for name in set(METRIC_NAMES) - {"wall_time", "realtime_factor"}:
        assert a[name] == b[name], name
    used = load_yaml((tmp_path / "a" / "scenario.yaml").read_text())
    assert used["task"]["duration"] == 0.25  # the last --set of a field wins
    assert used["surface"]["stiffness"] == 5.0e3
    t = np.load(tmp_path / "a" / "timeseries.npz")["t"]
    assert t.size == pytest.approx(0.25 * 1000, abs=2)


@pytest.mark.parametrize(
    ("assignment", "field"),
    [("task.durration=1", "task.durration"), ("task.duration=-1", "task.duration"),
     ("surface.point.7=0", "surface.point.7"), ("task.duration", "--set"),
     ("robot.payload=heavy", "robot.payload")],
)  # fmt: skip
def test_run_set_bad_field_is_a_one_line_error_and_writes_nothing(tmp_path, assignment, field):
    base = write_yaml(tmp_path / "base.yaml", short_scenario(PLANAR2, duration=DURATION))
    out = tmp_path / "out"
    rc, _, stderr = call(["run", str(base), "--set", assignment, "--out", str(out)])
    assert rc == 2
    assert stderr.count("\n") == 1 and stderr.startswith(f"adcc: error: {field}: got ")
    assert "Traceback" not in stderr and not out.exists()


@pytest.mark.parametrize(
    ("content", "what"),
    [("name: x\n".encode("utf-16"), "UTF-8"), (b"name: \xff\xfe x\n", "UTF-8"),
     (b"name: x\n" + b"#" * (2 * 1024 * 1024), "MB")],
)  # fmt: skip
def test_run_set_reads_the_file_with_the_same_checks(tmp_path, content, what):
    """--set reads its scenario as a plain run does: size cap and UTF-8, one line, exit 2."""
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    out = tmp_path / "out"
    rc, _, stderr = call(["run", str(path), "--set", "task.duration=0.2", "--out", str(out)])
    assert rc == 2, stderr
    assert stderr.count("\n") == 1 and stderr.startswith("adcc: error: scenario: got ")
    assert what in stderr and "Traceback" not in stderr and not out.exists()


@pytest.mark.parametrize("target", ["sweep", "base"])
def test_a_sweep_or_base_file_that_is_not_utf8_is_a_one_line_error(tmp_path, target):
    path = make_sweep(tmp_path, {"base": "base.yaml", "grid": {"surface.stiffness": [1e4]}})
    bad = path if target == "sweep" else tmp_path / "base.yaml"
    bad.write_bytes(bad.read_text().encode("utf-16"))
    out = tmp_path / "out"
    rc, _, stderr = call(["sweep", str(path), "--out", str(out), "--quiet"])
    assert rc == 2, stderr
    assert stderr.count("\n") == 1 and stderr.startswith(f"adcc: error: {target}: got ")
    assert "UTF-8" in stderr and not out.exists()


# ------------------------------------------------------------------------------ sweep file


BAD_SWEEPS = [
    ({"base": "base.yaml", "grids": {}}, "grids"),
    ({"grid": {"surface.stiffness": [1e4]}}, "base"),
    ({"base": "missing.yaml"}, "base"),
    ({"base": "base.yaml", "grid": {"surface.stiffness": 1e4}}, "grid.surface.stiffness"),
    ({"base": "base.yaml", "grid": {"surface.stiffness": []}}, "grid.surface.stiffness"),
    ({"base": "base.yaml", "grid": {"surface.stiffness": [1e4, 1e4]}},
     "grid.surface.stiffness"),
    ({"base": "base.yaml", "grid": {"surface stiffness": [1e4]}}, "grid"),
    ({"base": "base.yaml", "grid": {"status": [1]}}, "grid.status"),
    ({"base": "base.yaml", "random": {"samples": 0, "draws": {"robot.payload":
                                                              {"uniform": [0, 1]}}}},
     "random.samples"),
    ({"base": "base.yaml", "random": {"samples": 2, "seeds": 1}}, "random.seeds"),
    ({"base": "base.yaml", "random": {"samples": 2}}, "random.draws"),
    ({"base": "base.yaml", "random": {"samples": 2, "draws": {"robot.payload":
                                                              {"beta": [1, 2]}}}},
     "random.draws.robot.payload.beta"),
    ({"base": "base.yaml", "random": {"samples": 2, "draws": {"robot.payload":
                                                              {"uniform": [1, 0]}}}},
     "random.draws.robot.payload.uniform"),
    ({"base": "base.yaml", "random": {"samples": 2, "draws": {"surface.stiffness":
                                                              {"loguniform": [0, 1e4]}}}},
     "random.draws.surface.stiffness.loguniform"),
    ({"base": "base.yaml", "random": {"samples": 2, "draws": {"robot.payload":
                                                              {"normal": [0.5, -1]}}}},
     "random.draws.robot.payload.normal"),
    ({"base": "base.yaml", "grid": {"robot.payload": [0.1]},
      "random": {"samples": 2, "draws": {"robot.payload": {"uniform": [0, 1]}}}},
     "random.draws.robot.payload"),
    ({"base": "base.yaml", "controllers": ["adaptive_decentralized", "magic"]}, "controllers"),
    ({"base": "base.yaml", "controllers": ["pd", "pd"]}, "controllers"),
    ({"base": "base.yaml", "controllers": ["pd"], "grid": {"controller.type": ["pid"]}},
     "controllers"),
]  # fmt: skip


@pytest.mark.parametrize(("sweep", "field"), BAD_SWEEPS)
def test_bad_sweep_file_is_a_one_line_error_and_writes_nothing(tmp_path, sweep, field):
    path = make_sweep(tmp_path, sweep)
    out = tmp_path / "out"
    rc, stdout, stderr = call(["sweep", str(path), "--out", str(out)])
    assert rc == 2, stderr
    assert stderr.count("\n") == 1 and stderr.startswith(f"adcc: error: {field}: got "), stderr
    assert "Traceback" not in stderr and not out.exists() and stdout == ""


@pytest.mark.parametrize(
    ("sweep", "field", "point"),
    [
        ({"base": "base.yaml", "grid": {"surface.stiffness": [1e4, 3e3, -5.0]}},
         "surface.stiffness", "sweep point 2 of 3: surface.stiffness=-5"),
        ({"base": "base.yaml", "grid": {"task.duration": [0.2], "surface.stifness": [1e4]}},
         "surface.stifness", "sweep point 0 of 1: task.duration=0.2, surface.stifness=10000"),
        ({"base": "base.yaml", "controllers": ["pd", "pid"],
          "random": {"samples": 40, "seed": 0,
                     "draws": {"robot.payload": {"normal": [0.2, 0.3]}}}},
         "robot.payload", "of 40: robot.payload=-"),
    ],
)  # fmt: skip
def test_a_bad_point_names_the_point_and_the_field_before_any_run(tmp_path, sweep, field, point):
    path = make_sweep(tmp_path, sweep)
    out = tmp_path / "out"
    rc, stdout, stderr = call(["sweep", str(path), "--out", str(out), "--workers", "1"])
    assert rc == 2
    assert stderr.count("\n") == 1 and stderr.startswith(f"adcc: error: {field}: got ")
    assert point in stderr
    assert not out.exists() and stdout == ""


def test_points_that_only_a_dropped_field_tells_apart_name_the_controller():
    # pd takes no adaptation gain: under pd the two points are the same run
    spec = load_sweep_from({"base": str(REPO / "scenarios" / f"{PLANAR2}.yaml"),
                            "grid": {"controller.gains.gamma": [0.01, 0.1]},
                            "controllers": ["adaptive_decentralized", "pd"]})  # fmt: skip
    with pytest.raises(ConfigError) as err:
        expand(spec)
    assert "point 1 repeats point 0 under controller pd" in err.value.hint
    assert "gamma" in err.value.hint
    alone = load_sweep_from({"base": str(REPO / "scenarios" / f"{PLANAR2}.yaml"),
                             "grid": {"controller.gains.gamma": [0.01, 0.1]}})  # fmt: skip
    assert len(expand(alone)) == 2


@pytest.mark.parametrize("workers", ["0", "two", "-1"])
def test_bad_workers_is_a_one_line_error(tmp_path, workers):
    path = make_sweep(tmp_path, {"base": "base.yaml"})
    rc, _, stderr = call(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", workers])
    assert rc == 2 and stderr.startswith("adcc: error: --workers: got ")
    rc, _, stderr = call(["sweep", str(path), "--workers", "2", "--scheduler", "tcp://h:1"])
    assert rc == 2 and stderr.startswith("adcc: error: --workers: got ")


# ------------------------------------------------------------------------------ points and ids


def test_ids_are_stable_unique_and_follow_the_scenario(tmp_path):
    path = make_sweep(tmp_path, MAIN)
    runs = expand(load_sweep(path))
    assert len(runs) == 8
    assert [r.run_id for r in runs] == [r.run_id for r in expand(load_sweep(path))]
    assert len({r.run_id for r in runs}) == 8
    assert [(r.point, r.controller) for r in runs][:4] == [
        (0, "adaptive_decentralized"),
        (0, "pd"),
        (1, "adaptive_decentralized"),
        (1, "pd"),
    ]
    # the order of the grid's values does not change a point's id
    flipped = dict(MAIN, grid={"surface.stiffness": [1.0e4, 3.0e3]})
    other = expand(load_sweep(write_yaml(tmp_path / "flipped.yaml", flipped)))
    assert {r.run_id for r in other} == {r.run_id for r in runs}
    # more samples: the first ones keep their draws and ids (at each grid point)
    more = dict(MAIN, random=dict(MAIN["random"], samples=5))
    longer = expand(load_sweep(write_yaml(tmp_path / "more.yaml", more)))
    assert {r.run_id for r in runs} < {r.run_id for r in longer}
    # the base scenario is part of the id
    base = short_scenario(PLANAR2, {"seed": 1}, duration=DURATION)
    write_yaml(tmp_path / "base.yaml", base)
    assert not {r.run_id for r in expand(load_sweep(path))} & {r.run_id for r in runs}


@pytest.mark.parametrize("path", sorted((REPO / "scenarios").glob("*.yaml")), ids=lambda p: p.stem)
def test_a_parsed_scenario_dumps_to_a_mapping_that_parses_to_itself(path):
    """The run id of a point under its own controller type hashes the parsed scenario's dump
    without parsing it again (expand): that dump must parse to the same scenario, for every
    shipped scenario and for a point that overrides fields, as the second parse gave."""
    from adcc.compare import scenario_for
    from adcc.scenario import parse_scenario

    data = load_yaml(path.read_text())
    for over in ({}, {"robot.payload": 0.3, "plant.disturbance.constant": 0.1,
                      "simulation.planning_rate": None}):  # fmt: skip
        scn = parse_scenario(apply_overrides(data, over))
        dump, _ = scenario_for(scn, scn.controller.type)
        kind = scn.controller.type
        assert run_id(parse_scenario(dump).model_dump(by_alias=True), kind) == run_id(dump, kind)


def test_points_carry_the_values_they_say():
    from adcc.scenario import parse_scenario

    spec_dir = REPO / "scenarios"
    draws = {
        "robot.payload": {"uniform": [0.2, 0.4]},
        "plant.disturbance.constant": {"normal": [0.1, 0.01]},
    }
    spec = load_sweep_from({"base": str(spec_dir / f"{PLANAR2}.yaml"),
                            "grid": {"surface.stiffness": [2.0e3, 4.0e3], "seed": [5, 6]},
                            "random": {"samples": 3, "seed": 9, "draws": draws}})  # fmt: skip
    runs = expand(spec)
    assert len(runs) == 2 * 2 * 3
    for r in runs:
        scn = parse_scenario(r.scenario)
        assert scn.surface.stiffness == r.params["surface.stiffness"]
        assert scn.seed == r.params["seed"]
        assert scn.robot.payload == r.params["robot.payload"]
        assert 0.2 <= scn.robot.payload < 0.4
        assert scn.plant.disturbance.constant == r.params["plant.disturbance.constant"]
    # common random numbers: sample k has the same draws at every grid point
    by_sample = {}
    for r in runs:
        by_sample.setdefault(r.sample, set()).add(r.params["robot.payload"])
    assert all(len(v) == 1 for v in by_sample.values()) and len(by_sample) == 3


def load_sweep_from(data: dict):
    from adcc.sweep import parse_sweep

    return parse_sweep(data, REPO / "virtual-sweep.yaml")


@pytest.mark.parametrize(("kind", "a", "b"), [("uniform", -1.0, 3.0), ("loguniform", 1e2, 1e5),
                                              ("normal", 2.0, 0.5)])  # fmt: skip
def test_draws_follow_their_distribution_and_their_seed(kind, a, b):
    d = Draw("robot.payload", kind, a, b)
    x = np.asarray(d.sample(7, 4000))
    assert x.tolist() == d.sample(7, 4000)
    assert x[:100].tolist() == d.sample(7, 100)  # prefix-stable
    assert x[:100].tolist() != d.sample(8, 100)
    assert x[:100].tolist() != Draw("surface.stiffness", kind, a, b).sample(7, 100)
    if kind == "uniform":
        assert a <= x.min() and x.max() < b and np.mean(x) == pytest.approx((a + b) / 2, abs=0.1)
    elif kind == "loguniform":
        lx = np.log(x)
        assert a <= x.min() and x.max() < b
        assert np.mean(lx) == pytest.approx((np.log(a) + np.log(b)) / 2, abs=0.1)
    else:
        assert np.mean(x) == pytest.approx(a, abs=0.05) and np.std(x) == pytest.approx(b, rel=0.05)


# ------------------------------------------------------------------------------ the main sweep


@pytest.fixture(scope="module")
def main_sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    path = make_sweep(root, MAIN)
    out = root / "out"
    with pytest.MonkeyPatch.context() as mp:  # progress lines in a log (adcc.progress)
        mp.setenv("ADCC_PROGRESS", "log")
        rc, stdout, stderr = call(["sweep", str(path), "--out", str(out), "--workers", "2"])
    return rc, stdout, stderr, path, out


def test_sweep_writes_one_row_per_run(main_sweep):
    rc, stdout, stderr, path, out = main_sweep
    assert rc == 0, stderr
    assert any(x.endswith(": writing the summaries and figures") for x in stderr.splitlines())
    table = read_table(out)
    runs = expand(load_sweep(path))
    assert list(table["point_id"]) == [r.run_id for r in runs]
    assert list(table.columns[:5]) == ["point_id", "point", "sample", "controller",
                                       "surface.stiffness"]  # fmt: skip
    assert {"robot.payload", "status", "message", *METRIC_NAMES, "build_time"} <= set(table)
    for r, (_, row) in zip(runs, table.iterrows(), strict=True):
        assert row["controller"] == r.controller
        assert row["surface.stiffness"] == r.params["surface.stiffness"]
        assert row["robot.payload"] == r.params["robot.payload"]
    assert set(table["status"]) <= {"ok", "implausible"}
    assert (table[table["controller"] == "adaptive_decentralized"]["status"] == "ok").all()
    assert table["force_rms_error"].notna().all() and (table["build_time"] > 0).all()
    assert f"wrote {out}/" in stdout
    assert "adaptive_decentralized: 4 runs" in stdout


def test_sweep_rows_equal_single_runs(main_sweep, tmp_path):
    """A sweep row has the metrics of ``adcc run`` on the same point."""
    _, _, _, path, out = main_sweep
    table = read_table(out)
    run = expand(load_sweep(path))[3]  # point 1 under pd
    scn = write_yaml(tmp_path / "p.yaml", run.scenario)
    rc, _, err = call(["run", str(scn), "--set", f"controller.type={run.controller}", "--out",
                       str(tmp_path / "r"), "--no-plots", "--quiet"])  # fmt: skip
    assert rc in (0, 4), err
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    row = table[table["point_id"] == run.run_id].iloc[0]
    assert row["status"] == m["status"]
    for name in set(METRIC_NAMES) - {"wall_time", "realtime_factor"}:
        assert row[name] == m[name], name


def test_progress_lines_in_a_log(main_sweep):
    _, _, stderr, _, _ = main_sweep
    lines = [line for line in stderr.splitlines() if "runs done" in line]
    assert lines and lines[-1].startswith("adcc sweep sweep: 8/8 runs done")
    assert "\r" not in stderr


def test_summary_statistics_agree_with_numpy_on_the_table(main_sweep):
    _, _, _, _, out = main_sweep
    table = read_table(out)
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["controller"]) == ["adaptive_decentralized", "pd"]
    for _, srow in summary.iterrows():
        part = table[table["controller"] == srow["controller"]]
        assert srow["runs"] == len(part)
        for status in ("ok", "diverged", "refused", "error"):
            assert srow[status] == int((part["status"] == status).sum())
        ok = part[part["status"] == "ok"]
        for m in METRIC_NAMES:
            x = ok[m].to_numpy(dtype=float)
            if not x.size:
                assert math.isnan(srow[f"{m}_median"])
                continue
            if m in HIGHER_IS_BETTER:  # the bad end is the small one
                worst, p95 = x.min(), np.percentile(x, 5)
            elif m in SIGNED:  # either sign: the large magnitude
                worst, p95 = x[np.argmax(np.abs(x))], np.percentile(np.abs(x), 95)
            else:
                worst, p95 = x.max(), np.percentile(x, 95)
            assert srow[f"{m}_median"] == pytest.approx(np.median(x), rel=1e-5, abs=1e-12)
            assert srow[f"{m}_p95"] == pytest.approx(p95, rel=1e-5, abs=1e-12)
            assert srow[f"{m}_worst"] == pytest.approx(worst, rel=1e-5, abs=1e-12)
    md = (out / "summary.md").read_text()
    assert "| adaptive_decentralized | 4 | 4 |" in md
    assert "`robot.payload` ~ uniform [0, 1]" in md
    # the time adapting has no bad end: its large values are said to be just that
    assert "(`adaptive.adapting_time`), which is neither good nor bad, the large values" in md


def test_the_bad_end_of_signed_and_higher_is_better_metrics():
    # a bias of -4.9 N is worse than one of +0.025 N; a slow run is the bad end of the speed
    bias = statistics([0.025, -4.9, 0.01, -0.02], "force_final_bias")
    assert bias["worst"] == -4.9 and bias["p95"] == pytest.approx(
        np.percentile([0.025, 4.9, 0.01, 0.02], 95)
    )
    speed = statistics([84.6, 47.8, 44.6, 60.0], "realtime_factor")
    assert speed["worst"] == 44.6 and speed["p95"] < np.median([84.6, 47.8, 44.6, 60.0])
    error = statistics([0.1, 0.3, 0.2], "force_final_error")
    assert error["worst"] == 0.3 and error["p95"] > error["median"]


def test_sweep_figures(main_sweep):
    _, _, _, _, out = main_sweep
    names = sorted(p.name for p in out.glob("sweep-*.png"))
    assert names == sorted([figure_name("surface.stiffness"), figure_name("robot.payload"),
                            "sweep-distributions.png"])  # fmt: skip
    for name in names:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC


def test_rerun_skips_done_runs_and_reruns_missing_ones(main_sweep, tmp_path):
    _, _, _, path, out = main_sweep
    copy = tmp_path / "out"
    subprocess.run(["cp", "-r", str(out), str(copy)], check=True)
    before = read_table(copy)
    again = run_sweep(path, copy, workers=1, plots=False)
    assert again.ran == 0
    pd.testing.assert_frame_equal(again.table, before)  # nothing ran: even the timings
    gone = list(before["point_id"][[1, 4, 6]])
    for rid in gone:
        (copy / ".journal" / f"{rid}.json").unlink()
    third = run_sweep(path, copy, workers=1, plots=False)
    assert third.ran == 3
    after = read_table(copy)
    pd.testing.assert_frame_equal(without_timing(after), without_timing(before))
    kept = ~before["point_id"].isin(gone)
    assert (after["wall_time"][kept] == before["wall_time"][kept]).all()


def test_damaged_journal_entries_are_run_again_and_named(main_sweep, tmp_path):
    """Resume over a journal whose entries were damaged (a field missing, a field of the wrong
    type, not a mapping, not JSON): those runs are done again, the announcement names them, no
    traceback, and the table equals the undamaged one but for timings."""
    import json

    _, _, _, path, out = main_sweep
    copy = tmp_path / "out"
    subprocess.run(["cp", "-r", str(out), str(copy)], check=True)
    before = read_table(copy)
    ids = list(before["point_id"][:5])
    journal = copy / ".journal"
    rows = [json.loads((journal / f"{rid}.json").read_text()) for rid in ids]
    del rows[0]["status"]
    rows[1]["metrics"]["force_peak"] = "big"
    rows[2]["controller"] = ["pd"]
    for rid, row in zip(ids[:3], rows[:3], strict=True):
        (journal / f"{rid}.json").write_text(json.dumps(row))
    (journal / f"{ids[3]}.json").write_text("[1, 2]")
    (journal / f"{ids[4]}.json").write_text("{not json")
    said = []
    again = run_sweep(path, copy, workers=1, plots=False, announce=said.append)
    assert again.ran == 5
    assert any(line.startswith("5 damaged journal entries") for line in said), said
    pd.testing.assert_frame_equal(without_timing(read_table(copy)), without_timing(before))


def test_an_edited_sweep_in_the_same_folder_replaces_the_set(main_sweep, tmp_path):
    _, _, _, path, out = main_sweep
    copy = tmp_path / "out"
    subprocess.run(["cp", "-r", str(out), str(copy)], check=True)
    before = read_table(copy)
    edited = dict(MAIN, grid={"surface.stiffness": [3.0e3]}, controllers=["pd"])
    new = write_yaml(path.parent / "edited.yaml", edited)
    result = run_sweep(new, copy, workers=1)
    assert result.ran == 0  # its two runs were done by the first sweep
    table = read_table(copy)
    assert list(table["controller"]) == ["pd", "pd"]
    assert set(table["point_id"]) < set(before["point_id"])
    assert {p.stem for p in (copy / ".journal").glob("*.json")} == set(table["point_id"])
    assert not (copy / figure_name("surface.stiffness")).exists()  # one value: no figure


# ------------------------------------------------------------------------------ failures


def test_failed_runs_are_rows_and_the_sweep_goes_on(tmp_path):
    base = short_scenario(PLANAR2, NO_LIMITS, duration=0.1)
    sweep = {  # the second surface point is out of reach: its build refuses the run
        "base": "base.yaml",
        "grid": {"controller.gains": [{}, DIVERGING], "surface.point": [NEAR, FAR]},
    }
    path = make_sweep(tmp_path, sweep, base)
    out = tmp_path / "out"
    rc, _, stderr = call(["sweep", str(path), "--out", str(out), "--workers", "1",
                          "--keep-timeseries"])  # fmt: skip
    assert rc == 0, stderr
    table = read_table(out)
    assert list(table["status"]) == ["ok", "refused", "diverged", "refused"]
    assert table["message"][1].startswith("task.path: got "), table["message"][1]
    assert "unreachable" in table["message"][1]
    assert "t = " in table["message"][2]
    assert table["force_rms_error"][[1, 3]].isna().all()
    assert "3 of 4 runs did not end ok" in stderr
    summary = pd.read_csv(out / "summary.csv")
    assert summary[["runs", "ok", "diverged", "refused", "error"]].iloc[0].tolist() == \
        [4, 1, 1, 2, 0]  # fmt: skip
    md = (out / "summary.md").read_text()
    assert "## Failed runs (3" in md and table["point_id"][2] in md
    # a two-field grid: its heat map; the series of the runs that ran
    assert (out / "sweep-heatmap.png").read_bytes()[:8] == PNG_MAGIC
    series = sorted(p.stem for p in (out / "series").glob("*.npz"))
    assert series == sorted(table["point_id"][[0, 2]])
    with np.load(out / "series" / f"{table['point_id'][0]}.npz") as z:
        assert float(np.max(z["f_n"])) == table["force_peak"][0]
    assert "f_n" in json.loads((out / "series" / "units.json").read_text())


def test_an_exception_in_a_run_is_a_row(monkeypatch):
    import adcc.run

    def boom(setup, progress=None):
        raise RuntimeError("the simulator broke")

    monkeypatch.setattr(adcc.run, "run_setup", boom)
    spec = load_sweep_from({"base": str(REPO / "scenarios" / f"{PLANAR2}.yaml"),
                            "grid": {"task.duration": [0.05]}})  # fmt: skip
    (run,) = expand(spec)
    row = run_task(task_of(run))
    assert row["status"] == "error" and row["point_id"] == run.run_id
    assert row["message"] == "RuntimeError while running: the simulator broke"
    assert row["metrics"] == {} and row["build_time"] > 0
    assert failed_row(task_of(run), "error", "x")["status"] == "error"


def test_an_ok_row_carries_its_runs_warnings():
    """A pure position servo misses the force: its row is ok and says so (the sweep table's
    message), as metrics.json's warnings do."""
    spec = load_sweep_from({"base": str(REPO / "scenarios" / f"{PLANAR2}.yaml"),
                            "grid": {"task.duration": [1.0]},
                            "controllers": ["adaptive_position"]})  # fmt: skip
    (run,) = expand(spec)
    row = run_task(task_of(run))
    assert row["status"] == "ok" and "the task's force was missed" in row["message"]
    assert "adaptive.adapting_time" in row["metrics"]  # a part's own metrics reach the row


_MMAPPED_BLOCKS = """
import ctypes, sys
import numpy as np
from adcc.sweep.execute import tune_allocator

class Info(ctypes.Structure):
    _fields_ = [(f, ctypes.c_size_t) for f in ("arena", "ordblks", "smblks", "hblks", "hblkhd",
                "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]

libc = ctypes.CDLL(None)
if not hasattr(libc, "mallinfo2"):
    print("no-glibc"); sys.exit(0)
libc.mallinfo2.restype = Info
tuned = tune_allocator() if sys.argv[1] == "tuned" else False
counts = []
for _ in range(3):  # a run's records: allocated, written, freed, again
    before = libc.mallinfo2().hblks
    records = np.zeros((10_000, 150))  # 12 MB
    records[:] = 1.0
    counts.append(libc.mallinfo2().hblks - before)
    del records
print(tuned, *counts)
"""


@pytest.mark.parametrize("mode", ["default", "tuned"])
def test_tuned_allocator_keeps_a_runs_records_on_the_heap(mode):
    # by default glibc maps a 12 MB block of its own (its mmap threshold starts at 128 KiB,
    # then follows the blocks freed, and the heap's free top is given back beyond twice that),
    # which a sweep's worker faults in page by page at every run (about 2,000 minor faults and
    # 6 ms of system time per 10 s UR5 run, measured); tuned, such blocks always come from the
    # heap, which keeps its freed memory
    out = subprocess.run([sys.executable, "-c", _MMAPPED_BLOCKS, mode], capture_output=True,
                         text=True, check=True).stdout.split()  # fmt: skip
    if out == ["no-glibc"]:
        pytest.skip("not glibc")
    if mode == "tuned":
        assert out == ["True", "0", "0", "0"]
    else:
        assert out[0] == "False" and out[1] == "1"


# ------------------------------------------------------------------------------ kill -9


def _journaled(out: Path) -> int:
    folder = out / ".journal"
    return len(list(folder.glob("*.json"))) if folder.is_dir() else 0


def test_kill_9_then_the_same_command_ends_with_the_uninterrupted_table(tmp_path):
    sweep = {
        "base": "base.yaml",
        "random": {
            "samples": 40,
            "seed": 1,
            "draws": {
                "robot.payload": {"uniform": [0.0, 1.0]},
                "surface.stiffness": {"loguniform": [3.0e3, 3.0e4]},
            },
        },
    }
    path = make_sweep(tmp_path, sweep, short_scenario(PLANAR2, duration=2.0))
    reference = run_sweep(path, tmp_path / "reference", workers=2, plots=False).table
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "adcc", "sweep", str(path), "--out", str(out),
           "--workers", "2", "--no-plots"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while _journaled(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, at once
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # pragma: no cover
            os.killpg(proc.pid, signal.SIGKILL)
    done = _journaled(out)
    assert 3 <= done < 40
    for entry in (out / ".journal").glob("*.json"):  # every entry is a whole row
        assert json.loads(entry.read_text())["point_id"] == entry.stem
    if (out / "results.parquet").exists():  # a table written before the kill is whole too
        read_table(out)
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert f"{done} of 40 runs done already" in res.stderr
    resumed = read_table(out)
    pd.testing.assert_frame_equal(without_timing(resumed), without_timing(reference))
    assert not list((out / ".journal").glob(".*"))  # no temporary file left


# ------------------------------------------------------------------------------ Dask


def test_dask_local_cluster_gives_the_same_table(main_sweep, tmp_path):
    from adcc.sweep.execute import dask_client

    pytest.importorskip("distributed")
    _, _, _, path, out = main_sweep
    small = dict(MAIN, grid={"surface.stiffness": [3.0e3]})
    spath = write_yaml(path.parent / "small.yaml", small)
    try:
        ctx = dask_client("local", 1)
        client = ctx.__enter__()
    except Exception as err:  # pragma: no cover - a sandbox without sockets
        pytest.skip(f"Dask cannot start a LocalCluster here: {type(err).__name__}: {err}")
    try:
        result = run_sweep(spath, tmp_path / "dask", client=client, plots=False)
    finally:
        ctx.__exit__(None, None, None)
    assert result.ran == 4
    local = read_table(out)
    expected = local[local["surface.stiffness"] == 3.0e3].reset_index(drop=True)
    pd.testing.assert_frame_equal(without_timing(result.table), without_timing(expected))


# ------------------------------------------------------------------------------ residual study


def test_residual_study_is_a_sweep_that_resumes(tmp_path):
    """``adcc study residual`` runs its grid as a sweep: results.parquet (written with the
    study's files as one set) with one row per (k_f, λ_f), its force_final_bias is the study's
    simulated column, and a rerun in the same folder runs nothing again and gives the same
    table."""
    from adcc.scenario import parse_scenario
    from adcc.studies.residual import (
        LAMBDA_FIELD,
        STIFFNESS_FIELD,
        run_residual_study,
        write_residual_study,
    )

    data = short_scenario("planar2-line-unknown-stiffness", {"simulation.physics_dt": 1e-3},
                          duration=DURATION)  # fmt: skip
    scn = parse_scenario(data)
    out = tmp_path / "study"
    seen = []
    study = run_residual_study(scn, [1e4, 1e5], [1.0, 3.0], progress=lambda d, n: seen.append(
        (d, n)), out=out, workers=2)  # fmt: skip
    assert seen[-1] == (4, 4)
    write_residual_study(study, out)
    table = read_table(out)
    assert len(table) == 4 and set(table["status"]) == {"ok"}
    for _, row in table.iterrows():
        i = [1e4, 1e5].index(row[STIFFNESS_FIELD])
        j = [1.0, 3.0].index(row[LAMBDA_FIELD])
        assert study.simulated[i, j] == row["force_final_bias"]
        # the run's own closed form (metrics.json) is the study's predicted column
        assert abs(study.predicted[i, j]) == pytest.approx(row["force_residual_predicted"],
                                                           rel=1e-12)  # fmt: skip
    # a longer-stiffer grid point presses less: the sign and order of the closed form
    assert (study.simulated < 0).all()
    seen.clear()
    again = run_residual_study(scn, [1e4, 1e5], [1.0, 3.0], progress=lambda d, n: seen.append(
        (d, n)), out=out, workers=2)  # fmt: skip
    assert seen == []  # nothing ran again
    np.testing.assert_array_equal(again.simulated, study.simulated)
    write_residual_study(again, out)
    pd.testing.assert_frame_equal(without_timing(read_table(out)), without_timing(table))


# ------------------------------------------------------------------------------ worker death


def test_a_worker_killed_while_it_holds_a_run_is_replaced_and_the_run_retried(tmp_path):
    """The local pool survives a worker killed (SIGKILL) while it holds a run: a fresh worker
    takes the run again and every run ends as one ``ok`` row, equal to a run in this process."""
    import multiprocessing
    import threading

    from adcc.sweep.execute import run_local

    path = make_sweep(tmp_path, {"base": "base.yaml",
                                 "grid": {"surface.stiffness": [3.0e3, 1.0e4]}})  # fmt: skip
    tasks = [task_of(r) for r in expand(load_sweep(path))]
    killed: list[int] = []

    def kill_one() -> None:  # the first worker, while it starts up holding its run
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            children = multiprocessing.active_children()
            if children:
                time.sleep(0.3)  # it has been given its run (the pool feeds at once)
                os.kill(children[0].pid, signal.SIGKILL)
                killed.append(children[0].pid)
            time.sleep(0.01)

    killer = threading.Thread(target=kill_one)
    killer.start()
    rows = list(run_local(tasks, workers=2))
    killer.join()
    assert killed, "no worker was started"
    assert sorted(r["point_id"] for r in rows) == sorted(t["point_id"] for t in tasks)
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["message"] for r in rows]
    alone = {t["point_id"]: run_task(t) for t in tasks}
    for r in rows:
        assert r["metrics"]["force_rms_error"] == alone[r["point_id"]]["metrics"][
            "force_rms_error"]  # fmt: skip
    assert all(p.pid not in killed for p in multiprocessing.active_children())


def test_a_pool_started_ahead_runs_the_sweep_and_ends_with_its_owner(tmp_path):
    """``adcc sweep`` starts its workers before it validates the points (LocalPool): those
    same processes run the sweep (no new worker is started), give the rows of runs in this
    process, live until the pool is closed, and then end gracefully (exit code 0). A Ctrl-C
    while they start up is not theirs: they ignore SIGINT from their first instruction."""
    import multiprocessing

    from adcc.sweep.execute import LocalPool, run_local

    path = make_sweep(tmp_path, {"base": "base.yaml",
                                 "grid": {"surface.stiffness": [3.0e3, 1.0e4, 3.0e4]}})  # fmt: skip
    spec = load_sweep(path)
    assert spec.size == 3
    tasks = [task_of(r) for r in expand(spec)]
    with LocalPool(2) as pool:
        for w in pool.workers:  # still starting Python: SIGINT is ignored
            os.kill(w.proc.pid, signal.SIGINT)
        pids = {w.proc.pid for w in pool.workers}
        rows = list(run_local(tasks, workers=5, pool=pool))
        assert {p.pid for p in multiprocessing.active_children()} == pids
        assert all(w.proc.is_alive() for w in pool.workers)  # the owner closes the pool
        assert sum(w.finished for w in pool.workers) == len(tasks)
    assert [w.proc.exitcode for w in pool.workers if w.finished] == [0] * sum(
        1 for w in pool.workers if w.finished)  # fmt: skip
    assert not multiprocessing.active_children()
    alone = {t["point_id"]: run_task(t) for t in tasks}
    assert sorted(r["point_id"] for r in rows) == sorted(alone)
    for r in rows:
        assert r["status"] == "ok"
        timeless = {k: v for k, v in r["metrics"].items() if k not in TIMING_COLUMNS}
        want = alone[r["point_id"]]["metrics"]
        assert timeless == {k: v for k, v in want.items() if k not in TIMING_COLUMNS}


def test_the_first_builds_are_checked_in_the_workers(tmp_path, monkeypatch):
    """The check before the sweep (the first run of each controller built) happens in the
    pool's workers: their answers are the ConfigErrors that building in this process gives
    (None for a run that builds), the same with a cold cache (the first check alone, then the
    others, a worker left over warming up), a dead worker answers None; and ``adcc sweep``
    builds nothing in its own process before the runs, yet still stops a bad first point with
    exit code 2 naming the point."""
    from adcc.sweep import execute, first_runs
    from adcc.sweep import spec as spec_module
    from adcc.sweep.execute import LocalPool
    from adcc.sweep.spec import build_error

    # a point that only its build refuses (its spec is valid): the target is out of reach
    bad = make_sweep(tmp_path / "bad", {"base": "base.yaml", "controllers": ["pd", "pid"],
                                        "grid": {"surface.point": [FAR]}})  # fmt: skip
    good = make_sweep(tmp_path / "good", {"base": "base.yaml", "controllers": ["pd"]})
    runs = first_runs(expand(load_sweep(bad))) + first_runs(expand(load_sweep(good)))
    assert [r.controller for r in runs] == ["pd", "pid", "pd"]
    tasks = [task_of(r) for r in runs]
    here = [build_error(r.scenario, r.controller) for r in runs]
    assert [e is None for e in here] == [False, False, True]
    for cold in (False, True):
        with LocalPool(2) as pool:
            pool.check(tasks, cold=cold)
            got = pool.checked()
        assert [None if e is None else str(e) for e in got] == [
            None if e is None else str(e) for e in here]  # fmt: skip
        assert all(isinstance(e, ConfigError) for e in got[:2])
    for cold in (False, True):  # a dead worker's checks go to the live one, or are built here
        with LocalPool(2) as pool:
            pool.workers[0].proc.kill()
            pool.workers[0].proc.join(timeout=10)
            pool.check(tasks, cold=cold)
            got = pool.checked()
        assert [None if e is None else str(e) for e in got] == [
            None if e is None else str(e) for e in here]  # fmt: skip
    with LocalPool(1) as pool:
        pool.workers[0].proc.kill()
        pool.workers[0].proc.join(timeout=10)
        pool.check(tasks[:1])
        assert str(pool.checked()[0]) == str(here[0])  # no worker: built in this process
    # expand(points=1): the runs of the first point, as the whole expansion gives them
    whole = expand(load_sweep(bad))
    assert [r.run_id for r in expand(load_sweep(bad), points=1)] == [
        r.run_id for r in whole if r.point == 0]  # fmt: skip

    def not_here(*args):
        raise AssertionError("the parent built a run")

    monkeypatch.setattr(spec_module, "build_error", not_here)
    rc, stdout, stderr = call(["sweep", str(bad), "--out", str(tmp_path / "o1")])
    assert rc == 2 and stderr.count("\n") == 1 and stdout == "", stderr
    assert stderr.startswith("adcc: error: task.path: got "), stderr
    assert "sweep point 0 of 1: surface.point=[5.0, 0.0, -5.0], controller pd" in stderr
    assert not (tmp_path / "o1").exists()
    rc, _, stderr = call(["sweep", str(good), "--out", str(tmp_path / "o2"), "--quiet"])
    assert rc == 0, stderr
    # controller.type swept: the second controller's first run is a later point's, checked too
    # (pd takes no adaptation gain: only point 1's build refuses it)
    swept = make_sweep(tmp_path / "swept", {"base": "base.yaml", "grid": {
        "controller.type": ["adaptive_decentralized", "pd"],
        "controller.gains.gamma": [0.05]}})  # fmt: skip
    rc, stdout, stderr = call(["sweep", str(swept), "--out", str(tmp_path / "o3")])
    assert rc == 2 and stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert stderr.startswith("adcc: error: controller.gains.gamma: got 0.05, expected no such")
    assert 'sweep point 1 of 2: controller.type="pd"' in stderr, stderr
    assert not (tmp_path / "o3").exists() and stdout == ""
    assert execute.check_task(tasks[2]) is None  # (in this process: not the parent's path)


def test_a_worker_of_the_pool_that_died_idle_is_replaced(tmp_path):
    """A worker started ahead that dies before it is given a run (a crash in its start-up,
    the OOM killer) is replaced; the runs go to the new one and end ok."""
    from adcc.sweep.execute import LocalPool, run_local

    path = make_sweep(tmp_path, {"base": "base.yaml", "grid": {"surface.stiffness": [1e4]}})
    tasks = [task_of(r) for r in expand(load_sweep(path))]
    with LocalPool(1) as pool:
        dead = pool.workers[0].proc
        dead.kill()
        dead.join(timeout=10)
        rows = list(run_local(tasks, workers=1, pool=pool))
        assert pool.workers[0].proc is not dead and pool.workers[0].finished == 1
    assert [r["status"] for r in rows] == ["ok"]


def test_a_bad_point_ends_the_workers_started_ahead_at_once(tmp_path, monkeypatch):
    """A point that fails validation: exit 2 at once; the workers that the sweep had started
    (never given a run) are terminated, not waited for; none is left behind, nothing is
    written. The pool holds no more workers than the sweep has runs."""
    import multiprocessing

    from adcc.sweep import execute

    pools = []
    init = execute.LocalPool.__init__

    def spy(self, workers):
        init(self, workers)
        pools.append(self)

    monkeypatch.setattr(execute.LocalPool, "__init__", spy)
    path = make_sweep(tmp_path, {"base": "base.yaml",
                                 "grid": {"surface.stiffness": [1e4, -5.0]}})  # fmt: skip
    out = tmp_path / "out"
    rc, stdout, stderr = call(["sweep", str(path), "--out", str(out), "--workers", "4"])
    assert rc == 2 and stderr.startswith("adcc: error: surface.stiffness: got ")
    [pool] = pools
    assert len(pool.workers) == 2  # two runs
    assert [w.proc.exitcode for w in pool.workers] == [-signal.SIGTERM] * 2
    assert multiprocessing.active_children() == []
    assert not out.exists() and stdout == ""


def test_sweep_on_a_remote_scheduler_by_its_address(main_sweep, tmp_path):
    """``--scheduler tcp://…``: the runs go to a running Dask scheduler (here one started in
    this process) and the table equals the local pool's."""
    distributed = pytest.importorskip("distributed")
    _, _, _, path, out = main_sweep
    small = dict(MAIN, grid={"surface.stiffness": [3.0e3]})
    spath = write_yaml(path.parent / "remote.yaml", small)
    try:
        cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                           protocol="tcp",
                                           dashboard_address=None)  # fmt: skip
    except Exception as err:  # pragma: no cover - a sandbox without sockets
        pytest.skip(f"Dask cannot start a scheduler here: {type(err).__name__}: {err}")
    assert cluster.scheduler_address.startswith("tcp://")
    try:
        rc, _, stderr = call(
            [
                "sweep",
                str(spath),
                "--scheduler",
                cluster.scheduler_address,
                "--out",
                str(tmp_path / "remote"),
                "--no-plots",
                "--quiet",
            ]
        )
    finally:
        cluster.close()
    assert rc == 0, stderr
    local = read_table(out)
    expected = local[local["surface.stiffness"] == 3.0e3].reset_index(drop=True)
    pd.testing.assert_frame_equal(without_timing(read_table(tmp_path / "remote")),
                                  without_timing(expected))  # fmt: skip


def test_the_figures_leave_out_timing_and_name_constant_metrics():
    """The machine's metrics are not results; a metric with one value in every ok run is
    said once (``name = value``), not drawn flat; a failed run's value does not count."""
    from adcc.sweep.summary import _plotted

    table = pd.DataFrame({
        "point_id": ["a", "b", "c"], "controller": ["x"] * 3,
        "status": ["ok", "ok", "implausible"], "message": ["", "", "why"],
        "force_rms_error": [0.1, 0.3, 9.0], "saturation_time": [0.0, 0.0, 4.0],
        "wall_time": [0.1, 0.2, 0.3], "realtime_factor": [90.0, 80.0, 70.0],
        "build_time": [0.02, 0.02, 0.02]})  # fmt: skip
    drawn, flat = _plotted(table, table[table["status"] == "ok"])
    assert drawn == ["force_rms_error"]
    assert flat == ["saturation_time = 0"]
    # a controller's own metric, NaN for the other controller's runs: said where it is defined
    table["controller"] = ["x", "y", "x"]
    table.insert(list(table.columns).index("build_time"), "adaptive.at_bound_time",
                 [0.0, np.nan, 0.0])  # a metric column: before build_time  # fmt: skip
    _, flat = _plotted(table, table[table["status"] == "ok"])
    assert flat == ["saturation_time = 0",
                    "adaptive.at_bound_time = 0 (in the 1 of 2 ok runs that have it)"]  # fmt: skip


@pytest.mark.parametrize("entry, make", [("results.parquet", "dir"), ("series", "file"),
                                         (".journal", "file")])  # fmt: skip
def test_a_store_of_the_wrong_kind_is_refused_before_the_first_run(tmp_path, entry, make):
    """An output folder whose results.parquet is a folder, or whose series or .journal is a
    file, is refused (naming --out) before any run, so no journal row is written for a store
    that could not hold the results (was: refused after the runs had been journaled)."""
    path = make_sweep(tmp_path, {"base": "base.yaml", "grid": {"surface.stiffness": [3.0e3]}})
    out = tmp_path / "out"
    out.mkdir()
    target = out / entry
    target.mkdir() if make == "dir" else target.write_text("")
    rc, _, stderr = call(["sweep", str(path), "--out", str(out), "--workers", "1",
                          "--quiet"])  # fmt: skip
    assert rc == 2 and stderr.startswith("adcc: error: --out: got ") and entry in stderr, stderr
    journal = out / ".journal"
    assert not journal.is_dir() or not any(journal.iterdir())


def test_kept_series_that_would_not_fit_on_the_disk_are_refused(tmp_path, monkeypatch):
    """--keep-timeseries: the series' size is estimated from each run's samples and joints
    (within a factor 2 of a real planar2 series, measured here) and a sweep whose series would
    not fit on the output's disk is refused before the first run, naming the option."""
    import shutil
    from collections import namedtuple

    import adcc.sweep.execute as execute_module
    import adcc.sweep.store as store
    from adcc.exceptions import ConfigError

    path = make_sweep(tmp_path, {"base": "base.yaml", "grid": {"surface.stiffness": [3.0e3]}})
    out = tmp_path / "out"
    result = run_sweep(path, out, workers=1, keep_series=True, plots=False)
    (npz,) = (out / "series").glob("*.npz")
    guess = store.series_bytes(short_scenario(PLANAR2, duration=DURATION), 2)
    assert 0.5 <= guess / npz.stat().st_size <= 2.0, (guess, npz.stat().st_size)
    assert result.ran == 1
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage(10**12, 10**12, guess // 2))
    other = tmp_path / "other"
    rc, _, stderr = call(["sweep", str(path), "--out", str(other), "--workers", "1",
                          "--keep-timeseries", "--quiet"])  # fmt: skip
    assert rc == 2 and stderr.startswith("adcc: error: --keep-timeseries: got "), stderr
    assert not other.exists()
    started = []  # and before the local pool starts
    monkeypatch.setattr(execute_module, "LocalPool", lambda *a, **k: started.append(a))
    rc, _, _ = call(["sweep", str(path), "--out", str(other), "--keep-timeseries", "--quiet"])
    assert rc == 2 and started == []
    with pytest.raises(ConfigError, match="keep-timeseries"):  # the library's check too
        run_sweep(path, other, workers=1, keep_series=True, plots=False)


def test_the_engine_is_a_sweep_axis(tmp_path):
    """``grid: {simulation.engine: [pinocchio, mujoco]}``: one run per engine (distinct
    points), the same plant: the metrics agree."""
    pytest.importorskip("mujoco")
    path = make_sweep(
        tmp_path, {"base": "base.yaml", "grid": {"simulation.engine": ["pinocchio", "mujoco"]}}
    )
    runs = expand(load_sweep(path))
    assert [r.scenario["simulation"]["engine"] for r in runs] == ["pinocchio", "mujoco"]
    assert runs[0].run_id != runs[1].run_id
    rows = [run_task(task_of(r)) for r in runs]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for name in ("force_rms_error", "force_peak", "position_final_error"):
        assert rows[1]["metrics"][name] == pytest.approx(rows[0]["metrics"][name], abs=1e-9)

"""Unknown stiffness at the scenario and CLI level: validation, errors, runs, residual study."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json

import numpy as np
import pytest

from adcc.cli import main
from adcc.planning import UnknownStiffnessPlanner, default_gain
from adcc.planning.offline import PlannedReference
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, parse_scenario
from adcc.sensors import ForceSensor
from adcc.surfaces import PatchStiffness
from adcc.tasks.registry import make_force_profile
from conftest import DELETE, PLANAR2, SCENARIO_DIR, short_scenario, write_yaml

UNKNOWN = sorted(SCENARIO_DIR.glob("*unknown-stiffness.yaml"))
P2U = "planar2-line-unknown-stiffness"
DURATION = 0.3  # [s]
FAST = {"simulation.physics_dt": 0.001}  # keeps every run short on a slow machine
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def call(argv: list[str]) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def p2u(edits: dict | None = None, duration: float = DURATION) -> dict:
    """The planar2 unknown-stiffness scenario, short and with physics_dt = 1 ms, edited."""
    return short_scenario(P2U, {**FAST, **(edits or {})}, duration)


def setup_of(data: dict):
    return build_setup(parse_scenario(data))


def assert_one_line_error(rc: int, out: str, err: str, field: str) -> None:
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("adcc: error: ")
    assert field in lines[0]
    assert "Traceback" not in err


# ------------------------------------------------------------------------------ shipped files


def test_three_unknown_stiffness_scenarios_are_shipped():
    assert {p.stem for p in UNKNOWN} >= {
        "planar2-line-unknown-stiffness",
        "ur5-plane-unknown-stiffness",
        "panda-sphere-unknown-stiffness",
    }


@pytest.mark.parametrize("path", UNKNOWN, ids=[p.stem for p in UNKNOWN])
def test_shipped_unknown_scenario_validates_and_builds_its_generator_and_sensor(path):
    rc, out, err = call(["validate", str(path)])
    assert rc == 0, err
    assert err == ""
    assert "ok" in out
    data = load_yaml(path.read_text())
    assert data["controller"]["stiffness"] == "unknown"
    setup = setup_of(data)
    planner = setup.reference
    assert isinstance(planner, UnknownStiffnessPlanner)
    gen_file = data["controller"].get("generator") or {}
    gen = planner.generator
    assert gen.variant == gen_file.get("variant", "estimated_stiffness")
    assert gen.lambda_f == float(gen_file.get("lambda_f", 1.0))  # YAML 1.1 reads 1.0e4 as str
    period = 1.0 / float(data.get("simulation", {}).get("control_rate", 1000.0))
    assert gen.gain == pytest.approx(float(gen_file.get("gain", default_gain(gen.variant, period))))
    for key in ("max_depth", "stiffness_guess", "estimator_time"):
        if key in gen_file:
            assert getattr(gen, key) == float(gen_file[key])
    sensor = setup.sensor
    assert isinstance(sensor, ForceSensor)
    sens_file = data.get("sensors", {}).get("force", {})
    assert sensor.noise_std == float(sens_file.get("noise_std", 0.0))
    assert sensor.bias == float(sens_file.get("bias", 0.0))
    cutoff = sens_file.get("cutoff_hz")
    assert sensor.cutoff_hz == (None if cutoff is None else float(cutoff))
    assert sensor.delay_steps == int(sens_file.get("delay_steps", 0))
    assert np.array_equal(setup.q0, planner.q_initial)
    patch = data["surface"].get("stiffness_patch")
    if patch is None:
        assert setup.contact.stiffness == float(data["surface"]["stiffness"])
    else:
        k = setup.contact.stiffness
        assert isinstance(k, PatchStiffness)
        assert k.base == float(data["surface"]["stiffness"])
        assert k.stiffness == float(patch["stiffness"])
        assert k.radius == float(patch["radius"])
        assert list(k.center) == [float(c) for c in patch["center"]]


def test_known_stiffness_scenario_has_an_ideal_sensor_and_a_planned_reference():
    setup = setup_of(short_scenario(PLANAR2))
    assert setup.sensors.ideal  # nothing in the file: the force sensor reports the truth
    assert isinstance(setup.reference, PlannedReference)
    assert not isinstance(setup.reference, UnknownStiffnessPlanner)


# ------------------------------------------------------------------------------ errors


def test_generator_with_known_stiffness_is_refused(tmp_path):
    data = short_scenario(PLANAR2, {"controller.generator": {"lambda_f": 1.0}})
    rc, out, err = call(["validate", str(write_yaml(tmp_path / "s.yaml", data))])
    assert_one_line_error(rc, out, err, "controller.generator")


@pytest.mark.parametrize(
    "force",
    [{"noise_std": 0.05}, {"bias": 0.1}, {"cutoff_hz": 100.0}, {"delay_steps": 1}],
)
def test_non_ideal_sensor_in_continuous_mode_is_refused(tmp_path, force):
    data = p2u({"simulation.mode": "continuous", "simulation.physics_dt": DELETE,
                "sensors.force": force})  # fmt: skip
    rc, out, err = call(["validate", str(write_yaml(tmp_path / "s.yaml", data))])
    assert_one_line_error(rc, out, err, "sensors.force")


def test_ideal_sensor_in_continuous_mode_is_accepted(tmp_path):
    data = p2u({"simulation.mode": "continuous", "simulation.physics_dt": DELETE,
                "sensors.force": {}})  # fmt: skip
    rc, _, err = call(["validate", str(write_yaml(tmp_path / "s.yaml", data))])
    assert rc == 0, err


@pytest.mark.parametrize(
    ("edits", "field"),
    [
        ({"controller.generator.kappa": 1e-4}, "controller.generator.kappa"),
        ({"sensors.force.resolution": 0.01}, "sensors.force.resolution"),
        ({"sensors.torque": {}}, "sensors.torque"),
        ({"controller.generator.variant": "derivative"}, "controller.generator.variant"),
        ({"controller.generator.gain": 0.0}, "controller.generator.gain"),
        ({"controller.generator.lambda_f": 0.0}, "controller.generator.lambda_f"),  # paper
        ({"sensors.force.noise_std": -0.1}, "sensors.force.noise_std"),
        ({"sensors.force.cutoff_hz": 0.0}, "sensors.force.cutoff_hz"),
        ({"sensors.force.delay_steps": -1}, "sensors.force.delay_steps"),
        ({"controller.stiffness": "guessed"}, "controller.stiffness"),
    ],
)
def test_bad_generator_or_sensor_fields_are_one_line_errors(tmp_path, edits, field):
    rc, out, err = call(["validate", str(write_yaml(tmp_path / "s.yaml", p2u(edits)))])
    assert_one_line_error(rc, out, err, field)


@pytest.mark.parametrize(
    "patch",
    [
        {"center": [0.05], "radius": 0.01, "stiffness": 3e3, "width": 0.01},  # unknown key
        {"center": [0.05], "stiffness": 3e3},  # no radius
        {"center": [0.05], "radius": 0.01},  # no stiffness
        {"center": [0.05], "radius": "wide", "stiffness": 3e3},  # not a number
        {"center": [0.05], "radius": -0.01, "stiffness": 3e3},
        {"center": [0.05], "radius": 0.01, "stiffness": 0.0},
        [0.05, 0.01, 3e3],  # not a mapping
    ],
)
def test_bad_stiffness_patch_is_a_one_line_error(tmp_path, patch):
    data = p2u({"surface.stiffness_patch": patch})
    rc, out, err = call(["validate", str(write_yaml(tmp_path / "s.yaml", data))])
    assert_one_line_error(rc, out, err, "surface.stiffness_patch")


def test_planar_stiffness_patch_takes_a_one_coordinate_center():
    data = p2u({"surface.stiffness_patch": {"center": [0.05], "radius": 0.01, "stiffness": 3e3}})
    k = setup_of(data).contact.stiffness
    assert isinstance(k, PatchStiffness)
    assert list(k.center) == [0.05, 0.0]
    assert k.base == 1.0e4


# ------------------------------------------------------------------------------ k_f is unknown


def _gains_equal(a, b) -> bool:
    return all(
        np.array_equal(np.asarray(getattr(a, f.name)), np.asarray(getattr(b, f.name)))
        for f in dataclasses.fields(a)
    )


def test_controller_and_initial_reference_do_not_depend_on_the_true_stiffness():
    soft = setup_of(p2u({"surface.stiffness": 1.0e4}))
    hard = setup_of(p2u({"surface.stiffness": 1.0e5}))
    assert soft.contact.stiffness != hard.contact.stiffness
    assert _gains_equal(soft.controller.gains, hard.controller.gains)
    assert soft.gains == hard.gains
    assert np.array_equal(soft.reference.q_initial, hard.reference.q_initial)
    assert np.array_equal(soft.q0, hard.q0)
    gs, gh = soft.reference.generator, hard.reference.generator
    assert (gs.variant, gs.lambda_f, gs.gain, gs.max_depth) == (
        gh.variant, gh.lambda_f, gh.gain, gh.max_depth,
    )  # fmt: skip
    # ... yet the plant differs, so the runs do, the way the generator's law says: it schedules
    # a depth into the surface (δ_d > 0 once the force is measured) and, for the same force
    # error, deeper into the softer surface (a wrong sign of the depth fails both)
    rs, rh = run_setup(soft).record, run_setup(hard).record
    assert not np.allclose(rs.f_n, rh.f_n, rtol=1e-3, atol=1e-3)
    ds, dh = rs.signals["generator.depth_d"], rh.signals["generator.depth_d"]
    half = ds.size // 2
    assert (ds[half:] > 0).all() and (dh[half:] > 0).all()
    assert ds[-1] > 1.1 * dh[-1]  # 5.6e-5 against 4.4e-5 m after 0.3 s


def test_known_stiffness_initial_reference_does_depend_on_the_stiffness():
    """Contrast: with k_f known, q_d(0) is planned at the depth f_nd(0) / k_f."""
    soft = setup_of(short_scenario(PLANAR2, {"surface.stiffness": 1.0e4}))
    hard = setup_of(short_scenario(PLANAR2, {"surface.stiffness": 1.0e5}))
    assert not np.allclose(soft.q0, hard.q0, rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------ adcc run


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """One 0.3 s run of the planar2 unknown-stiffness scenario (paper variant) via the CLI."""
    d = tmp_path_factory.mktemp("paper_run")
    path = write_yaml(d / "s.yaml", p2u())
    rc, _, err = call(["run", str(path), "--out", str(d / "out"), "--no-plots", "--quiet"])
    assert rc == 0, err
    return d / "out", load_yaml(path.read_text())


def test_run_reports_the_predicted_residual(paper_run):
    out, data = paper_run
    metrics = json.loads((out / "metrics.json").read_text())
    force = dict(data["task"]["force"])
    f_end = make_force_profile(force.pop("profile"), **force).compute(DURATION)
    assert f_end != pytest.approx(force["start"])  # f_nd taken at T, not at t0
    lam = float(data["controller"]["generator"]["lambda_f"])
    k = float(data["surface"]["stiffness"])
    kappa = default_gain("paper", 1e-3)
    assert metrics["force_residual_predicted"] == pytest.approx(
        f_end * lam / (lam + kappa * k), rel=1e-9
    )


def test_run_writes_the_online_signals(paper_run):
    out, _ = paper_run
    with np.load(out / "timeseries.npz") as ts:
        N = round(DURATION * 1000)
        for name in ("generator.depth_d", "generator.stiffness_estimate", "sensor.f_n"):
            assert name in ts.files
            assert ts[name].shape == (N,)
            assert np.isfinite(ts[name]).all()
        assert ts["t"].shape == (N,)
        assert ts["generator.depth_d"][0] == 0.0  # δ_d(t0) = 0
        assert np.abs(ts["generator.depth_d"]).max() > 0  # the generator moved
        # noisy, filtered sensor: close to but not equal to the true force
        assert not np.array_equal(ts["sensor.f_n"], ts["f_n"])


def test_predicted_residual_with_an_explicit_gain(tmp_path):
    data = p2u({"controller.generator": {"variant": "paper", "lambda_f": 2.5, "gain": 3e-4}})
    setup = setup_of(data)
    f_end = setup.force.compute(DURATION)
    expected = f_end * 2.5 / (2.5 + 3e-4 * 1.0e4)
    # the planner's report hook, on the run's info (the plant's k_f = 1e4 N/m, read after it)
    info = {"contact_stiffness": float(setup.contact.stiffness), "duration": setup.duration}
    got = setup.reference.compute_metrics(_Info(info))["force_residual_predicted"]
    assert float(setup.contact.stiffness) == 1.0e4 and setup.duration == DURATION
    assert got == pytest.approx(expected, rel=1e-12)
    # and the run reports the same number (metrics.json's force_residual_predicted)
    assert run_setup(setup).metrics["force_residual_predicted"] == got


class _Info:
    """A record's info alone (what the planner's residual hook reads)."""

    def __init__(self, info):
        self.info = info


@pytest.mark.parametrize(
    "edits",
    [
        {"controller.generator": {"variant": "integral", "lambda_f": 0.0, "gain": 1e-3}},
        {"surface.stiffness_patch": {"center": [0.05], "radius": 0.01, "stiffness": 3e3}},
    ],
    ids=["integral", "stiffness_patch"],
)
def test_no_predicted_residual_where_the_closed_form_does_not_apply(tmp_path, edits):
    path = write_yaml(tmp_path / "s.yaml", p2u(edits))
    rc, _, err = call(["run", str(path), "--out", str(tmp_path / "out"), "--no-plots", "--quiet"])
    assert rc == 0, err
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert "force_residual_predicted" not in metrics
    assert "force_final_error" in metrics


def test_ideal_sensor_measures_the_true_force():
    rec = run_setup(setup_of(p2u({"sensors.force": {}}))).record
    assert np.array_equal(rec.signals["sensor.f_n"], rec.f_n)


# ------------------------------------------------------------------------------ residual study


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    path = write_yaml(d / "s.yaml", p2u())
    argv = ["study", "residual", str(path), "--stiffness", "1e4", "1e5", "--lambda-f", "3",
            "--duration", "0.3", "--out", str(d / "out"), "--quiet"]  # fmt: skip
    rc, out, err = call(argv)
    return rc, out, err, d / "out"


def test_study_residual_writes_its_three_files(study):
    rc, _, err, out_dir = study
    assert rc == 0, err
    assert err == ""  # --quiet
    with open(out_dir / "residual.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 3  # header + 2 rows
    assert [float(r[0]) for r in rows[1:]] == [1.0e4, 1.0e5]
    assert [float(r[1]) for r in rows[1:]] == [3.0, 3.0]
    f_end = make_force_profile("ramp", start=2.0, end=10.0, duration=1.0).compute(0.3)
    kappa = default_gain("paper", 1e-3)
    for r in rows[1:]:
        k = float(r[0])
        assert float(r[3]) == pytest.approx(-f_end * 3.0 / (3.0 + kappa * k), rel=1e-5)
        sim, pred = float(r[2]), float(r[3])
        assert float(r[4]) == pytest.approx(abs(sim - pred) / abs(pred), rel=1e-4, abs=1e-9)
        assert r[5] == "ok"
    md = (out_dir / "residual.md").read_text()
    table = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert len(table) == 2 + 2  # header, separator, 2 rows
    assert [float(ln.split("|")[1]) for ln in table[2:]] == [1.0e4, 1.0e5]
    assert [ln.split("|")[6].strip() for ln in table[2:]] == ["ok", "ok"]
    assert (out_dir / "residual.png").read_bytes()[:8] == PNG_MAGIC


def test_study_residual_prints_a_two_row_table(study):
    rc, out, _, _ = study
    assert rc == 0
    lines = [ln for ln in out.splitlines() if ln.strip()]
    data_rows = [ln for ln in lines if ln.split()[0].replace(".", "").replace("e+", "").isdigit()]
    assert len(data_rows) == 2
    assert [float(ln.split()[0]) for ln in data_rows] == [1.0e4, 1.0e5]
    assert [ln.split()[-1] for ln in data_rows] == ["ok", "ok"]
    assert lines[-1].startswith("wrote ")


@pytest.mark.parametrize("bad", ["0", "-1000"])
def test_study_residual_bad_stiffness_is_a_one_line_error(tmp_path, bad):
    path = write_yaml(tmp_path / "s.yaml", p2u())
    out_dir = tmp_path / "out"
    rc, out, err = call(["study", "residual", str(path), "--stiffness", "1e4", bad,
                         "--out", str(out_dir), "--quiet"])  # fmt: skip
    assert_one_line_error(rc, out, err, "--stiffness")
    assert not out_dir.exists()


def test_study_residual_out_on_an_existing_file_is_refused(tmp_path):
    path = write_yaml(tmp_path / "s.yaml", p2u())
    blocker = tmp_path / "taken"
    blocker.write_text("keep me\n")
    rc, out, err = call(["study", "residual", str(path), "--stiffness", "1e4", "--lambda-f", "1",
                         "--duration", "0.1", "--out", str(blocker), "--quiet"])  # fmt: skip
    assert_one_line_error(rc, out, err, "--out")
    assert blocker.read_text() == "keep me\n"


# ------------------------------------------------------------------------------ determinism


def _f_measured(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rec = run_setup(setup_of(p2u({"seed": seed, "sensors.force": {"noise_std": 0.1}}))).record
    return rec.signals["sensor.f_n"], rec.f_n


def test_noisy_sensor_runs_are_reproducible_per_seed():
    a, fa = _f_measured(3)
    b, _ = _f_measured(3)
    c, _ = _f_measured(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    noise = a - fa  # no bias, filter or delay: the measurement is the true force plus noise
    assert abs(noise.mean()) < 5 * 0.1 / np.sqrt(noise.size)
    assert noise.std() == pytest.approx(0.1, rel=0.2)


def test_rerunning_a_setup_with_an_ideal_sensor_is_identical():
    setup = setup_of(p2u({"sensors.force": {}}, duration=0.1))
    a, b = run_setup(setup).record, run_setup(setup).record
    assert np.array_equal(a.f_n, b.f_n)
    assert np.array_equal(a.signals["generator.depth_d"], b.signals["generator.depth_d"])


def test_rerunning_a_setup_with_a_noisy_sensor_is_identical():
    setup = setup_of(p2u({"seed": 3, "sensors.force": {"noise_std": 0.1}}, duration=0.1))
    a, b = run_setup(setup).record, run_setup(setup).record
    assert np.array_equal(a.signals["sensor.f_n"], b.signals["sensor.f_n"])

"""Tests of the ``adcc`` command line: robots, validate, run, and one-line errors on bad input."""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import zipfile

import numpy as np
import pytest

from adcc import __version__
from adcc.cli import build_parser, main
from adcc.metrics import METRIC_NAMES
from adcc.plots import ALL_FIGURES, FIGURES
from adcc.robots import robot_names
from adcc.scenario import build_setup, load_scenario, load_yaml, parse_scenario
from conftest import DELETE, PLANAR2, SHIPPED, short_scenario, write_yaml

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
RUN_DURATION = 0.3  # [s]
CONTROL_RATE = 1000.0  # [Hz], planar2 scenario's rate
#: Files every run writes besides the figures (a contract of the output folder).
DATA_FILES = {"metrics.json", "timeseries.npz", "units.json", "scenario.yaml", "events.json"}
#: Keys of metrics.json that describe the run (besides the metrics).
RUN_KEYS = ("status", "scenario", "adcc_version", "mode", "controller", "model_knowledge",
            "engine", "backend", "dynamics")  # fmt: skip
#: Gains that make the planar2 run blow up within a few control periods.
DIVERGING_GAINS = {"kp": 1.0e9, "kd": 1.0e3}
#: Without actuator limits (with them, the drives' saturation keeps such gains finite), and
#: without the coupling check (it refuses such gains before the run).
NO_LIMITS = {"actuators": {"torque_limit": None}, "controller.coupling_check": "off"}


def call(argv: list[str]) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured (usable from module-scoped fixtures)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


# ------------------------------------------------------------------------------ robots


def test_robots_lists_the_registry(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    listed = [line.split()[0] for line in out.splitlines() if line.strip()]
    assert listed == robot_names()
    assert {"planar2", "planar3", "ur5", "panda"} <= set(listed)
    for line in out.splitlines():
        assert len(line.split(maxsplit=1)) == 2, f"no description on line {line!r}"


def test_parser_requires_a_command():
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args([])
    assert exc.value.code == 2


@pytest.mark.parametrize(
    "argv, named",
    [([], "command"), (["run"], "scenario"), (["runn"], "'runn'"), (["robots", "--x"], "--x"),
     (["sweep", "s.yaml", "--workers"], "--workers"), (["compare", "a.yaml"], "--controllers"),
     (["run", "x.yaml", "--bogus"], "run: unrecognized arguments: --bogus (see 'adcc run -h')")],
)  # fmt: skip
def test_usage_errors_are_one_line(argv, named, capsys):
    """A wrong command line gets one line naming what is wrong (no usage block), exit 2."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("adcc: error: ") and err.count("\n") == 1, err
    assert named in err and "usage:" not in err and "-h'" in err


# ---------------------------------------------------------------------------- validate


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_validate_shipped_scenarios(path, capsys):
    assert main(["validate", str(path)]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    lines = cap.out.splitlines()
    assert len(lines) == 2
    assert str(path) in lines[0] and "ok" in lines[0]
    assert load_yaml(path.read_text())["name"] in lines[0]
    # the coupling check of the planned postures (derivation §8): (S8) and (S3) hold
    nu, ratio = (float(x) for x in re.findall(r"\(?([0-9.]+) \(needs < [12]\)", lines[1]))
    assert lines[1].startswith("coupling") and 0.1 < nu < 2.0 and 0.1 < ratio < 1.0, lines[1]


# --------------------------------------------------------------------------------- run


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """One short planar2 run through the CLI: (exit code, stdout, stderr, out dir, scenario)."""
    root = tmp_path_factory.mktemp("cli_run")
    data = short_scenario(PLANAR2, duration=RUN_DURATION)
    scenario = write_yaml(root / "short.yaml", data)
    out = root / "out"
    rc, stdout, stderr = call(["run", str(scenario), "--out", str(out), "--quiet"])
    return rc, stdout, stderr, out, data


def test_run_exit_code_and_quiet_output(cli_run):
    rc, stdout, stderr, out, _ = cli_run
    assert rc == 0
    assert stderr == "", "--quiet must print nothing on stderr"
    assert f"wrote {out}/" in stdout
    assert "force final error" in stdout


def test_the_summary_line_says_when_the_force_never_settled(tmp_path):
    """A plain PD never brings the force within 5 % of f_nd: 'never settled', not the run's
    length as a settling time; the paper's servo on a longer run settles and says when."""
    for kind, duration, never in (("pd", 0.3, True), ("adaptive_decentralized", 3.0, False)):
        path = write_yaml(tmp_path / f"{kind}.yaml",
                          short_scenario(PLANAR2, {"controller.type": kind}, duration))  # fmt: skip
        out = tmp_path / kind
        rc, stdout, _ = call(["run", str(path), "--out", str(out), "--no-plots", "--quiet"])
        assert rc in (0, 4)
        settling = json.loads((out / "metrics.json").read_text())["force_settling_time"]
        assert (settling > duration - 1e-9) == never
        assert ("never settled within 5 % of f_nd" in stdout) == never
        assert (f"settling {settling:.3g} s" in stdout) == (not never)


def test_figure_lists():
    assert set(FIGURES) <= set(ALL_FIGURES)
    assert set(ALL_FIGURES) - set(FIGURES) == {"adaptive_estimates.png", "generator.png"}


def test_run_writes_exactly_the_contracted_files(cli_run):
    _, _, _, out, _ = cli_run
    # the paper's controller has estimates; known stiffness: no generator figure
    expected = {*DATA_FILES, *FIGURES, "adaptive_estimates.png", "report.html"}
    assert {p.name for p in out.iterdir()} == expected
    # No temporary folder left beside the output folder.
    assert sorted(p.name for p in out.parent.iterdir()) == ["out", "short.yaml"]


def test_run_metrics_json(cli_run):
    _, stdout, _, out, data = cli_run
    metrics = json.loads((out / "metrics.json").read_text())
    for name in METRIC_NAMES:
        value = metrics[name]
        assert isinstance(value, int | float) and not isinstance(value, bool), name
        assert math.isfinite(value), f"{name} = {value}"
    assert metrics["scenario"] == data["name"]
    assert metrics["mode"] == "sampled"
    assert "reason" not in metrics and "stop_time" not in metrics
    assert metrics["wall_time"] > 0
    assert metrics["realtime_factor"] == pytest.approx(RUN_DURATION / metrics["wall_time"])
    assert f"{metrics['force_final_error']:.4g} N" in stdout


def test_run_metrics_json_describes_the_run(cli_run):
    _, _, _, out, data = cli_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["adcc_version"] == __version__
    assert metrics["controller"] == data["controller"]["type"] == "adaptive_decentralized"
    assert metrics["model_knowledge"] == "nothing"
    assert metrics["engine"] == "pinocchio"
    assert metrics["backend"] == "compiled"
    for key in RUN_KEYS:
        assert isinstance(metrics[key], str) and metrics[key], key


def test_run_timeseries_npz(cli_run):
    _, _, _, out, _ = cli_run
    N = round(RUN_DURATION * CONTROL_RATE)
    n, k = 2, 1  # planar2: 2 joints, 1 surface coordinate
    shapes = {
        "t": (N,), "q": (N, n), "qdot": (N, n), "q_d": (N, n), "qdot_d": (N, n),
        "tau": (N, n), "f_n": (N,), "f_nd": (N,), "delta": (N,), "x_c": (N, k),
        "x_cd": (N, k), "contact_force": (N, 3), "position": (N, 3), "depth_d": (N,),
        "adaptive.u": (N, n), "adaptive.beta_hat": (N, n, 3), "adaptive.d_hat": (N, n, 3),
        "adaptive.epsilon": (N, n), "sensor.f_n": (N,),
    }  # fmt: skip
    with np.load(out / "timeseries.npz") as z:
        arrays = {name: z[name] for name in z.files}
    assert set(shapes) <= set(arrays)
    assert not any(name.startswith("generator.") for name in arrays), "known stiffness"
    for name, shape in shapes.items():
        assert arrays[name].shape == shape, name
        assert np.isfinite(arrays[name]).all(), name
    np.testing.assert_allclose(arrays["t"], np.arange(N) / CONTROL_RATE, rtol=0, atol=1e-12)
    # an ideal sensor (the scenario has none configured) measures the true force
    np.testing.assert_array_equal(arrays["sensor.f_n"], arrays["f_n"])


def test_run_timeseries_npz_is_uncompressed(cli_run):
    _, _, _, out, _ = cli_run
    with zipfile.ZipFile(out / "timeseries.npz") as zf:
        infos = zf.infolist()
    assert infos and all(i.compress_type == zipfile.ZIP_STORED for i in infos)


def test_run_units_json_has_a_unit_for_every_array(cli_run):
    _, _, _, out, _ = cli_run
    units = json.loads((out / "units.json").read_text(encoding="utf-8"))
    with np.load(out / "timeseries.npz") as z:
        names = set(z.files)
    assert set(units) == names
    assert all(isinstance(u, str) and u for u in units.values()), units
    expected = {"t": "s", "q": "rad", "qdot": "rad/s", "tau": "N·m", "f_n": "N", "delta": "m",
                "position": "m", "adaptive.u": "N·m", "adaptive.epsilon": "N·m·rad",
                "sensor.f_n": "N"}  # fmt: skip
    assert {k: units[k] for k in expected} == expected


def test_run_metrics_match_the_written_series(cli_run):
    _, _, _, out, _ = cli_run
    metrics = json.loads((out / "metrics.json").read_text())
    with np.load(out / "timeseries.npz") as z:
        ef = z["f_n"] - z["f_nd"]
        tau = z["tau"]
    assert metrics["force_rms_error"] == pytest.approx(np.sqrt(np.mean(ef**2)), rel=1e-12)
    assert metrics["force_max_error"] == pytest.approx(np.max(np.abs(ef)), rel=1e-12)
    assert metrics["max_torque"] == pytest.approx(np.max(np.abs(tau)), rel=1e-12)


def _without_gains(scn) -> dict:
    dumped = scn.model_dump(mode="json")
    dumped["controller"].pop("gains")
    return dumped


def test_run_scenario_yaml_reproduces_the_input(cli_run):
    _, _, _, out, data = cli_run
    written = parse_scenario(load_yaml((out / "scenario.yaml").read_text()))
    # The input, plus the gains the controller used (the input names none).
    assert data["controller"].get("gains") is None
    assert _without_gains(written) == _without_gains(parse_scenario(data))
    used = build_setup(parse_scenario(data)).gains
    assert written.controller.gains.model_dump(exclude_none=True) == used


def test_run_scenario_yaml_reruns_to_the_same_result(cli_run, tmp_path):
    _, _, _, out, _ = cli_run
    again = tmp_path / "again"
    rc, _, stderr = call(["run", str(out / "scenario.yaml"), "--out", str(again), "--quiet",
                          "--no-plots"])  # fmt: skip
    assert rc == 0, stderr
    # the gains read back are the gains used: written again, the scenario is unchanged
    assert load_scenario(again / "scenario.yaml") == load_scenario(out / "scenario.yaml")
    first = json.loads((out / "metrics.json").read_text())
    second = json.loads((again / "metrics.json").read_text())
    assert second["force_final_error"] == first["force_final_error"]
    with np.load(out / "timeseries.npz") as a, np.load(again / "timeseries.npz") as b:
        assert a.files == b.files
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_run_figures_are_png(cli_run):
    _, _, _, out, _ = cli_run
    for name in (*FIGURES, "adaptive_estimates.png"):
        blob = (out / name).read_bytes()
        assert blob[:8] == PNG_MAGIC, name
        assert len(blob) > 1000, name


def test_run_no_plots_and_default_out(make_scenario, tmp_path, monkeypatch):
    scenario = make_scenario(duration=0.05)
    monkeypatch.chdir(tmp_path)
    rc, _, stderr = call(["run", str(scenario), "--no-plots", "--quiet"])
    assert rc == 0, stderr
    out = tmp_path / "runs" / short_scenario()["name"]
    assert {p.name for p in out.iterdir()} == DATA_FILES


def test_run_progress_in_a_log_only_when_asked(make_scenario, tmp_path, monkeypatch):
    """stderr is not a terminal here: no progress, unless ADCC_PROGRESS=log; --quiet wins."""
    scenario = make_scenario(duration=0.05)
    rc, _, stderr = call(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-plots"])
    assert rc == 0 and "%" not in stderr
    monkeypatch.setenv("ADCC_PROGRESS", "log")
    rc, _, stderr = call(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-plots"])
    assert rc == 0 and "100%" in stderr
    rc, _, stderr = call(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-plots",
                          "--quiet"])  # fmt: skip
    assert rc == 0 and "%" not in stderr
    monkeypatch.setenv("ADCC_PROGRESS", "sometimes")
    rc, _, stderr = call(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-plots"])
    assert rc == 2 and stderr.startswith("adcc: error: ADCC_PROGRESS: got 'sometimes'")


def test_progress_in_a_log_is_throttled_in_time_but_ends_at_100(capsys, monkeypatch):
    """A short run in a log writes its last line only; with no time limit a line per 10 %."""
    from adcc.cli import _Progress
    from adcc.progress import Progress

    monkeypatch.setenv("ADCC_PROGRESS", "log")
    fractions = [k / 200 for k in range(201)]
    quick = _Progress("adcc run x", True)
    for f in fractions:
        quick(f)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("adcc run x: 100%")
    monkeypatch.setattr(Progress, "LOG_EVERY", 0.0)
    every = _Progress("adcc run x", True)
    for f in fractions:
        every(f)
    lines = capsys.readouterr().err.splitlines()
    assert [int(x.split(":")[1].split("%")[0]) for x in lines] == list(range(0, 101, 10))


# ------------------------------------------------------------------------- bad input

# (edits of the short planar2 scenario, substrings the one-line message must contain)
BAD_EDITS = {
    "unknown-top-level-key": ({"colour": "mauve"}, ["colour", "'mauve'"]),
    "unknown-nested-key-simulation": ({"simulation.colour": "mauve"}, ["simulation.colour"]),
    "unknown-nested-key-gains": ({"controller.gains.kq": 7.5}, ["controller.gains.kq", "7.5"]),
    "unknown-nested-key-surface": ({"surface.colour": "mauve"}, ["colour"]),
    "negative-stiffness": ({"surface.stiffness": -5.0}, ["surface.stiffness", "-5.0"]),
    "unknown-robot": ({"robot.model": "r2d2"}, ["robot.model", "'r2d2'"]),
    "unknown-force-profile": ({"task.force": {"profile": "zigzag"}},
                              ["task.force.profile", "'zigzag'"]),
    "missing-duration": ({"task.duration": DELETE}, ["task.duration"]),
    "physics-dt-not-divisor": ({"simulation.control_rate": 1000, "simulation.physics_dt": 0.0003},
                               ["simulation.physics_dt", "0.0003"]),
    "two-number-path-for-planar2": ({"task.path": {"profile": "hold", "at": [0.0, 0.0]}},
                                    ["task.path", "[0.0, 0.0]"]),
    "unreachable-target": ({"surface.point": [5.0, 0.0, -5.0]}, ["t = "]),
    "wrong-initial-q-length": ({"robot.initial_q": [0.1]}, ["robot.initial_q", "[0.1]"]),
    "bad-mode": ({"simulation.mode": "hybrid"}, ["simulation.mode", "'hybrid'"]),
    "unknown-controller-type": ({"controller.type": "mpc"}, ["controller.type", "'mpc'", "pd"]),
    "pd-has-no-gamma": ({"controller": {"type": "pd", "gains": {"gamma": 0.1}}},
                        ["controller.gains.gamma", "0.1", "pd"]),
    "pd-nonpositive-kp": ({"controller": {"type": "pd", "gains": {"kp": 0.0}}},
                          ["controller.gains.kp"]),
}  # fmt: skip

# Bad inputs that were once mishandled (the third entry says how); regressions now.
FIXED_BUG_EDITS = {
    "unknown-nested-key-surface-named": (
        {"surface.colour": "mauve"},
        ["surface.colour", "'mauve'"],
        "make_surface reports field 'surface.plane' with the list of parameter names, not "
        "'surface.colour' with its value 'mauve'",
    ),
    "infinite-stiffness-field-name": (
        {"surface.stiffness": math.inf},
        ["surface.stiffness", "inf"],
        "an infinite surface.stiffness passes pydantic and ContactModel reports it as "
        "'contact.stiffness', which is not a scenario field",
    ),
    "gains-kp-wrong-length": (
        {"controller.gains.kp": [1.0, 2.0, 3.0]},
        ["controller.gains.kp", "[1.0, 2.0, 3.0]"],
        "AdaptiveGains takes n from kp, so a 3-element kp for planar2 is reported as "
        "'controller.gains.kd: got array([...]), expected ... list of 3 numbers'",
    ),
    "duration-shorter-than-control-period": (
        {"task.duration": 0.0004, "task.path": {"profile": "hold", "at": [0.0]}},
        ["task.duration", "0.0004"],
        "N = round(duration * control_rate) = 0 samples: compute_metrics raises a bare "
        "ValueError (np.max of an empty array) instead of a ConfigError",
    ),
}


def _bad_params():
    params = [pytest.param(e, s, id=i) for i, (e, s) in BAD_EDITS.items()]
    for i, (e, s, _fixed_bug) in FIXED_BUG_EDITS.items():
        params.append(pytest.param(e, s, id=i))
    return params


def assert_one_line_error(rc: int, stdout: str, stderr: str, needles: list[str]) -> None:
    assert rc == 2
    assert stdout == ""
    assert "Traceback" not in stderr
    assert stderr.startswith("adcc: error:")
    assert stderr.endswith("\n") and stderr.count("\n") == 1, repr(stderr)
    for needle in needles:
        assert needle in stderr, f"{needle!r} not in {stderr!r}"


def _call_catching(argv: list[str]) -> tuple[int, str, str]:
    """Like :func:`call`, but an escaping exception becomes a failed-looking result."""
    try:
        return call(argv)
    except Exception as exc:  # a traceback would reach the user
        return -1, "", f"Traceback: {type(exc).__name__}: {exc}\n"


@pytest.mark.parametrize(("edits", "needles"), _bad_params())
def test_run_bad_scenario(edits, needles, make_scenario, tmp_path):
    scenario = make_scenario(edits=edits)
    out = tmp_path / "parent" / "out"
    rc, stdout, stderr = _call_catching(["run", str(scenario), "--out", str(out), "--quiet"])
    assert_one_line_error(rc, stdout, stderr, needles)
    assert not out.exists()
    assert not out.parent.exists()


@pytest.mark.parametrize(
    ("edits", "needles"),
    [
        pytest.param({"colour": "mauve"}, ["colour", "'mauve'"], id="unknown-key"),
        pytest.param({"surface.stiffness": -5.0}, ["surface.stiffness", "-5.0"], id="stiffness"),
        pytest.param({"task.duration": DELETE}, ["task.duration"], id="missing-duration"),
        pytest.param({"surface.point": [5.0, 0.0, -5.0]}, ["t = "], id="unreachable"),
    ],
)
def test_validate_bad_scenario(edits, needles, make_scenario):
    rc, stdout, stderr = _call_catching(["validate", str(make_scenario(edits=edits))])
    assert_one_line_error(rc, stdout, stderr, needles)


@pytest.mark.parametrize("command", ["run", "validate"])
def test_missing_file(command, tmp_path):
    missing = tmp_path / "nope.yaml"
    out = tmp_path / "out"
    argv = [command, str(missing)] + (["--out", str(out), "--quiet"] if command == "run" else [])
    rc, stdout, stderr = _call_catching(argv)
    assert_one_line_error(rc, stdout, stderr, [str(missing)])
    assert not out.exists()


@pytest.mark.parametrize(
    "text",
    [
        pytest.param("name: [unclosed\n  robot: : :\n", id="broken-yaml"),
        pytest.param("- just\n- a list\n", id="list-not-mapping"),
        pytest.param("", id="empty-file"),
    ],
)
@pytest.mark.parametrize("command", ["run", "validate"])
def test_not_a_scenario_file(command, text, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    argv = [command, str(path)] + (["--out", str(out), "--quiet"] if command == "run" else [])
    rc, stdout, stderr = _call_catching(argv)
    assert_one_line_error(rc, stdout, stderr, ["scenario"])
    assert not out.exists()


def test_broken_yaml_message_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: [unclosed\n  robot: : :\n")
    rc, stdout, stderr = _call_catching(["validate", str(path)])
    assert_one_line_error(rc, stdout, stderr, [str(path), "YAML"])


def test_run_out_is_an_existing_file(make_scenario, tmp_path):
    scenario = make_scenario(duration=0.01)
    out = tmp_path / "taken"
    out.write_text("keep me")
    rc, stdout, stderr = _call_catching(
        ["run", str(scenario), "--out", str(out), "--quiet", "--no-plots"]
    )
    assert out.read_text() == "keep me"
    assert_one_line_error(rc, stdout, stderr, [str(out)])


# Regressions found in review: input that used to end in a traceback.
@pytest.mark.parametrize(
    ("edits", "needles"),
    [
        ({"task.path": {"profile": "line", "start": [0.0], "end": [0.1], "duration": 1.0}},
         ["task.path.duration"]),
        ({"controller.gains.rough_inertia": [1.0, 2.0, 3.0]}, ["controller.gains.rough_inertia"]),
        ({"controller.gains.rated_torque": [1.0, 2.0, 3.0]}, ["controller.gains.rated_torque"]),
    ],
)  # fmt: skip
def test_review_regressions_are_one_line_errors(make_scenario, tmp_path, edits, needles):
    scenario = make_scenario(edits=edits, duration=0.05)
    for argv in (["validate", str(scenario)], ["run", str(scenario), "--out",
                                                 str(tmp_path / "o"), "--quiet"]):  # fmt: skip
        rc, stdout, stderr = _call_catching(argv)
        assert_one_line_error(rc, stdout, stderr, needles)
    assert not (tmp_path / "o").exists()


def test_out_below_a_file_is_refused_before_simulating(make_scenario, tmp_path):
    scenario = make_scenario(duration=0.05)
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    rc, stdout, stderr = _call_catching(["run", str(scenario), "--out", str(blocker / "sub"),
                                         "--quiet"])  # fmt: skip
    assert_one_line_error(rc, stdout, stderr, ["--out"])
    assert blocker.read_text() == "x"


def test_no_plots_after_plots_leaves_no_stale_figures(make_scenario, tmp_path):
    scenario = make_scenario(duration=0.05)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--quiet"]) == 0
    assert (out / "force.png").exists()
    assert main(["run", str(scenario), "--out", str(out), "--quiet", "--no-plots"]) == 0
    assert not list(out.glob("*.png"))
    assert (out / "metrics.json").exists()


# ------------------------------------------------------------------- other controllers


@pytest.fixture(scope="module")
def pd_run(tmp_path_factory):
    """A short planar2 run of the plain joint PD: (exit code, stdout, stderr, out dir)."""
    root = tmp_path_factory.mktemp("pd_run")
    data = short_scenario(PLANAR2, {"controller": {"type": "pd"}}, duration=RUN_DURATION)
    out = root / "out"
    rc, stdout, stderr = call(["run", str(write_yaml(root / "pd.yaml", data)), "--out",
                               str(out), "--quiet"])  # fmt: skip
    return rc, stdout, stderr, out


def test_pd_run_writes_no_adaptive_estimates(pd_run):
    """A PD without gravity compensation presses far harder than wanted: the run is written,
    with a warning about the peak and one line saying why it is implausible (exit code 4)."""
    rc, stdout, stderr, out = pd_run
    assert rc == 4, stderr
    lines = stderr.splitlines()
    assert len(lines) == 2 and "peaked" in lines[0], stderr
    assert lines[1].startswith("adcc: implausible: planar2-line-known-stiffness: the force ends")
    assert "force final error" in stdout
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *FIGURES, "report.html"}
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC, name


def test_pd_run_outputs(pd_run):
    _, _, _, out = pd_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "implausible"
    assert len(metrics["implausible_reasons"]) == 1
    assert metrics["force_final_error"] > 3.0  # more than the wanted force (3.1 N) at the end
    assert metrics["controller"] == "pd"
    for name in METRIC_NAMES:
        assert math.isfinite(metrics[name]), name
    with np.load(out / "timeseries.npz") as z:
        names = set(z.files)
        assert z["t"].shape == (round(RUN_DURATION * CONTROL_RATE),)
    assert not any(name.startswith("adaptive.") for name in names)
    assert set(json.loads((out / "units.json").read_text(encoding="utf-8"))) == names
    written = load_scenario(out / "scenario.yaml")
    assert written.controller.type == "pd"
    assert set(written.controller.gains.model_dump(exclude_none=True)) == {
        "rough_inertia", "rated_torque", "kp", "kd"}  # fmt: skip


def test_switching_controller_removes_the_stale_estimates_figure(make_scenario, tmp_path):
    out = tmp_path / "out"
    adaptive = make_scenario(duration=0.05, filename="adaptive.yaml")
    assert main(["run", str(adaptive), "--out", str(out), "--quiet"]) == 0
    assert (out / "adaptive_estimates.png").exists()
    pd = make_scenario(edits={"controller.type": "pd"}, duration=0.05, filename="pd.yaml")
    assert main(["run", str(pd), "--out", str(out), "--quiet"]) in (0, 4)  # 4: implausible
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *FIGURES, "report.html"}


@pytest.mark.parametrize("base", ["planar2-line-unknown-stiffness"])
def test_unknown_stiffness_run_writes_the_generator_outputs(base, make_scenario, tmp_path):
    out = tmp_path / "out"
    rc, _, stderr = call(["run", str(make_scenario(base, duration=0.1)), "--out", str(out),
                          "--quiet"])  # fmt: skip
    assert rc == 0, stderr
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *ALL_FIGURES, "report.html"}
    with np.load(out / "timeseries.npz") as z:
        arrays = {name: z[name] for name in z.files}
    N = arrays["t"].size
    for name in ("generator.depth_d", "generator.stiffness_estimate", "sensor.f_n"):
        assert arrays[name].shape == (N,), name
        assert np.isfinite(arrays[name]).all(), name
    units = json.loads((out / "units.json").read_text(encoding="utf-8"))
    assert set(units) == set(arrays)
    assert units["generator.depth_d"] == "m"
    assert units["generator.stiffness_estimate"] == "N/m"


# ---------------------------------------------------------------------------- divergence


@pytest.fixture(scope="module")
def diverged_run(tmp_path_factory):
    """A planar2 run with absurd gains: (exit code, stdout, stderr, out dir, duration)."""
    root = tmp_path_factory.mktemp("diverged_run")
    duration = 0.1
    data = short_scenario(PLANAR2, {"controller.gains": DIVERGING_GAINS, **NO_LIMITS},
                          duration=duration)  # fmt: skip
    out = root / "out"
    rc, stdout, stderr = call(["run", str(write_yaml(root / "div.yaml", data)), "--out",
                               str(out), "--quiet"])  # fmt: skip
    return rc, stdout, stderr, out, duration


def test_diverged_run_exit_code_and_one_line(diverged_run):
    rc, stdout, stderr, out, _ = diverged_run
    assert rc == 3
    assert "Traceback" not in stderr
    assert stderr.startswith("adcc: diverged:")
    assert stderr.endswith("\n") and stderr.count("\n") == 1, repr(stderr)
    assert str(out) in stderr
    assert f"wrote {out}/" in stdout
    assert "force final error" not in stdout


def test_diverged_run_metrics_json(diverged_run):
    _, _, stderr, out, duration = diverged_run
    assert {p.name for p in out.iterdir()} >= DATA_FILES
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "diverged"
    assert isinstance(metrics["reason"], str) and metrics["reason"]
    assert metrics["reason"] in stderr
    stop = metrics["stop_time"]
    assert isinstance(stop, float) and 0.0 < stop < duration
    assert f"t = {stop:.4f} s" in stderr
    for name in METRIC_NAMES:
        assert name in metrics, name


def test_diverged_run_timeseries_ends_at_the_stop(diverged_run):
    _, _, _, out, duration = diverged_run
    stop = json.loads((out / "metrics.json").read_text())["stop_time"]
    with np.load(out / "timeseries.npz") as z:
        arrays = {name: z[name] for name in z.files}
    t = arrays["t"]
    N = t.size
    assert 0 < N < round(duration * CONTROL_RATE)
    # the last recorded instant is the last control instant before the stop
    assert t[-1] < stop <= t[-1] + 1.0 / CONTROL_RATE + 1e-12
    np.testing.assert_allclose(t, np.arange(N) / CONTROL_RATE, rtol=0, atol=1e-12)
    for name, arr in arrays.items():
        assert arr.shape[0] == N, name
        assert np.isfinite(arr).all(), f"{name}: the series must stop before the blow-up"
    assert set(json.loads((out / "units.json").read_text(encoding="utf-8"))) == set(arrays)


def test_diverged_run_without_quiet_ends_with_the_one_line(make_scenario, tmp_path):
    scenario = make_scenario(edits={"controller.gains": DIVERGING_GAINS, **NO_LIMITS},
                             duration=0.1)  # fmt: skip
    rc, _, stderr = call(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-plots"])
    assert rc == 3
    assert "Traceback" not in stderr
    lines = stderr.splitlines()
    assert lines[-1].startswith("adcc: diverged:")
    assert sum(line.startswith("adcc: diverged:") for line in lines) == 1


def test_a_hard_first_contact_is_reported(make_scenario):
    """A fast approach (0.5 m/s mean) hits the surface harder than 1.25 f_max + 1 N: the run
    still ends normally, and a warning line says when the force peaked and how high."""
    path = make_scenario(edits={"task.approach": {"height": 0.02, "speed": 0.5},
                                "task.force": {"profile": "ramp", "start": 0.0, "end": 10.0,
                                               "duration": 0.5}}, duration=1.0)  # fmt: skip
    rc, _, stderr = call(["run", str(path), "--out", str(path.parent / "out"), "--quiet",
                               "--no-plots"])  # fmt: skip
    assert rc == 0, stderr
    lines = [ln for ln in stderr.splitlines() if "peaked" in ln]
    assert len(lines) == 1 and "above 1.25 × the largest wanted force (10 N)" in lines[0]
    peak = float(lines[0].split("peaked at ")[1].split(" N")[0])
    metrics = json.loads((path.parent / "out" / "metrics.json").read_text())
    assert peak == pytest.approx(metrics["force_peak"], rel=1e-3) and peak > 13.5

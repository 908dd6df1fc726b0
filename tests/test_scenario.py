"""Tests of adcc.scenario and adcc.run: strict parsing, defaults, gains, determinism, output."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from pydantic import BaseModel

import adcc.plots
from adcc.controllers import AdaptiveDecentralizedController, PDController, default_gains
from adcc.exceptions import ConfigError, PlanningError
from adcc.run import run_scenario, run_setup, write_results
from adcc.scenario import (
    Scenario,
    build_setup,
    load_scenario,
    load_yaml,
    parse_scenario,
    scenario_model,
    validate_file,
)
from conftest import (
    DELETE,
    PLANAR2,
    SHIPPED,
    apply_edits,
    load_shipped,
    short_scenario,
    write_yaml,
)

GAIN_FIELDS = (
    "kp", "kd", "gamma", "gain_beta", "gain_d", "epsilon_decay", "epsilon0", "beta0", "d0",
    "sigma", "upper_beta", "upper_d", "gain_limit", "integral_rate", "integral_limit",
)  # fmt: skip
OUTPUT_FILES = ["events.json", "metrics.json", "scenario.yaml", "timeseries.npz", "units.json"]


def minimal_scenario(**edits) -> dict:
    """Only the required sections; a short hold task on the planar2 line."""
    shipped = load_shipped(PLANAR2)
    data = {
        "name": "minimal",
        "robot": {"model": "planar2"},
        "surface": shipped["surface"],
        "task": {
            "duration": 0.05,
            "force": {"profile": "constant", "value": 5.0},
            "path": {"profile": "hold", "at": [0.0]},
        },
    }
    return apply_edits(data, edits)


def gains_of(data: dict):
    """The AdaptiveGains object the adaptive controller was built from."""
    return build_setup(parse_scenario(data)).controller.gains


def without_gains(scn: Scenario) -> dict:
    """The scenario as a plain mapping, without ``controller.gains`` (filled in when written)."""
    data = scn.model_dump(mode="json")
    data["controller"].pop("gains")
    return data


def assert_gains_equal(a, b, skip=()) -> None:
    for name in GAIN_FIELDS:
        if name not in skip:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# --------------------------------------------------------------------------- strictness

STRICT_PATHS = [
    "colour",
    "robot.colour",
    "task.colour",
    "controller.colour",
    "controller.gains.colour",
    "plant.colour",
    "plant.disturbance.colour",
    "simulation.colour",
]


@pytest.mark.parametrize("path", STRICT_PATHS)
def test_parse_rejects_unknown_key(path):
    data = apply_edits(load_shipped(PLANAR2), {path: "mauve"})
    with pytest.raises(ConfigError) as exc:
        parse_scenario(data)
    assert exc.value.field == path
    assert exc.value.value == "mauve"
    assert path in str(exc.value) and "'mauve'" in str(exc.value)


def _models(ann, seen: set) -> set:
    """All pydantic model classes reachable from ``ann`` through field annotations (the
    members of unions too: every registered part's spec)."""
    import typing

    if isinstance(ann, type) and issubclass(ann, BaseModel):
        if ann in seen:
            return seen
        seen.add(ann)
        for info in ann.model_fields.values():
            _models(info.annotation, seen)
        return seen
    for arg in typing.get_args(ann):
        _models(arg, seen)
    return seen


def test_every_model_forbids_extra_keys_and_is_strict():
    models = _models(scenario_model(), set())
    names = {m.__name__ for m in models}
    assert {"Scenario", "RobotSpec", "TaskSpec", "AdaptiveGainsSpec", "PlaneSpec",
            "RampForceSpec", "LinePathSpec", "ForcePositionSpec"} <= {n.split("_")[0]
                                                                    for n in names}  # fmt: skip
    for model in models:
        assert model.model_config.get("extra") == "forbid", model.__name__
        assert model.model_config.get("strict") is True, model.__name__


@pytest.mark.parametrize("path", ["surface.colour", "task.force.colour", "task.path.colour"])
def test_unknown_part_parameter_is_refused_before_a_build(path, tmp_path):
    """A shape's or a profile's unknown parameter is refused by its own spec, naming it."""
    data = short_scenario(PLANAR2, {path: "mauve"}, duration=0.05)
    with pytest.raises(ConfigError) as exc:
        parse_scenario(data)
    assert exc.value.field == path and exc.value.value == "mauve"
    assert "no such field" in str(exc.value)
    with pytest.raises(ConfigError, match="colour"):
        validate_file(write_yaml(tmp_path / "s.yaml", data))


def test_missing_field_hint_names_a_near_extra_key_not_a_valid_sibling():
    """surface.stifness (an extra key) is named as a likely typo of the missing stiffness;
    surface.stiffness_patch, a field of its own, is not."""
    surface = {k: v for k, v in load_shipped(PLANAR2)["surface"].items() if k != "stiffness"}
    typo = minimal_scenario()
    typo["surface"] = surface | {"stifness": 1.0e4}
    with pytest.raises(ConfigError) as exc:
        parse_scenario(typo)
    assert exc.value.field == "surface.stiffness" and "surface.stifness is set" in str(exc.value)
    patch = minimal_scenario()
    patch["surface"] = surface | {"stiffness_patch": {"center": [0.0], "radius": 0.01,
                                                      "stiffness": 1.0e3}}  # fmt: skip
    with pytest.raises(ConfigError) as exc:
        parse_scenario(patch)
    assert exc.value.field == "surface.stiffness" and "a typo" not in str(exc.value)


def test_surface_spec_keeps_shape_parameters():
    from adcc.surfaces import SURFACES

    spec = SURFACES.spec("sphere").model_validate(
        {"shape": "sphere", "stiffness": 1.0, "radius": 0.2, "center": [0.0, 0.0, 0.0]}
    )
    assert spec.model_dump()["radius"] == 0.2
    assert spec.build().radius == 0.2


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_parse_and_round_trip(path):
    scn = load_scenario(path)
    assert scn == parse_scenario(load_yaml(path.read_text()))
    # What write_results writes as scenario.yaml must give back the same scenario.
    dumped = yaml.safe_dump(scn.model_dump(mode="json", by_alias=True), sort_keys=False)
    assert parse_scenario(load_yaml(dumped)) == scn


def test_scenario_is_frozen():
    scn = parse_scenario(minimal_scenario())
    with pytest.raises(ValueError):
        scn.seed = 3


# ----------------------------------------------------------------------------- defaults


def test_defaults_of_a_minimal_scenario():
    scn = parse_scenario(minimal_scenario())
    assert scn.seed == 0
    assert scn.simulation.mode == "sampled"
    assert scn.simulation.control_rate == 1000.0
    assert scn.simulation.physics_dt is None
    assert scn.simulation.integrator == "rk4"
    assert scn.controller.law == "auto"
    assert scn.controller.type == "adaptive_decentralized"
    assert scn.robot.payload == 0.0


def test_auto_law_in_sampled_mode_is_the_sampled_law():
    g = gains_of(minimal_scenario())
    assert np.isfinite(g.gain_limit).all() and (g.gain_limit > 0).all()
    assert (g.sigma > 0).all()
    assert np.isfinite(g.upper_beta).all() and np.isfinite(g.upper_d).all()
    assert_gains_equal(g, gains_of(minimal_scenario(**{"controller.law": "sampled"})))


def test_auto_law_in_continuous_mode_is_the_paper_law():
    g = gains_of(minimal_scenario(**{"simulation.mode": "continuous"}))
    np.testing.assert_array_equal(g.sigma, 0.0)
    assert np.isposinf(g.gain_limit).all()
    assert np.isposinf(g.upper_beta).all() and np.isposinf(g.upper_d).all()
    explicit = {"simulation.mode": "continuous", "controller.law": "paper"}
    assert_gains_equal(g, gains_of(minimal_scenario(**explicit)))


def test_explicit_law_overrides_the_mode():
    g = gains_of(minimal_scenario(**{"controller.law": "paper"}))  # sampled mode
    assert np.isposinf(g.gain_limit).all()
    np.testing.assert_array_equal(g.sigma, 0.0)
    g = gains_of(minimal_scenario(**{"simulation.mode": "continuous", "controller.law": "sampled"}))
    assert np.isfinite(g.gain_limit).all()


def test_default_gains_follow_the_control_rate():
    g1 = gains_of(minimal_scenario())
    g2 = gains_of(minimal_scenario(**{"simulation.control_rate": 500.0}))
    # PD bandwidth ∝ 1/T: halving the rate quarters K_P and halves K_D.
    np.testing.assert_allclose(g2.kp, g1.kp / 4.0, rtol=1e-12)
    np.testing.assert_allclose(g2.kd, g1.kd / 2.0, rtol=1e-12)


# -------------------------------------------------------------------------------- gains


def test_gain_override_scalar_replaces_only_that_gain():
    base = gains_of(minimal_scenario())
    g = gains_of(minimal_scenario(**{"controller.gains.kp": 1234.5}))
    np.testing.assert_array_equal(g.kp, [1234.5, 1234.5])
    assert_gains_equal(g, base, skip=("kp",))


def test_gain_override_list_and_several_gains():
    base = gains_of(minimal_scenario())
    edits = {"controller.gains": {"kp": [100.0, 200.0], "gamma": 0.02, "sigma": 0.5}}
    g = gains_of(minimal_scenario(**edits))
    np.testing.assert_array_equal(g.kp, [100.0, 200.0])
    assert g.gamma == 0.02
    np.testing.assert_array_equal(g.sigma, [0.5, 0.5])
    assert_gains_equal(g, base, skip=("kp", "gamma", "sigma"))


def test_rough_inertia_and_rated_torque_feed_the_default_rules():
    edits = {
        "controller.gains": {"rough_inertia": [2.0, 0.5], "rated_torque": [40.0, 8.0]},
        "controller.start": "zero",
    }  # (the bumpless start only sets initial states)
    g = gains_of(minimal_scenario(**edits))
    expected = default_gains([2.0, 0.5], [40.0, 8.0], 1.0e-3, law="sampled")
    assert_gains_equal(g, expected)
    np.testing.assert_array_equal(g.upper_beta, [[40.0] * 3, [8.0] * 3])


def test_bad_gain_override_is_a_config_error():
    with pytest.raises(ConfigError) as exc:
        gains_of(minimal_scenario(**{"controller.gains.kp": -1.0}))
    assert exc.value.field == "controller.gains.kp"


def test_gain_override_of_wrong_length_names_the_gain():
    with pytest.raises(ConfigError) as exc:
        gains_of(minimal_scenario(**{"controller.gains.kp": [1.0, 2.0, 3.0]}))
    assert exc.value.field == "controller.gains.kp"


# ------------------------------------------------------------------- seed, determinism


def test_same_scenario_twice_is_bit_identical(make_scenario):
    path = make_scenario(duration=0.1)
    a, b = run_scenario(path), run_scenario(path)
    arrays_a, arrays_b = a.record.arrays(), b.record.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for name in arrays_a:
        np.testing.assert_array_equal(arrays_a[name], arrays_b[name], err_msg=name)
    for name, value in a.metrics.items():
        if name not in ("wall_time", "realtime_factor"):
            assert value == b.metrics[name], name


def test_seed_seeds_the_run_generator():
    draw = [build_setup(parse_scenario(minimal_scenario(seed=s))).rng.random(4) for s in (1, 1, 2)]
    np.testing.assert_array_equal(draw[0], draw[1])
    assert not np.array_equal(draw[0], draw[2])


# ------------------------------------------------------------------------ write_results


@pytest.fixture(scope="module")
def tiny_result():
    return run_setup(build_setup(parse_scenario(short_scenario(PLANAR2, duration=0.03))))


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _boom(result, folder):
    raise RuntimeError("plotting failed")


def _half_then_boom(result, folder):
    (folder / adcc.plots.FIGURES[0]).write_bytes(b"half a figure")
    raise RuntimeError("plotting failed after one figure")


@pytest.mark.parametrize("plot", [_boom, _half_then_boom])
def test_write_results_failure_leaves_no_out_dir(plot, tiny_result, tmp_path, monkeypatch):
    monkeypatch.setattr(adcc.plots, "plot_run", plot)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="plotting failed"):
        write_results(tiny_result, out)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [], "temporary folder left beside the output"


@pytest.mark.parametrize("plot", [_boom, _half_then_boom])
def test_write_results_failure_leaves_existing_out_unchanged(
    plot, tiny_result, tmp_path, monkeypatch
):
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text('{"old": true}\n')
    (out / "notes.txt").write_text("keep me")
    before = _snapshot(out)
    monkeypatch.setattr(adcc.plots, "plot_run", plot)
    with pytest.raises(RuntimeError):
        write_results(tiny_result, out)
    assert _snapshot(out) == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_write_results_without_plots(tiny_result, tmp_path):
    out = tmp_path / "a" / "b"
    written = write_results(tiny_result, out, plots=False)
    assert sorted(p.name for p in written) == OUTPUT_FILES
    assert all(p.parent == out and p.is_file() for p in written)
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["b"]
    scn = parse_scenario(load_yaml((out / "scenario.yaml").read_text()))
    # The input scenario, with the gains the controller actually used filled in.
    assert without_gains(scn) == without_gains(tiny_result.setup.scenario)
    assert scn.controller.gains.model_dump(exclude_none=True) == tiny_result.setup.gains


def test_written_scenario_keeps_infinite_gain_overrides(tmp_path):
    data = short_scenario(PLANAR2, {"controller.gains.upper_beta": math.inf}, duration=0.02)
    result = run_setup(build_setup(parse_scenario(data)))
    assert np.isposinf(result.setup.gains["upper_beta"]).all()
    write_results(result, tmp_path / "out", plots=False)
    written = parse_scenario(load_yaml((tmp_path / "out" / "scenario.yaml").read_text()))
    assert without_gains(written) == without_gains(result.setup.scenario)
    assert np.isposinf(written.controller.gains.upper_beta).all()
    assert build_setup(written).gains == result.setup.gains


# (base scenario, edits): the written scenario.yaml must rebuild the same gains and run
ROUND_TRIPS = {
    "adaptive-defaults": (PLANAR2, {}),
    "adaptive-overrides": (PLANAR2, {"controller.gains": {"kp": [3000.0, 400.0], "gamma": 0.02,
                                                          "rough_inertia": [2.5, 0.3]}}),
    "adaptive-paper-law": (PLANAR2, {"controller.law": "paper"}),
    "pd": (PLANAR2, {"controller": {"type": "pd"}}),
    "pd-overrides": (PLANAR2, {"controller": {"type": "pd", "gains": {"kd": 150.0}}}),
    "unknown-stiffness": ("planar2-line-unknown-stiffness", {}),
}  # fmt: skip


@pytest.mark.parametrize(("base", "edits"), ROUND_TRIPS.values(), ids=ROUND_TRIPS.keys())
def test_written_scenario_reads_back_to_the_same_gains_and_run(base, edits, tmp_path):
    data = short_scenario(base, edits, duration=0.05)
    result = run_setup(build_setup(parse_scenario(data)))
    write_results(result, tmp_path / "out", plots=False)
    scn = load_scenario(tmp_path / "out" / "scenario.yaml")
    setup = build_setup(scn)
    assert setup.gains == result.setup.gains
    again = run_setup(setup)
    assert again.metrics["force_final_error"] == result.metrics["force_final_error"]
    np.testing.assert_array_equal(again.record.tau, result.record.tau)
    # Written a second time, the gains block is a fixed point.
    write_results(again, tmp_path / "again", plots=False)
    assert load_scenario(tmp_path / "again" / "scenario.yaml") == scn


# ----------------------------------------------------------------------- controller type


def test_controller_type_picks_the_controller_from_the_registry():
    adaptive = build_setup(parse_scenario(minimal_scenario()))
    pd = build_setup(parse_scenario(minimal_scenario(**{"controller.type": "pd"})))
    assert isinstance(adaptive.controller, AdaptiveDecentralizedController)
    assert isinstance(pd.controller, PDController)
    assert pd.controller.name == "pd"
    # Same default design rule for K_P and K_D; the PD uses (and records) nothing else.
    assert set(pd.gains) == {"rough_inertia", "rated_torque", "kp", "kd"}
    for key in pd.gains:
        assert pd.gains[key] == adaptive.gains[key], key
    np.testing.assert_array_equal(pd.controller.kp, adaptive.controller.gains.kp)
    np.testing.assert_array_equal(pd.controller.kd, adaptive.controller.gains.kd)


def test_pd_gain_override():
    edits = {"controller.type": "pd", "controller.gains.kp": [10.0, 20.0]}
    pd = build_setup(parse_scenario(minimal_scenario(**edits)))
    np.testing.assert_array_equal(pd.controller.kp, [10.0, 20.0])
    assert pd.gains["kp"] == [10.0, 20.0]


@pytest.mark.parametrize("gain", ["gamma", "sigma", "gain_limit"])
def test_pd_refuses_a_gain_it_does_not_have(gain):
    data = minimal_scenario(**{"controller.type": "pd", f"controller.gains.{gain}": 0.1})
    with pytest.raises(ConfigError) as exc:
        build_setup(parse_scenario(data))
    assert exc.value.field == f"controller.gains.{gain}"
    assert exc.value.value == 0.1
    assert "pd" in str(exc.value) and "\n" not in str(exc.value)


def test_unknown_controller_type_is_named():
    with pytest.raises(ConfigError) as exc:
        build_setup(parse_scenario(minimal_scenario(**{"controller.type": "mpc"})))
    assert exc.value.field == "controller.type" and exc.value.value == "mpc"
    assert "pd" in str(exc.value) and "adaptive_decentralized" in str(exc.value)


# ---------------------------------------------------------------------------- divergence


def test_a_diverging_run_is_a_result_not_an_exception(tmp_path):
    data = short_scenario(PLANAR2, {"controller.gains": {"kp": 1e9, "kd": 1e3},
                                    "controller.coupling_check": "off",
                                    "actuators": {"torque_limit": None}}, duration=0.1)  # fmt: skip
    result = run_setup(build_setup(parse_scenario(data)))
    rec = result.record
    assert rec.status == "diverged"
    assert isinstance(rec.reason, str) and rec.reason
    assert 0.0 < rec.stop_time < 0.1
    assert rec.t.size < 100 and rec.t[-1] < rec.stop_time
    for name, arr in rec.arrays().items():
        assert arr.shape[0] == rec.t.size, name
    written = write_results(result, tmp_path / "out", plots=False)
    assert sorted(p.name for p in written) == OUTPUT_FILES


def test_exponent_without_sign_is_a_number_and_reads_back_as_one(tmp_path):
    """YAML 1.1 reads ``3.0e3`` as a string; scenario files read it as a number everywhere,
    also in free-form mappings (the stiffness patch), and the written scenario keeps it."""
    from adcc.scenario import build_setup, load_scenario
    from conftest import SCENARIO_DIR

    src = (SCENARIO_DIR / "ur5-plane-unknown-stiffness.yaml").read_text()
    assert "stiffness: 3.0e3" in src
    src = src.replace("duration: 8.0", "duration: 0.05")
    path = tmp_path / "s.yaml"
    path.write_text(src)
    setup = build_setup(load_scenario(path))
    assert setup.contact.stiffness.stiffness == 3000.0
    write_results(run_setup(setup), tmp_path / "out", plots=False)
    written = load_yaml((tmp_path / "out" / "scenario.yaml").read_text())
    assert written["surface"]["stiffness_patch"]["stiffness"] == 3000.0
    again = build_setup(load_scenario(tmp_path / "out" / "scenario.yaml"))
    assert again.contact.stiffness.stiffness == 3000.0


# ------------------------------------------------------------------- model-free tuning


class _ModelRead(AssertionError):
    pass


@pytest.fixture
def no_model(monkeypatch):
    """Every way to read the arm's dynamic model from Python raises (the plant's own engine,
    compiled, is the only thing that may use it: it is the arm)."""
    import pinocchio as pin

    from adcc.robots import Robot

    def refuse(*args, **kwargs):
        raise _ModelRead("the dynamic model was read")

    for name in ("mass_matrix", "coriolis_matrix", "gravity", "nonlinear_effects",
                 "forward_dynamics"):  # fmt: skip
        monkeypatch.setattr(Robot, name, refuse)
    for name in ("crba", "computeMinverse", "rnea", "aba", "nonLinearEffects",
                 "computeGeneralizedGravity", "computeCoriolisMatrix"):  # fmt: skip
        monkeypatch.setattr(pin, name, refuse)


@pytest.mark.parametrize("name", ["planar2-line-known-stiffness", "ur5-plane-known-stiffness",
                                  "panda-sphere-unknown-stiffness"])  # fmt: skip
def test_default_gain_design_never_reads_the_model(no_model, name):
    """The default design uses what each drive measures on its own (its response to a torque
    pulse), the rated torques and the control period; a run with it works. The simulator's
    coupling check (adcc.procedures.coupling) reads the plant's mass matrix on purpose, outside the
    controller: it is turned off here, and the design does not change with it."""
    from conftest import SCENARIO_DIR

    data = short_scenario(name.removesuffix(".yaml"), {"controller.coupling_check": "off"},
                          duration=0.2)  # fmt: skip
    setup = build_setup(parse_scenario(data))
    result = run_setup(setup)
    assert result.record.status == "ok"
    assert np.isfinite(result.record.tau).all()
    assert (SCENARIO_DIR / f"{name}.yaml").is_file()


def test_rough_inertia_model_reads_the_model_and_says_so(no_model):
    data = short_scenario(PLANAR2, {"controller.gains.rough_inertia": "model"}, duration=0.1)
    with pytest.raises(_ModelRead):
        build_setup(parse_scenario(data))


def test_identified_inertia_is_the_locked_joint_inertia_of_the_real_arm():
    """Each drive's measurement equals M_ii(q0) of the plant, payload included (an
    independent reference: Pinocchio's CRBA on the plant model)."""
    from adcc.procedures.identification import identify_joints

    setup = build_setup(parse_scenario(short_scenario("ur5-plane-known-stiffness", duration=0.1)))
    measured = identify_joints(setup.robot, setup.q0, 1e-3)
    M = setup.robot.mass_matrix(setup.q0)
    np.testing.assert_allclose(measured.inertia, np.diag(M), rtol=2e-3)
    np.testing.assert_allclose(measured.static_torque, setup.robot.gravity(setup.q0), atol=2e-2)
    no_payload = build_setup(parse_scenario(short_scenario(
        "ur5-plane-known-stiffness", {"robot.payload": 0.0}, duration=0.1)))  # fmt: skip
    lighter = identify_joints(no_payload.robot, setup.q0, 1e-3)
    assert lighter.inertia[1] < measured.inertia[1]  # the payload is felt


def test_metrics_say_how_the_gains_were_tuned(tmp_path):
    import json

    for value, want in ((None, "identified by the drives"), ("model", "model (diag M(q0))"),
                        ([2.0, 0.3], "user's guess")):  # fmt: skip
        edits = {} if value is None else {"controller.gains.rough_inertia": value}
        result = run_setup(build_setup(parse_scenario(short_scenario(PLANAR2, edits, 0.05))))
        out = tmp_path / str(want).replace(" ", "_")
        write_results(result, out, plots=False)
        assert json.loads((out / "metrics.json").read_text())["tuning"] == want


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_first_contact_is_gentle_in_every_shipped_scenario(path):
    """The force never exceeds 1.25 × the largest wanted force + 1 N (before any payload change):
    the servos start from the torque their drives hold (the bumpless start)."""
    data = load_shipped(path.stem)
    changes = data.get("plant", {}).pop("payload_changes", [])
    data["task"]["duration"] = min([c["time"] for c in changes] + [data["task"]["duration"]])
    rec = run_setup(build_setup(parse_scenario(data))).record
    assert rec.f_n.max() <= 1.25 * rec.f_nd.max() + 1.0, (rec.f_n.max(), rec.f_nd.max())


def test_the_bumpless_start_applies_the_holding_torque_at_t0():
    """At t0 (e = 0) the first torque is the holding torque each drive measured at q0 (against
    an independent g(q0) − J_pᵀ f(q0) − d(q0, 0) from Pinocchio's Python API); zero start: 0."""
    setup = build_setup(parse_scenario(short_scenario(PLANAR2, duration=0.01)))
    rec = run_setup(setup).record
    q0, robot = setup.q0, setup.robot
    force, _ = setup.contact.compute_force(robot.tool_pose(q0)[0])
    hold = (robot.gravity(q0) - robot.tool_jacobian(q0)[:3].T @ force
            - setup.engine.disturbance.compute(0.0, q0, np.zeros(robot.nq)))  # fmt: skip
    assert np.abs(force).max() > 1.0  # it starts in contact: the contact force matters
    np.testing.assert_allclose(rec.tau[0], hold, rtol=1e-9, atol=1e-9)
    zero = build_setup(parse_scenario(short_scenario(PLANAR2, {"controller.start": "zero"}, 0.01)))
    np.testing.assert_allclose(run_setup(zero).record.tau[0], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", ["ur5-plane-known-stiffness", "planar2-line-known-stiffness",
                                  "planar3-line-known-stiffness",
                                  "panda-sphere-known-stiffness"])  # fmt: skip
@pytest.mark.parametrize("guess", ["x0.1", "x10", "flat"])
def test_a_rough_guess_of_the_inertia_gives_a_stable_bounded_run(name, guess):
    """Guesses off by ×0.1 or ×10 on every joint, or one number for all joints (which the former
    design turned into a divergence within 40 ms): the run stays in contact, bounded, within the
    drives' ratings. (Accuracy over 5 s: docs/derivation.md §8.) The coupling check's (S8)
    says whether the servos chatter: where it fails (×10, and one flat number on the UR5 and
    Panda, whose wrists are 60× lighter) the torque jumps between the limits from one control
    period to the next, and the run is refused by default, naming the joints and the value."""
    from adcc.procedures.identification import identify_joints

    base = build_setup(parse_scenario(short_scenario(name, duration=0.05)))
    true = identify_joints(base.robot, base.q0, 1e-3).inertia
    value = {"x0.1": 0.1 * true, "x10": 10.0 * true, "flat": np.ones_like(true)}[guess]
    edits = {"controller.gains.rough_inertia": value.tolist()}
    setup = build_setup(parse_scenario(short_scenario(
        name, {**edits, "controller.coupling_check": "warn"}, 1.5)))  # fmt: skip
    result = run_setup(setup)
    rec = result.record
    assert rec.status == "ok", rec.reason
    # a servo ten times too soft may lift off for a few ms at the start, when the contact
    # force (2 N) is the one load its drive did not measure
    assert result.metrics["contact_lost_time"] <= 0.05
    assert (np.abs(rec.tau) <= result.setup.robot.rated_torque).all()
    assert (np.abs(rec.qdot) <= result.setup.robot.velocity_limit).all()  # what the arm can do
    steps = np.abs(np.diff(rec.tau, axis=0))[rec.t.size // 2 :].max()  # [N·m per period]
    if setup.coupling.holds:
        assert steps < 0.05, (setup.coupling, steps)
    else:
        assert steps > 1.0, (setup.coupling, steps)
        with pytest.raises(PlanningError, match=r"lambda_max\(M\^-1 C\) = [0-9.]+ .* joints"):
            build_setup(parse_scenario(short_scenario(name, edits, 1.5)))
    assert setup.coupling.holds == (guess == "x0.1" or (guess == "flat" and "planar2" in name))


@pytest.mark.parametrize("name", ["ur5-plane-known-stiffness", "ur5-plane-unknown-stiffness",
                                  "panda-plane-unknown-stiffness"])  # fmt: skip
def test_an_approach_from_free_space_touches_down_gently(name):
    """task.approach: the tool starts height above the first contact point, at rest, and
    descends; the force then ramps from 0 without a peak and contact is kept after landing.
    With unknown stiffness the descent is an offset on the generator's depth, which stays at
    0 in free space (f_nd = 0, no contact) and then takes over."""
    edits = {
        "task.approach": {"height": 0.02, "speed": 0.05},
        "task.force": {"profile": "ramp", "start": 0.0, "end": 10.0, "duration": 1.0},
    }
    if name == "ur5-plane-unknown-stiffness":  # its soft patch is another test's business
        edits["surface.stiffness_patch"] = DELETE
    data = short_scenario(name, edits, duration=2.0)
    setup = build_setup(parse_scenario(data))
    assert setup.duration == pytest.approx(2.0 + 0.02 / 0.05)
    result = run_setup(setup)
    rec = result.record
    assert rec.delta[0] == pytest.approx(-0.02, abs=1e-6)  # above the surface, in free space
    assert (rec.f_n[rec.t < 0.3] == 0.0).all()  # no force during the descent
    touch = rec.t[np.argmax(rec.delta > 0.0)]
    assert 0.3 <= touch < 0.4 + 0.25  # lands at the end of the descent (within the servo lag)
    pushing = rec.f_nd >= 1.0  # once the wanted force is more than a touch, contact is kept
    assert pushing.any() and (rec.delta[pushing] > 0.0).all()
    assert result.metrics["contact_lost_time"] < 0.25  # while the wanted force is ~0
    assert result.metrics["force_peak"] <= 1.25 * 10.0 + 1.0
    assert abs(rec.f_n[-1] - rec.f_nd[-1]) < 0.5
    if "unknown" in name:
        depth_d = rec.signals["generator.depth_d"]  # the generator's own state
        assert np.abs(depth_d[rec.t < 0.3]).max() < 1e-5  # [m] moved by the sensor noise only
        assert rec.depth_d[0] == pytest.approx(-0.02)  # the reference's depth: the offset


@pytest.mark.parametrize("time", [0.0, 0.3, 5.0])
def test_a_payload_change_outside_the_run_is_refused(time):
    data = short_scenario(PLANAR2, {"plant.payload_changes": [{"time": time, "payload": 1.0}]},
                          duration=0.3)  # fmt: skip
    with pytest.raises(ConfigError) as info:
        build_setup(parse_scenario(data))
    assert info.value.field == "plant.payload_changes.0.time"


def test_the_plant_switches_to_the_new_payload_at_its_time():
    """Under the same torques the plant's acceleration is that of the arm with the old payload
    before the change and of the heavier arm after it (Pinocchio's ABA on each as reference)."""
    import pinocchio as pin

    from adcc.scenario import build_robot

    data = short_scenario(PLANAR2, {"plant.payload_changes": [{"time": 0.1, "payload": 2.0}],
                                    "actuators": {"torque_limit": None}}, duration=0.3)  # fmt: skip
    setup = build_setup(parse_scenario(data))
    engine, q0 = setup.engine, setup.q0
    heavy = build_robot(setup.scenario.robot, payload=2.0)
    hold = setup.robot.gravity(q0)
    np.testing.assert_allclose(
        engine.acceleration(0.05, q0, np.zeros(2), hold)[:], 0.0, atol=1e-6
    ) if False else None  # (contact acts; see below)
    a_before = engine.acceleration(0.05, q0, np.zeros(2), hold)
    a_after = engine.acceleration(0.15, q0, np.zeros(2), hold)
    force, _ = setup.contact.compute_force(setup.robot.tool_pose(q0)[0])
    jtf = setup.robot.tool_jacobian(q0)[:3].T @ force
    d = setup.engine.disturbance.compute(0.0, q0, np.zeros(2))
    for robot, got in ((setup.robot, a_before), (heavy, a_after)):
        want = pin.aba(robot.model, robot.model.createData(), q0, np.zeros(2), hold + jtf + d)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert np.abs(a_after - a_before).max() > 1.0


def test_metrics_say_whether_the_start_was_bumpless():
    """``start`` in metrics.json: bumpless for the sampled law (its integral is preset), zero
    for ``controller.start: zero`` and for the pure law of continuous mode (no integral)."""
    from adcc.run import describe_run

    continuous = {"simulation.mode": "continuous", "simulation.physics_dt": DELETE}
    cases = (({}, "bumpless"), ({"controller.start": "zero"}, "zero"), (continuous, "zero"))
    for edits, want in cases:
        result = run_setup(build_setup(parse_scenario(short_scenario(PLANAR2, edits, 0.02))))
        assert describe_run(result)["start"] == want, edits

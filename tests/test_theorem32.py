"""Theorem 3.2 numerically: unknown stiffness, the motion modification generator.

With k_f hidden from the controller (it sees joint signals and the measured force only):
the complementary position error converges, every signal stays bounded, and the residual force
error of the paper's generator matches its closed form −f_nd λ_f / (λ_f + κ_f k_f)
(docs/derivation.md §10), in continuous and in sampled mode (1 kHz). The options beyond the
paper (integral generator, estimated stiffness) remove the residual.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adcc.planning import UnknownStiffnessPlanner, predicted_residual
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, parse_scenario
from conftest import static_torque

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
STIFFNESS = (1.0e3, 1.0e4, 1.0e5)


def hold_scenario(robot: str, k_f: float, generator: dict, mode: str, duration: float):
    """Unknown-stiffness hold at 10 N on the shipped plane of ``robot`` (planar2 or ur5)."""
    name = {"planar2": "planar2-line-unknown-stiffness", "ur5": "ur5-plane-unknown-stiffness"}
    data = load_yaml((SCENARIOS / f"{name[robot]}.yaml").read_text())
    data["surface"].pop("stiffness_patch", None)
    data["surface"]["stiffness"] = k_f
    data["task"] = {
        "duration": duration,
        "force": {"profile": "constant", "value": 10.0},
        "path": {"profile": "hold", "at": [0.05] if robot == "planar2" else [0.05, 0.0]},
    }
    data["controller"]["generator"] = generator
    data["sensors"] = {"force": {}}
    data["simulation"] = (
        {"mode": "sampled", "control_rate": 1000.0, "physics_dt": 0.001}
        if mode == "sampled"
        else {"mode": "continuous", "control_rate": 200.0}
    )
    return parse_scenario(data)


def steady(record) -> tuple[float, float]:
    """Mean f_n − f_nd [N] and mean ‖x_c − x_cd‖ [m] over the last 10 %."""
    tail = slice(int(0.9 * record.t.size), record.t.size)
    ef = float(np.mean(record.f_n[tail] - record.f_nd[tail]))
    ep = float(np.mean(np.linalg.norm(record.x_c[tail] - record.x_cd[tail], axis=1)))
    return ef, ep


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["sampled", "continuous"])
@pytest.mark.parametrize("k_f", STIFFNESS)
@pytest.mark.parametrize("lambda_f", [1.0, 3.0])
def test_paper_generator_residual_matches_closed_form(mode, k_f, lambda_f):
    scn = hold_scenario("planar2", k_f, {"lambda_f": lambda_f, "variant": "paper"}, mode, 4.0)
    setup = build_setup(scn)
    assert isinstance(setup.reference, UnknownStiffnessPlanner)
    res = run_setup(setup)
    r = res.record
    assert all(np.isfinite(a).all() for a in r.arrays().values())
    gen = setup.reference.generator
    predicted = predicted_residual(10.0, lambda_f, gen.gain, k_f)
    simulated, position = steady(r)
    assert simulated == pytest.approx(predicted, rel=0.03)  # "within a few percent"
    assert res.metrics["force_residual_predicted"] == pytest.approx(abs(predicted), rel=1e-12)
    assert position < 1e-4  # complementary position converges
    # at rest on the residual's depth: the drives apply the plant's statics (2e-9 of the
    # ratings measured on the known-stiffness runs; 1e-5 allowed)
    rated = np.asarray(setup.robot.rated_torque)
    assert (np.abs(r.tau_applied[-1] - static_torque(setup, r)) < 1e-5 * rated).all()
    # the theorem's "sufficiently large λ_f" works against the residual: it grows with λ_f
    assert abs(predicted) > abs(predicted_residual(10.0, 0.5 * lambda_f, gen.gain, k_f))


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["planar2", "ur5"])
def test_estimated_stiffness_removes_the_residual(robot):
    """Item 5: final force error below 0.5 % of f_nd on k_f ∈ {1e3, 1e4, 1e5}, with k_f unknown
    and the default gains (the same generator settings on every stiffness)."""
    generator = {"variant": "estimated_stiffness", "lambda_f": 1.0}
    for k_f in STIFFNESS:
        scn = hold_scenario(robot, k_f, generator, "sampled", 4.0)
        res = run_setup(build_setup(scn))
        ef, ep = steady(res.record)
        assert abs(ef) < 0.005 * 10.0, (k_f, ef)
        assert ep < 1e-4
        assert "force_residual_predicted" not in res.metrics
        k_hat = res.record.signals["generator.stiffness_estimate"][-1]
        assert k_hat == pytest.approx(k_f, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("k_f", [1.0e4, 1.0e5])
def test_integral_generator_has_no_residual(k_f):
    """The integral form: no residual whatever λ_f would have given; its gain, unlike that of
    estimated_stiffness, sets a loop gain κ_f k_f that depends on the surface (here 10 and 100
    1/s with κ_f = 1e-3)."""
    generator = {"variant": "integral", "lambda_f": 0.0, "gain": 1.0e-3}
    res = run_setup(build_setup(hold_scenario("planar2", k_f, generator, "sampled", 3.0)))
    ef, ep = steady(res.record)
    assert abs(ef) < 0.005 * 10.0
    assert ep < 1e-4


@pytest.mark.slow
def test_soft_patch_and_force_step_are_recovered():
    """The shipped UR5 scenario: k_f drops from 2e4 to 3e3 N/m on a patch, f_nd steps
    10 → 15 N; the estimated-stiffness generator brings the error back to zero after each."""
    data = load_yaml((SCENARIOS / "ur5-plane-unknown-stiffness.yaml").read_text())
    data["sensors"] = {"force": {}}
    res = run_setup(build_setup(parse_scenario(data)))
    r = res.record
    ef = np.abs(r.f_n - r.f_nd)
    t = r.t
    patch = (t > 3.0) & (t < 3.6)  # the tool crosses the soft patch
    assert ef[patch].max() > 1.0  # the patch is felt ...
    assert ef[(t > 4.4) & (t < 4.6)].max() < 0.2  # ... and recovered
    k_hat = r.signals["generator.stiffness_estimate"]
    assert k_hat[(t > 3.2) & (t < 3.5)].min() < 1.0e4  # the estimate follows the soft patch
    assert ef[t > 7.5].max() < 0.1  # after the step to 15 N
    assert r.f_nd[-1] == pytest.approx(15.0)

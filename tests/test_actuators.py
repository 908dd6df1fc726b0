"""The drives' limits: the plant applies the commanded torque rate-limited, then clipped to
±τ_max (``actuators`` of the scenario), the record keeps what was applied, and the adaptive
servo, which knows its drive's τ_max, holds its integrators while it saturates.

Every reference is written here with numpy (np.clip of the rate-limited command, an unlimited
engine driven by that torque, an unlimited controller stepped from the held state), not with
the code under test.
"""

from __future__ import annotations

import contextlib
import copy
import io
from pathlib import Path

import numpy as np
import pytest

from adcc.cli import main
from adcc.controllers import AdaptiveDecentralizedController, AdaptiveGains, default_gains
from adcc.controllers import adaptive_law as law
from adcc.engines.pinocchio_engine import PinocchioEngine
from adcc.exceptions import ConfigError
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario
from adcc.sim.disturbance import InputDisturbance
from adcc.types import make_observation, make_reference
from conftest import PLANAR2, short_scenario, write_yaml

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
UR5 = "ur5-plane-known-stiffness"


def setup_of(name: str = PLANAR2, **updates):
    """A shipped scenario with updates; the drives start from zero torque (``start: zero``)
    unless the updates say otherwise, so that the engine's applied torque starts at 0."""
    from adcc.controllers import CONTROLLERS

    data = merge_updates(load_yaml((SCENARIOS / f"{name}.yaml").read_text()),
                         copy.deepcopy(updates))  # fmt: skip
    if "start" in CONTROLLERS.spec(data["controller"]["type"]).model_fields:  # a servo's setting
        data["controller"].setdefault("start", "zero")
    return build_setup(parse_scenario(data))


def limited(tau, previous, tau_max, rate_max, period):
    """numpy reference of the drives: |τ − τ_prev| ≤ τ̇_max·period, then |τ| ≤ τ_max."""
    step = np.asarray(rate_max, float) * period
    tau = np.clip(tau, previous - step, previous + step)
    return np.clip(tau, -np.asarray(tau_max, float), np.asarray(tau_max, float))


def record_reference(tau, tau_max, rate_max, period):
    """The applied torque of a run from its commanded torque, period after period (the drives
    start from zero torque)."""
    out = np.empty_like(tau)
    previous = np.zeros(tau.shape[1])
    for k in range(tau.shape[0]):
        out[k] = previous = limited(tau[k], previous, tau_max, rate_max, period)
    return out


def twin_without_limits(setup) -> PinocchioEngine:
    """The same arm, surface and disturbance as the setup's engine, without actuator limits."""
    d = setup.scenario.plant.disturbance
    return PinocchioEngine(setup.robot, setup.contact,
                           InputDisturbance(setup.robot.nq, d.constant, d.position, d.velocity),
                           integrator=setup.scenario.simulation.integrator)  # fmt: skip


# --------------------------------------------------------------------------------------------
# The engine applies clip(rate-limited τ)
# --------------------------------------------------------------------------------------------

#: τ_max [N·m], τ̇_max [N·m/s]: at 1 kHz a period's step is 0.6–0.8 τ_max, so random commands
#: up to 2.5 τ_max meet the rate limit, the magnitude limit, both, or neither.
LIMITS = {
    PLANAR2: ([20.0, 8.0], [1.6e4, 4.8e3]),
    UR5: ([60.0, 60.0, 40.0, 10.0, 10.0, 5.0], [4.8e4, 3.6e4, 3.2e4, 8.0e3, 6.0e3, 4.0e3]),
}


@pytest.mark.parametrize("name", sorted(LIMITS))
def test_engine_applies_the_rate_limited_then_clipped_torque(name):
    """Forty periods of random commands up to 2.5 τ_max: after each, the torque the drives
    report is the numpy reference, and q, q̇ are those of an unlimited engine driven by it."""
    tau_max, rate_max = (np.array(a) for a in LIMITS[name])
    setup = setup_of(name, task={"duration": 0.1},
                     actuators={"torque_limit": tau_max.tolist(),
                                "torque_rate_limit": rate_max.tolist()})  # fmt: skip
    engine, twin = setup.engine, twin_without_limits(setup)
    np.testing.assert_array_equal(engine.torque_limit, tau_max)
    np.testing.assert_array_equal(engine.torque_rate_limit, rate_max)
    assert np.all(np.isposinf(twin.torque_limit)) and np.all(np.isposinf(twin.torque_rate_limit))
    n = setup.robot.nq
    h, n_sub = 2.5e-4, 4
    T = h * n_sub
    engine.reset(setup.q0)
    twin.reset(setup.q0)
    assert engine.state.size == 3 * n
    np.testing.assert_array_equal(engine.observe().torque, np.zeros(n))  # drives start at 0
    rng = np.random.default_rng(21)
    previous = np.zeros(n)
    kinds = {"rate": 0, "magnitude": 0, "both": 0, "as commanded": 0}
    for k in range(40):
        t = k * T
        tau = rng.uniform(-2.5, 2.5, n) * tau_max
        want = limited(tau, previous, tau_max, rate_max, T)
        np.testing.assert_allclose(engine.compute_applied_torque(tau, previous, T), want,
                                   rtol=0, atol=1e-12)  # fmt: skip
        assert engine.step(tau, n_sub, h, t) == 0
        assert twin.step(want, n_sub, h, t) == 0
        np.testing.assert_allclose(engine.observe(t + T).torque, want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(engine.q, twin.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(engine.qdot, twin.qdot, rtol=0, atol=1e-10)
        assert np.all(np.abs(want) <= tau_max)
        assert np.all(np.abs(want - previous) <= rate_max * T * (1 + 1e-12))
        rate_bound = np.abs(tau - previous) > rate_max * T
        step = np.clip(tau, previous - rate_max * T, previous + rate_max * T)
        clipped = np.abs(step) > tau_max
        kinds["rate"] += int((rate_bound & ~clipped).sum())
        kinds["magnitude"] += int((~rate_bound & clipped).sum())
        kinds["both"] += int((rate_bound & clipped).sum())
        kinds["as commanded"] += int((want == tau).sum())
        previous = want
    assert all(count >= 2 for count in kinds.values()), kinds  # every branch exercised


def test_engine_without_a_period_applies_only_the_magnitude_limit():
    """compute_applied_torque(τ) (period 0) and the acceleration (continuous mode) use
    clip(τ, ±τ_max) and no rate limit."""
    setup = setup_of(actuators={"torque_limit": [20.0, 8.0], "torque_rate_limit": 10.0})
    engine, twin = setup.engine, twin_without_limits(setup)
    rng = np.random.default_rng(22)
    for _ in range(10):
        tau = rng.uniform(-40.0, 40.0, 2)
        want = np.clip(tau, [-20.0, -8.0], [20.0, 8.0])
        np.testing.assert_array_equal(engine.compute_applied_torque(tau), want)
        np.testing.assert_array_equal(engine.compute_applied_torque(tau, np.zeros(2), 0.0), want)
        q, v = setup.q0 + rng.uniform(-0.05, 0.05, 2), rng.uniform(-1.0, 1.0, 2)
        got, ref = engine.acceleration(0.0, q, v, tau), twin.acceleration(0.0, q, v, want)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)


def test_reset_sets_the_velocities_and_zeroes_the_applied_torque():
    """The engine state is [q, q̇, τ applied] (3n): reset(q, q̇) fills the first 2n."""
    setup = setup_of(UR5, task={"duration": 0.1})
    engine = setup.engine
    n = setup.robot.nq
    assert engine.step(np.full(n, 3.0), 4, 2.5e-4) == 0  # something applied
    q, v = setup.q0 + 0.01, np.linspace(-0.5, 0.5, n)
    engine.reset(q, v)
    assert engine.state.shape == (3 * n,)
    np.testing.assert_array_equal(engine.q, q)
    np.testing.assert_array_equal(engine.qdot, v)
    obs = engine.observe()
    np.testing.assert_array_equal(obs.qdot, v)
    np.testing.assert_array_equal(obs.torque, np.zeros(n))


# --------------------------------------------------------------------------------------------
# The record: tau_applied
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("controller", ["pd", "adaptive_decentralized"])
def test_record_tau_applied_is_the_limited_command(controller):
    """planar2, 1 s, τ_max = [20, 8] N·m and 2000 N·m/s: the recorded applied torque is the
    numpy reference of the recorded command and within both limits. The PD command goes past
    τ_max (the plant clips it); the adaptive servo clips its own command to τ_max, so only the
    rate limit separates its τ from the applied one."""
    tau_max, rate_max = np.array([20.0, 8.0]), 2000.0
    setup = setup_of(task={"duration": 1.0}, controller={"type": controller},
                     actuators={"torque_limit": tau_max.tolist(),
                                "torque_rate_limit": rate_max})  # fmt: skip
    record = run_setup(setup).record
    assert record.status == "ok", record.reason
    T = 1.0 / setup.scenario.simulation.control_rate
    assert record.tau_applied.shape == record.tau.shape == (1000, 2)
    want = record_reference(record.tau, tau_max, rate_max, T)
    np.testing.assert_allclose(record.tau_applied, want, rtol=0, atol=1e-12)
    assert np.all(np.abs(record.tau_applied) <= tau_max)
    steps = np.diff(np.vstack([np.zeros(2), record.tau_applied]), axis=0)
    assert np.all(np.abs(steps) <= rate_max * T * (1 + 1e-12))
    rate_bound = np.abs(steps) >= rate_max * T * (1 - 1e-12)
    assert rate_bound.sum() >= 5  # the start from zero torque is rate limited
    if controller == "pd":
        assert (np.abs(record.tau) > tau_max).sum() >= 20  # the plant clipped
    else:
        assert np.all(np.abs(record.tau) <= tau_max)
        assert np.isclose(np.abs(record.tau), tau_max, rtol=0, atol=1e-12).any()
    assert np.isfinite(record.q).all() and record.f_n[-1] > 1.0


def test_default_limits_are_the_rated_torques():
    """``urdf`` (the default): τ_max of the plant and of the servo = the robot's rated torques,
    no rate limit; the default run applies the command as given (it stays within τ_max)."""
    setup = setup_of(task={"duration": 0.3})
    assert setup.scenario.actuators.torque_limit == "urdf"
    rated = np.asarray(setup.robot.rated_torque, float)
    np.testing.assert_array_equal(setup.engine.torque_limit, rated)
    assert np.all(np.isposinf(setup.engine.torque_rate_limit))
    np.testing.assert_array_equal(setup.controller.gains.torque_limit, rated)
    record = run_setup(setup).record
    np.testing.assert_array_equal(record.tau_applied, record.tau)
    assert np.all(np.abs(record.tau) <= rated)


# --------------------------------------------------------------------------------------------
# A drive too weak for the task: saturation, finite
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def weak_runs():
    """planar2, 1 s, τ_max = 5 N·m (the arm needs ~20 N·m at joint 1): PD and adaptive, both
    starting from zero torque (the arm sags, so the adaptive servo is driven)."""
    return {c: run_setup(setup_of(task={"duration": 1.0},
                                  controller={"type": c} | ({"start": "zero"} if c != "pd" else {}),
                                  actuators={"torque_limit": 5.0})).record
            for c in ("pd", "adaptive_decentralized")}  # fmt: skip


def test_low_torque_limit_saturates_yet_stays_finite(weak_runs):
    for controller, record in weak_runs.items():
        assert record.status == "ok", (controller, record.reason)
        assert record.t.size == 1000
        for key, arr in record.arrays().items():
            assert np.isfinite(arr).all(), (controller, key)
        assert np.all(np.abs(record.tau_applied) <= 5.0)
        saturated = np.abs(record.tau_applied) == 5.0
        assert saturated[:, 0].mean() > 0.5, controller  # joint 1 is mostly saturated
        assert np.abs(record.qdot).max() < 5.0  # it sags, it does not run away
    pd = weak_runs["pd"]
    assert (pd.tau != pd.tau_applied).sum() >= 100  # the plant clipped the PD command
    np.testing.assert_array_equal(pd.tau_applied, np.clip(pd.tau, -5.0, 5.0))
    adaptive = weak_runs["adaptive_decentralized"]
    np.testing.assert_array_equal(adaptive.tau_applied, adaptive.tau)  # clipped by the servo


def test_saturated_samples_of_a_run_hold_the_estimates(weak_runs):
    """In the adaptive run, where a joint applied ±τ_max its β̂, d̂ did not move in that period
    (the recorded estimates are those after the step); where it did not, they adapted."""
    record = weak_runs["adaptive_decentralized"]
    beta, dhat = record.signal("adaptive.beta_hat"), record.signal("adaptive.d_hat")
    saturated = np.abs(record.tau) == 5.0
    moved = (np.abs(np.diff(beta, axis=0)).max(axis=2) > 0) | (
        np.abs(np.diff(dhat, axis=0)).max(axis=2) > 0
    )  # fmt: skip
    held = saturated[1:]
    assert held.sum() >= 100 and (~held).sum() >= 100
    assert not moved[held].any()
    assert moved[~held].mean() > 0.9


# --------------------------------------------------------------------------------------------
# The adaptive servo: conditional integration, joint by joint
# --------------------------------------------------------------------------------------------

ROUGH2, RATED2, T2 = np.array([0.5, 0.1]), np.array([20.0, 5.0]), 1.0e-3


def _controllers(law_name: str):
    """(with τ_max = [10, 10] N·m, the same without a torque limit)."""
    g = default_gains(ROUGH2, RATED2, T2, law=law_name, torque_limit=[10.0, 10.0])
    fields = {f: getattr(g, f) for f in AdaptiveGains.__dataclass_fields__}
    unlimited = AdaptiveGains(**(fields | {"torque_limit": np.inf}))
    return AdaptiveDecentralizedController(g), AdaptiveDecentralizedController(unlimited)


def _signals(rng, error0: float):
    """(q, q̇, q_d, q̇_d): joint 1 ``error0`` rad off its reference, joint 2 2 mrad off."""
    q_d, v_d = rng.uniform(-1.0, 1.0, 2), rng.uniform(-0.5, 0.5, 2)
    q = q_d + np.array([error0, 2.0e-3]) * rng.uniform(0.8, 1.2, 2)
    return q, v_d + rng.uniform(-1e-2, 1e-2, 2), q_d, v_d


def _step(ctrl, signals):
    q, v, q_d, v_d = signals
    return ctrl.compute(make_observation(0.0, q, v), make_reference(q_d, v_d), T2)


def _wanted(ctrl, out, signals):
    """What the law asked for: u − K_P e1 − K_D e2 from the step's own u."""
    q, v, q_d, v_d = signals
    g = ctrl.gains
    return out.signals["u"] - g.kp * (q - q_d) - g.kd * (v - v_d)


@pytest.mark.parametrize("law_name", ["paper", "sampled"])
def test_saturated_servo_holds_its_estimates_and_integral(law_name):
    """Joint 1 saturates for 30 periods (0.3 rad off), joint 2 does not: joint 1's β̂, d̂, ∫e1
    are frozen and ε decays; joint 2 evolves bit for bit as without any torque limit. Then
    joint 1 comes within reach: it resumes, as an unlimited servo from the held state."""
    ctrl, free = _controllers(law_name)
    rng = np.random.default_rng(23)
    for _ in range(5):  # some history first, unsaturated
        signals = _signals(rng, 2.0e-3)
        assert np.all(np.abs(_step(free, signals).tau) < 10.0)
        _step(ctrl, signals)
    np.testing.assert_array_equal(ctrl.get_state(), free.get_state())
    start = ctrl.get_state().reshape(2, law.JOINT_STATE)
    decay = np.exp(-ctrl.gains.epsilon_decay[0] * T2)
    for _ in range(30):
        signals = _signals(rng, 0.3)
        eps_before = ctrl.epsilon
        out = _step(ctrl, signals)
        out_free = _step(free, signals)
        wanted = _wanted(ctrl, out, signals)
        assert abs(wanted[0]) > 10.0 and abs(wanted[1]) < 10.0, wanted
        assert out.tau[0] == np.copysign(10.0, wanted[0])
        x = ctrl.get_state().reshape(2, law.JOINT_STATE)
        np.testing.assert_array_equal(x[0, :6], start[0, :6])  # β̂, d̂ held
        assert x[0, 7] == start[0, 7]  # ∫e1 held
        assert ctrl.epsilon[0] == pytest.approx(eps_before[0] * decay, rel=1e-14)  # ε decays
        # decentralized: joint 2 is not touched by joint 1's saturation
        np.testing.assert_array_equal(x[1], free.get_state().reshape(2, law.JOINT_STATE)[1])
        assert out.tau[1] == out_free.tau[1]
    # the unlimited servo adapted joint 1 meanwhile; the saturated one did not
    assert np.abs(free.beta_hat[0] - start[0, :3]).max() > 1e-6
    # joint 2 adapted in both
    assert np.abs(ctrl.get_state().reshape(2, -1)[1, :6] - start[1, :6]).max() > 0
    # within reach again: joint 1 resumes, like an unlimited servo from the held state
    resumed = copy.deepcopy(free)
    resumed.set_state(ctrl.get_state())
    held = ctrl.get_state().reshape(2, law.JOINT_STATE)[0].copy()
    for _ in range(10):
        signals = _signals(rng, 2.0e-3)
        out = _step(ctrl, signals)
        out_resumed = _step(resumed, signals)
        assert np.all(np.abs(_wanted(ctrl, out, signals)) < 10.0)
        np.testing.assert_array_equal(out.tau, out_resumed.tau)
        np.testing.assert_array_equal(ctrl.get_state(), resumed.get_state())
    x0 = ctrl.get_state().reshape(2, law.JOINT_STATE)[0]
    assert np.abs(x0[:6] - held[:6]).max() > 0 and x0[7] != held[7]  # it integrates again


@pytest.mark.parametrize("law_name", ["paper", "sampled"])
def test_saturated_servo_rates_are_zero_but_epsilon(law_name):
    """The state derivative (continuous mode): a saturated joint's β̂, d̂, ∫e1 rates are 0 and
    ε̇ = −g ε; the unsaturated joint's are those of the unlimited law at the same state."""
    ctrl, free = _controllers(law_name)
    rng = np.random.default_rng(24)
    for _ in range(5):
        signals = _signals(rng, 2.0e-3)
        _step(ctrl, signals)
        _step(free, signals)
    q, v, q_d, v_d = _signals(rng, 0.3)
    obs, ref = make_observation(0.0, q, v), make_reference(q_d, v_d)
    out = ctrl.compute_output(obs, ref)
    assert np.abs(out.tau[0]) == 10.0 and np.abs(out.tau[1]) < 10.0
    xdot = ctrl.compute_state_derivative(obs, ref).reshape(2, law.JOINT_STATE)
    xdot_free = free.compute_state_derivative(obs, ref).reshape(2, law.JOINT_STATE)
    np.testing.assert_array_equal(xdot[0, :6], 0.0)
    assert xdot[0, 7] == 0.0
    assert xdot[0, 6] == -ctrl.gains.epsilon_decay[0] * ctrl.epsilon[0]
    assert np.abs(xdot_free[0, :6]).max() > 0 and xdot_free[0, 7] != 0  # it would adapt
    np.testing.assert_array_equal(xdot[1], xdot_free[1])
    # one joint's law directly: the saturated flag alone decides
    jp = ctrl.params[1 : 1 + law.JOINT_PARAMS]
    js = np.ascontiguousarray(ctrl.get_state()[: law.JOINT_STATE])
    for saturated, want in ((True, np.r_[np.zeros(6), -jp[9] * js[6], 0.0]),
                            (False, xdot_free[0])):  # fmt: skip
        ds = np.full(law.JOINT_STATE, np.nan)
        law.joint_rates(jp, js, q[0], v[0], q_d[0], v_d[0], out.signals["z"][0],
                        out.signals["rho"][0], saturated, ds)  # fmt: skip
        np.testing.assert_array_equal(ds, want)


def test_servo_torque_limit_layout():
    """τ_max is the 28th joint gain (∫e1(t0) the 29th, Δτ_max the 30th, the dead zone the
    31st), and the sixth output flags saturation."""
    assert law.JOINT_PARAMS == 31 and law.JOINT_OUTPUT == 6
    ctrl, _ = _controllers("sampled")
    p = ctrl.params
    assert p.size == 1 + 2 * 31
    np.testing.assert_array_equal(p[1 + 27 :: 31], [10.0, 10.0])
    np.testing.assert_array_equal(p[1 + 29 :: 31], [np.inf, np.inf])
    jp, js = p[1:32], np.ascontiguousarray(ctrl.get_state()[:8])
    out = np.full(law.JOINT_OUTPUT, np.nan)
    for e1, flag in ((0.3, 1.0), (-0.3, 1.0), (1e-4, 0.0)):
        law.joint_output(jp, js, 0.2 + e1, 0.0, 0.2, 0.0, 0.0, out)
        assert out[5] == flag and abs(out[0]) <= 10.0
        assert (abs(out[0]) == 10.0) == (flag == 1.0)


def test_a_rate_limited_drive_holds_the_servo_integrators():
    """Δτ_max: the law's torque more than Δτ_max away from the one the drive applied last
    period is flagged (the drive will not apply it) and the estimates and ∫e1 are held; within
    Δτ_max it is not. In a run with actuators.torque_rate_limit, wherever the drive limited the
    command the estimates did not move in that period."""
    ctrl, _ = _controllers("sampled")
    jp = ctrl.params[1:31].copy()
    jp[29] = 0.5  # [N·m per period]
    js = np.ascontiguousarray(ctrl.get_state()[:8])
    out = np.full(law.JOINT_OUTPUT, np.nan)
    law.joint_output(jp, js, 0.2 + 1e-3, 0.0, 0.2, 0.0, 0.0, out)
    tau = out[0]
    assert abs(tau) > 0.5 and out[5] == 1.0  # from 0 N·m applied, more than one step away
    for applied, flag in ((tau, 0.0), (tau - 0.4, 0.0), (tau - 0.6, 1.0), (tau + 0.6, 1.0)):
        law.joint_output(jp, js, 0.2 + 1e-3, 0.0, 0.2, 0.0, applied, out)
        assert out[5] == flag, (applied, tau)
    setup = setup_of(task={"duration": 0.5}, controller={"start": "zero"},
                     actuators={"torque_rate_limit": 500.0})  # fmt: skip
    np.testing.assert_allclose(setup.controller.gains.torque_step_limit, 0.5)
    rec = run_setup(setup).record
    limited = np.abs(rec.tau - rec.tau_applied) > 1e-9  # (N, n): the drive limited joint i
    beta = rec.signals["adaptive.beta_hat"]  # the states after each period's step
    moved = np.abs(np.diff(beta, axis=0)).max(axis=2) > 0  # (N − 1, n): in periods 1 … N − 1
    assert limited.sum() >= 5 and (moved & ~limited[1:]).sum() >= 5
    assert not (limited[1:] & moved).any()


# --------------------------------------------------------------------------------------------
# torque_limit: null, and bad values
# --------------------------------------------------------------------------------------------

#: PD gains far beyond what a 10 ms semi-implicit Euler step holds (as in test_loop.py).
ABSURD_PD = {
    "task": {"duration": 1.0},
    # the coupling check would refuse these gains (rightly): run them to see the limits act
    "controller": {"type": "pd", "gains": {"kp": 3.0e3, "kd": 30.0}, "coupling_check": "off"},
    "simulation": {"integrator": "euler", "control_rate": 100.0, "physics_dt": 0.01},
}


def test_null_torque_limit_is_an_unlimited_plant():
    """``torque_limit: null``: no limit in the plant or the servo, the command is applied as
    given, whatever its size; the absurd PD gains then diverge, while the default (rated)
    limit keeps the same run finite."""
    setup = setup_of(task={"duration": 0.1}, actuators={"torque_limit": None})
    assert np.all(np.isposinf(setup.engine.torque_limit))
    assert np.all(np.isposinf(setup.engine.torque_rate_limit))
    assert np.all(np.isposinf(setup.controller.gains.torque_limit))
    engine = setup.engine
    big = np.array([1.0e4, -3.0e3])
    np.testing.assert_array_equal(engine.compute_applied_torque(big, np.zeros(2), 1e-3), big)
    engine.reset(setup.q0)
    engine.step(big, 4, 2.5e-4)
    np.testing.assert_array_equal(engine.observe().torque, big)
    twin = twin_without_limits(setup)
    q, v = setup.q0, np.array([0.3, -0.2])
    np.testing.assert_array_equal(engine.acceleration(0.0, q, v, big),
                                  twin.acceleration(0.0, q, v, big))  # fmt: skip
    # the servo asks for more than the rated torque and gets it
    ctrl = setup.controller
    obs, ref = make_observation(0.0, q + 0.3, v), make_reference(q, np.zeros(2))
    assert np.any(np.abs(ctrl.compute_output(obs, ref).tau) > setup.robot.rated_torque)
    free = run_setup(setup_of(PLANAR2, **ABSURD_PD, actuators={"torque_limit": None})).record
    assert free.status == "diverged", free.reason
    np.testing.assert_array_equal(free.tau_applied, free.tau)
    assert np.abs(free.tau).max() > 10 * np.max(setup.robot.rated_torque)
    rated = run_setup(setup_of(PLANAR2, **ABSURD_PD)).record
    assert rated.status == "ok", rated.reason
    assert np.all(np.abs(rated.tau_applied) <= setup.robot.rated_torque)
    assert np.isfinite(rated.q).all()


def test_continuous_mode_applies_the_magnitude_limit():
    """Continuous mode: the plant integrates clip(τ, ±τ_max); the record says so."""
    setup = setup_of(task={"duration": 0.2}, controller={"type": "pd"},
                     actuators={"torque_limit": 5.0},
                     simulation={"mode": "continuous", "control_rate": 200.0})  # fmt: skip
    record = run_setup(setup).record
    assert record.status == "ok", record.reason
    np.testing.assert_array_equal(record.tau_applied, np.clip(record.tau, -5.0, 5.0))
    assert (record.tau != record.tau_applied).any()


# (edits of the short planar2 scenario, the field, substrings of the one-line message)
BAD_ACTUATORS = {
    "negative-limit": ({"actuators": {"torque_limit": -5.0}}, "actuators.torque_limit",
                       ["-5.0"]),
    "zero-limit": ({"actuators": {"torque_limit": 0.0}}, "actuators.torque_limit", ["0.0"]),
    "limit-wrong-length": ({"actuators": {"torque_limit": [10.0]}}, "actuators.torque_limit",
                           ["[10.0]", "2 numbers"]),
    "limit-one-negative": ({"actuators": {"torque_limit": [10.0, -1.0]}},
                           "actuators.torque_limit", ["-1.0"]),
    "limit-nan": ({"actuators": {"torque_limit": float("nan")}}, "actuators.torque_limit", []),
    "limit-unknown-word": ({"actuators": {"torque_limit": "datasheet"}},
                           "actuators.torque_limit", ["datasheet"]),
    "negative-rate-limit": ({"actuators": {"torque_rate_limit": -100.0}},
                            "actuators.torque_rate_limit", ["-100.0"]),
    "rate-limit-wrong-length": ({"actuators": {"torque_rate_limit": [1.0, 2.0, 3.0]}},
                                "actuators.torque_rate_limit", ["[1.0, 2.0, 3.0]"]),
    "rate-limit-in-continuous-mode": (
        {"actuators": {"torque_rate_limit": 1000.0}, "simulation": {"mode": "continuous"}},
        "actuators.torque_rate_limit", ["1000.0", "continuous"]),
    "unknown-key": ({"actuators": {"max_torque": 5.0}}, "actuators.max_torque", []),
}  # fmt: skip


@pytest.mark.parametrize(("edits", "field", "needles"), list(BAD_ACTUATORS.values()),
                         ids=list(BAD_ACTUATORS))  # fmt: skip
def test_bad_actuators_are_one_line_config_errors(edits, field, needles, tmp_path):
    data = merge_updates(short_scenario(PLANAR2, duration=0.1), copy.deepcopy(edits))
    with pytest.raises(ConfigError) as info:
        build_setup(parse_scenario(data))
    # the field is the user's key path (no pydantic union member such as ``literal['urdf']``)
    assert info.value.field.startswith(field)
    message = str(info.value)
    assert "\n" not in message and message.startswith(field)
    for needle in needles:
        assert needle in message, (needle, message)
    # the command line says it in one line, without a traceback
    path = write_yaml(tmp_path / "bad.yaml", data)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["validate", str(path)])
    stderr = err.getvalue()
    assert rc == 2 and out.getvalue() == ""
    assert stderr.startswith("adcc: error:") and stderr.count("\n") == 1, repr(stderr)
    assert field in stderr and "Traceback" not in stderr

"""Tests of adcc.controllers: the adaptive law (3.13)–(3.16), the decentralized controller, the
PD controller, the default gains and the positive definiteness that the proof of Theorem 3.1
needs.

Every reference value is computed here independently of the implementation (plain formulas,
per-joint Python loops), so that a wrong sign, a swapped branch or a coupling between joints
makes a test fail. The law functions are scalar (one joint's servo); where a test feeds them
arrays it applies them element by element.
"""

from __future__ import annotations

import copy
import inspect
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from adcc.controllers import (
    AdaptiveDecentralizedController,
    AdaptiveGains,
    AdaptiveJointServo,
    GainRules,
    PDController,
    default_gains,
    round_up_inertia,
)
from adcc.controllers import adaptive_law as law
from adcc.exceptions import ConfigError
from adcc.robots import Robot, load_robot, robot_names
from adcc.scenario import build_gains, build_setup, load_scenario, load_yaml, parse_scenario
from adcc.types import make_observation, make_reference

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
SCENARIO_FILES = sorted(SCENARIO_DIR.glob("*.yaml"))

# A rough 6-joint arm (UR5-like): rough inertias [kg·m²], rated torques [N·m], period [s].
ROUGH6 = np.array([1.1, 2.7, 0.9, 0.25, 0.25, 0.02])
RATED6 = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
PERIOD = 1.0e-3

# The scalar law functions applied element by element (broadcasting like numpy).
compensation = np.vectorize(law.compute_compensation, otypes=[float])
effective_epsilon = np.vectorize(law.compute_effective_epsilon, otypes=[float])
projection = np.vectorize(law.compute_projection, otypes=[float])
sliding_variable = np.vectorize(law.compute_sliding_variable, otypes=[float])


def _gains6(law_name: str = "sampled", torque_limit=None) -> AdaptiveGains:
    """The default design of the rough 6-joint arm; τ_max = the rated torques by default."""
    return default_gains(ROUGH6, RATED6, PERIOD, law=law_name, torque_limit=torque_limit)


def _random_signals(rng: np.random.Generator, n: int, scale: float = 0.2):
    """(q, q̇, q_d, q̇_d): a reference and a measured state a tracking error away from it."""
    q_d = rng.uniform(-2.0, 2.0, n)
    v_d = rng.uniform(-1.0, 1.0, n)
    q = q_d + rng.uniform(-scale, scale, n)
    v = v_d + rng.uniform(-5 * scale, 5 * scale, n)
    return q, v, q_d, v_d


def _step(ctrl, q, v, q_d, v_d, dt):
    """One sampled step (the Command)."""
    return ctrl.compute(make_observation(0.0, q, v), make_reference(q_d, v_d), dt)


def _output(ctrl, q, v, q_d, v_d):
    """The Command at the current state (continuous mode)."""
    return ctrl.compute_output(make_observation(0.0, q, v), make_reference(q_d, v_d))


def _derivative(ctrl, q, v, q_d, v_d):
    """The state derivative at the current state (continuous mode)."""
    return ctrl.compute_state_derivative(make_observation(0.0, q, v), make_reference(q_d, v_d))


def _flat_state(beta, dhat, eps, integ):
    """Flat controller state, joint after joint: [β̂_i (3), d̂_i (3), ε_i, ∫e1_i]."""
    beta, dhat = np.asarray(beta, float), np.asarray(dhat, float)
    eps, integ = np.asarray(eps, float), np.asarray(integ, float)
    return np.concatenate([np.r_[beta[i], dhat[i], eps[i], integ[i]] for i in range(beta.shape[0])])


def _joint_params(**kw) -> np.ndarray:
    """One joint's gain vector with harmless defaults (no leakage, no projection, κ_I = 0)."""
    g = {
        "kp": 100.0,
        "kd": 10.0,
        "gamma": 0.04,
        "gain_beta": np.ones(3),
        "gain_d": np.ones(3),
        "epsilon_decay": 1.0,
        "epsilon0": 0.1,
        "beta0": np.zeros(3),
        "d0": np.zeros(3),
        "sigma": 0.0,
        "upper_beta": np.full(3, np.inf),
        "upper_d": np.full(3, np.inf),
        "gain_limit": np.inf,
        "integral_rate": 0.0,
        "integral_limit": np.inf,
        "torque_limit": np.inf,
    } | kw
    return law.pack_joint_params(g)


def _joint_rates(jp, js, q, v, q_d, v_d, z, saturated=False, rho=0.0):
    ds = np.full(law.JOINT_STATE, np.nan)
    law.joint_rates(jp, np.ascontiguousarray(js, dtype=float), q, v, q_d, v_d, z, rho, saturated,
                    ds)  # fmt: skip
    return ds


def _reference_compensation(z, rho, eps):
    """Two-branch law (3.13) with the corrected sign, branch by branch."""
    z, rho, eps = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (z, rho, eps)))
    out = np.empty(z.shape)
    for idx in np.ndindex(z.shape):
        zi, ri, ei = float(z[idx]), float(rho[idx]), float(eps[idx])
        if ri * abs(zi) <= ei:
            out[idx] = -(ri**2) * zi / ei
        else:
            out[idx] = -ri * math.copysign(1.0, zi)
    return out


def _reference_step(g: AdaptiveGains, state, q, v, q_d, v_d, dt):
    """One sampled step of the whole controller, joint by joint, in plain Python floats.

    Returns (tau, new_state, saturated) with state = (beta_hat (n, 3), d_hat (n, 3),
    epsilon (n,), integral (n,)); the integral sliding variable z = e1 + γ e2 + κ_I ∫e1 with
    anti-windup. A joint whose law asks for more than τ_max applies ±τ_max and integrates
    neither its estimates nor ∫e1 in that step (ε decays all the same).
    """
    beta, dhat, eps, integ = (np.array(a, dtype=float) for a in state)
    n = g.n
    tau = np.empty(n)
    saturated = np.zeros(n, dtype=bool)
    nb, nd, ne, ni = beta.copy(), dhat.copy(), eps.copy(), integ.copy()
    for i in range(n):
        e1, e2 = q[i] - q_d[i], v[i] - v_d[i]
        z = e1 + g.gamma * e2 + g.integral_rate[i] * integ[i]
        w = [1.0, abs(q_d[i]), abs(v_d[i])]
        phi = [1.0, abs(q[i]), abs(v[i])]
        rho = sum(beta[i, k] * w[k] + dhat[i, k] * phi[k] for k in range(3))
        eps_eff = max(eps[i], rho * rho / g.gain_limit[i])
        if rho * abs(z) <= eps_eff:
            u = -rho * rho * z / eps_eff
        else:
            u = -rho * math.copysign(1.0, z)
        wanted = u - g.kp[i] * e1 - g.kd[i] * e2
        limit = g.torque_limit[i]
        saturated[i] = abs(wanted) > limit
        tau[i] = math.copysign(limit, wanted) if saturated[i] else wanted
        hold = 0.0 if saturated[i] else 1.0  # conditional integration
        # the adaptation is driven by the distance of z outside the floored layer ρ̂/k_max
        drive = max(abs(z) - rho / g.gain_limit[i], 0.0)
        for k in range(3):
            rb = g.gain_beta[i, k] * drive * w[k] - g.sigma[i] * (beta[i, k] - g.beta0[i, k])
            rd = g.gain_d[i, k] * drive * phi[k] - g.sigma[i] * (dhat[i, k] - g.d0[i, k])
            rb, rd = hold * rb, hold * rd
            if (beta[i, k] <= 0 and rb < 0) or (beta[i, k] >= g.upper_beta[i, k] and rb > 0):
                rb = 0.0
            if (dhat[i, k] <= 0 and rd < 0) or (dhat[i, k] >= g.upper_d[i, k] and rd > 0):
                rd = 0.0
            nb[i, k] = min(max(beta[i, k] + dt * rb, 0.0), g.upper_beta[i, k])
            nd[i, k] = min(max(dhat[i, k] + dt * rd, 0.0), g.upper_d[i, k])
        ne[i] = eps[i] * math.exp(-g.epsilon_decay[i] * dt)
        a = g.integral_rate[i] * integ[i]
        windup = (a >= g.integral_limit[i] and e1 > 0) or (a <= -g.integral_limit[i] and e1 < 0)
        ni[i] = integ[i] + dt * (0.0 if windup or saturated[i] else e1)
        if g.integral_rate[i] > 0:  # clipped to |κ_I ∫e1| ≤ limit after the step
            b = g.integral_limit[i] / g.integral_rate[i]
            ni[i] = min(max(ni[i], -b), b)
    return tau, (nb, nd, ne, ni), saturated


# --------------------------------------------------------------------- compensation (3.13)


def _random_law_inputs(rng, size=4000):
    """z, ρ ≥ 0, ε > 0 spread over both branches, with exact zeros of z and ρ included."""
    z = rng.normal(0.0, 1.0, size) * 10.0 ** rng.uniform(-6, 1, size)
    rho = 10.0 ** rng.uniform(-3, 3, size)
    eps = 10.0 ** rng.uniform(-6, 0, size)
    z[:50] = 0.0
    z[50:60] = -0.0
    rho[60:80] = 0.0
    return z, rho, eps


def test_compensation_is_the_two_branch_law_with_corrected_sign():
    rng = np.random.default_rng(1)
    z, rho, eps = _random_law_inputs(rng)
    inner = rho * np.abs(z) <= eps
    assert 500 < inner.sum() < z.size - 500, "both branches must be exercised"
    u = compensation(z, rho, eps)
    ref = _reference_compensation(z, rho, eps)
    np.testing.assert_allclose(u, ref, rtol=1e-13, atol=0.0)
    assert np.all(u[z == 0.0] == 0.0)
    # Outer branch is saturated at ρ with the sign opposite to z.
    out = ~inner
    np.testing.assert_allclose(u[out], -rho[out] * np.sign(z[out]), rtol=1e-13)
    # Plain Python floats (one joint's servo) give the same numbers.
    for k in range(0, z.size, 397):
        assert law.compute_compensation(float(z[k]), float(rho[k]), float(eps[k])) == (
            pytest.approx(ref[k], rel=1e-13, abs=0.0)
        )


def test_compensation_is_continuous_across_the_switching_surface():
    rng = np.random.default_rng(2)
    rho = 10.0 ** rng.uniform(-2, 3, 500)
    eps = 10.0 ** rng.uniform(-5, 0, 500)
    sign = rng.choice([-1.0, 1.0], 500)
    z_s = sign * eps / rho  # ρ|z| = ε
    rel = 1e-9
    u_in = compensation(z_s * (1 - rel), rho, eps)
    u_on = compensation(z_s, rho, eps)
    u_out = compensation(z_s * (1 + rel), rho, eps)
    np.testing.assert_allclose(u_on, -rho * sign, rtol=1e-12)
    np.testing.assert_allclose(u_in, -rho * sign, rtol=3 * rel)
    np.testing.assert_allclose(u_out, -rho * sign, rtol=1e-12)


def test_compensation_opposes_the_sliding_variable():
    rng = np.random.default_rng(3)
    z, rho, eps = _random_law_inputs(rng)
    u = compensation(z, rho, eps)
    assert np.all(z * u <= 0.0)
    assert np.all(np.abs(u) <= rho * (1 + 1e-15))  # |u| ≤ ρ in both branches


def test_lyapunov_bracket_of_3_22_is_negative():
    """z u + ρ|z| − ε ≤ −3ε/4 in the boundary layer and = −ε outside it."""
    rng = np.random.default_rng(4)
    z, rho, eps = _random_law_inputs(rng)
    u = compensation(z, rho, eps)
    bracket = z * u + rho * np.abs(z) - eps
    assert np.all(bracket < 0.0)
    inner = rho * np.abs(z) <= eps
    assert np.all(bracket[inner] <= -0.75 * eps[inner] * (1 - 1e-12))
    out = ~inner  # = −ε up to the round-off of ρ|z| − ρ|z|
    slack = 1e-15 * rho[out] * np.abs(z[out]) + 1e-12 * eps[out]
    assert np.all(np.abs(bracket[out] + eps[out]) <= slack)
    # The inner bound is attained at ρ|z| = ε/2.
    z_half = 0.5 * eps / np.maximum(rho, 1e-300)
    b_half = z_half * compensation(z_half, rho, eps) + rho * z_half - eps
    ok = rho > 0
    np.testing.assert_allclose(b_half[ok], -0.75 * eps[ok], rtol=1e-12)


def test_effective_epsilon_caps_the_boundary_layer_gain():
    rng = np.random.default_rng(5)
    eps = 10.0 ** rng.uniform(-6, 0, 2000)
    rho = 10.0 ** rng.uniform(-3, 3, 2000)
    k_max = 10.0 ** rng.uniform(0, 4, 2000)
    eff = effective_epsilon(eps, rho, k_max)
    assert np.all(eff >= eps)
    assert np.all(rho**2 / eff <= k_max * (1 + 1e-12))
    capped = rho**2 / eps > k_max
    assert 100 < capped.sum() < 1900
    # Not more than needed: ε where the gain is already below the limit, the limit otherwise.
    np.testing.assert_array_equal(eff[~capped], eps[~capped])
    np.testing.assert_allclose(rho[capped] ** 2 / eff[capped], k_max[capped], rtol=1e-12)
    # gain_limit = inf is the paper's law.
    np.testing.assert_array_equal(effective_epsilon(eps, rho, np.inf), eps)


# --------------------------------------------------------------------- regressors and ρ


def test_regressor_sliding_variable_and_rho():
    rng = np.random.default_rng(6)
    # The regressors, one entry at a time: a unit β̂ picks w(ξ_d) = (1, |q_d|, |q̇_d|), a unit
    # d̂ picks φ = (1, |q|, |q̇|).
    q_d, v_d, q, v = -0.3, 2.0, 0.7, -1.5
    unit, zero = np.eye(3), np.zeros(3)
    w = [law.compute_rho(unit[k], zero, q_d, v_d, q, v) for k in range(3)]
    phi = [law.compute_rho(zero, unit[k], q_d, v_d, q, v) for k in range(3)]
    assert w == [1.0, 0.3, 2.0]
    assert phi == [1.0, 0.7, 1.5]
    # z = e1 + γ e2 + κ_I ∫e1; κ_I = 0 is N6 whatever the integral holds.
    e1, e2, integ = rng.normal(size=7), rng.normal(size=7), rng.normal(size=7)
    kappa = rng.uniform(0.5, 20.0, 7)
    np.testing.assert_allclose(sliding_variable(e1, e2, 0.04, integ, 0.0), e1 + 0.04 * e2)
    np.testing.assert_allclose(
        sliding_variable(e1, e2, 0.04, integ, kappa), e1 + 0.04 * e2 + kappa * integ, rtol=1e-14
    )
    # ρ̂_i = β̂_iᵀ w_i + d̂_iᵀ φ_i, joint by joint, with w ≠ φ (β̂ and d̂ not interchangeable).
    b, d = rng.random((7, 3)), rng.random((7, 3))
    qd, vd = rng.normal(size=7), rng.normal(size=7)
    qq, vv = rng.normal(size=7), rng.normal(size=7)
    for i in range(7):
        wi = np.array([1.0, abs(qd[i]), abs(vd[i])])
        pi = np.array([1.0, abs(qq[i]), abs(vv[i])])
        got = law.compute_rho(b[i], d[i], qd[i], vd[i], qq[i], vv[i])
        assert got == pytest.approx(b[i] @ wi + d[i] @ pi, rel=1e-14)
        swapped = law.compute_rho(d[i], b[i], qd[i], vd[i], qq[i], vv[i])
        assert got != pytest.approx(swapped, rel=1e-6)


# --------------------------------------------------------------------- adaptive laws (3.15)–(3.16)


def test_estimate_rates_without_leakage_are_the_paper_laws():
    rng = np.random.default_rng(7)
    n = 5
    z = rng.normal(size=n)  # given to the rates as is (not recomputed from the signals)
    q, v, q_d, v_d = (rng.normal(size=n) * 2 for _ in range(4))
    gb, gd = rng.random((n, 3)) * 100, rng.random((n, 3)) * 100
    b, d = rng.random((n, 3)), rng.random((n, 3))
    for i in range(n):
        jp = _joint_params(gain_beta=gb[i], gain_d=gd[i], beta0=b[i] * 0.3, d0=d[i] * 0.7)
        js = np.r_[b[i], d[i], 0.2, 0.0]
        ds = _joint_rates(jp, js, q[i], v[i], q_d[i], v_d[i], z[i])
        w = np.array([1.0, abs(q_d[i]), abs(v_d[i])])
        phi = np.array([1.0, abs(q[i]), abs(v[i])])
        np.testing.assert_allclose(ds[0:3], gb[i] * abs(z[i]) * w, rtol=1e-15, atol=0)
        np.testing.assert_allclose(ds[3:6], gd[i] * abs(z[i]) * phi, rtol=1e-15, atol=0)
        assert np.all(ds[:6] >= 0)  # |z|: estimates never decrease


def test_estimate_rates_with_leakage():
    rng = np.random.default_rng(8)
    n = 4
    z = rng.normal(size=n)
    q, v, q_d, v_d = (rng.normal(size=n) for _ in range(4))
    gb, gd = rng.random((n, 3)) * 10, rng.random((n, 3)) * 10
    b, d = rng.random((n, 3)) * 5, rng.random((n, 3)) * 5
    b0, d0 = rng.random((n, 3)), rng.random((n, 3))
    sigma = np.array([0.0, 0.05, 1.0, 7.0])
    for i in range(n):
        jp = _joint_params(gain_beta=gb[i], gain_d=gd[i], beta0=b0[i], d0=d0[i], sigma=sigma[i])
        ds = _joint_rates(jp, np.r_[b[i], d[i], 0.2, 0.0], q[i], v[i], q_d[i], v_d[i], z[i])
        w = np.array([1.0, abs(q_d[i]), abs(v_d[i])])
        phi = np.array([1.0, abs(q[i]), abs(v[i])])
        az, s = abs(z[i]), sigma[i]
        np.testing.assert_allclose(ds[0:3], gb[i] * az * w - s * (b[i] - b0[i]), rtol=1e-13,
                                   atol=1e-15)  # fmt: skip
        np.testing.assert_allclose(ds[3:6], gd[i] * az * phi - s * (d[i] - d0[i]), rtol=1e-13,
                                   atol=1e-15)  # fmt: skip
        # With z = 0 the leakage pulls the estimates back towards their initial values.
        jp = _joint_params(gain_beta=gb[i], gain_d=gd[i], beta0=b0[i], d0=d0[i], sigma=2.0)
        ds = _joint_rates(jp, np.r_[b0[i] + 1, d0[i] + 1, 0.2, 0.0], q[i], v[i], q_d[i],
                          v_d[i], 0.0)  # fmt: skip
        np.testing.assert_allclose(ds[:6], -2.0 * np.ones(6))


def test_projection_zeroes_only_rates_that_leave_the_box():
    upper = 3.0
    est = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 3.0, 3.0, 3.0, -0.1, 3.5, 1.5])
    rate = np.array([-2.0, 0.0, 2.0, -2.0, 2.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.0])
    want = np.array([0.0, 0.0, 2.0, -2.0, 2.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(projection(est, rate, upper), want)
    rng = np.random.default_rng(9)
    est = rng.choice([0.0, 1.0, 2.0], size=(50, 3)) * rng.uniform(0.5, 1.0, (50, 3))
    est[rng.random((50, 3)) < 0.3] = 0.0
    upper = rng.uniform(0.5, 2.0, (50, 3))
    est = np.minimum(est, upper)
    rate = rng.normal(size=(50, 3))
    got = projection(est, rate, upper)
    leaving = ((est <= 0) & (rate < 0)) | ((est >= upper) & (rate > 0))
    assert leaving.any() and (~leaving).any()
    np.testing.assert_array_equal(got[leaving], 0.0)
    np.testing.assert_array_equal(got[~leaving], rate[~leaving])
    # No bound (inf): only the lower bound acts.
    assert law.compute_projection(5.0, 1e9, np.inf) == 1e9
    assert law.compute_projection(0.0, -1e9, np.inf) == 0.0


# --------------------------------------------------------------------- the controller


@pytest.mark.parametrize("law_name", ["paper", "sampled"])
@pytest.mark.parametrize("limit", ["none", "rated"])
def test_controller_step_matches_independent_reference(law_name, limit):
    """Torque (3.5) and the Euler/exact state update, against a per-joint reference; with
    τ_max = the rated torques some joints saturate (clipped τ, estimates and ∫e1 held)."""
    g = _gains6(law_name, torque_limit=np.inf if limit == "none" else None)
    rng = np.random.default_rng(10)
    ctrl = AdaptiveDecentralizedController(g)
    state = (g.beta0, g.d0, g.epsilon0, np.zeros(g.n))
    saturations = np.zeros(g.n, dtype=int)
    for _ in range(60):
        q, v, q_d, v_d = _random_signals(rng, g.n)
        dt = rng.uniform(0.5e-3, 2e-3)
        tau_ref, state, saturated = _reference_step(g, state, q, v, q_d, v_d, dt)
        saturations += saturated
        ctrl_integral_before = ctrl.integral.copy()
        out = _step(ctrl, q, v, q_d, v_d, dt)
        sig = out.signals
        np.testing.assert_allclose(out.tau, tau_ref, rtol=1e-12, atol=1e-12)
        z_ref = (q - q_d) + g.gamma * (v - v_d) + g.integral_rate * ctrl_integral_before
        np.testing.assert_allclose(sig["z"], z_ref, rtol=1e-12, atol=1e-15)
        wanted = sig["u"] - g.kp * (q - q_d) - g.kd * (v - v_d)
        np.testing.assert_allclose(out.tau, np.clip(wanted, -g.torque_limit, g.torque_limit),
                                   rtol=1e-14, atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(ctrl.beta_hat, state[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ctrl.d_hat, state[1], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ctrl.epsilon, state[2], rtol=1e-12, atol=0)
        np.testing.assert_allclose(ctrl.integral, state[3], rtol=1e-12, atol=1e-15)
        # The recorded estimates are those after the step.
        np.testing.assert_array_equal(sig["beta_hat"], ctrl.beta_hat)
        np.testing.assert_array_equal(sig["d_hat"], ctrl.d_hat)
    assert np.any(ctrl.beta_hat > g.beta0)  # the estimates did adapt
    if law_name == "sampled":
        assert np.any(g.integral_rate > 0) and np.any(ctrl.integral != 0)
    if limit == "none":
        assert not saturations.any()
    else:  # both branches exercised (measured: 40–55 of 60 steps on joints 1–5)
        assert (saturations >= 10).sum() >= 3 and np.all(saturations < 60), saturations.tolist()


def _independent_params(g: AdaptiveGains) -> np.ndarray:
    """[n, jp_0, …] laid out as adaptive_law's docstring says, from the gains alone."""
    rows = [[float(g.n)]]
    for i in range(g.n):
        rows.append(np.r_[g.kp[i], g.kd[i], g.gamma, g.gain_beta[i], g.gain_d[i],
                          g.epsilon_decay[i], g.epsilon0[i], g.beta0[i], g.d0[i], g.sigma[i],
                          g.upper_beta[i], g.upper_d[i], g.gain_limit[i], g.integral_rate[i],
                          g.integral_limit[i], g.torque_limit[i], g.integral0[i],
                          g.torque_step_limit[i], g.dead_zone[i]])  # fmt: skip
    return np.concatenate(rows)


def _assert_holds_no_model(ctrl, allowed):
    for name, value in vars(ctrl).items():
        assert isinstance(value, allowed), f"attribute {name!r} is a {type(value).__name__}"
        assert not isinstance(value, Robot | pin.Model | pin.Data)
        assert name not in ("robot", "model", "data", "nominal"), name
    assert ctrl.model_knowledge == "nothing"


def test_controller_holds_no_model():
    params = list(inspect.signature(AdaptiveDecentralizedController.__init__).parameters)
    assert params == ["self", "gains"]
    g = _gains6()
    ctrl = AdaptiveDecentralizedController(g)
    rng = np.random.default_rng(11)
    _step(ctrl, *_random_signals(rng, 6), 1e-3)
    _assert_holds_no_model(ctrl, (np.ndarray, float, int, str, AdaptiveGains, type(None)))
    for name in AdaptiveGains.__dataclass_fields__:
        assert isinstance(getattr(ctrl.gains, name), np.ndarray | float), name
    # Its parameters are the gains and nothing else.
    np.testing.assert_array_equal(ctrl.params, _independent_params(g))
    # The PD controller: K_P and K_D only.
    params = list(inspect.signature(PDController.__init__).parameters)
    assert params == ["self", "kp", "kd"]
    pd = PDController(g.kp, g.kd)
    _step(pd, *_random_signals(rng, 6), 1e-3)
    _assert_holds_no_model(pd, (np.ndarray, float, int, str, type(None)))
    np.testing.assert_array_equal(pd.params, np.r_[6.0, g.kp, g.kd])


@pytest.mark.parametrize("law_name", ["paper", "sampled"])
def test_controller_is_decentralized(law_name):
    """τ_i and joint i's states depend on q_i, q̇_i, q_d,i, q̇_d,i only (bit for bit).

    Without a torque limit, so that every perturbation moves τ_i (a saturated joint's τ_i is
    ±τ_max whatever its signals; the saturated case is in test_actuators.py)."""
    g = _gains6(law_name, torque_limit=np.inf)
    n = g.n
    rng = np.random.default_rng(12)
    ctrl = AdaptiveDecentralizedController(g)
    for _ in range(4):
        for _ in range(15):  # let the states evolve
            _step(ctrl, *_random_signals(rng, n), PERIOD)
        signals = _random_signals(rng, n)
        base = copy.deepcopy(ctrl)
        tau = _step(base, *signals, PERIOD).tau
        for j in range(n):
            for s in range(4):
                pert = [a.copy() for a in signals]
                pert[s][j] += rng.uniform(0.05, 0.1) * rng.choice([-1.0, 1.0])
                other = copy.deepcopy(ctrl)
                tau_p = _step(other, *pert, PERIOD).tau
                keep = np.arange(n) != j
                assert np.array_equal(tau_p[keep], tau[keep]), (j, s)
                assert tau_p[j] != tau[j], (j, s)
                assert np.array_equal(other.beta_hat[keep], base.beta_hat[keep])
                assert np.array_equal(other.d_hat[keep], base.d_hat[keep])
                assert np.array_equal(other.epsilon[keep], base.epsilon[keep])
                assert np.array_equal(other.integral[keep], base.integral[keep])
        ctrl = base


def test_the_drive_torque_a_rate_limited_servo_reads_is_its_own():
    """With a rate limit each servo reads τ_m,i, the torque its own drive applied: moving
    another joint's τ_m,j changes nothing of joint i; moving its own decides whether it holds
    its integrators (the law's torque is the same either way)."""
    g = _gains6(torque_limit=np.inf)
    fields = {f: getattr(g, f) for f in AdaptiveGains.__dataclass_fields__}
    g = AdaptiveGains(**(fields | {"torque_step_limit": np.full(g.n, 0.5)}))
    n, rng = g.n, np.random.default_rng(21)
    ctrl = AdaptiveDecentralizedController(g)
    for _ in range(15):
        _step(ctrl, *_random_signals(rng, n, scale=0.01), PERIOD)
    q, v, q_d, v_d = _random_signals(rng, n, scale=0.01)
    ref = make_reference(q_d, v_d)
    probe = copy.deepcopy(ctrl)
    tau = probe.compute_output(make_observation(0.0, q, v), ref).tau
    for j in range(n):
        results = []
        for offset in (0.0, 2.0):  # the drive applied the law's torque / 2 N·m away from it
            applied = tau.copy()
            applied[j] += offset
            other = copy.deepcopy(ctrl)
            out = other.compute(make_observation(0.0, q, v, torque=applied), ref, PERIOD)
            results.append((out.tau, other.get_state().reshape(n, -1)))
        (tau_a, state_a), (tau_b, state_b) = results
        np.testing.assert_array_equal(tau_a, tau_b)
        keep = np.arange(n) != j
        np.testing.assert_array_equal(state_a[keep], state_b[keep])
        before = ctrl.get_state().reshape(n, -1)[j]
        np.testing.assert_array_equal(
            state_b[j, [0, 1, 2, 3, 4, 5, 7]], before[[0, 1, 2, 3, 4, 5, 7]]
        )  # held
        assert not np.array_equal(
            state_a[j, [0, 1, 2, 3, 4, 5, 7]], before[[0, 1, 2, 3, 4, 5, 7]]
        )  # integrated


@pytest.mark.parametrize("law_name", ["paper", "sampled"])
def test_vectorized_controller_equals_independent_joint_servos(law_name):
    g = _gains6(law_name)
    ctrl = AdaptiveDecentralizedController(g)
    servos = [AdaptiveJointServo(**g.for_joint(i)) for i in range(g.n)]
    rng = np.random.default_rng(13)
    hit_bound = False
    for _ in range(200):
        q, v, q_d, v_d = _random_signals(rng, g.n, scale=0.3)
        dt = rng.uniform(0.5e-3, 2e-3)
        tau = _step(ctrl, q, v, q_d, v_d, dt).tau
        tau_s = [s.compute_torque(q[i], v[i], q_d[i], v_d[i], dt) for i, s in enumerate(servos)]
        np.testing.assert_allclose(tau, tau_s, rtol=1e-12, atol=1e-12)
        hit_bound |= bool(np.any(ctrl.beta_hat >= g.upper_beta))
    assert not hit_bound  # (the projection is exercised below, with the paper's drive |z|)
    for i, s in enumerate(servos):
        np.testing.assert_allclose(s.beta_hat, ctrl.beta_hat[i], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(s.d_hat, ctrl.d_hat[i], rtol=1e-12, atol=1e-12)
        assert s.epsilon == pytest.approx(ctrl.epsilon[i], rel=1e-12)
        assert s.integral == pytest.approx(ctrl.integral[i], rel=1e-12, abs=1e-15)


def test_sampled_update_decays_epsilon_exactly():
    g = _gains6()
    ctrl = AdaptiveDecentralizedController(g)
    rng = np.random.default_rng(14)
    total = 0.0
    for _ in range(100):
        before = ctrl.epsilon.copy()
        dt = rng.uniform(1e-4, 5e-2)
        _step(ctrl, *_random_signals(rng, g.n), dt)
        total += dt
        np.testing.assert_allclose(
            ctrl.epsilon, before * np.exp(-g.epsilon_decay * dt), rtol=1e-15, atol=0
        )
    np.testing.assert_allclose(
        ctrl.epsilon, g.epsilon0 * np.exp(-g.epsilon_decay * total), rtol=1e-12
    )


def test_sampled_update_keeps_estimates_in_their_box_with_huge_rates():
    base = _gains6()
    fields = {f: getattr(base, f) for f in AdaptiveGains.__dataclass_fields__}
    fields.update(gain_beta=1e9, gain_d=1e9, gain_limit=np.inf)  # drive |z|: reach the bound
    g = AdaptiveGains(**fields)
    ctrl = AdaptiveDecentralizedController(g)
    rng = np.random.default_rng(15)
    for _ in range(30):
        _step(ctrl, *_random_signals(rng, g.n), 1e-3)
        assert np.all(ctrl.beta_hat >= 0) and np.all(ctrl.beta_hat <= g.upper_beta)
        assert np.all(ctrl.d_hat >= 0) and np.all(ctrl.d_hat <= g.upper_d)
    np.testing.assert_array_equal(ctrl.beta_hat, g.upper_beta)  # saturated, not beyond
    # Huge leakage with z = 0: the Euler step would go far below 0; it is clipped at 0.
    fields.update(sigma=1e7)
    ctrl2 = AdaptiveDecentralizedController(AdaptiveGains(**fields))
    ctrl2.set_state(_flat_state(ctrl.beta_hat, ctrl.d_hat, ctrl2.epsilon, ctrl2.integral))
    np.testing.assert_array_equal(ctrl2.beta_hat, ctrl.beta_hat)
    assert np.all(ctrl2.beta_hat > 0) and np.all(ctrl2.d_hat > 0)
    q = rng.normal(size=g.n)
    _step(ctrl2, q, np.zeros(g.n), q, np.zeros(g.n), 1e-3)
    np.testing.assert_array_equal(ctrl2.beta_hat, 0.0)
    np.testing.assert_array_equal(ctrl2.d_hat, 0.0)


def _random_state(rng, n):
    """(β̂ (n, 3), d̂ (n, 3), ε (n,), ∫e1 (n,)) in their ranges."""
    return (rng.uniform(0, 10, (n, 3)), rng.uniform(0, 10, (n, 3)),
            rng.uniform(1e-3, 1e-1, n), rng.uniform(-1e-3, 1e-3, n))  # fmt: skip


def test_state_round_trip_and_layout():
    g = _gains6()
    n = g.n
    ctrl = AdaptiveDecentralizedController(g)
    rng = np.random.default_rng(16)
    x = _flat_state(*_random_state(rng, n))
    assert x.shape == ctrl.get_state().shape == (8 * n,)
    saved = x.copy()
    ctrl.set_state(x)
    got = ctrl.get_state()
    np.testing.assert_array_equal(got, saved)
    x[:] = -1.0  # the controller keeps its own copy ...
    got[:] = -2.0  # ... and hands out copies
    np.testing.assert_array_equal(ctrl.get_state(), saved)
    # Layout per joint [β̂_i (3), d̂_i (3), ε_i, ∫e1_i]: ρ̂ = β̂ᵀw + d̂ᵀφ with w ≠ φ tells β̂ from d̂.
    B, D, E, Ie = _random_state(rng, n)
    ctrl.set_state(_flat_state(B, D, E, Ie))
    np.testing.assert_array_equal(ctrl.beta_hat, B)
    np.testing.assert_array_equal(ctrl.d_hat, D)
    np.testing.assert_array_equal(ctrl.epsilon, E)
    np.testing.assert_array_equal(ctrl.integral, Ie)
    q, v, q_d, v_d = _random_signals(rng, n, scale=1.0)
    before = ctrl.get_state()
    out = _output(ctrl, q, v, q_d, v_d)
    np.testing.assert_array_equal(ctrl.get_state(), before)  # output does not advance
    sig = out.signals
    z_ref = (q - q_d) + g.gamma * (v - v_d) + g.integral_rate * Ie
    np.testing.assert_allclose(sig["z"], z_ref, rtol=1e-13, atol=1e-15)
    w = np.column_stack([np.ones(n), np.abs(q_d), np.abs(v_d)])
    phi = np.column_stack([np.ones(n), np.abs(q), np.abs(v)])
    np.testing.assert_allclose(sig["rho"], np.sum(B * w + D * phi, axis=1), rtol=1e-14)
    np.testing.assert_allclose(sig["epsilon"], np.maximum(E, sig["rho"] ** 2 / g.gain_limit))
    np.testing.assert_allclose(
        sig["u"], _reference_compensation(sig["z"], sig["rho"], sig["epsilon"]), rtol=1e-13
    )
    wanted = sig["u"] - g.kp * (q - q_d) - g.kd * (v - v_d)
    np.testing.assert_allclose(out.tau, np.clip(wanted, -g.torque_limit, g.torque_limit),
                               rtol=1e-14, atol=1e-12)  # fmt: skip
    np.testing.assert_array_equal(sig["beta_hat"], B)
    np.testing.assert_array_equal(sig["d_hat"], D)
    ctrl.reset()
    np.testing.assert_array_equal(
        ctrl.get_state(), _flat_state(g.beta0, g.d0, g.epsilon0, np.zeros(n))
    )


@pytest.mark.parametrize("law_name", ["paper", "sampled"])
def test_state_derivative_matches_the_sampled_update(law_name):
    """Unsaturated (τ_max = inf); the held rates of a saturated joint: test_actuators.py."""
    g = _gains6(law_name, torque_limit=np.inf)
    n = g.n
    rng = np.random.default_rng(17)
    ctrl = AdaptiveDecentralizedController(g)
    upper_b, upper_d = np.minimum(g.upper_beta, 100.0), np.minimum(g.upper_d, 100.0)
    for _ in range(10):
        # away from the projection bounds
        B = rng.uniform(0.2, 0.8, (n, 3)) * upper_b
        D = rng.uniform(0.2, 0.8, (n, 3)) * upper_d
        E, Ie = rng.uniform(1e-3, 1e-1, n), rng.uniform(-1e-4, 1e-4, n)
        x0 = _flat_state(B, D, E, Ie)
        ctrl.set_state(x0)
        signals = _random_signals(rng, n)
        xdot = _derivative(ctrl, *signals)
        assert xdot.shape == x0.shape
        np.testing.assert_array_equal(ctrl.get_state(), x0)  # the derivative does not advance
        dt = 1e-7
        _step(ctrl, *signals, dt)
        fd = (ctrl.get_state() - x0) / dt
        np.testing.assert_allclose(fd, xdot, rtol=1e-5, atol=1e-6 * np.abs(xdot).max())
        xj = xdot.reshape(n, 8)
        np.testing.assert_allclose(xj[:, 6], -g.epsilon_decay * E, rtol=1e-15)
        np.testing.assert_allclose(xj[:, 7], signals[0] - signals[2], rtol=1e-15)  # e1
    if law_name == "sampled":
        # At the upper bound an increasing rate is projected to zero (the Euler step agrees);
        # without the layer (k_max = inf) the drive is |z|, so some rates push outwards.
        fields = {f: getattr(g, f) for f in AdaptiveGains.__dataclass_fields__}
        g = AdaptiveGains(**{**fields, "gain_limit": np.inf})
        ctrl = AdaptiveDecentralizedController(g)
        ctrl.set_state(_flat_state(g.upper_beta, g.upper_d, g.epsilon0, np.zeros(n)))
        q, v, q_d, v_d = signals = _random_signals(rng, n)
        q[:2], v[:2] = q_d[:2], v_d[:2]  # z = 0: only the leakage acts, inwards
        out = _output(ctrl, *signals)
        xj = _derivative(ctrl, *signals).reshape(n, 8)
        z_out = np.abs(out.signals["z"]) - out.signals["rho"] / g.gain_limit
        az = np.maximum(z_out, 0.0)[:, None]
        assert np.all(az[:2] == 0.0)
        w = np.column_stack([np.ones(n), np.abs(q_d), np.abs(v_d)])
        phi = np.column_stack([np.ones(n), np.abs(q), np.abs(v)])
        raw_b = g.gain_beta * az * w - g.sigma[:, None] * (g.upper_beta - g.beta0)
        raw_d = g.gain_d * az * phi - g.sigma[:, None] * (g.upper_d - g.d0)
        raw = np.concatenate([raw_b, raw_d], axis=1)
        assert (raw > 0).any() and (raw < 0).any()
        np.testing.assert_allclose(xj[:, :6], np.where(raw > 0, 0.0, raw), rtol=1e-13)
        _step(ctrl, *signals, 1e-3)  # the sampled step stays in the box, too
        np.testing.assert_array_equal(ctrl.beta_hat <= g.upper_beta, True)
        np.testing.assert_array_equal(ctrl.d_hat <= g.upper_d, True)


# --------------------------------------------------------------------- the PD controller


def test_pd_torque_is_minus_kp_e1_minus_kd_e2():
    rng = np.random.default_rng(19)
    n = 6
    kp = rng.uniform(10.0, 1000.0, n)
    kd = rng.uniform(1.0, 50.0, n)
    ctrl = PDController(kp, kd)
    for _ in range(50):
        q, v, q_d, v_d = _random_signals(rng, n)
        want = -kp * (q - q_d) - kd * (v - v_d)
        step = _step(ctrl, q, v, q_d, v_d, rng.uniform(1e-4, 1e-2))
        np.testing.assert_array_equal(step.tau, want)
        np.testing.assert_array_equal(_output(ctrl, q, v, q_d, v_d).tau, want)
        assert step.signals == {}
    # Decentralized: joint j's signals move τ_j only.
    q, v, q_d, v_d = signals = _random_signals(rng, n)
    tau = _step(ctrl, *signals, PERIOD).tau
    for j in range(n):
        for s in range(4):
            pert = [a.copy() for a in signals]
            pert[s][j] += 0.1
            tau_p = _step(ctrl, *pert, PERIOD).tau
            keep = np.arange(n) != j
            assert np.array_equal(tau_p[keep], tau[keep]) and tau_p[j] != tau[j], (j, s)
    # From the default design: the same K_P, K_D as the adaptive servo's.
    g = _gains6()
    pd = PDController.from_gains(g)
    np.testing.assert_array_equal(pd.kp, g.kp)
    np.testing.assert_array_equal(pd.kd, g.kd)
    with pytest.raises(ConfigError, match="kd"):
        PDController(kp, -kd)
    with pytest.raises(ConfigError, match="kp"):
        PDController(np.r_[kp[:-1], 0.0], kd)


def test_pd_compute_leaves_no_state():
    rng = np.random.default_rng(20)
    g = _gains6()
    ctrl = PDController.from_gains(g)
    fresh = PDController.from_gains(g)
    params = ctrl.params.copy()
    assert ctrl.state.size == 0 and ctrl.get_state().size == 0
    for _ in range(100):
        _step(ctrl, *_random_signals(rng, g.n, scale=1.0), rng.uniform(1e-4, 1e-1))
    assert ctrl.state.size == 0 and ctrl.get_state().size == 0
    np.testing.assert_array_equal(ctrl.params, params)
    # The torque after 100 steps is that of a controller that never stepped.
    for _ in range(10):
        signals = _random_signals(rng, g.n)
        np.testing.assert_array_equal(_step(ctrl, *signals, PERIOD).tau,
                                      _step(fresh, *signals, PERIOD).tau)  # fmt: skip
        assert _derivative(ctrl, *signals).size == 0


# --------------------------------------------------------------------- default gains


def test_default_gains_follow_the_rules():
    """The PD part by what it is for (a critically damped double pole at ω per joint); the
    other defaults are the documented rules a scenario can rely on (a contract of
    docs/derivation.md §8 and docs/fields.md)."""
    rules = GainRules(
        bandwidth_factor=0.07,
        gamma_factor=3.0,
        adaptation_rate=50.0,
        epsilon0_factor=2e-3,
        epsilon_decay=0.5,
        floor_margin=0.1,
        sigma=0.2,
    )
    T = 2e-3
    omega = rules.bandwidth_factor / T
    gamma = rules.gamma_factor / omega
    for law_name in ("paper", "sampled"):
        g = default_gains(ROUGH6, RATED6, T, law=law_name, rules=rules)
        assert g.n == 6
        for name in ("kp", "kd", "epsilon_decay", "epsilon0", "sigma", "gain_limit"):
            assert getattr(g, name).shape == (6,), name
        for name in ("gain_beta", "gain_d", "beta0", "d0", "upper_beta", "upper_d"):
            assert getattr(g, name).shape == (6, 3), name
        # what the rule is for: each joint's loop m̄ s² + K_D s + K_P has a double pole at −ω
        # (critically damped at the bandwidth ω = 0.07/T), and its sampled damping
        # ν = K_D T / m̄ = 2ωT (docs/derivation.md §8.1)
        for i in range(6):
            poles = np.roots([ROUGH6[i], g.kd[i], g.kp[i]])
            np.testing.assert_allclose(poles, [-omega, -omega], rtol=1e-6)
        np.testing.assert_allclose(g.kd * T / ROUGH6, 2.0 * omega * T, rtol=1e-14)
        assert g.gamma == pytest.approx(gamma, rel=1e-14)
        np.testing.assert_allclose(g.gain_beta, 50.0 * RATED6[:, None] * np.ones(3))
        np.testing.assert_allclose(g.gain_d, 50.0 * RATED6[:, None] * np.ones(3))
        np.testing.assert_allclose(g.epsilon0, 2e-3 * RATED6)
        np.testing.assert_array_equal(g.epsilon_decay, 0.5)
        np.testing.assert_array_equal(g.beta0, 0.0)
        np.testing.assert_array_equal(g.d0, 0.0)
        if law_name == "paper":
            np.testing.assert_array_equal(g.sigma, 0.0)
            assert np.all(np.isposinf(g.gain_limit))
            assert np.all(np.isposinf(g.upper_beta)) and np.all(np.isposinf(g.upper_d))
        else:
            np.testing.assert_array_equal(g.sigma, 0.2)
            assert np.all(np.isfinite(g.gain_limit))
            np.testing.assert_allclose(g.gain_limit, 0.1 * ROUGH6 / (gamma * T), rtol=1e-14)
            np.testing.assert_array_equal(g.upper_beta, RATED6[:, None] * np.ones(3))
            np.testing.assert_array_equal(g.upper_d, RATED6[:, None] * np.ones(3))
    # The default law and rules.
    g = default_gains(ROUGH6, RATED6, 1e-3)
    r = GainRules()
    omega = r.bandwidth_factor / 1e-3
    np.testing.assert_allclose(g.kp, ROUGH6 * omega**2, rtol=1e-14)
    np.testing.assert_allclose(g.gain_limit, r.floor_margin * ROUGH6 / (g.gamma * 1e-3))
    assert g.gamma == pytest.approx(r.gamma_factor / omega)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"rough_inertia": [1.0, -0.5, 1.0]}, "rough_inertia"),
        ({"rough_inertia": [1.0, 0.0, 1.0]}, "rough_inertia"),
        ({"rated_torque": [10.0, 10.0]}, "rated_torque"),
        ({"rated_torque": [10.0, np.nan, 10.0]}, "rated_torque"),
        ({"law": "magic"}, "controller.law"),
        ({"control_period": 0.0}, "control_rate"),
        ({"control_period": -1e-3}, "control_rate"),
    ],
)
def test_default_gains_reject_bad_inputs(kwargs, field):
    args = {
        "rough_inertia": [1.0, 0.5, 1.0],
        "rated_torque": [10.0, 10.0, 10.0],
        "control_period": 1e-3,
    } | kwargs
    with pytest.raises(ConfigError) as info:
        default_gains(**args)
    assert field in info.value.field
    assert field in str(info.value)


def test_gains_reject_initial_estimates_outside_the_box():
    g = _gains6()
    fields = {f: getattr(g, f) for f in AdaptiveGains.__dataclass_fields__}
    fields["beta0"] = g.upper_beta * 2
    with pytest.raises(ConfigError, match="beta0"):
        AdaptiveGains(**fields)


def test_round_up_inertia():
    rng = np.random.default_rng(18)
    x = 10.0 ** rng.uniform(-5, 3, 3000)
    r = round_up_inertia(x)
    assert np.all(r >= x)
    assert np.all(r >= 1e-3)
    exp = np.floor(np.log10(r) + 1e-12)
    mant = r / 10.0**exp
    np.testing.assert_allclose(mant, np.round(mant), rtol=0, atol=1e-9)  # one figure
    assert np.all((np.round(mant) >= 1) & (np.round(mant) <= 9))
    # Smallest such number: the next smaller one-figure number lies below the input.
    m = np.round(mant)
    lower = np.where(m > 1, (m - 1) * 10.0**exp, 0.9 * 10.0**exp)
    big = x > 1e-3
    assert np.all(lower[big] < x[big])
    np.testing.assert_array_equal(r[~big], 1e-3)
    np.testing.assert_allclose(
        round_up_inertia([1.46, 0.16, 2.0, 0.3, 9.5, 0.0075, 1e-4, 0.0, 0.0123]),
        [2.0, 0.2, 2.0, 0.3, 10.0, 0.008, 1e-3, 1e-3, 0.02],
        rtol=1e-12,
    )


# --------------------------------------------------------------------- P > 0, Q > 0 (3.20), (3.23)


def _scenario_for(robot_name: str):
    for f in SCENARIO_FILES:
        scn = load_scenario(f)
        # known stiffness: the reference is planned before the run (it has a trajectory)
        if scn.robot.model == robot_name and scn.controller.stiffness == "known":
            return scn
    return None


def _rest_setup(robot_name: str):
    """Robot at rest posture and its default gains, as build_setup would choose them."""
    robot = load_robot(robot_name)
    scn = parse_scenario(
        {
            "name": f"{robot_name}-rest",
            "robot": {"model": robot_name},
            "surface": {
                "shape": "plane",
                "point": [0, 0, 0],
                "normal": [0, 0, 1],
                "stiffness": 1e4,
            },
            "task": {
                "duration": 1.0,
                "force": {"profile": "constant", "value": 5.0},
                "path": {"profile": "hold", "at": [0.0] if robot.planar else [0.0, 0.0]},
            },
        }
    )
    gains, _, _ = build_gains(scn, robot, robot, robot.q_rest)
    q = np.array(robot.q_rest)[None, :]
    return robot, gains, q, np.zeros_like(q)


def _min_eig(a: np.ndarray) -> tuple[float, float]:
    lam = np.linalg.eigvalsh(0.5 * (a + a.T))
    return float(lam[0]), float(np.abs(lam).max())


@pytest.mark.parametrize("robot_name", robot_names())
def test_default_gains_make_p_and_q_positive_definite(robot_name):
    scn = _scenario_for(robot_name)
    if scn is not None:
        setup = build_setup(scn)
        robot, g = setup.robot, setup.controller.gains
        q_path, v_path = setup.reference.trajectory.q_d, setup.reference.trajectory.v_d
    else:
        robot, g, q_path, v_path = _rest_setup(robot_name)
    KP, KD, gam = np.diag(g.kp), np.diag(g.kd), g.gamma
    worst = {"P": np.inf, "gKD-M": np.inf, "Q": np.inf}
    for q, v in zip(q_path, v_path, strict=True):
        M = robot.mass_matrix(q)
        C = robot.coriolis_matrix(q, v)  # at q̇ = q̇_d
        lower = gam * KD - M
        mats = {
            "P": np.block([[KD + gam * KP, M], [M, gam * M]]),
            "gKD-M": lower,
            "Q": np.block([[KP, -C.T / 2], [-C / 2, lower]]),
        }
        for key, a in mats.items():
            lam_min, lam_max = _min_eig(a)
            assert lam_min > 1e-12 * lam_max, (
                f"{robot_name}: {key} not positive definite at q = {np.round(q, 4).tolist()}: "
                f"min eigenvalue {lam_min:.3e} (max {lam_max:.3e})"
            )
            worst[key] = min(worst[key], lam_min)
    assert all(np.isfinite(list(worst.values())))


def test_adaptation_stops_inside_the_floored_boundary_layer():
    """|z| ≤ ρ̂/k_max: only the leakage acts; outside, the drive is |z| − ρ̂/k_max (S&L §7.3)."""
    g = default_gains(ROUGH6, RATED6, PERIOD)
    jp = law.pack_joint_params(g.for_joint(1))
    js = np.array([5.0, 1.0, 0.5, 4.0, 0.5, 0.2, 0.3, 0.0])
    rho = law.compute_rho(js[0:3], js[3:6], 0.2, 0.1, 0.21, 0.05)
    layer = rho / g.gain_limit[1]
    inside = _joint_rates(jp, js, 0.21, 0.05, 0.2, 0.1, 0.5 * layer, rho=rho)
    leak = -g.sigma[1] * (js[0:3] - g.beta0[1])
    np.testing.assert_allclose(inside[0:3], leak, rtol=1e-14)
    outside = _joint_rates(jp, js, 0.21, 0.05, 0.2, 0.1, 3.0 * layer, rho=rho)
    w = np.array([1.0, 0.2, 0.1])
    np.testing.assert_allclose(outside[0:3], g.gain_beta[1] * 2.0 * layer * w + leak, rtol=1e-12)
    assert law.compute_adaptation_drive(0.3, 2.0, np.inf, 0.0) == 0.3  # the paper's law: |z|


def test_estimates_settle_inside_their_bounds_in_a_long_run():
    """40 s of the shipped UR5 scenario under its constant load. Started bumplessly, the
    servos already hold what they must: the estimates do not move at all (adaptation has nothing
    to learn; docs/adaptation.md). Started from zero torque and zero estimates, they rise and
    stop: constant at the end, none on its projection bound."""
    from adcc.run import run_setup

    data = load_yaml((SCENARIO_DIR / "ur5-plane-known-stiffness.yaml").read_text())
    data["task"]["duration"] = 40.0
    setup = build_setup(parse_scenario(data))
    beta = run_setup(setup).record.signals["adaptive.beta_hat"]
    np.testing.assert_array_equal(beta[-1], beta[0])
    data["controller"]["start"] = "zero"
    setup = build_setup(parse_scenario(data))
    rec = run_setup(setup).record
    g = setup.controller.gains
    beta = rec.signals["adaptive.beta_hat"]
    d_hat = rec.signals["adaptive.d_hat"]
    assert (beta[-1] < g.upper_beta * 0.99).all() and (d_hat[-1] < g.upper_d * 0.99).all()
    # from 0 they rise (shoulder and elbow to a few N·m: the layer's ceiling; the integral
    # term carries the static load, docs/adaptation.md)
    assert np.abs(beta[0]).max() == 0.0 and (beta[-1][:, 0] > 1.0).sum() >= 2
    last_second = beta[-1000:]
    assert np.abs(last_second - last_second[-1]).max() < 0.02 * beta[-1].max()


def test_adaptation_recovers_from_a_payload_pickup_that_frozen_estimates_cannot():
    """The ablation of docs/adaptation.md, short: after the load change, the adaptive servo
    brings the force back; the same servo with its learned estimates frozen does not."""
    from adcc.run import run_setup
    from adcc.scenario import load_yaml, merge_updates

    text = (SCENARIO_DIR / "ur5-plane-payload-pickup.yaml").read_text()
    adaptive = run_setup(build_setup(parse_scenario(load_yaml(text)))).record
    k = int(np.searchsorted(adaptive.t, 3.9))
    learned = {"beta0": adaptive.signals["adaptive.beta_hat"][k].tolist(),
               "d0": adaptive.signals["adaptive.d_hat"][k].tolist()}  # fmt: skip
    data = merge_updates(load_yaml(text), {"controller": {"adaptation": "off", "gains": learned,
                                                          "start": "zero"}})  # fmt: skip
    frozen = run_setup(build_setup(parse_scenario(data))).record
    tail = adaptive.t >= 7.2
    err_a = np.abs(adaptive.f_n - adaptive.f_nd)[tail].mean()
    err_f = np.abs(frozen.f_n - frozen.f_nd)[tail].mean()
    before = (adaptive.t > 3.0) & (adaptive.t < 4.0)
    assert np.abs(frozen.f_n - adaptive.f_n)[before].max() < 0.2  # same until the pickup
    assert err_a < 0.02 * 10.0 and err_f > 10.0 * err_a
    np.testing.assert_array_equal(frozen.signals["adaptive.beta_hat"][-1],
                                  np.asarray(learned["beta0"]))  # fmt: skip


def test_adaptation_follows_a_load_that_moves_with_the_posture():
    """ur5-plane-long-stroke (docs/adaptation.md): along a 40 cm stroke the gravity load grows;
    the adaptive servo ends within 0.6 N of 10 N, the same servo with adaptation off 6 N off,
    and a fixed generous ceiling (β̂₁ = rated, adaptation off) does as well as adaptation."""
    from adcc.run import run_setup
    from adcc.scenario import load_yaml, merge_updates

    text = (SCENARIO_DIR / "ur5-plane-long-stroke.yaml").read_text()
    adaptive = run_setup(build_setup(parse_scenario(load_yaml(text))))
    off = run_setup(build_setup(parse_scenario(merge_updates(
        load_yaml(text), {"controller": {"adaptation": "off"}}))))  # fmt: skip
    rated = adaptive.setup.robot.rated_torque
    ceiling = run_setup(build_setup(parse_scenario(merge_updates(load_yaml(text), {"controller": {
        "adaptation": "off", "start": "zero",
        "gains": {"beta0": [[float(r), 0.0, 0.0] for r in rated]}}}))))  # fmt: skip
    a, o, c = (r.metrics["force_final_error"] for r in (adaptive, off, ceiling))
    assert a < 0.6 and o > 5.0 and abs(c - a) < 0.1 * a, (a, o, c)
    beta = adaptive.record.signals["adaptive.beta_hat"]
    assert beta[-1].sum() > beta[0].sum() + 2.0  # [N·m] the estimates rose with the load

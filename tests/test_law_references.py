"""Every controller of the registry, one step at a time, against its equation (issue 26, item 1).

At random states, references and observations (a random surface frame, random measured and
wanted forces, a random controller state) on every arm of the registry, each law's torque and
state derivative are recomputed here from Pinocchio's Python API (``pin.crba``,
``pin.nonLinearEffects``, ``pin.computeGeneralizedGravity``, ``pin.computeFrameJacobian``,
``pin.log3``) on the controller's own model and from the law's equation in docs/controllers.md,
and must agree to round-off. Nothing here calls adcc's compiled laws except the controller
under test; the gains are read from the controller (they are its inputs, not its law).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin
import pytest

from adcc.scenario import build_setup, parse_scenario
from adcc.types import make_observation, make_reference
from conftest import designed_controllers, short_scenario

ARMS = ("planar2-line-known-stiffness", "planar3-line-known-stiffness",
        "ur5-plane-known-stiffness", "panda-plane-known-stiffness")  # fmt: skip
#: Relative round-off allowed between the law and its reference.
RTOL = 1e-9


#: What the per-joint servos' test adds to the default design, so that every branch of the law
#: runs: a drive rate limit (its anti-windup reads τ_m), a dead zone and a leakage.
SERVO_EDITS = (("actuators.torque_rate_limit", 2000.0), ("controller.gains.dead_zone", 2e-3),
               ("controller.gains.sigma", 0.5))  # fmt: skip


@functools.cache
def _controller(arm: str, name: str, edits: tuple = ()):
    """The setup of the default design (nominal model) of ``name`` on ``arm``."""
    data = short_scenario(arm, {"controller.type": name, **dict(edits)}, 0.05)
    return build_setup(parse_scenario(data))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A random surface frame (columns t1, t2, n_out): never close to the identity."""
    w = rng.normal(size=3)
    w *= rng.uniform(0.5, 2.5) / np.linalg.norm(w)
    return pin.exp3(w)


def _random_inputs(setup, rng: np.random.Generator, f_m: float):
    """(q, q̇, q_d, q̇_d, frame, f_nd, τ_m) near the start posture."""
    n = setup.robot.nq
    q0 = np.asarray(setup.q0, dtype=float)
    q = q0 + rng.uniform(-0.05, 0.05, n)
    q_d = q0 + rng.uniform(-0.05, 0.05, n)
    v = rng.uniform(-0.5, 0.5, n)
    v_d = rng.uniform(-0.5, 0.5, n)
    frame = _random_rotation(rng)
    f_nd = rng.uniform(2.0, 20.0)
    tau_m = rng.uniform(-5.0, 5.0, n)
    force = -f_m * frame[:, 2]
    obs = make_observation(0.0, q, v, force=force, frame=frame, torque=tau_m)
    ref = make_reference(q_d, v_d, f_nd=f_nd, depth_d=1e-3)
    return obs, ref


# ------------------------------------------------------------ the model, from Pinocchio's API


def _kinematics(robot, q):
    """(p (3,), R (3, 3), J (6, n) LOCAL_WORLD_ALIGNED) of the tool at q."""
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    fid = robot.tool_frame_id
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    M = data.oMf[fid]
    return M.translation.copy(), M.rotation.copy(), J.copy()


def _gravity(robot, q):
    return pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q).copy()


def _task(ctrl, obs, ref):
    """(e_x, ė_x, J_x, n_in) on the controller's task rows: docs/controllers.md's notation."""
    rows = list(ctrl.rows)
    p, R, J = _kinematics(ctrl.robot, obs.q)
    p_d, R_d, J_d = _kinematics(ctrl.robot, ref.q_d)
    e6 = np.concatenate([p_d - p, pin.log3(R_d @ R.T)])
    de6 = J_d @ ref.qdot_d - J @ obs.qdot
    n6 = np.concatenate([-obs.frame[:, 2], np.zeros(3)])
    return e6[rows], de6[rows], J[rows], n6[rows]


def _null_space_pd(ctrl, Jx, obs, ref):
    """(I − J_xᵀ(J_xJ_xᵀ)⁻¹J_x)(K_P e + K_D ė) for a redundant arm, else 0."""
    m, n = Jx.shape
    z = ctrl.kp * (ref.q_d - obs.q) + ctrl.kd * (ref.qdot_d - obs.qdot)
    if n <= m:
        return np.zeros(n)
    return z - Jx.T @ np.linalg.solve(Jx @ Jx.T, Jx @ z)


# --------------------------------------------------------------------- the laws, as the docs say


def _pd(ctrl, obs, ref, state):
    return ctrl.kp * (ref.q_d - obs.q) + ctrl.kd * (ref.qdot_d - obs.qdot), None


def _pd_gravity(ctrl, obs, ref, state):
    tau, _ = _pd(ctrl, obs, ref, state)
    return tau + _gravity(ctrl.robot, obs.q), None


def _computed_torque(ctrl, obs, ref, state):
    """τ = M̂(q)(K_P e + K_D ė) + ĥ(q, q̇) − Ĵ_pᵀ f_nd n_out."""
    model = ctrl.robot.model
    data = model.createData()
    a = ctrl.kp * (ref.q_d - obs.q) + ctrl.kd * (ref.qdot_d - obs.qdot)
    M = pin.crba(model, data, obs.q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, model.createData(), obs.q, obs.qdot)
    _, _, J = _kinematics(ctrl.robot, obs.q)
    return M @ a + h - J[:3].T @ (ref.f_nd * obs.frame[:, 2]), None


def _force_command(gains, integral, f_nd, f_m):
    """f_cmd = f_nd + k_fp (f_nd − f_m) + k_fi ∫ and d/dt ∫ with its holds."""
    k_fp, k_fi, limit, f_contact = gains
    f_cmd = f_nd + k_fp * (f_nd - f_m) + k_fi * integral
    rate = f_nd - f_m
    if f_m <= f_contact:
        rate = 0.0
    elif (k_fi * integral >= limit and rate > 0) or (k_fi * integral <= -limit and rate < 0):
        rate = 0.0
    return f_cmd, rate


def _task_space(ctrl, obs, ref, state, hybrid):
    """F = S̄(K e_x + D ė_x) + P D ė_x + f_cmd n_in; τ = J_xᵀF + ĝ(q) + the null-space PD."""
    e, de, Jx, n_in = _task(ctrl, obs, ref)
    f_cmd, rate = _force_command(ctrl.force_gains, state[0], ref.f_nd, obs.f_n)
    K, D = ctrl.stiffness, ctrl.damping
    P = np.outer(n_in, n_in)
    in_contact = obs.f_n > ctrl.force_gains[3]
    S = np.eye(len(e)) - P if hybrid and in_contact else np.eye(len(e))
    F = S @ (K @ e + D @ de) + (P @ D @ de if hybrid and in_contact else 0.0) + f_cmd * n_in
    tau = Jx.T @ F + _gravity(ctrl.robot, obs.q) + _null_space_pd(ctrl, Jx, obs, ref)
    return tau, np.array([rate])


def _impedance(ctrl, obs, ref, state):
    """τ = J_xᵀ(K e_x + D ė_x + f_nd n_in) + ĝ(q) (+ the null-space PD)."""
    e, de, Jx, n_in = _task(ctrl, obs, ref)
    F = ctrl.stiffness @ e + ctrl.damping @ de + ref.f_nd * n_in
    return Jx.T @ F + _gravity(ctrl.robot, obs.q) + _null_space_pd(ctrl, Jx, obs, ref), None


def _admittance(ctrl, obs, ref, state):
    """q_ref = q_d + J_x⁺(q_d) n_in δ_a, δ̇_a = k_a (f_nd − f_m) (held without contact and at
    ±δ_max); τ = K_P(q_ref − q) + K_D(q̇_ref − q̇) + ĝ(q)."""
    delta = state[0]
    rate = ctrl.admittance * (ref.f_nd - obs.f_n)
    if obs.f_n <= ctrl.contact_force:
        rate = 0.0
    elif (delta >= ctrl.max_shift and rate > 0) or (delta <= -ctrl.max_shift and rate < 0):
        rate = 0.0
    rows = list(ctrl.rows)
    _, _, J_d = _kinematics(ctrl.robot, ref.q_d)
    Jx = J_d[rows]
    n_in = np.concatenate([-obs.frame[:, 2], np.zeros(3)])[rows]
    shift = Jx.T @ np.linalg.solve(Jx @ Jx.T, n_in)
    q_ref = ref.q_d + shift * delta
    v_ref = ref.qdot_d + shift * rate
    tau = ctrl.kp * (q_ref - obs.q) + ctrl.kd * (v_ref - obs.qdot) + _gravity(ctrl.robot, obs.q)
    return tau, np.array([rate])


def _servo_joint(g, i, js, q, v, q_d, v_d, tau_m, dt):
    """One joint of the paper's servo ((3.5), (3.13)–(3.16), derivation §6), plain floats.

    Returns (τ_i, the joint's state after dt)."""
    beta, dhat, eps, integ = js[0:3], js[3:6], js[6], js[7]
    e1, e2 = q - q_d, v - v_d
    z = e1 + g.gamma * e2 + g.integral_rate[i] * integ
    w = (1.0, abs(q_d), abs(v_d))
    phi = (1.0, abs(q), abs(v))
    rho = sum(beta[k] * w[k] + dhat[k] * phi[k] for k in range(3))
    eps_eff = max(eps, rho * rho / g.gain_limit[i])
    u = -rho * rho * z / eps_eff if rho * abs(z) <= eps_eff else -rho * math.copysign(1.0, z)
    wanted = u - g.kp[i] * e1 - g.kd[i] * e2
    limit = g.torque_limit[i]
    tau = min(max(wanted, -limit), limit)
    held = abs(wanted) > limit or abs(tau - tau_m) > g.torque_step_limit[i]
    drive = max(abs(z) - rho / g.gain_limit[i] - g.dead_zone[i], 0.0)
    new = np.array(js, dtype=float)
    for k in range(3):
        rb = g.gain_beta[i, k] * drive * w[k] - g.sigma[i] * (beta[k] - g.beta0[i, k])
        rd = g.gain_d[i, k] * drive * phi[k] - g.sigma[i] * (dhat[k] - g.d0[i, k])
        if held or (beta[k] <= 0 and rb < 0) or (beta[k] >= g.upper_beta[i, k] and rb > 0):
            rb = 0.0
        if held or (dhat[k] <= 0 and rd < 0) or (dhat[k] >= g.upper_d[i, k] and rd > 0):
            rd = 0.0
        new[k] = min(max(beta[k] + dt * rb, 0.0), g.upper_beta[i, k])
        new[3 + k] = min(max(dhat[k] + dt * rd, 0.0), g.upper_d[i, k])
    new[6] = eps * math.exp(-g.epsilon_decay[i] * dt)
    a = g.integral_rate[i] * integ
    windup = (a >= g.integral_limit[i] and e1 > 0) or (a <= -g.integral_limit[i] and e1 < 0)
    new[7] = integ + dt * (0.0 if windup or held else e1)
    if g.integral_rate[i] > 0:
        b = g.integral_limit[i] / g.integral_rate[i]
        new[7] = min(max(new[7], -b), b)
    return tau, new


def _servo_step(ctrl, obs, ref, state, dt, observer=False):
    """The n joint servos, joint by joint (the DOB: the servo on what the observer leaves,
    d̂_i = z_i + L m̄_i q̇_i, ż_i = −L z_i − L(L m̄_i q̇_i + τ_m,i), τ_i = τ_servo,i − d̂_i)."""
    g, n = ctrl.gains, ctrl.n
    tau = np.empty(n)
    new = np.array(state, dtype=float)
    for i in range(n):
        js = state[8 * i : 8 * i + 8]
        d_hat = 0.0
        tau_servo_m = obs.torque[i]
        if observer:
            mbar, L, zo = ctrl.observer_inertia[i], ctrl.observer_bandwidth[i], state[8 * n + i]
            d_hat = zo + L * mbar * obs.qdot[i]
            tau_servo_m = obs.torque[i] + d_hat
            new[8 * n + i] = zo + dt * (-L * zo - L * (L * mbar * obs.qdot[i] + obs.torque[i]))
        t_i, new[8 * i : 8 * i + 8] = _servo_joint(g, i, js, obs.q[i], obs.qdot[i], ref.q_d[i],
                                                   ref.qdot_d[i], tau_servo_m, dt)  # fmt: skip
        limit = g.torque_limit[i]
        tau[i] = min(max(t_i - d_hat, -limit), limit)
    return tau, new


REFERENCES = {
    "pd": _pd,
    "pd_gravity": _pd_gravity,
    "computed_torque": _computed_torque,
    "impedance": _impedance,
    "hybrid": lambda c, o, r, s: _task_space(c, o, r, s, hybrid=True),
    "parallel": lambda c, o, r, s: _task_space(c, o, r, s, hybrid=False),
    "admittance": _admittance,
}
#: The per-joint servos (a sampled step of their own): the paper's, and the DOB's.
SERVOS = {"adaptive_decentralized": False, "pid": False, "adaptive_position": False,
          "dob_decentralized": True}  # fmt: skip


def test_every_registered_controller_has_a_reference_here():
    assert set(designed_controllers()) == set(REFERENCES) | set(SERVOS)  # exported: test_export


def _random_servo_state(ctrl, rng):
    """A random state inside the estimates' boxes (and an observer state for the DOB)."""
    g, n = ctrl.gains, ctrl.n
    state = ctrl.get_state()
    for i in range(n):
        ub = np.minimum(g.upper_beta[i], 50.0)
        ud = np.minimum(g.upper_d[i], 50.0)
        state[8 * i : 8 * i + 3] = rng.uniform(0.0, 1.0, 3) * ub
        state[8 * i + 3 : 8 * i + 6] = rng.uniform(0.0, 1.0, 3) * ud
        state[8 * i + 6] = state[8 * i + 6] * rng.uniform(0.1, 1.0)
        state[8 * i + 7] = rng.uniform(-0.02, 0.02)
    if state.size > 8 * n:
        state[8 * n :] = rng.uniform(-5.0, 5.0, state.size - 8 * n)
    return state


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("name", sorted(REFERENCES))
@pytest.mark.parametrize("contact", [True, False])
def test_each_centralized_law_is_its_equation_at_random_states(arm, name, contact):
    """τ (and the state's derivative) of the law against the equation of docs/controllers.md
    on Pinocchio's Python API, in contact (f_m above the loops' threshold) and without; a
    random surface frame, so a normal read as a row of the frame, a dropped velocity term, a
    swapped gain or a flipped sign each leave round-off far behind."""
    ctrl = _controller(arm, name).controller
    rng = np.random.default_rng(26)
    for _ in range(5):
        f_m = rng.uniform(1.0, 30.0) if contact else 0.1
        obs, ref = _random_inputs(_controller(arm, name), rng, f_m)
        if ctrl.state.size:
            ctrl.set_state(rng.uniform(-0.01, 0.01, ctrl.state.size)
                           if name == "admittance" else rng.uniform(-2.0, 2.0, 1))  # fmt: skip
        want_tau, want_rate = REFERENCES[name](ctrl, obs, ref, ctrl.get_state())
        got = ctrl.compute_output(obs, ref).tau
        scale = np.abs(want_tau).max()
        np.testing.assert_allclose(got, want_tau, rtol=0.0, atol=RTOL * scale + 1e-12)
        if want_rate is not None:
            np.testing.assert_allclose(ctrl.compute_state_derivative(obs, ref), want_rate,
                                       rtol=1e-12, atol=1e-15)  # fmt: skip
            before = ctrl.get_state()
            ctrl.compute(obs, ref, 1e-3)  # a sampled period: an explicit Euler step
            np.testing.assert_allclose(ctrl.get_state(), before + 1e-3 * want_rate,
                                       rtol=1e-12, atol=1e-15)  # fmt: skip
    ctrl.reset()


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("name", sorted(SERVOS))
def test_each_per_joint_servo_is_its_equation_at_random_states(arm, name):
    """A sampled step of the per-joint servos (τ and the state after the period) against the
    paper's law written joint by joint here, at random states inside the estimates' boxes and
    random drive torques τ_m (the rate limit's anti-windup reads them; the DOB's observer too)."""
    edits = SERVO_EDITS if name != "pid" else SERVO_EDITS[:2]  # (pid: no leakage)
    setup = _controller(arm, name, edits)
    ctrl = setup.controller
    g = ctrl.gains
    assert np.isfinite(g.torque_step_limit).all() and (g.dead_zone > 0).all()
    rng = np.random.default_rng(262)
    dt = 1.0 / setup.scenario.simulation.control_rate
    held = []
    for _ in range(8):
        obs, ref = _random_inputs(setup, rng, 5.0)
        state = _random_servo_state(ctrl, rng)
        ctrl.set_state(state)
        tau, _ = _servo_step(ctrl, obs, ref, state, dt, observer=SERVOS[name])
        # τ_m within ±2 Δτ_max of the law's torque: about half the joints are held
        obs = obs._replace(torque=tau + rng.uniform(-2.0, 2.0, ctrl.n) * g.torque_step_limit)
        held.append(np.abs(tau - obs.torque) > g.torque_step_limit)
        want_tau, want_state = _servo_step(ctrl, obs, ref, state, dt, observer=SERVOS[name])
        got = ctrl.compute(obs, ref, dt).tau
        np.testing.assert_allclose(got, want_tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ctrl.get_state(), want_state, rtol=1e-12, atol=1e-14)
    assert 0 < np.mean(held) < 1
    ctrl.reset()

"""The per-joint adaptive law of the paper, eqs. (3.5), (3.13)–(3.16), in corrected form.

This module is the one copy of the law. Every function is **one joint's servo**: it reads that
joint's gains ``jp``, its states ``js`` and its own signals (q_i, q̇_i, q_d,i, q̇_d,i) and
nothing else. The n-joint controller (:mod:`adcc.controllers.adaptive_decentralized`) is a loop
of these over the joints, and :class:`~adcc.controllers.AdaptiveJointServo` runs one of them
from scalars, as a joint drive would. All functions are compiled with numba; the compiled
simulation loop calls the same code. The derivation of the signs and of the sampled-loop
remedies is in ``docs/derivation.md``.

Per-joint gains ``jp`` (:data:`JOINT_PARAMS` entries)::

    0 kp  1 kd  2 γ  3:6 Γ (β̂)  6:9 Γ̄ (d̂)  9 g (ε decay)  10 ε(t0)  11:14 β̂(t0)  14:17 d̂(t0)
    17 σ  18:21 upper β̂  21:24 upper d̂  24 k_max (gain limit)  25 κ_I  26 anti-windup limit
    27 τ_max (the drive's torque limit)  28 ∫e1(t0) (the bumpless start)
    29 Δτ_max (the most the drive's torque can change in one control period: its rate limit)
    30 Δ (dead zone of the adaptation [rad]: the joint's own noise floor of z; 0 = none)

Per-joint state ``js`` (:data:`JOINT_STATE` entries)::

    0:3 β̂_i  3:6 d̂_i  6 ε_i  7 ∫e1 dt

Per-joint output (:data:`JOINT_OUTPUT` entries): ``τ_i, u_i, z_i, ρ̂_i, ε_eff,i, saturated``.

Saturation: a drive cannot apply more than its rated torque τ_max, nor change its torque by
more than Δτ_max in one period. When the law asks for more than τ_max, or for a torque more
than Δτ_max away from the one the drive applied over the last period (τ_m,i, which the drive
reports), the servo does not integrate its estimates or ∫e1 in that period (conditional
integration, the classic anti-windup of PID drives, Åström & Hägglund 2006 §3.5); it applies
±τ_max at most (the drive limits the rate); ε keeps decaying. τ_max = Δτ_max = inf is the
paper's law.
"""

from __future__ import annotations

import math

import numpy as np

from adcc._jit import inline, view
from adcc.layout import layout

#: One joint's gains ``jp`` (module docstring).
JOINT = layout(
    "JointParams", kp=1, kd=1, gamma=1, gain_beta=3, gain_d=3, epsilon_decay=1, epsilon0=1,
    beta0=3, d0=3, sigma=1, upper_beta=3, upper_d=3, gain_limit=1, integral_rate=1,
    integral_limit=1, torque_limit=1, integral0=1, torque_step_limit=1, dead_zone=1,
)  # fmt: skip
#: One joint's state ``js``.
STATE = layout("JointState", beta_hat=3, d_hat=3, epsilon=1, integral=1)
#: One joint's output.
OUT = layout("JointOutput", tau=1, u=1, z=1, rho=1, epsilon=1, saturated=1)

JOINT_PARAMS = int(JOINT.size)
JOINT_STATE = int(STATE.size)
JOINT_OUTPUT = int(OUT.size)


@inline
def compute_sliding_variable(
    e1: float, e2: float, gamma: float, integral: float, integral_rate: float
) -> float:
    """z = e1 + γ e2 + κ_I ∫e1 dt [rad].

    With κ_I = 0 this is N6 of the paper. κ_I > 0 gives the integral sliding variable of
    Slotine & Li (1991, §7.2), a sampled-loop remedy (docs/derivation.md §6.3): inside the
    boundary layer u is a finite spring on z, and only the integral removes the static error
    that this spring leaves.

    Args:
        e1: q − q_d [rad].
        e2: q̇ − q̇_d [rad/s].
        gamma: γ [s].
        integral: ∫e1 dt [rad·s] (the joint's integral state).
        integral_rate: κ_I [1/s].
    """
    return e1 + gamma * e2 + integral_rate * integral


@inline
def compute_rho(
    beta_hat: np.ndarray, d_hat: np.ndarray, q_d: float, v_d: float, q: float, v: float
) -> float:
    """Compensation magnitude ρ̂_i = β̂_iᵀ w(ξ_d,i) + d̂_iᵀ φ_i [N·m], eq. (3.13).

    The regressors are w(ξ_d,i) = (1, |q_d,i|, |q̇_d,i|) of (3.12) and φ_i = (1, |q_i|, |q̇_i|)
    of N4.

    Args:
        beta_hat: β̂_i, shape (3,).
        d_hat: d̂_i, shape (3,).
        q_d, v_d: Desired position [rad] and velocity [rad/s] of the joint.
        q, v: Measured position [rad] and velocity [rad/s] of the joint.
    """
    return ((beta_hat[0] + d_hat[0]) + (beta_hat[1] * abs(q_d) + d_hat[1] * abs(q))
            + (beta_hat[2] * abs(v_d) + d_hat[2] * abs(v)))  # fmt: skip


@inline
def compute_effective_epsilon(epsilon: float, rho: float, gain_limit: float) -> float:
    """Boundary-layer parameter actually used: ε_eff = max(ε_i, ρ̂_i² / k_max,i) [N·m·rad].

    Inside the boundary layer (3.13) is the linear law u = −(ρ̂²/ε) z, a gain ρ̂²/ε [N·m/rad]
    on z. The floor keeps that gain at or below ``gain_limit`` k_max, chosen from the sample
    time (docs/derivation.md, "Sampled loop: the boundary-layer floor"). ``gain_limit = inf``
    gives the paper's pure law ε_eff = ε.
    """
    return max(epsilon, rho * rho / gain_limit)


@inline
def compute_compensation(z: float, rho: float, epsilon: float) -> float:
    """Smoothed sliding compensation u_i, eq. (3.13) with the sign corrected [N·m].

    u_i = −ρ̂_i² z_i / ε_i          if ρ̂_i |z_i| ≤ ε_i   (boundary layer)
    u_i = −ρ̂_i z_i / |z_i|         otherwise

    computed as the single expression u_i = −ρ̂_i² z_i / max(ε_i, ρ̂_i |z_i|), which is both
    branches at once. The minus sign is what makes z_i u_i ≤ 0 in the Lyapunov derivative
    (3.22); the paper prints a plus. Both branches agree on the switching surface ρ̂|z| = ε, so
    u is continuous. Requires ε_i > 0.
    """
    return -rho * rho * z / max(epsilon, rho * abs(z))


@inline
def compute_adaptation_drive(z: float, rho: float, gain_limit: float, dead_zone: float) -> float:
    """|z|_Φ,Δ = max(|z| − Φ − Δ, 0), Φ = ρ̂ / k_max: how far z is outside layer and noise [rad].

    With the boundary-layer floor, holding a static load needs |z| up to Φ = ρ̂/k_max (inside
    the layer u = −k_max z); an adaptation driven by |z| then grows for ever. Driving it by the
    distance outside the layer (Slotine & Li 1991, §7.3; Slotine & Coetsee 1986) stops it once
    the state is inside, (S9). The dead zone Δ (docs/derivation.md §6.5, (S10)) is the joint's
    own noise floor of z: the drive is never negative, so measurement noise that takes |z| past
    Φ only ever pushes the estimates up; with Δ larger than the noise, noise alone does not
    adapt (Peterson & Narendra 1982; Ioannou & Sun 1996, §8.5.4). k_max = inf and Δ = 0 (the
    paper's law) give the paper's |z|.

    Args:
        z: Sliding variable [rad].
        rho: ρ̂ [N·m].
        gain_limit: k_max [N·m/rad].
        dead_zone: Δ [rad] (0: none).
    """
    return max(abs(z) - rho / gain_limit - dead_zone, 0.0)


@inline
def compute_projection(estimate: float, rate: float, upper: float) -> float:
    """Projection of an adaptive law onto the interval [0, upper].

    A rate that would push the estimate out of the interval at its bound is set to zero
    (Ioannou & Sun 1996, §8.5.5). Returns the projected rate.
    """
    if (estimate <= 0.0 and rate < 0.0) or (estimate >= upper and rate > 0.0):
        return 0.0
    return rate


@inline
def compute_integral_rate(integral: float, e1: float, integral_rate: float, limit: float) -> float:
    """d/dt ∫e1 with anti-windup: zero when |κ_I ∫e1| is at ``limit`` [rad] and e1 pushes out."""
    a = integral_rate * integral
    if (a >= limit and e1 > 0) or (a <= -limit and e1 < 0):
        return 0.0
    return e1


@inline
def clip_integral(integral: float, integral_rate: float, limit: float) -> float:
    """∫e1 clipped so that |κ_I ∫e1| ≤ limit (after an Euler step that overshot it)."""
    if integral_rate <= 0:
        return integral
    bound = limit / integral_rate
    return min(max(integral, -bound), bound)


@inline
def joint_output(
    jp: np.ndarray,
    js: np.ndarray,
    q: float,
    v: float,
    q_d: float,
    v_d: float,
    tau_applied: float,
    out: np.ndarray,
) -> None:
    """One joint's torque at its current state (3.5), (3.13); the state is not changed.

    Args:
        jp: The joint's gains (31,).
        js: The joint's state (8,).
        q, v: Measured position [rad] and velocity [rad/s].
        q_d, v_d: Desired position [rad] and velocity [rad/s].
        tau_applied: The torque the drive applied over the last period [N·m] (what it
            reports; only its rate limit reads it).
        out: (6,) output: τ_i [N·m] (within ±τ_max), u_i [N·m], z_i [rad], ρ̂_i [N·m],
            ε_eff,i [N·m·rad], 1.0 if the drive will not apply it (more than τ_max, or more
            than Δτ_max away from τ_applied), else 0.0.
    """
    e1 = q - q_d
    e2 = v - v_d
    z = compute_sliding_variable(e1, e2, jp[JOINT.gamma], js[STATE.integral],
                                 jp[JOINT.integral_rate])  # fmt: skip
    rho = compute_rho(view(js, STATE.beta_hat, STATE.beta_hat + 3),
                      view(js, STATE.d_hat, STATE.d_hat + 3), q_d, v_d, q, v)  # fmt: skip
    eps = compute_effective_epsilon(js[STATE.epsilon], rho, jp[JOINT.gain_limit])
    u = compute_compensation(z, rho, eps)
    tau = u - jp[JOINT.kp] * e1 - jp[JOINT.kd] * e2
    limit = jp[JOINT.torque_limit]
    out[OUT.tau] = min(max(tau, -limit), limit)
    step = abs(out[OUT.tau] - tau_applied) > jp[JOINT.torque_step_limit]
    out[OUT.saturated] = 1.0 if abs(tau) > limit or step else 0.0
    out[OUT.u] = u
    out[OUT.z] = z
    out[OUT.rho] = rho
    out[OUT.epsilon] = eps


@inline
def joint_rates(
    jp: np.ndarray,
    js: np.ndarray,
    q: float,
    v: float,
    q_d: float,
    v_d: float,
    z: float,
    rho: float,
    saturated: bool,
    ds: np.ndarray,
) -> None:
    """Time derivative of one joint's state: (3.15), (3.16), (3.14) and the integral.

    β̂̇_i = Γ_i |z_i|_Φ,Δ w(ξ_d,i) − σ_i (β̂_i − β̂_i,0),
    d̂̇_i = Γ̄_i |z_i|_Φ,Δ φ_i − σ_i (d̂_i − d̂_i,0),
    with |z|_Φ,Δ the distance outside the floored boundary layer and the noise dead zone
    (:func:`compute_adaptation_drive`, (S9)–(S10)), each component projected onto [0, upper]
    (σ = 0, k_max = inf, Δ = 0 and upper = inf give the paper's law);
    ε̇_i = −g_i ε_i; d/dt ∫e1 with anti-windup. While the drive saturates, the estimates and
    ∫e1 are held (conditional integration).

    Args:
        jp, js: The joint's gains and state.
        q, v, q_d, v_d: The joint's signals.
        z: Its sliding variable (from :func:`joint_output`).
        rho: Its compensation magnitude ρ̂_i (from :func:`joint_output`).
        saturated: Whether the drive will not apply the law's torque (:func:`joint_output`).
        ds: (8,) output, laid out like the state.
    """
    ds[STATE.epsilon] = -jp[JOINT.epsilon_decay] * js[STATE.epsilon]
    if saturated:
        for j in range(6):  # β̂ and d̂
            ds[STATE.beta_hat + j] = 0.0
        ds[STATE.integral] = 0.0
        return
    az = compute_adaptation_drive(z, rho, jp[JOINT.gain_limit], jp[JOINT.dead_zone])
    sigma = jp[JOINT.sigma]
    # the regressors w(ξ_d,i) = (1, |q_d,i|, |q̇_d,i|) of (3.12) and φ_i = (1, |q_i|, |q̇_i|)
    w = (1.0, abs(q_d), abs(v_d))
    phi = (1.0, abs(q), abs(v))
    for j in range(3):
        b, d = STATE.beta_hat + j, STATE.d_hat + j
        rb = jp[JOINT.gain_beta + j] * az * w[j] - sigma * (js[b] - jp[JOINT.beta0 + j])
        rd = jp[JOINT.gain_d + j] * az * phi[j] - sigma * (js[d] - jp[JOINT.d0 + j])
        ds[b] = compute_projection(js[b], rb, jp[JOINT.upper_beta + j])
        ds[d] = compute_projection(js[d], rd, jp[JOINT.upper_d + j])
    ds[STATE.integral] = compute_integral_rate(js[STATE.integral], q - q_d,
                                               jp[JOINT.integral_rate],
                                               jp[JOINT.integral_limit])  # fmt: skip


@inline
def joint_step(
    jp: np.ndarray,
    js: np.ndarray,
    q: float,
    v: float,
    q_d: float,
    v_d: float,
    tau_applied: float,
    dt: float,
    out: np.ndarray,
    ds: np.ndarray,
) -> None:
    """One sampled control period of one joint: the torque to hold, then advance the state.

    β̂, d̂ and ∫e1 take an explicit-Euler step of dt [s] and are clipped to their bounds (which
    the step can overshoot by one step); ε is advanced exactly, ε ← ε·exp(−g dt).

    Args:
        jp, js: The joint's gains and state (updated in place).
        q, v, q_d, v_d: The joint's signals.
        tau_applied: The torque the drive applied over the last period [N·m].
        dt: Control period [s].
        out: (6,) output as in :func:`joint_output`.
        ds: (8,) workspace (receives the state derivative).
    """
    joint_output(jp, js, q, v, q_d, v_d, tau_applied, out)
    joint_rates(jp, js, q, v, q_d, v_d, out[OUT.z], out[OUT.rho], out[OUT.saturated] > 0.0, ds)
    for j in range(3):
        b, d = STATE.beta_hat + j, STATE.d_hat + j
        js[b] = min(max(js[b] + dt * ds[b], 0.0), jp[JOINT.upper_beta + j])
        js[d] = min(max(js[d] + dt * ds[d], 0.0), jp[JOINT.upper_d + j])
    js[STATE.epsilon] = js[STATE.epsilon] * math.exp(-jp[JOINT.epsilon_decay] * dt)
    integral = js[STATE.integral] + dt * ds[STATE.integral]
    js[STATE.integral] = clip_integral(integral, jp[JOINT.integral_rate],
                                       jp[JOINT.integral_limit])  # fmt: skip


#: What a joint's gain takes where :meth:`AdaptiveGains.for_joint` leaves it out.
_DEFAULTS = {"torque_limit": np.inf, "integral0": 0.0, "torque_step_limit": np.inf,
             "dead_zone": 0.0}  # fmt: skip


def pack_joint_params(g: dict) -> np.ndarray:
    """The gain vector (:data:`JOINT`) of one joint from :meth:`AdaptiveGains.for_joint`'s
    dict."""
    jp = np.empty(JOINT_PARAMS)
    for field, size in JOINT.sizes.items():
        k = JOINT[field]
        jp[k : k + size] = g[field] if field in g else _DEFAULTS[field]
    return jp


def initial_joint_state(jp: np.ndarray) -> np.ndarray:
    """The state (:data:`STATE`) of one joint at t0: β̂(t0), d̂(t0), ε(t0), ∫e1(t0)."""
    js = np.zeros(JOINT_STATE)
    js[STATE.beta_hat : STATE.beta_hat + 3] = jp[JOINT.beta0 : JOINT.beta0 + 3]
    js[STATE.d_hat : STATE.d_hat + 3] = jp[JOINT.d0 : JOINT.d0 + 3]
    js[STATE.epsilon] = jp[JOINT.epsilon0]
    js[STATE.integral] = jp[JOINT.integral0]
    return js

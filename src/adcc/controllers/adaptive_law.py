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

JOINT_PARAMS = 31
JOINT_STATE = 8
JOINT_OUTPUT = 6


@inline
def compute_sliding_variable(e1, e2, gamma, integral, integral_rate):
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
def compute_rho(beta_hat, d_hat, q_d, v_d, q, v):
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
def compute_effective_epsilon(epsilon, rho, gain_limit):
    """Boundary-layer parameter actually used: ε_eff = max(ε_i, ρ̂_i² / k_max,i) [N·m·rad].

    Inside the boundary layer (3.13) is the linear law u = −(ρ̂²/ε) z, a gain ρ̂²/ε [N·m/rad]
    on z. The floor keeps that gain at or below ``gain_limit`` k_max, chosen from the sample
    time (docs/derivation.md, "Sampled loop: the boundary-layer floor"). ``gain_limit = inf``
    gives the paper's pure law ε_eff = ε.
    """
    return max(epsilon, rho * rho / gain_limit)


@inline
def compute_compensation(z, rho, epsilon):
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
def compute_adaptation_drive(z, rho, gain_limit, dead_zone):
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
def compute_projection(estimate, rate, upper):
    """Projection of an adaptive law onto the interval [0, upper].

    A rate that would push the estimate out of the interval at its bound is set to zero
    (Ioannou & Sun 1996, §8.5.5). Returns the projected rate.
    """
    if (estimate <= 0.0 and rate < 0.0) or (estimate >= upper and rate > 0.0):
        return 0.0
    return rate


@inline
def compute_integral_rate(integral, e1, integral_rate, limit):
    """d/dt ∫e1 with anti-windup: zero when |κ_I ∫e1| is at ``limit`` [rad] and e1 pushes out."""
    a = integral_rate * integral
    if (a >= limit and e1 > 0) or (a <= -limit and e1 < 0):
        return 0.0
    return e1


@inline
def clip_integral(integral, integral_rate, limit):
    """∫e1 clipped so that |κ_I ∫e1| ≤ limit (after an Euler step that overshot it)."""
    if integral_rate <= 0:
        return integral
    bound = limit / integral_rate
    return min(max(integral, -bound), bound)


@inline
def joint_output(jp, js, q, v, q_d, v_d, tau_applied, out):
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
    z = compute_sliding_variable(e1, e2, jp[2], js[7], jp[25])
    rho = compute_rho(view(js, 0, 3), view(js, 3, 6), q_d, v_d, q, v)
    eps = compute_effective_epsilon(js[6], rho, jp[24])
    u = compute_compensation(z, rho, eps)
    tau = u - jp[0] * e1 - jp[1] * e2
    limit = jp[27]
    out[0] = min(max(tau, -limit), limit)
    out[5] = 1.0 if abs(tau) > limit or abs(out[0] - tau_applied) > jp[29] else 0.0
    out[1] = u
    out[2] = z
    out[3] = rho
    out[4] = eps


@inline
def joint_rates(jp, js, q, v, q_d, v_d, z, rho, saturated, ds):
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
    ds[6] = -jp[9] * js[6]
    if saturated:
        for j in range(6):
            ds[j] = 0.0
        ds[7] = 0.0
        return
    az = compute_adaptation_drive(z, rho, jp[24], jp[30])
    sigma = jp[17]
    w1 = abs(q_d)
    w2 = abs(v_d)
    p1 = abs(q)
    p2 = abs(v)
    rb0 = jp[3] * az * 1.0 - sigma * (js[0] - jp[11])
    rb1 = jp[4] * az * w1 - sigma * (js[1] - jp[12])
    rb2 = jp[5] * az * w2 - sigma * (js[2] - jp[13])
    rd0 = jp[6] * az * 1.0 - sigma * (js[3] - jp[14])
    rd1 = jp[7] * az * p1 - sigma * (js[4] - jp[15])
    rd2 = jp[8] * az * p2 - sigma * (js[5] - jp[16])
    ds[0] = compute_projection(js[0], rb0, jp[18])
    ds[1] = compute_projection(js[1], rb1, jp[19])
    ds[2] = compute_projection(js[2], rb2, jp[20])
    ds[3] = compute_projection(js[3], rd0, jp[21])
    ds[4] = compute_projection(js[4], rd1, jp[22])
    ds[5] = compute_projection(js[5], rd2, jp[23])
    ds[7] = compute_integral_rate(js[7], q - q_d, jp[25], jp[26])


@inline
def joint_step(jp, js, q, v, q_d, v_d, tau_applied, dt, out, ds):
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
    joint_rates(jp, js, q, v, q_d, v_d, out[2], out[3], out[5] > 0.0, ds)
    for j in range(3):
        js[j] = min(max(js[j] + dt * ds[j], 0.0), jp[18 + j])
        js[3 + j] = min(max(js[3 + j] + dt * ds[3 + j], 0.0), jp[21 + j])
    js[6] = js[6] * math.exp(-jp[9] * dt)
    js[7] = clip_integral(js[7] + dt * ds[7], jp[25], jp[26])


def pack_joint_params(g: dict) -> np.ndarray:
    """The (31,) gain vector of one joint from :meth:`AdaptiveGains.for_joint`'s dict."""
    jp = np.empty(JOINT_PARAMS)
    jp[0], jp[1], jp[2] = g["kp"], g["kd"], g["gamma"]
    jp[3:6], jp[6:9] = g["gain_beta"], g["gain_d"]
    jp[9], jp[10] = g["epsilon_decay"], g["epsilon0"]
    jp[11:14], jp[14:17] = g["beta0"], g["d0"]
    jp[17] = g["sigma"]
    jp[18:21], jp[21:24] = g["upper_beta"], g["upper_d"]
    jp[24], jp[25], jp[26] = g["gain_limit"], g["integral_rate"], g["integral_limit"]
    jp[27] = g.get("torque_limit", np.inf)
    jp[28] = g.get("integral0", 0.0)
    jp[29] = g.get("torque_step_limit", np.inf)
    jp[30] = g.get("dead_zone", 0.0)
    return jp


def initial_joint_state(jp: np.ndarray) -> np.ndarray:
    """The (8,) state of one joint at t0: β̂(t0), d̂(t0), ε(t0), ∫e1(t0)."""
    js = np.zeros(JOINT_STATE)
    js[0:3] = jp[11:14]
    js[3:6] = jp[14:17]
    js[6] = jp[10]
    js[7] = jp[28]
    return js

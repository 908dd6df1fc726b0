"""Compiled task-space pieces shared by the centralized controllers, and their gain design.

The centralized force/position controllers (impedance, hybrid, parallel) act on the tool's
pose error in the world frame, restricted to the task rows the arm controls
(:mod:`adcc.controllers.model_based`):

    e = [p_d − p; log₃(R_d Rᵀ)]_rows,   ė = [J(q_d) q̇_d − J(q) q̇]_rows,

with (p_d, R_d) the tool pose at the reference q_d, evaluated with the controller's own
kinematics: the same reference the per-joint servos follow, so every controller tracks the
same planned motion. The wrench F they compute acts through τ = J_xᵀ F. A redundant arm (n > m)
also gets the joint PD of the per-joint design in the null space of J_x,
τ += (I − J_xᵀ(J_xJ_xᵀ)⁻¹J_x)(K_P(q_d − q) + K_D(q̇_d − q̇)), so that its self-motion is held.

Gains (:func:`task_space_gains`), the per-joint rule carried to the task space: with
Λ₀ = (J_x M⁻¹ J_xᵀ)⁻¹ the task-space inertia of the controller's model at the start posture,
K = ω² Λ₀ and D = 2ω Λ₀ (critically damped at the same ω = 0.05/T as the per-joint servos; for
a square J_x, J_xᵀ D J_x = 2ω M, the joint damping of the per-joint design on the true inertia).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc._jit import jit
from adcc.controllers.model_based import P_LAW, model_handle
from adcc.dynamics import gravity, log3, tool_kinematics
from adcc.linalg import add_null_projection, add_residual, factor_damped_gram
from adcc.types import obs_fn, obs_frame

if TYPE_CHECKING:
    from adcc.controllers.force_position import ForcePositionController
    from adcc.controllers.impedance import ImpedanceController
    from adcc.robots import Robot


@jit
def task_errors(
    p: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    e: np.ndarray,
    de: np.ndarray,
    Jx: np.ndarray,
    g: np.ndarray,
) -> int:
    """e = x_d − x (m,), ė = ẋ_d − ẋ (m,), J_x(q) (m, n) and g(q) (n,) [N·m].

    Args:
        p: Controller parameters (layout of :mod:`adcc.controllers.model_based`).
        obs, ref: Flat Observation and Reference.
        e, de, Jx, g: Outputs.

    Returns:
        0, or the dynamics' nonzero code.
    """
    n = int(p[0])
    m = int(p[2])
    h = model_handle(p)
    q = obs[1 : 1 + n]
    v = obs[1 + n : 1 + 2 * n]
    q_d = ref[0:n]
    v_d = ref[n : 2 * n]
    pos = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    pos_d = np.empty(3)
    R_d = np.empty((3, 3))
    J6d = np.empty((6, n))
    code = tool_kinematics(h, q, pos, R, J6)
    code |= tool_kinematics(h, q_d, pos_d, R_d, J6d)
    E = R_d @ R.T
    w = np.empty(3)
    log3(E, w)
    for a in range(m):
        r = int(p[3 + a])
        e[a] = pos_d[r] - pos[r] if r < 3 else w[r - 3]
        rate = 0.0
        for j in range(n):
            rate += J6d[r, j] * v_d[j] - J6[r, j] * v[j]
            Jx[a, j] = J6[r, j]
        de[a] = rate
    code |= gravity(h, np.ascontiguousarray(q), g)
    return code


@jit
def inward_normal(p: np.ndarray, obs: np.ndarray, nr: np.ndarray) -> None:
    """The surface's inward normal −n_out on the task rows (m,): zero on rotation rows."""
    n = int(p[0])
    m = int(p[2])
    k = obs_frame(n)
    for a in range(m):
        r = int(p[3 + a])
        nr[a] = -obs[k + 3 * r + 2] if r < 3 else 0.0


@jit
def add_wrench(Jx: np.ndarray, F: np.ndarray, tau: np.ndarray) -> None:
    """τ += J_xᵀ F."""
    m, n = Jx.shape
    for j in range(n):
        v = 0.0
        for a in range(m):
            v += Jx[a, j] * F[a]
        tau[j] += v


@jit
def add_null_space_pd(
    Jx: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    tau: np.ndarray,
) -> None:
    """τ += (I − J_xᵀ(J_xJ_xᵀ)⁻¹J_x)(K_P(q_d − q) + K_D(q̇_d − q̇)) for n > m (else nothing)."""
    m, n = Jx.shape
    if n <= m:
        return
    z = np.empty(n)
    for j in range(n):
        z[j] = kp[j] * (ref[j] - obs[1 + j]) + kd[j] * (ref[n + j] - obs[1 + n + j])
    A = np.empty(m * m)
    L = np.zeros(m * m)
    if factor_damped_gram(Jx, 0.0, A, L):
        add_null_projection(Jx, L, z, np.empty(m), tau, m, n)
    else:  # J_x J_xᵀ singular to round-off: LU, as the planners
        add_residual(Jx, np.linalg.solve(Jx @ Jx.T, Jx @ z), z, tau, m, n)


@jit
def matvec(A: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = A x for A (m, m) stored flat row-major in a parameter slice."""
    m = out.size
    for a in range(m):
        v = 0.0
        for b in range(m):
            v += A[a * m + b] * x[b]
        out[a] = v


def task_space_inertia(robot: Robot, q0: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Λ₀ = (J_x M⁻¹ J_xᵀ)⁻¹ (m, m) of the controller's model at q0 [kg, kg·m, kg·m²]."""
    J = robot.tool_jacobian(q0)[np.asarray(rows)]
    M = robot.mass_matrix(q0)
    return np.linalg.inv(J @ np.linalg.solve(M, J.T))


def task_space_gains(
    robot: Robot, q0: np.ndarray, rows: np.ndarray, omega: float, damping_ratio: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(K, D) (m, m) each: ω² Λ₀ and 2ζω Λ₀ (module docstring; ω [rad/s], ζ [-])."""
    lam = task_space_inertia(robot, q0, rows)
    lam = 0.5 * (lam + lam.T)
    return omega**2 * lam, 2.0 * damping_ratio * omega * lam


@jit
def force_command(gains: np.ndarray, integral: float, f_nd: float, f_m: float) -> float:
    """f_cmd = f_nd + k_fp (f_nd − f_m) + k_fi ∫(f_nd − f_m) [N]; gains = [k_fp, k_fi, limit]."""
    return f_nd + gains[0] * (f_nd - f_m) + gains[1] * integral


#: A measured normal force at or below this [N] is "no contact" for the force loops: the
#: default of ``controller.contact_force`` (the generator's default too, derivation §10.7).
CONTACT_FORCE = 0.2


@jit
def force_integral_rate(gains: np.ndarray, integral: float, f_nd: float, f_m: float) -> float:
    """d/dt ∫(f_nd − f_m) [N], held where |k_fi ∫| is at ``limit`` [N] and the error pushes out,
    and held without contact (f_m ≤ gains[3] [N]: the error of a force that nothing can give
    would wind the loop up over a gap; the reference, not the loop, finds the surface)."""
    if f_m <= gains[3]:
        return 0.0
    rate = f_nd - f_m
    a = gains[1] * integral
    if (a >= gains[2] and rate > 0.0) or (a <= -gains[2] and rate < 0.0):
        return 0.0
    return rate


def force_gains(stiffness: float, normal_stiffness: float, bandwidth: float,
                limit: float = 100.0, contact_force: float = CONTACT_FORCE,
                proportional: float = 0.0) -> np.ndarray:  # fmt: skip
    """[k_fp, k_fi, limit, f_contact] of the force PI loops (hybrid, parallel),
    docs/controllers.md.

    The force loop is closed through the arm and the surface: quasi-statically a wrench f_cmd
    along the normal gives f = k_f / (k_n + k_f) · f_cmd (k_n: the position loop's stiffness
    along the normal, 0 for the hybrid law), so k_fi = λ_f (k_n + k_f) / k_f puts the force
    loop's pole at λ_f (default ω / 5) whatever the stiffness; k_fp = 0 by default (the
    feedforward f_nd carries the proportional part); |k_fi ∫| ≤ limit [N] (anti-windup).

    Args:
        stiffness: k_f [N/m] (known, or the generator's guess).
        normal_stiffness: k_n [N/m].
        bandwidth: λ_f [1/s] (:func:`~adcc.controllers.gains.force_bandwidth_default`).
        limit: Anti-windup bound on the integral's force [N].
        contact_force: f_contact [N] (``controller.contact_force``, default
            :data:`CONTACT_FORCE`): at or below it the integral is held and the hybrid law's
            position loop acts along the normal too (:func:`force_position_torque`).
        proportional: k_fp [-].
    """
    lam = bandwidth
    return np.array([proportional, lam * (normal_stiffness + stiffness) / stiffness, limit,
                     contact_force])  # fmt: skip


@jit
def force_position_torque(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray
) -> tuple[int, float]:
    """τ of the force/position laws; returns (code, f_cmd [N]).

    F = S̄ (K e + D ė) + P D ė + f_cmd n_in with P = n_in n_inᵀ on the task rows and
    S̄ = I − P (select = 1, hybrid: the position loop acts on the surface only) or S̄ = I
    (select = 0, parallel: it acts everywhere and the force loop's integral dominates along the
    normal; with k_fp = k_fi = 0 this is the impedance law, f_cmd = f_nd); τ = J_xᵀ F + ĝ(q)
    (+ the null-space joint PD). Without contact (f_m ≤ f_contact) S̄ = I whatever the
    selection: the hybrid law holds the reference's depth across a gap instead of pushing
    f_cmd into nothing. Parameters after the head (:func:`force_position_params`):
    K (m·m), D (m·m), K_P (n), K_D (n), force gains [k_fp, k_fi, limit, f_contact], select; state
    [∫(f_nd − f_m) dt] (read only through k_fi: a law with k_fi = 0 may pass any value).
    """
    n = int(p[0])
    m = int(p[2])
    e = np.empty(m)
    de = np.empty(m)
    Jx = np.empty((m, n))
    code = task_errors(p, obs, ref, e, de, Jx, tau)  # τ ← ĝ(q)
    nr = np.empty(m)
    inward_normal(p, obs, nr)
    k0 = P_LAW
    Fk = np.empty(m)
    Fd = np.empty(m)
    matvec(p[k0 : k0 + m * m], e, Fk)
    matvec(p[k0 + m * m : k0 + 2 * m * m], de, Fd)
    kj = k0 + 2 * m * m
    gains = force_gains_of(p)
    f_m = obs[obs_fn(n)]
    select = p[kj + 2 * n + 4] if f_m > gains[3] else 0.0
    f_cmd = force_command(gains, s[0], ref[2 * n + 2], f_m)
    pk = 0.0  # n_inᵀ (K e + D ė): the position loop's push along the normal
    pd = 0.0  # n_inᵀ D ė
    for a in range(m):
        pk += nr[a] * (Fk[a] + Fd[a])
        pd += nr[a] * Fd[a]
    F = np.empty(m)
    for a in range(m):
        F[a] = Fk[a] + Fd[a] - select * nr[a] * (pk - pd) + f_cmd * nr[a]
    add_wrench(Jx, F, tau)
    add_null_space_pd(Jx, p[kj : kj + n], p[kj + n : kj + 2 * n], obs, ref, tau)
    return code, f_cmd


@jit
def force_gains_of(p: np.ndarray) -> np.ndarray:
    """The slice [k_fp, k_fi, limit, f_contact] of a force/position parameter vector."""
    n = int(p[0])
    m = int(p[2])
    k = P_LAW + 2 * m * m + 2 * n
    return p[k : k + 4]


def force_position_params(
    ctrl: ForcePositionController | ImpedanceController, select: float
) -> np.ndarray:
    """The parameter vector of a force/position law (layout of :func:`force_position_torque`)."""
    return np.concatenate([ctrl.compute_head(), ctrl.stiffness.ravel(), ctrl.damping.ravel(),
                           ctrl.kp, ctrl.kd, ctrl.force_gains, [select]])  # fmt: skip

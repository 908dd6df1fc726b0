"""What every rigid-body engine applies besides the arm's dynamics: one copy, shared.

The Pinocchio and MuJoCo engines integrate the same plant (2.1): the arm, the compliant contact
(2.4) at the tool, the input disturbance (2.2), joint friction, the drives' limits and the
payload changes. Only the rigid-body algorithms differ (which library computes q̈ and the tool
pose); the laws around them are here, compiled once, and both engines call them:

* :func:`apply_actuator_limits`: the torque a drive applies for a command;
* :func:`compute_loads`: τ + d(t, q, q̇) + τ_f(q̇), the joint torque besides the contact;
* :func:`observe_at_pose`: the true Observation from the state and the tool position
  (:func:`set_observed_force`: then an engine's own contact force in it);
* :func:`payload_slot`: which of the arm's models acts at time t (the payload changes), and
  :func:`next_change`: where a step is cut so that each piece has one model.

Parameters ``p`` of an engine (the layout both share)::

    0 n  1 the arm's model (int64 bits: a handle of the engine's own)  2 integrator id
    3: surface (SP_SIZE), then stiffness (KP_SIZE), then from D: d¹ (n), d² (n), d³ (n),
    a (n), ω (n) (the disturbance), τ_max (n) [N·m], τ̇_max (n) [N·m/s] (inf: no limit),
    friction b (n) [N·m·s/rad], f_c (n) [N·m], v_s (n) [rad/s], λ_f (1) [1/s], the friction at
    the tool μ, v_s [m/s], c_t [1/(s·N)] (3), then K, the
    times t_1 < … < t_K [s] at which the payload changes and the K models of the arm with the
    new payloads (int64 bits), then whatever the engine adds (:func:`extra_at`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from adcc._jit import float_bits, inline, view
from adcc.contact import ContactModel, contact_force
from adcc.exceptions import ConfigError
from adcc.sim.disturbance import (
    FRICTION_PER_JOINT,
    PARAMS_PER_JOINT,
    InputDisturbance,
    JointFriction,
    compute_disturbance,
    compute_friction,
)
from adcc.surfaces.friction import tool_friction
from adcc.surfaces.kernels import SP_SIZE, surface_frame
from adcc.surfaces.stiffness import KP_SIZE

if TYPE_CHECKING:
    from adcc.robots import Robot

from adcc.types import obs_depth, obs_fn, obs_force, obs_frame, obs_position, obs_torque, obs_xc

SP = 3
KP = SP + SP_SIZE
D = KP + KP_SIZE
_PD = PARAMS_PER_JOINT
_PF = FRICTION_PER_JOINT


@inline
def tmax_at(n: int) -> int:
    """Offset of τ_max in the parameters."""
    return D + _PD * n


@inline
def friction_at(n: int) -> int:
    """Offset of the friction block [b, f_c, v_s]."""
    return D + (_PD + 2) * n


@inline
def lambda_at(n: int) -> int:
    """Offset of λ_f [1/s], the friction's stiffness (0: none)."""
    return D + (_PD + 2 + _PF) * n


@inline
def tool_friction_at(n: int) -> int:
    """Offset of the friction at the tool: [μ, v_s [m/s], c_t [1/(s·N)]] (c_t: :func:`split`)."""
    return lambda_at(n) + 1


@inline
def tail_at(n: int) -> int:
    """Offset of K, the number of payload changes."""
    return lambda_at(n) + 4


@inline
def drags(p: np.ndarray) -> bool:
    """True if the tool has friction on the surface (μ > 0): the engine then needs the tool's
    velocity at each evaluation in contact."""
    return p[tool_friction_at(int(p[0]))] > 0.0


@inline
def add_tool_friction(p: np.ndarray, f: np.ndarray, v: np.ndarray) -> None:
    """Add the friction at the tool (:func:`adcc.surfaces.friction.tool_friction`) to the
    normal force f (3) [N], the tool point moving at v (3) [m/s]."""
    k = tool_friction_at(int(p[0]))
    tool_friction(p[k], p[k + 1], f, v)


@inline
def split(p: np.ndarray, h: float, f: np.ndarray) -> int:
    """Into how many equal steps a physics step h [s] is split where a law is stiff: m with
    (h/m) λ ≤ 1, λ = max(λ_f, c_t ‖f‖); λ_f the joint friction's (:attr:`lambda_at`), c_t ‖f‖
    the tool friction's at the contact force f (3) [N] of the last evaluation (c_t = 2 · 1.5 ·
    μ/v_s · λ_max(J_p M⁻¹ J_pᵀ) at the start posture: the slope of f_t in joint space, with a
    margin for the posture and for the force growing within a control period)."""
    n = int(p[0])
    fn = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    lam = max(p[lambda_at(n)], p[tool_friction_at(n) + 2] * fn)
    return max(1, math.ceil(h * lam))


@inline
def extra_at(p: np.ndarray) -> int:
    """Offset of what the engine appends after the payload changes."""
    n = int(p[0])
    return tail_at(n) + 1 + 2 * int(p[tail_at(n)])


@inline
def payload_slot(p: np.ndarray, t: float) -> int:
    """The model of the arm as it is at t [s] (after the payload changes up to t): the int64
    whose bits p[1] or one of the tail's models holds."""
    n = int(p[0])
    k0 = tail_at(n)
    count = int(p[k0])
    h = float_bits(p[1])
    for k in range(count):
        if t >= p[k0 + 1 + k]:
            h = float_bits(p[k0 + 1 + count + k])
    return h


@inline
def next_change(p: np.ndarray, a: float, b: float) -> float:
    """The first payload change strictly inside (a, b) [s], else b: where a step is cut so that
    no piece straddles a change of the arm (a change within 1e-9 (b − a) of an end is at it)."""
    n = int(p[0])
    k0 = tail_at(n)
    eps = 1e-9 * (b - a)
    for k in range(int(p[k0])):
        tc = p[k0 + 1 + k]
        if a + eps < tc < b - eps:
            return tc
    return b


@inline
def compute_loads(p: np.ndarray, n: int, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                  dist: np.ndarray, fric: np.ndarray, out: np.ndarray) -> None:  # fmt: skip
    """τ + d(t, q, q̇) + τ_f(q̇) into out (n,) [N·m]: the joint torque besides the contact;
    d and τ_f into ``dist`` and ``fric`` (n each)."""
    compute_disturbance(view(p, D, tmax_at(n)), n, t, q, v, dist)
    compute_friction(view(p, friction_at(n), lambda_at(n)), n, v, fric)
    for i in range(n):
        out[i] = tau[i] + (dist[i] + fric[i])


@inline
def tool_contact(p: np.ndarray, pos: np.ndarray, f: np.ndarray, xc: np.ndarray) -> float:
    """The contact force f (3) [N] of (2.4) at the tool position ``pos`` and the contact
    point's surface coordinates xc (2); returns the depth δ [m]."""
    return contact_force(view(p, SP, KP), view(p, KP, D), pos, f, xc)


@inline
def apply_actuator_limits(
    p: np.ndarray, tau: np.ndarray, previous: np.ndarray, period: float, out: np.ndarray
) -> None:
    """The torque the drives apply for a commanded τ: rate limit, then magnitude limit.

    Args:
        p: Engine parameters (τ_max, τ̇_max).
        tau: Commanded torque (n,) [N·m].
        previous: Torque applied over the last period (n,) [N·m].
        period: Period over which the command is held [s]; 0 = no rate limit (continuous).
        out: Output (n,) [N·m].
    """
    n = int(p[0])
    tmax = view(p, tmax_at(n), tmax_at(n) + n)
    rmax = view(p, tmax_at(n) + n, friction_at(n))
    for i in range(n):
        u = tau[i]
        if period > 0.0:
            step = rmax[i] * period
            u = min(max(u, previous[i] - step), previous[i] + step)
        out[i] = min(max(u, -tmax[i]), tmax[i])


@inline
def _observe_geometry(p: np.ndarray, x: np.ndarray, t: float, pos: np.ndarray,
                      obs: np.ndarray) -> None:  # fmt: skip
    """The Observation's time, state, tool position, depth, contact point, surface frame and
    applied torque; its force the normal force of (2.4), f_n its norm."""
    n = int(p[0])
    obs[0] = t
    for i in range(2 * n):
        obs[1 + i] = x[i]
    at = view(obs, obs_position(n), obs_position(n) + 3)
    for i in range(3):
        at[i] = pos[i]
    f = view(obs, obs_force(n), obs_force(n) + 3)
    xc = view(obs, obs_xc(n), obs_xc(n) + 2)
    depth = tool_contact(p, at, f, xc)
    obs[obs_fn(n)] = np.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    obs[obs_depth(n)] = depth
    surface_frame(view(p, SP, KP), xc, view(obs, obs_frame(n), obs_frame(n) + 9).reshape((3, 3)))
    k = obs_torque(n)
    for i in range(n):
        obs[k + i] = x[2 * n + i]


@inline
def observe_at_pose(p: np.ndarray, x: np.ndarray, t: float, pos: np.ndarray, vel: np.ndarray,
                    obs: np.ndarray) -> None:  # fmt: skip
    """The true Observation (layout of :mod:`adcc.types`) at the state x = [q, q̇, τ applied]
    and time t [s], the tool at ``pos`` (3) [m] moving at ``vel`` (3) [m/s] (read only with
    friction at the tool): contact force (normal and friction), normal force f_n, depth,
    contact point, surface frame, applied torque."""
    _observe_geometry(p, x, t, pos, obs)
    n = int(p[0])
    add_tool_friction(p, view(obs, obs_force(n), obs_force(n) + 3), vel)


@inline
def set_observed_force(p: np.ndarray, force: np.ndarray, obs: np.ndarray) -> None:
    """The Observation's contact force ← ``force`` (3) [N] (an engine's own contact: MuJoCo's
    native), after :func:`observe_at_pose`; f_n = max(0, force · n_out), its part along the
    surface's outward normal at the contact point."""
    n = int(p[0])
    f = view(obs, obs_force(n), obs_force(n) + 3)
    frame = view(obs, obs_frame(n), obs_frame(n) + 9)
    normal = 0.0
    for i in range(3):
        f[i] = force[i]
        normal += force[i] * frame[3 * i + 2]
    obs[obs_fn(n)] = max(normal, 0.0)


def limits(field: str, value: object, n: int) -> np.ndarray:
    """(n,) positive limits from None (no limit: inf), a number or n numbers."""
    if value is None:
        return np.full(n, np.inf)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or np.isnan(arr).any() or (arr <= 0).any():
        raise ConfigError(field, np.asarray(value).tolist(), f"a number or {n} numbers > 0")
    return arr


def same_kinematics(a: Robot, b: Robot) -> bool:
    """True if the arms a and b have the same joints, joint placements and tool frame (they
    may differ in their inertias: a payload)."""
    ma, mb = a.model, b.model
    if ma.njoints != mb.njoints or int(a.tool_frame_id) != int(b.tool_frame_id):
        return False
    fa, fb = ma.frames[int(a.tool_frame_id)], mb.frames[int(b.tool_frame_id)]
    if fa.parentJoint != fb.parentJoint or not fa.placement.isApprox(fb.placement, 1e-12):
        return False
    return all(ja.shortname() == jb.shortname() and pa.isApprox(pb, 1e-12)
               for ja, jb, pa, pb in zip(ma.joints, mb.joints, ma.jointPlacements,
                                         mb.jointPlacements, strict=True))  # fmt: skip


def change_times(robot: Robot, changes: Sequence[tuple[float, Robot]]) -> list[float]:
    """The times [s] of ``changes`` = [(t_k, robot_k), ...], checked: increasing, finite, and
    each robot_k the same arm as ``robot`` with another payload.

    Raises:
        ConfigError: ``plant.payload_changes`` breaks one of these.
    """
    times = [float(t) for t, _ in changes]
    if any(b <= a for a, b in itertools.pairwise(times)) or any(not np.isfinite(t) for t in times):
        raise ConfigError("plant.payload_changes", times, "increasing finite times [s]")
    for _, other in changes:  # one kinematics for every model of the arm
        if not same_kinematics(robot, other):
            raise ConfigError("plant.payload_changes", getattr(other, "name", "a robot"),
                              "the same arm (joints, tool frame), another payload")  # fmt: skip
    return times


def plant_params(head: np.ndarray, contact: ContactModel, disturbance: InputDisturbance,
                 torque_limit: np.ndarray, torque_rate_limit: np.ndarray,
                 friction: JointFriction, times: list[float],
                 models: list[float]) -> np.ndarray:  # fmt: skip
    """The shared parameter vector (module docstring): ``head`` = [n, model, integrator id],
    the surface and stiffness blocks of ``contact``, the disturbance, the limits, the friction,
    λ_f = 0, the tool friction [μ, v_s, c_t = 0] (λ_f and c_t set by the engine for its
    posture: :func:`tool_friction_split`), the payload changes (``models``: each as the float64
    carrying its int64 bits)."""
    sp, kp = contact.kernel_params()
    if sp.size != SP_SIZE or kp.size != KP_SIZE:  # pragma: no cover - a layout change
        raise ValueError(f"surface/stiffness blocks of {sp.size}/{kp.size}, expected "
                         f"{SP_SIZE}/{KP_SIZE}")  # fmt: skip
    tail = np.concatenate([[float(len(times))], times, models])
    return np.ascontiguousarray(
        np.concatenate([head, sp, kp, disturbance.kernel_params(), torque_limit,
                        torque_rate_limit, friction.kernel_params(), [0.0],
                        contact.friction.kernel_params(), [0.0], tail]),
        dtype=np.float64,
    )  # fmt: skip


def tool_friction_split(
    contact: ContactModel, mass_matrix: np.ndarray, jacobian: np.ndarray
) -> float:
    """c_t [1/(s·N)] of :func:`split`: 2 · 1.5 · μ/v_s · λ_max(J_p M⁻¹ J_pᵀ) at a posture
    (M (n, n) [kg·m²], J_p (3, n) [m/rad]); 0 without friction at the tool."""
    mu, v_s = contact.friction.kernel_params()
    if mu <= 0.0:
        return 0.0
    mobility = jacobian @ np.linalg.solve(mass_matrix, jacobian.T)
    return 3.0 * mu / v_s * float(np.linalg.eigvalsh(0.5 * (mobility + mobility.T))[-1])


def int_as_float(value: int) -> float:
    """The float64 whose bits are those of the int64 ``value`` (how parameters carry a handle
    or an address; compiled code reads it back with :func:`adcc._jit.float_bits`)."""
    return float(np.array([int(value)], dtype=np.int64).view(np.float64)[0])

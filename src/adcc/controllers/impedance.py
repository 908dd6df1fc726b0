"""Impedance control (Hogan 1985): a Cartesian spring-damper at the tool, its rest point inside
the surface.

    F = K (x₀ − x) + D (ẋ_d − ẋ),   x₀ = x_d + K⁻¹ f_nd n_in,   τ = J_xᵀ F + ĝ(q) (+ null space),

with x_d, ẋ_d the tool pose and twist at the reference (q_d, q̇_d) and n_in the inward normal
(:mod:`adcc.controllers.task_space`). K(x₀ − x) = K e + f_nd n_in, so at the planned depth
(x = x_d) the spring presses with f_nd: with k_f known the steady force is the wanted one;
with unknown stiffness the online planner's depth (generator) closes the force loop through
the reference. No force is measured. Needs gravity and the Jacobian of the arm
(``model_knowledge: gravity``); K = ω²Λ₀, D = 2ωΛ₀.

Parameters: the shared head, then ``K (m·m), D (m·m), K_P (n), K_D (n)`` (the last two: the
null-space joint PD of a redundant arm).
"""

from __future__ import annotations

import numpy as np

from adcc._jit import jit, kernel
from adcc.controllers.model_based import P_LAW, ModelBasedController
from adcc.controllers.task_space import (
    add_null_space_pd,
    add_wrench,
    inward_normal,
    matvec,
    task_errors,
    task_space_gains,
)
from adcc.signatures import CONTROL_OUTPUT, CONTROL_STEP


@jit
def impedance_torque(p, obs, ref, tau):
    """τ (n,) [N·m] of the law; returns the dynamics code."""
    n = int(p[0])
    m = int(p[2])
    e = np.empty(m)
    de = np.empty(m)
    Jx = np.empty((m, n))
    code = task_errors(p, obs, ref, e, de, Jx, tau)  # τ ← ĝ(q)
    nr = np.empty(m)
    inward_normal(p, obs, nr)
    F = np.empty(m)
    Fd = np.empty(m)
    matvec(p[P_LAW : P_LAW + m * m], e, F)
    matvec(p[P_LAW + m * m : P_LAW + 2 * m * m], de, Fd)
    f_nd = ref[2 * n + 2]
    for a in range(m):
        F[a] += Fd[a] + f_nd * nr[a]
    add_wrench(Jx, F, tau)
    k = P_LAW + 2 * m * m
    add_null_space_pd(Jx, p[k : k + n], p[k + n : k + 2 * n], obs, ref, tau)
    return code


@kernel(CONTROL_OUTPUT)
def impedance_output(p, s, obs, ref, tau, sig):
    """τ at the current state (signature CONTROL_OUTPUT)."""
    return impedance_torque(p, obs, ref, tau)


@kernel(CONTROL_STEP)
def impedance_step(p, s, obs, ref, dt, tau, sig):
    """Sampled step (signature CONTROL_STEP): the output; no state."""
    return impedance_torque(p, obs, ref, tau)


class ImpedanceController(ModelBasedController):
    """Cartesian impedance with its rest point f_nd K⁻¹ inside the surface.

    Args:
        robot: The controller's model of the arm.
        stiffness: K (m, m) [N/m, N/rad].
        damping: D (m, m) [N·s/m, N·m·s/rad].
        kp, kd: The null-space joint PD (n,) [N·m/rad], [N·m·s/rad].
    """

    name = "impedance"
    namespace = "impedance"
    model_knowledge = "gravity"
    step_kernel = impedance_step
    output_kernel = impedance_output
    gain_names = ()

    @classmethod
    def from_design(cls, design) -> ImpedanceController:
        """K = ω²Λ₀, D = 2ωΛ₀ at q0; the null-space PD of the per-joint design."""
        robot = design.model
        ctrl_rows = _rows(robot)
        K, D = task_space_gains(robot, design.q0, ctrl_rows, design.control_period)
        return cls(robot, K, D, design.gains.kp, design.gains.kd)

    def __init__(self, robot, stiffness, damping, kp, kd):
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.damping = np.asarray(damping, dtype=float)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return np.concatenate([self.compute_head(), self.stiffness.ravel(), self.damping.ravel(),
                               self.kp, self.kd])  # fmt: skip


def _rows(robot) -> np.ndarray:
    from adcc.planning.ik import task_rows

    return task_rows(robot)

"""Parallel force/position control (Chiaverini & Sciavicco 1993).

A position PD on the whole reference pose in parallel with a force PI loop along the
surface normal; where they conflict (along the normal) the force loop's integral dominates, so
the force converges to f_nd while the position follows the surface:

    F = K e + D ė + f_cmd n_in,   f_cmd = f_nd + k_fp (f_nd − f_m) + k_fi ∫(f_nd − f_m),
    τ = J_xᵀ F + ĝ(q) (+ null space).

Needs gravity, the Jacobian and a force sensor (``model_knowledge: gravity + force sensor``);
works in both stiffness cases.

Parameters and state: :func:`adcc.controllers.task_space.force_position_torque` (select = 0);
signal ``force_command`` [N] (f_cmd).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from adcc._jit import kernel
from adcc.controllers.model_based import ModelBasedController
from adcc.controllers.task_space import (
    force_gains,
    force_integral_rate,
    force_position_params,
    force_position_torque,
    task_space_gains,
)
from adcc.planning.ik import task_rows
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP

SELECT = 0.0


@kernel(CONTROL_OUTPUT)
def parallel_output(p, s, obs, ref, tau, sig):
    """τ at the current state (signature CONTROL_OUTPUT)."""
    code, f_cmd = force_position_torque(p, s, obs, ref, SELECT, tau)
    if sig.size > 0:
        sig[0] = f_cmd
    return code


@kernel(CONTROL_STEP)
def parallel_step(p, s, obs, ref, dt, tau, sig):
    """Sampled step (signature CONTROL_STEP): the output, then ∫(f_nd − f_m) advanced by dt."""
    code, f_cmd = force_position_torque(p, s, obs, ref, SELECT, tau)
    if sig.size > 0:
        sig[0] = f_cmd
    n = int(p[0])
    m = int(p[2])
    gains = p[9 + 2 * m * m + 2 * n : 9 + 2 * m * m + 2 * n + 3]
    s[0] += dt * force_integral_rate(gains, s[0], ref[2 * n + 2], obs[4 + 2 * n])
    return code


@kernel(CONTROL_DERIVATIVE)
def parallel_derivative(p, s, obs, ref, ds):
    """d/dt of the state (signature CONTROL_DERIVATIVE)."""
    n = int(p[0])
    m = int(p[2])
    gains = p[9 + 2 * m * m + 2 * n : 9 + 2 * m * m + 2 * n + 3]
    ds[0] = force_integral_rate(gains, s[0], ref[2 * n + 2], obs[4 + 2 * n])
    return 0


class ParallelController(ModelBasedController):
    """Parallel force/position control: position PD everywhere, force PI along the normal.

    Args:
        robot: The controller's model of the arm.
        stiffness: K (m, m) [N/m, N/rad].
        damping: D (m, m) [N·s/m, N·m·s/rad].
        kp, kd: The null-space joint PD (n,) [N·m/rad], [N·m·s/rad].
        force_gains: [k_fp [-], k_fi [1/s], limit [N]] of the force PI loop.
    """

    name = "parallel"
    namespace = "parallel"
    model_knowledge = "gravity + force sensor"
    step_kernel = parallel_step
    output_kernel = parallel_output
    derivative_kernel = parallel_derivative
    gain_names = ()
    signal_units: ClassVar[dict[str, str]] = {"force_command": "N"}

    @classmethod
    def from_design(cls, design) -> ParallelController:
        """K = ω²Λ₀, D = 2ωΛ₀ at q0; the force PI of :func:`force_gains`.

        k_n: the position loop's smallest translational stiffness at q0.
        """
        robot = design.model
        rows = task_rows(robot)
        K, D = task_space_gains(robot, design.q0, rows, design.control_period)
        k_n = float(np.min(np.diag(K)[np.asarray(rows) < 3]))
        gains = force_gains(design.stiffness, k_n, design.control_period)
        return cls(robot, K, D, design.gains.kp, design.gains.kd, gains)

    def __init__(self, robot, stiffness, damping, kp, kd, force_gains):
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.damping = np.asarray(damping, dtype=float)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self.force_gains = np.asarray(force_gains, dtype=float)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return force_position_params(self)

    def compute_initial_state(self) -> np.ndarray:
        return np.zeros(1)

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"force_command": ()}

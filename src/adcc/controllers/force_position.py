"""The force/position controllers' shared kernels and class (``hybrid``, ``parallel``).

One compiled law, :func:`adcc.controllers.task_space.force_position_torque`, whose selection
(hybrid: the position loop off the surface normal; parallel: everywhere) is a parameter; this
module steps it and integrates its force loop. :class:`ForcePositionController` holds what
both controllers share; :mod:`adcc.controllers.hybrid` and :mod:`adcc.controllers.parallel` say
what differs (the selection and the position stiffness the force loop's gain is designed for).

State ``[∫(f_nd − f_m) dt]``; signal ``force_command`` [N] (f_cmd).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from adcc._jit import kernel
from adcc.controllers.model_based import ModelBasedController
from adcc.controllers.task_space import (
    force_gains,
    force_gains_of,
    force_integral_rate,
    force_position_params,
    force_position_torque,
    task_space_gains,
)
from adcc.planning.ik import task_rows
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP
from adcc.types import obs_fn


@kernel(CONTROL_OUTPUT)
def force_position_output(p, s, obs, ref, tau, sig):
    """τ at the current state (signature CONTROL_OUTPUT)."""
    code, f_cmd = force_position_torque(p, s, obs, ref, tau)
    if sig.size > 0:
        sig[0] = f_cmd
    return code


@kernel(CONTROL_STEP)
def force_position_step(p, s, obs, ref, dt, tau, sig):
    """Sampled step (signature CONTROL_STEP): the output, then ∫(f_nd − f_m) advanced by dt."""
    code, f_cmd = force_position_torque(p, s, obs, ref, tau)
    if sig.size > 0:
        sig[0] = f_cmd
    n = int(p[0])
    s[0] += dt * force_integral_rate(force_gains_of(p), s[0], ref[2 * n + 2], obs[obs_fn(n)])
    return code


@kernel(CONTROL_DERIVATIVE)
def force_position_derivative(p, s, obs, ref, ds):
    """d/dt of the state (signature CONTROL_DERIVATIVE)."""
    n = int(p[0])
    ds[0] = force_integral_rate(force_gains_of(p), s[0], ref[2 * n + 2], obs[obs_fn(n)])
    return 0


class ForcePositionController(ModelBasedController):
    """A task-space position PD with a force PI loop along the surface normal.

    Args:
        robot: The controller's model of the arm.
        stiffness: K (m, m) [N/m, N/rad].
        damping: D (m, m) [N·s/m, N·m·s/rad].
        kp, kd: The null-space joint PD (n,) [N·m/rad], [N·m·s/rad].
        force_gains: [k_fp [-], k_fi [1/s], limit [N], f_contact [N]] of the force PI loop
            (:func:`~adcc.controllers.task_space.force_gains`).
    """

    #: 1: the position loop acts off the normal only (hybrid); 0: everywhere (parallel).
    select: ClassVar[float] = 0.0
    model_knowledge = "gravity + force sensor"
    step_kernel = force_position_step
    output_kernel = force_position_output
    derivative_kernel = force_position_derivative
    gain_names = ()
    signal_units: ClassVar[dict[str, str]] = {"force_command": "N"}

    @classmethod
    def normal_stiffness(cls, K: np.ndarray, rows: np.ndarray) -> float:
        """k_n [N/m]: the position loop's stiffness along the normal, for the force gain."""
        raise NotImplementedError

    @classmethod
    def from_design(cls, design) -> ForcePositionController:
        """K = ω²Λ₀, D = 2ωΛ₀ at q0; the force PI of :func:`force_gains` for k_n."""
        robot = design.model
        rows = task_rows(robot)
        K, D = task_space_gains(robot, design.q0, rows, design.control_period)
        gains = force_gains(design.stiffness, cls.normal_stiffness(K, rows),
                            design.control_period, contact_force=design.contact_force)  # fmt: skip
        return cls(robot, K, D, design.gains.kp, design.gains.kd, gains)

    def __init__(self, robot, stiffness, damping, kp, kd, force_gains):
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.damping = np.asarray(damping, dtype=float)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self.force_gains = np.asarray(force_gains, dtype=float)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return force_position_params(self, self.select)

    def compute_initial_state(self) -> np.ndarray:
        return np.zeros(1)

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"force_command": ()}

"""Impedance control (Hogan 1985): a Cartesian spring-damper at the tool, its rest point inside
the surface.

    F = K (x₀ − x) + D (ẋ_d − ẋ),   x₀ = x_d + K⁻¹ f_nd n_in,   τ = J_xᵀ F + ĝ(q) (+ null space),

with x_d, ẋ_d the tool pose and twist at the reference (q_d, q̇_d) and n_in the inward normal
(:mod:`adcc.controllers.task_space`). K(x₀ − x) = K e + f_nd n_in, so at the planned depth
(x = x_d) the spring presses with f_nd: with k_f known the steady force is the wanted one;
with unknown stiffness the online planner's depth (generator) closes the force loop through
the reference. No force is measured. Needs gravity and the Jacobian of the arm
(``model_knowledge: gravity``); K = ω²Λ₀, D = 2ωΛ₀.

Parameters: those of :func:`adcc.controllers.task_space.force_position_params` with no force
loop (K_P, K_D: the null-space joint PD of a redundant arm).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from adcc._jit import jit, kernel
from adcc.controllers.gains import TaskSpaceGains
from adcc.controllers.model_based import ModelBasedController, ModelBasedSpec
from adcc.controllers.registry import CONTROLLERS
from adcc.controllers.task_space import (
    CONTACT_FORCE,
    force_position_params,
    force_position_torque,
    task_space_gains,
)
from adcc.robots import task_rows
from adcc.signatures import CONTROL_OUTPUT

if TYPE_CHECKING:
    from adcc.controllers.design import ControllerDesign


@jit
def impedance_torque(p: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray) -> int:
    """τ (n,) [N·m] of the law; returns the dynamics code.

    The force/position wrench law with no force loop (k_fp = k_fi = 0, so f_cmd = f_nd) and
    the position loop everywhere: F = K e + D ė + f_nd n_in (module docstring).
    """
    code, _ = force_position_torque(p, np.zeros(1), obs, ref, tau)
    return code


@kernel(CONTROL_OUTPUT)
def impedance_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """τ at the current state (signature CONTROL_OUTPUT); no state."""
    return impedance_torque(p, obs, ref, tau)


class ImpedanceSpec(ModelBasedSpec):
    """``controller`` of ``impedance``."""

    #: K = ω²Λ₀, D = 2ζωΛ₀ at the start posture (bandwidth, damping_ratio) and the null-space joint
    #: PD (kp, kd).
    gains: TaskSpaceGains = TaskSpaceGains()


@CONTROLLERS.register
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
    Spec = ImpedanceSpec
    #: The design's task-space gains (set by ``from_design``).
    gains_used: dict[str, float]
    output_kernel = impedance_output

    @classmethod
    def from_design(
        cls,
        design: ControllerDesign,
        spec: Any = None,  # a spec of cls.Spec, or None
    ) -> ImpedanceController:
        """K = ω²Λ₀, D = 2ζωΛ₀ at q0; the null-space PD of the per-joint design."""
        g = (spec or cls.Spec()).gains
        robot = design.model
        omega = g.omega(design.control_period)
        K, D = task_space_gains(robot, design.q0, task_rows(robot), omega, g.damping_ratio)
        new = cls(robot, K, D, design.gains.kp, design.gains.kd)
        new.gains_used = {"bandwidth": omega, "damping_ratio": float(g.damping_ratio)}
        return new

    def compute_gains_used(self, design: ControllerDesign) -> dict[str, Any]:
        """The design gains, the null-space PD, ω and ζ."""
        return {**super().compute_gains_used(design), **getattr(self, "gains_used", {})}

    def __init__(self, robot, stiffness, damping, kp, kd):
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.damping = np.asarray(damping, dtype=float)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        # no force loop: f_cmd = f_nd (with select = 0 the contact threshold changes nothing)
        self.force_gains = np.array([0.0, 0.0, np.inf, CONTACT_FORCE])
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return force_position_params(self, 0.0)

"""Computed torque (inverse dynamics) on q_d with the wanted contact force fed forward.

    a = K_P (q_d − q) + K_D (q̇_d − q̇),     τ = M̂(q) a + ĥ(q, q̇) − Ĵ_pᵀ(q) f_nd n_out,

(Paul 1972; Khatib 1987 for the force feedforward) with M̂, ĥ = Ĉq̇ + ĝ and Ĵ_p of the
controller's own model (one RNEA call, ``model_knowledge: full model``), n_out the surface's
outward normal at the tool as the surface frame reports it, and the contact force the arm must
hold, f_nd n_out, cancelled in advance. With an exact model the error dynamics are
ë + K_D ė + K_P e = M⁻¹J_pᵀ(f − f_nd n_out): decoupled, and at rest f = f_nd only if the plan's
depth is the right one (k_f known). K_P = ω², K_D = 2ω (per joint, [1/s²], [1/s]) at the
per-joint design's ω = 0.05/T: the same bandwidth, now in acceleration units
(``controller.gains.bandwidth`` ω [rad/s] and ``damping_ratio`` ζ set K_P = ω², K_D = 2ζω). The
desired acceleration q̈_d is not fed forward (the Reference carries none; the shipped paths are
slow).

Parameters: the shared head, then ``kp (n) [1/s²], kd (n) [1/s]``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from adcc._jit import jit, kernel
from adcc.controllers.gains import BandwidthGains
from adcc.controllers.model_based import P_LAW, ModelBasedController, ModelBasedSpec, model_handle
from adcc.controllers.pd_gravity import _positive
from adcc.controllers.registry import CONTROLLERS
from adcc.dynamics import rnea, tool_kinematics
from adcc.signatures import CONTROL_OUTPUT
from adcc.types import obs_frame

if TYPE_CHECKING:
    from adcc.controllers.design import ControllerDesign


@jit
def computed_torque_torque(p: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray) -> int:
    """τ (n,) [N·m] of the law; returns the dynamics code."""
    n = int(p[0])
    h = model_handle(p)
    q = np.ascontiguousarray(obs[1 : 1 + n])
    v = np.ascontiguousarray(obs[1 + n : 1 + 2 * n])
    a = np.empty(n)
    for i in range(n):
        a[i] = p[P_LAW + i] * (ref[i] - q[i]) + p[P_LAW + n + i] * (ref[n + i] - v[i])
    code = rnea(h, q, v, a, tau)
    pos = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    code |= tool_kinematics(h, q, pos, R, J6)
    f_nd = ref[2 * n + 2]
    k = obs_frame(n)
    for j in range(n):
        tau[j] -= f_nd * (J6[0, j] * obs[k + 2] + J6[1, j] * obs[k + 5] + J6[2, j] * obs[k + 8])
    return code


@kernel(CONTROL_OUTPUT)
def computed_torque_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """τ at the current state (signature CONTROL_OUTPUT); no state."""
    return computed_torque_torque(p, obs, ref, tau)


class ComputedTorqueSpec(ModelBasedSpec):
    """``controller`` of ``computed_torque``."""

    #: ω and ζ of K_P = ω², K_D = 2ζω [1/s², 1/s], and the design inputs.
    gains: BandwidthGains = BandwidthGains()


@CONTROLLERS.register
class ComputedTorqueController(ModelBasedController):
    """Inverse dynamics on q_d with the wanted contact force fed forward.

    Args:
        robot: The controller's model of the arm.
        kp: K_P (n,) [1/s²].
        kd: K_D (n,) [1/s].
    """

    name = "computed_torque"
    namespace = "computed_torque"
    model_knowledge = "full model"
    Spec = ComputedTorqueSpec
    #: ω [rad/s] and ζ of the design (set by ``from_design``).
    bandwidth: float
    damping_ratio: float
    output_kernel = computed_torque_output

    @classmethod
    def from_design(
        cls,
        design: ControllerDesign,
        spec: Any = None,  # a spec of cls.Spec, or None
    ) -> ComputedTorqueController:
        """K_P = ω², K_D = 2ζω with ω = 0.05/T (the per-joint design's bandwidth) and ζ = 1
        unless ``controller.gains`` says otherwise."""
        gains = (spec or cls.Spec()).gains
        omega = gains.omega(design.control_period)
        n = design.model.nq
        kd = 2.0 * gains.damping_ratio * omega
        new = cls(design.model, np.full(n, omega**2), np.full(n, kd))
        new.bandwidth, new.damping_ratio = omega, float(gains.damping_ratio)
        return new

    def compute_gains_used(self, design: ControllerDesign) -> dict[str, Any]:
        """The design gains, ω [rad/s] and ζ [-]."""
        return {**super().compute_gains_used(design), "bandwidth": self.bandwidth,
                "damping_ratio": self.damping_ratio}  # fmt: skip

    def __init__(self, robot, kp, kd):
        n = robot.nq
        self.kp = _positive("kp", kp, n)
        self.kd = _positive("kd", kd, n)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return np.concatenate([self.compute_head(), self.kp, self.kd])

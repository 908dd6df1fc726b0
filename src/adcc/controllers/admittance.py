"""Admittance (inner/outer) control: an outer force loop shifts the reference of an inner joint
position loop, the pattern of ros2_controllers' admittance controller.

    δ̇_a = k_a (f_nd − f_m)  (|δ_a| ≤ δ_max),
    q_ref = q_d + J_x⁺(q_d) n_in δ_a,   q̇_ref = q̇_d + J_x⁺(q_d) n_in δ̇_a,
    τ = K_P (q_ref − q) + K_D (q̇_ref − q̇) + ĝ(q),

with J_x⁺ = J_xᵀ(J_xJ_xᵀ)⁻¹ of the controller's kinematics at the reference and n_in the inward
surface normal: the outer loop moves the reference into the surface until the measured force
is the wanted one. The inner loop is the per-joint design's PD with gravity compensation (the
position controller of an industrial arm); the outer loop needs the Jacobian and a force sensor
(``model_knowledge: gravity + force sensor``). k_a = λ_a (1/k_f + c_min) puts the outer loop's
pole at most at λ_a = ω/5 (quasi-statically f = δ_a / (1/k_f + c_n), c_n the inner loop's
Cartesian compliance along the normal, c_min the smallest over directions at q0).

Without contact (f_m ≤ f_contact, ``controller.contact_force``, default 0.2 N) δ_a is held:
the planned reference, not the outer loop, finds the surface again after a gap.

Parameters: the shared head, then ``kp (n), kd (n), k_a [m/(N·s)], δ_max [m], f_contact [N]``;
state ``[δ_a]``; signal ``shift`` [m] (δ_a). Gains (``controller.gains``): the inner PD ``kp``,
``kd``, the outer pole ``force_bandwidth`` λ_a [1/s] (default ω/5 = 0.01/T) and ``max_shift``
δ_max [m] (default 0.02).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field

from adcc._jit import jit, kernel
from adcc.controllers.force_position import ForceLoopSpec
from adcc.controllers.gains import JointPDGains, force_bandwidth_default
from adcc.controllers.model_based import P_LAW, ModelBasedController, model_handle
from adcc.controllers.registry import CONTROLLERS
from adcc.controllers.task_space import CONTACT_FORCE, inward_normal
from adcc.dynamics import gravity, tool_kinematics
from adcc.parts import NEEDS_MODEL, PLANS_CONTACT, READS_FORCE_SENSOR
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT
from adcc.types import obs_fn

if TYPE_CHECKING:
    from adcc.controllers.design import ControllerDesign


@jit
def shift_rate(p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray) -> float:
    """δ̇_a [m/s], held at ±δ_max, and held without contact (f_m ≤ f_contact: over a gap the
    outer loop would otherwise run the reference to δ_max into nothing)."""
    n = int(p[0])
    k = P_LAW + 2 * n
    f_m = obs[obs_fn(n)]
    if f_m <= p[k + 2]:
        return 0.0
    rate = p[k] * (ref[2 * n + 2] - f_m)
    if (s[0] >= p[k + 1] and rate > 0.0) or (s[0] <= -p[k + 1] and rate < 0.0):
        return 0.0
    return rate


@jit
def admittance_torque(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, rate: float, tau: np.ndarray
) -> int:
    """τ of the inner loop on the shifted reference; returns the dynamics code."""
    n = int(p[0])
    m = int(p[2])
    h = model_handle(p)
    q = np.ascontiguousarray(obs[1 : 1 + n])
    q_d = np.ascontiguousarray(ref[0:n])
    pos = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    code = tool_kinematics(h, q_d, pos, R, J6)
    Jx = np.empty((m, n))
    for a in range(m):
        r = int(p[3 + a])
        for j in range(n):
            Jx[a, j] = J6[r, j]
    nr = np.empty(m)
    inward_normal(p, obs, nr)
    y = np.linalg.solve(Jx @ Jx.T, nr)
    code |= gravity(h, q, tau)
    for j in range(n):
        dq = 0.0
        for a in range(m):
            dq += Jx[a, j] * y[a]  # J_x⁺ n_in
        q_ref = q_d[j] + dq * s[0]
        v_ref = ref[n + j] + dq * rate
        tau[j] += p[P_LAW + j] * (q_ref - q[j]) + p[P_LAW + n + j] * (v_ref - obs[1 + n + j])
    return code


@kernel(CONTROL_OUTPUT)
def admittance_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """τ at the current state (signature CONTROL_OUTPUT)."""
    if sig.size > 0:
        sig[0] = s[0]
    return admittance_torque(p, s, obs, ref, shift_rate(p, s, obs, ref), tau)


@kernel(CONTROL_DERIVATIVE)
def admittance_derivative(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, ds: np.ndarray
) -> int:
    """d/dt of the state (signature CONTROL_DERIVATIVE)."""
    ds[0] = shift_rate(p, s, obs, ref)
    return 0


class AdmittanceGains(JointPDGains):
    """``controller.gains`` of ``admittance``: the inner joint PD, the outer loop's pole and
    its anti-windup bound."""

    #: λ_a [1/s], the outer force loop's pole (k_a = λ_a (1/k_f + c_min)); null: ω/5 = 0.01/T.
    force_bandwidth: float | None = Field(None, gt=0.0, allow_inf_nan=False)
    #: δ_max [m], the anti-windup bound on δ_a, the outer loop's shift of the reference along the
    #: inward normal.
    max_shift: float = Field(0.02, gt=0.0, allow_inf_nan=False)


class AdmittanceSpec(ForceLoopSpec):
    """``controller`` of ``admittance``."""

    #: The inner joint PD (kp, kd), the outer loop's pole λ_a (force_bandwidth) and its bound δ_max
    #: (max_shift).
    gains: AdmittanceGains = AdmittanceGains()


@CONTROLLERS.register
class AdmittanceController(ModelBasedController):
    """Outer force loop shifting the reference of an inner joint PD + gravity loop.

    Args:
        robot: The controller's model of the arm.
        kp, kd: The inner loop's joint PD (n,) [N·m/rad], [N·m·s/rad].
        admittance: k_a [m/(N·s)].
        max_shift: δ_max [m] (anti-windup of the outer loop).
        contact_force: f_contact [N]: at or below it δ_a is held (``controller.contact_force``).
    """

    name = "admittance"
    namespace = "admittance"
    model_knowledge = "gravity + force sensor"
    tags = frozenset({PLANS_CONTACT, NEEDS_MODEL, READS_FORCE_SENSOR})
    Spec = AdmittanceSpec
    #: The design's task-space gains (set by ``from_design``).
    gains_used: dict[str, float]
    output_kernel = admittance_output
    derivative_kernel = admittance_derivative
    signal_units: ClassVar[dict[str, str]] = {"shift": "m"}

    @classmethod
    def from_design(
        cls,
        design: ControllerDesign,
        spec: Any = None,  # a spec of cls.Spec, or None
    ) -> AdmittanceController:
        """The per-joint PD inside; k_a from the inner loop's stiffest Cartesian direction."""
        spec = spec or cls.Spec()
        robot, g = design.model, design.gains
        J = robot.tool_jacobian(design.q0)[:3]
        compliance = J @ np.diag(1.0 / g.kp) @ J.T  # [m/N] of the inner loop at q0
        if robot.planar:
            compliance = compliance[np.ix_([0, 2], [0, 2])]
        c_min = float(np.linalg.eigvalsh(compliance)[0])
        own = spec.gains
        lam = force_bandwidth_default(design.control_period) if own.force_bandwidth is None \
            else float(own.force_bandwidth)  # fmt: skip
        k_a = lam * (1.0 / design.stiffness + c_min)
        new = cls(robot, g.kp, g.kd, k_a, float(own.max_shift), contact_force=spec.contact_force)
        new.gains_used = {"force_bandwidth": lam, "max_shift": float(own.max_shift)}
        return new

    def compute_gains_used(self, design: ControllerDesign) -> dict[str, Any]:
        """The design gains, the inner PD, λ_a and δ_max."""
        return {**super().compute_gains_used(design), **getattr(self, "gains_used", {})}

    def __init__(self, robot, kp, kd, admittance: float, max_shift: float,
                 contact_force: float = CONTACT_FORCE):  # fmt: skip
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self.admittance = float(admittance)
        self.max_shift = float(max_shift)
        self.contact_force = float(contact_force)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return np.concatenate([self.compute_head(), self.kp, self.kd,
                               [self.admittance, self.max_shift, self.contact_force]])  # fmt: skip

    def compute_initial_state(self) -> np.ndarray:
        return np.zeros(1)

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"shift": ()}

"""Joint PD plus gravity compensation: τ = K_P (q_d − q) + K_D (q̇_d − q̇) + ĝ(q).

The classic PD + gravity law (Takegaki & Arimoto 1981): the per-joint design's K_P, K_D
(docs/derivation.md §8) and the gravity torque ĝ(q) of the controller's own model, which needs
the whole q at every joint (centralized; ``model_knowledge: gravity``). With the exact model the
static gravity error of a PD vanishes; the contact force is not compensated (it is not fed
forward), so the force reaches f_nd only as far as the plan's depth and the PD stiffness allow.

Parameters: the shared head (:mod:`adcc.controllers.model_based`), then ``kp (n), kd (n)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc._jit import jit, kernel
from adcc.controllers.gains import JointPDGains
from adcc.controllers.model_based import P_LAW, ModelBasedController, ModelBasedSpec, model_handle
from adcc.controllers.registry import CONTROLLERS
from adcc.dynamics import gravity
from adcc.exceptions import ConfigError
from adcc.parts import JOINT_GAINS, NEEDS_MODEL, PLANS_CONTACT
from adcc.signatures import CONTROL_OUTPUT

if TYPE_CHECKING:
    from adcc.controllers.controller import ControllerSpec
    from adcc.controllers.design import ControllerDesign


@jit
def pd_gravity_torque(p: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray) -> int:
    """τ (n,) [N·m] of the law; returns the dynamics code."""
    n = int(p[0])
    q = np.ascontiguousarray(obs[1 : 1 + n])
    code = gravity(model_handle(p), q, tau)
    for i in range(n):
        tau[i] += (p[P_LAW + i] * (ref[i] - obs[1 + i])
                   + p[P_LAW + n + i] * (ref[n + i] - obs[1 + n + i]))  # fmt: skip
    return code


@kernel(CONTROL_OUTPUT)
def pd_gravity_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """τ at the current state (signature CONTROL_OUTPUT); no state."""
    return pd_gravity_torque(p, obs, ref, tau)


class PDGravitySpec(ModelBasedSpec):
    """``controller`` of ``pd_gravity``."""

    #: K_P, K_D of the joint PD (default: the paper's servo's rule) and the design inputs.
    gains: JointPDGains = JointPDGains()


@CONTROLLERS.register
class PDGravityController(ModelBasedController):
    """Joint PD + gravity compensation from the controller's own model.

    Args:
        robot: The controller's model of the arm.
        kp: K_P (n,) [N·m/rad].
        kd: K_D (n,) [N·m·s/rad].
    """

    name = "pd_gravity"
    namespace = "pd_gravity"
    model_knowledge = "gravity"
    tags = frozenset({PLANS_CONTACT, NEEDS_MODEL, JOINT_GAINS})
    Spec = PDGravitySpec
    output_kernel = pd_gravity_output

    @classmethod
    def from_design(
        cls, design: ControllerDesign, spec: ControllerSpec | None = None
    ) -> PDGravityController:
        """K_P, K_D of the per-joint design; ĝ from the design's model."""
        return cls(design.model, design.gains.kp, design.gains.kd)

    def __init__(self, robot, kp, kd):
        n = robot.nq
        self.kp = _positive("kp", kp, n)
        self.kd = _positive("kd", kd, n)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return np.concatenate([self.compute_head(), self.kp, self.kd])


def _positive(name: str, value, n: int) -> np.ndarray:
    """(n,) finite positive gains, or a one-line error naming ``controller.gains.<name>``."""
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,) or not (np.isfinite(arr).all() and (arr > 0).all()):
        raise ConfigError(f"controller.gains.{name}", np.asarray(value).tolist(),
                          f"{n} finite numbers > 0")  # fmt: skip
    return arr

"""Joint PD on the reference, no model: τ = −K_P (q − q_d) − K_D (q̇ − q̇_d).

The plainest decentralized servo, and the first controller beside the paper's: it needs no
change to the loop (it is a compiled law of the CONTROL_OUTPUT signature with its own parameter
vector, stepped by the loop as a law without a state), which is what the loop's interfaces
promise. Its gains follow the same rule as the paper's servo (docs/derivation.md, "Default
gains"): K_P = m̄ ω², K_D = 2 m̄ ω, or ``controller.gains.kp``, ``kd``.

Parameters ``p``: ``[n, kp (n), kd (n)]``; no state; no signals.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc._jit import jit, kernel
from adcc.controllers.controller import Controller, ControllerSpec
from adcc.controllers.gains import JointPDGains
from adcc.controllers.registry import CONTROLLERS
from adcc.exceptions import ConfigError
from adcc.parts import JOINT_GAINS, PER_JOINT, PLANS_CONTACT
from adcc.signatures import CONTROL_OUTPUT

if TYPE_CHECKING:
    from adcc.controllers.gains import AdaptiveGains


@jit
def compute_pd_torque(p: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray) -> None:
    """τ_i = −K_P,i (q_i − q_d,i) − K_D,i (q̇_i − q̇_d,i) [N·m], each joint on its own."""
    n = int(p[0])
    for i in range(n):
        tau[i] = -p[1 + i] * (obs[1 + i] - ref[i]) - p[1 + n + i] * (obs[1 + n + i] - ref[n + i])


@kernel(CONTROL_OUTPUT)
def pd_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """τ at the current state (signature CONTROL_OUTPUT); no state to advance."""
    compute_pd_torque(p, obs, ref, tau)
    return 0


class PDSpec(ControllerSpec):
    """``controller`` of ``pd``."""

    #: K_P, K_D of the joint PD (default: the paper's servo's rule) and the design inputs.
    gains: JointPDGains = JointPDGains()


@CONTROLLERS.register
class PDController(Controller):
    """Joint PD without any model.

    Args:
        kp: K_P, shape (n,) [N·m/rad].
        kd: K_D, shape (n,) [N·m·s/rad].
    """

    name = "pd"
    namespace = "pd"
    model_knowledge = "nothing"
    tags = frozenset({PLANS_CONTACT, PER_JOINT, JOINT_GAINS})
    Spec = PDSpec
    output_kernel = pd_output

    @classmethod
    def from_gains(cls, gains: AdaptiveGains) -> PDController:
        """K_P and K_D of the default design (the paper's servo's rule)."""
        return cls(gains.kp, gains.kd)

    def __init__(self, kp, kd):
        kp = np.asarray(kp, dtype=float).ravel()
        kd = np.asarray(kd, dtype=float).ravel()
        for name, arr in (("kp", kp), ("kd", kd)):
            if arr.shape != kp.shape or not (np.isfinite(arr).all() and (arr > 0).all()):
                raise ConfigError(f"controller.gains.{name}", arr.tolist(),
                                  f"{kp.size} finite numbers > 0")  # fmt: skip
        self.kp, self.kd = kp, kd
        super().__init__(kp.size)

    def compute_params(self) -> np.ndarray:
        return np.concatenate([[float(self.n)], self.kp, self.kd])

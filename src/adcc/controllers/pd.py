"""Joint PD on the reference, no model: τ = −K_P (q − q_d) − K_D (q̇ − q̇_d).

The plainest decentralized servo, and the first controller beside the paper's: it needs no
change to the loop (it is a compiled law of the CONTROL_STEP signature with its own parameter
vector), which is what the loop's interfaces promise. Its gains follow the same rule as the
paper's servo (docs/derivation.md, "Default gains"): K_P = m̄ ω², K_D = 2 m̄ ω.

Parameters ``p``: ``[n, kp (n), kd (n)]``; no state; no signals.
"""

from __future__ import annotations

import numpy as np

from adcc._jit import jit, kernel
from adcc.controllers.controller import Controller
from adcc.exceptions import ConfigError
from adcc.signatures import CONTROL_OUTPUT, CONTROL_STEP


@jit
def compute_pd_torque(p, obs, ref, tau):
    """τ_i = −K_P,i (q_i − q_d,i) − K_D,i (q̇_i − q̇_d,i) [N·m], each joint on its own."""
    n = int(p[0])
    for i in range(n):
        tau[i] = -p[1 + i] * (obs[1 + i] - ref[i]) - p[1 + n + i] * (obs[1 + n + i] - ref[n + i])


@kernel(CONTROL_OUTPUT)
def pd_output(p, s, obs, ref, tau, sig):
    """τ at the current state (signature CONTROL_OUTPUT)."""
    compute_pd_torque(p, obs, ref, tau)
    return 0


@kernel(CONTROL_STEP)
def pd_step(p, s, obs, ref, dt, tau, sig):
    """Sampled step: the output; no state to advance (signature CONTROL_STEP)."""
    compute_pd_torque(p, obs, ref, tau)
    return 0


class PDController(Controller):
    """Joint PD without any model.

    Args:
        kp: K_P, shape (n,) [N·m/rad].
        kd: K_D, shape (n,) [N·m·s/rad].
    """

    name = "pd"
    namespace = "pd"
    model_knowledge = "nothing"
    step_kernel = pd_step
    output_kernel = pd_output
    gain_names = ("kp", "kd")

    @classmethod
    def from_gains(cls, gains) -> PDController:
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

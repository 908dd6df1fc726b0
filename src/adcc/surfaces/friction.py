"""Friction at the tool: a regularized Coulomb force opposing the tool's sliding on the surface.

Where the tool presses on the surface with the normal force f_n = k_f δ of (2.4), it drags:

    f_t = −μ f_n tanh(‖v_t‖ / v_s) v_t / ‖v_t‖,        v_t = v − (v·n_out) n_out,

with v the tool point's velocity [m/s], n_out the surface's outward normal at the contact,
μ the friction coefficient and v_s the smoothing velocity [m/s] (below it the force grows
linearly with the sliding speed, slope μ f_n / v_s: a stiff law for a small v_s, which the
engines split their step for). The force is zero out of contact (f_n = 0) and has no normal
component; ‖f_t‖ ≤ μ f_n (the Coulomb cone), → μ f_n once ‖v_t‖ ≫ v_s.

This is the paper's model with friction added: (2.4) is frictionless, and neither theorem
covers f_t (it enters (2.1) as a load J_pᵀ f_t that no servo models; the adaptive and integral
terms see it as part of the disturbance they compensate).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from adcc._jit import inline
from adcc.spec import Spec


class ToolFrictionSpec(Spec):
    """``surface.friction``: Coulomb friction at the tool, smoothed near zero sliding speed."""

    #: μ [-], the friction coefficient: ‖f_t‖ → μ f_n while the tool slides; 0: frictionless
    #: (the paper's (2.4)).
    mu: float = Field(0.0, ge=0.0, le=2.0)
    #: v_s [m/s]: below this sliding speed the force grows linearly (tanh(‖v_t‖ / v_s)).
    smoothing_velocity: float = Field(1.0e-3, gt=0.0, le=1.0)

    def kernel_params(self) -> np.ndarray:
        """[μ, v_s] (the engines' parameters)."""
        return np.array([float(self.mu), float(self.smoothing_velocity)])


@inline
def tool_friction(mu: float, v_s: float, f: np.ndarray, v: np.ndarray) -> None:
    """Add the friction force f_t to the contact force ``f`` (3,) [N] in place.

    Args:
        mu: μ [-] (0: nothing added).
        v_s: Smoothing velocity [m/s] (> 0).
        f: The normal force k_f δ n_out of (2.4) [N] (zero out of contact); f_t is added.
        v: The tool point's velocity, world frame (3,) [m/s].
    """
    fn = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if mu <= 0.0 or fn <= 0.0:
        return
    n0, n1, n2 = f[0] / fn, f[1] / fn, f[2] / fn
    vn = v[0] * n0 + v[1] * n1 + v[2] * n2
    t0, t1, t2 = v[0] - vn * n0, v[1] - vn * n1, v[2] - vn * n2
    speed = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if speed <= 0.0:
        return
    g = mu * fn * math.tanh(speed / v_s) / speed
    f[0] -= g * t0
    f[1] -= g * t1
    f[2] -= g * t2

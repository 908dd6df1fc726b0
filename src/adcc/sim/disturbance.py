"""Input disturbance d of (2.1), of the class bounded by (2.2).

d_i(t, q, q̇) = d¹_i + d²_i q_i + d³_i q̇_i + a_i sin(2π t / P_i)   [N·m]

so that |d_i| ≤ (d¹_i + |a_i|) + d²_i |q_i| + d³_i |q̇_i|: the per-joint ("decentralized") form
of (2.2), with each joint's disturbance depending on the activity of that joint only, as the
paper's motivation says. Positive d³ is anti-damping, the hardest sign for the controller. The
sine (``plant.disturbance.sine: {amplitude, period}``) is a time-varying load that no constant
estimate can cancel: what adaptation has to follow.
"""

from __future__ import annotations

import math

import numpy as np

from adcc._jit import inline
from adcc.exceptions import ConfigError

#: Length of the disturbance's parameter block per joint: [d¹, d², d³, a, ω] (each n long).
PARAMS_PER_JOINT = 5


@inline
def compute_disturbance(dp, n, t, q, v, i):
    """d_i(t, q, q̇) [N·m] of joint i from the block dp = [d¹, d², d³, a, ω = 2π/P] (5n,)."""
    d = dp[i] + dp[n + i] * q[i] + dp[2 * n + i] * v[i]
    a = dp[3 * n + i]
    if a != 0.0:  # most runs have no sine: skip its sin()
        d += a * math.sin(dp[4 * n + i] * t)
    return d


class InputDisturbance:
    """Disturbance torque added to the actuator torque.

    Args:
        n: Number of joints.
        constant: d¹ (n,) [N·m].
        position: d² (n,) [N·m/rad].
        velocity: d³ (n,) [N·m·s/rad].
        amplitude: a (n,) [N·m] of the sine.
        period: P (n,) [s] of the sine (> 0 where a ≠ 0).
    """

    def __init__(self, n: int, constant=None, position=None, velocity=None, amplitude=None,
                 period=None):  # fmt: skip
        self.n = n
        self.constant = self._check("constant", constant)
        self.position = self._check("position", position)
        self.velocity = self._check("velocity", velocity)
        self.amplitude = self._check("sine.amplitude", amplitude)
        period = np.ones(n) if period is None else self._check("sine.period", period)
        if (period <= 0.0).any():
            raise ConfigError("plant.disturbance.sine.period", np.asarray(period).tolist(),
                              "periods > 0 [s]")  # fmt: skip
        self.period = period
        self.active = bool(np.any(self.constant) or np.any(self.position)
                           or np.any(self.velocity) or np.any(self.amplitude))  # fmt: skip

    def _check(self, name, value) -> np.ndarray:
        if value is None:
            return np.zeros(self.n)
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            arr = np.full(self.n, float(arr))
        if arr.shape != (self.n,) or not np.isfinite(arr).all():
            raise ConfigError(
                f"plant.disturbance.{name}", value, f"a number or a list of {self.n} finite numbers"
            )
        return arr

    def kernel_params(self) -> np.ndarray:
        """[d¹, d², d³, a, ω = 2π/P] (5n,) for :func:`compute_disturbance`."""
        return np.concatenate([self.constant, self.position, self.velocity, self.amplitude,
                               2.0 * np.pi / self.period])  # fmt: skip

    def compute(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """d(t, q, q̇), shape (n,) [N·m]."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        dp = self.kernel_params()
        return np.array([compute_disturbance(dp, self.n, float(t), q, v, i)
                         for i in range(self.n)])  # fmt: skip

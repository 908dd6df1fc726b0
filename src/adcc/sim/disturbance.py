"""Input disturbance d of (2.1), of the class bounded by (2.2).

d_i(t, q, q̇) = d¹_i + d²_i q_i + d³_i q̇_i   [N·m]

so that |d_i| ≤ d¹_i + d²_i |q_i| + d³_i |q̇_i|: the per-joint ("decentralized") form of (2.2),
with each joint's disturbance depending on the activity of that joint only, as the paper's
motivation says. Positive d³ is anti-damping, the hardest sign for the controller.
"""

from __future__ import annotations

import numpy as np

from adcc._jit import inline
from adcc.exceptions import ConfigError


@inline
def compute_disturbance(d1, d2, d3, q, v, i):
    """d_i = d¹_i + d²_i q_i + d³_i q̇_i [N·m] of joint i."""
    return d1[i] + d2[i] * q[i] + d3[i] * v[i]


class InputDisturbance:
    """Disturbance torque added to the actuator torque.

    Args:
        n: Number of joints.
        constant: d¹ (n,) [N·m].
        position: d² (n,) [N·m/rad].
        velocity: d³ (n,) [N·m·s/rad].
    """

    def __init__(self, n: int, constant=None, position=None, velocity=None):
        self.n = n
        self.constant = self._check("constant", constant)
        self.position = self._check("position", position)
        self.velocity = self._check("velocity", velocity)
        self.active = bool(np.any(self.constant) or np.any(self.position) or np.any(self.velocity))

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
        """[d¹ (n), d² (n), d³ (n)]."""
        return np.concatenate([self.constant, self.position, self.velocity])

    def compute(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """d(t, q, q̇), shape (n,) [N·m]."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        return np.array(
            [compute_disturbance(self.constant, self.position, self.velocity, q, v, i)
             for i in range(self.n)]
        )  # fmt: skip

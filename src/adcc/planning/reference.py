"""The joint reference that the servos track, sampled in time.

Between the planning samples, q_d(t) is the cubic Hermite interpolant through (q_d, q̇_d) at
the samples (C¹ in t). It is evaluated by a compiled law here, because the continuous mode asks
for it at every right-hand side evaluation and the sampled mode at every control instant;
``tests/test_planning.py`` checks it against SciPy's ``CubicHermiteSpline``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcc._jit import jit


@jit
def hermite_evaluate(
    knots: np.ndarray,
    y: np.ndarray,
    dy: np.ndarray,
    times: np.ndarray,
    out_y: np.ndarray,
    out_dy: np.ndarray,
) -> None:
    """Cubic Hermite interpolation through (y, ẏ) at the knots, evaluated at ``times``.

    On [t_i, t_{i+1}], with h = t_{i+1} − t_i and s = (t − t_i)/h:
    y(t) = h00 y_i + h10 h ẏ_i + h01 y_{i+1} + h11 h ẏ_{i+1}, with the Hermite basis
    h00 = 2s³ − 3s² + 1, h10 = s³ − 2s² + s, h01 = −2s³ + 3s², h11 = s³ − s²; outside the
    knots the first or last piece is extended.

    Args:
        knots: (K,) strictly increasing times [s].
        y, dy: (K, n) values and their time derivatives at the knots.
        times: (M,) evaluation times [s].
        out_y, out_dy: (M, n) outputs: y(t) and ẏ(t).
    """
    K = knots.size
    n = y.shape[1]
    for k in range(times.size):
        t = times[k]
        i = np.searchsorted(knots, t, side="right") - 1
        i = min(max(i, 0), K - 2)
        h = knots[i + 1] - knots[i]
        s = (t - knots[i]) / h
        s2 = s * s
        s3 = s2 * s
        h00 = 2.0 * s3 - 3.0 * s2 + 1.0
        h10 = s3 - 2.0 * s2 + s
        h01 = -2.0 * s3 + 3.0 * s2
        h11 = s3 - s2
        d00 = (6.0 * s2 - 6.0 * s) / h
        d10 = 3.0 * s2 - 4.0 * s + 1.0
        d01 = (6.0 * s - 6.0 * s2) / h
        d11 = 3.0 * s2 - 2.0 * s
        for j in range(n):
            a, b = y[i, j], y[i + 1, j]
            da, db = dy[i, j], dy[i + 1, j]
            out_y[k, j] = h00 * a + h10 * h * da + h01 * b + h11 * h * db
            out_dy[k, j] = d00 * a + d10 * da + d01 * b + d11 * db


@dataclass(frozen=True)
class ReferenceTrajectory:
    """Joint and task references on a time grid.

    Attributes:
        t: Sample times, shape (N,) [s], strictly increasing, t[0] = 0.
        q_d: Desired joint positions, shape (N, n) [rad].
        v_d: Desired joint velocities, shape (N, n) [rad/s], consistent with q_d
            (q̇_d = J_x⁺ ẋ_d, not differences of q_d).
        x_cd: Desired surface coordinates, shape (N, k) [m], k = 1 (planar) or 2.
        f_nd: Desired normal force magnitude, shape (N,) [N].
        depth_d: Desired depth δ_d, shape (N,) [m] (δ*_d of (3.1) with known stiffness).
        p_d: Desired tool position, shape (N, 3) [m].
    """

    t: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    x_cd: np.ndarray
    f_nd: np.ndarray
    depth_d: np.ndarray
    p_d: np.ndarray

    def __post_init__(self):
        for name in ("t", "q_d", "v_d"):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name), float))

    def interpolate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(q_d(t), q̇_d(t)) by cubic Hermite interpolation of the samples (C¹ in t)."""
        q, v = self.resample(np.array([float(t)]))
        return q[0], v[0]

    def resample(self, t_new: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_d, q̇_d) at the times t_new, shape (len, n) each."""
        t_new = np.ascontiguousarray(t_new, dtype=float).ravel()
        q = np.empty((t_new.size, self.q_d.shape[1]))
        v = np.empty_like(q)
        hermite_evaluate(self.t, self.q_d, self.v_d, t_new, q, v)
        return q, v

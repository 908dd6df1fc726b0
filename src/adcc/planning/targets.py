"""Desired tool pose on a surface: x_d = [δ_d, x_cd, orientation] (Section 3.A), and its twist.

The position part is the point of the surface at coordinates x_cd, pushed a depth δ_d into the
material along the normal. The orientation part holds the tool normal to the surface: the tool
z axis points into the surface (−n_out), and its x axis is a fixed world direction ``a``
(the tool x axis at the initial posture) projected onto the tangent plane, so the tool does not
spin about the normal as it slides. For planar arms (motion in the world x–z plane) the tool's
x axis (along the last link) points into the surface instead, and only the angle about world y
is controlled.

The map is written once, as the compiled kernel :func:`target_pose_twist`, which
:class:`ToolTarget` and the online planner's compiled step (:mod:`adcc.planning.online`) both
call. Its twist is analytic. With n = n_out(x_c), ṅ = (∂n/∂x_c) ẋ_c and R_d = [x, y, z]:

* spatial: z = −n, b = a − (a·n) n, x = b/‖b‖, y = z × x;
  ż = −ṅ, ḃ = −(a·ṅ) n − (a·n) ṅ, ẋ = (ḃ − (x·ḃ) x)/‖b‖, ẏ = ż × x + z × ẋ;
* planar: x = −n, y = e_y (world y), z = x × y; ẋ = −ṅ, ẏ = 0, ż = ẋ × y;

and ω_d = ½ (x × ẋ + y × ẏ + z × ż) (from Ṙ_d = [ω_d]× R_d: Σ_i e_i × (ω × e_i) = 2ω). The
linear part is the chain rule of p_d = p(x_c) − δ_d n(x_c):
ṗ_d = (∂p/∂x_c − δ_d ∂n/∂x_c) ẋ_c − δ̇_d n.

Target parameter vector ``tp`` (:meth:`ToolTarget.kernel_params`), float64 (:data:`TP_SIZE`,)
= (20,): ``[sp (16, surface, layout of adcc.surfaces.kernels) | planar (0/1) | a (3)]`` with
``a`` the unit reference axis (unused when planar).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from adcc._jit import jit
from adcc.exceptions import PlanningError
from adcc.surfaces import Surface
from adcc.surfaces.kernels import SP_SIZE, surface_chart

__all__ = ["TARGET_AXIS_NORMAL", "TP_SIZE", "TW_SHAPE", "ToolTarget", "target_pose_twist"]

#: Index of the planar flag in ``tp``.
TP_PLANAR = SP_SIZE
#: Index of the reference axis a (3) in ``tp``.
TP_AXIS = SP_SIZE + 1
#: Length of the target parameter vector.
TP_SIZE = SP_SIZE + 4
#: Shape of the work array of :func:`target_pose_twist`, columns [∂p/∂x_c (2), ∂n/∂x_c (2), p, n]
#: (2-D slices: no reshape in the hot path).
TW_SHAPE = (3, 6)
#: Return code of :func:`target_pose_twist` when the reference axis is normal to the surface.
TARGET_AXIS_NORMAL = 1
#: Below this norm [-] of the tangential projection of a, the tool x axis is undefined.
_MIN_PROJECTION = 1.0e-6


@jit
def _cross(a0, a1, a2, b0, b1, b2):
    """a × b of two 3-vectors given by components (a tuple)."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@jit
def target_pose_twist(
    tp: np.ndarray,
    xc: np.ndarray,
    xc_dot: np.ndarray,
    depth: float,
    depth_dot: float,
    work: np.ndarray,
    p_out: np.ndarray,
    R_out: np.ndarray,
    twist_out: np.ndarray,
) -> int:
    """Desired tool pose (p_d, R_d) and twist [ṗ_d; ω_d] (analytic; see the module docstring).

    Args:
        tp: Target parameter vector, shape (20,).
        xc: Both surface coordinates x_cd, shape (2,) [m].
        xc_dot: Their rate ẋ_cd, shape (2,) [m/s].
        depth: Desired depth δ_d [m] (> 0 inside the material).
        depth_dot: Its rate δ̇_d [m/s].
        work: Scratch, shape :data:`TW_SHAPE` = (3, 6) (overwritten).
        p_out: Output, p_d in world frame, shape (3,) [m].
        R_out: Output, R_d = [x, y, z] (world axes of the tool), shape (3, 3) [-].
        twist_out: Output, [ṗ_d (3) [m/s]; ω_d (3) [rad/s]] in world axes, shape (6,).

    Returns:
        0, or :data:`TARGET_AXIS_NORMAL` (spatial arms) when the reference axis is normal to
        the surface at x_c (outputs then undefined).
    """
    dp = work[:, 0:2]
    dn = work[:, 2:4]
    p = work[:, 4]
    n = work[:, 5]
    surface_chart(tp[:SP_SIZE], xc, p, n, dp, dn)
    u = xc_dot[0]
    w = xc_dot[1]
    for i in range(3):
        p_out[i] = p[i] - depth * n[i]
        twist_out[i] = (dp[i, 0] - depth * dn[i, 0]) * u + (dp[i, 1] - depth * dn[i, 1]) * w
        twist_out[i] -= depth_dot * n[i]
    n0, n1, n2 = n[0], n[1], n[2]
    m0 = dn[0, 0] * u + dn[0, 1] * w  # ṅ = (∂n/∂x_c) ẋ_c
    m1 = dn[1, 0] * u + dn[1, 1] * w
    m2 = dn[2, 0] * u + dn[2, 1] * w
    if tp[TP_PLANAR] != 0.0:
        x0, x1, x2 = -n0, -n1, -n2
        xd0, xd1, xd2 = -m0, -m1, -m2
        y0, y1, y2 = 0.0, 1.0, 0.0
        yd0, yd1, yd2 = 0.0, 0.0, 0.0
        z0, z1, z2 = _cross(x0, x1, x2, y0, y1, y2)
        zd0, zd1, zd2 = _cross(xd0, xd1, xd2, y0, y1, y2)
    else:
        a0, a1, a2 = tp[TP_AXIS], tp[TP_AXIS + 1], tp[TP_AXIS + 2]
        an = a0 * n0 + a1 * n1 + a2 * n2
        am = a0 * m0 + a1 * m1 + a2 * m2
        b0, b1, b2 = a0 - an * n0, a1 - an * n1, a2 - an * n2
        nb = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        if nb < _MIN_PROJECTION:
            return TARGET_AXIS_NORMAL
        bd0 = -am * n0 - an * m0  # ḃ
        bd1 = -am * n1 - an * m1
        bd2 = -am * n2 - an * m2
        x0, x1, x2 = b0 / nb, b1 / nb, b2 / nb
        c = x0 * bd0 + x1 * bd1 + x2 * bd2
        xd0, xd1, xd2 = (bd0 - c * x0) / nb, (bd1 - c * x1) / nb, (bd2 - c * x2) / nb
        z0, z1, z2 = -n0, -n1, -n2
        zd0, zd1, zd2 = -m0, -m1, -m2
        y0, y1, y2 = _cross(z0, z1, z2, x0, x1, x2)
        e0, e1, e2 = _cross(zd0, zd1, zd2, x0, x1, x2)
        f0, f1, f2 = _cross(z0, z1, z2, xd0, xd1, xd2)
        yd0, yd1, yd2 = e0 + f0, e1 + f1, e2 + f2
    R_out[0, 0], R_out[1, 0], R_out[2, 0] = x0, x1, x2
    R_out[0, 1], R_out[1, 1], R_out[2, 1] = y0, y1, y2
    R_out[0, 2], R_out[1, 2], R_out[2, 2] = z0, z1, z2
    g0, g1, g2 = _cross(x0, x1, x2, xd0, xd1, xd2)
    h0, h1, h2 = _cross(y0, y1, y2, yd0, yd1, yd2)
    k0, k1, k2 = _cross(z0, z1, z2, zd0, zd1, zd2)
    twist_out[3] = 0.5 * (g0 + h0 + k0)  # ω_d = ½ Σ e_i × ė_i
    twist_out[4] = 0.5 * (g1 + h1 + k1)
    twist_out[5] = 0.5 * (g2 + h2 + k2)
    return 0


class ToolTarget:
    """Maps (x_c, δ_d) to the desired tool pose, and their rates to the desired tool twist.

    Args:
        surface: The contact surface.
        planar: True for planar arms (x_c has 1 entry; the second surface coordinate is 0).
        reference_axis: World direction a (3,) whose tangential projection is the tool x axis
            (spatial arms only).
    """

    def __init__(self, surface: Surface, planar: bool, reference_axis=None):
        self.surface = surface
        self.planar = bool(planar)
        #: Surface coordinates the task controls: both for spatial arms; for planar arms the
        #: one whose tangent lies in the x–z plane (x_c[1] for a wall with t1 = world y).
        self.coordinate_index = np.array([0, 1])
        if planar:
            t1 = surface.compute_frame(np.zeros(2))[:, 0]
            self.coordinate_index = np.array([1 if abs(t1[1]) > 0.5 else 0])
        a = np.array([1.0, 0.0, 0.0] if reference_axis is None else reference_axis, float)
        self.reference_axis = a / np.linalg.norm(a)
        tp = np.zeros(TP_SIZE)
        tp[:SP_SIZE] = surface.kernel_params()
        tp[TP_PLANAR] = 1.0 if self.planar else 0.0
        tp[TP_AXIS : TP_AXIS + 3] = self.reference_axis
        tp.setflags(write=False)
        self._tp = tp

    def kernel_params(self) -> np.ndarray:
        """Parameter vector of :func:`target_pose_twist` (read only; module layout), (20,)."""
        return self._tp

    def full_coordinates(self, x_c: ArrayLike) -> np.ndarray:
        """Surface coordinates as 2 numbers (planar arms: (x_c, 0))."""
        x_c = np.atleast_1d(np.asarray(x_c, dtype=float))
        if not self.planar:
            return x_c
        full = np.zeros(2)
        full[self.coordinate_index[0]] = x_c[0]
        return full

    def _evaluate(self, x_c, x_c_dot, depth, depth_dot, t):
        xc = np.ascontiguousarray(self.full_coordinates(x_c), dtype=np.float64)
        xcd = np.ascontiguousarray(self.full_coordinates(x_c_dot), dtype=np.float64)
        p = np.empty(3)
        R = np.empty((3, 3))
        tw = np.empty(6)
        code = target_pose_twist(self._tp, xc, xcd, float(depth), float(depth_dot),
                                 np.empty(TW_SHAPE), p, R, tw)  # fmt: skip
        if code == TARGET_AXIS_NORMAL:
            raise PlanningError(
                f"t = {t:.4f} s: the tool reference axis {self.reference_axis.tolist()} is normal "
                f"to the surface at x_c = {xc.tolist()}; choose another initial posture",
                time=t,
            )
        return p, R, tw

    def compute_pose(
        self, x_c: ArrayLike, depth: float, t: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Desired tool position p_d (3,) [m] and orientation R_d (3, 3).

        Args:
            x_c: Surface coordinates (1 or 2 numbers) [m].
            depth: Desired depth δ_d [m] (> 0 inside the material).
            t: Time [s], only for error messages.

        Raises:
            PlanningError: The reference axis is normal to the surface at x_c (spatial arms).
        """
        zero = np.zeros(np.atleast_1d(np.asarray(x_c)).size)
        p, R, _ = self._evaluate(x_c, zero, depth, 0.0, t)
        return p, R

    def compute_twist(
        self, x_c: ArrayLike, x_c_dot: ArrayLike, depth: float, depth_dot: float, t: float = 0.0
    ) -> np.ndarray:
        """Desired tool twist [ṗ_d; ω_d] (6,) [m/s, rad/s] in world axes (analytic).

        Args:
            x_c: Surface coordinates (1 or 2 numbers) [m].
            x_c_dot: Their rate (as many numbers) [m/s].
            depth: Desired depth δ_d [m].
            depth_dot: Its rate δ̇_d [m/s].
            t: Time [s], only for error messages.

        Raises:
            PlanningError: The reference axis is normal to the surface at x_c (spatial arms).
        """
        return self._evaluate(x_c, x_c_dot, depth, depth_dot, t)[2]

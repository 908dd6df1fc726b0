"""Compiled laws of the contact surfaces: the only implementation of their math.

Every function here is compiled with :func:`adcc._jit.jit` (nopython, lazy), takes float64
arrays and scalars, and writes its results into output arrays passed in (no allocation), so
the compiled simulation loop calls them directly and the Python classes of
:mod:`adcc.surfaces` call the very same functions. The formulas, coordinate conventions and
singular sets are documented on :class:`~adcc.surfaces.Plane`,
:class:`~adcc.surfaces.Sphere` and :class:`~adcc.surfaces.Cylinder`.

Surface parameter vector ``sp`` (:meth:`Surface.kernel_params`), float64 of shape
(:data:`SP_SIZE`,) = (16,), entry 0 the shape id (unused entries are 0):

============  ==  ============================================================================
shape         id  layout
============  ==  ============================================================================
plane          0  ``[0, point(1:4), normal(4:7), t1(7:10), t2(10:13), 0, 0, 0]``
sphere         1  ``[1, center(1:4), radius(4), 0 ...]``
cylinder       2  ``[2, point(1:4), axis(4:7), e1(7:10), e2(10:13), radius(13), 0, 0]``
============  ==  ============================================================================

Points [m] and unit vectors [-] are in world frame. ``normal`` is the plane's outward unit
normal; ``t1``, ``t2`` its tangent frame; ``axis`` the cylinder's unit axis and ``e1``,
``e2 = axis × e1`` its angular reference directions. An unknown shape id gives NaN outputs
(which the loop reports as divergence).

Kernels (``sp`` as above; inputs ``r`` (3,) [m], ``xc`` (2,) [m]):

* :func:`surface_depth_normal` ``(sp, r, n_out) -> δ``
* :func:`surface_coordinates` ``(sp, r, xc_out)``
* :func:`coordinates_array` ``(sp, r_points (N, 3), out (N, 2))``
* :func:`surface_chart` ``(sp, xc, p_out, n_out, dp_out, dn_out)``
* :func:`surface_point` ``(sp, xc, depth, p_out)``
* :func:`surface_frame` ``(sp, xc, R_out)``
* :func:`surface_point_velocity` ``(sp, xc, xc_dot, depth, depth_dot, v_out)``

They dispatch on the shape id to the per-shape laws, which take scalars and return tuples:
``<shape>_depth_normal(sp, x, y, z) -> (δ, n_x, n_y, n_z)``,
``<shape>_coordinates(sp, x, y, z) -> (x_c1, x_c2)`` and
``<shape>_chart(sp, x_c1, x_c2) -> (p, n_out, ∂p/∂x_c1, ∂p/∂x_c2, ∂n_out/∂x_c1,
∂n_out/∂x_c2)`` (each a 3-tuple), with ``<shape>`` one of plane, sphere, cylinder.
"""

from __future__ import annotations

import math

import numpy as np

from adcc._jit import inline, jit

#: A point or a vector in compiled code: three floats.
Vec3 = tuple[float, float, float]
#: A chart: p, n_out, ∂p/∂x_c1, ∂p/∂x_c2, ∂n_out/∂x_c1, ∂n_out/∂x_c2.
Chart = tuple[Vec3, Vec3, Vec3, Vec3, Vec3, Vec3]

__all__ = [
    "CYLINDER",
    "PLANE",
    "SPHERE",
    "SP_SIZE",
    "coordinates_array",
    "surface_chart",
    "surface_coordinates",
    "surface_depth_normal",
    "surface_frame",
    "surface_point",
    "surface_point_velocity",
]

#: Length of a surface parameter vector.
SP_SIZE = 16
#: Shape ids (entry 0 of the parameter vector).
PLANE = 0
SPHERE = 1
CYLINDER = 2

_NAN = math.nan


# ---------------------------------------------------------------------------------- plane
# Per shape: scalars in, tuples out (no array views, so they inline cheaply into any caller).


@inline
def plane_depth_normal(
    sp: np.ndarray, x: float, y: float, z: float
) -> tuple[float, float, float, float]:
    """Plane depth ``δ = (point - r)·n_out`` [m] and the (constant) normal."""
    nx = sp[4]
    ny = sp[5]
    nz = sp[6]
    return (sp[1] - x) * nx + (sp[2] - y) * ny + (sp[3] - z) * nz, nx, ny, nz


@inline
def plane_coordinates(sp: np.ndarray, x: float, y: float, z: float) -> tuple[float, float]:
    """Plane coordinates ``((r - point)·t1, (r - point)·t2)`` [m]."""
    dx = x - sp[1]
    dy = y - sp[2]
    dz = z - sp[3]
    return dx * sp[7] + dy * sp[8] + dz * sp[9], dx * sp[10] + dy * sp[11] + dz * sp[12]


@jit
def plane_chart(sp: np.ndarray, a: float, b: float) -> Chart:
    """Plane chart ``p = point + a·t1 + b·t2``, constant normal and tangents, ∂n = 0."""
    p = (
        sp[1] + a * sp[7] + b * sp[10],
        sp[2] + a * sp[8] + b * sp[11],
        sp[3] + a * sp[9] + b * sp[12],
    )
    n = (sp[4], sp[5], sp[6])
    zero = (0.0, 0.0, 0.0)
    return p, n, (sp[7], sp[8], sp[9]), (sp[10], sp[11], sp[12]), zero, zero


# ---------------------------------------------------------------------------------- sphere


@inline
def sphere_depth_normal(
    sp: np.ndarray, x: float, y: float, z: float
) -> tuple[float, float, float, float]:
    """Sphere depth ``R - ‖r - c‖`` [m] and normal ``(r - c)/‖r - c‖`` (``+z`` at the centre)."""
    dx = x - sp[1]
    dy = y - sp[2]
    dz = z - sp[3]
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist == 0.0:
        return sp[4], 0.0, 0.0, 1.0
    inv = 1.0 / dist
    return sp[4] - dist, dx * inv, dy * inv, dz * inv


@inline
def sphere_coordinates(sp: np.ndarray, x: float, y: float, z: float) -> tuple[float, float]:
    """Sphere arc-length coordinates ``(R·a, R·b)`` [m] (``(0, 0)`` at the centre)."""
    dx = x - sp[1]
    dy = y - sp[2]
    dz = z - sp[3]
    R = sp[4]
    return R * math.atan2(dx, dz), R * math.atan2(dy, math.hypot(dx, dz))


@jit
def sphere_chart(sp: np.ndarray, xc1: float, xc2: float) -> Chart:
    """Sphere chart ``p = c + R·d(a, b)``, ``n_out = d``, with ``(a, b) = x_c / R``."""
    R = sp[4]
    a = xc1 / R
    b = xc2 / R
    sa = math.sin(a)
    ca = math.cos(a)
    sb = math.sin(b)
    cb = math.cos(b)
    d = (cb * sa, sb, cb * ca)
    p = (sp[1] + R * d[0], sp[2] + R * d[1], sp[3] + R * d[2])
    # ∂p/∂x_c = ∂d/∂(a, b) since p = c + R·d and (a, b) = x_c / R; ∂n/∂x_c = ∂p/∂x_c / R.
    dp1 = (cb * ca, 0.0, -cb * sa)
    dp2 = (-sb * sa, cb, -sb * ca)
    dn1 = (dp1[0] / R, dp1[1] / R, dp1[2] / R)
    dn2 = (dp2[0] / R, dp2[1] / R, dp2[2] / R)
    return p, d, dp1, dp2, dn1, dn2


# ---------------------------------------------------------------------------------- cylinder


@inline
def _cylinder_radial(sp, x, y, z):
    """Axial position ``s`` [m] and radial vector ``v`` [m] of ``r``: ``(s, vx, vy, vz)``."""
    wx = x - sp[1]
    wy = y - sp[2]
    wz = z - sp[3]
    ux = sp[4]
    uy = sp[5]
    uz = sp[6]
    s = wx * ux + wy * uy + wz * uz
    return s, wx - s * ux, wy - s * uy, wz - s * uz


@inline
def cylinder_depth_normal(
    sp: np.ndarray, x: float, y: float, z: float
) -> tuple[float, float, float, float]:
    """Cylinder depth ``R - ρ`` [m] and radial normal ``v/‖v‖`` (``e1`` on the axis)."""
    _, vx, vy, vz = _cylinder_radial(sp, x, y, z)
    rho = math.sqrt(vx * vx + vy * vy + vz * vz)
    if rho == 0.0:
        return sp[13], sp[7], sp[8], sp[9]
    inv = 1.0 / rho
    return sp[13] - rho, vx * inv, vy * inv, vz * inv


@inline
def cylinder_coordinates(sp: np.ndarray, x: float, y: float, z: float) -> tuple[float, float]:
    """Cylinder coordinates ``(R·θ, s)`` [m] with ``θ = atan2(v·e2, v·e1)``."""
    s, vx, vy, vz = _cylinder_radial(sp, x, y, z)
    theta = math.atan2(
        sp[10] * vx + sp[11] * vy + sp[12] * vz, sp[7] * vx + sp[8] * vy + sp[9] * vz
    )
    return sp[13] * theta, s


@jit
def cylinder_chart(sp: np.ndarray, xc1: float, s: float) -> Chart:
    """Cylinder chart ``p = point + s·axis + R·n``, ``n = cos θ·e1 + sin θ·e2``, θ = x_c1/R."""
    R = sp[13]
    theta = xc1 / R
    st = math.sin(theta)
    ct = math.cos(theta)
    n = (ct * sp[7] + st * sp[10], ct * sp[8] + st * sp[11], ct * sp[9] + st * sp[12])
    # ∂n/∂θ = ∂p/∂x_c1 (p = point + s·axis + R·n, θ = x_c1 / R).
    dn_dtheta = (ct * sp[10] - st * sp[7], ct * sp[11] - st * sp[8], ct * sp[12] - st * sp[9])
    p = (
        sp[1] + s * sp[4] + R * n[0],
        sp[2] + s * sp[5] + R * n[1],
        sp[3] + s * sp[6] + R * n[2],
    )
    dn1 = (dn_dtheta[0] / R, dn_dtheta[1] / R, dn_dtheta[2] / R)
    return p, n, dn_dtheta, (sp[4], sp[5], sp[6]), dn1, (0.0, 0.0, 0.0)


# ---------------------------------------------------------------------------------- dispatch


@inline
def _depth_normal(sp, x, y, z):
    """``(δ, n_x, n_y, n_z)`` of any shape (NaN for an unknown shape id)."""
    kind = sp[0]
    if kind == 0.0:
        return plane_depth_normal(sp, x, y, z)
    if kind == 1.0:
        return sphere_depth_normal(sp, x, y, z)
    if kind == 2.0:
        return cylinder_depth_normal(sp, x, y, z)
    return _NAN, _NAN, _NAN, _NAN


@inline
def _coordinates(sp, x, y, z):
    """``(x_c1, x_c2)`` of any shape (NaN for an unknown shape id)."""
    kind = sp[0]
    if kind == 0.0:
        return plane_coordinates(sp, x, y, z)
    if kind == 1.0:
        return sphere_coordinates(sp, x, y, z)
    if kind == 2.0:
        return cylinder_coordinates(sp, x, y, z)
    return _NAN, _NAN


@jit
def _chart(sp, xc1, xc2):
    """Chart tuple of any shape (NaN for an unknown shape id)."""
    kind = sp[0]
    if kind == 0.0:
        return plane_chart(sp, xc1, xc2)
    if kind == 1.0:
        return sphere_chart(sp, xc1, xc2)
    if kind == 2.0:
        return cylinder_chart(sp, xc1, xc2)
    v = (_NAN, _NAN, _NAN)
    return v, v, v, v, v, v


@inline
def surface_depth_normal(sp: np.ndarray, r: np.ndarray, n_out: np.ndarray) -> float:
    """Contact depth and outward unit normal (:meth:`Surface.compute_depth_and_normal`).

    Args:
        sp: Surface parameter vector, shape (16,).
        r: Point in world frame, shape (3,) [m].
        n_out: Output, outward unit normal n_out at the nearest surface point, shape (3,) [-].

    Returns:
        The depth δ [m], > 0 inside the material.
    """
    depth, n_out[0], n_out[1], n_out[2] = _depth_normal(sp, r[0], r[1], r[2])
    return depth


@inline
def surface_coordinates(sp: np.ndarray, r: np.ndarray, xc_out: np.ndarray) -> None:
    """Surface coordinates of the surface point nearest ``r`` (:meth:`compute_coordinates`).

    Args:
        sp: Surface parameter vector, shape (16,).
        r: Point in world frame, shape (3,) [m].
        xc_out: Output, coordinates x_c, shape (2,) [m].
    """
    xc_out[0], xc_out[1] = _coordinates(sp, r[0], r[1], r[2])


@jit
def coordinates_array(sp: np.ndarray, r_points: np.ndarray, out: np.ndarray) -> None:
    """Surface coordinates of many points (e.g. a recorded tool trajectory).

    Args:
        sp: Surface parameter vector, shape (16,).
        r_points: Points in world frame, shape (N, 3) [m].
        out: Output, their coordinates, shape (N, 2) [m]; row i is those of ``r_points[i]``
            (as :func:`surface_coordinates`).
    """
    for i in range(r_points.shape[0]):
        out[i, 0], out[i, 1] = _coordinates(sp, r_points[i, 0], r_points[i, 1], r_points[i, 2])


@jit
def surface_chart(
    sp: np.ndarray,
    xc: np.ndarray,
    p_out: np.ndarray,
    n_out: np.ndarray,
    dp_out: np.ndarray,
    dn_out: np.ndarray,
) -> None:
    """Chart and its first derivatives (:meth:`Surface._evaluate_chart`).

    Args:
        sp: Surface parameter vector, shape (16,).
        xc: Surface coordinates, shape (2,) [m].
        p_out: Output, surface point p(x_c), shape (3,) [m].
        n_out: Output, outward unit normal, shape (3,) [-].
        dp_out: Output, Jacobian ∂p/∂x_c, shape (3, 2) [-].
        dn_out: Output, Jacobian ∂n_out/∂x_c, shape (3, 2) [1/m].
    """
    p, n, dp1, dp2, dn1, dn2 = _chart(sp, xc[0], xc[1])
    for i in range(3):
        p_out[i] = p[i]
        n_out[i] = n[i]
        dp_out[i, 0] = dp1[i]
        dp_out[i, 1] = dp2[i]
        dn_out[i, 0] = dn1[i]
        dn_out[i, 1] = dn2[i]


@jit
def surface_point(sp: np.ndarray, xc: np.ndarray, depth: float, p_out: np.ndarray) -> None:
    """Point of coordinates ``x_c`` and depth δ (:meth:`Surface.compute_point`).

    Args:
        sp: Surface parameter vector, shape (16,).
        xc: Surface coordinates, shape (2,) [m].
        depth: Depth δ [m] (> 0 inside the material).
        p_out: Output, ``p(x_c) - δ·n_out(x_c)`` in world frame, shape (3,) [m].
    """
    p, n, _, _, _, _ = _chart(sp, xc[0], xc[1])
    for i in range(3):
        p_out[i] = p[i] - depth * n[i]


@jit
def surface_frame(sp: np.ndarray, xc: np.ndarray, R_out: np.ndarray) -> None:
    """Contact frame at the surface point of ``x_c`` (:meth:`Surface.compute_frame`).

    The columns are ``t1 = ∂p/∂x_c1`` made orthogonal to ``n_out`` and normalised,
    ``t2 = n_out × t1`` and ``n_out``; for a plane, its constant ``(t1, t2, normal)``.

    Args:
        sp: Surface parameter vector, shape (16,).
        xc: Surface coordinates, shape (2,) [m].
        R_out: Output, rotation matrix with columns ``(t1, t2, n_out)``, shape (3, 3) [-].
    """
    if sp[0] == 0.0:
        for i in range(3):
            R_out[i, 0] = sp[7 + i]
            R_out[i, 1] = sp[10 + i]
            R_out[i, 2] = sp[4 + i]
        return
    _, n, dp1, _, _, _ = _chart(sp, xc[0], xc[1])
    c = dp1[0] * n[0] + dp1[1] * n[1] + dp1[2] * n[2]
    ax = dp1[0] - c * n[0]
    ay = dp1[1] - c * n[1]
    az = dp1[2] - c * n[2]
    norm = math.sqrt(ax * ax + ay * ay + az * az)
    ax = ax / norm
    ay = ay / norm
    az = az / norm
    R_out[0, 0] = ax
    R_out[1, 0] = ay
    R_out[2, 0] = az
    R_out[0, 1] = n[1] * az - n[2] * ay
    R_out[1, 1] = n[2] * ax - n[0] * az
    R_out[2, 1] = n[0] * ay - n[1] * ax
    R_out[0, 2] = n[0]
    R_out[1, 2] = n[1]
    R_out[2, 2] = n[2]


@jit
def surface_point_velocity(
    sp: np.ndarray,
    xc: np.ndarray,
    xc_dot: np.ndarray,
    depth: float,
    depth_dot: float,
    v_out: np.ndarray,
) -> None:
    """Time derivative of :func:`surface_point` (:meth:`Surface.compute_point_velocity`).

    Args:
        sp: Surface parameter vector, shape (16,).
        xc: Surface coordinates, shape (2,) [m].
        xc_dot: Their time derivative, shape (2,) [m/s].
        depth: Depth δ [m].
        depth_dot: Its time derivative [m/s].
        v_out: Output, ``(∂p/∂x_c - δ·∂n_out/∂x_c)·ẋ_c - δ̇·n_out``, shape (3,) [m/s].
    """
    _, n, dp1, dp2, dn1, dn2 = _chart(sp, xc[0], xc[1])
    a = xc_dot[0]
    b = xc_dot[1]
    for i in range(3):
        v_out[i] = (dp1[i] - depth * dn1[i]) * a + (dp2[i] - depth * dn2[i]) * b - depth_dot * n[i]

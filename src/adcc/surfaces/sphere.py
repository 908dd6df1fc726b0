"""Sphere surface (material inside the ball)."""

from __future__ import annotations

from typing import Any, ClassVar

from adcc.surfaces.kernels import SPHERE
from adcc.surfaces.surface import Surface, _as_point, _as_positive, _frozen_params

__all__ = ["Sphere"]


class Sphere(Surface):
    """Sphere of centre ``c`` and radius ``R``; the material fills the ball.

    Depth ``δ = R - ‖r - c‖`` [m]; outward normal ``n_out = (r - c)/‖r - c‖``.

    Coordinates: with ``d = (r - c)/‖r - c‖``, the longitude ``a = atan2(d_x, d_z)`` (angle
    about the world y axis from the +z pole towards +x) and the latitude
    ``b = atan2(d_y, sqrt(d_x² + d_z²))``, ``x_c = (R·a, R·b)`` [m]: arc lengths from the top
    point ``c + R·z``. Inverse: ``d = (cos b sin a, sin b, cos b cos a)``. At the top point the
    frame is ``t1 = x``, ``t2 = y``, ``n_out = z``; in the x–z plane (``b = 0``) the first
    coordinate is the arc length along the great circle.

    Singular set (documented, nothing is raised): the poles ``b = ±π/2`` (``d = ±y``), where
    ``a`` is undefined, ``∂p/∂x_c1 = 0`` and :meth:`compute_frame` is not defined; the seam
    ``a = ±π`` (bottom half-circle of the x–z plane), where ``x_c1`` jumps by ``2πR``; and the
    centre ``r = c``, where the normal is undefined (``+z`` and ``x_c = (0, 0)`` are returned).
    The chart maps back correctly only for ``δ < R``.

    Kernel parameters (:meth:`kernel_params`): ``[1, center(3), radius, 0 ...]``.

    Args:
        center: Centre ``c`` in world frame, shape (3,) [m].
        radius: Radius ``R`` > 0 [m].

    Raises:
        ConfigError: If ``center`` is not a finite 3-vector or ``radius`` is not > 0.
    """

    name: ClassVar[str] = "sphere"

    def __init__(self, center: Any, radius: float):
        self.center = _as_point(center, "surface.center")
        self.radius = _as_positive(radius, "surface.radius")
        self._sp = _frozen_params([SPHERE, *self.center.tolist(), self.radius])

    def params(self) -> dict[str, Any]:
        """Constructor parameters: ``{"center": [3 floats], "radius": float}``."""
        return {"center": self.center.tolist(), "radius": self.radius}

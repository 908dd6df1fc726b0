"""Sphere surface (material inside the ball)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from adcc.exceptions import ConfigError
from adcc.spec import Vector3
from adcc.surfaces.kernels import SPHERE
from adcc.surfaces.registry import SURFACES
from adcc.surfaces.surface import Surface, SurfaceSpec, _as_point, _as_positive, _frozen_params

__all__ = ["POLE_MARGIN", "Sphere"]

#: A path must keep |b| ≤ π/2 − POLE_MARGIN [rad] (latitude ≤ 78.5°): at latitude b the frame
#: turns about the normal at |ẋ_c1| tan b / R [rad/s] and ∂p/∂x_c1 has norm cos b, so at the
#: pole the tool's orientation is undefined (the planner's Jacobian loses rank there).
POLE_MARGIN = 0.2


class SphereSpec(SurfaceSpec):
    """``surface`` of shape ``sphere``."""

    #: Centre, world frame [m].
    center: Vector3
    #: R [m]; the material fills the ball.
    radius: float = Field(gt=0.0)


@SURFACES.register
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
    Spec = SphereSpec

    def __init__(self, center: Any, radius: float):
        self.center = _as_point(center, "surface.center")
        self.radius = _as_positive(radius, "surface.radius")
        self._sp = _frozen_params([SPHERE, *self.center.tolist(), self.radius])

    def chart_period(self) -> tuple[float, float]:
        """``(2πR, 0)``: the longitude's x_c1 wraps at the seam a = ±π."""
        return (2.0 * math.pi * self.radius, 0.0)

    def check_path(self, points: np.ndarray, field: str = "task.path") -> None:
        """Refuse a path within :data:`POLE_MARGIN` of a pole (b = ±π/2, x_c2 = ±πR/2).

        Raises:
            ConfigError: Naming ``field``, with the latitude reached and the bound.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        bound = self.radius * (0.5 * math.pi - POLE_MARGIN)
        k = int(np.argmax(np.abs(pts[:, 1])))
        if abs(pts[k, 1]) > bound:
            raise ConfigError(
                field, pts[k].tolist(),
                f"surface coordinates with |x_c2| <= {bound:.4g} m on this sphere (latitude "
                f"<= {math.degrees(0.5 * math.pi - POLE_MARGIN):.1f} deg): the path passes "
                f"{math.degrees(0.5 * math.pi - abs(pts[k, 1]) / self.radius):.1f} deg from a "
                "pole, where the chart's x_c1 and the tool frame are undefined",
                hint="turn the sphere's chart (move the path to low latitude) or use another "
                "surface",
            )  # fmt: skip

    def params(self) -> dict[str, Any]:
        """Constructor parameters: ``{"center": [3 floats], "radius": float}``."""
        return {"center": self.center.tolist(), "radius": self.radius}

"""Infinite plane surface."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from adcc.spec import Vector3
from adcc.surfaces.kernels import PLANE
from adcc.surfaces.registry import SURFACES
from adcc.surfaces.surface import Surface, SurfaceSpec, _as_direction, _as_point, _frozen_params

__all__ = ["Plane"]


class PlaneSpec(SurfaceSpec):
    """``surface`` of shape ``plane``."""

    #: A point of the plane, world frame [m]; the origin of its coordinates.
    point: Vector3
    #: Outward normal (out of the material) [-]; normalised.
    normal: Vector3


@SURFACES.register
class Plane(Surface):
    """Infinite plane through ``point`` with outward unit normal ``normal``.

    Depth: ``δ = (point - r)·n_out``, so ``δ > 0`` on the material side (opposite to the
    normal).

    Coordinate contract (public, relied upon by scenarios and planners):

    * ``t1`` is the world x axis projected onto the plane and normalised; if the world x axis
      is nearly normal to the plane (``|n_out·x| > 0.9``), the world y axis is projected
      instead.
    * ``t2 = n_out × t1``.
    * ``x_c = ((r - point)·t1, (r - point)·t2)`` [m], i.e. coordinates are measured from
      ``point``. For ``normal = z`` this gives ``t1 = x``, ``t2 = y`` and the coordinates of
      ``point + (a, b, -δ)`` are exactly ``(a, b)`` with depth ``δ``. For ``normal = x``,
      ``t1 = y`` and ``t2 = z``. For a normal in the x–z plane with ``|n_x| <= 0.9``, ``t1``
      lies in the x–z plane.

    The frame ``(t1, t2, n_out)`` is the same at every point.

    Kernel parameters (:meth:`kernel_params`):
    ``[0, point(3), normal(3), t1(3), t2(3), 0, 0, 0]``.

    Args:
        point: A point of the plane in world frame, shape (3,) [m]; origin of the coordinates.
        normal: Outward normal (pointing out of the material), shape (3,) [-]; normalised
            here, must be nonzero and finite.

    Raises:
        ConfigError: If ``point`` or ``normal`` is invalid.
    """

    name: ClassVar[str] = "plane"
    Spec = PlaneSpec

    def __init__(self, point: Any, normal: Any):
        self.point = _as_point(point, "surface.point")
        self.normal = _as_direction(normal, "surface.normal")
        n = self.normal
        ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) <= 0.9 else np.array([0.0, 1.0, 0.0])
        t1 = ref - float(ref @ n) * n
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        t1.setflags(write=False)
        t2.setflags(write=False)
        self.t1 = t1
        self.t2 = t2
        self._sp = _frozen_params(
            [PLANE, *self.point.tolist(), *n.tolist(), *t1.tolist(), *t2.tolist()]
        )

    def params(self) -> dict[str, Any]:
        """Constructor parameters: ``{"point": [3 floats], "normal": [3 floats]}``."""
        return {"point": self.point.tolist(), "normal": self.normal.tolist()}

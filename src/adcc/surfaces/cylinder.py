"""Infinite circular cylinder surface (material inside)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from adcc.spec import Vector3
from adcc.surfaces.kernels import CYLINDER
from adcc.surfaces.registry import SURFACES
from adcc.surfaces.surface import (
    Surface,
    SurfaceSpec,
    _as_direction,
    _as_point,
    _as_positive,
    _frozen_params,
)

__all__ = ["Cylinder"]


class CylinderSpec(SurfaceSpec):
    """``surface`` of shape ``cylinder``."""

    #: A point of the axis, world frame [m] (the origin of s).
    point: Vector3
    #: Axis direction [-]; normalised.
    axis: Vector3
    #: R [m]; the material is inside.
    radius: float = Field(gt=0.0)


@SURFACES.register
class Cylinder(Surface):
    """Infinite solid cylinder of radius ``R`` around the line ``point + s·axis``.

    Depth ``δ = R - ρ`` [m], with ``ρ`` the distance of ``r`` to the axis; the outward normal
    is radial: ``n_out = v/‖v‖`` with ``v = (r - point) - s·axis``.

    Coordinates: the reference direction ``e1`` is the world z axis projected orthogonally to
    the axis and normalised (the world x axis if ``|axis·z| > 0.9``), ``e2 = axis × e1``, and
    the angle is ``θ = atan2(v·e2, v·e1)``. Then ``x_c = (R·θ, s)`` [m] with
    ``s = (r - point)·axis`` the axial position. For a cylinder with axis along world y,
    ``e1 = z`` and ``e2 = x``: the first coordinate is the arc length in the x–z plane measured
    from the top line ``point + R·z`` towards +x (the same convention as :class:`Sphere`).
    The frame is ``t1 = ∂p/∂x_c1`` (tangential, around the axis), ``t2 = axis``.

    Singular set (documented, nothing is raised): the axis itself (``ρ = 0``), where the normal
    is undefined (``e1`` and ``θ = 0`` are returned), and the seam ``θ = ±π`` (the line
    ``point - R·e1``), where ``x_c1`` jumps by ``2πR``. The chart maps back correctly only for
    ``δ < R``.

    Kernel parameters (:meth:`kernel_params`):
    ``[2, point(3), axis(3), e1(3), e2(3), radius, 0, 0]``.

    Args:
        point: A point of the axis in world frame, shape (3,) [m]; origin of ``s``.
        axis: Axis direction, shape (3,) [-]; normalised here, must be nonzero and finite.
        radius: Radius ``R`` > 0 [m].

    Raises:
        ConfigError: If an argument is invalid.
    """

    name: ClassVar[str] = "cylinder"
    Spec = CylinderSpec

    def __init__(self, point: Any, axis: Any, radius: float):
        self.point = _as_point(point, "surface.point")
        self.axis = _as_direction(axis, "surface.axis")
        self.radius = _as_positive(radius, "surface.radius")
        u = self.axis
        ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) <= 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = ref - float(ref @ u) * u
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        e1.setflags(write=False)
        e2.setflags(write=False)
        self.e1 = e1
        self.e2 = e2
        self._sp = _frozen_params(
            [CYLINDER, *self.point.tolist(), *u.tolist(), *e1.tolist(), *e2.tolist(), self.radius]
        )

    def chart_period(self) -> tuple[float, float]:
        """``(2πR, 0)``: x_c1 = Rθ wraps at the seam θ = ±π."""
        return (2.0 * math.pi * self.radius, 0.0)

    def params(self) -> dict[str, Any]:
        """Constructor parameters: ``{"point": [3], "axis": [3], "radius": float}``."""
        return {"point": self.point.tolist(), "axis": self.axis.tolist(), "radius": self.radius}

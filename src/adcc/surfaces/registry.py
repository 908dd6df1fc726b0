"""Registry of surface shapes, used by scenario files (``surface.shape``)."""

from __future__ import annotations

from typing import Any

from adcc.registry import Registry
from adcc.surfaces.surface import Surface

__all__ = ["SURFACES", "make_surface"]

#: Surface shapes by the name of ``surface.shape``; each shape registers itself where it is
#: defined (``@SURFACES.register``), another package through ``adcc.surfaces``.
SURFACES: Registry[type[Surface]] = Registry("surface", "surface.shape", Surface,
                                             "adcc.surfaces")  # fmt: skip


def make_surface(shape: str, **params: Any) -> Surface:
    """Build a surface from its registry name and parameters, checked by the shape's spec.

    Args:
        shape: A name of :data:`SURFACES` ("plane", "sphere", "cylinder").
        **params: The shape's parameters, e.g. ``make_surface("sphere", center=[0, 0, 0],
            radius=0.3)``.

    Raises:
        ConfigError: An unknown shape, or a missing, unknown or invalid parameter.
    """
    from adcc.validation import validate

    cls = SURFACES.resolve(shape)
    spec = validate(SURFACES.spec(shape), {"shape": shape, "stiffness": 1.0, **params},
                    prefix=("surface",))  # fmt: skip
    return cls(**spec.shape_values())

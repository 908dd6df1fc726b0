"""Registry of surface shapes, used by scenario files (``surface.shape``)."""

from __future__ import annotations

import difflib
import inspect
from typing import Any

from adcc.exceptions import ConfigError
from adcc.surfaces.cylinder import Cylinder
from adcc.surfaces.plane import Plane
from adcc.surfaces.sphere import Sphere
from adcc.surfaces.surface import Surface

__all__ = ["SURFACES", "make_surface"]

SURFACES: dict[str, type[Surface]] = {"plane": Plane, "sphere": Sphere, "cylinder": Cylinder}


def make_surface(shape: str, *, also: tuple[str, ...] = (), **params: Any) -> Surface:
    """Build a surface from its registry name and constructor parameters.

    Args:
        shape: One of the keys of :data:`SURFACES` ("plane", "sphere", "cylinder").
        also: The other fields of the caller's surface section (named, with the shape's own
            parameters, in the error about an unknown parameter).
        **params: Keyword arguments of the shape's constructor, e.g.
            ``make_surface("sphere", center=[0, 0, 0], radius=0.3)``.

    Returns:
        The surface.

    Raises:
        ConfigError: If the shape is unknown, a parameter is missing or unexpected
            (``surface.<shape>``), or a parameter value is invalid.
    """
    try:
        cls = SURFACES[shape]
    except (KeyError, TypeError):
        raise ConfigError("surface.shape", shape, f"one of {sorted(SURFACES)}") from None
    sig = inspect.signature(cls)
    allowed = list(sig.parameters)
    for key, value in params.items():
        if key not in allowed:
            close = difflib.get_close_matches(key, [*allowed, *also], n=1)
            hint = f"shape {shape!r} takes {allowed}"
            if also:
                hint += f"; every surface has {list(also)}"
            if close:
                hint = f"did you mean {close[0]!r}? " + hint
            raise ConfigError(f"surface.{key}", value,
                              f"a parameter of shape {shape!r}" + (" or a field of every surface"
                                                                   if also else ""),
                              hint=hint)  # fmt: skip
    missing = [k for k, p in sig.parameters.items() if p.default is p.empty and k not in params]
    if missing:
        raise ConfigError(f"surface.{missing[0]}", None, f"a value for shape {shape!r}")
    return cls(**params)

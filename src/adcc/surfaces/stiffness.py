"""Stiffness along the surface k_f(x_c): a constant, or a soft (or hard) circular patch.

The law is the compiled kernel :func:`stiffness_at` over a stiffness parameter vector ``kp``
of shape (:data:`KP_SIZE`,) = (7,), float64:

``[kind, base, cx, cy, radius, k_patch, blend]``

* kind 0, constant: ``[0, k, 0, 0, 0, 0, 0]`` (:func:`constant_stiffness_params`), k_f = k.
* kind 1, patch (:class:`PatchStiffness`): base stiffness ``base`` [N/m] away from the disc of
  centre ``(cx, cy)`` [m] and radius ``radius`` [m] in surface coordinates, ``k_patch`` [N/m]
  inside it, and a C² transition over the ring of width ``blend`` [m] outside the disc.

An unknown kind gives NaN.
"""

from __future__ import annotations

import math

import numpy as np

from adcc._jit import inline
from adcc.exceptions import ConfigError

__all__ = ["KP_SIZE", "PatchStiffness", "constant_stiffness_params", "stiffness_at"]

#: Length of a stiffness parameter vector.
KP_SIZE = 7


@inline
def stiffness_at(kp, xc):
    """Contact stiffness k_f at surface coordinates ``x_c``.

    Args:
        kp: Stiffness parameter vector, shape (7,) (layout in the module docstring).
        xc: Surface coordinates, shape (2,) [m].

    Returns:
        k_f [N/m].
    """
    kind = kp[0]
    if kind == 0.0:
        return kp[1]
    if kind != 1.0:
        return math.nan
    d = math.hypot(xc[0] - kp[2], xc[1] - kp[3])
    s = (d - kp[4]) / kp[6]
    if s <= 0.0:
        return kp[5]
    if s >= 1.0:
        return kp[1]
    w = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)  # quintic smoothstep
    return kp[5] + (kp[1] - kp[5]) * w


def _frozen(values: list[float]) -> np.ndarray:
    kp = np.zeros(KP_SIZE)
    kp[: len(values)] = values
    kp.setflags(write=False)
    return kp


def _check_stiffness(value: object, field: str = "contact.stiffness") -> float:
    """Validate a stiffness: a finite number > 0 [N/m] (not a bool), returned as a float.

    Raises:
        ConfigError: Naming ``field`` if the value is not valid.
    """
    if isinstance(value, bool):
        raise ConfigError(field, value, "a finite number > 0 [N/m]")
    try:
        k = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(field, value, "a finite number > 0 [N/m]") from None
    if not (math.isfinite(k) and k > 0.0):
        raise ConfigError(field, value, "a finite number > 0 [N/m]")
    return k


def constant_stiffness_params(k: float) -> np.ndarray:
    """Stiffness parameter vector of a constant stiffness.

    Args:
        k: Stiffness k_f, a finite number > 0 [N/m].

    Returns:
        The read-only array ``[0, k, 0, 0, 0, 0, 0]``, shape (7,).

    Raises:
        ConfigError: If ``k`` is not a finite number > 0 (field ``contact.stiffness``).
    """
    return _frozen([0.0, _check_stiffness(k)])


class PatchStiffness:
    """k_f(x_c): ``base`` outside a disc of surface coordinates, ``stiffness`` inside.

    The transition is C² (quintic smoothstep) over a ring of width ``blend`` [m] just outside
    ``radius``, so the contact force stays smooth as the tool slides across the patch edge.
    The law is the kernel :func:`stiffness_at` (kind 1); instances are immutable.

    Args:
        base: Stiffness away from the patch [N/m].
        center: Patch centre in surface coordinates (2,) [m].
        radius: Radius of the fully-patched disc [m].
        stiffness: Stiffness inside the patch [N/m].
        blend: Width of the transition ring [m].
    """

    def __init__(self, base: float, center, radius: float, stiffness: float, blend: float = 0.01):
        c = np.array(center, dtype=float)
        if c.shape != (2,) or not np.isfinite(c).all():
            raise ConfigError("surface.stiffness_patch.center", center, "2 surface coordinates")
        if not (math.isfinite(base) and base > 0):
            raise ConfigError("surface.stiffness", base, "a number > 0 [N/m]")
        for name, val in (("radius", radius), ("stiffness", stiffness), ("blend", blend)):
            if not (math.isfinite(val) and val > 0):
                raise ConfigError(f"surface.stiffness_patch.{name}", val, "a number > 0")
        c.setflags(write=False)
        self.base = float(base)
        self.center = c
        self.radius = float(radius)
        self.stiffness = float(stiffness)
        self.blend = float(blend)
        self._kp = _frozen([1.0, self.base, c[0], c[1], self.radius, self.stiffness, self.blend])

    def kernel_params(self) -> np.ndarray:
        """Stiffness parameter vector (module docstring).

        Returns:
            The cached read-only array ``[1, base, cx, cy, radius, stiffness, blend]``,
            shape (7,).
        """
        return self._kp

    def __call__(self, x_c) -> float:
        """k_f [N/m] at surface coordinates x_c (2,) [m]."""
        xc = np.asarray(x_c, dtype=np.float64)
        if xc.shape != (2,):
            raise ValueError(f"expected surface coordinates of shape (2,), got shape {xc.shape}")
        return stiffness_at(self._kp, xc)

    def __repr__(self) -> str:
        return (
            f"PatchStiffness(base={self.base!r}, center={self.center.tolist()!r}, "
            f"radius={self.radius!r}, stiffness={self.stiffness!r}, blend={self.blend!r})"
        )

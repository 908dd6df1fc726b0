"""Unilateral linear-spring contact model, eq. (2.4) of the paper.

The environment is a :class:`~adcc.surfaces.Surface` φ(r) = δ with stiffness ``k_f``. The
force of the surface on the tool, in world frame, is

    f = k_f·δ·n_out   if δ > 0,        f = 0   otherwise,

with ``n_out`` the outward unit normal (the paper writes ``f_n = -k_f·δ·n`` with
``n = ∇φ/‖∇φ‖ = -n_out``). The force is continuous at ``δ = 0``.

The law is the compiled kernel :func:`contact_force` over the surface parameter vector
(:mod:`adcc.surfaces.kernels`) and the stiffness parameter vector
(:mod:`adcc.surfaces.stiffness`); :class:`ContactModel` calls it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from adcc._jit import inline
from adcc.exceptions import ConfigError
from adcc.surfaces.friction import ToolFrictionSpec
from adcc.surfaces.kernels import surface_coordinates, surface_depth_normal
from adcc.surfaces.native import NativeContact
from adcc.surfaces.stiffness import (
    PatchStiffness,
    SurfaceRegions,
    _check_stiffness,
    constant_stiffness_params,
    stiffness_at,
)
from adcc.surfaces.surface import Surface, _as_vector

__all__ = ["ContactModel", "ContactState", "contact_force"]

Stiffness = float | PatchStiffness | SurfaceRegions | Callable[[np.ndarray], float]

#: Stiffness parameters of k_f = 1: the kernel then gives δ·n_out, scaled in Python by a
#: stiffness callable that has no kernel.
_UNIT_STIFFNESS = constant_stiffness_params(1.0)


@inline
def contact_force(
    sp: np.ndarray, kp: np.ndarray, r: np.ndarray, f_out: np.ndarray, xc_out: np.ndarray
) -> float:
    """Contact force of the surface on the tool, eq. (2.4) (the law of :class:`ContactModel`).

    Args:
        sp: Surface parameter vector, shape (16,) (:meth:`Surface.kernel_params`).
        kp: Stiffness parameter vector, shape (33,) (:mod:`adcc.surfaces.stiffness`).
        r: Tool contact point in world frame, shape (3,) [m].
        f_out: Output, force in world frame, shape (3,) [N]: ``k_f(x_c)·δ·n_out`` if
            ``δ > 0``, zero otherwise (k_f = 0 where there is no surface: a gap).
        xc_out: Output, surface coordinates x_c of ``r``, shape (2,) [m].

    Returns:
        The depth δ [m] of ``r`` (> 0 when penetrating).
    """
    depth = surface_depth_normal(sp, r, f_out)  # n_out, scaled below
    surface_coordinates(sp, r, xc_out)
    if depth <= 0.0:
        f_out[0] = 0.0
        f_out[1] = 0.0
        f_out[2] = 0.0
        return depth
    scale = stiffness_at(kp, xc_out) * depth
    f_out[0] = scale * f_out[0]
    f_out[1] = scale * f_out[1]
    f_out[2] = scale * f_out[2]
    return depth


class ContactState(NamedTuple):
    """Immutable record of the contact at one point (arrays are read-only).

    Attributes:
        depth: Contact depth δ [m], > 0 when penetrating.
        normal: Outward unit normal n_out at the nearest surface point, shape (3,) [-].
        force: Force of the surface on the tool in world frame, shape (3,) [N].
        coordinates: Surface coordinates x_c of the nearest surface point, shape (2,) [m].
    """

    depth: float
    normal: np.ndarray
    force: np.ndarray
    coordinates: np.ndarray


class ContactModel:
    """Unilateral linear-spring contact, eq. (2.4).

    The force is the kernel :func:`contact_force` over :meth:`kernel_params`. A stiffness
    callable other than :class:`PatchStiffness` has no kernel: it is evaluated in Python at
    the coordinates the kernel returns (slow path, refused by :meth:`kernel_params`).

    Args:
        surface: The contact surface.
        stiffness: Contact stiffness k_f > 0 [N/m], a :class:`PatchStiffness`, a
            :class:`~adcc.surfaces.stiffness.SurfaceRegions` (gaps, a finite extent), or a
            function of the surface coordinates ``x_c`` (shape (2,) [m]) returning k_f > 0 [N/m].
        friction: Friction at the tool (:class:`~adcc.surfaces.friction.ToolFrictionSpec`,
            applied by the engines, which know the tool's velocity); None: frictionless.
        native: MuJoCo's own soft contact in place of (2.4) (``surface.contact: native``; only
            the MuJoCo engine has it); None: the law (2.4).

    Raises:
        ConfigError: If ``surface`` is not a :class:`Surface` or ``stiffness`` is neither a
            finite number > 0 nor a callable. A callable returning an invalid value raises
            ConfigError when evaluated.
    """

    def __init__(self, surface: Surface, stiffness: Stiffness,
                 friction: ToolFrictionSpec | None = None,
                 native: NativeContact | None = None):  # fmt: skip
        if not isinstance(surface, Surface):
            raise ConfigError("contact.surface", surface, "a Surface instance")
        self.surface = surface
        self.friction = friction if friction is not None else ToolFrictionSpec()
        self.native = native
        self.stiffness = stiffness
        self._sp = surface.kernel_params()
        self._k_fun: Callable[[np.ndarray], float] | None = None
        if isinstance(stiffness, PatchStiffness | SurfaceRegions):
            self._kp = stiffness.kernel_params()
        elif callable(stiffness):
            self._kp = _UNIT_STIFFNESS
            self._k_fun = stiffness
        else:
            self._kp = constant_stiffness_params(stiffness)

    def kernel_params(self) -> tuple[np.ndarray, np.ndarray]:
        """Parameters of :func:`contact_force` (the compiled loop's view of this model).

        Returns:
            ``(sp, kp)``: the surface parameter vector (16,) and the stiffness parameter
            vector (33,), both read-only.

        Raises:
            ConfigError: If the stiffness is a callable other than :class:`PatchStiffness`
                (field ``contact.stiffness``), which has no kernel.
        """
        if self._k_fun is not None:
            raise ConfigError("contact.stiffness", self.stiffness,
                              "a number > 0 [N/m] or a PatchStiffness (compiled path)")  # fmt: skip
        return self._sp, self._kp

    @property
    def mode(self) -> str:
        """``law`` ((2.4), adcc's) or ``native`` (MuJoCo's soft contact)."""
        return "law" if self.native is None else "native"

    @property
    def regions(self) -> SurfaceRegions | None:
        """The gaps and extent of the surface, or None if it is everywhere."""
        return self.stiffness if isinstance(self.stiffness, SurfaceRegions) else None

    def stiffness_at(self, r: np.ndarray) -> float:
        """Stiffness k_f [N/m] at the surface point nearest ``r``.

        Args:
            r: Point in world frame, shape (3,) [m].

        Returns:
            k_f [N/m] (the constant, or the stiffness evaluated at ``compute_coordinates(r)``).

        Raises:
            ConfigError: If the stiffness callable returns a value that is not finite and > 0.
        """
        xc = self.surface.compute_coordinates(r)
        if self._k_fun is not None:
            return _check_stiffness(self._k_fun(xc), "contact.stiffness(x_c)")
        return stiffness_at(self._kp, xc)

    def _force(self, r: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """``(force (3,) [N], depth [m], coordinates (2,) [m])`` at ``r`` (new arrays)."""
        f = np.empty(3)
        xc = np.empty(2)
        depth = contact_force(self._sp, self._kp, _as_vector(r, 3), f, xc)
        if self._k_fun is not None and depth > 0.0:
            f *= _check_stiffness(self._k_fun(xc), "contact.stiffness(x_c)")
        return f, depth, xc

    def compute_force(self, r: np.ndarray) -> tuple[np.ndarray, float]:
        """Contact force on the tool (simulation hot path).

        Args:
            r: Tool contact point in world frame, shape (3,) [m].

        Returns:
            ``(force, depth)``: a new array of shape (3,) [N], ``k_f·δ·n_out`` if ``δ > 0`` and
            zero otherwise, and the depth δ [m].
        """
        f, depth, _ = self._force(r)
        return f, depth

    def compute_contact_state(self, r: np.ndarray) -> ContactState:
        """Full contact record at ``r`` (for logging and controllers).

        Args:
            r: Tool contact point in world frame, shape (3,) [m].

        Returns:
            The :class:`ContactState` (depth, normal, force, coordinates) at ``r``.
        """
        force, depth, coords = self._force(r)
        normal = self.surface.compute_normal(r)
        for a in (normal, force, coords):
            a.setflags(write=False)
        return ContactState(depth=depth, normal=normal, force=force, coordinates=coords)

    def __repr__(self) -> str:
        return f"ContactModel({self.surface!r}, stiffness={self.stiffness!r})"

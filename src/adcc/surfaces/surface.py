"""Abstract base class of contact surfaces and shared argument validation.

A surface is a smooth implicit function φ(r) = δ (eq. 2.4 of the paper), where δ [m] is the
contact depth: positive when the point r is inside the material (penetration), zero on the
surface and negative outside.

Sign convention: :meth:`Surface.compute_normal` returns the OUTWARD unit normal ``n_out``
(pointing out of the material, towards the robot), i.e. ``n_out = -∇δ/‖∇δ‖``. The paper's
normal is ``n = ∇φ/‖∇φ‖ = -n_out``.

Besides the implicit description, every surface has a chart: surface coordinates
``x_c = (x_c1, x_c2)`` [m] identify a surface point ``p(x_c)``; together with a depth δ they
identify the point ``p(x_c) - δ·n_out(x_c)`` of space (:meth:`Surface.compute_point`).
:meth:`Surface.compute_coordinates` and :meth:`Surface.compute_depth` are the inverse map, so
the coordinates of a point are those of its nearest surface point and do not change when the
point moves along the normal. Charts of curved surfaces are valid only for ``δ`` below the
radius of curvature and away from their singular set (documented per shape).

The math of every shape is written once, as compiled kernels over a fixed-length parameter
vector (:mod:`adcc.surfaces.kernels`); the methods of :class:`Surface` call them.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from adcc.exceptions import ConfigError
from adcc.spec import Spec
from adcc.surfaces.friction import ToolFrictionSpec
from adcc.surfaces.kernels import (
    SP_SIZE,
    coordinates_array,
    surface_chart,
    surface_coordinates,
    surface_depth_normal,
    surface_frame,
    surface_point,
    surface_point_velocity,
)
from adcc.surfaces.native import NativeContactSpec
from adcc.surfaces.stiffness import PatchSpec, RegionSpec, SurfaceRegions

__all__ = ["Surface"]

_MIN_NORM = 1e-12


def _as_point(value: Any, field: str) -> np.ndarray:
    """Validate a finite 3-vector.

    Args:
        value: Array-like of shape (3,).
        field: Dotted field name used in the error.

    Returns:
        A new read-only float array of shape (3,).

    Raises:
        ConfigError: If the value is not a finite array of shape (3,).
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field, value, "a finite 3-vector") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(field, value, "a finite 3-vector")
    arr.setflags(write=False)
    return arr


def _as_direction(value: Any, field: str) -> np.ndarray:
    """Validate a nonzero finite 3-vector and normalise it.

    Args:
        value: Array-like of shape (3,).
        field: Dotted field name used in the error.

    Returns:
        A new read-only unit vector of shape (3,).

    Raises:
        ConfigError: If the value is not finite, not of shape (3,) or (numerically) zero.
    """
    arr = np.array(_as_point(value, field))
    norm = math.sqrt(float(arr @ arr))
    if norm <= _MIN_NORM:
        raise ConfigError(field, value, "a nonzero finite 3-vector")
    arr /= norm
    arr.setflags(write=False)
    return arr


def _as_positive(value: Any, field: str) -> float:
    """Validate a finite, strictly positive scalar.

    Args:
        value: A real number.
        field: Dotted field name used in the error.

    Returns:
        The value as a float.

    Raises:
        ConfigError: If the value is not a finite real number > 0.
    """
    if isinstance(value, bool):
        raise ConfigError(field, value, "a finite number > 0")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, value, "a finite number > 0") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ConfigError(field, value, "a finite number > 0")
    return x


def _as_vector(value: Any, size: int) -> np.ndarray:
    """Argument of a kernel call: a float64 array of shape (size,) (no copy if it is one).

    Raises:
        ValueError: If the value does not have shape (size,).
    """
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (size,):
        raise ValueError(f"expected an array of shape ({size},), got shape {arr.shape}")
    return arr


def _frozen_params(values: list[float]) -> np.ndarray:
    """A read-only float64 kernel parameter vector of length SP_SIZE, zero-padded."""
    sp = np.zeros(SP_SIZE)
    sp[: len(values)] = values
    sp.setflags(write=False)
    return sp


#: The shapes MuJoCo has a geom for (``surface.contact: native``).
NATIVE_SHAPES = ("plane", "sphere", "cylinder")


class SurfaceSpec(Spec):
    """``surface``: its shape and that shape's parameters [m], the stiffness k_f [N/m], and
    where it is softer or absent (surface coordinates [m]).

    ``stiffness_patch``: a disc of another stiffness; ``gaps: [{from, to[, axis]}]`` (at most
    4) and ``extent: {from, to[, axis]}``: no surface inside a gap or outside the extent
    (k_f = 0 there; :class:`~adcc.surfaces.stiffness.SurfaceRegions`). A shape's own spec adds
    its parameters; the scenario's ``surface`` is the union of the shapes' specs on ``shape``.
    """

    #: The registry name of the shape (``plane``, ``sphere``, ``cylinder`` or a plugin's); the
    #: surface union is discriminated on it.
    shape: str
    #: k_f of (2.4) [N/m], the contact stiffness (outside stiffness_patch).
    stiffness: float = Field(gt=0.0)
    #: A disc of surface coordinates of another stiffness; null: k_f is the same everywhere.
    stiffness_patch: PatchSpec | None = None
    #: Regions of surface coordinates (at most 4) with no surface (k_f = 0); null: none.
    gaps: list[RegionSpec] | None = None
    #: The region of surface coordinates outside which there is no surface (k_f = 0); null:
    #: unbounded.
    extent: RegionSpec | None = None
    #: Coulomb friction at the tool, {mu, smoothing_velocity [m/s]} (default: none, as (2.4)).
    friction: ToolFrictionSpec = ToolFrictionSpec()
    #: ``law``: the compliant law (2.4) at the tool point, evaluated by adcc on any engine;
    #: ``native``: MuJoCo's own soft contact (``simulation.engine: mujoco``; a plane, sphere or
    #: cylinder of one stiffness, without gaps, extent or patch; docs/engines.md).
    contact: Literal["law", "native"] = "law"
    #: MuJoCo's soft contact, {damping_ratio, impedance} (``contact: native`` only; null: its
    #: defaults).
    native: NativeContactSpec | None = None

    @model_validator(mode="after")
    def _checked(self):
        """The shape's and the regions' own checks (their constructors'), without a run."""
        self.build()
        if self.contact == "law" and self.native is not None:
            raise ConfigError("surface.native", self.native.model_dump(),
                              "absent with surface.contact: law",
                              hint="surface.native sets MuJoCo's own contact: add "
                              "surface.contact: native")  # fmt: skip
        if self.contact == "native":
            for key in ("stiffness_patch", "gaps", "extent"):
                value = getattr(self, key)
                if value is not None:
                    shown = [v.model_dump(by_alias=True) for v in value] if isinstance(
                        value, list) else value.model_dump(by_alias=True)  # fmt: skip
                    raise ConfigError(f"surface.{key}", shown, "absent with surface.contact: "
                                      "native", hint="MuJoCo's own contact has one stiffness "
                                      "over the whole shape: use surface.contact: law")  # fmt: skip
            if self.shape not in NATIVE_SHAPES:
                raise ConfigError("surface.shape", self.shape,
                                  f"one of {list(NATIVE_SHAPES)} with surface.contact: native",
                                  hint="MuJoCo has no geom for this shape: use "
                                  "surface.contact: law")  # fmt: skip
        if self.gaps is not None or self.extent is not None:
            SurfaceRegions(self.stiffness, self.region_values("gaps"),
                           self.region_values("extent"))  # fmt: skip
        return self

    def region_values(self, key: str) -> list[dict] | dict | None:
        """``gaps`` (a list) or ``extent`` as plain mappings with ``from`` (or None)."""
        value = getattr(self, key)
        if value is None:
            return None
        if isinstance(value, list):
            return [r.as_mapping() for r in value]
        return value.as_mapping()

    def shape_values(self) -> dict[str, Any]:
        """The shape's own parameters (its constructor's arguments)."""
        common = set(SurfaceSpec.model_fields)
        return {k: v for k, v in self.model_dump().items() if k not in common}

    def build(self) -> Surface:
        """The surface of this spec (its class in :data:`~adcc.surfaces.registry.SURFACES`)."""
        from adcc.surfaces.registry import SURFACES

        return SURFACES.resolve(self.shape)(**self.shape_values())


class Surface(ABC):
    """Abstract smooth contact surface φ(r) = δ with a 2-D coordinate chart.

    All the math lives in the compiled kernels of :mod:`adcc.surfaces.kernels`, dispatched on
    the shape id of the parameter vector :meth:`kernel_params`; the methods below call them.
    Subclasses validate their constructor arguments, store the parameter vector in
    ``self._sp`` (built with the layout documented in :mod:`adcc.surfaces.kernels`) and
    implement :meth:`params`. Surfaces are immutable: do not reassign their attributes.

    Attributes:
        name: Registry name of the shape ("plane", "sphere", "cylinder").
    """

    name: ClassVar[str] = ""
    #: The ``surface`` section of a scenario for this shape (its parameters).
    Spec: ClassVar[type[SurfaceSpec]] = SurfaceSpec
    _sp: np.ndarray

    def kernel_params(self) -> np.ndarray:
        """Parameter vector of the compiled kernels (layout in :mod:`adcc.surfaces.kernels`).

        Returns:
            The surface's cached read-only float64 array of shape (16,); entry 0 is the shape
            id (0 plane, 1 sphere, 2 cylinder).
        """
        return self._sp

    # ------------------------------------------------------------------ implicit side
    def compute_depth_and_normal(self, r: np.ndarray) -> tuple[float, np.ndarray]:
        """Depth and outward normal in one call (hot path of the contact model).

        Args:
            r: Point in world frame, shape (3,) [m].

        Returns:
            ``(depth, n_out)``: the depth δ [m] (> 0 inside the material) and the outward unit
            normal, shape (3,) [-]. The normal array may be shared and read-only: copy it
            before modifying it.
        """
        n = np.empty(3)
        return surface_depth_normal(self._sp, _as_vector(r, 3), n), n

    def compute_depth(self, r: np.ndarray) -> float:
        """Contact depth δ = φ(r).

        Args:
            r: Point in world frame, shape (3,) [m].

        Returns:
            δ [m], positive inside the material (penetration), negative outside.
        """
        return surface_depth_normal(self._sp, _as_vector(r, 3), np.empty(3))

    def compute_normal(self, r: np.ndarray) -> np.ndarray:
        """Outward unit normal at the surface point nearest ``r``.

        Args:
            r: Point in world frame, shape (3,) [m].

        Returns:
            n_out = -∇δ/‖∇δ‖, a new unit vector of shape (3,) [-].
        """
        n = np.empty(3)
        surface_depth_normal(self._sp, _as_vector(r, 3), n)
        return n

    def compute_coordinates(self, r: np.ndarray) -> np.ndarray:
        """Surface coordinates of the surface point nearest ``r``.

        Args:
            r: Point in world frame, shape (3,) [m].

        Returns:
            x_c, shape (2,) [m]. Invariant under motion of ``r`` along the normal.
        """
        xc = np.empty(2)
        surface_coordinates(self._sp, _as_vector(r, 3), xc)
        return xc

    def compute_coordinates_array(self, r: np.ndarray) -> np.ndarray:
        """Surface coordinates of many points: r (N, 3) [m] -> (N, 2) [m] (vectorized)."""
        r = np.ascontiguousarray(r, dtype=np.float64)
        if r.ndim != 2 or r.shape[1] != 3:
            raise ValueError(f"expected points of shape (N, 3), got shape {r.shape}")
        out = np.empty((r.shape[0], 2))
        coordinates_array(self._sp, r, out)
        return out

    # ------------------------------------------------------------------ chart side
    def _evaluate_chart(
        self, x_c: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Evaluate the chart and its first derivatives.

        Args:
            x_c: Surface coordinates, shape (2,) [m].

        Returns:
            ``(p, n_out, dp_dxc, dn_dxc)``: surface point (3,) [m], outward unit normal (3,)
            [-], Jacobian ∂p/∂x_c (3, 2) [-] and Jacobian ∂n_out/∂x_c (3, 2) [1/m].
        """
        p = np.empty(3)
        n = np.empty(3)
        dp = np.empty((3, 2))
        dn = np.empty((3, 2))
        surface_chart(self._sp, _as_vector(x_c, 2), p, n, dp, dn)
        return p, n, dp, dn

    def compute_point(self, x_c: np.ndarray, depth: float = 0.0) -> np.ndarray:
        """Inverse of (:meth:`compute_coordinates`, :meth:`compute_depth`).

        Args:
            x_c: Surface coordinates, shape (2,) [m].
            depth: Depth δ [m] of the requested point (> 0 inside the material).

        Returns:
            The point ``p(x_c) - depth·n_out(x_c)`` in world frame, shape (3,) [m].
        """
        p = np.empty(3)
        surface_point(self._sp, _as_vector(x_c, 2), float(depth), p)
        return p

    def compute_frame(self, x_c: np.ndarray) -> np.ndarray:
        """Orthonormal right-handed contact frame at the surface point of ``x_c``.

        Args:
            x_c: Surface coordinates, shape (2,) [m].

        Returns:
            Rotation matrix of shape (3, 3) [-] with columns ``(t1, t2, n_out)``, where
            ``t1 = ∂p/∂x_c1`` normalised and ``t2 = n_out × t1``.
        """
        R = np.empty((3, 3))
        surface_frame(self._sp, _as_vector(x_c, 2), R)
        return R

    def compute_point_velocity(
        self, x_c: np.ndarray, x_c_dot: np.ndarray, depth: float, depth_dot: float
    ) -> np.ndarray:
        """Time derivative of :meth:`compute_point` (chain rule).

        Args:
            x_c: Surface coordinates, shape (2,) [m].
            x_c_dot: Their time derivative, shape (2,) [m/s].
            depth: Depth δ [m].
            depth_dot: Its time derivative [m/s].

        Returns:
            ``(∂p/∂x_c - δ·∂n_out/∂x_c)·ẋ_c - δ̇·n_out``, shape (3,) [m/s].
        """
        v = np.empty(3)
        surface_point_velocity(
            self._sp, _as_vector(x_c, 2), _as_vector(x_c_dot, 2), float(depth),
            float(depth_dot), v,
        )  # fmt: skip
        return v

    # ------------------------------------------------------------------ chart extent
    def chart_period(self) -> tuple[float, float]:
        """Period of each surface coordinate [m] (0: not periodic).

        The angular coordinate of a curved surface is returned in (−P/2, P/2] by
        :meth:`compute_coordinates` while a path may go on past the seam; a difference of
        coordinates is taken modulo P (the metrics do: ``adcc.metrics``).
        """
        return (0.0, 0.0)

    def check_path(self, points: np.ndarray, field: str = "task.path") -> None:
        """Refuse a path through the singular set of the chart (nothing to refuse here).

        Args:
            points: Surface coordinates along the path (N, 2) [m].
            field: The field named by the error.

        Raises:
            ConfigError: If the path comes too close to where the chart is singular.
        """
        return  # a plane's (and a cylinder's) chart is regular everywhere the path can go

    # ------------------------------------------------------------------ records
    @abstractmethod
    def params(self) -> dict[str, Any]:
        """Constructor parameters as plain Python values (JSON/YAML serialisable).

        Returns:
            A dict such that ``type(self)(**self.params())`` rebuilds an equal surface.
        """

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params().items())
        return f"{type(self).__name__}({args})"

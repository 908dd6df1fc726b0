"""Stiffness along the surface k_f(x_c): a constant, or a soft (or hard) circular patch,
with optional regions where there is no surface (gaps, a finite extent).

The law is the compiled kernel :func:`stiffness_at` over a stiffness parameter vector ``kp``
of shape (:data:`KP_SIZE`,) = (33,), float64. Entries 0–6 are the stiffness law:

``[kind, base, cx, cy, radius, k_patch, blend]``

* kind 0, constant: ``[0, k, 0, 0, 0, 0, 0]`` (:func:`constant_stiffness_params`), k_f = k.
* kind 1, patch (:class:`PatchStiffness`): base stiffness ``base`` [N/m] away from the disc of
  centre ``(cx, cy)`` [m] and radius ``radius`` [m] in surface coordinates, ``k_patch`` [N/m]
  inside it, and a C² transition over the ring of width ``blend`` [m] outside the disc.

Entries 7– are where the surface exists (:class:`SurfaceRegions`; all zero: everywhere):

* 7:12 the extent ``[kind, lo1, hi1, lo2, hi2]``: kind 0 none (the surface is unbounded),
  1 ``lo1 ≤ x_c1 ≤ hi1``, 2 ``lo2 ≤ x_c2 ≤ hi2``, 3 both; outside it there is no surface;
* 12 the number G ≤ :data:`MAX_GAPS` of gaps, then G regions ``[kind, lo1, hi1, lo2, hi2]``
  (13 + 5g …) of the same kinds with strict inequalities (open: their edges are surface):
  inside one there is no surface.

Where there is no surface, k_f = 0: the contact force (2.4) is zero whatever the depth (the
tool passes through the plane of the surface into the hole; its far edge is a step it meets
at the depth it is at). Coordinates [m] are those of :mod:`adcc.surfaces.kernels` (the
cylinder's and the sphere's x_c1 in (−πR, πR]). An unknown kind gives NaN.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from pydantic import ConfigDict, Field

from adcc._jit import inline, jit
from adcc.exceptions import ConfigError
from adcc.spec import Spec

__all__ = [
    "KP_SIZE",
    "MAX_GAPS",
    "PatchSpec",
    "PatchStiffness",
    "RegionSpec",
    "SurfaceRegions",
    "constant_stiffness_params",
    "stiffness_at",
]

#: Number of gaps a stiffness parameter vector holds.
MAX_GAPS = 4
#: Offset of the extent region, of the gap count, of the first gap.
KP_EXTENT = 7
KP_N_GAPS = 12
KP_GAPS = 13
#: Length of a stiffness parameter vector.
KP_SIZE = KP_GAPS + 5 * MAX_GAPS


@inline
def _in_region(kp, o, xc, closed):
    """Whether x_c is inside the region ``kp[o : o + 5]`` (closed or open bounds)."""
    kind = kp[o]
    if closed:
        in1 = kp[o + 1] <= xc[0] <= kp[o + 2]
        in2 = kp[o + 3] <= xc[1] <= kp[o + 4]
    else:
        in1 = kp[o + 1] < xc[0] < kp[o + 2]
        in2 = kp[o + 3] < xc[1] < kp[o + 4]
    if kind == 1.0:
        return in1
    if kind == 2.0:
        return in2
    return in1 and in2


@inline
def surface_present(kp: np.ndarray, xc: np.ndarray) -> bool:
    """Whether there is surface at x_c (inside the extent and outside every gap).

    Args:
        kp: Stiffness parameter vector, shape (33,) (layout in the module docstring).
        xc: Surface coordinates, shape (2,) [m].
    """
    if kp[KP_EXTENT] != 0.0 and not _in_region(kp, KP_EXTENT, xc, True):
        return False
    for g in range(int(kp[KP_N_GAPS])):
        if _in_region(kp, KP_GAPS + 5 * g, xc, False):
            return False
    return True


@inline
def stiffness_at(kp: np.ndarray, xc: np.ndarray) -> float:
    """Contact stiffness k_f at surface coordinates ``x_c``.

    Args:
        kp: Stiffness parameter vector, shape (33,) (layout in the module docstring).
        xc: Surface coordinates, shape (2,) [m].

    Returns:
        k_f [N/m]; 0 where there is no surface (a gap, outside the extent).
    """
    if kp[KP_EXTENT] != 0.0 or kp[KP_N_GAPS] != 0.0:
        if not surface_present(kp, xc):
            return 0.0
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
        The read-only array ``[0, k, 0, …, 0]``, shape (33,).

    Raises:
        ConfigError: If ``k`` is not a finite number > 0 (field ``contact.stiffness``).
    """
    return _frozen([0.0, _check_stiffness(k)])


def _stiffness_of(kp: np.ndarray, x_c) -> float:
    """k_f [N/m] of the stiffness parameters ``kp`` at surface coordinates x_c (2,) [m]."""
    xc = np.asarray(x_c, dtype=np.float64)
    if xc.shape != (2,):
        raise ValueError(f"expected surface coordinates of shape (2,), got shape {xc.shape}")
    return stiffness_at(kp, xc)


class PatchSpec(Spec):
    """``surface.stiffness_patch``: a disc of surface coordinates of another stiffness
    (:class:`PatchStiffness`): ``center`` [m] (2; a planar arm's one), ``radius`` [m],
    ``stiffness`` [N/m] inside, ``blend`` [m] the width of its C² edge."""

    #: Centre of the disc in surface coordinates [m] (2; a planar arm's 1).
    center: list[float] = Field([0.0, 0.0], min_length=1, max_length=2)
    #: Radius [m] of the fully patched disc.
    radius: float = Field(gt=0.0)
    #: k_f inside the disc [N/m].
    stiffness: float = Field(gt=0.0)
    #: Width [m] of the ring outside the disc over which k_f goes over to the surface's (C², a
    #: quintic smoothstep).
    blend: float = Field(0.01, gt=0.0)


class RegionSpec(Spec):
    """A region of surface coordinates ``{from, to[, axis]}`` [m] (:class:`SurfaceRegions`):
    numbers give the band ``from < x_c[axis] < to`` (axis 1, the default, or 2), lists of two
    numbers the rectangle between two corners."""

    model_config = ConfigDict(populate_by_name=True)
    #: ``from`` [m]: a number, the band's lower edge on x_c[axis]; or 2 numbers, a corner of the
    #: rectangle.
    lower: float | list[float] = Field(alias="from")
    #: ``to`` [m]: the band's upper edge (> from), or the rectangle's opposite corner (each
    #: coordinate > from's).
    upper: float | list[float] = Field(alias="to")
    #: The coordinate of a band: 1 (x_c1) or 2 (x_c2); null: 1; not with corner lists.
    axis: int | None = None

    def as_mapping(self) -> dict:
        """``{from, to[, axis]}`` as the file writes it."""
        out: dict = {"from": self.lower, "to": self.upper}
        if self.axis is not None:
            out["axis"] = self.axis
        return out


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
            The cached read-only array ``[1, base, cx, cy, radius, stiffness, blend, 0, …]``,
            shape (33,).
        """
        return self._kp

    def __call__(self, x_c) -> float:
        """k_f [N/m] at surface coordinates x_c (2,) [m]."""
        return _stiffness_of(self._kp, x_c)

    def __repr__(self) -> str:
        return (
            f"PatchStiffness(base={self.base!r}, center={self.center.tolist()!r}, "
            f"radius={self.radius!r}, stiffness={self.stiffness!r}, blend={self.blend!r})"
        )


def _region(spec: object, field: str, closed: bool) -> list[float]:
    """``[kind, lo1, hi1, lo2, hi2]`` of a region ``{from, to[, axis]}`` (module docstring).

    ``from``/``to`` numbers [m]: a band ``from < x_c[axis] < to`` (``axis`` 1, the default, or
    2); lists of two numbers: the rectangle between the two corners.

    Raises:
        ConfigError: Naming ``field`` (or ``field.from`` …) if the region is not valid.
    """
    what = "a mapping {from, to[, axis]} of surface coordinates [m]"
    if not isinstance(spec, dict) or not {"from", "to"} <= set(spec) or not set(spec) <= {
        "from", "to", "axis"}:  # fmt: skip
        raise ConfigError(field, spec, what)
    lo, hi = spec["from"], spec["to"]

    def _num(v, name):
        if isinstance(v, bool):
            raise ConfigError(f"{field}.{name}", v, "a finite number [m] or a list of 2")
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise ConfigError(f"{field}.{name}", v, "a finite number [m] or a list of 2") from None
        if not math.isfinite(x):
            raise ConfigError(f"{field}.{name}", v, "a finite number [m] or a list of 2")
        return x

    if isinstance(lo, list | tuple) or isinstance(hi, list | tuple):
        if "axis" in spec:
            raise ConfigError(f"{field}.axis", spec["axis"], "no axis with corner lists")
        if not (isinstance(lo, list | tuple) and isinstance(hi, list | tuple)) or not (
            len(lo) == len(hi) == 2
        ):
            raise ConfigError(field, spec, "from and to both numbers or both lists of 2 [m]")
        a = [_num(v, "from") for v in lo]
        b = [_num(v, "to") for v in hi]
        if not (a[0] < b[0] and a[1] < b[1]):
            raise ConfigError(f"{field}.to", hi, f"each coordinate > from {a} [m]")
        return [3.0, a[0], b[0], a[1], b[1]]
    a, b = _num(lo, "from"), _num(hi, "to")
    if not a < b:
        raise ConfigError(f"{field}.to", hi, f"a coordinate > from = {a:g} [m]")
    axis = spec.get("axis", 1)
    if isinstance(axis, bool) or axis not in (1, 2):
        raise ConfigError(f"{field}.axis", axis, "1 (x_c1) or 2 (x_c2)")
    return [1.0, a, b, 0.0, 0.0] if axis == 1 else [2.0, 0.0, 0.0, a, b]


class SurfaceRegions:
    """A stiffness law with holes: k_f(x_c) of ``stiffness``, and 0 where there is no surface.

    The surface is absent outside ``extent`` (if given) and inside each gap (open regions: a
    gap's edges are surface). Both are in surface coordinates; the law is the kernel
    :func:`stiffness_at` (entries 7– of its parameter vector). Instances are immutable.

    Args:
        stiffness: k_f [N/m] (a number > 0) or a :class:`PatchStiffness`.
        gaps: Regions ``{from, to[, axis]}``: numbers [m] give the band
            ``from < x_c[axis] < to`` (axis 1 or 2, default 1), lists of 2 numbers the
            rectangle between two corners. At most :data:`MAX_GAPS`.
        extent: One region of the same form (closed) outside which there is no surface, or None.

    Raises:
        ConfigError: Naming ``surface.gaps.<i>…`` or ``surface.extent…`` for a bad region.
    """

    def __init__(self, stiffness: float | PatchStiffness, gaps=(), extent=None):
        if isinstance(stiffness, PatchStiffness):
            base = stiffness.kernel_params()
        else:
            base = constant_stiffness_params(stiffness)
        if gaps is None:
            gaps = ()
        if not isinstance(gaps, list | tuple):
            raise ConfigError("surface.gaps", gaps, "a list of {from, to[, axis]}")
        if len(gaps) > MAX_GAPS:
            raise ConfigError("surface.gaps", gaps, f"at most {MAX_GAPS} gaps")
        kp = np.array(base, dtype=float)
        self.gaps = tuple(_region(g, f"surface.gaps.{i}", False) for i, g in enumerate(gaps))
        self.extent = None if extent is None else _region(extent, "surface.extent", True)
        if self.extent is not None:
            kp[KP_EXTENT : KP_EXTENT + 5] = self.extent
        kp[KP_N_GAPS] = len(self.gaps)
        for g, region in enumerate(self.gaps):
            kp[KP_GAPS + 5 * g : KP_GAPS + 5 * g + 5] = region
        kp.setflags(write=False)
        self.stiffness = stiffness
        self._kp = kp

    def kernel_params(self) -> np.ndarray:
        """Stiffness parameter vector (module docstring), read-only, shape (33,)."""
        return self._kp

    def is_present(self, x_c: ArrayLike) -> bool:
        """Whether there is surface at x_c (2,) [m]."""
        return bool(surface_present(self._kp, np.asarray(x_c, dtype=np.float64)))

    def present_array(self, x_c: np.ndarray) -> np.ndarray:
        """Whether there is surface at each row of x_c (N, 2) [m]: bool (N,)."""
        x = np.ascontiguousarray(x_c, dtype=np.float64).reshape(-1, 2)
        out = np.empty(x.shape[0], dtype=np.bool_)
        _present_rows(self._kp, x, out)  # the compiled law at every row
        return out

    def __call__(self, x_c) -> float:
        """k_f [N/m] at surface coordinates x_c (2,) [m] (0 where there is no surface)."""
        return _stiffness_of(self._kp, x_c)

    def __repr__(self) -> str:
        return (
            f"SurfaceRegions({self.stiffness!r}, gaps={[list(g) for g in self.gaps]!r}, "
            f"extent={self.extent!r})"
        )


@jit
def _in_region_rows(region, x, closed, out):
    """out[k] = :func:`_in_region` of row k of x (N, 2) in ``region`` (5,)."""
    for k in range(x.shape[0]):
        out[k] = _in_region(region, 0, x[k], closed)


@jit
def _present_rows(kp, x, out):
    """out[k] = :func:`surface_present` at row k of x (N, 2)."""
    for k in range(x.shape[0]):
        out[k] = surface_present(kp, x[k])


def _region_mask(region: list[float], x: np.ndarray, closed: bool) -> np.ndarray:
    """Rows of x (N, 2) [m] inside ``region`` = [kind, lo1, hi1, lo2, hi2]: bool (N,) (the
    compiled law :func:`_in_region` at every row: one copy of it)."""
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 2)
    out = np.empty(x.shape[0], dtype=np.bool_)
    _in_region_rows(np.asarray(region, dtype=np.float64), x, bool(closed), out)
    return out


def without_regions(kp: np.ndarray) -> np.ndarray:
    """The stiffness law of ``kp`` on the whole surface (gaps and extent dropped).

    What a known-stiffness plan uses: it plans the depth f_nd / k_f of the surface as if it
    went on through its gaps (the reference stays the same; only the plant has holes).

    Args:
        kp: Stiffness parameter vector, shape (33,).

    Returns:
        A new read-only vector, entries 7– zero.
    """
    out = np.array(kp, dtype=float)
    out[KP_EXTENT:] = 0.0
    out.setflags(write=False)
    return out

"""Wanted paths x_cd(t) in surface coordinates [m].

A path lives in the coordinates of the contact surface: 1 coordinate for a planar arm
(position along the surface curve), 2 for a spatial arm (surface parameters). Assumption A3
of the paper asks the path to be bounded and at least C² in time; every path here is
(holds, quintic-smoothstep lines, circles, sines).

All evaluations are vectorised: :meth:`Path.compute_array` maps an array of ``n`` times to an
``(n, dim)`` array of points.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from adcc.exceptions import ConfigError
from adcc.registry import Registry
from adcc.spec import Spec
from adcc.tasks.force_profile import _as_float, _as_float_array, _as_positive, _smoothstep

__all__ = [
    "PATHS",
    "CirclePath",
    "HoldPath",
    "LinePath",
    "Path",
    "PathSpec",
    "SinePath",
]

_FIELD = "task.path"


def _as_point(name: str, value: object, dim: int | None = None) -> np.ndarray:
    """Return ``value`` as a point of 1 or 2 finite coordinates [m].

    Args:
        name: Parameter name, used in the field ``task.path.<name>``.
        value: Sequence of coordinates.
        dim: Required length (that of a point given before), or None for 1 or 2.

    Raises:
        ConfigError: ``value`` is not a finite sequence of the right length.
    """
    field = f"{_FIELD}.{name}"
    arr = _as_float_array(field, value)
    if arr.size not in (1, 2):
        raise ConfigError(
            field,
            value,
            "1 coordinate (planar arm) or 2 coordinates (spatial arm) [m]",
            hint="give a list, e.g. [0.1] or [0.1, 0.2]",
        )
    if dim is not None and arr.size != dim:
        raise ConfigError(
            field, value, f"{dim} coordinate(s) [m], like the other points of the path"
        )
    return arr


class PathSpec(Spec):
    """``task.path``: a profile name and that path's parameters [m], [s] in surface
    coordinates; the scenario's ``task.path`` is the union of the registered paths' specs on
    ``profile``. A path that travels over the task takes ``task.duration`` as its own (it has
    no duration field); the task's spec builds it with that duration to check it."""

    #: The registry name of the path x_cd(t) (``hold``, ``line``, ``circle``, ``sine`` or a
    #: plugin's).
    profile: str

    def build(self, duration: float) -> Path:
        """The path of this spec for a task of ``duration`` [s]."""
        cls = PATHS.resolve(self.profile)
        params = self.arguments()
        if "duration" in inspect.signature(cls).parameters:
            params["duration"] = duration
        return cls(**params)


class Path(ABC):
    """Base class of a wanted path x_cd(t) in surface coordinates [m].

    Subclasses set the dimension through ``super().__init__(dim)`` and implement the
    vectorised :meth:`_positions`, :meth:`_velocities` and :meth:`_accelerations`, which map
    times of shape ``S`` to points of shape ``S + (dim,)``.

    Args:
        dim: Number of surface coordinates, 1 (planar arm) or 2 (spatial arm).
    """

    name: ClassVar[str] = ""
    Spec: ClassVar[type[PathSpec]] = PathSpec

    def __init__(self, dim: int):
        self._dim = int(dim)

    @property
    def dim(self) -> int:
        """Number of surface coordinates (1 for a planar arm, 2 for a spatial arm)."""
        return self._dim

    @abstractmethod
    def _positions(self, t: np.ndarray) -> np.ndarray:
        """x_cd at the times ``t`` [s] (float array, shape S) -> shape S + (dim,) [m]."""

    @abstractmethod
    def _velocities(self, t: np.ndarray) -> np.ndarray:
        """dx_cd/dt at the times ``t`` [s] -> shape S + (dim,) [m/s]."""

    @abstractmethod
    def _accelerations(self, t: np.ndarray) -> np.ndarray:
        """d²x_cd/dt² at the times ``t`` [s] -> shape S + (dim,) [m/s²]."""

    def compute(self, t: float) -> np.ndarray:
        """Wanted point at one time.

        Args:
            t: Time [s].

        Returns:
            x_cd(t), shape ``(dim,)`` [m].
        """
        return np.asarray(self._positions(np.asarray(t, dtype=float)), dtype=float)

    def compute_velocity(self, t: float) -> np.ndarray:
        """Analytic velocity of the wanted point at one time.

        Args:
            t: Time [s].

        Returns:
            dx_cd/dt (t), shape ``(dim,)`` [m/s].
        """
        return np.asarray(self._velocities(np.asarray(t, dtype=float)), dtype=float)

    def compute_acceleration(self, t: float) -> np.ndarray:
        """Analytic acceleration of the wanted point at one time.

        Args:
            t: Time [s].

        Returns:
            d²x_cd/dt² (t), shape ``(dim,)`` [m/s²].
        """
        return np.asarray(self._accelerations(np.asarray(t, dtype=float)), dtype=float)

    def compute_array(self, t_array: np.ndarray) -> np.ndarray:
        """Wanted points at many times (vectorised).

        Args:
            t_array: Times [s], shape ``(n,)``.

        Returns:
            x_cd at each time, shape ``(n, dim)`` [m].
        """
        return np.asarray(self._positions(np.asarray(t_array, dtype=float)), dtype=float)

    def compute_velocity_array(self, t_array: np.ndarray) -> np.ndarray:
        """Analytic velocities at many times (vectorised).

        Args:
            t_array: Times [s], shape ``(n,)``.

        Returns:
            dx_cd/dt at each time, shape ``(n, dim)`` [m/s].
        """
        return np.asarray(self._velocities(np.asarray(t_array, dtype=float)), dtype=float)


#: Paths by the name of ``task.path.profile``; each registers itself where it is defined
#: (``@PATHS.register``), another package through ``adcc.paths``.
PATHS: Registry[type[Path]] = Registry("path", "task.path.profile", Path, "adcc.paths")


class HoldPathSpec(PathSpec):
    """``task.path`` of profile ``hold``."""

    #: The point held [m] (1 or 2 surface coordinates).
    at: list[float]


@PATHS.register
class HoldPath(Path):
    """Hold one point: x_cd(t) = at.

    Args:
        at: Point in surface coordinates [m], 1 or 2 finite numbers.

    Raises:
        ConfigError: ``task.path.at`` is invalid.
    """

    name = "hold"
    Spec = HoldPathSpec

    def __init__(self, at: Sequence[float]):
        self.at = _as_point("at", at)
        super().__init__(self.at.size)

    def _positions(self, t: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.at, (*t.shape, self.dim)).copy()

    def _velocities(self, t: np.ndarray) -> np.ndarray:
        return np.zeros((*t.shape, self.dim))

    def _accelerations(self, t: np.ndarray) -> np.ndarray:
        return np.zeros((*t.shape, self.dim))

    def __repr__(self) -> str:
        return f"HoldPath(at={self.at.tolist()!r})"


class LinePathSpec(PathSpec):
    """``task.path`` of profile ``line``."""

    #: First point [m] (1 or 2 surface coordinates).
    start: list[float]
    #: Last point [m], reached at the end of the task.
    end: list[float]


@PATHS.register
class LinePath(Path):
    """Straight line from ``start`` to ``end``, travelled once, then hold ``end``.

    x_cd(t) = start + (end − start)·s(t/duration) with the quintic smoothstep
    s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ clipped to [0, 1]: velocity and acceleration are zero at
    t = 0 and t = duration (smooth start and stop). Before t = 0 it holds ``start``.

    Args:
        start: First point [m], 1 or 2 finite numbers.
        end: Last point [m], same length as ``start``.
        duration: Travel time [s], > 0 (normally the task's duration).

    Raises:
        ConfigError: A field (``task.path.start``, ``.end``, ``.duration``) is invalid.
    """

    name = "line"
    Spec = LinePathSpec

    def __init__(self, start: Sequence[float], end: Sequence[float], duration: float):
        self.start = _as_point("start", start)
        self.end = _as_point("end", end, self.start.size)
        self.duration = _as_positive(f"{_FIELD}.duration", duration, "s")
        super().__init__(self.start.size)
        self._delta = self.end - self.start

    def _positions(self, t: np.ndarray) -> np.ndarray:
        s, _, _ = _smoothstep(t / self.duration)
        s = s[..., None]
        return (1.0 - s) * self.start + s * self.end  # exact at both ends

    def _velocities(self, t: np.ndarray) -> np.ndarray:
        _, ds, _ = _smoothstep(t / self.duration)
        return (ds[..., None] / self.duration) * self._delta

    def _accelerations(self, t: np.ndarray) -> np.ndarray:
        _, _, dds = _smoothstep(t / self.duration)
        return (dds[..., None] / self.duration**2) * self._delta

    def __repr__(self) -> str:
        return (
            f"LinePath(start={self.start.tolist()!r}, end={self.end.tolist()!r}, "
            f"duration={self.duration!r})"
        )


class CirclePathSpec(PathSpec):
    """``task.path`` of profile ``circle``."""

    #: Centre [m] (2 surface coordinates).
    center: list[float]
    #: Radius [m].
    radius: float
    #: Time of one turn [s].
    period: float


@PATHS.register
class CirclePath(Path):
    """Circle x_cd(t) = center + radius·(cos 2πt/T, sin 2πt/T), T = period (2-D only).

    The path starts at ``center + (radius, 0)`` at t = 0 and turns counter-clockwise in
    surface coordinates.

    Args:
        center: Centre [m], exactly 2 finite numbers (a circle needs a spatial arm).
        radius: Radius [m], > 0.
        period: Time of one turn [s], > 0.

    Raises:
        ConfigError: A field (``task.path.center``, ``.radius``, ``.period``) is invalid.
    """

    name = "circle"
    Spec = CirclePathSpec

    def __init__(self, center: Sequence[float], radius: float, period: float):
        self.center = _as_point("center", center)
        if self.center.size != 2:
            raise ConfigError(
                f"{_FIELD}.center",
                center,
                "2 coordinates [m]",
                hint="a circle needs 2 surface coordinates (spatial arm)",
            )
        self.radius = _as_positive(f"{_FIELD}.radius", radius, "m")
        self.period = _as_positive(f"{_FIELD}.period", period, "s")
        super().__init__(2)
        self._omega = 2.0 * math.pi / self.period

    def _positions(self, t: np.ndarray) -> np.ndarray:
        phase = self._omega * t
        return self.center + self.radius * np.stack((np.cos(phase), np.sin(phase)), axis=-1)

    def _velocities(self, t: np.ndarray) -> np.ndarray:
        phase = self._omega * t
        return (self.radius * self._omega) * np.stack((-np.sin(phase), np.cos(phase)), axis=-1)

    def _accelerations(self, t: np.ndarray) -> np.ndarray:
        phase = self._omega * t
        return -(self.radius * self._omega**2) * np.stack((np.cos(phase), np.sin(phase)), axis=-1)

    def __repr__(self) -> str:
        return (
            f"CirclePath(center={self.center.tolist()!r}, radius={self.radius!r}, "
            f"period={self.period!r})"
        )


class SinePathSpec(PathSpec):
    """``task.path`` of profile ``sine``."""

    #: First point of the line [m].
    start: list[float]
    #: Last point of the line [m].
    end: list[float]
    #: Amplitude across the line [m].
    amplitude: float
    #: Period [s].
    period: float


@PATHS.register
class SinePath(Path):
    """Line from ``start`` to ``end`` with a sine oscillation across it.

    x_cd(t) = line(t) + amplitude·sin(2πt/period)·n, where line(t) is :class:`LinePath`
    (quintic time scaling over ``duration``, then hold ``end``) and n is a unit vector:

    * dim 2: the line direction (end − start)/|end − start| rotated by +90°, i.e.
      n = (−d_y, d_x); if ``start == end``, n = (0, 1) (the second axis);
    * dim 1: n = (1,), the oscillation is along the single axis.

    The oscillation does not stop at ``duration``; it continues around ``end``.

    Args:
        start: First point of the line [m], 1 or 2 finite numbers.
        end: Last point of the line [m], same length as ``start``.
        amplitude: Oscillation amplitude [m], finite (a negative value flips the phase).
        period: Oscillation period [s], > 0.
        duration: Travel time of the line [s], > 0 (normally the task's duration).

    Raises:
        ConfigError: A field (``task.path.start``, ``.end``, ``.amplitude``, ``.period``,
            ``.duration``) is invalid.
    """

    name = "sine"
    Spec = SinePathSpec

    def __init__(
        self,
        start: Sequence[float],
        end: Sequence[float],
        amplitude: float,
        period: float,
        duration: float,
    ):
        self._line = LinePath(start, end, duration)
        self.amplitude = _as_float(f"{_FIELD}.amplitude", amplitude)
        self.period = _as_positive(f"{_FIELD}.period", period, "s")
        super().__init__(self._line.dim)
        self._omega = 2.0 * math.pi / self.period
        if self.dim == 1:
            self.normal = np.array([1.0])
        else:
            d = self._line.end - self._line.start
            length = math.hypot(float(d[0]), float(d[1]))
            if length > 0.0:
                self.normal = np.array([-d[1], d[0]]) / length
            else:
                self.normal = np.array([0.0, 1.0])

    @property
    def start(self) -> np.ndarray:
        """First point of the line [m]."""
        return self._line.start

    @property
    def end(self) -> np.ndarray:
        """Last point of the line [m]."""
        return self._line.end

    @property
    def duration(self) -> float:
        """Travel time of the line [s]."""
        return self._line.duration

    def _positions(self, t: np.ndarray) -> np.ndarray:
        wave = self.amplitude * np.sin(self._omega * t)
        return self._line._positions(t) + wave[..., None] * self.normal

    def _velocities(self, t: np.ndarray) -> np.ndarray:
        wave = self.amplitude * self._omega * np.cos(self._omega * t)
        return self._line._velocities(t) + wave[..., None] * self.normal

    def _accelerations(self, t: np.ndarray) -> np.ndarray:
        wave = -self.amplitude * self._omega**2 * np.sin(self._omega * t)
        return self._line._accelerations(t) + wave[..., None] * self.normal

    def __repr__(self) -> str:
        return (
            f"SinePath(start={self.start.tolist()!r}, end={self.end.tolist()!r}, "
            f"amplitude={self.amplitude!r}, period={self.period!r}, "
            f"duration={self.duration!r})"
        )

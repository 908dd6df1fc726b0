"""Wanted normal force profiles f_nd(t) [N].

Assumption A3 of the paper asks the wanted normal force to be bounded and at least C² in
time. Every profile here satisfies it: constant, sine and quintic-smoothstep transitions
(ramp, steps). Every profile is non-negative wherever it is defined: the tool pushes on the
surface, or (at 0) just touches it, so a task may start from zero force and pass through it;
the constructors raise :class:`~adcc.exceptions.ConfigError` for a negative (pulling) force.

All evaluations are vectorised: :meth:`ForceProfile.compute_array` accepts an array of times
of any shape and returns an array of the same shape.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from pydantic import model_validator

from adcc.exceptions import ConfigError
from adcc.registry import Registry
from adcc.spec import Spec

__all__ = [
    "FORCE_PROFILES",
    "ConstantForce",
    "ForceProfile",
    "ForceProfileSpec",
    "RampForce",
    "SineForce",
    "StepsForce",
]

_FIELD = "task.force"


# --------------------------------------------------------------------------------------
# Shared helpers (also used by adcc.tasks.path)
# --------------------------------------------------------------------------------------
def _smoothstep(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic smoothstep s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its first two derivatives.

    τ is clipped to [0, 1] first, so that s = 0 before and s = 1 after the transition and
    both derivatives are exactly zero outside (and at the ends of) the transition.

    Args:
        tau: Normalised time [-], any shape.

    Returns:
        ``(s, ds/dτ, d²s/dτ²)``, each of the shape of ``tau``.
    """
    x = np.clip(tau, 0.0, 1.0)
    s = x**3 * (10.0 + x * (-15.0 + 6.0 * x))
    ds = 30.0 * x**2 * (1.0 - x) ** 2
    dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)
    return s, ds, dds


def _as_float(field: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise ConfigError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(field, value, "a finite real number")
    out = float(value)
    if not math.isfinite(out):
        raise ConfigError(field, value, "a finite real number")
    return out


def _as_positive(field: str, value: object, unit: str) -> float:
    """Return ``value`` as a finite float > 0, or raise ConfigError naming ``field``."""
    out = _as_float(field, value)
    if out <= 0.0:
        raise ConfigError(field, value, f"a finite number > 0 [{unit}]")
    return out


def _as_force(field: str, value: object) -> float:
    """Return ``value`` as a pushing force (finite, >= 0 [N]) or raise ConfigError."""
    out = _as_float(field, value)
    if out < 0.0:
        raise ConfigError(
            field, value, "a finite force >= 0 [N]",
            hint="the tool pushes on the surface; it cannot pull",
        )  # fmt: skip
    return out


def _as_float_array(field: str, value: object) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array, or raise ConfigError naming ``field``."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise ConfigError(field, value, "a sequence of finite numbers")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field, value, "a sequence of finite numbers") from None
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ConfigError(field, value, "a flat sequence of finite numbers")
    return arr


# --------------------------------------------------------------------------------------
# Profiles
# --------------------------------------------------------------------------------------
class ForceProfileSpec(Spec):
    """``task.force``: a profile name and that profile's parameters [N], [s]; the scenario's
    ``task.force`` is the union of the registered profiles' specs on ``profile``."""

    #: The registry name of the wanted force f_nd(t) of (3.1) (``constant``, ``ramp``, ``sine``,
    #: ``steps`` or a plugin's).
    profile: str

    @model_validator(mode="after")
    def _checked(self):
        """The profile's own checks (its constructor's), without a run."""
        self.build()
        return self

    def build(self) -> ForceProfile:
        """The profile of this spec."""
        return FORCE_PROFILES.resolve(self.profile)(**self.arguments())


class ForceProfile(ABC):
    """Base class of a wanted normal force magnitude f_nd(t) [N].

    Subclasses implement the vectorised :meth:`_values`, :meth:`_derivatives` and
    :meth:`_second_derivatives`; the public ``compute_*`` methods wrap them, and declare their
    parameters in :attr:`Spec`.
    """

    name: ClassVar[str] = ""
    Spec: ClassVar[type[ForceProfileSpec]] = ForceProfileSpec

    @abstractmethod
    def _values(self, t: np.ndarray) -> np.ndarray:
        """f_nd at the times ``t`` [s] (float array, any shape) [N]."""

    @abstractmethod
    def _derivatives(self, t: np.ndarray) -> np.ndarray:
        """df_nd/dt at the times ``t`` [s] [N/s]."""

    @abstractmethod
    def _second_derivatives(self, t: np.ndarray) -> np.ndarray:
        """d²f_nd/dt² at the times ``t`` [s] [N/s²]."""

    def compute(self, t: float) -> float:
        """Wanted normal force at one time.

        Args:
            t: Time [s].

        Returns:
            f_nd(t) [N], >= 0.
        """
        return float(self._values(np.asarray(t, dtype=float)))

    def compute_derivative(self, t: float) -> float:
        """Analytic time derivative of the wanted normal force.

        Args:
            t: Time [s].

        Returns:
            df_nd/dt (t) [N/s].
        """
        return float(self._derivatives(np.asarray(t, dtype=float)))

    def compute_second_derivative(self, t: float) -> float:
        """Analytic second time derivative of the wanted normal force.

        Args:
            t: Time [s].

        Returns:
            d²f_nd/dt² (t) [N/s²].
        """
        return float(self._second_derivatives(np.asarray(t, dtype=float)))

    def compute_array(self, t: np.ndarray) -> np.ndarray:
        """Wanted normal force at many times (vectorised).

        Args:
            t: Times [s], any shape.

        Returns:
            f_nd at each time [N], same shape as ``t``.
        """
        return np.asarray(self._values(np.asarray(t, dtype=float)), dtype=float)

    def compute_derivative_array(self, t: np.ndarray) -> np.ndarray:
        """Analytic time derivative at many times (vectorised).

        Args:
            t: Times [s], any shape.

        Returns:
            df_nd/dt at each time [N/s], same shape as ``t``.
        """
        return np.asarray(self._derivatives(np.asarray(t, dtype=float)), dtype=float)


#: Force profiles by the name of ``task.force.profile``; each registers itself where it is
#: defined (``@FORCE_PROFILES.register``), another package through ``adcc.force_profiles``.
FORCE_PROFILES: Registry[type[ForceProfile]] = Registry(
    "force profile", "task.force.profile", ForceProfile, "adcc.force_profiles"
)


class ConstantForceSpec(ForceProfileSpec):
    """``task.force`` of profile ``constant``."""

    #: f_nd [N], ≥ 0.
    value: float


@FORCE_PROFILES.register
class ConstantForce(ForceProfile):
    """Constant wanted normal force f_nd(t) = value.

    Args:
        value: Force [N], finite and >= 0.

    Raises:
        ConfigError: ``task.force.value`` is not a finite number > 0.
    """

    name = "constant"
    Spec = ConstantForceSpec

    def __init__(self, value: float):
        self.value = _as_force(f"{_FIELD}.value", value)

    def _values(self, t: np.ndarray) -> np.ndarray:
        return np.full(t.shape, self.value)

    def _derivatives(self, t: np.ndarray) -> np.ndarray:
        return np.zeros(t.shape)

    def _second_derivatives(self, t: np.ndarray) -> np.ndarray:
        return np.zeros(t.shape)

    def __repr__(self) -> str:
        return f"ConstantForce(value={self.value!r})"


class RampForceSpec(ForceProfileSpec):
    """``task.force`` of profile ``ramp``."""

    #: f_nd at t ≤ 0 [N].
    start: float
    #: f_nd at t ≥ duration [N].
    end: float
    #: The rise [s].
    duration: float


@FORCE_PROFILES.register
class RampForce(ForceProfile):
    """Smooth rise (or fall) from ``start`` to ``end`` over [0, duration], then hold ``end``.

    f_nd(t) = start + (end − start)·s(t/duration) with the quintic smoothstep
    s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ clipped to [0, 1]. The profile is C²: its first and second
    derivatives vanish at t = 0 and t = duration. For t < 0 it holds ``start``.

    Args:
        start: Force at t ≤ 0 [N], >= 0.
        end: Force at t ≥ duration [N], > 0.
        duration: Length of the transition [s], > 0.

    Raises:
        ConfigError: A field (``task.force.start``, ``.end``, ``.duration``) is invalid.
    """

    name = "ramp"
    Spec = RampForceSpec

    def __init__(self, start: float, end: float, duration: float):
        self.start = _as_force(f"{_FIELD}.start", start)
        self.end = _as_force(f"{_FIELD}.end", end)
        self.duration = _as_positive(f"{_FIELD}.duration", duration, "s")

    def _values(self, t: np.ndarray) -> np.ndarray:
        s, _, _ = _smoothstep(t / self.duration)
        return (1.0 - s) * self.start + s * self.end  # exact at both ends

    def _derivatives(self, t: np.ndarray) -> np.ndarray:
        _, ds, _ = _smoothstep(t / self.duration)
        return (self.end - self.start) * ds / self.duration

    def _second_derivatives(self, t: np.ndarray) -> np.ndarray:
        _, _, dds = _smoothstep(t / self.duration)
        return (self.end - self.start) * dds / self.duration**2

    def __repr__(self) -> str:
        return f"RampForce(start={self.start!r}, end={self.end!r}, duration={self.duration!r})"


class SineForceSpec(ForceProfileSpec):
    """``task.force`` of profile ``sine``."""

    #: Mean [N].
    mean: float
    #: Amplitude [N].
    amplitude: float
    #: Period [s].
    period: float


@FORCE_PROFILES.register
class SineForce(ForceProfile):
    """Sinusoidal force f_nd(t) = mean + amplitude·sin(2πt/period).

    Args:
        mean: Mean force [N]; ``mean − |amplitude|`` must be >= 0 so the force stays >= 0.
        amplitude: Amplitude [N] (a negative value flips the phase).
        period: Period [s], > 0.

    Raises:
        ConfigError: A field (``task.force.mean``, ``.amplitude``, ``.period``) is invalid.
    """

    name = "sine"
    Spec = SineForceSpec

    def __init__(self, mean: float, amplitude: float, period: float):
        self.mean = _as_force(f"{_FIELD}.mean", mean)
        self.amplitude = _as_float(f"{_FIELD}.amplitude", amplitude)
        self.period = _as_positive(f"{_FIELD}.period", period, "s")
        if self.mean - abs(self.amplitude) < 0.0:
            raise ConfigError(
                f"{_FIELD}.amplitude",
                amplitude,
                f"|amplitude| <= mean = {self.mean!r} [N]",
                hint="the force must stay > 0 (the tool must push)",
            )
        self._omega = 2.0 * math.pi / self.period

    def _values(self, t: np.ndarray) -> np.ndarray:
        return self.mean + self.amplitude * np.sin(self._omega * t)

    def _derivatives(self, t: np.ndarray) -> np.ndarray:
        return self.amplitude * self._omega * np.cos(self._omega * t)

    def _second_derivatives(self, t: np.ndarray) -> np.ndarray:
        return -self.amplitude * self._omega**2 * np.sin(self._omega * t)

    def __repr__(self) -> str:
        return (
            f"SineForce(mean={self.mean!r}, amplitude={self.amplitude!r}, period={self.period!r})"
        )


class StepsForceSpec(ForceProfileSpec):
    """``task.force`` of profile ``steps``."""

    #: Start times of the levels [s].
    times: list[float]
    #: The levels [N].
    values: list[float]
    #: Length of each transition [s].
    smoothing: float = 0.1


@FORCE_PROFILES.register
class StepsForce(ForceProfile):
    """Piecewise-constant force levels joined by smooth (C²) transitions.

    Scenario contract ``steps {times, values, smoothing}``:

    * the force is ``values[0]`` until ``times[1]`` (at all times if there is a single
      level), in particular before ``times[0]``; ``times[0]`` only marks the start of the
      first level;
    * at each ``times[k]`` with k ≥ 1 the force moves from ``values[k−1]`` to ``values[k]``
      over [times[k], times[k] + smoothing] with the quintic smoothstep
      s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − times[k])/smoothing, and then holds ``values[k]``
      until ``times[k+1]``;
    * after ``times[-1] + smoothing`` the force is ``values[-1]``.

    Formally f_nd(t) = values[0] + Σ_{k≥1} (values[k] − values[k−1])·s((t − times[k])/smoothing)
    with τ clipped to [0, 1]. Since ``smoothing`` is smaller than every gap between
    consecutive times the transitions never overlap, each level is reached exactly, and
    f_nd stays between neighbouring levels, so it is C², bounded and > 0 (assumption A3).

    Args:
        times: Start times of the levels [s], finite and strictly increasing.
        values: Force levels [N], each >= 0, same length as ``times`` (at least 1).
        smoothing: Duration of each transition [s], > 0 and smaller than every gap
            ``times[k+1] − times[k]``.

    Raises:
        ConfigError: A field (``task.force.times``, ``.values``, ``.smoothing``) is invalid.
    """

    name = "steps"
    Spec = StepsForceSpec

    def __init__(self, times: Sequence[float], values: Sequence[float], smoothing: float = 0.1):
        times_arr = _as_float_array(f"{_FIELD}.times", times)
        values_arr = _as_float_array(f"{_FIELD}.values", values)
        if times_arr.size == 0:
            raise ConfigError(f"{_FIELD}.times", times, "at least one time [s]")
        if values_arr.size != times_arr.size:
            raise ConfigError(
                f"{_FIELD}.values",
                values,
                f"{times_arr.size} value(s), one per entry of task.force.times",
            )
        if np.any(np.diff(times_arr) <= 0.0):
            raise ConfigError(f"{_FIELD}.times", times, "strictly increasing times [s]")
        if np.any(values_arr < 0.0):
            raise ConfigError(
                f"{_FIELD}.values",
                values,
                "forces >= 0 [N]",
                hint="the tool pushes on the surface; it cannot pull",
            )
        self.smoothing = _as_positive(f"{_FIELD}.smoothing", smoothing, "s")
        if times_arr.size > 1:
            min_gap = float(np.min(np.diff(times_arr)))
            if self.smoothing >= min_gap:
                raise ConfigError(
                    f"{_FIELD}.smoothing",
                    smoothing,
                    f"a duration < {min_gap!r} [s] (the smallest gap between times)",
                    hint="transitions must not overlap",
                )
        self.times = times_arr
        self.values = values_arr

    def _transition(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Current transition at the times ``t``: (level before, level after, τ).

        Transitions never overlap, so at any time at most the last started one is active;
        before the first one, both levels are ``values[0]`` and τ = 0.
        """
        k = np.searchsorted(self.times[1:], t, side="right")  # transitions started
        before = self.values[np.maximum(k - 1, 0)]
        after = self.values[k]
        tau = np.where(k > 0, (t - self.times[k]) / self.smoothing, 0.0)
        # exactly 1 from the rounded end time times[k] + smoothing on (τ may round below 1)
        tau = np.where(t >= self.times[k] + self.smoothing, 1.0, tau)
        return before, after, tau

    def _values(self, t: np.ndarray) -> np.ndarray:
        before, after, tau = self._transition(t)
        s, _, _ = _smoothstep(tau)
        return (1.0 - s) * before + s * after  # exactly the levels outside transitions

    def _derivatives(self, t: np.ndarray) -> np.ndarray:
        before, after, tau = self._transition(t)
        _, ds, _ = _smoothstep(tau)
        return (after - before) * ds / self.smoothing

    def _second_derivatives(self, t: np.ndarray) -> np.ndarray:
        before, after, tau = self._transition(t)
        _, _, dds = _smoothstep(tau)
        return (after - before) * dds / self.smoothing**2

    def __repr__(self) -> str:
        return (
            f"StepsForce(times={self.times.tolist()!r}, values={self.values.tolist()!r}, "
            f"smoothing={self.smoothing!r})"
        )

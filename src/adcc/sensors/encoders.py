"""Joint encoders: resolution (quantization) and noise of the positions, and the velocity the
drives report, either the true q̇ or the differenced sensed positions through a low-pass filter.

The position a drive reports is q_m = r · ⌊(q + σ w) / r + ½⌋, with w a standard normal
drawn beforehand from the scenario's seeded generator (σ = ``noise_std`` [rad], r =
``resolution`` [rad]; r = 0: no quantization, so |q_m − q| ≤ r/2 without noise). With
``velocity: differenced`` the drive reports v_k = (q_k − q_{k−1}) / T of the positions it
accepted (after the input guard, :mod:`adcc.sensors.guard`), filtered by the first-order
low-pass of :mod:`adcc.sensors.filters` when ``velocity_cutoff_hz`` is set; v_0 = 0 (no earlier
sample). The default is ideal (exact positions, true velocity).

The laws are the compiled helpers :func:`encoder_position` and :func:`encoder_velocity`, inlined
into the sensor suite's kernel (:mod:`adcc.sensors.suite`); :class:`Encoders` validates the
configuration and owns the seeded noise stream.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from adcc._jit import inline
from adcc.exceptions import ConfigError
from adcc.sensors.filters import low_pass
from adcc.spec import Spec, expect, joints, per_joint_length, refuse

#: The velocities an encoder set can report (``sensors.encoders.velocity``).
VELOCITY_MODES = ("true", "differenced")


@inline
def encoder_position(q: float, noise: float, std: float, resolution: float) -> float:
    """The position [rad] a drive reports for the true q [rad].

    Args:
        q: True joint position [rad].
        noise: One standard-normal draw [-] (ignored if std is 0).
        std: Noise standard deviation [rad] (0: none).
        resolution: Quantization step [rad] (0: none).
    """
    x = q
    if std > 0.0:
        x += std * noise
    if resolution > 0.0:
        x = resolution * math.floor(x / resolution + 0.5)
    return x


@inline
def encoder_velocity(
    q: float, q_prev: float, y: float, first: bool, cutoff_hz: float, dt: float
) -> float:
    """The differenced (and filtered) velocity [rad/s] of the accepted positions.

    Args:
        q: This sample's accepted position [rad].
        q_prev: The previous one [rad] (ignored at the first sample).
        y: The filter's last output [rad/s] (ignored at the first sample).
        first: True at the first sample (no earlier position: the velocity is 0).
        cutoff_hz: Low-pass cut-off [Hz] (<= 0: no filter).
        dt: Control period [s].
    """
    if first:
        return 0.0
    v = (q - q_prev) / dt
    if cutoff_hz > 0.0:
        return low_pass(y, v, cutoff_hz, dt)
    return v


def _per_joint(value, n: int, field: str, what: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else (
        np.asarray(value, dtype=float))  # fmt: skip
    if arr.shape != (n,) or not (np.isfinite(arr).all() and (arr >= 0).all()):
        raise ConfigError(field, value, f"one number or a list of {n}, each {what}")
    return np.array(arr, dtype=float)


#: The largest encoder step or noise accepted [rad] (5.7°): more is a unit slip (bits typed
#: for radians), not an encoder.
MAX_ENCODER_ERROR = 0.1


_NonNegative = Annotated[float, Field(ge=0.0)]


class EncodersSpec(Spec):
    """``sensors.encoders``: the joint encoders: ``resolution`` (quantization step [rad]) and
    ``noise_std`` [rad], one or one per joint; ``velocity``: ``true`` (the drive reports q̇)
    or ``differenced`` ((q_k − q_{k−1})/T of the sensed positions), low-pass filtered at
    ``velocity_cutoff_hz`` [Hz] if set."""

    #: Quantization step r [rad] of the reported positions, one number or one per joint; 0: none.
    resolution: list[_NonNegative] | _NonNegative = 0.0
    #: Standard deviation σ [rad] of the positions' Gaussian noise (seeded by seed), one number or
    #: one per joint; 0: none.
    noise_std: list[_NonNegative] | _NonNegative = 0.0
    #: ``true`` (a YAML boolean, or the string) or ``differenced``; stored as the string.
    velocity: Literal["true", "differenced"] = Field(
        "true", json_schema_extra=expect("true (the drive reports the velocity) or differenced")
    )
    #: Cut-off [Hz] of a first-order low-pass on the differenced velocity (velocity: differenced
    #: only); null: none.
    velocity_cutoff_hz: float | None = Field(None, gt=0.0)

    @field_validator("velocity", mode="before")
    @classmethod
    def _velocity_true(cls, value):
        """``velocity: true`` (a YAML boolean) is the mode ``"true"``; false names no mode."""
        if value is True:
            return "true"
        if value is False:
            raise refuse("true (the drive reports the velocity) or differenced",
                         "false is not a velocity source")  # fmt: skip
        return value

    @field_validator("resolution", "noise_std")
    @classmethod
    def _per_joint(cls, value, info: ValidationInfo):
        why = per_joint_length(value, joints(info), "numbers >= 0 [rad]")
        if why:
            raise refuse(why)
        return value


class Encoders:
    """The joint encoders of an n-joint arm.

    Args:
        n: Number of joints.
        resolution: Quantization step, one or one per joint [rad] (>= 0; 0: none).
        noise_std: Standard deviation of the position noise, one or per joint [rad] (>= 0).
        velocity: ``"true"`` (the drive reports q̇ exactly) or ``"differenced"``.
        velocity_cutoff_hz: Low-pass cut-off of the differenced velocity [Hz], or None.
        rng: Seeded generator of the noise (required for reproducible noise).

    Attributes:
        rng: The noise generator.
    """

    def __init__(self, n: int, resolution=0.0, noise_std=0.0, velocity: str = "true",
                 velocity_cutoff_hz: float | None = None,
                 rng: np.random.Generator | None = None):  # fmt: skip
        self.n = int(n)
        self.resolution = _per_joint(resolution, self.n, "sensors.encoders.resolution",
                                     ">= 0 [rad]")  # fmt: skip
        self.noise_std = _per_joint(noise_std, self.n, "sensors.encoders.noise_std",
                                    ">= 0 [rad]")  # fmt: skip
        for name, value in (("resolution", self.resolution), ("noise_std", self.noise_std)):
            if (value > MAX_ENCODER_ERROR).any():  # a unit slip: bits, degrees, counts
                raise ConfigError(f"sensors.encoders.{name}", value.tolist(),
                                  f"at most {MAX_ENCODER_ERROR} rad per joint",
                                  hint="an encoder of b bits has a step of 2π/2^b rad "
                                  "(16 bits: 9.59e-5 rad); the value is in radians, not bits "
                                  "or degrees")  # fmt: skip
        if velocity not in VELOCITY_MODES:
            raise ConfigError("sensors.encoders.velocity", velocity, f"one of {VELOCITY_MODES}")
        if velocity_cutoff_hz is not None:
            c = velocity_cutoff_hz
            if not (isinstance(c, int | float) and math.isfinite(c) and c > 0):
                raise ConfigError("sensors.encoders.velocity_cutoff_hz", c,
                                  "null or a number > 0 [Hz]")  # fmt: skip
            if velocity != "differenced":
                raise ConfigError("sensors.encoders.velocity_cutoff_hz", c,
                                  "null unless sensors.encoders.velocity is differenced",
                                  hint="the true velocity is not filtered")  # fmt: skip
        self.velocity = velocity
        self.velocity_cutoff_hz = None if velocity_cutoff_hz is None else float(velocity_cutoff_hz)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._rng_state = self.rng.bit_generator.state

    @property
    def differenced(self) -> bool:
        """True if the velocity is differenced from the sensed positions."""
        return self.velocity == "differenced"

    @property
    def ideal(self) -> bool:
        """True if the drives report the true positions and velocities."""
        return not (self.resolution.any() or self.noise_std.any() or self.differenced)

    def reset(self) -> None:
        """Restart the noise sequence."""
        self.rng.bit_generator.state = self._rng_state

    def draw_noise(self, n_samples: int) -> np.ndarray:
        """(n_samples, n) standard normals, one per joint and sample, from :attr:`rng`; zeros
        (and no draw) without noise."""
        if self.noise_std.any():
            return self.rng.standard_normal((int(n_samples), self.n))
        return np.zeros((int(n_samples), self.n))

"""The approach from free space: the tool starts above the first contact point and descends.

With ``task.approach: {height, speed}`` the run begins with the tool ``height`` [m] above the
surface at the path's first point, at rest, the servos settled (bumpless start). The desired
depth goes from −height to 0 along a quintic smoothstep over t_a = height / speed (``speed`` is
the mean approach speed [m/s]; the peak is 1.875× that), with zero rate at both ends. Meanwhile
the wanted force is 0 and the path holds its first point; the task's own profiles start at t_a
(so a force profile starting at 0 N gives a contact without a step).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from adcc.exceptions import ConfigError
from adcc.spec import Spec
from adcc.tasks.force_profile import ForceProfile, _smoothstep
from adcc.tasks.path import Path


class ApproachSpec(Spec):
    """``task.approach``: start ``height`` [m] above the first contact point and descend at a
    mean ``speed`` [m/s] before the task."""

    #: Start height [m] of the tool above the surface at the path's first point.
    height: float = Field(gt=0.0)
    #: Mean descent speed [m/s]: the approach lasts height/speed (a quintic smoothstep, peak 1.875×
    #: speed).
    speed: float = Field(gt=0.0)


class Approach:
    """The descent to the surface before the task.

    Args:
        height: Start height above the surface [m] (> 0).
        speed: Mean descent speed [m/s] (> 0).
    """

    def __init__(self, height: float, speed: float):
        for name, value in (("height", height), ("speed", speed)):
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"task.approach.{name}", value, "a number > 0")
        self.height = float(height)
        self.speed = float(speed)
        self.duration = self.height / self.speed

    def compute_offset_array(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(depth offset [m], its rate [m/s]) at the times t: −height → 0 over the approach."""
        s, ds, _ = _smoothstep(np.asarray(t, dtype=float) / self.duration)
        return -self.height * (1.0 - s), self.height * ds / self.duration


class DelayedForce(ForceProfile):
    """A force profile that starts after ``delay`` [s]: 0 N before (the approach)."""

    def __init__(self, profile: ForceProfile, delay: float):
        self.profile = profile
        self.delay = float(delay)

    def _values(self, t):
        return np.where(t < self.delay, 0.0, self.profile._values(t - self.delay))

    def _derivatives(self, t):
        return np.where(t < self.delay, 0.0, self.profile._derivatives(t - self.delay))

    def _second_derivatives(self, t):
        return np.where(t < self.delay, 0.0, self.profile._second_derivatives(t - self.delay))


class DelayedPath(Path):
    """A path that starts after ``delay`` [s]: at its first point, at rest, before."""

    def __init__(self, path: Path, delay: float):
        super().__init__(path.dim)
        self.path = path
        self.delay = float(delay)

    def _shift(self, t):
        return np.maximum(np.asarray(t, dtype=float) - self.delay, 0.0)

    def _before(self, t, values):
        mask = (np.asarray(t, dtype=float) < self.delay)[..., None]
        return np.where(mask, 0.0, values)

    def _positions(self, t):
        return self.path._positions(self._shift(t))

    def _velocities(self, t):
        return self._before(t, self.path._velocities(self._shift(t)))

    def _accelerations(self, t):
        return self._before(t, self.path._accelerations(self._shift(t)))

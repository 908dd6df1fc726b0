"""What the controller's sensors report: the Observation as sensed (signature SENSE).

The joint encoders are ideal today; the tool force sensor
(:class:`~adcc.sensors.force_sensor.ForceSensor`: bias, noise, low-pass, delay) turns the true
normal force into the measured one, and the measured force vector keeps the true direction
(the surface normal when there is no contact). Noise is drawn before the run from the
scenario's seeded generator, one standard normal per control sample.

Parameters ``p``: ``[n, force sensor parameters …]``; state: the force sensor's. Signal
``f_n``: the measured normal force [N].
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from adcc._jit import kernel
from adcc.parts import Part
from adcc.sensors.force_sensor import ForceSensor, force_sensor_measure
from adcc.signatures import SENSE
from adcc.types import obs_fn, obs_force, obs_frame


@kernel(SENSE)
def sense(p, s, obs_true, noise, dt, obs, sig):
    """The sensed Observation (signature SENSE)."""
    n = int(p[0])
    for i in range(obs_true.size):
        obs[i] = obs_true[i]
    k = obs_fn(n)
    f_true = obs_true[k]
    f_m = force_sensor_measure(p[1:], s, f_true, noise[0], dt)
    obs[k] = f_m
    j = obs_force(n)
    if f_true > 0.0:
        scale = f_m / f_true
        for a in range(3):
            obs[j + a] = obs_true[j + a] * scale
    else:
        r = obs_frame(n)
        for a in range(3):
            obs[j + a] = f_m * obs_true[r + 3 * a + 2]  # column n_out of the row-major frame
    sig[0] = f_m
    return 0


class SensorSuite(Part):
    """The sensors of a run, as the loop uses them.

    Args:
        n: Number of joints.
        force: The tool force sensor (ideal if None).
    """

    namespace = "sensor"
    signal_units: ClassVar[dict[str, str]] = {"f_n": "N"}
    step_kernel = sense

    def __init__(self, n: int, force: ForceSensor | None = None):
        self.n = int(n)
        self.force = force if force is not None else ForceSensor()
        self.params = np.ascontiguousarray(
            np.concatenate([[float(n)], self.force.kernel_params()]), dtype=np.float64
        )
        self.reset()

    @property
    def ideal(self) -> bool:
        """True if every sensor reports the truth."""
        return self.force.ideal

    def reset(self) -> None:
        """Sensor states back to the start; the noise stream restarts."""
        self.force.reset()
        self.state = np.ascontiguousarray(self.force.kernel_state(), dtype=np.float64)

    def draw_noise(self, n_samples: int) -> np.ndarray:
        """(n_samples, 1) standard normals for the run, from the seeded generator."""
        return np.ascontiguousarray(self.force.draw_noise(n_samples).reshape(n_samples, 1))

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        """The measured normal force ``f_n`` [N]."""
        return {"f_n": ()}

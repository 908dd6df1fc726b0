"""Force sensor at the tool: the only new signal the controller sees with unknown stiffness.

It reports the normal contact force magnitude ‖f_n‖ [N] once per control period, with, in this
order: bias, additive Gaussian noise (seeded generator), a first-order low-pass filter and a
delay of whole samples. The default is ideal (all off).

The law is written once, as the compiled kernel :func:`force_sensor_measure`; :class:`ForceSensor`
validates the configuration, owns the seeded noise stream and calls that kernel.

Parameter vector ``p`` (float64, length :data:`SENSOR_N_PARAMS`), see
:meth:`ForceSensor.kernel_params`:

====  ===============  ==========================================================
idx   name             meaning
====  ===============  ==========================================================
0     ``bias``         constant offset added to the force [N]
1     ``noise_std``    standard deviation of the additive noise [N] (0: none)
2     ``cutoff_hz``    low-pass cut-off frequency [Hz] (<= 0: no filter)
3     ``delay_steps``  delay d in control samples (an integer >= 0, as a float)
====  ===============  ==========================================================

State vector ``s`` (float64, length ``SENSOR_STATE_BUFFER + d + 1`` =
:func:`force_sensor_state_size` (d)); all zeros is the fresh state:

====  ==========  ===================================================================
idx   name        meaning
====  ==========  ===================================================================
0     has_y       1.0 once the filter holds a value, 0.0 before the first sample
1     y           filter output [N]
2     write       next write index into the ring buffer (an integer in [0, d])
3     count       samples written, saturated at d + 1 (an integer)
4...  ring        ring buffer of the last d + 1 filtered samples [N]
====  ==========  ===================================================================

With delay d the output at sample k is the filtered value of sample max(k − d, 0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import types
from pydantic import Field

from adcc._jit import F8, jit
from adcc.exceptions import ConfigError
from adcc.sensors.filters import low_pass
from adcc.spec import Spec

# -- parameter layout ---------------------------------------------------------------------------
#: Index of the bias [N] in the parameter vector.
SENSOR_BIAS = 0
#: Index of the noise standard deviation [N].
SENSOR_NOISE_STD = 1
#: Index of the low-pass cut-off [Hz] (<= 0: no filter).
SENSOR_CUTOFF_HZ = 2
#: Index of the delay in samples (integral float).
SENSOR_DELAY_STEPS = 3
#: Length of the parameter vector.
SENSOR_N_PARAMS = 4

# -- state layout -------------------------------------------------------------------------------
#: Index of the "filter holds a value" flag (0.0 / 1.0) in the state vector.
SENSOR_HAS_Y = 0
#: Index of the filter output [N].
SENSOR_Y = 1
#: Index of the next write position in the ring buffer.
SENSOR_WRITE = 2
#: Index of the number of samples written (saturated at delay_steps + 1).
SENSOR_COUNT = 3
#: Index of the first slot of the ring buffer (delay_steps + 1 slots follow).
SENSOR_STATE_BUFFER = 4

# -- kernel signatures --------------------------------------------------------------------------
# The kernels compile lazily, on first call (importing adcc costs no compilation); these are
# the types they are written for (contiguous float64 vectors, float64 scalars), e.g. for a
# first-class function type or an eager compile.
#: numba signature of :func:`force_sensor_reset`.
FORCE_SENSOR_RESET_SIG = types.void(F8, F8)
#: numba signature of :func:`force_sensor_measure`.
FORCE_SENSOR_MEASURE_SIG = types.float64(F8, F8, types.float64, types.float64, types.float64)


def force_sensor_state_size(delay_steps: int) -> int:
    """Length of the state vector of a sensor delayed by ``delay_steps`` samples."""
    return SENSOR_STATE_BUFFER + int(delay_steps) + 1


@jit
def force_sensor_reset(p: np.ndarray, s: np.ndarray) -> None:
    """Fresh state, in place: empty filter and delay line.

    Args:
        p: Parameter vector (module layout).
        s: State vector (module layout), overwritten with zeros.
    """
    for i in range(s.size):
        s[i] = 0.0


@jit
def force_sensor_measure(
    p: np.ndarray, s: np.ndarray, force: float, noise: float, dt: float
) -> float:
    """One sample [N] of the true normal force; updates the state in place.

    Args:
        p: Parameter vector (module layout).
        s: State vector (module layout), updated in place.
        force: True normal force magnitude [N].
        noise: One standard-normal draw [-] (multiplied by noise_std; ignored if it is 0).
        dt: Control period [s].

    Returns:
        The measurement [N]: bias, noise, low-pass, then delay.
    """
    x = force + p[SENSOR_BIAS]
    std = p[SENSOR_NOISE_STD]
    if std > 0:
        x += std * noise
    cutoff = p[SENSOR_CUTOFF_HZ]
    if cutoff > 0:
        if s[SENSOR_HAS_Y] == 0.0:
            s[SENSOR_Y] = x
            s[SENSOR_HAS_Y] = 1.0
        else:
            s[SENSOR_Y] = low_pass(s[SENSOR_Y], x, cutoff, dt)
        x = s[SENSOR_Y]
    d = int(p[SENSOR_DELAY_STEPS])
    if d > 0:
        w = int(s[SENSOR_WRITE])
        s[SENSOR_STATE_BUFFER + w] = x
        w += 1
        if w > d:
            w = 0
        s[SENSOR_WRITE] = w
        count = s[SENSOR_COUNT] + 1.0
        if count > d + 1:
            count = d + 1.0
        s[SENSOR_COUNT] = count
        if count <= d:
            return s[SENSOR_STATE_BUFFER]  # the first sample, held until the line is full
        return s[SENSOR_STATE_BUFFER + w]  # the oldest of the d + 1 samples: k − d
    return x


class ForceSensorSpec(Spec):
    """``sensors.force``: the tool force sensor: noise [N], bias [N], low-pass cut-off [Hz],
    delay [control samples], and its ``rate`` [Hz] (null: the control rate; else a rate that
    divides it: a new reading every control_rate/rate samples, held in between)."""

    #: Standard deviation [N] of the additive Gaussian noise (seeded by seed); 0: none.
    noise_std: float = Field(0.0, ge=0.0)
    #: Constant offset [N] added to the reading.
    bias: float = 0.0
    #: Cut-off [Hz] of a first-order low-pass on the reading; null: none.
    cutoff_hz: float | None = Field(None, gt=0.0)
    #: Delay of the reading [control samples]; 0: none.
    delay_steps: int = Field(0, ge=0)
    #: The sensor's rate [Hz], dividing the control rate (a new reading every control_rate/rate
    #: samples, held between); null: the control rate.
    rate: float | None = Field(None, gt=0.0)


class ForceSensor:
    """Sampled normal-force sensor.

    The configuration is fixed at construction (it sizes the state); read it through the
    properties or :meth:`kernel_params`.

    Args:
        noise_std: Standard deviation of the additive white noise [N] (>= 0).
        bias: Constant offset added to the measurement [N].
        cutoff_hz: Cut-off frequency of a first-order low-pass filter [Hz]; None = no filter.
        delay_steps: Delay in control samples (>= 0).
        rng: Seeded generator for the noise (required if noise_std > 0).

    Attributes:
        rng: The noise generator.
        state: Current state vector (float64, module layout), updated in place by
            :meth:`measure`.
    """

    def __init__(
        self,
        noise_std: float = 0.0,
        bias: float = 0.0,
        cutoff_hz: float | None = None,
        delay_steps: int = 0,
        rng: np.random.Generator | None = None,
    ):
        if not (math.isfinite(noise_std) and noise_std >= 0):
            raise ConfigError("sensors.force.noise_std", noise_std, "a number >= 0 [N]")
        if not math.isfinite(bias):
            raise ConfigError("sensors.force.bias", bias, "a finite number [N]")
        if cutoff_hz is not None and not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ConfigError("sensors.force.cutoff_hz", cutoff_hz, "null or a number > 0 [Hz]")
        if (
            not isinstance(delay_steps, int | np.integer)
            and not (isinstance(delay_steps, float) and delay_steps.is_integer())
        ) or delay_steps < 0:
            raise ConfigError("sensors.force.delay_steps", delay_steps, "an integer >= 0")
        self._noise_std = float(noise_std)
        self._bias = float(bias)
        self._cutoff_hz = None if cutoff_hz is None else float(cutoff_hz)
        self._delay_steps = int(delay_steps)
        self._params = np.array(
            [self._bias, self._noise_std,
             0.0 if self._cutoff_hz is None else self._cutoff_hz, float(self._delay_steps)],
        )  # fmt: skip
        self.state = np.zeros(force_sensor_state_size(self._delay_steps))
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._rng_state = self.rng.bit_generator.state  # reset() replays the same noise
        self.reset()

    @property
    def noise_std(self) -> float:
        """Standard deviation of the additive white noise [N]."""
        return self._noise_std

    @property
    def bias(self) -> float:
        """Constant offset added to the measurement [N]."""
        return self._bias

    @property
    def cutoff_hz(self) -> float | None:
        """Cut-off frequency of the low-pass filter [Hz]; None = no filter."""
        return self._cutoff_hz

    @property
    def delay_steps(self) -> int:
        """Delay in control samples."""
        return self._delay_steps

    @property
    def ideal(self) -> bool:
        """True if the sensor returns the true force unchanged."""
        return (self.noise_std == 0 and self.bias == 0 and self.cutoff_hz is None
                and self.delay_steps == 0)  # fmt: skip

    def kernel_params(self) -> np.ndarray:
        """Parameter vector of :func:`force_sensor_measure` (a copy; module layout)."""
        return self._params.copy()

    def kernel_state(self) -> np.ndarray:
        """A fresh state vector for :func:`force_sensor_measure` (module layout)."""
        s = np.empty(self.state.size)
        force_sensor_reset(self._params, s)
        return s

    def draw_noise(self, n_samples: int) -> np.ndarray:
        """The next ``n_samples`` standard normals [-] the sensor would use, in order.

        They come from (and advance) :attr:`rng`, exactly as ``n_samples`` calls of
        :meth:`measure` would draw them; after :meth:`reset`, they are the noise of the first
        ``n_samples`` measurements. With noise_std = 0 the sensor draws nothing: zeros are
        returned and the generator is left untouched.
        """
        if self.noise_std > 0:
            return self.rng.standard_normal(int(n_samples))
        return np.zeros(int(n_samples))

    def reset(self) -> None:
        """Forget the filter state and the delay line; restart the noise sequence."""
        self.rng.bit_generator.state = self._rng_state
        force_sensor_reset(self._params, self.state)

    def measure(self, force: float, dt: float) -> float:
        """One sample [N] of the true normal force magnitude ``force`` [N], period dt [s]."""
        noise = float(self.rng.standard_normal()) if self.noise_std > 0 else 0.0
        return force_sensor_measure(self._params, self.state, float(force), noise, float(dt))

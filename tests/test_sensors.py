"""Tests of the tool force sensor: ideal, bias, noise, low-pass filter, delay, reset, errors,
and its compiled kernel (nopython, allocation-free, to the bit the sensor's equations on the
whole series)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcc._jit import jit
from adcc.exceptions import ConfigError
from adcc.sensors import (
    SENSOR_N_PARAMS,
    ForceSensor,
    force_sensor_measure,
    force_sensor_reset,
    force_sensor_state_size,
)
from adcc.sensors.force_sensor import (
    FORCE_SENSOR_MEASURE_SIG,
    FORCE_SENSOR_RESET_SIG,
    SENSOR_COUNT,
    SENSOR_CUTOFF_HZ,
    SENSOR_HAS_Y,
)
from conftest import allocates

DT = 1.0e-3  # [s], the control period of the shipped scenarios


def measure_all(sensor: ForceSensor, values, dt: float = DT) -> np.ndarray:
    return np.array([sensor.measure(float(x), dt) for x in values])


# ------------------------------------------------------------------------------ ideal, bias


def test_default_sensor_is_ideal_and_returns_the_input_exactly():
    sensor = ForceSensor()
    assert sensor.ideal
    x = np.random.default_rng(1).uniform(-50.0, 50.0, 200)
    y = measure_all(sensor, x)
    assert np.array_equal(y, x)  # bit for bit, whatever dt
    assert sensor.measure(3.25, 0.1) == 3.25


@pytest.mark.parametrize(
    "kwargs",
    [{"noise_std": 0.1}, {"bias": 0.5}, {"bias": -0.5}, {"cutoff_hz": 50.0}, {"delay_steps": 1}],
)
def test_any_effect_makes_the_sensor_non_ideal(kwargs):
    assert not ForceSensor(**kwargs).ideal


def test_bias_adds_exactly():
    sensor = ForceSensor(bias=0.75)
    x = np.random.default_rng(2).uniform(0.0, 20.0, 100)
    assert np.array_equal(measure_all(sensor, x), x + 0.75)


# ------------------------------------------------------------------------------ noise


def test_noise_is_reproducible_with_a_seeded_generator():
    a = measure_all(ForceSensor(noise_std=0.2, rng=np.random.default_rng(7)), np.full(50, 4.0))
    b = measure_all(ForceSensor(noise_std=0.2, rng=np.random.default_rng(7)), np.full(50, 4.0))
    c = measure_all(ForceSensor(noise_std=0.2, rng=np.random.default_rng(8)), np.full(50, 4.0))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.unique(a).size == a.size  # fresh noise every sample


def test_noise_statistics_match_bias_and_std():
    value, bias, std, n = 5.0, 0.3, 0.2, 20000
    sensor = ForceSensor(noise_std=std, bias=bias, rng=np.random.default_rng(11))
    y = measure_all(sensor, np.full(n, value))
    # 5 standard errors of the mean; std of the sample std ≈ std / sqrt(2n)
    assert abs(y.mean() - (value + bias)) < 5 * std / math.sqrt(n)
    assert abs(y.std(ddof=1) - std) < 5 * std / math.sqrt(2 * n)


# ------------------------------------------------------------------------------ low-pass filter


@pytest.mark.parametrize("cutoff_hz", [5.0, 100.0, 400.0])
def test_low_pass_step_response_is_the_exact_discrete_first_order_response(cutoff_hz):
    a = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * DT)
    sensor = ForceSensor(cutoff_hz=cutoff_hz)
    x = np.ones(300)
    x[0] = 0.0  # unit step after the first sample
    y = measure_all(sensor, x)
    k = np.arange(x.size)
    np.testing.assert_allclose(y, 1.0 - (1.0 - a) ** k, rtol=0, atol=1e-12)


def test_low_pass_starts_at_the_first_measurement():
    sensor = ForceSensor(cutoff_hz=10.0)
    assert sensor.measure(7.5, DT) == pytest.approx(7.5, abs=1e-15)  # no ramp up from 0
    assert sensor.measure(7.5, DT) == pytest.approx(7.5, abs=1e-12)


def test_low_pass_uses_the_period_it_is_given():
    a1 = measure_all(ForceSensor(cutoff_hz=20.0), [0.0, 1.0], dt=1e-3)[1]
    a2 = measure_all(ForceSensor(cutoff_hz=20.0), [0.0, 1.0], dt=4e-3)[1]
    assert a1 == pytest.approx(1.0 - math.exp(-2 * math.pi * 20.0 * 1e-3), rel=1e-12)
    assert a2 == pytest.approx(1.0 - math.exp(-2 * math.pi * 20.0 * 4e-3), rel=1e-12)


def test_noise_is_added_before_the_filter():
    cutoff, std = 10.0, 1.0
    a = 1.0 - math.exp(-2.0 * math.pi * cutoff * DT)
    sensor = ForceSensor(noise_std=std, cutoff_hz=cutoff, rng=np.random.default_rng(4))
    y = measure_all(sensor, np.full(20000, 5.0))[2000:]  # past the first sample's transient
    # stationary std of y_k = (1 − a) y_{k−1} + a x_k with white x of std σ
    assert y.std() == pytest.approx(std * math.sqrt(a / (2.0 - a)), rel=0.1)
    assert y.mean() == pytest.approx(5.0, abs=0.05)


# ------------------------------------------------------------------------------ delay


@pytest.mark.parametrize("delay", [1, 2, 5])
def test_delay_shifts_by_whole_samples_and_holds_the_first_input(delay):
    x = np.random.default_rng(delay).uniform(1.0, 10.0, 40)
    y = measure_all(ForceSensor(delay_steps=delay), x)
    assert np.array_equal(y[:delay], np.full(delay, x[0]))
    assert np.array_equal(y[delay:], x[:-delay])


def test_effects_apply_in_order_bias_filter_delay():
    cutoff, bias, delay = 30.0, 0.4, 2
    a = 1.0 - math.exp(-2.0 * math.pi * cutoff * DT)
    x = np.random.default_rng(3).uniform(0.0, 10.0, 30)
    y = measure_all(ForceSensor(bias=bias, cutoff_hz=cutoff, delay_steps=delay), x)
    filt = np.empty_like(x)
    filt[0] = x[0] + bias
    for k in range(1, x.size):
        filt[k] = filt[k - 1] + a * (x[k] + bias - filt[k - 1])
    expected = np.concatenate([np.full(delay, filt[0]), filt[:-delay]])
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------ reset


def test_reset_clears_filter_and_delay_line():
    sensor = ForceSensor(cutoff_hz=10.0, delay_steps=3)
    measure_all(sensor, np.linspace(0.0, 20.0, 25))
    sensor.reset()
    y = measure_all(sensor, [2.0, 2.0, 2.0, 2.0, 9.0, 9.0])
    # fresh filter starts at 2.0 (no memory of the ramp), fresh line holds 2.0 for 3 samples
    np.testing.assert_allclose(y[:5], 2.0, rtol=0, atol=1e-12)
    fresh = ForceSensor(cutoff_hz=10.0, delay_steps=3)
    np.testing.assert_allclose(y, measure_all(fresh, [2.0, 2.0, 2.0, 2.0, 9.0, 9.0]), atol=1e-15)


def test_reset_then_delay_returns_the_new_first_input():
    sensor = ForceSensor(delay_steps=2)
    measure_all(sensor, [1.0, 2.0, 3.0, 4.0])
    sensor.reset()
    assert list(measure_all(sensor, [10.0, 20.0, 30.0, 40.0])) == [10.0, 10.0, 10.0, 20.0]


# ------------------------------------------------------------------------------ errors


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"noise_std": -0.1}, "sensors.force.noise_std"),
        ({"noise_std": math.nan}, "sensors.force.noise_std"),
        ({"noise_std": math.inf}, "sensors.force.noise_std"),
        ({"bias": math.nan}, "sensors.force.bias"),
        ({"bias": math.inf}, "sensors.force.bias"),
        ({"cutoff_hz": 0.0}, "sensors.force.cutoff_hz"),
        ({"cutoff_hz": -5.0}, "sensors.force.cutoff_hz"),
        ({"cutoff_hz": math.nan}, "sensors.force.cutoff_hz"),
        ({"cutoff_hz": math.inf}, "sensors.force.cutoff_hz"),
        ({"delay_steps": -1}, "sensors.force.delay_steps"),
        ({"delay_steps": 1.5}, "sensors.force.delay_steps"),
    ],
)
def test_bad_values_raise_config_error_naming_the_field(kwargs, field):
    with pytest.raises(ConfigError) as exc:
        ForceSensor(**kwargs)
    assert exc.value.field == field
    assert field in str(exc.value)


@pytest.mark.parametrize("delay", [math.nan, math.inf])
def test_non_finite_delay_raises_config_error(delay):
    with pytest.raises(ConfigError) as exc:
        ForceSensor(delay_steps=delay)
    assert exc.value.field == "sensors.force.delay_steps"


# ------------------------------------------------------------------------------ compiled kernel


class _ReferenceSensor:
    """The sensor's equations on a whole series at once (module docstring of
    adcc.sensors.force_sensor), not a stateful copy of the kernel: x_k = f_k + b + σ w_k with
    w the generator's standard normals (drawn only with σ > 0); y_0 = x_0,
    y_k = y_{k−1} + a_k (x_k − y_{k−1}), a_k = 1 − exp(−2π f_c T_k) (no filter: y = x);
    out_k = y_{max(k − d, 0)}. ``measure`` replays that series sample by sample."""

    def __init__(self, noise_std=0.0, bias=0.0, cutoff_hz=None, delay_steps=0, rng=None):
        self.noise_std, self.bias = float(noise_std), float(bias)
        self.cutoff_hz, self.delay_steps = cutoff_hz, int(delay_steps)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._rng_state = self.rng.bit_generator.state
        self.reset()

    def reset(self):
        self.rng.bit_generator.state = self._rng_state
        self._f: list[float] = []
        self._dt: list[float] = []
        self._w: list[float] = []

    def series(self, forces, dts, w) -> np.ndarray:
        x = np.asarray(forces, float) + self.bias + self.noise_std * np.asarray(w, float)
        y = x.copy()
        if self.cutoff_hz is not None:
            a = 1.0 - np.exp(-2.0 * math.pi * self.cutoff_hz * np.asarray(dts, float))
            for k in range(1, x.size):
                y[k] = y[k - 1] + a[k] * (x[k] - y[k - 1])
        k = np.arange(x.size)
        return y[np.maximum(k - self.delay_steps, 0)]

    def measure(self, force, dt):
        self._f.append(force)
        self._dt.append(dt)
        self._w.append(float(self.rng.standard_normal()) if self.noise_std > 0 else 0.0)
        return float(self.series(self._f, self._dt, self._w)[-1])


@jit
def _measure_series(p, s, forces, noise, dts, out):
    """A compiled caller: proves the kernels run in nopython mode from numba code."""
    force_sensor_reset(p, s)
    for k in range(forces.size):
        out[k] = force_sensor_measure(p, s, forces[k], noise[k], dts[k])


CONFIGS = [
    {},
    {"noise_std": 0.3},
    {"bias": -0.7},
    {"cutoff_hz": 35.0},
    {"delay_steps": 1},
    {"delay_steps": 4},
    {"noise_std": 0.3, "bias": 0.45, "cutoff_hz": 35.0, "delay_steps": 3},
    {"noise_std": 2.0, "bias": -1.5, "cutoff_hz": 400.0, "delay_steps": 1},
    {"noise_std": 0.05, "cutoff_hz": 2.0, "delay_steps": 7},
]


def _series(seed: int, n: int = 400):
    rng = np.random.default_rng(seed)
    forces = rng.uniform(-5.0, 30.0, n)
    dts = rng.choice([1e-3, 5e-4, 2e-3], n)  # the filter uses each sample's period
    return forces, dts


@pytest.mark.parametrize("cfg", CONFIGS)
def test_measure_is_bit_identical_to_the_equations_on_the_series(cfg):
    forces, dts = _series(len(cfg))
    new = ForceSensor(**cfg, rng=np.random.default_rng(42))
    old = _ReferenceSensor(**cfg, rng=np.random.default_rng(42))
    y_new = np.array([new.measure(f, dt) for f, dt in zip(forces, dts, strict=True)])
    y_old = np.array([old.measure(float(f), float(dt)) for f, dt in zip(forces, dts, strict=True)])
    assert np.array_equal(y_new, y_old)
    # reset replays the noise and forgets the filter and the line, as the reference does
    new.reset()
    old.reset()
    y_new = np.array([new.measure(f, dt) for f, dt in zip(forces, dts, strict=True)])
    y_old = np.array([old.measure(float(f), float(dt)) for f, dt in zip(forces, dts, strict=True)])
    assert np.array_equal(y_new, y_old)


@pytest.mark.parametrize("cfg", CONFIGS)
def test_compiled_caller_with_predrawn_noise_is_bit_identical_to_the_reference(cfg):
    forces, dts = _series(len(cfg) + 100)
    sensor = ForceSensor(**cfg, rng=np.random.default_rng(9))
    old = _ReferenceSensor(**cfg, rng=np.random.default_rng(9))
    y_old = np.array([old.measure(float(f), float(dt)) for f, dt in zip(forces, dts, strict=True)])
    noise = sensor.draw_noise(forces.size)
    s = sensor.kernel_state()
    out = np.empty(forces.size)
    _measure_series(sensor.kernel_params(), s, forces, noise, dts, out)
    assert np.array_equal(out, y_old)
    # the Python method after reset uses the same stream and ends in the same state
    sensor.reset()
    y_py = np.array([sensor.measure(f, dt) for f, dt in zip(forces, dts, strict=True)])
    assert np.array_equal(y_py, y_old)
    assert np.array_equal(sensor.state, s)


def test_draw_noise_is_the_stream_of_per_sample_draws():
    sensor = ForceSensor(noise_std=0.5, rng=np.random.default_rng(3))
    drawn = sensor.draw_noise(1000)
    scalar = np.random.default_rng(3)
    assert np.array_equal(drawn, [float(scalar.standard_normal()) for _ in range(1000)])
    sensor.reset()
    assert np.array_equal(sensor.draw_noise(1000), drawn)  # reset restarts the stream
    # in two chunks: the same numbers, in order
    sensor.reset()
    assert np.array_equal(np.concatenate([sensor.draw_noise(300), sensor.draw_noise(700)]), drawn)


def test_draw_noise_without_noise_is_zeros_and_leaves_the_generator_alone():
    rng = np.random.default_rng(5)
    before = rng.bit_generator.state
    sensor = ForceSensor(bias=0.1, rng=rng)
    assert np.array_equal(sensor.draw_noise(10), np.zeros(10))
    sensor.measure(1.0, DT)
    assert rng.bit_generator.state == before  # as before the kernel: no draw without noise


def test_kernel_params_and_state_layout():
    sensor = ForceSensor(noise_std=0.2, bias=0.3, cutoff_hz=50.0, delay_steps=3)
    p = sensor.kernel_params()
    assert p.dtype == np.float64 and p.shape == (SENSOR_N_PARAMS,)
    assert list(p) == [0.3, 0.2, 50.0, 3.0]
    assert ForceSensor().kernel_params()[SENSOR_CUTOFF_HZ] == 0.0  # <= 0: no filter
    s = sensor.kernel_state()
    assert s.dtype == np.float64 and s.shape == (force_sensor_state_size(3),) == (8,)
    assert np.array_equal(s, np.zeros(8))
    assert s is not sensor.state
    p[0] = 99.0  # a copy: the sensor keeps its own parameters
    assert sensor.kernel_params()[0] == 0.3
    sensor.measure(2.0, DT)
    assert sensor.state[SENSOR_HAS_Y] == 1.0 and sensor.state[SENSOR_COUNT] == 1.0
    assert np.array_equal(sensor.kernel_state(), np.zeros(8))  # fresh, whatever the state


def test_kernel_honours_a_non_positive_cutoff_as_no_filter():
    p = np.array([0.0, 0.0, -1.0, 0.0])
    s = np.zeros(force_sensor_state_size(0))
    assert [force_sensor_measure(p, s, x, 0.0, DT) for x in (1.0, 5.0)] == [1.0, 5.0]


def test_kernel_uses_the_noise_draw_scaled_by_noise_std():
    p = np.array([0.5, 0.25, 0.0, 0.0])
    s = np.zeros(force_sensor_state_size(0))
    assert force_sensor_measure(p, s, 2.0, -1.2, DT) == 2.0 + 0.5 + 0.25 * -1.2
    p[1] = 0.0
    assert force_sensor_measure(p, s, 2.0, -1.2, DT) == 2.5  # no noise: the draw is ignored


def test_configuration_is_read_only():
    sensor = ForceSensor(bias=0.1)
    with pytest.raises(AttributeError):
        sensor.bias = 0.2


@pytest.mark.parametrize(
    ("kernel", "sig"),
    [
        (force_sensor_measure, FORCE_SENSOR_MEASURE_SIG),
        (force_sensor_reset, FORCE_SENSOR_RESET_SIG),
    ],
)
def test_kernels_are_allocation_free_and_python_uses_the_documented_types(kernel, sig):
    assert not allocates(kernel, sig)
    sensor = ForceSensor(noise_std=0.1, cutoff_hz=20.0, delay_steps=2)
    sensor.measure(1, 1)  # ints from Python still reach the float64 specialization
    sensor.reset()
    assert kernel.signatures == [sig.args]

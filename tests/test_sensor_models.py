"""Sensor models beyond the force sensor: encoder quantization and noise, differenced and
filtered velocity, the force sensor's own rate (sample-and-hold), their scenario fields, and
every registered controller running with every kind of sensor.

The math tests drive the sensor suite's compiled law (:func:`adcc.sensors.suite.sense`)
directly with a synthetic true Observation and check it against closed forms written here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcc.exceptions import ConfigError
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.sensors import ForceSensor
from adcc.sensors.encoders import Encoders, encoder_position
from adcc.sensors.suite import SensorSuite
from adcc.types import obs_fn, obs_force, obs_frame, observation_size
from conftest import designed_controllers, short_scenario

N = 2  # joints of the synthetic Observations
DT = 1.0e-3  # [s]


def true_obs(q, v, f=0.0, t=0.0) -> np.ndarray:
    """A flat true Observation of a 2-joint arm: q, q̇, a normal force f along world z."""
    o = np.zeros(observation_size(N))
    o[0] = t
    o[1 : 1 + N] = q
    o[1 + N : 1 + 2 * N] = v
    o[obs_force(N) + 2] = f
    o[obs_fn(N)] = f
    o[obs_frame(N) : obs_frame(N) + 9] = np.eye(3).ravel()
    return o


def run_suite(suite: SensorSuite, qs, vs=None, fs=None):
    """Feed the suite's law one true sample per row; returns (sensed obs (K, ·), codes (K,),
    signals (K, ·))."""
    qs = np.asarray(qs, float).reshape(len(qs), N)
    vs = np.zeros_like(qs) if vs is None else np.asarray(vs, float).reshape(qs.shape)
    fs = np.zeros(len(qs)) if fs is None else np.asarray(fs, float)
    suite.reset()
    noise = suite.draw_noise(len(qs))
    out = np.zeros((len(qs), observation_size(N)))
    sig = np.zeros((len(qs), suite.signal_size))
    codes = np.zeros(len(qs), dtype=int)
    for k in range(len(qs)):
        o = true_obs(qs[k], vs[k], fs[k], k * DT)
        codes[k] = suite.step_kernel(suite.params, suite.state, o, noise[k], DT, out[k], sig[k])
    return out, codes, sig


def encoder_suite(**kwargs) -> SensorSuite:
    rng = kwargs.pop("rng", np.random.default_rng(3))
    return SensorSuite(N, encoders=Encoders(N, rng=rng, **kwargs), dt=DT)


# ------------------------------------------------------------------------------ encoders


@pytest.mark.parametrize("resolution", [1e-4, 2 * math.pi / 4096, 0.013])
def test_quantization_error_is_at_most_half_a_step_and_readings_are_steps(resolution):
    q = np.random.default_rng(1).uniform(-3.0, 3.0, 5000)
    m = np.array([encoder_position(x, 0.0, 0.0, resolution) for x in q])
    err = m - q
    assert np.abs(err).max() <= resolution / 2 * (1 + 1e-9)
    assert np.abs(err).max() > 0.45 * resolution  # the bound is reached, not a smaller one
    steps = m / resolution
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-6)


def test_quantized_positions_in_the_suite_and_true_velocity_untouched():
    res = 1e-3
    suite = encoder_suite(resolution=res)
    q = np.random.default_rng(2).uniform(-1, 1, (50, N))
    v = np.random.default_rng(3).uniform(-1, 1, (50, N))
    out, codes, sig = run_suite(suite, q, v)
    assert (codes == 0).all()
    assert np.abs(out[:, 1 : 1 + N] - q).max() <= res / 2 * (1 + 1e-9)
    assert np.array_equal(out[:, 1 + N : 1 + 2 * N], v)  # velocity: true
    assert np.array_equal(suite.split_signals(sig)["q"], out[:, 1 : 1 + N])  # recorded as read
    assert "rejected" not in suite.signal_shapes()  # no encoder check asked for here


def test_encoder_noise_has_the_configured_statistics_and_is_seeded():
    std = np.array([2e-4, 1e-3])
    q0 = np.array([0.3, -1.2])
    K = 20000
    a, _, _ = run_suite(encoder_suite(noise_std=std), np.tile(q0, (K, 1)))
    b, _, _ = run_suite(encoder_suite(noise_std=std), np.tile(q0, (K, 1)))
    c, _, _ = run_suite(encoder_suite(noise_std=std, rng=np.random.default_rng(4)),
                        np.tile(q0, (K, 1)))  # fmt: skip
    e = a[:, 1 : 1 + N] - q0
    np.testing.assert_array_less(np.abs(e.mean(axis=0)), 5 * std / math.sqrt(K))
    np.testing.assert_array_less(np.abs(e.std(axis=0, ddof=1) - std), 5 * std / math.sqrt(2 * K))
    assert abs(np.corrcoef(e[:, 0], e[:, 1])[0, 1]) < 5 / math.sqrt(K)  # independent joints
    assert np.array_equal(a, b)  # same seed, same numbers
    assert not np.array_equal(a, c)


def test_differenced_velocity_is_the_difference_of_the_sensed_positions():
    suite = encoder_suite(noise_std=1e-4, resolution=1e-4, velocity="differenced")
    t = np.arange(300) * DT
    q = np.column_stack([0.4 * np.sin(3 * t), 0.2 * t])
    out, codes, _ = run_suite(suite, q, np.full_like(q, 99.0))  # the true q̇ is never read
    assert (codes == 0).all()
    qs, vs = out[:, 1 : 1 + N], out[:, 1 + N : 1 + 2 * N]
    assert np.array_equal(vs[0], np.zeros(N))  # no earlier sample
    np.testing.assert_allclose(vs[1:], np.diff(qs, axis=0) / DT, rtol=1e-12, atol=1e-9)
    true = np.column_stack([1.2 * np.cos(3 * t), np.full_like(t, 0.2)])
    assert np.abs(vs[1:] - true[1:]).max() > 0.05  # noise / T: differencing amplifies it


@pytest.mark.parametrize("cutoff", [5.0, 50.0, 300.0])
def test_filtered_velocity_step_response_is_the_closed_form(cutoff):
    """A velocity step c from the second sample on: y_k = c (1 − exp(−2π f_c k T))."""
    c = np.array([0.7, -0.3])
    k = np.arange(400)
    q = np.outer(k * DT, c)  # q_0 = 0, then a constant velocity c
    out, _, _ = run_suite(encoder_suite(velocity="differenced", velocity_cutoff_hz=cutoff), q)
    v = out[:, 1 + N : 1 + 2 * N]
    expected = np.outer(1.0 - np.exp(-2.0 * math.pi * cutoff * k * DT), c)
    np.testing.assert_allclose(v, expected, rtol=0, atol=1e-12)


def test_ideal_suite_reports_the_true_observation_exactly():
    suite = SensorSuite(N, dt=DT)
    assert suite.ideal
    rng = np.random.default_rng(6)
    q, v, f = rng.normal(size=(40, N)), rng.normal(size=(40, N)), rng.uniform(0, 20, 40)
    out, codes, _ = run_suite(suite, q, v, f)
    expected = np.array([true_obs(q[k], v[k], f[k], k * DT) for k in range(40)])
    assert (codes == 0).all()
    assert np.array_equal(out, expected)


# ------------------------------------------------------------------------------ force rate


@pytest.mark.parametrize("rate", [500.0, 250.0, 100.0])
def test_force_sensor_rate_samples_and_holds(rate):
    ratio = round(1000.0 / rate)
    suite = SensorSuite(N, dt=DT, force_rate=rate)
    f = np.random.default_rng(7).uniform(1.0, 20.0, 200)
    out, codes, sig = run_suite(suite, np.zeros((200, N)), fs=f)
    assert (codes == 0).all()
    fm = out[:, obs_fn(N)]
    k = np.arange(200)
    held = f[(k // ratio) * ratio]  # the last sample at a multiple of the ratio
    assert np.array_equal(fm, held)
    assert np.array_equal(sig[:, 0], fm)
    changes = np.flatnonzero(np.diff(fm)) + 1
    assert set(changes) <= set(range(0, 200, ratio)) and changes.size >= 200 // ratio - 2
    np.testing.assert_allclose(out[:, obs_force(N) + 2], fm, rtol=1e-12)  # vector follows


def test_force_rate_holds_the_filtered_delayed_reading():
    sensor = ForceSensor(bias=0.2, cutoff_hz=40.0, delay_steps=2)
    chain = ForceSensor(bias=0.2, cutoff_hz=40.0, delay_steps=2)
    suite = SensorSuite(N, force=sensor, dt=DT, force_rate=200.0)
    f = np.linspace(0.0, 10.0, 60)
    out, _, _ = run_suite(suite, np.zeros((60, N)), fs=f)
    at_rate = np.array([chain.measure(x, DT) for x in f])  # the chain runs at the control rate
    k = np.arange(60)
    np.testing.assert_allclose(out[:, obs_fn(N)], at_rate[(k // 5) * 5], rtol=0, atol=1e-12)


@pytest.mark.parametrize("rate", [300.0, 2000.0, 1000.0 / 3.5])
def test_force_rate_that_does_not_divide_the_control_rate_is_refused(rate):
    with pytest.raises(ConfigError) as exc:
        SensorSuite(N, dt=DT, force_rate=rate)
    assert exc.value.field == "sensors.force.rate"
    assert "divides the control rate 1000 Hz" in str(exc.value)


# ------------------------------------------------------------------------------ scenario fields


def _setup(edits, base="planar2-line-known-stiffness", duration=0.3):
    return build_setup(parse_scenario(short_scenario(base, edits, duration)))


@pytest.mark.parametrize(
    ("edits", "field"),
    [
        ({"sensors.encoders.resolution": -1e-3}, "sensors.encoders.resolution"),
        ({"sensors.encoders.noise_std": [1e-3, 1e-3, 1e-3]}, "sensors.encoders.noise_std"),
        ({"sensors.encoders.velocity": "estimated"}, "sensors.encoders.velocity"),
        ({"sensors.encoders.velocity_cutoff_hz": 50.0}, "sensors.encoders.velocity_cutoff_hz"),
        ({"sensors.encoders.velocity_cutoff_hz": 0.0}, "sensors.encoders.velocity_cutoff_hz"),
        ({"sensors.force.rate": 300.0}, "sensors.force.rate"),
        ({"sensors.force.rate": 0.0}, "sensors.force.rate"),
        ({"sensors.encoders.noise_std": 1e-3, "simulation.mode": "continuous"}, "sensors"),
    ],
)
def test_bad_sensor_fields_name_the_field(edits, field):
    with pytest.raises(ConfigError) as exc:
        _setup(edits)
    assert exc.value.field.startswith(field), exc.value
    assert "\n" not in str(exc.value)


def test_encoder_noise_has_its_own_stream_and_leaves_the_force_noise_alone():
    base = {"sensors.force.noise_std": 0.1}
    a = _setup(base).sensors
    b = _setup({**base, "sensors.encoders.noise_std": 1e-3}).sensors
    na, nb = a.draw_noise(500), b.draw_noise(500)
    assert np.array_equal(na[:, 0], nb[:, 0])  # the force noise is unchanged
    assert not na[:, 1:].any() and nb[:, 1:].std() > 0.5  # encoder noise only where asked
    assert not np.array_equal(nb[:, 0], nb[:, 1])  # and not the force stream again
    c = _setup({**base, "sensors.encoders.noise_std": 1e-3, "seed": 1}).sensors
    assert not np.array_equal(c.draw_noise(500)[:, 1:], nb[:, 1:])


# ------------------------------------------------------------------------------ every controller

SENSOR_KINDS = {
    "encoders": {"sensors.encoders": {"resolution": 2 * math.pi / 2**16, "noise_std": 2e-4}},
    "differenced": {"sensors.encoders": {"velocity": "differenced", "velocity_cutoff_hz": 150.0,
                                         "resolution": 2 * math.pi / 2**18}},
    "force": {"sensors.force": {"noise_std": 0.2, "bias": 0.1, "cutoff_hz": 100.0,
                                "delay_steps": 1, "rate": 250.0}},
}  # fmt: skip


def _low_pass(x: np.ndarray, cutoff_hz: float, dt: float, y0) -> np.ndarray:
    """y_k = y_{k−1} + a (x_k − y_{k−1}), a = 1 − exp(−2π f_c T), y_0 = y0 (rows: samples)."""
    a = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)
    y = np.array(x, dtype=float)
    y[0] = y0
    for k in range(1, len(x)):
        y[k] = y[k - 1] + a * (x[k] - y[k - 1])
    return y


def _sensed_by_the_equations(kind: str, rec, noise: np.ndarray):
    """What the controller should have read, from the true record and the noise the scenario's
    generators draw (q_m, q̇_m, f_m), by the equations of docs/practice.md and the sensor
    modules: q_m = r⌊(q + σw)/r + ½⌋; q̇_m the low-pass of (q_m,k − q_m,k−1)/T, 0 at k = 0;
    f_m the reading of f_n + b + σw through the low-pass (started on its first input), delayed
    by d samples (the first held) and held for m = control_rate / rate samples."""
    T = float(rec.t[1] - rec.t[0])
    cfg = SENSOR_KINDS[kind]
    if kind == "force":
        c = cfg["sensors.force"]
        x = rec.f_n + c["bias"] + c["noise_std"] * noise[:, 0]
        y = _low_pass(x, c["cutoff_hz"], T, x[0])
        d = c["delay_steps"]
        y = np.r_[np.full(d, y[0]), y[: y.size - d]]
        m = round(1.0 / (T * c["rate"]))
        return rec.q, rec.qdot, y[(np.arange(y.size) // m) * m]
    c = cfg["sensors.encoders"]
    std = c.get("noise_std", 0.0)
    r = c["resolution"]
    q_m = r * np.floor((rec.q + (std * noise[:, 1:] if std else 0.0)) / r + 0.5)
    if c.get("velocity") != "differenced":
        return q_m, rec.qdot, rec.f_n
    v = np.vstack([np.zeros((1, q_m.shape[1])), np.diff(q_m, axis=0) / T])
    return q_m, _low_pass(v, c["velocity_cutoff_hz"], T, 0.0), rec.f_n


@pytest.mark.parametrize("kind", sorted(SENSOR_KINDS))
@pytest.mark.parametrize("controller", designed_controllers())
def test_every_controller_reads_what_each_sensor_equation_gives(controller, kind):
    """In the closed loop of every controller, what the controller read (the suite's recorded
    q, q̇, f_n) is, to round-off, each sensor's equation applied to the true record with the
    noise the scenario's seeded generators draw (a fresh setup draws the same): a sensor that
    truncates instead of rounding, filters before the bias, delays by one sample too many or
    holds at the wrong rate fails here."""
    edits = {"controller.type": controller, **SENSOR_KINDS[kind]}
    rec = run_setup(_setup(edits, duration=0.4)).record
    assert rec.status == "ok", rec.reason
    noise = _setup(edits, duration=0.4).sensors.draw_noise(rec.t.size)
    q_m, v_m, f_m = _sensed_by_the_equations(kind, rec, noise)
    np.testing.assert_allclose(rec.signal("sensor.f_n"), f_m, rtol=0.0, atol=1e-12)
    if kind == "force":
        assert rec.signal("sensor.q") is None
    else:  # the controller really read imperfect positions
        np.testing.assert_allclose(rec.signal("sensor.q"), q_m, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(rec.signal("sensor.qdot"), v_m, rtol=0.0, atol=1e-9)
        assert np.abs(q_m - rec.q).max() > 0
    assert not rec.signal("sensor.flags").any()  # nothing here is a fault

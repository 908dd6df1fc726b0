"""Tests of adcc.tasks: force profiles, paths and their registries."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from adcc.exceptions import ConfigError
from adcc.tasks import (
    FORCE_PROFILES,
    PATHS,
    CirclePath,
    ConstantForce,
    ForceProfile,
    HoldPath,
    LinePath,
    Path,
    RampForce,
    SineForce,
    SinePath,
    StepsForce,
    make_force_profile,
    make_path,
)

DURATION = 3.0  # task duration [s] used by make_path

# One example per registered name (test_examples_cover_registries keeps this complete).
FORCE_EXAMPLES: dict[str, dict] = {
    "constant": {"value": 7.5},
    "ramp": {"start": 2.0, "end": 12.0, "duration": 1.5},
    "sine": {"mean": 10.0, "amplitude": 3.0, "period": 0.8},
    "steps": {"times": [0.0, 0.7, 1.6, 2.2], "values": [5.0, 15.0, 8.0, 20.0], "smoothing": 0.3},
}
PATH_EXAMPLES: list[tuple[str, dict]] = [
    ("hold", {"at": [0.1]}),
    ("hold", {"at": [0.1, -0.2]}),
    ("line", {"start": [0.0], "end": [0.3]}),
    ("line", {"start": [0.0, 0.1], "end": [0.3, -0.2]}),
    ("circle", {"center": [0.1, 0.2], "radius": 0.05, "period": 1.3}),
    ("sine", {"start": [-0.1], "end": [0.2], "amplitude": 0.02, "period": 0.7}),
    ("sine", {"start": [0.0, 0.0], "end": [0.3, 0.4], "amplitude": 0.03, "period": 0.9}),
]


def _force(name: str) -> ForceProfile:
    return make_force_profile(name, **FORCE_EXAMPLES[name])


def _path(name: str, params: dict) -> Path:
    return make_path(name, DURATION, **params)


def _times(n: int = 200, seed: int = 0) -> np.ndarray:
    """Random times covering before, during and after the transitions [s]."""
    return np.random.default_rng(seed).uniform(-0.5, DURATION + 1.0, n)


def _central(fun, t: float, h: float = 1e-6):
    return (np.asarray(fun(t + h)) - np.asarray(fun(t - h))) / (2.0 * h)


def test_examples_cover_registries():
    assert set(FORCE_EXAMPLES) == set(FORCE_PROFILES)
    assert {name for name, _ in PATH_EXAMPLES} == set(PATHS)
    assert FORCE_PROFILES == {
        "constant": ConstantForce,
        "ramp": RampForce,
        "sine": SineForce,
        "steps": StepsForce,
    }
    assert PATHS == {"hold": HoldPath, "line": LinePath, "circle": CirclePath, "sine": SinePath}


# --------------------------------------------------------------------------------------
# Generic properties of every force profile
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(FORCE_EXAMPLES))
def test_force_derivatives_match_finite_differences(name):
    f = _force(name)
    for t in _times(seed=1):
        d = f.compute_derivative(t)
        assert d == pytest.approx(float(_central(f.compute, t)), rel=1e-6, abs=1e-5)
        dd = f.compute_second_derivative(t)
        assert dd == pytest.approx(float(_central(f.compute_derivative, t)), rel=1e-5, abs=1e-3)


@pytest.mark.parametrize("name", sorted(FORCE_EXAMPLES))
def test_force_outputs_finite_positive_and_vectorised(name):
    f = _force(name)
    t = _times(seed=2)
    values = f.compute_array(t)
    assert values.shape == t.shape
    assert np.all(np.isfinite(values))
    assert np.all(values >= 0.0)
    scalar = np.array([f.compute(ti) for ti in t])
    np.testing.assert_allclose(values, scalar, rtol=0, atol=1e-12)
    deriv = np.array([f.compute_derivative(ti) for ti in t])
    np.testing.assert_allclose(f.compute_derivative_array(t), deriv, rtol=0, atol=1e-12)
    assert np.all(np.isfinite(deriv))
    assert isinstance(f.compute(0.3), float)
    assert isinstance(f.compute_derivative(0.3), float)
    assert f.compute_array(t.reshape(4, 50)).shape == (4, 50)


# --------------------------------------------------------------------------------------
# Generic properties of every path
# --------------------------------------------------------------------------------------
PATH_IDS = [f"{name}-{len(next(iter(p.values())))}d" for name, p in PATH_EXAMPLES]


@pytest.mark.parametrize(("name", "params"), PATH_EXAMPLES, ids=PATH_IDS)
def test_path_velocity_matches_finite_differences(name, params):
    path = _path(name, params)
    for t in _times(seed=3):
        np.testing.assert_allclose(
            path.compute_velocity(t), _central(path.compute, t), rtol=1e-6, atol=1e-7
        )
        np.testing.assert_allclose(
            path.compute_acceleration(t), _central(path.compute_velocity, t), rtol=1e-5, atol=1e-5
        )


@pytest.mark.parametrize(("name", "params"), PATH_EXAMPLES, ids=PATH_IDS)
def test_path_outputs_finite_and_vectorised(name, params):
    path = _path(name, params)
    dim = 2 if name == "circle" else len(next(iter(params.values())))
    assert path.dim == dim
    t = _times(seed=4)
    points = path.compute_array(t)
    assert points.shape == (t.size, dim)
    assert np.all(np.isfinite(points))
    np.testing.assert_allclose(points, [path.compute(ti) for ti in t], rtol=0, atol=1e-14)
    velocities = path.compute_velocity_array(t)
    assert velocities.shape == (t.size, dim)
    assert np.all(np.isfinite(velocities))
    np.testing.assert_allclose(
        velocities, [path.compute_velocity(ti) for ti in t], rtol=0, atol=1e-14
    )
    assert path.compute(0.4).shape == (dim,)
    assert path.compute_velocity(0.4).shape == (dim,)


# --------------------------------------------------------------------------------------
# Smooth transitions: ramp, steps, line
# --------------------------------------------------------------------------------------
def _second_fd_ratio(fun, t: float, t0: float, t1: float, h: float = 1e-6) -> float:
    """|Finite difference of the analytic derivative ``fun``| at ``t`` over its peak on [t0, t1].

    I.e. the second derivative at ``t`` relative to its largest value on the transition.
    """
    peak = max(float(np.max(np.abs(_central(fun, s, h)))) for s in np.linspace(t0, t1, 101))
    return float(np.max(np.abs(_central(fun, t, h)))) / peak


@pytest.mark.parametrize(("start", "end"), [(2.0, 12.0), (9.0, 0.5)])
def test_ramp_ends_and_monotone(start, end):
    duration = 1.5
    f = RampForce(start, end, duration)
    assert f.compute(0.0) == start
    assert f.compute(-1.0) == start
    assert f.compute(duration) == end
    assert f.compute(duration + 10.0) == end
    assert f.compute(duration / 2) == pytest.approx((start + end) / 2)
    for t in (0.0, duration):
        assert f.compute_derivative(t) == 0.0
        assert f.compute_second_derivative(t) == 0.0
        assert _second_fd_ratio(f.compute_derivative, t, 0.0, duration) < 1e-4
    inner = np.linspace(0.0, duration, 501)
    steps = np.diff(f.compute_array(inner)) * np.sign(end - start)
    assert np.all(steps > 0.0)
    assert np.max(np.abs(f.compute_derivative_array(inner))) > 0.0


def test_ramp_uses_quintic_smoothstep():
    f = RampForce(1.0, 11.0, 2.0)
    tau = 0.3
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    assert f.compute(tau * 2.0) == pytest.approx(1.0 + 10.0 * s)


def test_steps_levels_transitions_and_continuity():
    times, values, smoothing = [0.5, 1.0, 2.0, 2.5], [5.0, 15.0, 8.0, 20.0], 0.2
    f = StepsForce(times, values, smoothing)
    assert f.compute(-3.0) == values[0]
    assert f.compute(0.7) == values[0]
    assert f.compute(times[1]) == values[0]
    for k in range(1, len(times)):
        t0, t1 = times[k], times[k] + smoothing
        assert f.compute(t0) == values[k - 1]
        assert f.compute(t1) == values[k]
        assert f.compute(t1 + 0.01) == values[k]
        assert f.compute((t0 + t1) / 2) == pytest.approx((values[k - 1] + values[k]) / 2)
        for t in (t0, t1):
            assert f.compute_derivative(t) == 0.0
            assert _second_fd_ratio(f.compute_derivative, t, t0, t1) < 1e-4
        inner = np.linspace(t0, t1, 201)
        assert np.all(np.diff(f.compute_array(inner)) * np.sign(values[k] - values[k - 1]) > 0)
    assert f.compute(100.0) == values[-1]
    dt = 1e-4
    samples = f.compute_array(np.arange(-0.5, 3.5, dt))
    max_slope = 1.875 * np.max(np.abs(np.diff(values))) / smoothing  # max of ds/dτ is 15/8
    assert np.max(np.abs(np.diff(samples))) <= max_slope * dt * (1 + 1e-6)


def test_steps_single_level_is_constant():
    f = StepsForce([1.0], [4.0])
    np.testing.assert_array_equal(f.compute_array(np.linspace(-1.0, 5.0, 13)), 4.0)
    assert f.compute_derivative(1.0) == 0.0


def test_line_ends_and_monotone():
    start, end, duration = np.array([0.1, 0.5]), np.array([0.4, -0.1]), 2.0
    path = LinePath(start, end, duration)
    np.testing.assert_array_equal(path.compute(0.0), start)
    np.testing.assert_array_equal(path.compute(-1.0), start)
    np.testing.assert_array_equal(path.compute(duration), end)
    np.testing.assert_array_equal(path.compute(duration + 5.0), end)
    for t in (0.0, duration):
        np.testing.assert_array_equal(path.compute_velocity(t), 0.0)
        np.testing.assert_array_equal(path.compute_acceleration(t), 0.0)
        assert _second_fd_ratio(path.compute_velocity, t, 0.0, duration) < 1e-4
    inner = path.compute_array(np.linspace(0.0, duration, 301))
    direction = (end - start) / np.linalg.norm(end - start)
    progress = (inner - start) @ direction
    assert np.all(np.diff(progress) > 0.0)
    # stays on the segment
    residual = (inner - start) - np.outer(progress, direction)
    np.testing.assert_allclose(residual, 0.0, atol=1e-15)


# --------------------------------------------------------------------------------------
# Circle and sine paths
# --------------------------------------------------------------------------------------
def test_circle_radius_period_and_orientation():
    center, radius, period = np.array([0.1, -0.2]), 0.05, 1.3
    path = CirclePath(center, radius, period)
    t = _times(seed=5)
    points = path.compute_array(t)
    np.testing.assert_allclose(np.linalg.norm(points - center, axis=1), radius, rtol=1e-12)
    np.testing.assert_allclose(path.compute_array(t + period), points, atol=1e-12)
    np.testing.assert_allclose(path.compute(0.0), center + np.array([radius, 0.0]), atol=1e-15)
    np.testing.assert_allclose(
        path.compute(period / 4), center + np.array([0.0, radius]), atol=1e-15
    )
    np.testing.assert_allclose(
        path.compute(period / 2), center - np.array([radius, 0.0]), atol=1e-15
    )
    speed = np.linalg.norm(path.compute_velocity_array(t), axis=1)
    np.testing.assert_allclose(speed, 2 * math.pi * radius / period, rtol=1e-12)


def test_sine_path_2d_decomposition():
    start, end = np.array([0.1, 0.0]), np.array([0.4, 0.4])
    amplitude, period, duration = 0.02, 0.7, 2.5
    path = SinePath(start, end, amplitude, period, duration)
    line = LinePath(start, end, duration)
    direction = (end - start) / np.linalg.norm(end - start)
    normal = np.array([-direction[1], direction[0]])  # +90°
    t = _times(seed=6)
    offset = path.compute_array(t) - line.compute_array(t)
    np.testing.assert_allclose(offset @ direction, 0.0, atol=1e-15)
    np.testing.assert_allclose(
        offset @ normal, amplitude * np.sin(2 * np.pi * t / period), atol=1e-15
    )
    np.testing.assert_allclose(path.compute(0.0), start, atol=1e-15)


def test_sine_path_degenerate_and_1d():
    amplitude, period = 0.01, 0.5
    hold = SinePath([0.2, 0.3], [0.2, 0.3], amplitude, period, 1.0)
    t = period / 4
    np.testing.assert_allclose(hold.compute(t), [0.2, 0.3 + amplitude], atol=1e-15)
    flat = SinePath([0.0], [0.3], amplitude, period, 1.0)
    line = LinePath([0.0], [0.3], 1.0)
    times = _times(seed=7)
    np.testing.assert_allclose(
        flat.compute_array(times)[:, 0] - line.compute_array(times)[:, 0],
        amplitude * np.sin(2 * np.pi * times / period),
        atol=1e-15,
    )


def test_hold_path():
    path = HoldPath([0.3, -0.1])
    np.testing.assert_array_equal(path.compute_array(np.array([0.0, 1.0])), [[0.3, -0.1]] * 2)
    np.testing.assert_array_equal(path.compute_velocity(2.0), [0.0, 0.0])


# --------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------
BAD_CASES = [
    (lambda: ConstantForce(-1.0), "task.force.value"),
    (lambda: ConstantForce(float("nan")), "task.force.value"),
    (lambda: ConstantForce("5"), "task.force.value"),
    (lambda: RampForce(-0.1, 5.0, 1.0), "task.force.start"),
    (lambda: RampForce(1.0, -5.0, 1.0), "task.force.end"),
    (lambda: RampForce(1.0, 5.0, 0.0), "task.force.duration"),
    (lambda: RampForce(1.0, 5.0, float("inf")), "task.force.duration"),
    (lambda: SineForce(5.0, 5.1, 1.0), "task.force.amplitude"),
    (lambda: SineForce(5.0, -6.0, 1.0), "task.force.amplitude"),
    (lambda: SineForce(-5.0, 1.0, 1.0), "task.force.mean"),
    (lambda: SineForce(5.0, 1.0, 0.0), "task.force.period"),
    (lambda: SineForce(5.0, 1.0, -2.0), "task.force.period"),
    (lambda: StepsForce([0.0, 1.0], [5.0]), "task.force.values"),
    (lambda: StepsForce([], []), "task.force.times"),
    (lambda: StepsForce([0.0, 1.0, 1.0], [5.0, 6.0, 7.0]), "task.force.times"),
    (lambda: StepsForce([0.0, 2.0, 1.0], [5.0, 6.0, 7.0]), "task.force.times"),
    (lambda: StepsForce([0.0, 1.0], [5.0, -1.0]), "task.force.values"),
    (lambda: StepsForce([0.0, 1.0], [5.0, float("nan")]), "task.force.values"),
    (lambda: StepsForce([0.0, 1.0], [5.0, 6.0], smoothing=0.0), "task.force.smoothing"),
    (lambda: StepsForce([0.0, 1.0, 1.5], [5.0, 6.0, 7.0], smoothing=0.5), "task.force.smoothing"),
    (lambda: StepsForce(3.0, [5.0]), "task.force.times"),
    (lambda: HoldPath([]), "task.path.at"),
    (lambda: HoldPath([0.0, 1.0, 2.0]), "task.path.at"),
    (lambda: HoldPath([float("inf")]), "task.path.at"),
    (lambda: HoldPath(0.1), "task.path.at"),
    (lambda: LinePath([0.0], [0.1, 0.2], 1.0), "task.path.end"),
    (lambda: LinePath([0.0], [0.1], 0.0), "task.path.duration"),
    (lambda: LinePath([0.0], [float("nan")], 1.0), "task.path.end"),
    (lambda: CirclePath([0.0], 0.1, 1.0), "task.path.center"),
    (lambda: CirclePath([0.0, 0.0], 0.0, 1.0), "task.path.radius"),
    (lambda: CirclePath([0.0, 0.0], -0.1, 1.0), "task.path.radius"),
    (lambda: CirclePath([0.0, 0.0], 0.1, 0.0), "task.path.period"),
    (lambda: SinePath([0.0, 0.0], [0.1], 0.01, 1.0, 1.0), "task.path.end"),
    (lambda: SinePath([0.0], [0.1], 0.01, 0.0, 1.0), "task.path.period"),
    (lambda: SinePath([0.0], [0.1], 0.01, 1.0, -1.0), "task.path.duration"),
    (lambda: SinePath([0.0], [0.1], float("nan"), 1.0, 1.0), "task.path.amplitude"),
]


@pytest.mark.parametrize(("build", "field"), BAD_CASES)
def test_config_errors_name_the_field(build, field):
    with pytest.raises(ConfigError, match=rf"^{re.escape(field)}: ") as info:
        build()
    assert info.value.field == field


def test_registry_builds_and_passes_duration():
    f = make_force_profile("steps", times=[0.0, 1.0], values=[2.0, 4.0])
    assert isinstance(f, StepsForce)
    assert f.smoothing == 0.1
    line = make_path("line", 4.0, start=[0.0], end=[1.0])
    assert isinstance(line, LinePath)
    assert line.duration == 4.0
    sine = make_path("sine", 5.0, start=[0.0], end=[1.0], amplitude=0.1, period=1.0)
    assert sine.duration == 5.0
    circle = make_path("circle", 4.0, center=[0.0, 0.0], radius=0.1, period=2.0)
    assert isinstance(circle, CirclePath)
    assert isinstance(make_path("hold", 4.0, at=[0.2]), HoldPath)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: make_force_profile("square", value=1.0), "task.force.profile"),
        (lambda: make_force_profile(3, value=1.0), "task.force.profile"),
        (lambda: make_force_profile("constant", value=1.0, slope=2.0), "task.force.slope"),
        (lambda: make_force_profile("ramp", start=1.0, end=2.0), "task.force.duration"),
        (
            lambda: make_force_profile("sine", mean=1.0, amplitude=2.0, period=1.0),
            "task.force.amplitude",
        ),
        (lambda: make_path("spiral", 1.0, at=[0.0]), "task.path.profile"),
        (lambda: make_path("hold", 1.0, at=[0.0], speed=1.0), "task.path.speed"),
        (lambda: make_path("circle", 1.0, center=[0.0, 0.0], radius=0.1), "task.path.period"),
        (lambda: make_path("line", 0.0, start=[0.0], end=[1.0]), "task.path.duration"),
    ],
)
def test_registry_errors_name_the_field(build, field):
    with pytest.raises(ConfigError, match=rf"^{re.escape(field)}: ") as info:
        build()
    assert info.value.field == field


def test_registry_unknown_name_lists_choices():
    with pytest.raises(ConfigError) as info:
        make_force_profile("square")
    for name in FORCE_PROFILES:
        assert name in str(info.value)
    with pytest.raises(ConfigError) as info:
        make_path("spiral", 1.0)
    for name in PATHS:
        assert name in str(info.value)


def test_a_force_may_start_at_and_pass_through_zero():
    """The tool may start touching the surface and ramp up, or let go to 0 and come back."""
    ramp = RampForce(0.0, 10.0, 1.0)
    assert ramp.compute(0.0) == 0.0 and ramp.compute(2.0) == 10.0
    steps = StepsForce([0.0, 1.0, 2.0], [5.0, 0.0, 5.0], smoothing=0.2)
    assert steps.compute(1.5) == 0.0 and steps.compute(3.0) == 5.0
    sine = SineForce(5.0, 5.0, 1.0)
    assert sine.compute_array(np.linspace(0, 1, 101)).min() >= -1e-12
    assert ConstantForce(0.0).compute(1.0) == 0.0

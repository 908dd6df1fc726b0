"""Tests of the motion modification generator (3.33), its variants, and the stiffness patch."""

from __future__ import annotations

import math

import numpy as np
import pytest

import adcc.planning.generator as gm
from adcc._jit import jit
from adcc.exceptions import ConfigError
from adcc.planning.generator import (
    GENERATOR_N_PARAMS,
    GENERATOR_N_STATE,
    VARIANTS,
    MotionModificationGenerator,
    default_gain,
    generator_advance,
    generator_estimate_derivative,
    generator_rate,
    generator_reset,
    generator_stiffness_estimate,
    generator_update_estimate,
    predicted_residual,
)
from adcc.surfaces import PatchStiffness
from conftest import allocates

DT = 1.0e-3  # [s]
F_ND = 10.0  # [N]
STIFFNESSES = (1.0e2, 1.0e4, 1.0e6)  # [N/m]


def iterate_ideal_plant(gen: MotionModificationGenerator, k: float, steps: int, f_nd=F_ND):
    """Closed loop with exact position tracking, f_m = k δ_d; returns f_m − f_nd per step."""
    err = np.empty(steps)
    for i in range(steps):
        f_m = k * gen.depth
        gen.update_estimate(f_m, gen.depth, DT)
        rate = gen.compute_rate(f_nd, f_m)
        gen.advance(rate, DT)
        err[i] = k * gen.depth - f_nd
    return err


# ------------------------------------------------------------------------------ formulas


def test_variants_are_the_documented_three():
    assert set(VARIANTS) == {"paper", "integral", "estimated_stiffness"}


@pytest.mark.parametrize("variant", VARIANTS)
def test_each_variant_on_an_ideal_plant_is_the_geometric_sequence_of_its_recurrence(variant):
    """At random gains, stiffnesses and start depths, the sampled generator on a plant that
    tracks δ_d exactly (f_m = k δ_d) against the closed form of the linear recurrence its law
    gives, δ_j = δ* + (δ_0 − δ*) ρ^j (docs/derivation.md §10), not the law restated:

    * paper: ρ = 1 − T(λ_f + κ_f k), δ* = κ_f f_nd / (λ_f + κ_f k);
    * integral: ρ = 1 − T κ_f k, δ* = f_nd / k (λ_f plays no part);
    * estimated_stiffness with k̂_f held (no estimate update): ρ = 1 − T(αk/k̂ + λ_f),
      δ* = f_nd (α + λ_f) / (αk + λ_f k̂).

    A flipped sign, a dropped term or a swapped gain changes ρ or δ*."""
    rng = np.random.default_rng(VARIANTS.index(variant))
    for _ in range(20):
        lam = rng.uniform(0.1, 5.0)
        k = 10.0 ** rng.uniform(2.0, 5.0)
        f_nd = rng.uniform(1.0, 20.0)
        k_hat = k * rng.uniform(0.3, 3.0)
        if variant == "estimated_stiffness":
            gain = rng.uniform(1.0, 50.0)
            rho = 1.0 - DT * (gain * k / k_hat + lam)
            fixed = f_nd * (gain + lam) / (gain * k + lam * k_hat)
        else:
            gain = rng.uniform(0.05, 0.5) / (DT * k)  # κ_f k T in (0.05, 0.5): ρ in (0.5, 1)
            rho = 1.0 - DT * ((lam if variant == "paper" else 0.0) + gain * k)
            fixed = gain * f_nd / (lam + gain * k) if variant == "paper" else f_nd / k
        gen = MotionModificationGenerator(variant, lambda_f=lam, gain=gain, max_depth=10.0,
                                          stiffness_guess=k_hat)  # fmt: skip
        start = rng.uniform(-2.0, 2.0) * fixed
        gen.depth = start
        for j in range(1, 60):
            f_m = k * gen.depth
            gen.advance(gen.compute_rate(f_nd, f_m), DT)
            want = fixed + (start - fixed) * rho**j
            assert gen.depth == pytest.approx(want, rel=1e-9, abs=1e-15 * abs(fixed)), (j, variant)


def test_predicted_residual_closed_form():
    rng = np.random.default_rng(5)
    for _ in range(20):
        f, lam, g, k = (
            rng.uniform(1, 20),
            rng.uniform(0.1, 5),
            rng.uniform(1e-5, 1e-3),
            10 ** (rng.uniform(2, 6)),
        )
        assert predicted_residual(f, lam, g, k) == pytest.approx(
            -f * lam / (lam + g * k), rel=1e-12
        )
    assert predicted_residual(10.0, 1.0, 1e-4, 1e4) == pytest.approx(-5.0, rel=1e-12)


@pytest.mark.parametrize("variant", VARIANTS)
def test_default_gains_scale_with_the_period_and_respect_the_bounds(variant):
    g1, g2 = default_gain(variant, 1e-3), default_gain(variant, 2e-3)
    assert g1 > 0
    assert g2 == pytest.approx(g1 / 2, rel=1e-12)  # the loop gain per sample is fixed
    if variant == "estimated_stiffness":
        assert g1 * 1e-3 < 0.05  # α below the servo bandwidth 0.05/T
    else:
        assert g1 == pytest.approx(1e-4, rel=1e-12)  # κ_f = 1e-4 m/(N·s) at 1 kHz (docs)
        assert g1 * 1e-3 * 1.0e6 <= 0.1 + 1e-12  # T κ_f k_f ≤ 0.1 up to k_f = 1e6 N/m
    assert MotionModificationGenerator(variant, lambda_f=1.0).gain == g1


def test_reset_sets_depth_to_zero_and_estimate_to_the_guess():
    gen = MotionModificationGenerator("estimated_stiffness", stiffness_guess=3e3)
    assert gen.depth == 0.0
    assert gen.stiffness_estimate == pytest.approx(3e3, rel=1e-12)
    gen.depth = 0.01
    gen.update_estimate(100.0, 0.01, DT)
    assert gen.stiffness_estimate != pytest.approx(3e3, rel=1e-6)
    gen.reset()
    assert gen.depth == 0.0
    assert gen.stiffness_estimate == pytest.approx(3e3, rel=1e-12)


def test_advance_is_explicit_euler_and_clamped():
    gen = MotionModificationGenerator("paper", max_depth=0.01)
    gen.advance(2.0, 1e-3)
    assert gen.depth == pytest.approx(2e-3, rel=1e-12)
    gen.advance(100.0, 1e-3)
    assert gen.depth == 0.01
    gen.advance(-1000.0, 1e-3)
    assert gen.depth == -0.01


# ------------------------------------------------------------------------------ paper variant


@pytest.mark.parametrize("k", STIFFNESSES)
def test_paper_variant_with_default_gain_converges_to_the_closed_form_residual(k):
    gain = default_gain("paper", DT)
    lam = 1.0
    gen = MotionModificationGenerator("paper", lambda_f=lam, gain=gain)
    assert gen.gain == gain
    steps = math.ceil(25.0 / (DT * (lam + gain * k)))  # e^-25 of the initial error
    err = iterate_ideal_plant(gen, k, steps)
    expected = predicted_residual(F_ND, lam, gain, k)
    assert err[-1] == pytest.approx(expected, rel=1e-6)
    assert abs(gen.depth) < gen.max_depth  # the clamp played no part
    # monotone approach (0 < 1 − T(λ+κk) < 1): no overshoot with the default gain
    assert np.all(np.diff(err) >= -1e-12 * F_ND)


@pytest.mark.parametrize("factor", [0.9, 1.1])
def test_paper_variant_sampled_stability_bound_is_real(factor):
    k, lam = 1.0e6, 1.0
    bound = (2.0 / DT - lam) / k  # T (λ + κ k) = 2
    gen = MotionModificationGenerator("paper", lambda_f=lam, gain=factor * bound, max_depth=0.02)
    err = iterate_ideal_plant(gen, k, 3000)
    if factor < 1:
        assert err[-1] == pytest.approx(predicted_residual(F_ND, lam, factor * bound, k), abs=1e-6)
    else:  # grows until the clamp: a ±max_depth limit cycle
        tail = err[-20:]
        assert np.all(np.abs(tail) > 100 * F_ND)
        assert np.all(np.sign(tail[1:]) != np.sign(tail[:-1]))


@pytest.mark.parametrize("k", STIFFNESSES)
def test_paper_variant_gain_far_beyond_the_bound_does_not_converge(k):
    gain = 30 * 2.0 / (DT * k)
    max_depth = 100 * F_ND / k  # room to oscillate before the clamp
    gen = MotionModificationGenerator("paper", lambda_f=1.0, gain=gain, max_depth=max_depth)
    err = iterate_ideal_plant(gen, k, 500)
    tail = err[-50:]
    assert np.abs(tail).min() > 50 * F_ND  # grew to the clamp, never settles near f_nd
    assert np.all(np.sign(tail[1:]) != np.sign(tail[:-1]))  # period-2 oscillation


def test_thirty_times_the_default_gain_is_unstable_at_the_design_stiffness():
    k = 1.0e6
    gain = 30 * default_gain("paper", DT)  # T κ k = 3 > 2
    gen = MotionModificationGenerator("paper", lambda_f=1.0, gain=gain, max_depth=0.02)
    err = iterate_ideal_plant(gen, k, 500)
    assert np.abs(err[-50:]).min() > 0.5 * F_ND


# ------------------------------------------------------------------------------ integral variant


@pytest.mark.parametrize("k", [1.0e4, 1.0e6])
def test_integral_variant_converges_to_zero_force_error(k):
    gain = default_gain("integral", DT)
    gen = MotionModificationGenerator("integral", lambda_f=0.0, gain=gain)
    steps = math.ceil(25.0 / (DT * gain * k))
    err = iterate_ideal_plant(gen, k, steps)
    assert abs(err[-1]) < 1e-6 * F_ND
    assert gen.depth == pytest.approx(F_ND / k, rel=1e-6)


def test_integral_variant_ignores_lambda_f():
    a = MotionModificationGenerator("integral", lambda_f=0.0, gain=1e-4)
    b = MotionModificationGenerator("integral", lambda_f=5.0, gain=1e-4)
    a.depth = b.depth = 0.005
    assert a.compute_rate(10.0, 3.0) == b.compute_rate(10.0, 3.0)


def test_integral_anti_windup_stops_at_max_depth_when_contact_is_lost():
    gen = MotionModificationGenerator("integral", lambda_f=0.0, gain=1e-3, max_depth=0.01)
    depths = []
    for _ in range(3000):  # f_m = 0 forever: reaches the bound after 1000 steps
        gen.advance(gen.compute_rate(F_ND, 0.0), DT)
        depths.append(gen.depth)
    assert gen.depth == 0.01
    assert gen.compute_rate(F_ND, 0.0) == 0.0
    assert np.all(np.diff(depths) >= 0)
    # unwinds at once when the force comes back above f_nd
    assert gen.compute_rate(F_ND, 2 * F_ND) == pytest.approx(-1e-3 * F_ND, rel=1e-12)
    # and symmetric at the other bound
    gen.depth = -0.01
    assert gen.compute_rate(F_ND, 5 * F_ND) == 0.0
    assert gen.compute_rate(F_ND, 0.0) > 0


# ------------------------------------------------------------------------------ estimated stiffness


@pytest.mark.parametrize("k", STIFFNESSES)
def test_estimated_stiffness_converges_to_the_true_stiffness_and_zero_error(k):
    gen = MotionModificationGenerator(
        "estimated_stiffness",
        lambda_f=1.0,
        gain=default_gain("estimated_stiffness", DT),
        stiffness_guess=1.0e4,
        max_depth=0.5,  # δ = f_nd / k = 0.1 m for k = 1e2
    )
    err = iterate_ideal_plant(gen, k, 6000)
    assert gen.stiffness_estimate == pytest.approx(k, rel=1e-3)
    assert abs(err[-1]) < 1e-6 * F_ND
    assert gen.depth == pytest.approx(F_ND / k, rel=1e-6)


def test_estimated_stiffness_uses_the_default_alpha():
    gen = MotionModificationGenerator("estimated_stiffness")
    assert gen.gain == pytest.approx(default_gain("estimated_stiffness", 1e-3), rel=1e-12)


def test_update_estimate_ignores_samples_out_of_contact():
    gen = MotionModificationGenerator("estimated_stiffness", stiffness_guess=1e4, min_depth=1e-5)
    before = (gen.s_fd, gen.s_dd)
    gen.update_estimate(5.0, 0.5e-5, DT)  # depth < min_depth
    gen.update_estimate(0.0, 1e-3, DT)  # no force
    gen.update_estimate(-1.0, 1e-3, DT)  # negative force
    gen.update_estimate(5.0, -1e-3, DT)  # not in the surface
    assert (gen.s_fd, gen.s_dd) == before
    gen.update_estimate(5.0, 1e-3, DT)  # a valid sample moves the estimate toward 5e3
    assert gen.stiffness_estimate < 1e4


def test_update_estimate_only_for_the_estimated_variant():
    for variant in ("paper", "integral"):
        gen = MotionModificationGenerator(variant, lambda_f=1.0)
        before = gen.stiffness_estimate
        gen.update_estimate(5.0, 1e-3, DT)
        assert gen.stiffness_estimate == before


# ------------------------------------------------------------------------------ errors


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"variant": "derivative"}, "controller.generator.variant"),
        ({"variant": "paper", "lambda_f": 0.0}, "controller.generator.lambda_f"),
        ({"variant": "paper", "lambda_f": -1.0}, "controller.generator.lambda_f"),
        ({"variant": "integral", "lambda_f": -1.0}, "controller.generator.lambda_f"),
        ({"variant": "paper", "lambda_f": math.nan}, "controller.generator.lambda_f"),
        ({"variant": "paper", "lambda_f": math.inf}, "controller.generator.lambda_f"),
        ({"gain": 0.0}, "controller.generator.gain"),
        ({"gain": -1e-4}, "controller.generator.gain"),
        ({"gain": math.nan}, "controller.generator.gain"),
        ({"gain": math.inf}, "controller.generator.gain"),
        ({"max_depth": 0.0}, "controller.generator.max_depth"),
        ({"stiffness_guess": -1.0}, "controller.generator.stiffness_guess"),
        ({"estimator_time": 0.0}, "controller.generator.estimator_time"),
        ({"min_depth": math.nan}, "controller.generator.min_depth"),
    ],
)
def test_bad_generator_arguments_raise_config_error(kwargs, field):
    with pytest.raises(ConfigError) as exc:
        MotionModificationGenerator(**kwargs)
    assert exc.value.field == field
    assert field in str(exc.value)


@pytest.mark.parametrize("variant", ["integral", "estimated_stiffness"])
def test_zero_lambda_f_is_allowed_without_the_leak_term(variant):
    assert MotionModificationGenerator(variant, lambda_f=0.0).lambda_f == 0.0


# ------------------------------------------------------------------------------ stiffness patch


def _radial(patch: PatchStiffness, d: np.ndarray, angle: float = 0.7) -> np.ndarray:
    u = np.array([math.cos(angle), math.sin(angle)])
    return np.array([patch(patch.center + r * u) for r in d])


@pytest.mark.parametrize(("base", "inner"), [(2.0e4, 3.0e3), (1.0e3, 5.0e4)])
def test_patch_stiffness_inside_outside_and_smooth_ring(base, inner):
    patch = PatchStiffness(base, [0.05, -0.02], radius=0.015, stiffness=inner, blend=0.01)
    rng = np.random.default_rng(0)
    for _ in range(50):
        angle = rng.uniform(0, 2 * math.pi)
        assert _radial(patch, np.array([rng.uniform(0, 0.015)]), angle)[0] == inner
        assert _radial(patch, np.array([rng.uniform(0.02501, 1.0)]), angle)[0] == base
    assert patch([0.05, -0.02]) == inner
    assert patch([0.05 + 0.015, -0.02]) == inner  # radius belongs to the patch
    # across the ring: monotone from inner to base
    d = np.linspace(0.0, 0.04, 4001)
    k = _radial(patch, d)
    steps = np.diff(k) * np.sign(base - inner)
    assert np.all(steps >= -1e-9)
    mid = _radial(patch, np.array([0.015 + 0.005]))[0]
    assert mid == pytest.approx(0.5 * (base + inner), rel=1e-9)  # smoothstep symmetric
    # C¹: central finite-difference derivative is continuous and zero at both ring edges
    h = 1e-6
    for edge in (0.015, 0.025):
        for side in (-1, 1):
            r = edge + side * 5 * h
            dk = (_radial(patch, np.array([r + h]))[0] - _radial(patch, np.array([r - h]))[0]) / (
                2 * h
            )
            slope_scale = abs(base - inner) / 0.01
            assert abs(dk) < 1e-3 * slope_scale
    dk = np.gradient(k, d)
    max_slope = np.abs(dk).max()
    assert max_slope == pytest.approx(1.875 * abs(base - inner) / 0.01, rel=1e-2)
    assert np.abs(np.diff(dk)).max() < 0.01 * max_slope  # no jump in the derivative


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"center": [0.0, 0.0, 0.0]}, "surface.stiffness_patch.center"),
        ({"center": [math.nan, 0.0]}, "surface.stiffness_patch.center"),
        ({"radius": 0.0}, "surface.stiffness_patch.radius"),
        ({"radius": -0.01}, "surface.stiffness_patch.radius"),
        ({"stiffness": 0.0}, "surface.stiffness_patch.stiffness"),
        ({"stiffness": math.inf}, "surface.stiffness_patch.stiffness"),
        ({"blend": 0.0}, "surface.stiffness_patch.blend"),
        ({"blend": math.nan}, "surface.stiffness_patch.blend"),
    ],
)
def test_patch_stiffness_bad_values_raise_config_error(kwargs, field):
    args = {"base": 1e4, "center": [0.0, 0.0], "radius": 0.01, "stiffness": 3e3, "blend": 0.01}
    args.update(kwargs)
    with pytest.raises(ConfigError) as exc:
        PatchStiffness(**args)
    assert exc.value.field == field


@pytest.mark.parametrize("base", [0.0, -1.0e4, math.nan])
def test_patch_stiffness_bad_base_raises_config_error(base):
    with pytest.raises(ConfigError):
        PatchStiffness(base, [0.0, 0.0], radius=0.01, stiffness=3e3)


# ------------------------------------------------------------------------------ compiled kernels


class _ReferenceGenerator:
    """The generator's equations as the module docstring of adcc.planning.generator states
    them, written here in their own form (not the kernels' code): δ̇_d of the variant, zero
    where it would push |δ_d| past max_depth; δ_d ← clip(δ_d + T δ̇_d); the averages
    ⟨·⟩ ← (1 − a)⟨·⟩ + a x with a = 1 − e^(−T/τ) on samples in contact (f_m > f_c, δ ≥ δ_min)
    of estimated_stiffness; k̂_f = ⟨fδ⟩ / ⟨δ²⟩, started at the guess on δ_min."""

    def __init__(self, variant, lambda_f, gain, max_depth=0.02, stiffness_guess=1.0e4,
                 estimator_time=0.2, min_depth=1.0e-5, contact_force=0.2):  # fmt: skip
        self.contact_force = contact_force
        self.variant, self.lambda_f, self.gain = variant, lambda_f, gain
        self.max_depth, self.stiffness_guess = max_depth, stiffness_guess
        self.estimator_time, self.min_depth = estimator_time, min_depth
        self.depth = 0.0
        self.s_fd = self.stiffness_guess * self.min_depth**2
        self.s_dd = self.min_depth**2

    @property
    def stiffness_estimate(self):
        return self.s_fd / self.s_dd

    def compute_rate(self, f_nd, f_m):
        error = f_nd - f_m
        laws = {"paper": self.gain * error - self.lambda_f * self.depth,
                "integral": self.gain * error}  # fmt: skip
        rate = laws.get(self.variant)
        if rate is None:  # estimated_stiffness: α/k̂ on the error, λ_f towards f_nd/k̂
            k = self.stiffness_estimate
            rate = (self.gain * error + self.lambda_f * f_nd) / k - self.lambda_f * self.depth
        outward = math.copysign(1.0, rate) == math.copysign(1.0, self.depth)
        return 0.0 if abs(self.depth) >= self.max_depth and outward and rate != 0 else rate

    def update_estimate(self, f_m, depth_measured, dt):
        if self.variant == "estimated_stiffness" and depth_measured >= self.min_depth \
                and f_m > self.contact_force:  # fmt: skip
            a = -math.expm1(-dt / self.estimator_time)
            self.s_fd = (1.0 - a) * self.s_fd + a * f_m * depth_measured
            self.s_dd = (1.0 - a) * self.s_dd + a * depth_measured**2

    def advance(self, rate, dt):
        self.depth = float(np.clip(self.depth + dt * rate, -self.max_depth, self.max_depth))


def _noisy_plant_run(gen, k: float, steps: int, seed: int):
    """Closed loop with a noisy force and a lagging depth; returns the per-step records."""
    rng = np.random.default_rng(seed)
    out = np.empty((steps, 4))
    depth = 0.0
    for i in range(steps):
        depth += 0.3 * (gen.depth - depth)  # the servo lags δ_d
        f_m = max(k * depth, 0.0) + float(rng.normal(0.0, 0.05))
        gen.update_estimate(f_m, depth, DT)
        rate = gen.compute_rate(F_ND, f_m)
        gen.advance(rate, DT)
        out[i] = rate, gen.depth, gen.s_fd, gen.s_dd
    return out


CASES = [
    ("paper", {"lambda_f": 1.0}),
    ("paper", {"lambda_f": 3.0, "gain": 2e-3, "max_depth": 1e-3}),  # reaches the clamp
    ("integral", {"lambda_f": 0.0}),
    ("integral", {"lambda_f": 0.0, "gain": 5e-3, "max_depth": 2e-3}),
    ("estimated_stiffness", {"lambda_f": 1.0}),
    ("estimated_stiffness", {"lambda_f": 0.0, "stiffness_guess": 3e3, "estimator_time": 0.05}),
]


@pytest.mark.parametrize(("variant", "kwargs"), CASES)
@pytest.mark.parametrize("k", [1.0e3, 1.0e5])
def test_generator_follows_its_equations_in_a_noisy_lagging_loop(variant, kwargs, k):
    """3000 steps with a noisy force and a lagging depth (the clamp and the estimator reached),
    against the equations in their own form (round-off differs, so to 1e-9, not bit for
    bit)."""
    kw = dict(kwargs)
    kw.setdefault("gain", default_gain(variant, DT))
    new = MotionModificationGenerator(variant, **kw)
    ref = _ReferenceGenerator(variant, **kw)
    got, want = _noisy_plant_run(new, k, 3000, 1), _noisy_plant_run(ref, k, 3000, 1)
    scale = np.abs(want).max(axis=0)
    for column in range(4):
        np.testing.assert_allclose(got[:, column], want[:, column], rtol=0,
                                   atol=1e-9 * scale[column] + 1e-300)  # fmt: skip
    assert new.stiffness_estimate == pytest.approx(ref.stiffness_estimate, rel=1e-9)


@jit
def _compiled_run(p, s, k, f_nd, dt, steps, out, dstate):
    """A compiled caller: proves every kernel runs in nopython mode from numba code."""
    generator_reset(p, s)
    for i in range(steps):
        f_m = k * s[0]
        generator_estimate_derivative(p, s, f_m, s[0], dstate[i])
        generator_update_estimate(p, s, f_m, s[0], dt)
        rate = generator_rate(p, s, f_nd, f_m)
        generator_advance(p, s, rate, dt)
        out[i, 0] = rate
        out[i, 1] = s[0]
        out[i, 2] = generator_stiffness_estimate(p, s)


@pytest.mark.parametrize("variant", VARIANTS)
def test_contract_the_kernels_run_from_compiled_code_as_the_methods_call_them(variant):
    k, steps = 2.0e4, 2000
    gen = MotionModificationGenerator(variant, lambda_f=1.0, gain=default_gain(variant, DT))
    p = gen.kernel_params()
    s = gen.kernel_state()
    out, dstate = np.empty((steps, 3)), np.empty((steps, 2))
    _compiled_run(p, s, k, F_ND, DT, steps, out, dstate)
    gen.depth = 0.7  # reset must bring everything back
    gen.reset()
    for i in range(steps):
        f_m = k * gen.depth
        assert np.array_equal(gen.estimate_derivative(f_m, gen.depth), dstate[i])
        gen.update_estimate(f_m, gen.depth, DT)
        rate = gen.compute_rate(F_ND, f_m)
        gen.advance(rate, DT)
        assert (rate, gen.depth, gen.stiffness_estimate) == tuple(out[i])
    assert np.array_equal(gen.state, s)


@pytest.mark.parametrize("variant", VARIANTS)
def test_estimate_derivative_is_the_limit_of_the_sampled_update(variant):
    """The continuous law is d/dt of the sampled one: (update over dt − state)/dt → the
    derivative as dt → 0 (a = 1 − e^(−dt/τ) ≈ dt/τ, so the difference is O(dt/τ)); zero where
    the sampled update ignores the sample (out of contact, too shallow, another variant)."""
    rng = np.random.default_rng(17)
    gen = MotionModificationGenerator(variant, lambda_f=1.0, min_depth=1e-4, estimator_time=0.3)
    dt = 1e-8
    for _ in range(200):
        s_fd, s_dd = rng.uniform(1e-6, 1e-2), rng.uniform(1e-10, 1e-5)
        f_m = rng.choice([rng.uniform(0.5, 30.0), 0.0, -1.0])
        depth = rng.choice([rng.uniform(1e-4, 1e-2), 5e-5, -1e-3])
        gen.s_fd, gen.s_dd = s_fd, s_dd
        derivative = gen.estimate_derivative(f_m, depth)
        gen.update_estimate(f_m, depth, dt)
        difference = np.array([gen.s_fd - s_fd, gen.s_dd - s_dd]) / dt
        np.testing.assert_allclose(derivative, difference, rtol=1e-6,
                                   atol=1e-6 * np.abs(derivative).max() + 1e-300)  # fmt: skip
        if variant != "estimated_stiffness" or depth < 1e-4 or f_m <= 0:
            assert np.array_equal(derivative, [0.0, 0.0])


def test_kernel_params_and_state_layout():
    gen = MotionModificationGenerator("estimated_stiffness", lambda_f=0.5, gain=20.0,
                                      max_depth=0.03, stiffness_guess=5e3,
                                      estimator_time=0.1, min_depth=2e-5)  # fmt: skip
    p = gen.kernel_params()
    assert p.dtype == np.float64 and p.shape == (GENERATOR_N_PARAMS,)
    assert list(p) == [2.0, 0.5, 20.0, 0.03, 5e3, 0.1, 2e-5, 0.2, 1.0]  # f_c, f_s defaults
    assert [MotionModificationGenerator(v).kernel_params()[0] for v in VARIANTS] == [0, 1, 2]
    p[1] = 99.0  # a copy
    assert gen.lambda_f == 0.5
    assert gen.state.dtype == np.float64 and gen.state.shape == (GENERATOR_N_STATE,)
    assert list(gen.state) == [0.0, 5e3 * 2e-5 * 2e-5, 2e-5 * 2e-5]
    assert np.array_equal(gen.kernel_state(), gen.state) and gen.kernel_state() is not gen.state


def test_depth_and_averages_are_views_of_the_state_array():
    gen = MotionModificationGenerator("estimated_stiffness")
    state = gen.state
    gen.depth, gen.s_fd, gen.s_dd = 0.004, 2.0, 3e-4
    assert list(state) == [0.004, 2.0, 3e-4]
    state[0] = -0.001
    assert gen.depth == -0.001 and isinstance(gen.depth, float)
    gen.reset()
    assert gen.state is state  # reset writes in place (a compiled loop may hold the array)
    assert state[0] == 0.0


def test_generator_configuration_is_read_only():
    gen = MotionModificationGenerator("paper")
    with pytest.raises(AttributeError):
        gen.gain = 1.0


@pytest.mark.parametrize(
    ("kernel", "sig"),
    [
        (generator_reset, gm.GENERATOR_RESET_SIG),
        (generator_rate, gm.GENERATOR_RATE_SIG),
        (generator_update_estimate, gm.GENERATOR_UPDATE_ESTIMATE_SIG),
        (generator_advance, gm.GENERATOR_ADVANCE_SIG),
        (generator_estimate_derivative, gm.GENERATOR_ESTIMATE_DERIVATIVE_SIG),
        (generator_stiffness_estimate, gm.GENERATOR_STIFFNESS_ESTIMATE_SIG),
    ],
)
def test_generator_kernels_are_allocation_free_and_python_uses_the_documented_types(kernel, sig):
    assert not allocates(kernel, sig)
    gen = MotionModificationGenerator("estimated_stiffness", lambda_f=1)
    gen.update_estimate(3, 1, 1)  # ints from Python still reach the float64 specialization
    gen.advance(gen.compute_rate(10, 3), 1)
    gen.estimate_derivative(3, 1)
    gen.reset()
    assert gen.stiffness_estimate > 0
    assert kernel.signatures == [sig.args]


@pytest.mark.parametrize("variant", ["integral", "estimated_stiffness"])
def test_after_a_loss_the_depth_goes_at_most_the_search_force_deeper(variant):
    """The no-contact rule (module docstring): lost under a wanted force, δ_d may go f_s / k̂_f
    deeper than at the last contact (k̂_f: the estimate, or the guess for the others) and no
    deeper, within one step; contact again ends the hold; after a wanted zero force the
    generator seeks the surface instead (the depth runs on)."""
    k_hat, f_s = 2.0e4, 1.5
    gen = MotionModificationGenerator(variant, lambda_f=0.0, gain=default_gain(variant, DT),
                                      stiffness_guess=k_hat, search_force=f_s)  # fmt: skip
    assert gen.stiffness_estimate == pytest.approx(k_hat)
    gen.depth = 1.0e-3
    gen.update_contact(F_ND, F_ND)  # in contact at δ_c = 1 mm
    assert not gen.holding

    def lose(steps: int) -> float:
        deepest = gen.depth
        for _ in range(steps):
            gen.update_contact(F_ND, 0.0)
            rate = gen.hold(gen.compute_rate(F_ND, 0.0))
            step = DT * rate
            gen.advance(rate, DT)
            deepest = max(deepest, gen.depth)
        return deepest, step

    deepest, last = lose(3000)
    assert gen.holding and last == 0.0  # held: no longer moving
    bound = 1.0e-3 + f_s / k_hat
    assert bound <= deepest <= bound + DT * default_gain(variant, DT) * F_ND * (
        1.0 if variant == "integral" else 1.0 / k_hat) + 1e-12  # fmt: skip
    gen.update_contact(F_ND, F_ND)  # contact again: the hold ends
    assert not gen.holding
    gen.update_contact(0.0, 0.0)  # a wanted zero force: a planned loss, no hold
    gen.update_contact(F_ND, 0.0)  # the force comes back before the surface: seek
    assert not gen.holding
    deepest, _ = lose(3000)
    assert deepest > 2.0 * bound

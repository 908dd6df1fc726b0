"""Robust adaptation under sensor noise (issue #9 item 4; docs/derivation.md §6.5, (S10)).

The adaptation's drive is never negative, so noise that carries |z| past the floored layer only
ever pushes β̂ and d̂ up. The noise dead zone Δ_i, sized from joint i's own encoder, keeps noise
alone from adapting, and the bumpless start leaves Δ_i of headroom in the layer. These tests
check the law and its sizing against independent formulas and a seeded Monte Carlo, and, in
closed loop, that noisy runs keep the estimates and the layer width ε_eff put, while noise-free
runs are unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adcc.controllers import adaptive_law as law
from adcc.controllers import default_gains
from adcc.controllers.gains import bumpless_start, noise_dead_zone
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
ROUGH = np.array([1.1, 2.7, 0.9, 0.25, 0.25, 0.02])
RATED = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
T = 1.0e-3
#: A task length [s] for tests that only build a setup (its gains): short, and resolved by
#: the default plan (at least three samples of its 10 cm line).
BUILD_ONLY = 0.02
ENCODERS = {"noise_std": 1.0e-4, "velocity": "differenced"}  # a coarse encoder [rad]


def _scenario(name: str, duration: float, **updates):
    data = load_yaml((SCENARIOS / f"{name}.yaml").read_text())
    data["task"]["duration"] = duration
    return parse_scenario(merge_updates(data, updates))


def _eps_eff(rec, gains):
    return np.maximum(rec.signals["adaptive.epsilon"],
                      rec.signals["adaptive.rho"] ** 2 / gains.gain_limit[None])  # fmt: skip


def test_the_drive_is_zero_inside_layer_plus_dead_zone_and_the_distance_outside():
    """(S10): |z|_Φ,Δ = max(|z| − ρ̂/k_max − Δ, 0), symmetric in z; Δ = 0 is (S9)."""
    rho, k_max, dz = 3.0, 1000.0, 2.0e-3
    edge = rho / k_max + dz
    for z in (0.0, 0.5 * edge, -edge, edge * (1 - 1e-12)):
        assert law.compute_adaptation_drive(z, rho, k_max, dz) == 0.0
    for z in (1.5 * edge, -3.0 * edge):
        assert law.compute_adaptation_drive(z, rho, k_max, dz) == pytest.approx(abs(z) - edge)
    assert law.compute_adaptation_drive(0.004, rho, k_max, 0.0) == pytest.approx(0.001)


def test_inside_the_dead_zone_only_the_leakage_moves_the_estimates():
    """A joint whose |z| is outside the layer but inside Δ does not adapt (only σ acts), and
    with Δ = 0 the same z does adapt: the dead zone is what stops noise-driven growth."""
    g = default_gains(ROUGH, RATED, T)
    for dz, adapts in ((0.01, False), (0.0, True)):
        p = law.pack_joint_params(g.for_joint(1) | {"dead_zone": dz})
        assert p[30] == dz
        js = np.array([20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.15, 0.0])
        rho = law.compute_rho(js[0:3], js[3:6], 0.3, 0.0, 0.3, 0.0)
        z = rho / g.gain_limit[1] + 0.5 * 0.01  # outside the layer, inside Δ = 0.01 rad
        ds = np.full(law.JOINT_STATE, np.nan)
        law.joint_rates(p, js, 0.3 + z, 0.0, 0.3, 0.0, z, rho, False, ds)
        leak = -g.sigma[1] * (js[0:3] - g.beta0[1])
        assert (not np.allclose(ds[0:3], leak)) == adapts
        if not adapts:
            np.testing.assert_allclose(ds[0:6], np.r_[leak, np.zeros(3)], atol=1e-15)


@pytest.mark.parametrize("cutoff", [None, 100.0, 20.0])
def test_the_dead_zone_bounds_the_noise_a_joint_puts_on_z(cutoff):
    """Δ/3 is an upper bound on the std of z's noise from the encoder (positions with noise
    and quantization, velocity differenced and low-passed), within a factor 1.5: seeded Monte
    Carlo of the drive's own arithmetic."""
    rng = np.random.default_rng(7)
    sq, r, gamma, N = 1.0e-4, 5.0e-5, 0.04, 200_000
    q = 0.3 + sq * rng.standard_normal(N)
    q = r * np.floor(q / r + 0.5) - 0.3  # quantized noise around 0
    v = np.diff(q, prepend=q[0]) / T
    if cutoff:
        a = 1.0 - np.exp(-2 * np.pi * cutoff * T)
        y = np.zeros(N)
        for k in range(1, N):
            y[k] = y[k - 1] + a * (v[k] - y[k - 1])
        v = y
    std_z = np.std((q + gamma * v)[100:])
    dz = noise_dead_zone(gamma, T, sq, r, "differenced", cutoff)
    assert std_z <= dz / 3.0 <= 1.5 * std_z
    assert noise_dead_zone(gamma, T, 0.0, 0.0, "differenced", cutoff) == 0.0  # ideal: none
    assert noise_dead_zone(gamma, T, sq, 0.0, "true") == pytest.approx(3 * sq)  # no velocity


def test_the_bumpless_start_leaves_the_dead_zone_as_headroom():
    """ρ̂(t0) = |τ_h| + min(k_max Δ, ½(τ_r − |τ_h|)): the holding point z = τ_h/k_max sits Δ
    inside the layer, never closer than halfway to the projection bound (joint 1 here), and
    the first torque is still the holding torque."""
    from adcc.controllers import AdaptiveDecentralizedController
    from adcc.controllers.gains import AdaptiveGains

    g = default_gains(ROUGH, RATED, T)
    fields = {f: getattr(g, f) for f in g.__dataclass_fields__}
    dz = np.array([0.1, 2.0e-3, 2.0e-3, 2.0e-3, 2.0e-3, 2.0e-3])
    tau_h = np.array([5.0, -30.0, 10.0, 1.0, -0.5, 0.05])
    g0 = bumpless_start(g, tau_h)
    gd = bumpless_start(AdaptiveGains(**(fields | {"dead_zone": dz})), tau_h)
    head = np.minimum(g.gain_limit * dz, 0.5 * (RATED - np.abs(tau_h)))
    assert head[0] == 0.5 * (150.0 - 5.0) and head[1] == g.gain_limit[1] * dz[1]
    want = np.maximum(np.abs(tau_h) + head, g0.beta0[:, 0])
    np.testing.assert_allclose(gd.beta0[:, 0], want)
    assert (gd.beta0[:, 0] <= 0.5 * (RATED + np.abs(tau_h)) + 1e-12).all()
    assert (gd.beta0[:, 0] > g0.beta0[:, 0]).any()
    tau0 = AdaptiveDecentralizedController(gd).compute_initial_torque()
    np.testing.assert_allclose(tau0, tau_h, rtol=1e-12)


def test_scenario_sizes_the_dead_zone_from_each_joints_encoder():
    """``dead_zone: auto`` (the default): 0 with ideal encoders, noise_dead_zone of the
    encoder spec otherwise; a number overrides; the pure law has none."""
    quiet = build_setup(_scenario("planar2-line-known-stiffness", BUILD_ONLY)).controller.gains
    assert (quiet.dead_zone == 0.0).all()
    enc = {"noise_std": [1e-4, 2e-4], "velocity": "differenced", "velocity_cutoff_hz": 100.0}
    noisy = build_setup(_scenario("planar2-line-known-stiffness", BUILD_ONLY,
                                  sensors={"encoders": enc})).controller.gains  # fmt: skip
    want = noise_dead_zone(noisy.gamma, T, np.array([1e-4, 2e-4]), 0.0, "differenced", 100.0)
    np.testing.assert_allclose(noisy.dead_zone, want)
    assert noisy.dead_zone[1] > noisy.dead_zone[0] > 0
    auto = build_setup(
        _scenario(
            "planar2-line-known-stiffness",
            BUILD_ONLY,
            sensors={"encoders": enc},
            controller={"gains": {"dead_zone": "auto"}},
        )
    ).controller.gains
    np.testing.assert_array_equal(auto.dead_zone, noisy.dead_zone)  # written out: the same
    fixed = build_setup(
        _scenario(
            "planar2-line-known-stiffness",
            BUILD_ONLY,
            sensors={"encoders": enc},
            controller={"gains": {"dead_zone": 0.0}},
        )
    ).controller.gains
    assert (fixed.dead_zone == 0.0).all()
    assert (fixed.beta0[:, 0] < noisy.beta0[:, 0]).all()  # no headroom without Δ


NOISE = {"force": {"noise_std": 0.5}, "encoders": ENCODERS}  # [N], the coarse encoder
LONG = 120.0  # [s]


def _history(name: str, duration: float, sensors: dict | None, dead_zone=None) -> dict:
    """Estimates as fractions of their bounds (t, 6n), ε_eff (t, n) and the final errors."""
    upd = {} if sensors is None else {"sensors": sensors}
    if dead_zone is not None:
        upd["controller"] = {"gains": {"dead_zone": dead_zone}}
    setup = build_setup(_scenario(name, duration, **upd))
    res = run_setup(setup)
    rec, g = res.record, setup.controller.gains
    n_t = len(rec.t)
    beta = (rec.signals["adaptive.beta_hat"] / g.upper_beta).reshape(n_t, -1)
    d_hat = (rec.signals["adaptive.d_hat"] / g.upper_d).reshape(n_t, -1)
    frac = np.concatenate([beta, d_hat], axis=1)
    return {"t": rec.t, "frac": frac, "eps": _eps_eff(rec, g), "f_n": rec.f_n.copy(),
            "force": res.metrics["force_final_error"],
            "position": res.metrics["position_final_error"], "dead_zone": g.dead_zone}  # fmt: skip


@pytest.fixture(scope="module")
def noisy_ur5():
    """120 s of the unknown-stiffness UR5 with 0.5 N force noise and the coarse encoder, with
    the default dead zone and without it (today's law before (S10))."""
    return {label: _history("ur5-plane-unknown-stiffness", LONG, NOISE, dz)
            for label, dz in (("on", None), ("off", 0.0))}  # fmt: skip


def test_a_long_noisy_run_keeps_estimates_and_layer_width_put(noisy_ur5):
    """With Δ (default): over the last half every β̂, d̂ component stays below 0.6 of its
    projection bound and moves by less than 1e-3 of it, ε_eff stays within 1 % of its value at
    t0, and the final errors are those of the law without Δ (within 0.05 N, 5 µm)."""
    on, off = noisy_ur5["on"], noisy_ur5["off"]
    assert (on["dead_zone"] > 0).all()
    half = on["t"] >= 0.5 * LONG
    frac = on["frac"][half]
    assert frac.max() < 0.6 and frac.min() >= 0.0
    assert np.abs(frac - frac[0]).max() < 1.0e-3
    assert (on["eps"][half] <= 1.01 * on["eps"][0]).all()
    assert on["force"] < off["force"] + 0.05 and on["position"] < off["position"] + 5.0e-6
    assert on["force"] < 0.5  # [N] of 10–15 N wanted, under 0.5 N of force noise


def test_without_the_dead_zone_noise_pumps_the_estimates_and_the_layer(noisy_ur5):
    """The ablation: the same run with Δ = 0 adapts on noise alone: estimates keep rising over
    the last half and ε_eff ends more than twice its start (not at the bounds: (S9) and the
    leakage hold them, docs/adaptation.md)."""
    off = noisy_ur5["off"]
    half = off["t"] >= 0.5 * LONG
    assert (off["frac"][-1] - off["frac"][half][0]).max() > 2.0e-3
    assert (off["eps"][-1] > 2.0 * off["eps"][0]).any()
    assert off["frac"].max() < 0.6  # bounded, but by the leakage, not by design


def test_force_noise_alone_does_not_move_the_estimates():
    """The case of the issue (0.5 N of force noise, ideal encoders, 120 s): the reference's
    noise stays inside the floored layer: no estimate moves by 1e-3 of its bound (5e-5 in
    the step and patch transients), ε_eff is
    constant (the growth the issue measured came from the law before (S9))."""
    h = _history("ur5-plane-unknown-stiffness", LONG, {"force": {"noise_std": 0.5}})
    assert (h["dead_zone"] == 0).all()
    assert np.abs(h["frac"] - h["frac"][0]).max() < 1.0e-3
    assert np.abs(h["eps"] / h["eps"][0] - 1.0).max() < 0.02
    assert h["force"] < 0.1


def test_without_noise_the_dead_zone_costs_no_accuracy():
    """Noise-free, the default Δ is 0: the run is bit-identical to ``dead_zone: 0``. Where
    adaptation must act (3 kg picked up at 4 s), a coarse encoder's Δ (0.017 rad) and its
    headroom change the final force error by less than 0.02 N."""
    name = "ur5-plane-payload-pickup"
    default = _history(name, 8.0, None)
    zero = _history(name, 8.0, None, 0.0)
    np.testing.assert_array_equal(default["f_n"], zero["f_n"])
    dz = float(noise_dead_zone(0.04, T, ENCODERS["noise_std"], 0.0, "differenced"))
    wide = _history(name, 8.0, None, dz)
    assert abs(wide["force"] - zero["force"]) < 0.02 and wide["force"] < 0.2


def test_the_dead_zone_and_the_start_follow_the_gains_the_user_sets():
    """Δ = 3σ_z with the γ in use (here overridden), σ_z = σ_p + γσ_v, σ_p = σ_q (no
    quantization), σ_v = σ_p·√(2α²/(2 − α))/T for a differenced velocity low-passed with
    α = 1 − e^(−2π f_c T) (derivation §6.5, written out here); and with an overridden k_max the
    start is still bumpless: the first torque is the torque the drives hold."""
    from adcc.controllers import AdaptiveDecentralizedController

    sq, fc, gamma = 1.0e-4, 100.0, 0.2
    enc = {"noise_std": sq, "velocity": "differenced", "velocity_cutoff_hz": fc}
    setup = build_setup(
        _scenario(
            "planar2-line-known-stiffness",
            BUILD_ONLY,
            sensors={"encoders": enc},
            controller={"gains": {"gamma": gamma, "gain_limit": 1000.0}},
        )
    )
    g = setup.controller.gains
    assert np.all(g.gamma == gamma) and np.all(g.gain_limit == 1000.0)
    a = 1.0 - np.exp(-2.0 * np.pi * fc * T)
    sigma_z = sq + gamma * sq * np.sqrt(2.0 * a * a / (2.0 - a)) / T
    np.testing.assert_allclose(g.dead_zone, 3.0 * sigma_z, rtol=1e-12)
    tau0 = AdaptiveDecentralizedController(g).compute_initial_torque()
    np.testing.assert_allclose(tau0, setup.engine.holding_torque(setup.q0), rtol=1e-9,
                               atol=1e-12)  # fmt: skip

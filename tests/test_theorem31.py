"""Theorem 3.1 numerically: known stiffness, no model in the controller.

Continuous mode (the theorem's setting): force and complementary position errors converge to
zero. Sampled mode at 1 kHz (what hardware does): every signal stays bounded over 60 s with
the sampled-loop remedies, and the accuracy reached is the one stated in docs/derivation.md
(§7, "Measured"); without the integral sliding variable the static error is k_f·T²-limited.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario
from conftest import static_torque

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def scenario(name: str, **updates):
    data = load_yaml((SCENARIOS / f"{name}.yaml").read_text())
    return parse_scenario(merge_updates(data, updates))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "duration"),
    [("planar2-line-known-stiffness", 5.0), ("ur5-plane-known-stiffness", 4.0)],
)
def test_continuous_mode_converges(name, duration):
    """Theorem 3.1, items 2–3: with payload and disturbance (2.2) unknown to the controller and
    k_f = 1e4 N/m, the force error falls below 1 % of f_nd and x_c → x_cd."""
    scn = scenario(name, task={"duration": duration},
                   simulation={"mode": "continuous", "control_rate": 200.0})  # fmt: skip
    assert scn.surface.stiffness == 1.0e4
    assert scn.robot.payload > 0
    res = run_setup(build_setup(scn))
    r, m = res.record, res.metrics
    assert res.record.status == "ok", res.record.reason
    assert np.isposinf(res.setup.controller.gains.gain_limit).all()  # the paper's pure law
    assert np.isposinf(res.setup.gains["gain_limit"]).all()  # and that is what is reported
    f_nd_final = r.f_nd[-1]
    assert m["force_final_error"] < 0.01 * f_nd_final
    assert m["position_final_error"] < 1e-4
    # convergence, not luck: the error keeps shrinking with ε
    ef = np.abs(r.f_n - r.f_nd)
    t = r.t
    early = ef[(t > 1.0) & (t < 1.5)].mean()
    late = ef[t > 0.9 * t[-1]].mean()
    assert late < 0.2 * early
    assert np.all(r.delta > 0)  # contact is never lost


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "force_bound"),
    # bounds stated in docs/derivation.md §7 ("Measured"): final force error at 1 kHz,
    # k_f = 1e4 N/m, f_nd = 10 N (measured 7e-4 N and 2.7e-3 N)
    [("planar2-line-known-stiffness", 0.05), ("ur5-plane-known-stiffness", 0.05)],
)
def test_sampled_mode_bounded_60s(name, force_bound):
    """Sampled at 1 kHz over 60 s with the default remedies: all signals bounded."""
    scn = scenario(name, task={"duration": 60.0})
    res = run_setup(build_setup(scn))
    r, m = res.record, res.metrics
    g = res.setup.controller.gains
    assert r.status == "ok", r.reason
    assert r.t.size == round(60.0 * scn.simulation.control_rate)
    arrays = r.arrays()
    assert all(np.isfinite(a).all() for a in arrays.values())
    # estimates stay in their projection box; ε_eff stays above zero
    beta_hat, d_hat = r.signal("adaptive.beta_hat"), r.signal("adaptive.d_hat")
    n = res.setup.robot.nq
    assert beta_hat.shape == d_hat.shape == (r.t.size, n, 3)
    assert (beta_hat <= g.upper_beta + 1e-12).all() and (beta_hat >= 0).all()
    assert (d_hat <= g.upper_d + 1e-12).all() and (d_hat >= 0).all()
    assert (r.signal("adaptive.epsilon") > 0).all()
    u, rho = r.signal("adaptive.u"), r.signal("adaptive.rho")
    assert (np.abs(u) <= rho + 1e-12).all()  # |u| ≤ ρ̂ (3.13) ...
    # ... with ρ̂_k = β̂ᵀ w(ξ_d) + d̂ᵀ φ (3.13) of the estimates before the step (recorded after it)
    s0 = res.setup.controller.compute_initial_state().reshape(n, 8)
    b_prev = np.concatenate([s0[None, :, 0:3], beta_hat[:-1]])
    d_prev = np.concatenate([s0[None, :, 3:6], d_hat[:-1]])
    w = np.stack([np.ones_like(r.q_d), np.abs(r.q_d), np.abs(r.qdot_d)], axis=-1)
    phi = np.stack([np.ones_like(r.q), np.abs(r.q), np.abs(r.qdot)], axis=-1)
    np.testing.assert_allclose(rho, (b_prev * w).sum(-1) + (d_prev * phi).sum(-1), rtol=1e-12,
                               atol=1e-12)  # fmt: skip
    # settled, not merely bounded: at the end the drives apply the plant's statics
    # g(q) − J_pᵀ f − d (payload and disturbance included) to 1e-6 of their ratings (2e-9
    # measured), and there is no drift in the second half: the last 10 s are like 20–30 s
    rated = np.asarray(res.setup.robot.rated_torque)
    assert (np.abs(r.tau_applied[-1] - static_torque(res.setup, r)) < 1e-6 * rated).all()
    late = r.t > 50.0
    mid = (r.t > 20.0) & (r.t < 30.0)
    assert np.abs(r.tau[late]).max() < 1.5 * np.abs(r.tau[mid]).max() + 1.0
    assert m["contact_lost_time"] == 0.0
    assert m["force_final_error"] < force_bound
    assert m["position_final_error"] < 1e-4
    assert (np.asarray(g.integral_rate) > 0).all()  # the default sampled law uses integral z


@pytest.mark.slow
def test_sampled_mode_without_integral_is_stiffness_limited():
    """With the paper's z (κ_I = 0) the sampled loop leaves a static force error that grows with
    k_f (docs/derivation.md §7): the floor makes each servo a finite spring."""
    errors = []
    for k_f in (1.0e3, 1.0e4):
        scn = scenario(
            "planar2-line-known-stiffness", surface={"stiffness": k_f},
            task={"duration": 2.0, "force": {"profile": "constant", "value": 10.0},
                  "path": {"profile": "hold", "at": [0.05]}},
            controller={"gains": {"integral_rate": 0.0}},
        )  # fmt: skip
        errors.append(run_setup(build_setup(scn)).metrics["force_final_error"])
    assert errors[0] > 0.5  # [N], 1.4 N measured at 1e3 N/m
    assert errors[1] > 4.0 * errors[0]

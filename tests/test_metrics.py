"""Tests of adcc.metrics on a hand-built RunRecord whose metric values are known in advance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adcc.metrics import METRIC_NAMES, compute_metrics
from adcc.sim.record import SIGNALS, STATUSES, RunRecord

N = 200
T = 0.005  # [s] sample period
DURATION = N * T  # 1.0 s
WALL = 0.25  # [s]
F_ND = 10.0  # [N]: 5 % band = 0.5 N


def force_error() -> np.ndarray:
    """f_n − f_nd: 1 N, then 0.2 N, one excursion of −0.6 N at k = 120, 0.1 N, ±0.3 N tail."""
    e = np.empty(N)
    e[:50] = 1.0
    e[50:120] = 0.2
    e[120] = -0.6  # the last sample outside the 0.5 N band
    e[121:180] = 0.1
    e[180:] = np.tile([0.3, -0.3], 10)  # the last 10 %: 20 samples
    return e


def make_record(**overrides) -> RunRecord:
    n = 2
    t = np.arange(N) * T
    f_nd = np.full(N, F_ND)
    x_cd = np.column_stack([np.linspace(0.0, 0.1, N), np.zeros(N)])
    a = np.where(np.arange(N) < 180, 1.0e-3, 2.0e-4)
    x_c = x_cd + np.column_stack([3.0 * a, 4.0 * a])  # ‖x_c − x_cd‖ = 5a
    q_d = np.column_stack([np.sin(t), np.cos(t)])
    e1 = np.zeros((N, n))
    e1[:100, 0] = 0.01
    e1[100:, 1] = 0.02
    tau = np.column_stack([10.0 * np.sin(7.0 * t), 30.0 * np.cos(3.0 * t)])
    tau[77, 1] = -42.5
    tau_applied = tau.copy()  # the drives fell short at k = 77 (τ limit) and 150 … 160 (rate)
    tau_applied[77, 1] = -30.0
    tau_applied[150:161, 0] *= 0.5
    delta = np.full(N, 1.0e-3)
    delta[10:15] = -1.0e-4
    delta[30] = 0.0  # δ = 0 is no contact
    fields = dict(
        t=t, q=q_d + e1, qdot=np.zeros((N, n)), q_d=q_d, qdot_d=np.zeros((N, n)), tau=tau,
        tau_applied=tau_applied,
        f_n=f_nd + force_error(), f_nd=f_nd, delta=delta, x_c=x_c, x_cd=x_cd,
        contact_force=np.zeros((N, 3)), position=np.zeros((N, 3)), depth_d=delta.copy(),
        signals={"adaptive.u": np.zeros((N, n)), "adaptive.beta_hat": np.zeros((N, n, 3)),
                 "adaptive.d_hat": np.zeros((N, n, 3)), "adaptive.epsilon": np.ones((N, n))},
        units={"adaptive.u": "N·m", "adaptive.beta_hat": "N·m, N·m/rad, N·m·s/rad",
               "adaptive.d_hat": "N·m, N·m/rad, N·m·s/rad", "adaptive.epsilon": "N·m·rad"},
        info={"duration": DURATION, "wall_time": WALL, "mode": "sampled"},
    )  # fmt: skip
    fields.update(overrides)
    return RunRecord(**fields)


@pytest.fixture(scope="module")
def metrics():
    return compute_metrics(make_record())


def test_names_are_the_contract(metrics):
    assert set(metrics) == set(METRIC_NAMES)
    assert all(isinstance(v, float) for v in metrics.values())


def test_record_names_match_signals():
    assert tuple(SIGNALS) == RunRecord.NAMES


def test_record_arrays_are_core_then_namespaced_with_a_unit_each():
    r = make_record()
    arrays = r.arrays()
    assert tuple(arrays)[: len(SIGNALS)] == tuple(SIGNALS)
    assert set(tuple(arrays)[len(SIGNALS) :]) == set(r.signals)
    assert all("." in name for name in r.signals)
    units = r.all_units()
    assert set(units) == set(arrays)
    assert all(isinstance(u, str) and u for u in units.values())
    assert units["adaptive.epsilon"] == "N·m·rad" and units["f_n"] == "N"
    assert r.signal("adaptive.beta_hat") is r.signals["adaptive.beta_hat"]
    assert r.signal("generator.depth_d") is None


def test_record_status_defaults_to_ok():
    r = make_record()
    assert r.status == "ok" and r.status in STATUSES
    assert r.reason is None and r.stop_time is None


def test_force_rms_error(metrics):
    expected = math.sqrt((50 * 1.0 + 70 * 0.04 + 0.36 + 59 * 0.01 + 20 * 0.09) / N)
    assert metrics["force_rms_error"] == pytest.approx(expected, rel=1e-12)


def test_force_final_error_is_mean_abs_over_last_ten_percent(metrics):
    # The ±0.3 N tail averages to 0 signed, 0.3 N in absolute value.
    assert metrics["force_final_error"] == pytest.approx(0.3, rel=1e-12)


def test_force_max_error(metrics):
    assert metrics["force_max_error"] == pytest.approx(1.0, rel=1e-12)


def test_force_settling_time_after_last_excursion(metrics):
    assert metrics["force_settling_time"] == 121 * T


def test_settling_band_follows_the_wanted_force():
    # f_nd ramps 2 → 11.95 N; a constant 0.30125 N error is outside 5 % of f_nd up to
    # f_nd = 6.0 N (k = 80) and inside from f_nd = 6.05 N (k = 81) on.
    f_nd = 2.0 + 0.05 * np.arange(N)
    r = make_record(f_nd=f_nd, f_n=f_nd + 0.30125)
    assert compute_metrics(r)["force_settling_time"] == np.arange(N)[81] * T


def test_settling_time_never_settled_is_the_duration():
    e = force_error()
    e[-1] = 2.0
    r = make_record(f_n=F_ND + e)
    assert compute_metrics(r)["force_settling_time"] == pytest.approx(DURATION, rel=1e-12)


def test_settling_time_always_within_band_is_zero():
    r = make_record(f_n=np.full(N, F_ND + 0.4))
    assert compute_metrics(r)["force_settling_time"] == 0.0


def test_position_errors(metrics):
    rms = math.sqrt((180 * (5.0e-3) ** 2 + 20 * (1.0e-3) ** 2) / N)
    assert metrics["position_rms_error"] == pytest.approx(rms, rel=1e-9)
    assert metrics["position_final_error"] == pytest.approx(1.0e-3, rel=1e-9)


def test_joint_rms_error(metrics):
    expected = math.sqrt((100 * 0.01**2 + 100 * 0.02**2) / N)
    assert metrics["joint_rms_error"] == pytest.approx(expected, rel=1e-9)


def test_max_torque_is_max_abs_over_joints_and_time(metrics):
    assert metrics["max_torque"] == 42.5  # of the command, not of the applied torque (30 N·m)


def test_max_torque_ratio_is_against_each_drives_rating():
    """Joint 1 peaks at 10 of 20 N·m, joint 2 at 42.5 of 50 N·m: 0.85; no ratings: NaN."""
    rated = compute_metrics(make_record(info={"duration": DURATION, "wall_time": WALL,
                                              "rated_torque": [20.0, 50.0]}))  # fmt: skip
    assert rated["max_torque_ratio"] == pytest.approx(42.5 / 50.0, rel=1e-12)
    assert math.isnan(compute_metrics(make_record())["max_torque_ratio"])


def test_torque_variation_of_a_ramp_and_a_chatter():
    """τ_1 a ramp at 3 N·m/s (total variation 3 N·m per second), τ_2 flipping ±0.5 N·m every
    sample (1 N·m per step): Σ|Δτ| / duration = 3 + (N − 1) · 1 / ((N − 1) T)."""
    t = np.arange(N) * T
    flips = np.where(np.arange(N) % 2 == 0, 0.5, -0.5)
    tau = np.column_stack([3.0 * t, flips])
    m = compute_metrics(make_record(tau=tau, tau_applied=tau.copy()))
    assert m["torque_variation"] == pytest.approx(3.0 + 1.0 / T, rel=1e-12)
    smooth = compute_metrics(make_record(tau=tau[:, :1] * [1.0, 0.0], tau_applied=tau * 0.0))
    assert smooth["torque_variation"] == pytest.approx(3.0, rel=1e-12)


def test_saturation_time_counts_samples_where_a_drive_fell_short(metrics):
    assert metrics["saturation_time"] == pytest.approx(12 * T, rel=1e-12)
    r = make_record()
    assert compute_metrics(make_record(tau_applied=r.tau.copy()))["saturation_time"] == 0.0


def test_contact_lost_time_counts_non_positive_depth(metrics):
    assert metrics["contact_lost_time"] == pytest.approx(6 * T, rel=1e-12)


def test_no_contact_lost_when_depth_positive():
    r = make_record(delta=np.full(N, 1.0e-3))
    assert compute_metrics(r)["contact_lost_time"] == 0.0


def test_wall_time_and_realtime_factor(metrics):
    assert metrics["wall_time"] == WALL
    assert metrics["realtime_factor"] == pytest.approx(DURATION / WALL, rel=1e-12)


def test_realtime_factor_uses_the_recorded_duration():
    r = make_record(info={"duration": 3.0, "wall_time": 1.5})
    assert compute_metrics(r)["realtime_factor"] == pytest.approx(2.0, rel=1e-12)


def test_metrics_of_a_diverged_record_use_the_samples_up_to_the_stop():
    m = 150  # the run stopped at k = 150: the arrays end there
    full = make_record()
    cut = {name: getattr(full, name)[:m] for name in RunRecord.NAMES}
    r = RunRecord(
        **cut,
        signals={k: v[:m] for k, v in full.signals.items()},
        units=full.units,
        info=full.info,
        status="diverged",
        reason="the state became non-finite",
        stop_time=m * T,
    )
    e = force_error()[:m]
    got = compute_metrics(r)
    assert set(got) == set(METRIC_NAMES)
    assert got["force_rms_error"] == pytest.approx(math.sqrt(np.mean(e**2)), rel=1e-12)
    assert got["force_final_error"] == pytest.approx(0.1, rel=1e-12)  # k = 135 … 149
    assert got["force_max_error"] == pytest.approx(1.0, rel=1e-12)
    assert got["force_settling_time"] == 121 * T
    assert got["position_final_error"] == pytest.approx(5.0e-3, rel=1e-9)


def _transitions_record() -> RunRecord:
    """A record whose contact history is known sample by sample (T = 5 ms, approach 0.1 s):

    k 0-4 free flight, 5-14 the approach touches (f_n up to 100 N at k = 8), 15-24 off again
    (still off when the task starts at k = 20: one loss), 25-59 contact (re-contact, 30 N at
    k = 27), 60-69 off with no force wanted (planned), 70-99 contact, 100-119 over a gap of
    the surface (δ > 0, no force: planned), 120-149 contact, 150-164 off where a force is
    wanted (unplanned), 165- contact (45 N at k = 172)."""
    k = np.arange(N)
    on = np.zeros(N, dtype=bool)
    for a, b in ((5, 15), (25, 60), (70, 100), (120, 150), (165, N)):
        on[a:b] = True
    f_nd = np.full(N, F_ND)
    f_nd[60:70] = 0.0
    f_n = np.where(on, F_ND, 0.0)
    f_n[8], f_n[27], f_n[172] = 100.0, 30.0, 45.0
    delta = np.where(on, 1.0e-3, -1.0e-4)
    delta[100:120] = 1.0e-3  # the gap: below the surface's height, and no surface there
    x_cd = np.column_stack([1.0e-3 * k, np.zeros(N)])  # k = 100 … 119 at 0.100 … 0.119 m
    info = {"duration": DURATION, "wall_time": WALL, "mode": "sampled", "approach_time": 0.1,
            "surface_regions": {"gaps": [[1.0, 0.0995, 0.1195, 0.0, 0.0]], "extent": None},
            "chart_period": [0.0, 0.0], "coordinate_index": [0, 1]}  # fmt: skip
    return make_record(f_n=f_n, f_nd=f_nd, delta=delta, x_cd=x_cd, x_c=x_cd.copy(), info=info)


def test_contact_losses_planned_and_unplanned_and_the_recontact_peak_of_a_known_history():
    """Counted by hand from the history above: lost after the approach 5 + 10 + 20 + 15
    samples, of which 5 + 15 unplanned; four losses (the one the approach leaves, then at
    k = 60, 100, 150); the largest force within 0.2 s of a re-contact is 45 N (the approach's
    100 N touch is no re-contact, and precedes the task)."""
    m = compute_metrics(_transitions_record())
    assert m["contact_lost_time"] == pytest.approx(50 * T)
    assert m["contact_lost_unplanned_time"] == pytest.approx(20 * T)
    assert m["contact_losses"] == 4.0
    assert m["recontact_force_peak"] == 45.0
    assert m["force_peak"] == 100.0


def test_a_recontact_peak_counts_only_within_its_window():
    """The re-contact at k = 25 has the window k 25 … 64 (0.2 s = 40 samples): a 60 N reading
    at k = 65 is outside every window, at k = 64 inside; without any loss the peak is 0."""
    rec = _transitions_record()
    rec.f_n[65] = 60.0
    assert compute_metrics(rec)["recontact_force_peak"] == 45.0
    rec.f_n[64] = 60.0
    assert compute_metrics(rec)["recontact_force_peak"] == 60.0
    steady = make_record()
    steady.delta[:] = 1.0e-3
    m = compute_metrics(steady)
    assert m["contact_losses"] == 0.0 and m["recontact_force_peak"] == 0.0


def test_saturation_time_counts_drives_at_their_limit_even_when_commanded_so():
    """A servo that clips itself at τ_max commands what the drive applies: the limit reached
    (info torque_limit) is saturation all the same; 12 such samples plus the 1 + 11 where the
    drive fell short of the command."""
    rec = make_record()
    rec.info["torque_limit"] = [40.0, 40.0]
    rec.tau[30:42, 0] = rec.tau_applied[30:42, 0] = -40.0
    assert compute_metrics(rec)["saturation_time"] == pytest.approx((12 + 12) * T)

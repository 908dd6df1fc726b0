"""Sensor faults and the input guard: a force dropout (NaN or frozen readings) and an encoder
glitch are detected, the controller runs on held inputs with its state frozen, no NaN reaches
the plant, the run recovers, and events.json lists what happened."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adcc.exceptions import ConfigError
from adcc.run import run_setup, write_results
from adcc.scenario import build_setup, parse_scenario
from adcc.sensors.encoders import Encoders
from adcc.sensors.guard import (
    ENCODER_REJECTED,
    ENCODER_RESYNC,
    FORCE_NONFINITE,
    FORCE_STALE,
    Guard,
    fault_events,
)
from adcc.sensors.suite import SensorSuite
from adcc.signatures import SENSE_HELD
from adcc.sim.loop import STATUS_REASONS
from conftest import short_scenario
from test_sensor_models import DT, N, run_suite

BASE = "planar2-line-known-stiffness"
DROPOUT = {"start": 0.4, "duration": 0.2}  # mid-contact: the force ramp is on from t = 0
DURATION = 1.0


def _run(edits, controller="hybrid", duration=DURATION):
    data = short_scenario(BASE, {"controller.type": controller, **edits}, duration)
    return run_setup(build_setup(parse_scenario(data)))


@pytest.fixture(scope="module")
def clean():
    return _run({})


@pytest.fixture(scope="module")
def nan_dropout():
    return _run({"faults.force_dropout": [{**DROPOUT, "reading": "nan"}]})


def _window(rec, start=DROPOUT["start"], duration=DROPOUT["duration"]):
    return (rec.t >= start - 1e-9) & (rec.t < start + duration - 1e-9)


def test_nan_dropout_never_reaches_the_plant_and_the_force_recovers(clean, nan_dropout):
    rec = nan_dropout.record
    assert rec.status == "ok", rec.reason
    assert np.isfinite(rec.tau_applied).all() and np.isfinite(rec.tau).all()
    assert np.isfinite(rec.signal("sensor.f_n")).all()  # the controller read held values
    flags = rec.signal("sensor.flags").astype(int)
    w = _window(rec)
    assert ((flags[w] & FORCE_NONFINITE) != 0).all() and not (flags[~w] & FORCE_NONFINITE).any()
    # held: the last good reading, through the whole dropout
    k0 = int(np.argmax(w))
    assert np.all(rec.signal("sensor.f_n")[w] == rec.signal("sensor.f_n")[k0 - 1])
    # recovered: the force error at the end as without the fault
    end = rec.t > DURATION - 0.1
    err = np.abs(rec.f_n - rec.f_nd)[end].max()
    err_clean = np.abs(clean.record.f_n - clean.record.f_nd)[end].max()
    assert err < err_clean + 0.1, (err, err_clean)
    assert nan_dropout.metrics["fault_events"] == 1


def test_events_json_lists_the_dropout(nan_dropout, tmp_path):
    out = tmp_path / "run"
    written = write_results(nan_dropout, out, plots=False)
    assert out / "events.json" in written
    events = json.loads((out / "events.json").read_text())
    assert len(events) == 1
    (ev,) = events
    assert ev["kind"] == "force_nonfinite" and ev["sensor"] == "force"
    assert ev["time"] == pytest.approx(DROPOUT["start"], abs=1e-9)
    assert ev["duration"] == pytest.approx(DROPOUT["duration"], abs=1.5e-3)
    assert "held" in ev["action"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fault_events"] == 1 and "events.json" in metrics["files"]


def test_a_run_without_faults_writes_an_empty_events_json(tmp_path):
    """Every run folder has events.json: [] when the guard found nothing."""
    res = _run({})
    out = tmp_path / "run"
    write_results(res, out, plots=False)
    assert json.loads((out / "events.json").read_text()) == []
    assert json.loads((out / "metrics.json").read_text())["fault_events"] == 0


def test_without_the_guard_the_nan_stops_the_run_before_the_plant():
    res = _run({"faults.force_dropout": [{**DROPOUT, "reading": "nan"}],
                "faults.guard.enabled": False})  # fmt: skip
    rec = res.record
    assert rec.status == "diverged"
    assert rec.reason == STATUS_REASONS[3]  # the controller's torque, caught by the loop
    assert rec.stop_time == pytest.approx(DROPOUT["start"], abs=1e-9)
    assert np.isfinite(rec.tau_applied).all()


def test_frozen_force_is_detected_as_stale():
    stale_after = 0.01
    res = _run({"faults.force_dropout": [{**DROPOUT, "reading": "frozen"}],
                "faults.guard.stale_after": stale_after})  # fmt: skip
    rec = res.record
    assert rec.status == "ok", rec.reason
    w = _window(rec)
    f = rec.signal("sensor.f_n")
    k0 = int(np.argmax(w))
    assert np.all(f[w] == f[k0 - 1])  # frozen at the last reading, finite
    stale = (rec.signal("sensor.flags").astype(int) & FORCE_STALE) != 0
    detected = w & (rec.t > DROPOUT["start"] + stale_after + 1e-9)
    assert stale[detected].all() and not stale[~w].any()
    assert not stale[w & (rec.t < DROPOUT["start"] + stale_after - 1e-9)].any()  # not earlier
    kinds = [e["kind"] for e in res.events]
    assert kinds == ["force_stale"]
    assert res.events[0]["duration"] == pytest.approx(DROPOUT["duration"] - stale_after,
                                                      abs=2.5e-3)  # fmt: skip


def test_controller_state_is_frozen_while_an_input_is_held():
    """A dropout until the end: the adaptive servo's estimates at the end are those after the
    last healthy sample, while without the fault they keep adapting."""
    start = 0.25
    edits = {"faults.force_dropout": [{"start": start, "duration": 1.0}]}
    res = _run(edits, "adaptive_decentralized", duration=0.5)
    rec = res.record
    k0 = int(np.searchsorted(rec.t, start - 1e-9))
    beta = res.setup.controller.state.reshape(2, -1)[:, 0:3]
    np.testing.assert_array_equal(beta, rec.signal("adaptive.beta_hat")[k0 - 1])
    free = _run({}, "adaptive_decentralized", duration=0.5).record.signal("adaptive.beta_hat")
    assert np.abs(free[-1] - free[k0 - 1]).max() > 1e-6  # it would have moved


def _after_long_hold(catch_up_speed):
    """planar2, unknown stiffness, the force lost for 1 s mid-ramp; the planner's catch-up
    bounded at ``catch_up_speed`` [m/s] (inf: unbounded)."""
    from adcc.planning.online import P_CATCH

    data = short_scenario("planar2-line-unknown-stiffness", {
        "controller.generator": {"variant": "estimated_stiffness"},
        "faults.force_dropout": [{"start": 0.5, "duration": 1.0}]}, 2.5)  # fmt: skip
    setup = build_setup(parse_scenario(data))
    assert setup.reference.params[P_CATCH] == 0.05  # the default
    setup.reference.params[P_CATCH] = catch_up_speed
    rec = run_setup(setup).record
    assert rec.status == "ok", rec.reason
    speed = np.linalg.norm(np.diff(rec.position, axis=0), axis=1) / np.diff(rec.t)  # [m/s]
    return rec, speed


def test_the_catch_up_after_a_feed_hold_is_bounded():
    """After the hold q_d is 20 mm behind the path. Unbounded, the CLIK term K_c e_x sends the
    tool after it at 0.57 m/s (the path moves at 0.01 m/s) and overshoots the force; bounded at
    0.05 m/s the tool stays below path + bound + the servo's lag, and the path error still
    closes (at the bound: 20 mm in about 0.4 s)."""
    fast, v_fast = _after_long_hold(np.inf)
    slow, v_slow = _after_long_hold(0.05)
    after = fast.t[1:] >= 1.5
    assert v_fast[after].max() > 0.4  # what the bound prevents
    assert v_slow[after].max() < 0.01 + 0.05 * 1.5  # path + bound, 50 % for the servo's lag
    lag = 1e3 * np.abs(slow.x_c - slow.x_cd).max(axis=1)  # [mm]
    assert lag[fast.t >= 1.5].max() > 15.0  # the hold left the plan behind ...
    assert lag[fast.t >= 1.5 + 20e-3 / 0.05 + 0.1].max() < 0.1  # ... and it caught up
    assert slow.f_n.max() < fast.f_n.max() - 1.0  # no force overshoot from the lurch
    assert slow.f_n.max() < 1.05 * slow.f_nd.max()


def test_online_planner_is_in_a_feed_hold_while_the_force_is_unknown():
    """Unknown stiffness: the generator's depth and the planner's q_d stand still (q̇_d = 0)
    through a dropout, so the depth does not wind up on a held force; then they move on."""
    data = short_scenario("planar2-line-unknown-stiffness", {
        "controller.generator": {"variant": "estimated_stiffness"},
        "faults.force_dropout": [{"start": 0.3, "duration": 0.1}]}, 0.6)  # fmt: skip
    res = run_setup(build_setup(parse_scenario(data)))
    rec = res.record
    assert rec.status == "ok", rec.reason
    w = _window(rec, 0.3, 0.1)
    k0 = int(np.argmax(w))
    assert np.all(rec.q_d[w] == rec.q_d[k0]) and np.all(rec.qdot_d[w] == 0.0)
    depth = rec.signal("generator.depth_d")
    assert np.all(depth[w] == depth[k0])
    after = rec.t > 0.45
    assert np.ptp(rec.q_d[after], axis=0).max() > 1e-5  # moving again
    assert np.abs(rec.qdot_d[~w]).max() > 0
    assert [e["kind"] for e in res.events] == ["force_nonfinite"]


def test_encoder_glitch_is_rejected():
    jump, time, joint = 0.05, 0.3, 1
    res = _run({"faults.encoder_glitch": [{"time": time, "joint": joint, "jump": jump}]},
               "adaptive_decentralized", duration=0.5)  # fmt: skip
    rec = res.record
    assert rec.status == "ok", rec.reason
    k = int(np.searchsorted(rec.t, time - 1e-9))
    sensed = rec.signal("sensor.q")
    assert np.abs(sensed - rec.q).max() < 1e-5  # the glitch never reached the controller
    rejected = rec.signal("sensor.rejected")
    assert rejected[k, joint] == 1 and rejected.sum() == 1
    assert (rec.signal("sensor.flags").astype(int) & ENCODER_REJECTED).sum() > 0
    assert [(e["kind"], e["joint"], e["samples"]) for e in res.events] == [
        ("encoder_rejected", joint, 1)]  # fmt: skip
    clean = _run({}, "adaptive_decentralized", duration=0.5).record
    assert np.abs(rec.tau - clean.tau).max() < 0.05 * np.abs(clean.tau).max()
    # not rejected, the same glitch kicks the torque
    off = _run({"faults.encoder_glitch": [{"time": time, "joint": joint, "jump": jump}],
                "faults.guard.encoder_check": "off"}, "adaptive_decentralized",
               duration=0.5).record  # fmt: skip
    assert off.signal("sensor.q")[k, joint] == pytest.approx(off.q[k, joint] + jump, abs=1e-12)
    assert np.abs(off.tau[k] - clean.tau[k]).max() > 5 * np.abs(rec.tau[k] - clean.tau[k]).max()


def _guarded(**kwargs):
    guard = Guard(encoder_check=True, max_joint_speed=np.full(N, 2.0), resync_after=3)
    return SensorSuite(N, encoders=Encoders(N, **kwargs), dt=DT, guard=guard)


def test_glitch_in_the_law_is_replaced_by_the_prediction():
    t = np.arange(40) * DT
    q = np.column_stack([0.5 * t, -0.2 * t])
    q_read = q.copy()
    q_read[20, 0] += 0.01  # beyond 2 rad/s × 1 ms = 2 mrad: a glitch
    suite = _guarded(velocity="differenced")
    out, codes, sig = run_suite(suite, q_read)
    rejected = suite.split_signals(sig)["rejected"]
    assert codes[20] == SENSE_HELD and (codes[np.arange(40) != 20] == 0).all()
    np.testing.assert_allclose(out[:, 1 : 1 + N], q, rtol=0, atol=1e-12)  # the prediction
    v = out[2:, 1 + N : 1 + 2 * N]
    np.testing.assert_allclose(v, np.broadcast_to([0.5, -0.2], v.shape), rtol=0, atol=1e-9)
    assert rejected[20, 0] == 1 and rejected.sum() == 1


def test_a_lasting_step_is_accepted_after_resync_after_rejections():
    K = 30
    q = np.zeros((K, N))
    q[10:, 1] = 0.1  # the encoder's zero moved: a real, lasting step
    suite = _guarded(velocity="differenced")
    out, codes, sig = run_suite(suite, q)
    named = suite.split_signals(sig)
    rejected = named["rejected"][:, 1]
    assert list(np.flatnonzero(rejected == 1)) == [10, 11, 12]
    assert list(np.flatnonzero(rejected == 2)) == [13]
    assert np.array_equal(out[13:, 2], np.full(K - 13, 0.1))
    assert np.abs(out[:, 1 + N : 1 + 2 * N]).max() == 0.0  # no velocity spike at the step
    assert (sig[13, 1].astype(int) & ENCODER_RESYNC) and codes[13] == 0
    events = fault_events(np.arange(K) * DT, named["flags"], named["rejected"])
    assert [(e["kind"], e["joint"], e["samples"]) for e in events] == [
        ("encoder_rejected", 1, 3), ("encoder_resync", 1, 1)]  # fmt: skip


def test_nan_position_is_held_and_a_nan_first_sample_fails():
    q = np.zeros((5, N))
    q[2, 0] = np.nan
    out, codes, _ = run_suite(_guarded(), q)
    assert np.isfinite(out).all() and codes[2] == SENSE_HELD
    q[0, 0] = np.nan
    _, codes, _ = run_suite(_guarded(), q[:1])
    assert codes[0] == 7  # nothing good to hold yet: the sensor failed


@pytest.mark.parametrize(
    ("edits", "field"),
    [
        ({"faults.force_dropout": [{"start": 2.0, "duration": 0.1}]},
         "faults.force_dropout.0.start"),
        ({"faults.force_dropout": [{"start": 0.1, "duration": 0.0}]},
         "faults.force_dropout.0.duration"),
        ({"faults.force_dropout": [{"start": 0.1, "duration": 0.1, "reading": "zero"}]},
         "faults.force_dropout.0.reading"),
        ({"faults.encoder_glitch": [{"time": 0.1, "joint": 2, "jump": 0.1}]},
         "faults.encoder_glitch.0.joint"),
        ({"faults.encoder_glitch": [{"time": 5.0, "joint": 0, "jump": 0.1}]},
         "faults.encoder_glitch.0.time"),
        ({"faults.guard.max_joint_speed": [1.0, 2.0, 3.0]}, "faults.guard.max_joint_speed"),
        ({"faults.guard.resync_after": 0}, "faults.guard.resync_after"),
        ({"faults.force_dropout": [{"start": 0.1, "duration": 0.1}],
          "simulation.mode": "continuous"}, "faults"),
    ],
)  # fmt: skip
def test_bad_fault_fields_name_the_field(edits, field):
    with pytest.raises(ConfigError) as exc:
        build_setup(parse_scenario(short_scenario(BASE, edits, 0.5)))
    assert exc.value.field.startswith(field), exc.value
    assert "\n" not in str(exc.value)

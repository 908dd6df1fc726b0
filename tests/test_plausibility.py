"""Plausibility of finished runs (adcc.plausibility, issue 9 item 6): a finite run that a real
arm could not have made is ``implausible``, with reasons; the shipped scenarios are not."""

from __future__ import annotations

import numpy as np
import pytest

from adcc.run import describe_run, run_setup
from adcc.scenario import build_setup, parse_scenario
from conftest import DELETE, PLANAR2, SHIPPED, apply_edits, load_shipped, short_scenario


def result_of(data):
    return run_setup(build_setup(parse_scenario(data)))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_scenario_is_plausible(path):
    """... and its adaptive estimates stay off their bounds (docs/adaptation.md); they are
    reported as still exactly when no sample of β̂ or d̂ differs from the first."""
    result = result_of(load_shipped(path.stem))
    assert result.status == "ok", result.implausible
    assert "implausible_reasons" not in describe_run(result)
    m, sig, rec = result.metrics, result.record.signals, result.record
    assert m["adaptive.at_bound_time"] == 0.0
    still = all(np.ptp(sig[f"adaptive.{k}"], axis=0).max() == 0.0 for k in ("beta_hat", "d_hat"))
    assert any("estimates did not move" in n for n in result.notes) == still
    # the driven time against the drive (S9)-(S10) written out here: max(|z| - rho/k_max - D, 0)
    g = result.setup.controller.gains
    drive = np.abs(sig["adaptive.z"]) - sig["adaptive.rho"] / g.gain_limit - g.dead_zone
    dt = (rec.t[-1] - rec.t[0]) / (rec.t.size - 1)
    expected = np.count_nonzero((drive > 0.0).any(axis=1)) * dt
    assert m["adaptive.adapting_time"] == pytest.approx(expected, abs=1e-12)
    if still:
        assert m["adaptive.adapting_time"] == 0.0
    assert not [w for w in result.warnings if "projection bounds" in w]
    ratio = np.max(np.abs(rec.tau) / result.setup.robot.rated_torque)  # the wiring of ratings
    assert m["max_torque_ratio"] == pytest.approx(ratio, rel=1e-12)


def test_estimates_on_their_bounds_are_measured_and_warned_of():
    """A constant 25 N·m load on a planar2 servo whose β̂ may not exceed 5: the constant
    component reaches its bound and stays there; with the default bound it does not."""
    edits = {"plant.disturbance.constant": 25.0, "controller.gains.upper_beta": 5.0}
    capped = result_of(short_scenario(PLANAR2, edits, 1.0))
    t = capped.record.t
    beta = capped.record.signals["adaptive.beta_hat"]
    on = (beta >= 5.0 * (1.0 - 1e-9)).reshape(t.size, -1).any(axis=1)
    assert on.mean() > 0.5  # the premise: the bound holds the estimate most of the run
    dt = (t[-1] - t[0]) / (t.size - 1)
    assert capped.metrics["adaptive.at_bound_time"] == pytest.approx(on.sum() * dt)
    [warning] = [w for w in capped.warnings if "projection bounds" in w]
    assert "upper_beta = 5" in warning and "controller.gains.upper_beta" in warning
    # the joint is named as the arm names it: the one whose estimate sat longest
    i = int(np.argmax((beta >= 5.0 * (1.0 - 1e-9)).reshape(t.size, -1).sum(0))) // 3
    assert f"(joint {capped.setup.robot.joint_names[i]}'s beta_hat[" in warning
    assert describe_run(capped)["warnings"] == list(capped.warnings)
    free = result_of(short_scenario(PLANAR2, {"plant.disturbance.constant": 25.0}, 1.0))
    assert free.metrics["adaptive.at_bound_time"] == 0.0
    assert free.metrics["adaptive.adapting_time"] > 0.5  # it learns the load instead
    assert not [w for w in free.warnings if "projection bounds" in w]


def test_adaptation_acts_after_a_load_change_and_a_law_without_it_has_no_such_metric():
    """The pickup at 4 s: the estimates move only after it (docs/adaptation.md); pid and
    adaptation: off report no adaptive metrics and no note."""
    result = result_of(load_shipped("ur5-plane-payload-pickup"))
    t, beta = result.record.t, result.record.signals["adaptive.beta_hat"]
    moved = np.flatnonzero(np.diff(beta, axis=0).reshape(t.size - 1, -1).any(axis=1)) + 1
    assert t[moved[0]] >= 4.0
    assert 0.0 < result.metrics["adaptive.adapting_time"] <= t[-1] - 4.0
    assert not result.notes
    for edits in ({"controller.adaptation": "off"}, {"controller.type": "pid"}):
        other = result_of(short_scenario(PLANAR2, edits, 0.2))
        assert not [k for k in other.metrics if k.endswith("adapting_time")]
        assert not other.notes


def test_a_run_that_misses_the_force_warns_and_one_that_holds_it_does_not():
    """A pure position servo presses next to nothing: ok (the error is not above the wanted
    force), but warned of; the paper's servo on the same task is not."""
    missed = result_of(short_scenario(PLANAR2, {"controller.type": "adaptive_position"}, 1.0))
    assert missed.status == "ok"
    [warning] = [w for w in missed.warnings if "force was missed" in w]
    assert warning.startswith("the force ends") and "below the wanted" in warning
    held = result_of(short_scenario(PLANAR2, {}, 1.0))
    assert abs(held.metrics["force_final_bias"]) < 0.1 * 10.0
    assert not [w for w in held.warnings if "force was missed" in w]


def test_a_joint_faster_than_its_rating_is_implausible():
    """10 cm in 50 ms on planar2: joint 2 turns faster than its π rad/s limit."""
    data = short_scenario(PLANAR2, {"task.path.end": [0.1]}, 0.05)
    result = result_of(data)
    assert result.record.status == "ok" and result.status == "implausible"
    assert any(r.startswith("joint joint2 moved at") and "beyond its limit 3.142" in r
               for r in result.implausible)  # fmt: skip


def test_a_force_further_off_than_wanted_is_implausible():
    """A plain PD misses the contact force by more than the force itself."""
    result = result_of(short_scenario(PLANAR2, {"controller.type": "pd"}, 3.0))
    assert result.status == "implausible"
    assert [r for r in result.implausible if r.startswith("the force ends")]
    assert result.metrics["force_final_error"] > 10.0


def test_the_contact_lost_rule_is_more_than_half_the_task_unplanned():
    """The rule on the metric: lost for more than half the task (after any approach) is a
    reason, half or less is not (no shipped arm loses contact that long, so the rule is checked
    on a real run's record with its contact_lost_time set)."""
    from adcc.plausibility import check_plausibility

    result = result_of(short_scenario(PLANAR2, duration=1.0))
    for lost, flagged in ((0.5, False), (0.51, True)):
        metrics = {**result.metrics, "contact_lost_time": lost,
                   "contact_lost_unplanned_time": lost}  # fmt: skip
        reasons = check_plausibility(result.setup, result.record, metrics)
        assert any(r.startswith("contact was lost for") for r in reasons) == flagged
    # only unplanned loss counts: a planned gap (or a wanted zero force) is not a reason
    metrics = {**result.metrics, "contact_lost_time": 0.9, "contact_lost_unplanned_time": 0.1}
    reasons = check_plausibility(result.setup, result.record, metrics)
    assert not any(r.startswith("contact was lost for") for r in reasons)


def test_a_run_thrown_off_the_surface_is_implausible_for_its_lost_contact():
    """A real run that deserves the reason: a plain PD on planar2 under a 40 N·m load that
    lifts the arm (its drives, rated 30 N·m, cannot hold it) leaves the surface for most of the
    1 s task; contact_lost_unplanned_time is the count, made here from the record, of samples
    with no contact (δ ≤ 0 or no force) where a force is wanted, and is the reason's number."""
    edits = {"controller.type": "pd", "plant.disturbance.constant": -40.0}
    result = result_of(short_scenario(PLANAR2, edits, 1.0))
    rec = result.record
    assert rec.status == "ok"
    dt = (rec.t[-1] - rec.t[0]) / (rec.t.size - 1)
    lost = ~((rec.delta > 0.0) & (rec.f_n > 0.0)) & (rec.f_nd > 0.05 * rec.f_nd.max())
    assert result.metrics["contact_lost_unplanned_time"] == pytest.approx(lost.sum() * dt)
    assert lost.sum() * dt > 0.5
    [reason] = [r for r in result.implausible if r.startswith("contact was lost for")]
    assert f"{lost.sum() * dt:.3g} s of the 1 s task" in reason


def test_torque_beyond_the_rating_for_long_is_implausible():
    """No torque limit and a 20 kg payload: the drives are asked for more than their rating."""
    edits = {"robot.payload": 20.0, "actuators.torque_limit": None,
             "controller.coupling_check": "off"}  # fmt: skip
    result = result_of(short_scenario(PLANAR2, edits, 1.0))
    start = "the drives were at their rated torque or asked for more"
    [reason] = [r for r in result.implausible if r.startswith(start)]
    # the run deserves it: counted here from the record, some drive was asked for more than
    # its rating for more than a fifth of the run, and the reason reports that time
    rec, rated = result.record, np.asarray(result.setup.robot.rated_torque)
    dt = rec.t[1] - rec.t[0]
    at = np.abs(rec.tau_applied) >= rated * (1.0 - 1e-9)  # at the rating, to round-off
    beyond = (np.abs(rec.tau) > rated).any(axis=1) | at.any(axis=1)
    assert beyond.sum() * dt > 0.2 * (rec.t[-1] + dt)
    assert f"for {beyond.sum() * dt:.3g} s of" in reason


def test_a_servo_that_clips_itself_at_the_rating_for_long_is_implausible():
    """Torque limits on (the URDF's) and a 30 kg payload on the UR5 (rated 5 kg): the adaptive
    servo clips its own command at the rating, so the commanded torque never exceeds it, but
    the shoulder sits at its 150 N·m for most of the run."""
    edits = {"robot.payload": 30.0, "controller.coupling_check": "off"}
    result = result_of(short_scenario("ur5-plane-known-stiffness", edits, 1.0))
    rec = result.record
    rated = result.setup.robot.rated_torque
    assert (np.abs(rec.tau) <= np.asarray(rated) * (1 + 1e-9)).all()  # never asked for more
    assert result.metrics["saturation_time"] > 0.2 * 1.0
    assert any(r.startswith("the drives were at their rated torque or asked for more")
               for r in result.implausible), result.implausible  # fmt: skip
    # a run whose drives stay below their ratings gets no such reason
    calm = result_of(short_scenario("ur5-plane-known-stiffness", duration=1.0))
    assert not any(r.startswith("the drives were") for r in calm.implausible)


def test_the_generator_at_its_guard_is_implausible():
    """Unknown stiffness on a surface of 10 N/m: the scheduled depth runs into max_depth."""
    edits = {"surface.stiffness": 10.0, "surface.stiffness_patch": DELETE}
    result = result_of(short_scenario("ur5-plane-unknown-stiffness", edits, 4.0))
    assert result.status == "implausible"
    assert any("generator's depth ends at its guard max_depth = 0.02 m" in r
               for r in result.implausible)  # fmt: skip
    assert describe_run(result)["status"] == "implausible"


def test_a_chattering_torque_is_warned_of():
    """Encoder noise of 1 mrad through the servos' gains on planar2: the torque's total
    variation rises by three orders of magnitude and the run warns; without noise it does not."""
    from adcc.plausibility import CHATTER_RATE

    noisy = result_of(short_scenario(PLANAR2, {"sensors.encoders.noise_std": 1.0e-3}, 1.0))
    clean = result_of(short_scenario(PLANAR2, {}, 1.0))
    rating = float(np.sum(clean.setup.robot.rated_torque))
    assert clean.metrics["torque_variation"] < 0.01 * CHATTER_RATE * rating
    assert noisy.metrics["torque_variation"] > CHATTER_RATE * rating
    assert [w for w in noisy.warnings if w.startswith("the commanded torque chatters")]
    assert not [w for w in clean.warnings if "chatters" in w]


def test_adapting_time_is_the_driven_time_not_the_leak_back():
    """UR5, unknown stiffness: between the rare moments where z leaves the floored layer, the
    sigma-modification moves the estimates back towards their start at almost every sample;
    that is not adaptation, and adapting_time does not count it."""
    result = result_of(load_shipped("ur5-plane-unknown-stiffness"))
    beta = result.record.signals["adaptive.beta_hat"]
    changed = np.diff(beta, axis=0).reshape(len(beta) - 1, -1).any(axis=1).mean()
    assert changed > 0.9
    assert 0.0 < result.metrics["adaptive.adapting_time"] < 0.05


def test_no_force_miss_warning_over_a_planned_gap_or_for_the_designed_residual():
    """A run that ends over a gap of the surface (no force wanted there) does not miss its
    force; nor does the paper's generator leaving its designed residual (its own note says so)."""
    gap = result_of(apply_edits(load_shipped("ur5-plane-gap"),
                                {"surface.gaps": [{"from": 0.092, "to": 0.2}]}))  # fmt: skip
    assert gap.metrics["force_final_error"] > 9.0  # the premise: the run ends off the surface
    assert not [w for w in gap.warnings if "force was missed" in w]
    paper = result_of(load_shipped("planar2-line-unknown-stiffness"))
    assert paper.metrics["force_final_bias"] < -4.0 and "force_residual_predicted" in paper.metrics
    assert not [w for w in paper.warnings if "force was missed" in w]

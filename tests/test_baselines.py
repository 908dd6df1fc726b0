"""The controllers the paper argues against (issue 8): accuracy, exactness, what they know.

References: the static equilibrium of a joint PD (with and without gravity compensation) solved
here with SciPy on Pinocchio's Python API; computed torque with the exact model is exact
(closed-loop error dynamics ë + K_D ė + K_P e = 0 once the contact force is fed forward).
"""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

from adcc.controllers import CONTROLLERS
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.types import make_observation, make_reference
from conftest import designed_controllers, short_scenario, static_torque

#: The registry names issue 8 fixes that exist so far (a contract).
NAMES = ("adaptive_decentralized", "pid", "pd", "pd_gravity", "computed_torque", "impedance",
         "hybrid", "parallel", "admittance", "adaptive_position", "dob_decentralized")  # fmt: skip
#: Final force error bound [N] on the shipped planar2 / UR5 known-stiffness scenarios (10 N
#: wanted; payload and disturbance in the plant, exact model for the model-based ones):
#: docs/controllers.md. PD and PD + gravity are checked against their static equilibrium.
FORCE_BOUND = {"adaptive_decentralized": 0.3, "pid": 0.3, "computed_torque": 0.5,
               "impedance": 0.5, "hybrid": 0.05, "parallel": 0.05, "admittance": 0.05}  # fmt: skip
SCENARIOS = ("planar2-line-known-stiffness", "ur5-plane-known-stiffness")


def setup_for(name: str, controller: str, edits: dict | None = None, duration: float = 5.0):
    edits = {"controller.type": controller, **(edits or {})}
    if CONTROLLERS[controller].has("needs_model"):
        edits.setdefault("controller.model", "exact")
    return build_setup(parse_scenario(short_scenario(name, edits, duration)))


def test_the_registry_has_the_names_of_the_issue():
    assert set(NAMES) <= set(CONTROLLERS)
    for name, cls in CONTROLLERS.items():
        assert cls.name == name
        assert cls.model_knowledge in ("nothing", "gravity", "full model",
                                       "gravity + force sensor")  # fmt: skip


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("controller", sorted(FORCE_BOUND))
def test_each_controller_reaches_its_stated_accuracy(scenario, controller):
    """In contact throughout, within the ratings, force and position at the end."""
    result = run_setup(setup_for(scenario, controller))
    m = result.metrics
    assert result.record.status == "ok", result.record.reason
    assert m["contact_lost_time"] == 0.0 and m["saturation_time"] == 0.0
    assert m["force_final_error"] < FORCE_BOUND[controller], m["force_final_error"]
    assert m["position_final_error"] < 1e-3, m["position_final_error"]  # [m]
    assert m["force_peak"] <= 1.25 * 10.0 + 1.0


@pytest.mark.parametrize("controller", ["computed_torque", "impedance"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_with_the_exact_model_and_no_disturbance_the_laws_are_exact(scenario, controller):
    """Exact inverse dynamics (computed torque) or exact gravity and a spring whose rest point
    holds f_nd (impedance) at the planned depth: the force ends on f_nd within 1 mN."""
    edits = {"plant.disturbance": {"constant": 0.0, "position": 0.0, "velocity": 0.0}}
    result = run_setup(setup_for(scenario, controller, edits))
    rec = result.record
    assert abs(rec.f_n[-1] - rec.f_nd[-1]) < 1e-3
    assert result.metrics["position_final_error"] < 1e-5


def _static_force(setup, with_gravity: bool) -> float:
    """The normal force at the static equilibrium of the joint PD (+ ĝ = g) at the final q_d,
    solved here: K_P (q_d − q) [+ g(q)] + J_pᵀ f(q) + d(q) − g(q) = 0."""
    robot, contact = setup.robot, setup.contact
    model, data = robot.model, robot.model.createData()
    g = setup.controller.params
    n = robot.nq
    kp = g[9 : 9 + n] if with_gravity else g[1 : 1 + n]
    dist = setup.engine.disturbance
    q_d = setup.reference.trajectory.q_d[-1]

    def residual(q):
        pin.framesForwardKinematics(model, data, q)
        J = pin.computeFrameJacobian(model, data, q, robot.tool_frame_id,
                                     pin.LOCAL_WORLD_ALIGNED)[:3]  # fmt: skip
        f, _ = contact.compute_force(data.oMf[robot.tool_frame_id].translation)
        grav = pin.computeGeneralizedGravity(model, data, q)
        tau = kp * (q_d - q) + (grav if with_gravity else 0.0)
        return tau + J.T @ f + dist.compute(0.0, q, np.zeros(n)) - grav

    q = scipy.optimize.fsolve(residual, q_d, xtol=1e-13)
    assert np.abs(residual(q)).max() < 1e-8
    pin.framesForwardKinematics(model, data, q)
    f, _ = contact.compute_force(data.oMf[robot.tool_frame_id].translation)
    return float(np.linalg.norm(f))


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("controller", ["pd", "pd_gravity"])
def test_a_joint_pd_ends_at_its_static_equilibrium(scenario, controller):
    """A PD (+ gravity) has no force loop: its final force is that of its static equilibrium,
    far from f_nd (PD: gravity and the contact force are held by position errors; PD + g: the
    contact force is), which the run reproduces within 1 %."""
    setup = setup_for(scenario, controller, duration=8.0)
    rec = run_setup(setup).record
    want = _static_force(setup, controller == "pd_gravity")
    assert rec.f_n[-1] == pytest.approx(want, rel=1e-2)
    assert abs(want - 10.0) > 2.0  # the error is the law's, not the simulation's


def test_per_joint_controllers_have_no_model_and_model_based_ones_their_own():
    """needs_model false: no model is built or handed over (a model field is refused);
    true: a Robot of its own, nominal by default (no payload, masses ×0.9), never the plant."""
    for name in designed_controllers():
        cls = CONTROLLERS[name]
        setup = setup_for(SCENARIOS[0], name, duration=0.05)
        ctrl = setup.controller
        if not cls.has("needs_model"):
            assert not hasattr(ctrl, "robot") and ctrl.model_name is None
            continue
        assert ctrl.robot is not setup.robot and ctrl.model_name == "exact"
        nominal = build_setup(parse_scenario(short_scenario(
            SCENARIOS[0], {"controller.type": name}, 0.05))).controller  # fmt: skip
        assert nominal.model_name == "nominal"
        m_plant = sum(i.mass for i in setup.robot.model.inertias)
        m_nominal = sum(i.mass for i in nominal.robot.model.inertias)
        assert m_nominal == pytest.approx(0.9 * (m_plant - setup.robot.payload), rel=1e-12)


def test_a_model_for_a_per_joint_controller_is_refused():
    from adcc.exceptions import ConfigError

    data = short_scenario(SCENARIOS[0], {"controller.model": "exact"}, 0.05)
    with pytest.raises(ConfigError, match=r"controller\.model"):
        build_setup(parse_scenario(data))


@pytest.mark.parametrize("name", [n for n, c in CONTROLLERS.items() if c.has("needs_model")])
def test_a_copy_of_a_model_based_controller_has_its_own_model_and_the_same_law(name):
    setup = setup_for(SCENARIOS[1], name, duration=0.05)
    ctrl = setup.controller
    twin = copy.deepcopy(ctrl)
    assert twin.params[1] != ctrl.params[1]  # a handle of its own
    rng = np.random.default_rng(3)
    q = setup.q0 + 0.01 * rng.standard_normal(setup.robot.nq)
    obs = make_observation(0.0, q, np.zeros(setup.robot.nq), frame=np.eye(3))
    ref = make_reference(setup.q0, np.zeros(setup.robot.nq))
    np.testing.assert_array_equal(ctrl.compute_output(obs, ref).tau,
                                  twin.compute_output(obs, ref).tau)  # fmt: skip
    del ctrl
    assert np.isfinite(twin.compute_output(obs, ref).tau).all()


@pytest.mark.parametrize("controller", ["hybrid", "parallel", "admittance", "pd_gravity"])
def test_the_baselines_run_in_continuous_mode(controller):
    """The stateful laws' derivative kernels: a continuous run of planar2 ends near f_nd."""
    edits = {"simulation.mode": "continuous", "controller.type": controller,
             "controller.model": "exact", "actuators.torque_rate_limit": None}  # fmt: skip
    data = short_scenario(SCENARIOS[0], edits, 2.0)
    data["simulation"].pop("physics_dt", None)
    setup = build_setup(parse_scenario(data))
    result = run_setup(setup)
    assert result.record.status == "ok", result.record.reason
    if controller != "pd_gravity":
        assert result.metrics["force_final_error"] < 0.2
    else:  # no force loop: at its static equilibrium (SciPy), 6.47 N here
        want = _static_force(setup, with_gravity=True)
        assert result.record.f_n[-1] == pytest.approx(want, rel=2e-3)
        assert abs(want - 10.0) > 2.0


ALL_ARMS = ("planar2-line-known-stiffness", "planar3-line-known-stiffness",
            "ur5-plane-known-stiffness", "panda-plane-known-stiffness")  # fmt: skip


@pytest.mark.parametrize("scenario", ALL_ARMS)
@pytest.mark.parametrize("controller", designed_controllers())
def test_every_default_design_holds_every_arm_of_the_registry(scenario, controller):
    """Each controller's default gains (nominal model for the model-based ones) on each arm of
    the registry: the run stays in contact, within the drives' ratings and without torque
    chatter (per-period torque steps below 0.5 N·m in the second half), and settled on the slow
    slide: at the end the drives apply the plant's statics g − J_pᵀ f − d to 1e-4 of their
    ratings (7e-6 at most measured; saturation_time = 0 already says no drive reached its
    limit, which a servo clipping its own command at the rating could not exceed anyway)."""
    data = short_scenario(scenario, {"controller.type": controller}, 3.0)
    result = run_setup(build_setup(parse_scenario(data)))
    rec, m = result.record, result.metrics
    assert rec.status == "ok", rec.reason
    assert m["saturation_time"] == 0.0
    rated = np.asarray(result.setup.robot.rated_torque)
    assert (np.abs(rec.tau_applied[-1] - static_torque(result.setup, rec)) < 1e-4 * rated).all()
    assert np.abs(np.diff(rec.tau, axis=0))[rec.t.size // 2 :].max() < 0.5
    if CONTROLLERS[controller].has("plans_contact"):
        assert m["contact_lost_time"] == 0.0
    else:  # a position servo planned without the contact holds the tool on the surface
        assert m["force_final_error"] > 0.5 * rec.f_nd[-1]


def test_the_disturbance_observer_holds_each_joint_and_helps_where_adaptation_cannot():
    """dob_decentralized (the paper's servo + a per-joint DOB): at rest at the end of a
    constant-load run each observer's d̂_i equals −τ_i, the torque its drive holds (m̄ q̈ = τ + d
    with q̈ = 0); on the sine-disturbance scenario, where adaptation does not help
    (docs/adaptation.md), the observer cuts the final force error by more than 4× (5 s)."""
    setup = setup_for("ur5-plane-known-stiffness", "dob_decentralized")
    rec = run_setup(setup).record
    d_hat = rec.signals["dob.disturbance_estimate"]
    np.testing.assert_allclose(d_hat[-1], -rec.tau_applied[-1], atol=0.02 * 150.0 / 100)
    errors = {c: run_setup(setup_for("ur5-plane-sine-disturbance", c)).metrics["force_final_error"]
              for c in ("adaptive_decentralized", "dob_decentralized")}  # fmt: skip
    assert errors["dob_decentralized"] < 0.25 * errors["adaptive_decentralized"], errors


def test_the_disturbance_observer_is_decentralized():
    """τ_i and joint i's states depend only on joint i's signals, and on its own drive's τ_m,i."""
    setup = setup_for("ur5-plane-known-stiffness", "dob_decentralized", duration=0.05)
    ctrl = setup.controller
    n = setup.robot.nq
    rng = np.random.default_rng(5)
    q, v = setup.q0 + 0.01 * rng.standard_normal(n), 0.1 * rng.standard_normal(n)
    torque = rng.uniform(-5.0, 5.0, n)
    ref = make_reference(setup.q0, np.zeros(n))
    base = copy.deepcopy(ctrl)
    tau = base.compute(make_observation(0.0, q, v, torque=torque), ref, 1e-3).tau
    for j in range(n):
        for which in range(3):
            qq, vv, tt = q.copy(), v.copy(), torque.copy()
            (qq, vv, tt)[which][j] += 0.05
            other = copy.deepcopy(ctrl)
            tau_p = other.compute(make_observation(0.0, qq, vv, torque=tt), ref, 1e-3).tau
            keep = np.arange(n) != j
            np.testing.assert_array_equal(tau_p[keep], tau[keep])
            assert tau_p[j] != tau[j] or which == 2  # τ_m,j acts through the observer's state
            np.testing.assert_array_equal(other.state[-n:][keep], base.state[-n:][keep])


def test_a_position_servo_is_planned_without_the_contact_and_refused_without_k_f():
    """adaptive_position: its reference keeps the tool on the surface (δ_d = 0) while f_nd is
    the task's; with unknown stiffness it is refused (no force loop, no generator)."""
    from adcc.exceptions import ConfigError

    setup = setup_for("ur5-plane-known-stiffness", "adaptive_position", duration=0.5)
    np.testing.assert_array_equal(setup.reference.trajectory.depth_d, 0.0)
    rows = setup.reference.compute_rows(np.array([0.5]))
    assert rows[0, -2] == pytest.approx(setup.force.compute(0.5))  # f_nd of the task
    data = short_scenario("ur5-plane-unknown-stiffness", {"controller.type": "adaptive_position"},
                          0.5)  # fmt: skip
    with pytest.raises(ConfigError, match="pure position servo"):
        build_setup(parse_scenario(data))


# ------------------------------------------------------------------------------ contact loss


HOLDING_LOOPS = [("hybrid", "hybrid.force_command"), ("parallel", "parallel.force_command"),
                 ("admittance", "admittance.shift")]  # fmt: skip


@pytest.mark.parametrize(("controller", "signal"), HOLDING_LOOPS)
def test_force_loops_hold_without_contact_and_meet_the_far_edge_gently(controller, signal):
    """Over a 2 cm gap (UR5, 10 N, k_f = 10⁴ N/m known) the force loops hold their integral
    (the hybrid law holds the reference's depth too) instead of running it to its anti-windup
    bound: the loop's state does not move while f_m ≤ 0.2 N, and the far edge is met below
    3.5 f_nd (without the hold: hybrid 4.2 kN and implausible, parallel 158 N, admittance
    94 N, benchmarks/practice_contact.py)."""
    setup = setup_for("ur5-plane-known-stiffness", controller,
                      {"surface.gaps": [{"from": 0.04, "to": 0.06}],
                       "surface.stiffness": 1.0e4})  # fmt: skip
    res = run_setup(setup)
    rec, m = res.record, res.metrics
    assert rec.status == "ok" and not res.implausible, res.implausible
    assert m["contact_losses"] >= 1 and m["contact_lost_time"] > 0.4
    f_m = rec.f_n  # the ideal sensor: measured = true
    x = rec.signal(signal)
    off = np.flatnonzero(f_m[:-1] <= 0.2)  # samples k without contact: the step k → k+1 holds
    assert off.size > 400
    if controller == "admittance":
        np.testing.assert_array_equal(x[off + 1], x[off])  # δ_a held
    else:  # f_cmd = f_nd + k_fi ∫ with f_nd constant over the gap
        np.testing.assert_allclose(x[off + 1], x[off], atol=1e-9)
    assert f_m.max() < 35.0, f_m.max()
    assert m["recontact_force_peak"] < 35.0
    assert m["force_final_error"] < 0.05


def test_the_force_loops_threshold_is_set_above_a_biased_sensor():
    """With a +0.5 N sensor bias the default threshold (0.2 N) never sees the gap: hybrid
    winds up into the hole and the run is implausible; ``controller.contact_force: 1.0`` above
    the bias holds the loop again (the advice of docs/controllers.md)."""
    edits = {"surface.gaps": [{"from": 0.04, "to": 0.06}], "surface.stiffness": 1.0e4,
             "sensors.force.bias": 0.5}  # fmt: skip
    blind = run_setup(setup_for("ur5-plane-known-stiffness", "hybrid", edits))
    assert blind.implausible and blind.record.f_n.max() > 100.0
    assert "biased force sensor" in " ".join(blind.implausible)
    held = run_setup(setup_for("ur5-plane-known-stiffness", "hybrid",
                               {**edits, "controller.contact_force": 1.0}))  # fmt: skip
    assert held.record.status == "ok" and not held.implausible, held.implausible
    assert held.record.f_n.max() < 35.0


@pytest.mark.parametrize("kind, start, model", [("parallel", "zero", "nominal"),
                                                ("adaptive_decentralized", "bumpless", None),
                                                ("pd", "zero", None)])  # fmt: skip
def test_the_written_scenario_says_how_the_controller_started(kind, start, model):
    """scenario.yaml is the scenario as it ran: a law without an integral to preset starts
    from its own torque (start: zero, as metrics.json says), a model-based law names the
    model it was handed; the file is a valid scenario that runs the same way again."""
    from adcc.run import describe_run, scenario_as_used

    data = short_scenario("planar2-line-known-stiffness", {"controller.type": kind}, 0.05)
    result = run_setup(build_setup(parse_scenario(data)))
    used = scenario_as_used(result)
    assert describe_run(result)["start"] == start
    # the setting is written for a controller that has it (the per-joint servos)
    assert used["controller"].get("start", start) == start
    assert ("start" in used["controller"]) == (kind == "adaptive_decentralized")
    assert used["controller"].get("model") == model
    again = run_setup(build_setup(parse_scenario(used)))
    np.testing.assert_array_equal(again.record.tau, result.record.tau)

"""Plant changes during a run (issue 9 item 2): link masses off by a factor, joint friction.

References are independent of the code under test: the scaled plant against a Pinocchio model
scaled here by hand (and, without payload, against the exact factor: M and g are linear in the
masses); friction against the closed forms of a single joint about a vertical axis (exponential
free decay under viscous friction; constant deceleration, then rest, under Coulomb friction)
and against −b q̇ − f_c tanh(q̇/v_s) recovered from the engine's accelerations with Pinocchio's
CRBA; identification against M_ii(q0) and g(q0) of the plant.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adcc.contact import ContactModel
from adcc.controllers import CONTROLLERS
from adcc.engines.pinocchio_engine import PinocchioEngine
from adcc.engines.plant_laws import lambda_at as _lambda_at
from adcc.exceptions import ConfigError
from adcc.procedures.identification import _locked, identify_joints
from adcc.robots import load_robot, scale_masses
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.sim.disturbance import JointFriction
from adcc.surfaces import Plane
from conftest import PLANAR2, designed_controllers, short_scenario

UR5 = "ur5-plane-known-stiffness"
FREE_SPACE = ContactModel(Plane([0.0, 0.0, -1.0e3], [0.0, 0.0, 1.0]), 1.0)
#: A friction every controller is run with: a few % of the planar2 arm's rated torques.
FRICTION = {"viscous": 0.2, "coulomb": 0.5}


def _scaled_by_hand(payload: float, factors) -> pin.Model:
    """The UR5 model with each link's mass and rotational inertia times its factor, then the
    payload added as a point mass at the tool frame (written here, not with scale_masses)."""
    robot = load_robot("ur5")
    model = robot.model.copy()
    for j in range(1, model.njoints):
        y = model.inertias[j]
        model.inertias[j] = pin.Inertia(y.mass * factors[j - 1], y.lever,
                                        y.inertia * factors[j - 1])  # fmt: skip
    frame = model.frames[robot.tool_frame_id]
    point = pin.Inertia(payload, np.zeros(3), np.zeros((3, 3)))
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(
        point
    )
    return model


# ------------------------------------------------------------------------- link mass factor


def test_a_uniform_factor_scales_mass_matrix_and_gravity_exactly():
    robot = load_robot("ur5")
    heavy = scale_masses(robot, 1.3)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, robot.nq)
        np.testing.assert_allclose(heavy.mass_matrix(q), 1.3 * robot.mass_matrix(q),
                                   rtol=1e-12, atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(heavy.gravity(q), 1.3 * robot.gravity(q), rtol=1e-12,
                                   atol=1e-12)  # fmt: skip


def test_the_scenario_plant_is_scaled_per_link_and_the_payload_is_not():
    """The plant (Robot and engine) against a model scaled by hand; the controller's nominal
    model and design inputs stay the unscaled arm's, an exact model sees the scaled plant."""
    factors = [1.3, 0.7, 1.1, 0.9, 1.2, 0.8]
    edits = {"plant.link_mass_scale": factors, "controller.type": "computed_torque"}
    setup = build_setup(parse_scenario(short_scenario(UR5, edits, duration=0.05)))
    model = _scaled_by_hand(0.5, factors)  # the shipped scenario's payload: 0.5 kg
    data = model.createData()
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        v = rng.uniform(-1.0, 1.0, 6)
        tau = rng.uniform(-5.0, 5.0, 6)
        m = pin.crba(model, data, q)
        np.testing.assert_allclose(setup.robot.mass_matrix(q), np.triu(m) + np.triu(m, 1).T,
                                   rtol=1e-10, atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(setup.robot.gravity(q),
                                   pin.computeGeneralizedGravity(model, data, q), rtol=1e-10,
                                   atol=1e-10)  # fmt: skip
        # the engine integrates the scaled plant (free space far below: no contact there)
        engine = PinocchioEngine(setup.robot, FREE_SPACE, torque_limit=None)
        np.testing.assert_allclose(engine.acceleration(0.0, q, v, tau),
                                   pin.aba(model, data, q, v, tau), rtol=1e-8,
                                   atol=1e-8)  # fmt: skip
    nominal = setup.controller.robot  # controller.model: nominal (0.9 × the arm, no payload)
    q = setup.q0
    want = 0.9 * load_robot("ur5").mass_matrix(q)
    np.testing.assert_allclose(nominal.mass_matrix(q), want, rtol=1e-12, atol=1e-12)
    exact = build_setup(parse_scenario(short_scenario(
        UR5, {**edits, "controller.model": "exact"}, duration=0.05)))  # fmt: skip
    np.testing.assert_allclose(exact.controller.robot.mass_matrix(q), setup.robot.mass_matrix(q),
                               rtol=1e-12, atol=1e-12)  # fmt: skip


def test_a_payload_change_keeps_the_link_mass_factor():
    """Before and after a payload change the engine integrates the scaled arm with the payload
    of the time (against models scaled by hand; at a posture off the surface)."""
    edits = {"plant.link_mass_scale": 1.3,
             "plant.payload_changes": [{"time": 0.02, "payload": 2.0}]}  # fmt: skip
    setup = build_setup(parse_scenario(short_scenario(UR5, edits, duration=0.05)))
    rng = np.random.default_rng(4)
    while True:  # a posture whose tool is off the surface (no contact force)
        q = rng.uniform(-2.0, 2.0, 6)
        if not np.any(setup.contact.compute_force(setup.robot.tool_pose(q)[0])[0]):
            break
    v, tau = rng.uniform(-1.0, 1.0, 6), rng.uniform(-5.0, 5.0, 6)
    for t, payload in ((0.01, 0.5), (0.03, 2.0)):
        model = _scaled_by_hand(payload, [1.3] * 6)
        load = tau + setup.engine.disturbance.compute(t, q, v)
        want = pin.aba(model, model.createData(), q, v, load)
        np.testing.assert_allclose(setup.engine.acceleration(t, q, v, tau), want, rtol=1e-8,
                                   atol=1e-8)  # fmt: skip


@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_the_adaptive_servo_reaches_the_force_with_link_masses_off(factor):
    """Link masses ×0.7 and ×1.3 on the UR5 (payload and disturbance in the plant): the drives
    identify the real arm, the coupling check passes, and the servo ends within its stated
    0.3 N (docs/controllers.md) of 10 N, in contact and within the ratings."""
    setup = build_setup(parse_scenario(short_scenario(
        UR5, {"plant.link_mass_scale": factor}, duration=5.0)))  # fmt: skip
    base = build_setup(parse_scenario(short_scenario(UR5, duration=0.05)))
    # the identified (and rounded) inertias follow the real arm
    ratio = np.asarray(setup.gains["rough_inertia"]) / np.asarray(base.gains["rough_inertia"])
    assert np.all(np.abs(ratio - factor) < 0.12 * factor), ratio
    assert setup.coupling.holds
    result = run_setup(setup)
    m = result.metrics
    assert result.status == "ok", (result.record.reason, result.implausible)
    assert m["contact_lost_time"] == 0.0 and m["saturation_time"] == 0.0
    assert m["force_final_error"] < 0.3, m["force_final_error"]


def test_a_bad_link_mass_scale_names_the_field():
    for value in ([1.0, 1.0], 0.0, -1.0):
        with pytest.raises(ConfigError, match=r"plant\.link_mass_scale"):
            build_setup(parse_scenario(short_scenario(
                UR5, {"plant.link_mass_scale": value}, duration=0.05)))  # fmt: skip


# ---------------------------------------------------------------------------- joint friction


def _pan_joint():
    """The UR5's base joint alone (the others locked at an outstretched posture): a single
    body about a vertical axis, so M = I is constant and there is no gravity torque."""
    robot = load_robot("ur5")
    q0 = np.array([0.0, -1.2, 1.0, 0.0, 0.0, 0.0])
    joint = _locked(robot, q0, 0)
    inertia = float(joint.mass_matrix([0.3])[0, 0])
    assert (
        abs(joint.gravity([0.3])[0]) < 1e-9
        and abs(inertia - joint.mass_matrix([2.0])[0, 0]) < 1e-12
    )
    return joint, inertia


def _coast(engine, v0: float, seconds: float, h: float = 1e-3):
    engine.reset([0.3], [v0])
    t, q, v = [0.0], [0.3], [v0]
    for k in range(round(seconds / h)):
        assert engine.step([0.0], 1, h, k * h) == 0
        t.append((k + 1) * h)
        q.append(engine.q[0])
        v.append(engine.qdot[0])
    return np.array(t), np.array(q), np.array(v)


def test_viscous_friction_gives_the_exponential_free_decay():
    joint, inertia = _pan_joint()
    b = 0.6 * inertia  # time constant I/b = 1/0.6 s
    engine = PinocchioEngine(joint, FREE_SPACE, friction=JointFriction(1, viscous=b))
    t, q, v = _coast(engine, 1.5, 2.0)
    np.testing.assert_allclose(v, 1.5 * np.exp(-b * t / inertia), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(q, 0.3 + 1.5 * inertia / b * (1.0 - np.exp(-b * t / inertia)),
                               rtol=1e-9, atol=1e-12)  # fmt: skip


def test_coulomb_friction_decelerates_at_a_constant_rate_then_holds_still():
    """v(t) = v0 − (f_c/I) t until the stop at t_s = v0 I / f_c, q stops at q0 + v0² I/(2 f_c).
    With v_s = 1e-4 rad/s the law is stiff (h λ_f ≫ 2.8 at h = 1 ms): the engine splits the
    step; without the split the joint chatters about its stop instead of resting."""
    joint, inertia = _pan_joint()
    fc, v0 = 2.0, 1.0
    friction = JointFriction(1, coulomb=fc, smoothing_velocity=1e-4)
    engine = PinocchioEngine(joint, FREE_SPACE, friction=friction)
    stop = v0 * inertia / fc
    t, q, v = _coast(engine, v0, stop + 0.5)
    assert engine.params[_lambda_at(1)] * 1e-3 > 10.0  # the step is split
    moving = t < 0.95 * stop
    np.testing.assert_allclose(v[moving], v0 - fc / inertia * t[moving], rtol=0, atol=1e-6)
    assert abs(q[-1] - (0.3 + v0**2 * inertia / (2.0 * fc))) < 1e-4
    assert np.abs(v[t > stop + 0.1]).max() < 1e-6
    engine.reset([0.3], [v0])
    engine.params[_lambda_at(1)] = 0.0  # no split: explicit RK4 on the stiff law
    for k in range(round((stop + 0.5) / 1e-3)):
        engine.step([0.0], 1, 1e-3, k * 1e-3)
    assert abs(engine.qdot[0]) > 1e-5


def test_friction_in_the_engine_is_the_law_and_always_dissipates():
    """τ_f = M(q) (q̈_with − q̈_without) (Pinocchio's CRBA) equals −b q̇ − f_c tanh(q̇/v_s)
    computed here, per joint, and q̇_i τ_f,i ≤ 0 at every sampled state."""
    robot = load_robot("ur5")
    b = np.array([0.5, 0.4, 0.3, 0.1, 0.1, 0.05])
    fc = np.array([2.0, 2.0, 1.5, 0.5, 0.5, 0.3])
    rough = PinocchioEngine(robot, FREE_SPACE, friction=JointFriction(6, b, fc, 0.02))
    smooth = PinocchioEngine(robot, FREE_SPACE)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(robot.lower, robot.upper)
        v = rng.normal(0.0, 0.5, 6)
        tau = rng.uniform(-10.0, 10.0, 6)
        diff = rough.acceleration(0.0, q, v, tau) - smooth.acceleration(0.0, q, v, tau)
        tau_f = robot.mass_matrix(q) @ diff
        np.testing.assert_allclose(tau_f, -b * v - fc * np.tanh(v / 0.02), rtol=1e-7, atol=1e-9)
        assert np.all(v * tau_f <= 0.0)
    # at rest it vanishes: the holding torque a drive measures does not see it
    q = robot.q_rest
    np.testing.assert_allclose(rough.holding_torque(q), smooth.holding_torque(q), atol=1e-12)


def test_the_drives_identify_the_inertia_through_friction():
    """With Coulomb friction of 1 N·m (70 % of the UR5 wrists' first pulse) and viscous
    friction, each drive still measures M_ii(q0) and g_i(q0) of the plant, and its friction;
    its first pulse pair alone would be 20 % off on the wrists."""
    setup = build_setup(parse_scenario(short_scenario(UR5, duration=0.05)))
    robot, q0 = setup.robot, setup.q0
    robot.friction = JointFriction(6, 0.05, 1.0, 0.01)
    measured = identify_joints(robot, q0, 1e-3)
    np.testing.assert_allclose(measured.inertia, np.diag(robot.mass_matrix(q0)), rtol=0.02)
    np.testing.assert_allclose(measured.static_torque, robot.gravity(q0), atol=0.05)
    np.testing.assert_allclose(measured.friction, 1.0, atol=0.05)
    # what the first pair gives: a ±A pulse pair that moves the wrist both ways
    wrist = _locked(robot, q0, 3)
    engine = PinocchioEngine(wrist, FREE_SPACE)
    amp = 0.05 * robot.rated_torque[3]
    acc = []
    for sign in (1.0, -1.0):
        engine.reset(q0[3:4])
        qs = []
        for k in range(20):
            engine.step([sign * amp], 1, 1e-3, k * 1e-3)
            qs.append(engine.q[0] - q0[3])
        t = np.arange(1, 21) * 1e-3
        acc.append(np.dot(0.5 * t * t, qs) / np.dot(0.5 * t * t, 0.5 * t * t))
    biased = 2.0 * amp / (acc[0] - acc[1])
    assert biased > 1.15 * robot.mass_matrix(q0)[3, 3]
    robot.friction = JointFriction(6, 0.0, 5.0, 0.01)  # 18 % of the wrists' rating
    with pytest.raises(ConfigError, match=r"controller\.gains\.rough_inertia.*consistent"):
        identify_joints(robot, q0, 1e-3)


@pytest.mark.parametrize("controller", designed_controllers())
def test_every_controller_runs_plausibly_with_friction(controller):
    """Viscous 0.2 N·m·s/rad and Coulomb 0.5 N·m on every joint of planar2: every controller's
    run finishes, and is plausible where it is without friction; one with a force loop or
    contact plan stays in contact as long as without friction, its force error grows < 1 N."""
    edits = {"controller.type": controller}
    if CONTROLLERS[controller].has("needs_model"):
        edits["controller.model"] = "exact"
    plain = run_setup(build_setup(parse_scenario(short_scenario(PLANAR2, edits, 0.6))))
    rough = run_setup(build_setup(parse_scenario(short_scenario(
        PLANAR2, {**edits, "plant.friction": FRICTION}, 0.6))))  # fmt: skip
    assert rough.record.status == "ok", rough.record.reason  # finished, did not diverge
    if plain.status == "ok":  # (pd without gravity ends implausibly far off in any case)
        assert rough.status == "ok", (rough.status, rough.implausible)
    if CONTROLLERS[controller].has(
        "plans_contact"
    ):  # (a pure position servo does not aim at contact)
        assert rough.metrics["contact_lost_time"] <= plain.metrics["contact_lost_time"] + 0.01
        grow = rough.metrics["force_final_error"] - plain.metrics["force_final_error"]
        assert grow < 1.0, (plain.metrics["force_final_error"], rough.metrics["force_final_error"])


def test_a_bad_friction_names_the_field():
    for field, value in (("viscous", -0.1), ("coulomb", [1.0, 2.0, 3.0]),
                         ("smoothing_velocity", 0.0)):  # fmt: skip
        with pytest.raises(ConfigError, match=rf"plant\.friction\.{field}"):
            build_setup(parse_scenario(short_scenario(
                PLANAR2, {f"plant.friction.{field}": value}, duration=0.05)))  # fmt: skip
    with pytest.raises(ConfigError, match=r"plant\.friction\.smoothing_velocity.*at least"):
        build_setup(
            parse_scenario(
                short_scenario(
                    PLANAR2, {"plant.friction": {"coulomb": 5.0, "smoothing_velocity": 1e-9}}, 0.05
                )
            )
        )


def test_plant_changes_are_sweepable(tmp_path):
    """A number, a per-link list, a dotted index into a per-joint list and random draws of the
    plant's fields make valid sweep points that build."""
    import yaml

    from adcc.sweep.spec import check_builds, expand, load_sweep

    base = short_scenario(PLANAR2, {"plant.friction.coulomb": [0.2, 0.1]}, 0.05)
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump({
        "base": "base.yaml",
        "grid": {"plant.link_mass_scale": [0.7, [1.3, 1.0]],
                 "plant.friction.coulomb.1": [0.0, 0.3]},
        "random": {"samples": 2, "seed": 0,
                   "draws": {"plant.friction.viscous": {"uniform": [0.0, 0.5]},
                             "plant.disturbance.constant": {"normal": [0.0, 0.1]}}},
    }))  # fmt: skip
    runs = expand(load_sweep(tmp_path / "sweep.yaml"))
    assert len(runs) == 8
    check_builds(runs)
    setups = [build_setup(parse_scenario(r.scenario)) for r in runs[::3]]
    scales = {tuple(np.round(s.robot.mass_matrix(s.q0).diagonal(), 6)) for s in setups}
    assert len(scales) > 1
    assert {s.engine.friction.coulomb[1] for s in setups} <= {0.0, 0.3}

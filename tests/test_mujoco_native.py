"""MuJoCo's own contact (``surface.contact: native``) against the formula docs/engines.md
derives for it and against the law (2.4).

The references are independent of MuJoCo's solver: Pinocchio's M(q), C q̇ + g and tool
Jacobian give A = J M⁻¹ Jᵀ and the contact point's free acceleration a₀; the surface's own
depth and normal (adcc's kernels) give δ and n_out; Ã is the model's ``body_invweight0``.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from adcc.contact import ContactModel
from adcc.engines.mujoco_contact import inverse_weight
from adcc.engines.mujoco_engine import MuJoCoEngine
from adcc.engines.pinocchio_engine import PinocchioEngine
from adcc.exceptions import ConfigError
from adcc.robots import load_robot
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.surfaces import Cylinder, Plane, Sphere
from adcc.surfaces.friction import ToolFrictionSpec
from adcc.surfaces.native import NativeContact
from conftest import short_scenario

pytest.importorskip("mujoco")

K_F = 1.0e4


def _touching(robot, surface, rng, depth):
    """A posture whose tool point is ``depth`` [m] inside ``surface`` (Gauss–Newton on the
    tool position from the rest posture, towards a point below the rest posture's nearest
    surface point)."""
    q = np.asarray(robot.q_rest, dtype=float) + rng.normal(scale=0.05, size=robot.nq)
    p0, _ = robot.tool_pose(q)
    x_c = surface.compute_coordinates(p0)
    target = surface.compute_point(x_c, depth)
    for _ in range(60):
        p, _ = robot.tool_pose(q)
        jp = robot.tool_jacobian(q)[:3]
        q = q + np.linalg.lstsq(jp, target - p, rcond=None)[0]
    assert np.linalg.norm(robot.tool_pose(q)[0] - target) < 1e-10
    return q


def _reference_force(robot, contact, q, v, tau, w, d, b_n):
    """f_n of docs/engines.md's (native) at (q, q̇) under τ, from Pinocchio: (k_f δ − b_n v_n −
    (d/Ã) a₀) / (1 + d (A/Ã − 1)), with A = nᵀ J M⁻¹ Jᵀ n, a₀ = nᵀ J M⁻¹ (τ − C q̇ − g)."""
    p, _ = robot.tool_pose(q)
    depth, normal = contact.surface.compute_depth(p), contact.surface.compute_normal(p)
    jn = normal @ robot.tool_jacobian(q)[:3]
    m = robot.mass_matrix(q)
    a = jn @ np.linalg.solve(m, jn)
    a0 = jn @ np.linalg.solve(m, tau - robot.nonlinear_effects(q, v))
    return (K_F * depth - b_n * (jn @ v) - d / w * a0) / (1.0 + d * (a / w - 1.0)), normal


CASES = [
    ("ur5", Plane([0.45, 0.1, 0.40], [0.0, 0.0, 1.0])),
    ("ur5", Plane([0.45, 0.1, 0.40], [0.3, 0.0, 1.0])),
    ("panda", Sphere([0.35, 0.0, 0.2], 0.25)),
    ("ur5", Cylinder([0.45, 0.0, 0.2], [0.0, 1.0, 0.0], 0.2)),
    ("planar2", Plane([0.45, 0.0, -0.45], [0.0, 0.0, 1.0])),
]


@pytest.mark.parametrize(("name", "surface"), CASES, ids=lambda c: getattr(c, "name", c))
@pytest.mark.parametrize("damping_ratio", [0.0, 0.7])
def test_native_normal_force_is_the_soft_constraint_formula(name, surface, damping_ratio):
    """Frictionless, MuJoCo's solver gives the force of docs/engines.md's (native) to 1e-9
    relative, along the surface's outward normal, at postures 0.5–3 mm inside a plane, a
    tilted plane, a sphere and a cylinder, with random joint velocities and torques (the
    impedance d = 1e-4, then 0.05, where the O(d) terms are 500 times larger); where the
    formula is negative the force is zero (the contact only pushes)."""
    robot = load_robot(name, payload=0.3)
    rng = np.random.default_rng(3)
    for d in (1e-4, 0.05):
        contact = ContactModel(surface, K_F, native=NativeContact(damping_ratio, d, 10.0))
        engine = MuJoCoEngine(robot, contact)
        w = inverse_weight(engine.arm.model)
        b_n = 2.0 * damping_ratio * np.sqrt(K_F / w)
        for depth in (0.5e-3, 3e-3):
            q = _touching(robot, surface, rng, depth)
            v = rng.normal(scale=0.02, size=robot.nq)
            tau = robot.nonlinear_effects(q, np.zeros(robot.nq)) + rng.normal(size=robot.nq)
            engine.reset(q, v)
            engine.state[2 * robot.nq :] = tau
            obs = engine.observe(0.0)
            f_ref, normal = _reference_force(robot, contact, q, v, tau, w, d, b_n)
            if f_ref <= 0.0:  # unilateral: the solver's force is zero, not negative
                np.testing.assert_array_equal(obs.force, 0.0)
                continue
            np.testing.assert_allclose(obs.force, f_ref * normal, rtol=0, atol=1e-9 * f_ref)
            assert obs.f_n == pytest.approx(f_ref, rel=1e-9)


def test_native_presses_k_f_delta_over_one_minus_d_at_rest():
    """At rest under the holding torque of the law's force k_f δ (a₀ = −A k_f δ), MuJoCo's
    force is k_f δ (1 + d A/Ã) / (1 + d (A/Ã − 1)) to 1e-9: the law's plus d k_f δ to first
    order (docs/engines.md: f = k_f δ/(1 − d) once the arm balances it), at d = 1e-4 and 0.1."""
    robot = load_robot("ur5", payload=0.5)
    surface = Plane([0.45, 0.1, 0.40], [0.0, 0.0, 1.0])
    q = _touching(robot, surface, np.random.default_rng(0), 1e-3)
    jn = robot.tool_jacobian(q)[2]
    a = jn @ np.linalg.solve(robot.mass_matrix(q), jn)
    for d in (1e-4, 0.1):
        engine = MuJoCoEngine(robot, ContactModel(surface, K_F, native=NativeContact(0.0, d)))
        w = inverse_weight(engine.arm.model)
        engine.reset(q)
        engine.state[12:] = engine.holding_torque(q)  # the arm pushes with k_f δ = 10 N, at rest
        expected = 10.0 * (1.0 + d * a / w) / (1.0 + d * (a / w - 1.0))
        assert engine.observe(0.0).f_n == pytest.approx(expected, rel=1e-9)
        assert abs(expected - 10.0) > 0.5 * d * 10.0  # (not the law's force)


def test_native_friction_is_viscous_then_projected_onto_the_cone():
    """With μ = 0.3: below μ f_n / b_t of sliding speed the tangential force is −b_t v_t
    (b_t = μ f_ref / v_s); faster, MuJoCo's soft cone returns the Euclidean projection of
    (k_f δ, b_t ‖v_t‖) onto ‖f_t‖ ≤ μ f_n: the normal force grows to (k_f δ + μ b_t ‖v_t‖) /
    (1 + μ²) (docs/engines.md; to 1e-3 relative, the O(d) terms)."""
    robot = load_robot("ur5", payload=0.5)
    surface = Plane([0.45, 0.1, 0.40], [0.0, 0.0, 1.0])
    mu, v_s, f_ref = 0.3, 1e-3, 10.0
    friction = ToolFrictionSpec(mu=mu, smoothing_velocity=v_s)
    engine = MuJoCoEngine(robot, ContactModel(surface, K_F, friction, NativeContact()))
    q = _touching(robot, surface, np.random.default_rng(1), 1e-3)
    b_t = mu * f_ref / v_s
    jp = robot.tool_jacobian(q)[:3]
    for speed in (1e-5, 5e-4, 5e-3, 5e-2):
        v = np.linalg.lstsq(jp, np.array([speed, 0.0, 0.0]), rcond=None)[0]
        engine.reset(q, v)
        engine.state[12:] = engine.holding_torque(q)
        f = engine.observe(0.0).force
        if b_t * speed < mu * K_F * 1e-3:
            expected = np.array([-b_t * speed, 0.0, K_F * 1e-3])
        else:
            f_n = (K_F * 1e-3 + mu * b_t * speed) / (1.0 + mu * mu)
            expected = np.array([-mu * f_n, 0.0, f_n])
        np.testing.assert_allclose(f, expected, rtol=0, atol=1e-3 * np.linalg.norm(expected))
        assert engine.observe(0.0).f_n == pytest.approx(expected[2], rel=1e-3)  # (f·n_out)


@pytest.mark.parametrize(
    ("name", "duration"), [("ur5-plane-known-stiffness", 3.0), ("ur5-plane-payload-pickup", 5.0)]
)
def test_native_closed_loop_matches_the_law_within_order_d(name, duration):
    """The UR5 main job (known stiffness, 3 s) and the payload pickup (the arm's second model,
    with its own Ã and geoms, from t = 4 s) on MuJoCo with its own contact and with the law
    (2.4): the normal force agrees within 3 d f_max (d = 1e-4) at every sample, the joints
    within 1e-6 rad; a deep copy of the native engine runs the same numbers; and on the
    Pinocchio engine the law gives the same force within 1e-6 N of MuJoCo's law (so native vs
    law is the contact's difference alone)."""
    records = {}
    for engine, mode in (("mujoco", "native"), ("mujoco", "law"), ("pinocchio", "law")):
        data = short_scenario(name, {"simulation.engine": engine, "surface.contact": mode},
                              duration)  # fmt: skip
        setup = build_setup(parse_scenario(data))
        if mode == "native":
            setup = copy.deepcopy(setup)
        result = run_setup(setup)
        assert result.status == "ok"
        records[engine, mode] = result.record
    native, law = records["mujoco", "native"], records["mujoco", "law"]
    f_max = law.f_n.max()
    gap = np.abs(native.f_n - law.f_n)
    assert gap.max() <= 3e-4 * f_max
    assert gap.max() > 1e-5  # (two contact models: not the same numbers)
    np.testing.assert_allclose(native.q, law.q, rtol=0, atol=1e-6)
    np.testing.assert_allclose(records["pinocchio", "law"].f_n, law.f_n, rtol=0, atol=1e-6)


def test_native_friction_closed_loop_presses_harder_as_the_cone_predicts():
    """The UR5 main job with μ = 0.3 (v_s = 1 mm/s), 3 s, on both contacts: the native run
    finishes, and while the tool slides (t > 2 s) its normal force is far above the law's, as
    the cone's projection predicts: more than 1.5 times, less than (k_f δ_d + μ b_t v) /
    (1 + μ²) / f_d at the path's speed (the servo's depth at most the planned one)."""
    runs = {}
    for mode in ("law", "native"):
        data = short_scenario("ur5-plane-known-stiffness", {
            "simulation.engine": "mujoco", "surface.contact": mode,
            "surface.friction": {"mu": 0.3, "smoothing_velocity": 1e-3}}, 3.0)  # fmt: skip
        result = run_setup(build_setup(parse_scenario(data)))
        assert result.status in ("ok", "implausible")
        runs[mode] = result.record
    sliding = runs["law"].t > 2.0
    law, native = runs["law"].f_n[sliding].mean(), runs["native"].f_n[sliding].mean()
    b_t, speed = 0.3 * 10.0 / 1e-3, 0.02  # (f_ref = 10 N; 10 cm in 5 s)
    bound = (10.0 + 0.3 * b_t * speed) / (1.0 + 0.09)
    assert 1.5 * law < native < 1.2 * bound


def test_native_friction_splits_the_step_where_its_damping_is_stiff():
    """With v_s = 0.1 mm/s (b_t = μ f_ref / v_s = 3e4 N·s/m) the native friction's viscous
    regime is stiff for RK4 at 1 ms; the engine splits the step by its rule (c_t f_ref h > 1),
    and the tool, pressed at rest and nudged along the surface, comes to rest: slower than
    10 µm/s after 0.3 s (measured 1e-6 m/s; unsplit, RK4 is unstable in the viscous band and
    the tool chatters at 1–2e-4 m/s, bounded by the cone)."""
    robot = load_robot("ur5", payload=0.5)
    surface = Plane([0.45, 0.1, 0.40], [0.0, 0.0, 1.0])
    friction = ToolFrictionSpec(mu=0.3, smoothing_velocity=1e-4)
    engine = MuJoCoEngine(robot, ContactModel(surface, K_F, friction, NativeContact()))
    q = _touching(robot, surface, np.random.default_rng(4), 1e-3)
    jp = robot.tool_jacobian(q)[:3]
    engine.reset(q, np.linalg.lstsq(jp, np.array([2e-4, 1e-4, 0.0]), rcond=None)[0])
    assert engine.tool_friction_stiffness() * 10.0 * 1e-3 > 2.0  # (the split is needed)
    tau = engine.holding_torque(q)
    for k in range(300):
        engine.step(tau, 1, 1e-3, k * 1e-3)
    v = jp @ engine.qdot
    assert np.isfinite(engine.state).all()
    assert np.linalg.norm(v[:2]) < 1e-5


def _scenario(**surface):
    data = short_scenario("ur5-plane-known-stiffness", {"simulation.engine": "mujoco"}, 1.0)
    data["surface"].update(surface)
    return data


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"contact": "native", "gaps": [{"from": 0.02, "to": 0.03}]}, "surface.gaps"),
        ({"contact": "native", "extent": {"from": -0.1, "to": 0.2}}, "surface.extent"),
        (
            {
                "contact": "native",
                "stiffness_patch": {"center": [0.05, 0.0], "radius": 0.02, "stiffness": 5e3},
            },
            "surface.stiffness_patch",
        ),
        ({"native": {"damping_ratio": 0.5}}, "surface.native"),
        ({"contact": "native", "native": {"impedance": 1e-5}}, "surface.native.impedance"),
        ({"contact": "bouncy"}, "surface.contact"),
    ],
)
def test_native_refusals_name_the_field(change, field):
    """What MuJoCo's contact cannot model, or a native setting without it, is refused before a
    run, naming the field."""
    with pytest.raises(ConfigError) as err:
        parse_scenario(_scenario(**change))
    assert err.value.field == field


def test_native_needs_the_mujoco_engine():
    """The Pinocchio engine has the law only: ``surface.contact: native`` on it is refused,
    naming the field and the engine to use."""
    robot = load_robot("planar2")
    contact = ContactModel(Plane([0, 0, 0.5], [0, 0, 1]), K_F, native=NativeContact())
    with pytest.raises(ConfigError, match="mujoco") as err:
        PinocchioEngine(robot, contact)
    assert err.value.field == "surface.contact"


# -- MuJoCo's own integrators (simulation.integrator: mujoco_euler, mujoco_rk4,
#    mujoco_implicitfast), with either contact


@pytest.mark.parametrize("mode", ["law", "native"])
def test_mujoco_euler_is_adcc_euler_and_implicitfast_adds_nothing_here(mode):
    """MuJoCo's semi-implicit Euler (``mj_step``) and adcc's take the same steps: the UR5 main
    job (2 s) gives the same samples to 1e-12 with either contact; ``mujoco_implicitfast`` is
    the same again (MuJoCo's model has no damping, actuator or passive force for it to treat
    implicitly: adcc's friction and servos act through qfrc_applied) to 1e-9."""
    records = {}
    for integrator in ("euler", "mujoco_euler", "mujoco_implicitfast"):
        data = short_scenario("ur5-plane-known-stiffness", {
            "simulation.engine": "mujoco", "surface.contact": mode,
            "simulation.integrator": integrator}, 2.0)  # fmt: skip
        result = run_setup(build_setup(parse_scenario(data)))
        assert result.status == "ok"
        records[integrator] = result.record
    euler = records["euler"]
    np.testing.assert_allclose(records["mujoco_euler"].q, euler.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(records["mujoco_euler"].f_n, euler.f_n, rtol=0, atol=1e-9)
    np.testing.assert_allclose(records["mujoco_implicitfast"].f_n, euler.f_n, rtol=0, atol=1e-9)


def test_mujoco_rk4_holds_the_applied_force_over_its_step():
    """One ``mujoco_rk4`` step in contact with the law equals classical RK4 of Pinocchio's
    forward dynamics with τ + d + J_pᵀ f held at their values at the step's start (MuJoCo's
    behaviour: its applied forces are inputs of the step), to 1e-10; adcc's ``rk4``, which
    evaluates the contact at every stage, is another scheme (1e-7 apart here)."""
    import pinocchio as pin

    robot = load_robot("ur5", payload=0.5)
    surface = Plane([0.45, 0.1, 0.40], [0.0, 0.0, 1.0])
    contact = ContactModel(surface, K_F)
    q0 = _touching(robot, surface, np.random.default_rng(2), 1e-3)
    v0 = np.linspace(-0.2, 0.2, robot.nq)
    tau = robot.nonlinear_effects(q0, np.zeros(robot.nq)) + 0.5
    h = 2e-3
    p, _ = robot.tool_pose(q0)
    held = tau + robot.tool_jacobian(q0)[:3].T @ contact.compute_force(p)[0]

    def qdd(q, v):
        return pin.aba(robot.model, robot.data, q, v, held)

    k1v, k1a = v0, qdd(q0, v0)
    k2v, k2a = v0 + 0.5 * h * k1a, qdd(q0 + 0.5 * h * k1v, v0 + 0.5 * h * k1a)
    k3v, k3a = v0 + 0.5 * h * k2a, qdd(q0 + 0.5 * h * k2v, v0 + 0.5 * h * k2a)
    k4v, k4a = v0 + h * k3a, qdd(q0 + h * k3v, v0 + h * k3a)
    q1 = q0 + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
    v1 = v0 + h / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a)
    states = {}
    for integrator in ("mujoco_rk4", "rk4"):
        engine = MuJoCoEngine(robot, contact, integrator=integrator)
        engine.reset(q0, v0)
        engine.step(tau, 1, h, 0.0)
        states[integrator] = engine.state[: 2 * robot.nq].copy()
    np.testing.assert_allclose(states["mujoco_rk4"], np.concatenate([q1, v1]), rtol=0, atol=1e-10)
    assert np.abs(states["rk4"] - states["mujoco_rk4"]).max() > 1e-8


@pytest.mark.parametrize("engine_cls", [MuJoCoEngine, PinocchioEngine], ids=["mujoco", "pinocchio"])
@pytest.mark.parametrize("integrator", ["rk4", "heun"])
def test_a_step_is_cut_where_the_payload_changes(engine_cls, integrator):
    """A payload change inside a physics step (t = 5.5 ms, steps of 1 ms) cuts the step there:
    20 ms under a held torque in contact end where 0.05 ms steps (the change on a step's
    boundary) end, to the method's order (1e-9 rad/s for RK4, 5e-5 for Heun), and not at the
    state of an arm that changes at a step's end (2e-4 rad/s apart)."""
    light, heavy = load_robot("ur5", payload=0.5), load_robot("ur5", payload=3.5)
    surface = Plane([0.45, 0.1, 0.40], [0.0, 0.0, 1.0])
    contact = ContactModel(surface, K_F)
    q0 = _touching(light, surface, np.random.default_rng(6), 1e-3)
    tau = light.nonlinear_effects(q0, np.zeros(6)) + 0.5

    def final(h, change):
        engine = engine_cls(light, contact, integrator=integrator, changes=[(change, heavy)])
        engine.reset(q0)
        steps = round(0.02 / h)
        for k in range(steps):
            engine.step(tau, 1, h, k * h)
        return engine.state[:12].copy()

    fine = final(5e-5, 5.5e-3)
    cut = final(1e-3, 5.5e-3)
    late = final(1e-3, 6e-3)  # (the arm that changes at the end of the straddled step)
    tol = 1e-9 if integrator == "rk4" else 5e-5
    assert np.abs(cut - fine).max() < tol
    assert np.abs(late - fine).max() > 2e-4

"""Tests of adcc.robots: dynamics identities, Jacobians, closed forms, payload and errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from adcc.exceptions import ConfigError, ModelError
from adcc.robots import ROBOTS, Robot, describe_robots, load_robot, load_urdf, robot_names
from adcc.scenario import load_yaml

G0 = 9.81  # [m/s²], Pinocchio's default gravity magnitude
N_SAMPLES = 4

# A 2-link arm about +y, geometrically identical to planar2 (uniform rods 0.5/0.4 m, 4/3 kg).
URDF_TEMPLATE = """<?xml version="1.0"?>
<robot name="tiny2">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="{i1}" iyz="0" izz="{i1}"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="{i2}" iyz="0" izz="{i2}"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <joint name="elbow" type="{elbow_type}">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="2"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""


def write_urdf(path, elbow_type: str = "revolute"):
    text = URDF_TEMPLATE.format(
        i1=4.0 * 0.5**2 / 12.0, i2=3.0 * 0.4**2 / 12.0, elbow_type=elbow_type
    )
    path.write_text(text)
    return path


CASES = [*robot_names(), "user_urdf"]


@pytest.fixture(scope="module")
def urdf_path(tmp_path_factory):
    return write_urdf(tmp_path_factory.mktemp("urdf") / "tiny2.urdf")


@pytest.fixture(scope="module", params=CASES)
def make_robot(request, urdf_path):
    """Builder ``(payload=0.0) -> Robot`` of every registry robot and of a user URDF."""
    if request.param == "user_urdf":
        return lambda payload=0.0: load_urdf(urdf_path, "tip", payload=payload)
    return lambda payload=0.0: load_robot(request.param, payload=payload)


@pytest.fixture(scope="module")
def robot(make_robot) -> Robot:
    return make_robot()


def random_states(robot: Robot, seed: int = 0, k: int = N_SAMPLES):
    """Seeded random (q, v) inside the joint limits (clipped to ±π)."""
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.lower, -math.pi)
    hi = np.minimum(robot.upper, math.pi)
    for _ in range(k):
        yield rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, robot.nq)


# ----------------------------------------------------------------------- structure


def test_registry_contents():
    assert robot_names() == list(ROBOTS)
    assert {"planar2", "planar3", "ur5", "panda"} <= set(robot_names())
    desc = dict(describe_robots())
    assert list(desc) == robot_names()
    assert all(isinstance(d, str) and d for d in desc.values())


@pytest.mark.parametrize(
    ("name", "n", "planar", "odim", "tool"),
    [
        ("planar2", 2, True, 0, "tool"),
        ("planar3", 3, True, 1, "tool"),
        ("ur5", 6, False, 3, "tool0"),
        ("panda", 7, False, 3, "panda_hand_tcp"),
    ],
)
def test_builtin_attributes(name, n, planar, odim, tool):
    r = load_robot(name)
    assert r.name == name
    assert r.nq == n == r.model.nq == r.model.nv == len(r.joint_names)
    assert r.planar is planar
    assert r.orientation_dim == odim
    assert r.model.frames[r.tool_frame_id].name == tool
    for arr in (r.rated_torque, r.velocity_limit, r.lower, r.upper, r.q_rest):
        assert arr.shape == (n,)
        assert np.all(np.isfinite(arr))
    assert np.all(r.rated_torque > 0) and np.all(r.velocity_limit > 0)
    assert np.all(r.lower < r.upper)
    assert np.all(r.q_rest >= r.lower) and np.all(r.q_rest <= r.upper)
    # The rated torques hold the rest posture against gravity with margin.
    assert np.all(np.abs(r.gravity(r.q_rest)) < 0.8 * r.rated_torque)


def test_builtin_rated_torques_from_urdf():
    np.testing.assert_allclose(load_robot("ur5").rated_torque, [150, 150, 150, 28, 28, 28])
    np.testing.assert_allclose(load_robot("panda").rated_torque, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(load_robot("planar2").rated_torque, [60, 30])


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_spatial_rest_pose_points_down_and_is_nonsingular(name):
    r = load_robot(name)
    _, rot = r.tool_pose(r.q_rest)
    assert rot[:, 2] @ np.array([0.0, 0.0, -1.0]) > 0.99  # tool z axis along world −z
    sv = np.linalg.svd(r.tool_jacobian(r.q_rest), compute_uv=False)
    assert sv[-1] > 0.05


@pytest.mark.parametrize("name", ["planar2", "planar3"])
def test_planar_rest_pose_and_plane(name):
    r = load_robot(name)
    p, _ = r.tool_pose(r.q_rest)
    assert p[0] > 0.1 and p[2] < -0.1  # in front of and below the base
    assert abs(r.q_rest[-1 if r.nq == 2 else 1]) > 0.3  # elbow bent
    for q, _ in random_states(r, seed=3):
        p, rot = r.tool_pose(q)
        jac = r.tool_jacobian(q)
        assert abs(p[1]) < 1e-12
        np.testing.assert_allclose(rot[:, 1], [0.0, 1.0, 0.0], atol=1e-12)
        # Motion in the x–z plane only: no y velocity, angular velocity along y only.
        np.testing.assert_allclose(jac[[1, 3, 5]], 0.0, atol=1e-12)
        np.testing.assert_allclose(jac[4], 1.0, atol=1e-12)
    jac = r.tool_jacobian(r.q_rest)
    rows = [0, 2] if r.orientation_dim == 0 else [0, 2, 4]
    assert np.linalg.svd(jac[rows], compute_uv=False)[-1] > 0.05


def test_planar_sign_convention():
    """A positive rotation about +y turns +x towards −z: positive q1 moves the arm down."""
    r = load_robot("planar2")
    p0, _ = r.tool_pose(np.zeros(2))
    np.testing.assert_allclose(p0, [0.9, 0.0, 0.0], atol=1e-12)
    p, _ = r.tool_pose(np.array([math.pi / 2, 0.0]))
    np.testing.assert_allclose(p, [0.0, 0.0, -0.9], atol=1e-12)


# ------------------------------------------------------------------------ dynamics


def test_mass_matrix_symmetric_positive_definite(robot):
    for q, _ in random_states(robot, seed=1):
        m = robot.mass_matrix(q)
        assert m.shape == (robot.nq, robot.nq)
        np.testing.assert_array_equal(m, m.T)
        assert np.linalg.eigvalsh(m)[0] > 0.0


def test_skew_symmetry_of_mdot_minus_2c(robot):
    """Ṁ − 2C is skew-symmetric (paper eq. 2.3); Ṁ from central differences along q̇."""
    h = 1e-6
    for q, v in random_states(robot, seed=2):
        mdot = (robot.mass_matrix(q + h * v) - robot.mass_matrix(q - h * v)) / (2.0 * h)
        c = robot.coriolis_matrix(q, v)
        n = mdot - 2.0 * c
        scale = np.linalg.norm(robot.mass_matrix(q)) * max(1.0, np.linalg.norm(v))
        assert np.linalg.norm(n + n.T) <= 1e-6 * scale
        assert abs(v @ (0.5 * mdot - c) @ v) <= 1e-6 * scale * (v @ v)
        # Guard against a trivially zero C: C must carry the velocity-dependent torques.
        np.testing.assert_allclose(
            c @ v + robot.gravity(q), robot.nonlinear_effects(q, v), atol=1e-9 * scale
        )


def test_nonlinear_effects_against_rnea(robot):
    for q, v in random_states(robot, seed=4):
        ref = pin.rnea(robot.model, robot.model.createData(), q, v, np.zeros(robot.nq))
        np.testing.assert_allclose(robot.nonlinear_effects(q, v), ref, atol=1e-10)
        ref_g = pin.rnea(robot.model, robot.model.createData(), q, 0 * v, 0 * v)
        np.testing.assert_allclose(robot.gravity(q), ref_g, atol=1e-10)


def test_tool_jacobian_against_finite_differences(robot):
    h = 1e-6
    for q, _ in random_states(robot, seed=5):
        jac = robot.tool_jacobian(q)
        assert jac.shape == (6, robot.nq)
        fd = np.zeros((6, robot.nq))
        for k in range(robot.nq):
            e = np.zeros(robot.nq)
            e[k] = h
            p_plus, r_plus = robot.tool_pose(q + e)
            p_minus, r_minus = robot.tool_pose(q - e)
            fd[:3, k] = (p_plus - p_minus) / (2.0 * h)
            fd[3:, k] = pin.log3(r_plus @ r_minus.T) / (2.0 * h)
        np.testing.assert_allclose(jac, fd, atol=1e-6)
        p, jac2 = robot.tool_position_and_jacobian(q)
        np.testing.assert_allclose(p, robot.tool_pose(q)[0], atol=1e-14)
        np.testing.assert_allclose(jac2, jac, atol=1e-14)


def test_forward_dynamics_inverts_the_equation_of_motion(robot):
    rng = np.random.default_rng(6)
    for q, v in random_states(robot, seed=6):
        tau = rng.uniform(-1.0, 1.0, robot.nq) * robot.rated_torque
        f = rng.uniform(-20.0, 20.0, 3)
        jp = robot.tool_jacobian(q)[:3]
        for force in (None, f):
            qdd = robot.forward_dynamics(q, v, tau, force)
            ext = np.zeros(robot.nq) if force is None else jp.T @ force
            lhs = robot.mass_matrix(q) @ qdd + robot.coriolis_matrix(q, v) @ v + robot.gravity(q)
            np.testing.assert_allclose(lhs - ext, tau, atol=1e-8 * (1 + np.abs(tau).max()))
        np.testing.assert_allclose(
            robot.forward_dynamics(q, v, tau, np.zeros(3)), robot.forward_dynamics(q, v, tau)
        )


def test_forward_dynamics_accepts_lists():
    r = load_robot("planar2")
    q, v, tau, f = [0.3, 1.0], [0.1, -0.2], [1.0, 2.0], [3.0, 0.0, -4.0]
    ref = r.forward_dynamics(np.array(q), np.array(v), np.array(tau), np.array(f))
    np.testing.assert_allclose(r.forward_dynamics(q, v, tau, f), ref)
    np.testing.assert_allclose(r.tool_position_and_jacobian(q)[0], r.tool_pose(q)[0])


def test_static_force_balance_planar2():
    """A tool force f is balanced at rest by τ = g(q) − J_pᵀ f (sign of the force mapping)."""
    r = load_robot("planar2")
    q = np.array([0.4, 0.9])
    f = np.array([0.0, 0.0, -10.0])  # push down on the tool
    tau = r.gravity(q) - r.tool_jacobian(q)[:3].T @ f
    np.testing.assert_allclose(r.forward_dynamics(q, np.zeros(2), tau, f), 0.0, atol=1e-10)
    # Pushing down at the tool requires more holding torque at the shoulder (more negative).
    assert tau[0] < r.gravity(q)[0] - 1.0


def planar2_closed_form(q, v):
    """Two-link planar arm with uniform rods: M, C, g.

    Siciliano, Sciavicco, Villani, Oriolo, "Robotics: Modelling, Planning and Control",
    Springer 2009, §7.3.2 (two-link planar arm), with l_Ci = l_i/2, I_li = m_i l_i²/12 and no
    motor inertia. M and C are unchanged by our axis convention (rotation about +y, positive q
    moving down, gravity −z); the gravity vector changes sign: g = −g_Siciliano.
    """
    l1, l2 = 0.5, 0.4
    m1, m2 = 4.0, 3.0
    a1, a2 = l1 / 2, l2 / 2
    i1, i2 = m1 * l1**2 / 12, m2 * l2**2 / 12
    c1, c2, c12 = math.cos(q[0]), math.cos(q[1]), math.cos(q[0] + q[1])
    s2 = math.sin(q[1])
    m11 = i1 + m1 * a1**2 + i2 + m2 * (l1**2 + a2**2 + 2 * l1 * a2 * c2)
    m12 = i2 + m2 * (a2**2 + l1 * a2 * c2)
    m22 = i2 + m2 * a2**2
    h = -m2 * l1 * a2 * s2
    mass = np.array([[m11, m12], [m12, m22]])
    cor = np.array([[h * v[1], h * (v[0] + v[1])], [-h * v[0], 0.0]])
    g_sic = np.array([(m1 * a1 + m2 * l1) * G0 * c1 + m2 * a2 * G0 * c12, m2 * a2 * G0 * c12])
    s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
    tool = np.array([l1 * c1 + l2 * c12, 0.0, -(l1 * s1 + l2 * s12)])
    return mass, cor, -g_sic, tool


@pytest.mark.parametrize("source", ["planar2", "user_urdf"])
def test_planar2_against_closed_form(source, urdf_path):
    r = load_robot("planar2") if source == "planar2" else load_urdf(urdf_path, "tip")
    rng = np.random.default_rng(7)
    for _ in range(6):
        q = rng.uniform(-math.pi, math.pi, 2)
        v = rng.uniform(-3.0, 3.0, 2)
        mass, cor, grav, tool = planar2_closed_form(q, v)
        np.testing.assert_allclose(r.mass_matrix(q), mass, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(r.coriolis_matrix(q, v), cor, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(r.gravity(q), grav, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(r.tool_pose(q)[0], tool, atol=1e-12)
        tau = rng.uniform(-10, 10, 2)
        qdd = np.linalg.solve(mass, tau - cor @ v - grav)
        np.testing.assert_allclose(r.forward_dynamics(q, v, tau), qdd, rtol=1e-8, atol=1e-9)


# ------------------------------------------------------------------------- payload


def test_payload_is_a_point_mass_at_the_tool(make_robot):
    m = 1.7
    r0, r1 = make_robot(), make_robot(payload=m)
    assert r1.payload == m and r0.payload == 0.0
    gvec = np.array(r0.model.gravity.linear)
    np.testing.assert_allclose(gvec, [0.0, 0.0, -G0])
    for q, _ in random_states(r0, seed=8, k=3):
        jp = r0.tool_jacobian(q)[:3]
        # Potential energy m g0 z_tool: its gradient is −J_pᵀ (m g_vec).
        np.testing.assert_allclose(r1.gravity(q) - r0.gravity(q), -jp.T @ (m * gvec), atol=1e-9)
        # Kinetic energy ½ m |J_p q̇|²: the inertia grows by m J_pᵀ J_p.
        np.testing.assert_allclose(r1.mass_matrix(q) - r0.mass_matrix(q), m * jp.T @ jp, atol=1e-9)


def test_payload_does_not_leak_between_robots():
    heavy = load_robot("ur5", payload=5.0)
    light = load_robot("ur5")
    assert heavy.model is not light.model
    assert sum(i.mass for i in light.model.inertias) == pytest.approx(
        sum(i.mass for i in heavy.model.inertias) - 5.0
    )
    q = light.q_rest
    np.testing.assert_allclose(light.gravity(q), load_robot("ur5").gravity(q))


# -------------------------------------------------------------------------- errors


def test_negative_payload_is_a_config_error(urdf_path):
    with pytest.raises(ConfigError) as err:
        load_robot("planar2", payload=-1.0)
    assert err.value.field == "robot.payload"
    with pytest.raises(ConfigError):
        load_urdf(urdf_path, "tip", payload=-0.1)
    with pytest.raises(ConfigError):
        load_robot("planar3", payload=float("nan"))


def test_unknown_robot_name():
    with pytest.raises(ConfigError) as err:
        load_robot("kuka")
    assert "ur5" in str(err.value)


def test_missing_urdf(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(ModelError) as err:
        load_urdf(path, "tool")
    assert str(path) in str(err.value)


def test_unknown_tool_frame(urdf_path):
    with pytest.raises(ModelError) as err:
        load_urdf(urdf_path, "flange")
    msg = str(err.value)
    assert "flange" in msg and "tip" in msg and "link2" in msg


@pytest.mark.parametrize(
    ("kind", "word"), [("prismatic", "not revolute"), ("continuous", "continuous")]
)
def test_non_revolute_joint_is_refused(tmp_path, kind, word):
    path = write_urdf(tmp_path / f"{kind}.urdf", elbow_type=kind)
    with pytest.raises(ModelError, match="elbow") as err:
        load_urdf(path, "tip")
    assert word in str(err.value)
    # Locking the offending joint leaves a valid 1-joint robot.
    r = load_urdf(path, "tip", locked_joints={"elbow": 0.0})
    assert r.nq == 1 and r.joint_names == ["shoulder"]
    np.testing.assert_allclose(r.tool_pose(np.zeros(1))[0], [0.9, 0.0, 0.0], atol=1e-12)


def test_unknown_locked_joint(urdf_path):
    with pytest.raises(ModelError, match="wrist"):
        load_urdf(urdf_path, "tip", locked_joints={"wrist": 0.0})


def test_user_urdf_attributes(urdf_path):
    r = load_urdf(urdf_path, "tip", name="mine")
    assert r.name == "mine" and r.nq == 2 and r.joint_names == ["shoulder", "elbow"]
    assert r.planar is False and r.orientation_dim == 0
    np.testing.assert_allclose(r.rated_torque, [50, 20])
    np.testing.assert_allclose(r.velocity_limit, [2, 2])
    np.testing.assert_allclose(r.lower, [-3, -3])
    np.testing.assert_allclose(r.upper, [3, 3])
    assert load_urdf(urdf_path, "tip").name == "tiny2"


# ------------------------------------------------------- determinism, finiteness, aliasing


def test_contract_two_robots_of_one_model_give_the_same_finite_numbers(robot, make_robot):
    """A contract (each robot its own model and data, nothing shared or left over); the values
    themselves are checked against Pinocchio's and finite differences by the tests above."""
    other = make_robot()  # a fresh robot with its own model and data
    for q, v in random_states(robot, seed=9, k=2):
        tau = np.ones(robot.nq)
        f = np.array([1.0, -2.0, 3.0])
        outs = [
            robot.mass_matrix(q),
            robot.coriolis_matrix(q, v),
            robot.gravity(q),
            robot.nonlinear_effects(q, v),
            *robot.tool_pose(q),
            robot.tool_jacobian(q),
            robot.forward_dynamics(q, v, tau, f),
            *robot.tool_position_and_jacobian(q),
        ]
        again = [
            other.mass_matrix(q),
            other.coriolis_matrix(q, v),
            other.gravity(q),
            other.nonlinear_effects(q, v),
            *other.tool_pose(q),
            other.tool_jacobian(q),
            other.forward_dynamics(q, v, tau, f),
            *other.tool_position_and_jacobian(q),
        ]
        for a, b in zip(outs, again, strict=True):
            assert np.all(np.isfinite(a))
            np.testing.assert_array_equal(a, b)


def test_returned_arrays_are_not_overwritten(robot):
    (q1, v1), (q2, v2) = list(random_states(robot, seed=10, k=2))
    tau = np.zeros(robot.nq)
    f = np.array([0.0, 0.0, -5.0])
    first = [
        robot.mass_matrix(q1),
        robot.gravity(q1),
        robot.coriolis_matrix(q1, v1),
        robot.forward_dynamics(q1, v1, tau, f),
        robot.forward_dynamics(q1, v1, tau),
        *robot.tool_pose(q1),
        *robot.tool_position_and_jacobian(q1),
    ]
    saved = [a.copy() for a in first]
    robot.mass_matrix(q2)
    robot.gravity(q2)
    robot.coriolis_matrix(q2, v2)
    robot.forward_dynamics(q2, v2, tau + 1.0, -f)
    robot.forward_dynamics(q2, v2, tau + 1.0)
    robot.tool_pose(q2)
    robot.tool_position_and_jacobian(q2)
    for a, b in zip(first, saved, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_urdf_chain_with_parallel_axes_runs_as_a_planar_arm(urdf_path, tmp_path):
    """robot.planar: true plans a user's planar URDF chain like planar2 (x and z), and the run
    reaches the wanted force; without it the scenario is refused with a hint (it used to be
    planned as a spatial arm and its IK failed); a spatial URDF with planar: true is refused."""

    from adcc.exceptions import ConfigError
    from adcc.run import run_setup
    from adcc.scenario import build_setup, parse_scenario

    data = load_yaml((Path(__file__).parent.parent / "scenarios"
                           / "planar2-line-known-stiffness.yaml").read_text())  # fmt: skip
    data["robot"] = {"urdf": str(urdf_path), "tool_frame": "tip", "payload": 0.5,
                     "planar": True}  # fmt: skip
    data["task"]["duration"] = 3.0
    data["plant"] = {}
    setup = build_setup(parse_scenario(data))
    assert setup.robot.planar and setup.robot.orientation_dim == 0
    result = run_setup(setup)
    assert result.record.status == "ok"
    assert result.metrics["force_final_error"] < 0.2
    data["robot"]["planar"] = False
    with pytest.raises(ConfigError, match=r"robot\.planar"):
        build_setup(parse_scenario(data))
    from adcc.robots.registry import UR5_URDF, find_example_robot_data_file

    with pytest.raises(ConfigError, match="shoulder_pan_joint"):
        load_urdf(find_example_robot_data_file(UR5_URDF), "tool0", planar=True)

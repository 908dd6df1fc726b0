"""The unknown-stiffness online planner (3.33)–(3.34) as a compiled reference source.

(a) the analytic tool twist of :class:`ToolTarget` against finite differences of its pose;
(b) on a held target with a constant measured force, q_d converges to the inverse kinematics of
the scheduled depth; (c) one compiled step against an independent Python re-derivation;
(d) damped pseudo-inverses are counted near a singular target; and the Python API around the
kernel (continuous mode, state, compiled callers).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from numba import types

from adcc._jit import jit
from adcc.exceptions import PlanningError
from adcc.planning import MotionModificationGenerator, ToolTarget, UnknownStiffnessPlanner
from adcc.planning.online import P_TARGET, ROW_SIZE, online_step
from adcc.planning.targets import TP_AXIS
from adcc.robots import load_robot
from adcc.signatures import REFERENCE_STEP
from adcc.surfaces import Cylinder, Plane, Sphere
from adcc.tasks import ConstantForce
from adcc.tasks.path import HoldPath, LinePath
from adcc.types import make_observation, pack_observation, reference_size

DT = 1.0e-3  # [s]


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def observation(q, f_n: float, depth: float, t: float = 0.0):
    """A sensed Observation with the normal force f_n [N] and the depth [m] that matter here."""
    return make_observation(t, q, np.zeros(len(q)), force=[0.0, 0.0, f_n], depth=depth)


# --------------------------------------------------------------------- (a) analytic twist

SPATIAL_TARGETS = {
    "plane": Plane([0.3, 0.1, 0.2], [0.2, -0.1, 1.0]),
    "sphere": Sphere([0.4, 0.0, 0.0], 0.3),
    "cylinder": Cylinder([0.4, 0.0, 0.0], [0.1, 1.0, 0.3], 0.25),
}
PLANAR_TARGETS = {
    "plane": Plane([0.0, 0.0, -0.4], [0.3, 0.0, 1.0]),
    "sphere": Sphere([0.5, 0.0, -0.6], 0.3),
    "cylinder": Cylinder([0.5, 0.0, -0.6], [0.0, 1.0, 0.0], 0.25),
}


def finite_difference_twist(target, x_c, x_c_dot, depth, depth_dot, h=1e-6):
    """Central difference of the pose along the motion: [Δp; log₃(R₊R₋ᵀ)] / 2h."""
    x_c, x_c_dot = np.atleast_1d(x_c), np.atleast_1d(x_c_dot)
    p_p, R_p = target.compute_pose(x_c + h * x_c_dot, depth + h * depth_dot)
    p_m, R_m = target.compute_pose(x_c - h * x_c_dot, depth - h * depth_dot)
    return np.concatenate([(p_p - p_m) / (2 * h), pin.log3(R_p @ R_m.T) / (2 * h)])


@pytest.mark.parametrize("shape", sorted(SPATIAL_TARGETS))
@pytest.mark.parametrize("axis", [None, [0.3, -0.5, 0.8]])
def test_spatial_twist_is_the_derivative_of_the_pose(shape, axis):
    target = ToolTarget(SPATIAL_TARGETS[shape], planar=False, reference_axis=axis)
    for x_c, x_c_dot, depth, depth_dot in [
        ([0.05, -0.03], [0.7, -0.4], 4e-3, 0.3),
        ([-0.1, 0.08], [-0.2, 0.9], 0.0, -0.05),
        ([0.0, 0.0], [0.0, 0.0], 1e-3, 0.0),
    ]:
        twist = target.compute_twist(x_c, x_c_dot, depth, depth_dot)
        want = finite_difference_twist(target, x_c, x_c_dot, depth, depth_dot)
        np.testing.assert_allclose(twist, want, rtol=0, atol=1e-7)
        _, R = target.compute_pose(x_c, depth)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        n_out = SPATIAL_TARGETS[shape].compute_frame(np.asarray(x_c, float))[:, 2]
        np.testing.assert_allclose(R[:, 2], -n_out, atol=1e-15)  # tool z into the surface


@pytest.mark.parametrize("shape", sorted(PLANAR_TARGETS))
def test_planar_twist_is_the_derivative_of_the_pose(shape):
    target = ToolTarget(PLANAR_TARGETS[shape], planar=True)
    for x_c, x_c_dot, depth, depth_dot in [([0.05], [0.7], 4e-3, 0.3), ([-0.1], [-0.2], 0.0, 0.1)]:
        twist = target.compute_twist(x_c, x_c_dot, depth, depth_dot)
        want = finite_difference_twist(target, x_c, x_c_dot, depth, depth_dot)
        np.testing.assert_allclose(twist, want, rtol=0, atol=1e-7)
        assert twist[1] == 0.0 and twist[3] == 0.0 and twist[5] == 0.0  # stays in the x–z plane
        _, R = target.compute_pose(x_c, depth)
        np.testing.assert_array_equal(R[:, 1], [0.0, 1.0, 0.0])


def test_axis_normal_to_the_surface_is_an_error():
    target = ToolTarget(Plane([0, 0, 0], [0, 0, 1]), planar=False, reference_axis=[0, 0, 1])
    with pytest.raises(PlanningError, match="normal to the surface"):
        target.compute_pose([0.0, 0.0], 0.0, 1.5)
    with pytest.raises(PlanningError, match=r"t = 1\.5000 s"):
        target.compute_twist([0.0, 0.0], [0.1, 0.0], 0.0, 0.0, 1.5)


# ------------------------------------------------------------------------ planner set-ups


def ur5_sphere_planner(robot, variant="estimated_stiffness", path=None, **kwargs):
    """UR5 on a sphere whose top is below the tool at rest (x_c = 0 there)."""
    surface = Sphere([0.45, 0.1, 0.1], 0.3)
    path = path or LinePath([0.0, 0.0], [0.1, 0.05], 1.0)
    gen = MotionModificationGenerator(
        variant, lambda_f=1.0, gain=30.0 if variant == "estimated_stiffness" else 1e-4
    )
    return UnknownStiffnessPlanner(robot, surface, ConstantForce(10.0), path, gen, **kwargs)


def panda_sphere_planner(robot, path=None, **kwargs):
    surface = Sphere([0.35, 0.0, 0.2], 0.25)
    path = path or LinePath([-0.05, 0.0], [0.05, 0.02], 1.0)
    gen = MotionModificationGenerator("estimated_stiffness", lambda_f=1.0, gain=30.0)
    return UnknownStiffnessPlanner(robot, surface, ConstantForce(8.0), path, gen, **kwargs)


# ------------------------------------------------------------- (b) held target convergence


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_held_target_converges_to_the_ik_of_the_scheduled_depth(arm, ur5, panda):
    """paper variant, f_m held: δ_d → κ_f (f_nd − f_m)/λ_f and q_d → Ψ⁻¹(x_d(δ_d))."""
    lam, kappa, f_nd, f_m = 5.0, 1e-3, 10.0, 4.0
    robot = ur5 if arm == "ur5" else panda
    surface = Sphere([0.45, 0.1, 0.1], 0.3) if arm == "ur5" else Sphere([0.35, 0.0, 0.2], 0.25)
    hold = [0.02, 0.01]
    gen = MotionModificationGenerator("paper", lambda_f=lam, gain=kappa)
    planner = UnknownStiffnessPlanner(robot, surface, ConstantForce(f_nd), HoldPath(hold), gen,
                                      null_gain=5.0)  # fmt: skip
    depth_star = kappa * (f_nd - f_m) / lam
    steps = 4000
    for k in range(steps):
        ref = planner.step(k * DT, observation(planner.q_d, f_m, 0.0), DT)
    assert ref.f_nd == f_nd
    np.testing.assert_array_equal(ref.x_cd, hold)
    assert gen.depth == pytest.approx(depth_star, rel=1e-6)
    assert planner.state[robot.nq] == gen.depth  # the generator's state is the planner's
    p, R = planner.target.compute_pose(hold, gen.depth)
    q_ik = planner.ik.solve(p, R, planner.q_d)
    np.testing.assert_allclose(planner.q_d, q_ik, atol=1e-7)
    np.testing.assert_allclose(ref.qdot_d, 0.0, atol=1e-5)
    assert planner.info() == {"damped_steps": 0, "first_damped_time": None}


# ------------------------------------------------------- (c) one step, re-derived in Python


def python_step(robot, surface, force, path, coordinate_index, axis, gen, q_d, gen_state, t,
                dt, f_m, depth_m, k_c, k_null, sigma_bar, rows, q_rest, v_bar=np.inf,
                w_bar=np.inf):  # fmt: skip
    """One planner step written from the equations with NumPy and Pinocchio's Python API.

    v_bar, w_bar: the bounds [m/s], [rad/s] on the translation and rotation of K_c e_x.

    The generator is ``estimated_stiffness``; the surface a sphere (ṅ = ṗ_surface / R).
    Returns (Reference as a flat array, new q_d, new generator state, damped, k̂_f used).
    """
    lam, alpha, max_depth = gen.lambda_f, gen.gain, gen.max_depth
    depth, s_fd, s_dd = gen_state
    f_nd = float(force.compute(t))
    x_c = np.zeros(2)
    x_c_dot = np.zeros(2)
    x_c[coordinate_index] = path.compute(t)
    x_c_dot[coordinate_index] = path.compute_velocity(t)
    # stiffness estimate, then (3.33)
    if depth_m >= gen.min_depth and f_m > 0:
        a = 1.0 - math.exp(-dt / gen.estimator_time)
        s_fd += a * (f_m * depth_m - s_fd)
        s_dd += a * (depth_m**2 - s_dd)
    k_hat = s_fd / s_dd
    rate = (alpha / k_hat) * (f_nd - f_m) - lam * (depth - f_nd / k_hat)
    if (depth >= max_depth and rate > 0) or (depth <= -max_depth and rate < 0):
        rate = 0.0
    # x_d and ẋ_d, orientation rate as vee(Ṙ Rᵀ)
    p_d = surface.compute_point(x_c, depth)
    n = surface.compute_frame(x_c)[:, 2]
    n_dot = surface.compute_point_velocity(x_c, x_c_dot, 0.0, 0.0) / surface.radius
    b = axis - (axis @ n) * n
    b_dot = -(axis @ n_dot) * n - (axis @ n) * n_dot
    x = b / np.linalg.norm(b)
    x_dot = (np.eye(3) - np.outer(x, x)) @ b_dot / np.linalg.norm(b)
    z, z_dot = -n, -n_dot
    y = np.cross(z, x)
    y_dot = np.cross(z_dot, x) + np.cross(z, x_dot)
    R_d = np.column_stack([x, y, z])
    Omega = np.column_stack([x_dot, y_dot, z_dot]) @ R_d.T
    omega = 0.5 * np.array([Omega[2, 1] - Omega[1, 2], Omega[0, 2] - Omega[2, 0],
                            Omega[1, 0] - Omega[0, 1]])  # fmt: skip
    twist = np.concatenate([surface.compute_point_velocity(x_c, x_c_dot, depth, rate), omega])
    # (3.34) with CLIK, damping and the posture term
    p, R = robot.tool_pose(q_d)
    J = robot.tool_jacobian(q_d)[rows]
    corr = k_c * np.concatenate([p_d - p, pin.log3(R_d @ R.T)])
    for part, bound in (([r for r in rows if r < 3], v_bar), ([r for r in rows if r >= 3], w_bar)):
        size = np.linalg.norm(corr[part])
        if size > bound:
            corr[part] *= bound / size
    x_dot_d = twist[rows] + corr[rows]
    s_min = np.linalg.svd(J, compute_uv=False)[-1]
    lam2 = sigma_bar**2 - s_min**2 if s_min < sigma_bar else 0.0
    J_pinv = J.T @ np.linalg.inv(J @ J.T + lam2 * np.eye(len(rows)))
    v_d = J_pinv @ x_dot_d
    if robot.nq > len(rows):
        v_d += (np.eye(robot.nq) - J_pinv @ J) @ (k_null * (q_rest - q_d))
    ref = np.concatenate([q_d, v_d, x_c, [f_nd, depth]])
    new_depth = min(max(depth + dt * rate, -max_depth), max_depth)
    return ref, q_d + dt * v_d, np.array([new_depth, s_fd, s_dd]), s_min < sigma_bar, k_hat


@pytest.mark.parametrize(
    "bounds",
    [(np.inf, np.inf), (0.05, 0.5), (0.2, 0.01)],
    ids=["unbounded", "default-bounds", "rotation-bound"],
)
@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_compiled_step_matches_a_python_rederivation(arm, bounds, ur5, panda):
    """The CLIK error here (0.02 rad per joint) makes K_c e_x large: the default bounds act on
    both parts, (0.2, 0.01) on the rotation only, and the unbounded case is (G4) itself."""
    robot = ur5 if arm == "ur5" else panda
    make = ur5_sphere_planner if arm == "ur5" else panda_sphere_planner
    planner = make(robot, catch_up_speed=bounds[0], catch_up_rate=bounds[1])
    n = robot.nq
    rng = np.random.default_rng(3)
    axis = robot.tool_pose(robot.q_rest)[1][:, 0]  # the tool x axis at the rest posture
    for t in (0.0, 0.37, 0.81):
        q_d = planner.q_initial + 0.02 * rng.standard_normal(n)  # a CLIK error to correct
        gen_state = np.array([1.2e-3, 1.1e4 * 1.0e-6, 1.0e-6])  # δ_d, ⟨fδ⟩, ⟨δ²⟩
        planner.q_d = q_d
        planner.state[n : n + 3] = gen_state
        f_m, depth_m = 6.0, 8.0e-4
        ref = planner.step(t, observation(q_d, f_m, depth_m, t), DT)
        want, q_next, g_next, damped, _ = python_step(
            robot, planner.target.surface, planner.force, planner.path,
            planner.target.coordinate_index, axis, planner.generator, q_d, gen_state, t, DT,
            f_m, depth_m, planner.clik_gain, planner.null_gain, planner.singular_value,
            planner.ik.rows, planner.ik.q_rest, *bounds,
        )  # fmt: skip
        assert not damped
        got = np.concatenate([ref.q_d, ref.qdot_d, ref.x_cd, [ref.f_nd, ref.depth_d]])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)
        assert np.abs(ref.qdot_d).max() > 0.1  # the check is not vacuous
        np.testing.assert_allclose(planner.q_d, q_next, rtol=0, atol=1e-10)
        np.testing.assert_allclose(planner.state[n : n + 3], g_next, rtol=1e-12, atol=1e-18)
    # the signals are the values before the update (as recorded at the instant)
    planner.state[n : n + 3] = [1.2e-3, 1.1e4 * 1.0e-6, 1.0e-6]
    rows = planner.compute_rows(np.array([0.2]))
    sig = np.zeros(planner.signal_size)
    out = np.zeros(reference_size(n))
    obs = pack_observation(observation(planner.q_d, 6.0, 8.0e-4, 0.2))
    assert online_step(planner.params, planner.state, obs, rows[0], 0.2, DT, out, sig) == 0
    np.testing.assert_allclose(sig, [1.2e-3, 1.1e4], rtol=1e-15)
    assert planner.split_signals(sig[None]).keys() == {"depth_d", "stiffness_estimate"}


def test_rows_are_the_open_loop_task_values(ur5):
    path = LinePath([0.0, 0.0], [0.1, 0.05], 1.0)
    planner = ur5_sphere_planner(ur5, path=path)
    t = np.linspace(0.0, 1.2, 7)
    rows = planner.compute_rows(t)
    assert rows.shape == (7, ROW_SIZE)
    np.testing.assert_array_equal(rows[:, 0], 10.0)
    np.testing.assert_array_equal(rows[:, 1:3], path.compute_array(t))
    np.testing.assert_array_equal(rows[:, 3:5], path.compute_velocity_array(t))


# ------------------------------------------------------------------ (d) damped pseudo-inverse


def test_damped_steps_are_counted_near_a_singular_target():
    """planar2 pushed along a floor past its reach: J_x loses rank, the rates stay bounded."""
    robot = load_robot("planar2")
    surface = Plane([0.0, 0.0, -0.3], [0.0, 0.0, 1.0])  # reach along it: x ≈ 0.8485 m
    path = LinePath([0.80], [0.86], 1.0)
    gen = MotionModificationGenerator("paper", lambda_f=1.0, gain=1e-4)
    # past the reach the task error grows: unbounded correction, so that (G4) is checked as is
    planner = UnknownStiffnessPlanner(robot, surface, ConstantForce(5.0), path, gen,
                                      catch_up_speed=np.inf, catch_up_rate=np.inf)  # fmt: skip
    thr = planner.singular_value
    rows = planner.ik.rows
    s_min, q_hist, v_hist = [], [], []
    for k in range(1200):
        q_hist.append(planner.q_d)
        ref = planner.step(k * DT, observation(planner.q_d, 5.0, 0.0), DT)
        v_hist.append(ref.qdot_d)
        assert np.isfinite(ref.qdot_d).all() and np.abs(ref.qdot_d).max() < 50.0
        s_min.append(np.linalg.svd(robot.tool_jacobian(q_hist[-1])[rows], compute_uv=False)[-1])
    damped = np.array(s_min) < thr
    # a damped step: q̇_d = J_xᵀ(J_xJ_xᵀ + λ²I)⁻¹(ẋ_d + K_c e_x) with λ² = σ̄² − σ_min²
    k = int(np.argmax(damped)) + 50
    assert damped[k]
    x_c, x_c_dot = path.compute(k * DT), path.compute_velocity(k * DT)
    p_d, R_d = planner.target.compute_pose(x_c, 0.0)
    twist = planner.target.compute_twist(x_c, x_c_dot, 0.0, 0.0)  # δ_d = 0 = δ̇_d: f_m = f_nd
    err, J = planner.ik.compute_error(q_hist[k], p_d, R_d)
    A = J @ J.T + (thr**2 - s_min[k] ** 2) * np.eye(rows.size)
    want = J.T @ np.linalg.solve(A, twist[rows] + planner.clik_gain * err)
    np.testing.assert_allclose(v_hist[k], want, rtol=1e-9, atol=1e-12)
    info = planner.info()
    assert damped.sum() > 100
    assert info["damped_steps"] == int(damped.sum())
    assert info["first_damped_time"] == pytest.approx(int(np.argmax(damped)) * DT, abs=1e-12)
    assert 0.2 < info["first_damped_time"] < 1.0
    assert isinstance(info["damped_steps"], int)
    planner.reset()
    assert planner.info() == {"damped_steps": 0, "first_damped_time": None}
    np.testing.assert_array_equal(planner.q_d, planner.q_initial)


# ----------------------------------------------------------------- Python API, compiled use


def test_continuous_mode_rate_law_agrees_with_the_step(ur5):
    """The rate law (REFERENCE_RATE) of the continuous mode: the step's q̇_d and δ̇_d, the
    limit of the estimate's update, the Reference of the step, and no change of the state."""
    planner = ur5_sphere_planner(ur5)
    n = ur5.nq
    planner.state[:n] += 0.01
    planner.state[n] = 1e-3
    x = planner.state.copy()
    obs = pack_observation(observation(x[:n], 6.0, 8e-4, 0.3))
    ref_c, dr = planner.compute_rate(0.3, obs)
    np.testing.assert_array_equal(planner.state, x)  # the state is not changed
    assert dr.shape == planner.state.shape
    v_d, rate = planner.compute_rates(0.3, x[:n], 6.0)
    np.testing.assert_array_equal(dr[:n], v_d)
    assert dr[n] == rate
    tau = planner.generator.estimator_time
    want = [(6.0 * 8e-4 - x[n + 1]) / tau, (8e-4**2 - x[n + 2]) / tau]
    np.testing.assert_allclose(dr[n + 1 : n + 3], want, rtol=1e-14)
    np.testing.assert_array_equal(dr[n + 3 :], 0.0)  # counters and latch: not integrated
    np.testing.assert_array_equal(ref_c[:n], x[:n])
    np.testing.assert_array_equal(ref_c[n : 2 * n], v_d)
    np.testing.assert_array_equal(
        ref_c[2 * n :], [*planner.compute_rows([0.3])[0, 1:3], 10.0, 1e-3]
    )
    # the sampled step at the same state: the same Reference (depth 0: no estimate update)
    planner.state[:] = x
    ref = planner.step(0.3, observation(x[:n], 6.0, 0.0), DT)
    np.testing.assert_array_equal(ref.qdot_d, v_d)
    np.testing.assert_array_equal(ref.q_d, ref_c[:n])
    assert planner.record() == {
        "depth_d": planner.generator.depth,
        "stiffness_estimate": planner.generator.stiffness_estimate,
    }


def test_continuous_guards_update_the_latch_as_the_sampled_periods(ur5):
    """Crossing the contact guard: losing contact under a wanted force sets the hold with
    δ_c = δ_d at the loss; contact again ends it; the wanted force gone ends it too."""
    planner = ur5_sphere_planner(ur5)
    n = ur5.nq
    gen = planner.generator
    row = planner.compute_rows([0.3])[0]
    obs = pack_observation(observation(planner.q_d, 6.0, 8e-4, 0.3))
    planner.start_continuous(obs, row)
    values, dirs = planner.guards(obs, row)
    assert values[0] == pytest.approx(6.0 - gen.contact_force)
    assert list(dirs) == [-1.0, 0.0]  # in contact: watch for its end; no hold yet
    planner.state[n] = 2e-4  # δ_d at the loss
    planner.cross_guard(0, obs, row)
    assert gen.holding and gen.latch[1] == 2e-4
    assert list(planner.guards(obs, row)[1]) == [1.0, -1.0]
    planner.cross_guard(0, obs, row)  # contact again
    assert not gen.holding
    planner.cross_guard(0, obs, row)  # lost again, then the wanted force goes
    assert gen.holding
    planner.cross_guard(1, obs, row)
    assert not gen.holding


def _drive(step, p, s, obs, rows, dt, refs, sigs):
    """A compiled caller passing the law as a first-class function, as the sampled loop does."""
    for k in range(rows.shape[0]):
        code = step(p, s, obs, rows[k], k * dt, dt, refs[k], sigs[k])
        if code != 0:
            return code
    return 0


_drive_sig = types.int64(types.FunctionType(REFERENCE_STEP), *(REFERENCE_STEP.args[:3]),
                         types.float64[:, ::1], types.float64, types.float64[:, ::1],
                         types.float64[:, ::1])  # fmt: skip


def test_the_compiled_law_runs_from_compiled_code(ur5):
    planner = ur5_sphere_planner(ur5)
    n, steps = ur5.nq, 50
    obs = pack_observation(observation(planner.q_d, 6.0, 8e-4))
    rows = planner.compute_rows(np.arange(steps) * DT)
    refs = np.zeros((steps, reference_size(n)))
    sigs = np.zeros((steps, planner.signal_size))
    drive = jit(_drive_sig)(_drive)
    assert drive(online_step.dispatcher, planner.params, planner.state, obs, rows, DT, refs,
                 sigs) == 0  # fmt: skip
    compiled = planner.state.copy()
    planner.reset()
    for k in range(steps):
        ref = planner.step(k * DT, observation(planner.q_d, 6.0, 8e-4), DT)
        np.testing.assert_array_equal(ref.qdot_d, refs[k, n : 2 * n])
    np.testing.assert_array_equal(planner.state, compiled)


def test_non_finite_reference_is_reported(ur5):
    planner = ur5_sphere_planner(ur5)
    with pytest.raises(PlanningError, match="non-finite"):
        planner.step(0.0, observation(planner.q_d, math.inf, 0.0), DT)


def test_an_undefined_target_inside_the_kernel_is_reported(ur5):
    """Reference axis along the normal: the kernel returns 6 and step() names the target."""
    surface = Plane([0.45, 0.1, 0.4], [0.0, 0.0, 1.0])
    gen = MotionModificationGenerator("paper")
    planner = UnknownStiffnessPlanner(ur5, surface, ConstantForce(5.0), HoldPath([0.0, 0.0]), gen)
    planner.params[P_TARGET + TP_AXIS : P_TARGET + TP_AXIS + 3] = [0.0, 0.0, 1.0]
    planner.target.reference_axis = np.array([0.0, 0.0, 1.0])
    planner.target._tp = planner.params[P_TARGET : P_TARGET + 20]
    obs = pack_observation(observation(planner.q_d, 5.0, 0.0))
    row = planner.compute_rows(np.array([0.0]))[0]
    ref, sig = np.zeros(reference_size(ur5.nq)), np.zeros(2)
    assert online_step(planner.params, planner.state, obs, row, 0.0, DT, ref, sig) == 6
    with pytest.raises(PlanningError, match="normal to the surface"):
        planner.step(0.0, observation(planner.q_d, 5.0, 0.0), DT)


def test_the_catch_up_bounds_are_checked_and_stored(ur5):
    from adcc.exceptions import ConfigError
    from adcc.planning.online import P_CATCH

    planner = ur5_sphere_planner(ur5, catch_up_speed=0.2, catch_up_rate=np.inf)
    assert planner.params[P_CATCH] == 0.2 and planner.params[P_CATCH + 1] == np.inf
    for bad in (0.0, -0.1, float("nan"), "fast", True):
        with pytest.raises(ConfigError, match="catch_up_speed: got"):
            ur5_sphere_planner(ur5, catch_up_speed=bad)

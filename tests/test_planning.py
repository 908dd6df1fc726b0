"""Tests of adcc.planning: known-stiffness references (3.1)–(3.2), inverse kinematics, targets.

The checks go through the forward kinematics of the robot and the surface's own implicit
description (depth and normal of a point), which the planner does not use to build its targets.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from adcc.contact import ContactModel
from adcc.exceptions import PlanningError
from adcc.planning import InverseKinematics, KnownStiffnessPlanner, ToolTarget, task_rows
from adcc.robots import load_robot
from adcc.scenario import build_setup, load_scenario, load_yaml
from adcc.surfaces import Plane
from adcc.tasks import ConstantForce, HoldPath, LinePath
from adcc.types import make_observation, pack_reference

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
# Planned (known-stiffness) references; unknown stiffness plans online (tests/test_theorem32.py).
SCENARIO_FILES = sorted(
    p for p in SCENARIO_DIR.glob("*.yaml") if "stiffness: unknown" not in p.read_text()
)
assert SCENARIO_FILES, f"no scenario files in {SCENARIO_DIR}"


@pytest.fixture(scope="module", params=SCENARIO_FILES, ids=lambda p: p.stem)
def planned(request):
    """(scenario, setup, planner) of a shipped scenario; build_setup plans the reference."""
    scn = load_scenario(request.param)
    setup = build_setup(scn)
    planner = KnownStiffnessPlanner(
        setup.robot, setup.contact, setup.force, setup.path, rate=scn.simulation.planning_rate
    )
    return scn, setup, planner


def test_planned_pose_matches_the_target(planned):
    """Tool at q_d is at the surface point of x_cd, a depth f_nd/k_f inside, normal to it."""
    scn, setup, planner = planned
    robot, surface, ref = setup.robot, setup.surface, setup.reference.trajectory
    k_f = scn.surface.stiffness
    assert ref.t[0] == 0.0 and ref.t[-1] >= scn.task.duration - 1e-12
    for k, t in enumerate(ref.t):
        x_c = setup.path.compute(t)
        f_nd = setup.force.compute(t)
        np.testing.assert_allclose(ref.x_cd[k], x_c, rtol=0, atol=1e-15)
        assert ref.f_nd[k] == pytest.approx(f_nd, abs=1e-12)
        q_d, _ = ref.interpolate(t)
        np.testing.assert_allclose(q_d, ref.q_d[k], rtol=0, atol=1e-12)
        p, R = robot.tool_pose(q_d)
        want = surface.compute_point(planner.target.full_coordinates(x_c), f_nd / k_f)
        assert np.linalg.norm(p - want) < 1e-9, (t, p, want)
        depth = surface.compute_depth(p)
        assert abs(depth - f_nd / k_f) < 1e-9, (t, depth)
        assert k_f * depth == pytest.approx(f_nd, abs=1e-9 * k_f)  # planned force, eq. (3.1)
        if not robot.planar:
            n_out = surface.compute_normal(p)
            assert np.linalg.norm(R[:, 2] + n_out) < 1e-8, (t, R[:, 2], n_out)
    assert np.ptp(ref.depth_d) > 0 and np.ptp(ref.x_cd) > 0  # the target moves


def test_planned_rates_are_consistent_with_positions(planned):
    """Central differences of q_d(t) at the knots ≈ q̇_d, and J q̇_d = ẋ_d."""
    scn, setup, planner = planned
    robot, surface, ref = setup.robot, setup.surface, setup.reference.trajectory
    k_f = scn.surface.stiffness
    t = ref.t
    dt = t[1] - t[0]
    q_minus = np.array([ref.interpolate(x)[0] for x in t[:-2]])
    q_plus = np.array([ref.interpolate(x)[0] for x in t[2:]])
    diff = (q_plus - q_minus) / (2 * dt)
    v_d = ref.v_d[1:-1]
    scale = np.abs(v_d).max()
    assert scale > 1e-3
    err = np.abs(diff - v_d).max()
    assert err < 1e-4 * scale, f"max |Δq_d/Δt − q̇_d| = {err:.3e} (scale {scale:.3e})"
    # Tool velocity J(q_d) q̇_d against the time derivative of the target point.
    rows = task_rows(robot)
    lin = rows[rows < 3]
    h = 1e-5
    for k in range(0, len(t), 25):
        x = t[k]

        def target(s):
            return surface.compute_point(
                planner.target.full_coordinates(setup.path.compute(s)),
                setup.force.compute(s) / k_f,
            )

        p_dot = (target(x + h) - target(x - h)) / (2 * h)
        J = robot.tool_jacobian(ref.q_d[k])
        np.testing.assert_allclose((J @ ref.v_d[k])[lin], p_dot[lin], rtol=0, atol=1e-7)


def test_planned_reference_serves_the_plan(planned):
    """The reference source hands the loop what was planned: q_d, q̇_d (the Hermite
    interpolant of the plan), x_cd, f_nd and δ_d = f_nd / k_f of (3.1), whatever it observes."""
    scn, setup, planner = planned
    source, ref = setup.reference, setup.reference.trajectory
    k_f = scn.surface.stiffness
    n = setup.robot.nq
    np.testing.assert_array_equal(source.q_initial, ref.q_d[0])
    np.testing.assert_array_equal(setup.q0, ref.q_d[0])  # the run starts on the plan
    knots = ref.t[:: max(1, ref.t.size // 20)]
    rows = source.compute_rows(knots)
    assert rows.shape == (knots.size, 2 * n + 4)
    source.reset()
    for k, t in enumerate(knots):
        # an observation far from the plan: a planned reference does not look at it
        obs = make_observation(t, ref.q_d[0] + 0.1, np.ones(n), force=[0.0, 0.0, 3.0])
        got = source.step(t, obs, 1.0e-3)
        q_d, v_d = ref.interpolate(t)
        np.testing.assert_allclose(got.q_d, q_d, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.qdot_d, v_d, rtol=0, atol=1e-12)
        x_cd = planner.target.full_coordinates(setup.path.compute(t))
        np.testing.assert_allclose(got.x_cd, x_cd, rtol=0, atol=1e-15)
        assert got.f_nd == pytest.approx(setup.force.compute(t), abs=1e-12)
        assert got.depth_d == pytest.approx(setup.force.compute(t) / k_f, abs=1e-12)
        np.testing.assert_array_equal(rows[k], pack_reference(got))


def _planar2_planner(plane: Plane, force: float = 5.0, k_f: float = 1.0e4, q_start=None):
    robot = load_robot("planar2")
    contact = ContactModel(plane, k_f)
    return KnownStiffnessPlanner(
        robot, contact, ConstantForce(force), HoldPath([0.0]), q_start=q_start
    )


def test_unreachable_target_raises_with_time_and_target():
    # Horizontal plane 3 m below the base of a 0.9 m arm; the target is (0, 0, −3.0005).
    planner = _planar2_planner(Plane([0.0, 0.0, -3.0], [0.0, 0.0, 1.0]))
    with pytest.raises(PlanningError) as info:
        planner.compute_reference(0.05)
    msg = str(info.value)
    assert "t = " in msg
    assert re.search(r"t = 0\.0+ s", msg), msg  # the first sample fails
    assert "-3.0005" in msg, msg  # the target position
    assert "unreachable" in msg, msg


def test_reachable_planar2_target_plans():
    """Same set-up, the plane within reach: no error, and the tool is at the target."""
    planner = _planar2_planner(Plane([0.3, 0.0, -0.5], [0.0, 0.0, 1.0]))
    ref = planner.compute_reference(0.05)
    p, _ = planner.robot.tool_pose(ref.q_d[-1])
    np.testing.assert_allclose(p, [0.3, 0.0, -0.5005], atol=1e-9)


def test_singular_target_raises():
    """planar2 stretched exactly to full reach (0.9 m straight down) at the surface."""
    depth = 5.0 / 1.0e4
    planner = _planar2_planner(Plane([0.0, 0.0, -0.9 + depth], [0.0, 0.0, 1.0]))
    with pytest.raises(PlanningError) as info:
        planner.compute_reference(0.05)
    msg = str(info.value)
    assert "singular" in msg or "unreachable" in msg, msg
    assert "t = " in msg, msg


def test_panda_ik_resolves_redundancy_towards_rest_posture():
    robot = load_robot("panda")
    assert robot.nq == 7
    ik = InverseKinematics(robot)
    assert ik.redundant and ik.m == 6
    rng = np.random.default_rng(21)
    q_rest = np.array(robot.q_rest)
    for _ in range(3):
        q_goal = q_rest + rng.uniform(-0.3, 0.3, 7)
        p_d, R_d = robot.tool_pose(q_goal)
        J_goal = robot.tool_jacobian(q_goal)
        null_goal = np.eye(7) - np.linalg.pinv(J_goal) @ J_goal
        # The configuration that defined the target is not the wanted one: its posture error
        # has a null-space part, which the solver must remove.
        assert np.linalg.norm(null_goal @ (q_goal - q_rest)) > 1e-2
        q = ik.solve(p_d, R_d, q_rest)
        p, R = robot.tool_pose(q)
        np.testing.assert_allclose(p, p_d, atol=1e-9)
        np.testing.assert_allclose(R, R_d, atol=1e-9)
        J = robot.tool_jacobian(q)
        null = np.eye(7) - np.linalg.pinv(J) @ J
        assert np.linalg.norm(null @ (q - q_rest)) < 1e-6
        assert np.linalg.norm(q - q_rest) < np.linalg.norm(q_goal - q_rest)


def test_planar_target_with_vertical_wall_uses_second_coordinate():
    wall = Plane([0.6, 0.0, 0.0], [1.0, 0.0, 0.0])  # t1 = world y, t2 = world z
    target = ToolTarget(wall, planar=True)
    np.testing.assert_array_equal(target.coordinate_index, [1])
    np.testing.assert_array_equal(target.full_coordinates([0.1]), [0.0, 0.1])
    p0, R0 = target.compute_pose([0.0], 0.01)
    p1, _ = target.compute_pose([0.1], 0.01)
    np.testing.assert_allclose(p1 - p0, 0.1 * wall.t2, atol=1e-15)
    assert abs(p1[1]) < 1e-15  # the target stays in the x–z plane
    np.testing.assert_allclose(p0, [0.59, 0.0, 0.0], atol=1e-15)  # 1 cm into the wall
    np.testing.assert_allclose(R0[:, 0], [-1.0, 0.0, 0.0], atol=1e-15)  # tool x into the wall
    # A horizontal floor has its in-plane tangent first.
    floor = ToolTarget(Plane([0.0, 0.0, -0.5], [0.0, 0.0, 1.0]), planar=True)
    np.testing.assert_array_equal(floor.coordinate_index, [0])


def test_line_on_vertical_wall_plans_for_planar2():
    """The second coordinate of a vertical wall is what a planar arm moves along."""
    robot = load_robot("planar2")
    wall = Plane([0.6, 0.0, -0.3], [-1.0, 0.0, 0.0])
    planner = KnownStiffnessPlanner(
        robot, ContactModel(wall, 1e4), ConstantForce(5.0), LinePath([0.0], [0.1], 0.5)
    )
    ref = planner.compute_reference(0.5)
    p_end, _ = robot.tool_pose(ref.q_d[-1])
    want = wall.compute_point(planner.target.full_coordinates([0.1]), 5e-4)
    np.testing.assert_allclose(p_end, want, atol=1e-9)
    assert abs(p_end[2] - (-0.3)) == pytest.approx(0.1, abs=1e-9)


def test_hermite_interpolation_agrees_with_scipy():
    """The compiled cubic Hermite interpolant of the planned samples is SciPy's (independent
    reference), inside the knots and on the extended end pieces."""
    from scipy.interpolate import CubicHermiteSpline

    from adcc.planning.reference import ReferenceTrajectory

    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.01, 0.1, 30)) - 0.01
    t[0] = 0.0
    q, v = rng.normal(size=(30, 4)), rng.normal(size=(30, 4))
    tr = ReferenceTrajectory(t, q, v, None, None, None, None)
    tn = np.concatenate([rng.uniform(t[0], t[-1], 500), t, [t[-1] + 0.02, -0.01]])
    got_q, got_v = tr.resample(tn)
    ref = CubicHermiteSpline(t, q, v)
    np.testing.assert_allclose(got_q, ref(tn), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got_v, ref(tn, 1), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(tr.interpolate(t[5])[0], q[5])


def test_singular_value_test_agrees_with_the_svd():
    """singular_values_at_least(J, σ) (a Cholesky test of JJᵀ − σ²I, which the planner uses
    instead of an eigenvalue solver) is numpy's σ_min(J) > σ, on both sides of σ."""
    from adcc.linalg import singular_values_at_least

    rng = np.random.default_rng(5)
    seen = {True: 0, False: 0}
    for m, n in ((6, 6), (6, 7), (3, 3), (2, 2)):
        for _ in range(40):
            U, _, Vt = np.linalg.svd(rng.normal(size=(m, n)))
            s = np.sort(rng.uniform(1e-4, 1.0, m))[::-1]
            s[-1] = rng.uniform(5e-4, 2e-3)  # σ_min near the planner's 1e-3
            J = np.ascontiguousarray((U * s) @ Vt[:m])
            want = np.linalg.svd(J, compute_uv=False)[-1] > 1e-3
            assert singular_values_at_least(J, 1e-3) == want
            seen[bool(want)] += 1
    assert min(seen.values()) > 30, seen


@pytest.mark.parametrize("name", ["ur5", "panda", "planar2", "planar3"])
def test_joint_rates_are_the_least_squares_minimum_norm_solution(name):
    """compute_velocity (q̇_d = J_x⁺ ẋ_d, by a Cholesky solve where J_x is well conditioned)
    is numpy's lstsq solution, at random postures and at singular ones (straight arm, wrist
    in line), where it falls back to lstsq."""
    from adcc.robots import load_robot

    robot = load_robot(name)
    ik = InverseKinematics(robot)
    rng = np.random.default_rng(4)
    tw = rng.normal(size=6)
    postures = [robot.q_rest + 0.3 * rng.normal(size=robot.nq) for _ in range(5)]
    postures.append(np.zeros(robot.nq))  # stretched (planar arms) or wrist in line
    for q in postures:
        _, J = ik.compute_error(q, *robot.tool_pose(q))
        want = np.linalg.lstsq(J, tw[ik.rows], rcond=None)[0]
        got = ik.compute_velocity(q, tw)
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9 * np.abs(want).max())
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-3  # the last one is singular


def test_the_default_planning_rate_is_as_exact_as_the_ik_at_every_control_instant(planned):
    """The mode's default planning rate (100 Hz sampled, 200 Hz continuous: PLANNING_RATES)
    loses nothing to interpolation: the cubic Hermite spline through its samples gives, at every
    control instant, the q_d and q̇_d of the IK solved at that instant (a plan at the control
    rate), to the IK's own tolerance (task error < 1e-11; redundant arms: last step < 1e-8 rad
    and null-space rates from central differences, O(dt²))."""
    from adcc.scenario import PLANNING_RATES

    scn, setup, _ = planned
    sim = scn.simulation
    assert sim.planning_rate == PLANNING_RATES[sim.mode]
    fine = KnownStiffnessPlanner(setup.robot, setup.contact, setup.force, setup.path,
                                 rate=sim.control_rate)  # fmt: skip
    fine = fine.compute_reference(setup.duration)
    coarse = setup.reference.trajectory
    t = np.arange(round(setup.duration * sim.control_rate)) / sim.control_rate
    q_f, v_f = fine.resample(t)
    q_c, v_c = coarse.resample(t)
    redundant = setup.robot.nq > 6
    assert np.abs(q_c - q_f).max() < (5e-8 if redundant else 1e-10)
    assert np.abs(v_c - v_f).max() < (2e-5 if redundant else 2e-8)


@pytest.mark.parametrize("rate", [100.0, 250.0, 500.0, 1000.0])
def test_the_ik_jump_check_measures_the_paths_continuation(rate):
    """The jump check measures how far each IK solution leaves the path's own continuation
    q_d,k−1 + q̇_d,k−1 Δt, not the step itself: planar2's 10 cm line in 10 ms (joints at up to
    47 rad/s, 0.25 rad in all, more than the 0.2 rad allowed) plans once the rate resolves it,
    with the continuation's error within ½ max|q̈_d| Δt²; planned in one sample (100 Hz: both
    end rates are 0) it is refused, and the message says to raise the rate."""

    from adcc.planning.known_stiffness import MAX_PLAN_JUMP
    from adcc.scenario import parse_scenario

    data = load_yaml((SCENARIO_DIR / "planar2-line-known-stiffness.yaml").read_text())
    data["task"]["duration"] = 0.01
    data.setdefault("simulation", {})["planning_rate"] = rate
    scn = parse_scenario(data)
    if rate == 100.0:
        with pytest.raises(PlanningError) as err:
            build_setup(scn)
        assert "jumped by 0.25" in str(err.value) and "continuation" in str(err.value)
        assert "higher simulation.planning_rate" in str(err.value)
        return
    tr = build_setup(scn).reference.trajectory
    dt = 1.0 / rate
    assert np.abs(tr.q_d[-1] - tr.q_d[0]).max() > MAX_PLAN_JUMP  # the premise: a large move
    miss = np.abs(tr.q_d[1:] - (tr.q_d[:-1] + tr.v_d[:-1] * dt)).max()
    qdd = np.abs(np.diff(tr.v_d, axis=0)).max() / dt  # the largest mean q̈_d over a sample
    assert miss <= 0.75 * qdd * dt * dt + 1e-12
    assert miss < MAX_PLAN_JUMP

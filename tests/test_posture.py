"""Posture choice on the self-motion (adcc.planning.posture) and the coupling check
(adcc.procedures.coupling).

References: the (S8) damping number against SciPy's generalized symmetric eigensolver; the
coupling measure μ against Pinocchio's CRBA (via Robot.mass_matrix) on the plant.
"""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from adcc.exceptions import PlanningError
from adcc.planning.ik import InverseKinematics
from adcc.planning.posture import LIMIT_MARGIN, choose_posture, kinematic_coupling
from adcc.procedures.coupling import check_coupling
from adcc.robots import load_robot
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, parse_scenario
from conftest import short_scenario

#: Tool pointing down (world −z), as on a horizontal plane.
DOWN = np.diag([1.0, -1.0, -1.0])
#: Plane contact points where the IK solution nearest the Panda's ready posture fails (S8).
PANDA_POINTS = [[0.5, 0.0, 0.3], [0.45, 0.0, 0.4], [0.5, 0.0, 0.45], [0.6, 0.0, 0.3],
                [0.45, 0.1, 0.4], [0.4, -0.2, 0.3]]  # fmt: skip


def mu_min(robot, q) -> float:
    """λ_min(D^{-1/2} M D^{-1/2}) with D = diag M (what the drives identify)."""
    M = robot.mass_matrix(q)
    s = 1.0 / np.sqrt(np.diag(M))
    return float(np.linalg.eigvalsh(s[:, None] * M * s[None, :])[0])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda", payload=0.3)


def test_the_kinematic_coupling_reads_no_mass_or_inertia(panda):
    """c(q) is the same for an arm whose masses, centres of mass and inertias are all changed."""
    other = copy.deepcopy(panda)
    rng = np.random.default_rng(0)
    for k in range(1, other.model.njoints):
        other.model.inertias[k] = pin.Inertia.Random()
        other.model.inertias[k].mass = rng.uniform(0.1, 10.0)
    q = panda.q_rest + 0.3 * rng.standard_normal(panda.nq)
    assert kinematic_coupling(other, q) == pytest.approx(kinematic_coupling(panda, q), rel=1e-12)
    assert mu_min(other, q) != pytest.approx(mu_min(panda, q), rel=1e-3)  # M did change
    # axes 1 and 3 in line (q2 = 0): the counter-rotation moves almost nothing
    aligned, bent = panda.q_rest.copy(), panda.q_rest.copy()
    aligned[1], bent[1] = 0.0, -1.2
    assert kinematic_coupling(panda, aligned) < 0.5 * kinematic_coupling(panda, bent)


@pytest.mark.parametrize("point", PANDA_POINTS, ids=str)
def test_the_chosen_posture_keeps_the_tool_pose_and_can_be_held(panda, point):
    """Same tool pose, inside the joint limits with the margin, and μ_min of the real arm
    (payload included) above the 0.075 that the default gains need, where the IK solution near
    the ready posture is below it."""
    ik = InverseKinematics(panda)
    q_near = ik.solve(np.array(point, float), DOWN, panda.q_rest)
    q = choose_posture(ik, q_near)
    p, R = panda.tool_pose(q)
    np.testing.assert_allclose(p, point, atol=1e-9)
    np.testing.assert_allclose(R, DOWN, atol=1e-9)
    assert (q >= panda.lower + LIMIT_MARGIN - 1e-12).all()
    assert (q <= panda.upper - LIMIT_MARGIN + 1e-12).all()
    assert mu_min(panda, q_near) < 0.075
    assert mu_min(panda, q) > 0.14


def test_the_chosen_posture_does_not_depend_on_round_off(monkeypatch):
    """The two directions of the shipped Panda plane scenario's self-motion reach mirror
    postures whose c(q) tie to round-off, and the SVD's null-space vector has an arbitrary
    sign: the plan starts from the same posture when c(q) moves by round-off (1e-13
    relative) and when LAPACK flips the sign. (A tie broken by the last bits picked the
    mirror posture, 3.5 rad away, after an unrelated change of the IK's solver.)"""

    import adcc.planning.posture as posture
    from conftest import REPO

    data = load_yaml((REPO / "scenarios" / "panda-plane-known-stiffness.yaml").read_text())
    data["task"]["duration"] = 0.05
    want = build_setup(parse_scenario(data)).q0
    coupling, svd = posture.kinematic_coupling, np.linalg.svd
    for seed in range(6):
        rng = np.random.default_rng(seed)
        monkeypatch.setattr(
            posture,
            "kinematic_coupling",
            lambda r, q, rng=rng: coupling(r, q) * (1.0 + 1e-13 * rng.uniform(-1, 1)),
        )
        got = build_setup(parse_scenario(data)).q0
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=f"seed {seed}")
    monkeypatch.setattr(posture, "kinematic_coupling", coupling)

    def flipped(a, *args, **kwargs):
        u, s, vt = svd(a, *args, **kwargs)
        return -u, s, -vt

    monkeypatch.setattr(np.linalg, "svd", flipped)
    np.testing.assert_allclose(build_setup(parse_scenario(data)).q0, want, rtol=0, atol=1e-9)


def test_a_non_redundant_arm_keeps_its_solution():
    ur5 = load_robot("ur5")
    ik = InverseKinematics(ur5)
    q = ik.solve(np.array([0.45, 0.1, 0.4]), DOWN, ur5.q_rest)
    np.testing.assert_array_equal(choose_posture(ik, q), q)


def test_the_damping_number_is_the_generalized_eigenvalue(panda):
    """ν = T λ_max(M⁻¹C) (against scipy.linalg.eigh(C, M)), r = λ_max(M (γK_D)⁻¹), and for the
    default rules the bounds ν ≤ (2ωT + η)/μ_min and r = μ_max/4 of derivation §8."""
    setup = build_setup(parse_scenario(short_scenario("panda-sphere-known-stiffness",
                                                      duration=0.2)))  # fmt: skip
    g, T = setup.gains, 1e-3
    q_d = setup.reference.trajectory.q_d
    check = check_coupling(setup.robot, setup.reference.trajectory.t, q_d, g, T)
    assert check.postures == len(q_d)
    C = np.diag(np.asarray(g["kd"]) + g["gamma"] * np.asarray(g["gain_limit"]))
    G = np.diag(g["gamma"] * np.asarray(g["kd"]))
    nu = max(T * scipy.linalg.eigh(C, setup.robot.mass_matrix(q))[0][-1] for q in q_d)
    r = max(scipy.linalg.eigh(setup.robot.mass_matrix(q), G)[0][-1] for q in q_d)
    assert check.damping == pytest.approx(nu, rel=1e-9)
    assert check.lyapunov_ratio == pytest.approx(r, rel=1e-9)
    assert check.damping <= 0.15 / check.mu_min * (1 + 1e-9)  # ωT = 0.05, η = 0.05
    assert check.lyapunov_ratio == pytest.approx(check.mu_max / 4.0, rel=1e-6)
    assert check.holds and check.proof_holds


def test_the_batched_mass_matrices_are_the_python_bindings_crba():
    """coupling.mass_matrices (Pinocchio's CRBA from compiled code, payload included) equals
    Robot.mass_matrix (the Python bindings' CRBA) at every posture, to the bit."""
    from adcc.procedures.coupling import mass_matrices
    from adcc.robots import load_robot

    robot = load_robot("panda", payload=1.2)
    rng = np.random.default_rng(3)
    postures = robot.q_rest + 0.4 * rng.standard_normal((7, robot.nq))
    got = mass_matrices(robot, postures)
    assert got.shape == (7, robot.nq, robot.nq)
    for q, M in zip(postures, got, strict=True):
        np.testing.assert_array_equal(M, robot.mass_matrix(q))
    assert not np.array_equal(got[0], mass_matrices(load_robot("panda"), postures[:1])[0])


def test_the_rest_posture_is_refused_naming_the_coupled_joints():
    """robot.posture: rest on the Panda plane scenario: (S8) fails, the error names joints 1
    and 3 and the measured value; with coupling_check: warn the run chatters at the limits."""
    edits = {"robot.posture": "rest"}
    with pytest.raises(PlanningError) as err:
        build_setup(parse_scenario(short_scenario("panda-plane-known-stiffness", edits, 1.0)))
    msg = str(err.value)
    assert "panda_joint1, panda_joint3" in msg and "needs < 2" in msg
    nu = float(msg.split("lambda_max(M^-1 C) = ")[1].split()[0])
    assert nu > 2.0
    setup = build_setup(
        parse_scenario(
            short_scenario(
                "panda-plane-known-stiffness", {**edits, "controller.coupling_check": "warn"}, 1.0
            )
        )
    )
    assert setup.coupling.damping == pytest.approx(nu, rel=1e-2)
    rec = run_setup(setup).record
    assert np.abs(np.diff(rec.tau, axis=0))[rec.t.size // 2 :].max() > 1.0  # N·m per period


@pytest.mark.parametrize("point", PANDA_POINTS, ids=str)
def test_the_panda_presses_on_a_plane_at_contact_points_that_failed_before(point):
    """With the chosen posture the run is calm: in contact, no saturation, no torque chatter,
    the force peak within 1.25 × 10 N + 1 N and the final force error below 0.3 N."""
    data = short_scenario("panda-plane-known-stiffness", {"surface.point": point}, 5.0)
    result = run_setup(build_setup(parse_scenario(data)))
    rec, m = result.record, result.metrics
    assert rec.status == "ok"
    assert m["contact_lost_time"] <= 0.002 and m["saturation_time"] == 0.0
    assert np.abs(np.diff(rec.tau, axis=0))[rec.t.size // 2 :].max() < 0.05
    assert m["force_peak"] <= 1.25 * 10.0 + 1.0
    assert m["force_final_error"] < 0.3

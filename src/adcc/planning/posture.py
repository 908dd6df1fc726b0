"""Posture choice for redundant arms: the self-motion posture that the per-joint gains can hold.

A decentralized gain acts joint by joint on the coupled inertia M(q). Its sampled-damping
condition (S8) fails where M has a direction much lighter than its diagonal says: two joint axes
that line up (the Panda's joints 1 and 3 when q₂ → 0) can counter-rotate while almost nothing
moves, so that direction's eigen-inertia is tiny against M₁₁ and M₃₃ (docs/derivation.md §8).
That is a property of the kinematics, and the planner reads only kinematics, so the posture is
chosen by a kinematic stand-in for the coupling measure μ_min = λ_min(D^{-1/2} M D^{-1/2}):

    K(q) = Σ_k J_k(q)ᵀ diag(1, 1, 1, L², L², L²) J_k(q),   c(q) = λ_min(D_K^{-1/2} K D_K^{-1/2}),

the "mass matrix" of a unit point mass with radius of gyration L at every joint frame and at the
tool (J_k: the 6-D Jacobian of frame k, LOCAL_WORLD_ALIGNED; D_K = diag K). It reads no mass,
no inertia and no centre of mass. Along the Panda's self-motion at six plane contact points its
maximum picks a posture whose true μ_min (payload included) is within 5 % of the best one on the
self-motion, 0.17–0.25 against 0.013–0.049 at the rest-posture solution
(``tests/test_posture.py`` checks the stand-in against the true measure).

Non-redundant arms have no self-motion: their posture is the IK branch of the start guess.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from adcc.planning.ik import IK_OK, InverseKinematics, ik_solve
from adcc.robots import Robot

#: Radius of gyration L [m] of the unit masses of :func:`kinematic_coupling`.
GYRATION_RADIUS = 0.3
#: Step [rad] along the self-motion, and steps per direction, of :func:`choose_posture`.
SELF_MOTION_STEP = 0.05
SELF_MOTION_STEPS = 80
#: Margin [rad] kept from the joint limits by the chosen posture.
LIMIT_MARGIN = 0.1
#: Relative margin by which a posture's c(q) must beat the best so far to replace it.
TIE_TOLERANCE = 1e-9


def kinematic_coupling(robot: Robot, q: ArrayLike) -> float:
    """c(q): the kinematic stand-in for the coupling measure μ_min (module docstring) [-].

    Args:
        robot: The arm (its kinematic model only is read).
        q: Joint positions (n,) [rad].

    Returns:
        The smallest eigenvalue of the diagonally normalised K(q), in (0, 1].
    """
    model = robot.model
    data = model.createData()
    q = np.asarray(q, dtype=float)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    w = np.array([1.0, 1.0, 1.0, GYRATION_RADIUS**2, GYRATION_RADIUS**2, GYRATION_RADIUS**2])
    K = np.zeros((model.nv, model.nv))
    for j in range(1, model.njoints):
        J = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)
        K += J.T @ (w[:, None] * J)
    J = pin.getFrameJacobian(model, data, robot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
    K += J.T @ (w[:, None] * J)
    s = 1.0 / np.sqrt(np.diag(K))
    return float(np.linalg.eigvalsh(s[:, None] * K * s[None, :])[0])


def choose_posture(ik: InverseKinematics, q_solution: np.ndarray) -> np.ndarray:
    """The posture on the self-motion of ``q_solution``'s tool pose with the largest c(q).

    Walks the one-dimensional self-motion (the task Jacobian's null space) both ways from the
    IK solution in steps of :data:`SELF_MOTION_STEP`, re-solving the task at every step, until a
    joint comes within :data:`LIMIT_MARGIN` of its limit, and keeps the best posture. The walk
    starts along the null-space direction whose largest component is positive, and a posture
    replaces the best only if it is better by more than :data:`TIE_TOLERANCE` (relative): the
    choice between (near) equal postures does not depend on round-off. Arms with
    no redundancy, or more than one redundant degree of freedom, get ``q_solution`` back
    (a walk over a larger self-motion manifold is not implemented).

    Args:
        ik: The inverse kinematics of the arm (its rows and handle).
        q_solution: An IK solution (n,) [rad] of the tool pose to keep.

    Returns:
        The chosen posture (n,) [rad], with the same tool pose.
    """
    robot = ik.robot
    q0 = np.array(q_solution, dtype=float)
    if robot.nq - ik.m != 1:
        return q0
    p_d, R_d = robot.tool_pose(q0)
    p_d, R_d = np.ascontiguousarray(p_d, float), np.ascontiguousarray(R_d, float)
    lower = robot.lower + LIMIT_MARGIN
    upper = robot.upper - LIMIT_MARGIN
    best_q, best_c = q0, kinematic_coupling(robot, q0)
    for sign in (1.0, -1.0):
        q = q0.copy()
        previous = None
        for _ in range(SELF_MOTION_STEPS):
            _, J = ik.compute_error(q, p_d, R_d)
            v = np.linalg.svd(J)[2][-1]  # the null-space direction (its sign is LAPACK's)
            if previous is None:  # a sign of our own: the largest component positive
                v = sign * v * np.sign(v[np.argmax(np.abs(v))])
            elif v @ previous < 0.0:
                v = -v
            previous = v
            q = q + SELF_MOTION_STEP * v
            status, _, s_min = ik_solve(ik.handle, ik.rows, p_d, R_d, q, q.copy(), False,
                                        ik.lower, ik.upper, ik.tolerance,
                                        ik.max_iterations, ik.damping, 0.0)  # fmt: skip
            if status != IK_OK or s_min < ik.min_singular_value:
                break
            if (q < lower).any() or (q > upper).any():
                break
            c = kinematic_coupling(robot, q)
            # better by more than round-off: of (near) equals, e.g. mirror postures of a
            # symmetric arm, the first found stays, whatever the last bits say
            if c > best_c * (1.0 + TIE_TOLERANCE):
                best_q, best_c = q.copy(), c
    return best_q

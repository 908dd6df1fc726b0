"""Inverse kinematics q_d = Ψ⁻¹(x_d), eq. (3.2), and the consistent rates q̇_d = J_x⁺ ẋ_d.

Newton iterations with a small damping (damped least squares, Wampler 1986; Buss 2004) on the
task error [p_d − p; log₃(R_d Rᵀ)], restricted to the rows the arm controls:

* spatial arm with 6 or more joints: position and orientation (6 rows);
* spatial arm with fewer joints: position only (3 rows);
* planar arm: x and z (2 rows), plus the angle about world y for 3 or more joints.

Redundancy (more joints than rows, e.g. the 7-joint Panda) is resolved by a null-space term that
pulls the arm towards a rest posture: Δq = J⁺ e + (I − J⁺J) k_null (q_rest − q). At a converged
solution the posture error has no component in the null space, so q_d(t) is a continuous,
well-defined function of the target. Warm-starting from the previous sample keeps the branch.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc._jit import jit
from adcc.dynamics import log3, tool_kinematics
from adcc.exceptions import PlanningError
from adcc.linalg import (
    add_null_projection,
    apply_damped_pinv,
    factor_damped_gram,
)
from adcc.robots import Robot, task_rows

#: Status codes of :func:`ik_solve`.
IK_OK, IK_UNREACHABLE, IK_FAILED = 0, 1, 2
#: Smallest singular value of J above which :func:`min_norm_rate` takes the Cholesky path
#: (the planners' default threshold; below it, lstsq).
RATE_SIGMA = 1e-3


@jit
def ik_buffers(m: int, n: int) -> tuple[np.ndarray, ...]:
    """Work arrays of :func:`compute_task_error_into` and :func:`ik_solve_into` for m task
    rows and n joints (allocated once by a caller that solves many targets)."""
    return (np.empty(3), np.empty((3, 3)), np.empty((6, n)), np.empty((3, 3)), np.empty(3),
            np.empty(6), np.empty(m), np.empty(m * m), np.zeros(m * m), np.empty(m),
            np.empty(n), np.empty(n))  # fmt: skip


@jit
def _norm(a):
    """Euclidean norm of a vector (no temporary array)."""
    s = 0.0
    for i in range(a.size):
        s += a[i] * a[i]
    return np.sqrt(s)


@jit
def compute_task_error(
    h: int,
    rows: np.ndarray,
    q: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    err: np.ndarray,
    J: np.ndarray,
) -> int:
    """Task error [p_d − p; log₃(R_d Rᵀ)] restricted to ``rows`` (m,) and the task Jacobian.

    Args:
        h: Dynamics handle of the arm.
        rows: Indices (m,) of the rows of the 6-D twist [v; ω] the task controls.
        q: Joint positions (n,) [rad].
        p_d: Desired tool position (3,) [m].
        R_d: Desired tool orientation (3, 3).
        err: Output (m,) [m, rad].
        J: Output (m, n): the rows of the tool Jacobian (LOCAL_WORLD_ALIGNED).

    Returns:
        The dynamics status (0 on success).
    """
    return compute_task_error_into(h, rows, q, p_d, R_d, err, J, ik_buffers(rows.size, q.size))


@jit
def compute_task_error_into(
    h: int,
    rows: np.ndarray,
    q: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    err: np.ndarray,
    J: np.ndarray,
    buf: tuple[np.ndarray, ...],
) -> int:
    """:func:`compute_task_error` with the work arrays ``buf`` of :func:`ik_buffers`."""
    n = q.size
    p, R, J6, E, w, e6 = buf[0], buf[1], buf[2], buf[3], buf[4], buf[5]
    code = tool_kinematics(h, q, p, R, J6)
    # log3 error e_R = log(R_d Rᵀ) has ė_R ≈ ω_d − ω near the solution (world axes).
    for i in range(3):
        for j in range(3):
            E[i, j] = R_d[i, 0] * R[j, 0] + R_d[i, 1] * R[j, 1] + R_d[i, 2] * R[j, 2]
    log3(E, w)
    for i in range(3):
        e6[i] = p_d[i] - p[i]
        e6[3 + i] = w[i]
    for a in range(rows.size):
        err[a] = e6[rows[a]]
        for j in range(n):
            J[a, j] = J6[rows[a], j]
    return code


@jit
def ik_solve_jacobian(
    h: int,
    rows: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    q: np.ndarray,
    q_rest: np.ndarray,
    redundant: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float,
    max_iterations: int,
    damping: float,
    null_gain: float,
    J: np.ndarray,
    sigma_check: float,
) -> tuple[int, float, float]:
    """Newton / damped least squares on the task error, warm-started at q (updated in place).

    Δq = J⁺ e (+ (I − J⁺J) k_null (q_rest − q) for redundant arms), J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹
    applied as one linear solve per term (no explicit inverse), with a trust region of 0.5 rad
    per iteration. A redundant arm's iterate is kept inside the joint limits [lower, upper]
    (n,) [rad] (its null space can find a feasible solution); a non-redundant arm's solution is
    unique on its branch, and the caller reports a limit it violates.

    J (m, n) is a work array; on success it holds the task Jacobian at the solution.
    sigma_check > 0: where every singular value of J exceeds it (a Cholesky test), the
    smallest is not computed and returned as inf (the planners only compare it with their
    threshold); 0: always computed.

    Returns:
        (status, final task-error norm, smallest singular value of the task Jacobian).
    """
    return ik_solve_into(h, rows, p_d, R_d, q, q_rest, redundant, lower, upper, tolerance,
                         max_iterations, damping, null_gain, J, sigma_check,
                         ik_buffers(rows.size, q.size))  # fmt: skip


@jit
def ik_solve_into(
    h: int,
    rows: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    q: np.ndarray,
    q_rest: np.ndarray,
    redundant: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float,
    max_iterations: int,
    damping: float,
    null_gain: float,
    J: np.ndarray,
    sigma_check: float,
    buf: tuple[np.ndarray, ...],
) -> tuple[int, float, float]:
    """:func:`ik_solve_jacobian` with the work arrays ``buf`` of :func:`ik_buffers`."""
    n = q.size
    m = rows.size
    err, A, L, y, dq, z = buf[6], buf[7], buf[8], buf[9], buf[10], buf[11]
    enorm = np.inf
    for _ in range(max_iterations):
        if compute_task_error_into(h, rows, q, p_d, R_d, err, J, buf) != 0:
            return IK_FAILED, enorm, 0.0
        if redundant:
            for j in range(n):
                z[j] = null_gain * (q_rest[j] - q[j])
        if factor_damped_gram(J, damping * damping, A, L):
            apply_damped_pinv(J, L, err, y, dq, m, n)  # Δq = J⁺ e
            if redundant:  # + (I − J⁺J) z, z = k_null (q_rest − q)
                add_null_projection(J, L, z, y, dq, m, n)
        else:  # JJᵀ + λ²I not positive definite to round-off (at a singularity): LU
            A2 = A.reshape((m, m))
            dq[:] = J.T @ np.linalg.solve(A2, err)
            if redundant:
                dq += z - J.T @ np.linalg.solve(A2, J @ z)
        enorm = _norm(err)
        if enorm < tolerance and (not redundant or _norm(dq) < 1e3 * tolerance):
            # JJᵀ − σ²I positive definite: every singular value above σ (A, L are free now)
            if sigma_check > 0.0 and factor_damped_gram(J, -sigma_check * sigma_check, A, L):
                return IK_OK, enorm, np.inf
            ev = np.linalg.eigvalsh(J @ J.T)  # σ² of J, ascending
            return IK_OK, enorm, np.sqrt(max(ev[0], 0.0))
        step = _norm(dq)
        if step > 0.5:  # trust region [rad]
            for j in range(n):
                dq[j] *= 0.5 / step
        for i in range(n):
            q[i] += dq[i]
            if redundant:
                q[i] = min(max(q[i], lower[i]), upper[i])
    return IK_UNREACHABLE, enorm, 0.0


@jit
def ik_solve(
    h: int,
    rows: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    q: np.ndarray,
    q_rest: np.ndarray,
    redundant: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float,
    max_iterations: int,
    damping: float,
    null_gain: float,
) -> tuple[int, float, float]:
    """:func:`ik_solve_jacobian` without the Jacobian: (status, error norm, σ_min)."""
    J = np.empty((rows.size, q.size))
    return ik_solve_jacobian(h, rows, p_d, R_d, q, q_rest, redundant, lower, upper, tolerance,
                             max_iterations, damping, null_gain, J, 0.0)  # fmt: skip


@jit
def min_norm_rate(J: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out (n,): the minimum-norm solution of J x = b, J (m, n).

    Where every singular value of J exceeds :data:`RATE_SIGMA` (a Cholesky test), Jᵀ(JJᵀ)⁻¹b
    by one Cholesky solve (the normal equations square J's condition number: lstsq's
    solution to 1e-10 relative at that bound); below it, lstsq (rank-deficient J included).
    """
    m = J.shape[0]
    min_norm_rate_into(J, b, out, np.empty(m * m), np.zeros(m * m), np.empty(m))


@jit
def min_norm_rate_into(
    J: np.ndarray, b: np.ndarray, out: np.ndarray, A: np.ndarray, L: np.ndarray, y: np.ndarray
) -> None:
    """:func:`min_norm_rate` with work arrays A (m·m), L (m·m), y (m)."""
    m, n = J.shape
    if not (
        factor_damped_gram(J, -RATE_SIGMA * RATE_SIGMA, A, L)  # singular_values_at_least
        and factor_damped_gram(J, 0.0, A, L)
    ):
        x = np.linalg.lstsq(J, b)[0]
        for j in range(n):
            out[j] = x[j]
        return
    apply_damped_pinv(J, L, b, y, out, m, n)


@jit
def ik_velocity(h: int, rows: np.ndarray, q: np.ndarray, twist: np.ndarray, out: np.ndarray) -> int:
    """q̇_d = J_x⁺(q) ẋ_d (minimum norm, least squares) into out (n,) [rad/s]
    (:func:`min_norm_rate`)."""
    n = q.size
    p = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    code = tool_kinematics(h, q, p, R, J6)
    m = rows.size
    J = np.empty((m, n))
    b = np.empty(m)
    for a in range(m):
        b[a] = twist[rows[a]]
        for j in range(n):
            J[a, j] = J6[rows[a], j]
    min_norm_rate(J, b, out)
    return code


class InverseKinematics:
    """Warm-started Newton/DLS inverse kinematics of the tool pose.

    Args:
        robot: The arm.
        rest_posture: q_rest (n,) [rad] for the null-space term (redundant arms).
        tolerance: Convergence threshold on the task error norm [m, rad].
        max_iterations: Newton iterations allowed per solve.
        damping: λ of the damped pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹.
        null_gain: k_null of the posture term (redundant arms only).
        min_singular_value: Smallest singular value of the task Jacobian accepted at a
            solution; below it the target is reported as singular.
    """

    def __init__(
        self,
        robot: Robot,
        rest_posture=None,
        tolerance: float = 1e-11,
        max_iterations: int = 200,
        damping: float = 1e-8,
        null_gain: float = 0.5,
        min_singular_value: float = 1e-3,
    ):
        self.robot = robot
        self.rows = np.ascontiguousarray(task_rows(robot), dtype=np.int64)
        self.m = self.rows.size
        if self.m > robot.nq:
            raise PlanningError(
                f"robot {robot.name!r} has {robot.nq} joints but the task needs {self.m} "
                "(position and orientation); it cannot hold the tool normal to the surface"
            )
        self.redundant = robot.nq > self.m
        self.q_rest = np.array(robot.q_rest if rest_posture is None else rest_posture, float)
        self.lower = np.ascontiguousarray(robot.lower, dtype=float)
        self.upper = np.ascontiguousarray(robot.upper, dtype=float)
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.damping = damping
        self.null_gain = null_gain
        self.min_singular_value = min_singular_value
        self._handle: dynamics.Handle | None = None

    @property
    def handle(self) -> int:
        """The dynamics handle of the arm's kinematic model (created on first use)."""
        if self._handle is None:
            self._handle = dynamics.Handle(self.robot.model, int(self.robot.tool_frame_id))
        return self._handle.value

    def compute_error(
        self, q: ArrayLike, p_d: ArrayLike, R_d: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Task error (m,) and task Jacobian (m, n) at q."""
        err = np.empty(self.m)
        J = np.empty((self.m, self.robot.nq))
        compute_task_error(self.handle, self.rows, np.ascontiguousarray(q, dtype=float),
                           np.ascontiguousarray(p_d, dtype=float),
                           np.ascontiguousarray(R_d, dtype=float), err, J)  # fmt: skip
        return err, J

    def solve(
        self, p_d: ArrayLike, R_d: ArrayLike, q_guess: ArrayLike, t: float = 0.0
    ) -> np.ndarray:
        """Joint positions that put the tool at (p_d, R_d).

        Args:
            p_d: Desired tool position (3,) [m].
            R_d: Desired tool orientation (3, 3).
            q_guess: Starting point (n,) [rad], e.g. the previous sample's solution.
            t: Time of the target [s], for error messages.

        Raises:
            PlanningError: the target is unreachable (no convergence), singular, or outside
                the joint limits; the message names the time and the target.
        """
        q = np.array(q_guess, dtype=float)
        p_d = np.ascontiguousarray(p_d, dtype=float)
        status, enorm, s_min = ik_solve(
            self.handle, self.rows, p_d, np.ascontiguousarray(R_d, dtype=float), q,
            self.q_rest, self.redundant, self.lower, self.upper, self.tolerance,
            self.max_iterations, self.damping, self.null_gain,
        )  # fmt: skip
        if status != IK_OK:
            raise PlanningError(
                f"t = {t:.4f} s: target tool position {np.round(p_d, 5).tolist()} m is "
                f"unreachable (task error {enorm:.2e} after "
                f"{self.max_iterations} iterations); move the surface or the path closer",
                time=t,
            )
        if s_min < self.min_singular_value:
            raise PlanningError(
                f"t = {t:.4f} s: target tool position {np.round(p_d, 5).tolist()} m is at a "
                f"singular configuration (smallest singular value {s_min:.2e} < "
                f"{self.min_singular_value:g}); move the target away from the workspace boundary",
                time=t,
            )
        r = self.robot
        if (q < r.lower - 1e-9).any() or (q > r.upper + 1e-9).any():
            k = int(np.argmax((q < r.lower) | (q > r.upper)))
            raise PlanningError(
                f"t = {t:.4f} s: target tool position {np.round(p_d, 5).tolist()} m needs joint "
                f"{r.joint_names[k]} at {q[k]:.4f} rad, outside [{r.lower[k]:.4f}, "
                f"{r.upper[k]:.4f}]",
                time=t,
            )
        return q

    def compute_velocity(self, q: ArrayLike, twist: ArrayLike) -> np.ndarray:
        """q̇_d = J_x⁺(q_d) ẋ_d (n,) [rad/s] from the desired tool twist (6,) [m/s, rad/s]
        (minimum norm, least squares: also at a singular q_d).

        For redundant arms this is the minimum-norm rate; the planner adds the null-space
        drift of q_d(t) (:func:`adcc.planning.known_stiffness.add_null_space_rates`).
        """
        out = np.empty(self.robot.nq)
        ik_velocity(self.handle, self.rows, np.ascontiguousarray(q, dtype=float),
                    np.ascontiguousarray(twist, dtype=float), out)  # fmt: skip
        return out

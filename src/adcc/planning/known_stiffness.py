"""Planning with known environment stiffness, eqs. (3.1)–(3.2).

δ*_d(t) = ‖f_nd(t)‖ / k_f                                  (3.1)
x_d(t) = [δ*_d(t), x_cd(t), x_od(t)],  q_d(t) = Ψ⁻¹(x_d(t))  (3.2)

The whole reference is computed before the simulation starts, so that an unreachable or singular
target is reported (with its time) before any time is spent simulating.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcc._jit import jit
from adcc.contact import ContactModel
from adcc.dynamics import tool_kinematics
from adcc.exceptions import PlanningError
from adcc.linalg import add_null_projection, factor_damped_gram
from adcc.planning.ik import IK_OK, InverseKinematics, ik_buffers, ik_solve_into, min_norm_rate_into
from adcc.planning.posture import choose_posture
from adcc.planning.reference import ReferenceTrajectory
from adcc.planning.targets import TW_SHAPE, ToolTarget, target_pose_twist
from adcc.robots import Robot
from adcc.surfaces.stiffness import stiffness_at, without_regions
from adcc.tasks import ForceProfile, Path

#: The default planning rate [Hz] (``simulation.planning_rate`` in sampled mode).
DEFAULT_RATE = 100.0
#: The most an IK solution may leave the path's own continuation, q_d,k−1 + q̇_d,k−1 Δt, from
#: one sample to the next [rad]: more is a branch change (near a singularity), not motion. On a
#: smooth path the continuation is off by about ½ q̈_d Δt² (planar2's 10 cm in 10 ms, joints at
#: up to 47 rad/s: 0.074 rad at 250 Hz, 0.008 rad at 1 kHz).
MAX_PLAN_JUMP = 0.2

#: Why :func:`plan_samples` stopped (``info[0]``).
PLAN_OK, PLAN_UNREACHABLE, PLAN_SINGULAR, PLAN_LIMITS, PLAN_JUMP, PLAN_AXIS = range(6)


@jit
def plan_samples(
    h: int,
    rows: np.ndarray,
    tp: np.ndarray,
    kp: np.ndarray,
    xc: np.ndarray,
    xc_dot: np.ndarray,
    f_nd: np.ndarray,
    f_dot: np.ndarray,
    offset: np.ndarray,
    offset_dot: np.ndarray,
    q_start: np.ndarray,
    dt: float,
    q_rest: np.ndarray,
    redundant: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float,
    max_iterations: int,
    damping: float,
    null_gain: float,
    min_singular_value: float,
    q_out: np.ndarray,
    v_out: np.ndarray,
    depth_out: np.ndarray,
    p_out: np.ndarray,
    info: np.ndarray,
) -> int:
    """(3.1)–(3.2) at every planning sample: δ*_d = f_nd / k_f, the tool target, IK, q̇_d.

    Args:
        h, rows: Dynamics handle and task rows of the arm.
        tp: Tool-target parameters (:class:`ToolTarget`), kp: stiffness parameters.
        xc, xc_dot: (N, 2) both surface coordinates of the path and their rates.
        f_nd, f_dot: (N,) wanted force [N] and its rate [N/s].
        offset, offset_dot: (N,) a depth offset [m] and its rate [m/s] added to δ*_d (the
            approach from above the surface; zeros without one).
        q_start: IK guess for the first sample; later samples start from the previous one
            moved along its rate, q_d,k−1 + q̇_d,k−1 dt (a first-order predictor: one Newton
            iteration fewer; the solution is the same within the IK's stopping rule).
        dt: Planning period [s].
        q_rest, redundant, lower, upper, tolerance, max_iterations, damping, null_gain,
        min_singular_value: As in :class:`InverseKinematics`.
        q_out, v_out: (N, n) outputs q_d, q̇_d. depth_out: (N,) δ*_d. p_out: (N, 3) p_d.
        info: (7,) output: [reason (PLAN_*), sample, task error, smallest singular value,
            joint, its angle, jump].
    """
    N = xc.shape[0]
    n = q_start.size
    q = q_start.copy()
    work = np.empty(TW_SHAPE)
    R = np.empty((3, 3))
    tw = np.empty(6)
    m = rows.size
    J = np.empty((m, n))
    tw_rows = np.empty(m)
    buf = ik_buffers(m, n)  # the IK's work arrays, once for all samples
    for k in range(N):
        if k > 0:
            for j in range(n):
                q[j] += v_out[k - 1, j] * dt
        kf = stiffness_at(kp, xc[k])
        dd = f_nd[k] / kf + offset[k]
        dd_dot = f_dot[k] / kf + offset_dot[k]
        p = p_out[k]
        if target_pose_twist(tp, xc[k], xc_dot[k], dd, dd_dot, work, p, R, tw) != 0:
            info[0], info[1] = PLAN_AXIS, k
            return PLAN_AXIS
        status, enorm, s_min = ik_solve_into(h, rows, p, R, q, q_rest, redundant, lower, upper,
                                             tolerance, max_iterations, damping, null_gain, J,
                                             min_singular_value, buf)  # fmt: skip
        info[1], info[2], info[3] = k, enorm, s_min
        if status != IK_OK:
            info[0] = PLAN_UNREACHABLE
            return PLAN_UNREACHABLE
        if s_min < min_singular_value:
            info[0] = PLAN_SINGULAR
            return PLAN_SINGULAR
        for j in range(n):
            if q[j] < lower[j] - 1e-9 or q[j] > upper[j] + 1e-9:
                info[0], info[4], info[5] = PLAN_LIMITS, j, q[j]
                return PLAN_LIMITS
        if k > 0:  # how far the solution left the continuation (the IK's start, above)
            jump = 0.0
            for j in range(n):
                jump = max(jump, abs(q[j] - (q_out[k - 1, j] + v_out[k - 1, j] * dt)))
            if jump > MAX_PLAN_JUMP:
                info[0], info[6] = PLAN_JUMP, jump
                return PLAN_JUMP
        for j in range(n):
            q_out[k, j] = q[j]
        for a in range(m):  # q̇_d = J_x⁺ ẋ_d with J_x at the solution (ik_velocity's law)
            tw_rows[a] = tw[rows[a]]
        min_norm_rate_into(J, tw_rows, v_out[k], buf[7], buf[8], buf[9])
        depth_out[k] = dd
    info[0] = PLAN_OK
    return PLAN_OK


@jit
def add_null_space_rates(
    h: int, rows: np.ndarray, q_d: np.ndarray, v_d: np.ndarray, dt: float
) -> None:
    """q̇_d += (I − J⁺J) q̇_fd: the self-motion rate that the minimum-norm J⁺ẋ_d leaves out.

    A redundant arm's q_d(t) keeps the posture error's null-space component at zero,
    Nᵀ(q_rest − q_d) = 0, so Nq̇_d = Ṅ(q_rest − q_d): first order in the posture error, not
    zero. Its null-space part is taken from central differences of the planned q_d (one-sided
    at the ends; O(dt²)), the task part stays the exact J⁺ẋ_d, so that the cubic Hermite
    interpolation through (q_d, q̇_d) is consistent.

    Args:
        h, rows: Dynamics handle and task rows of the arm.
        q_d: (N, n) planned positions [rad]; v_d: (N, n) their rates [rad/s], updated.
        dt: Planning period [s].
    """
    N, n = q_d.shape
    p = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    m = rows.size
    J = np.empty((m, n))
    A = np.empty(m * m)
    L = np.zeros(m * m)
    y = np.empty(m)
    for k in range(N):
        tool_kinematics(h, q_d[k], p, R, J6)
        for a in range(m):
            for j in range(n):
                J[a, j] = J6[rows[a], j]
        lo, hi = max(k - 1, 0), min(k + 1, N - 1)
        fd = (q_d[hi] - q_d[lo]) / ((hi - lo) * dt)
        # the planned samples passed the singular check: J Jᵀ + λ²I is positive definite
        factor_damped_gram(J, 1e-16, A, L)
        add_null_projection(J, L, fd, y, v_d[k], m, n)


class KnownStiffnessPlanner:
    """Plans q_d, q̇_d from the wanted force and path when k_f is known.

    Args:
        robot: The arm (its kinematics only is used).
        contact: The contact model; its stiffness k_f at the target point gives δ*_d (its
            gaps and extent are ignored: the plan goes on as if the surface did).
        force: Wanted normal force f_nd(t).
        path: Wanted surface path x_cd(t).
        q_start: Initial guess of the first IK solve (n,) [rad]; default the rest posture.
        rate: Planning rate [Hz]: IK is solved on this grid and q_d is interpolated between
            samples by cubic Hermite splines through (q_d, q̇_d).
        approach: The approach from above the surface, or None.
        posture: ``"coupling"``: a redundant arm's start posture is chosen on its self-motion
            (:mod:`adcc.planning.posture`) unless ``q_start`` is given; ``"rest"``: the IK
            solution nearest the rest posture.
    """

    def __init__(
        self,
        robot: Robot,
        contact: ContactModel,
        force: ForceProfile,
        path: Path,
        q_start=None,
        rate: float = DEFAULT_RATE,
        approach=None,
        posture: str = "coupling",
    ):
        self.robot = robot
        self.contact = contact
        self.force = force
        self.path = path
        self.rate = float(rate)
        #: The approach from above the surface (:class:`adcc.tasks.approach.Approach`), or None.
        self.approach = approach
        self.q_start = np.array(robot.q_rest if q_start is None else q_start, float)
        self.ik = InverseKinematics(robot, rest_posture=robot.q_rest)
        #: Choose the start posture on the self-motion (:mod:`adcc.planning.posture`) when the
        #: user gave none.
        self.choose_posture = posture == "coupling" and q_start is None
        _, R0 = robot.tool_pose(self.q_start)
        self.target = ToolTarget(contact.surface, robot.planar, reference_axis=R0[:, 0])

    def compute_depth(self, t: float, x_c: ArrayLike) -> tuple[float, float]:
        """δ*_d (3.1) [m] and its rate [m/s] at time t."""
        kp = without_regions(self.contact.kernel_params()[1])  # the plan ignores gaps
        xc = np.ascontiguousarray(self.target.full_coordinates(x_c), dtype=float)
        k = stiffness_at(kp, xc)
        return self.force.compute(t) / k, self.force.compute_derivative(t) / k

    def compute_reference(self, duration: float) -> ReferenceTrajectory:
        """Samples of the reference on [0, duration] at ``rate``.

        For a redundant arm whose start posture the user did not give, the plan is made twice:
        the first sample's posture is moved along its self-motion to the one the gains can hold
        best (:func:`~adcc.planning.posture.choose_posture`), and that posture becomes the rest
        posture of the null-space term for the whole path.

        Raises:
            PlanningError: a target is unreachable, singular or beyond the joint limits.
        """
        trajectory = self._plan(duration)
        if self.choose_posture and self.ik.redundant:
            chosen = choose_posture(self.ik, trajectory.q_d[0])
            self.ik.q_rest = chosen
            self.q_start = chosen.copy()
            self.choose_posture = False
            trajectory = self._plan(duration)
        return trajectory

    def _plan(self, duration: float) -> ReferenceTrajectory:
        n_samples = int(np.ceil(duration * self.rate - 1e-9)) + 1
        times = np.linspace(0.0, (n_samples - 1) / self.rate, n_samples)
        n = self.robot.nq
        x_cd = self.path.compute_array(times).reshape(n_samples, self.path.dim)
        x_dot = self.path.compute_velocity_array(times).reshape(n_samples, self.path.dim)
        full = np.zeros((n_samples, 2))
        full_dot = np.zeros((n_samples, 2))
        full[:, self.target.coordinate_index] = x_cd
        full_dot[:, self.target.coordinate_index] = x_dot
        f_nd = np.ascontiguousarray(self.force.compute_array(times), dtype=float)
        f_dot = np.ascontiguousarray(self.force.compute_derivative_array(times), dtype=float)
        offset, offset_dot = np.zeros(n_samples), np.zeros(n_samples)
        if self.approach is not None:
            offset, offset_dot = (np.ascontiguousarray(a, dtype=float)
                                  for a in self.approach.compute_offset_array(times))  # fmt: skip
        q_d = np.zeros((n_samples, n))
        v_d = np.zeros((n_samples, n))
        depth = np.zeros(n_samples)
        p_d = np.zeros((n_samples, 3))
        info = np.zeros(7)
        ik, r = self.ik, self.robot
        kp = without_regions(self.contact.kernel_params()[1])  # the plan ignores gaps
        plan_samples(ik.handle, ik.rows, self.target.kernel_params(), kp, full, full_dot, f_nd,
                     f_dot, offset, offset_dot, np.ascontiguousarray(self.q_start, dtype=float),
                     1.0 / self.rate, ik.q_rest,
                     ik.redundant, np.ascontiguousarray(r.lower), np.ascontiguousarray(r.upper),
                     ik.tolerance, ik.max_iterations, ik.damping, ik.null_gain,
                     ik.min_singular_value, q_d, v_d, depth, p_d, info)  # fmt: skip
        code, k = int(info[0]), int(info[1])
        if code != PLAN_OK:
            raise PlanningError(self._explain(code, times[k], p_d[k], info), time=float(times[k]))
        if ik.redundant and n_samples > 1:
            add_null_space_rates(ik.handle, ik.rows, q_d, v_d, 1.0 / self.rate)
        return ReferenceTrajectory(t=times, q_d=q_d, v_d=v_d, x_cd=x_cd, f_nd=f_nd,
                                   depth_d=depth, p_d=p_d)  # fmt: skip

    def _explain(self, code: int, t: float, p: np.ndarray, info: np.ndarray) -> str:
        """The message of a failed plan (the same words as :meth:`InverseKinematics.solve`)."""
        target = np.round(p, 5).tolist()
        ik, r = self.ik, self.robot
        if code == PLAN_AXIS:
            return (f"t = {t:.4f} s: the tool reference axis {self.target.reference_axis.tolist()} "
                    "is normal to the surface; choose another initial posture")  # fmt: skip
        if code == PLAN_UNREACHABLE:
            return (f"t = {t:.4f} s: target tool position {target} m is unreachable (task error "
                    f"{info[2]:.2e} after {ik.max_iterations} iterations); move the surface or "
                    "the path closer")  # fmt: skip
        if code == PLAN_SINGULAR:
            return (f"t = {t:.4f} s: target tool position {target} m is at a singular "
                    f"configuration (smallest singular value {info[3]:.2e} < "
                    f"{ik.min_singular_value:g}); move the target away from the workspace "
                    "boundary")  # fmt: skip
        if code == PLAN_LIMITS:
            j = int(info[4])
            return (f"t = {t:.4f} s: target tool position {target} m needs joint "
                    f"{r.joint_names[j]} at {info[5]:.4f} rad, outside [{r.lower[j]:.4f}, "
                    f"{r.upper[j]:.4f}]")  # fmt: skip
        return (
            f"t = {t:.4f} s: the inverse kinematics jumped by {info[6]:.3f} rad from the "
            f"path's continuation q_d + q̇_d·Δt over one sample (Δt = {1.0 / self.rate:g} s) at "
            f"target {target} m (a branch change near a singularity; a path this fast needs a "
            "higher simulation.planning_rate)"
        )

"""Online planning for unknown stiffness, eqs. (3.33)–(3.34) as they should read.

The desired depth is the state δ_d of the motion modification generator
(:mod:`adcc.planning.generator`), driven by the measured force; the joint reference is
integrated online by resolved rates (3.34), corrected:

    q̇_d = J_x⁺(q_d) (ẋ_d + K_c e_x(q_d)) + (I − J_x⁺J_x) k_null (q_rest − q_d),
    q_d(t0) = Ψ⁻¹(x_d(t0)),

with x_d = [δ_d, x_cd, orientation] (the normal component of x_d is the scheduled depth), ẋ_d
its rate (δ̇_d from the generator, the twist analytic: :mod:`adcc.planning.targets`), e_x the
task error of q_d (closed-loop inverse kinematics, Siciliano 1990: without it the
Euler-integrated q_d drifts from x_d), and the null-space term for redundant arms. J_x⁺ is the
damped pseudo-inverse J_xᵀ(J_xJ_xᵀ + λ²I)⁻¹ with λ = 0 unless the smallest singular value σ_min
of J_x is below a threshold σ̄, where λ² = σ̄² − σ_min²; such steps are counted, with the time
of the first. The servos are those of the known-stiffness case: only q_d,i and q̇_d,i change.

The correction K_c e_x is bounded: its translation to v̄_c (``catch_up_speed``, default
0.05 m/s) and its rotation to ω̄_c (``catch_up_rate``, 0.5 rad/s), each scaled as a vector (a
saturated proportional feedback: |e_x| still decreases, at the bound instead of
exponentially). Along the path |K_c e_x| is µm/s and the bounds do not act; they act after a
feed hold (the loop freezes q_d while a force reading is held, :mod:`adcc.sim.loop`), when
x_d has moved on: without them the planner would send the tool after it at K_c |e_x| (after
a 1 s hold on the planar2 line of ``benchmarks/practice_sensors.py``, 20 mm at up to 0.57 m/s
of tool speed).

The planner is a :class:`~adcc.planning.base.ReferenceSource` whose compiled law
:func:`online_step` (signature REFERENCE_STEP) the sampled loop calls; the Python methods call
the same compiled functions. Only the initial inverse kinematics q_d(t0) runs in Python.

Rows (:meth:`UnknownStiffnessPlanner.compute_rows`), :data:`ROW_SIZE` = 7 per instant::

    [f_nd [N] | x_cd (2, both surface coordinates) [m] | ẋ_cd (2) [m/s] | depth offset [m] |
     its rate [m/s]]

The depth offset is the approach from free space (``task.approach``: −height → 0 before the
task, zero without one); the target depth is δ_d + offset, the generator's δ_d alone is its
state (with f_nd = 0 and no contact during the descent it stays at 0).

Parameters ``p`` (:data:`P_HEAD` + n)::

    0 n                      1 dynamics handle (int64 bits)   2 m (task rows)
    3 redundant (0/1)        4 K_c [1/s]                      5 k_null [1/s]
    6 σ̄ [-]                  7:13 task rows (m indices into [v; ω], then −1)
    13:33 tool target (20: surface (16), planar flag, reference axis a (3); targets.py)
    33:42 generator (9, layout of adcc.planning.generator)
    42 v̄_c [m/s], 43 ω̄_c [rad/s]: bounds of the correction K_c e_x (below)
    44:44+n q_rest [rad]

State ``s`` (n + 8)::

    [q_d (n) [rad] | δ_d [m], ⟨fδ⟩ [N·m], ⟨δ²⟩ [m²] (generator) | damped steps | first
     damped time [s] (−1 if none) | the generator's contact latch (3): holding, δ_c [m],
     contact]

Without contact the generator holds its depth (the no-contact rule of
:mod:`adcc.planning.generator`): the latch is updated from the sensed force at each period,
before the rates.

Signals (namespace ``generator``): ``depth_d`` [m] and ``stiffness_estimate`` [N/m], the values
at the instant, before the estimate is updated and the state advanced.

The handle indexes the planner's own copy of the kinematic model (``robot.model``, tool frame),
never the plant's. Linear algebra is allocation-light: σ_min ≥ σ̄ is decided by a Cholesky
factorization of J_xJ_xᵀ − σ̄²I (the eigenvalues of J_xJ_xᵀ, ``np.linalg.eigvalsh``, are only
computed when it fails), and both solves use a Cholesky factor of J_xJ_xᵀ + λ²I.

Continuous mode integrates the same rates: :func:`online_rate` (signature REFERENCE_RATE) gives
the Reference and the state's derivative, which the compiled closed loop
(:mod:`adcc.sim.closed_loop`) calls; the latch is not integrated but changes where contact
starts or ends (:meth:`UnknownStiffnessPlanner.guards`,
:meth:`~UnknownStiffnessPlanner.cross_guard`: solver events, :mod:`adcc.sim.continuous`), so
that the hold engages as in the sampled loop.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc._jit import float_bits, inline, jit, kernel
from adcc.dynamics import copy_fields, pin_log3, pin_tool_kinematics
from adcc.exceptions import ConfigError, PlanningError
from adcc.linalg import add_null_projection, apply_damped_pinv, cholesky_factor, factor_damped_gram
from adcc.parts import Figure, Overlay
from adcc.planning.base import ReferenceSource
from adcc.planning.generator import (
    GEN_MAX_DEPTH,
    GENERATOR_N_LATCH,
    GENERATOR_N_PARAMS,
    GENERATOR_N_STATE,
    LATCH_CONTACT,
    MotionModificationGenerator,
    generator_advance,
    generator_estimate_derivative,
    generator_hold,
    generator_rate,
    generator_stiffness_estimate,
    generator_update_contact,
    generator_update_estimate,
    predicted_residual,
)
from adcc.planning.ik import InverseKinematics
from adcc.planning.posture import choose_posture
from adcc.planning.targets import TP_SIZE, TW_SHAPE, ToolTarget, target_pose_twist
from adcc.robots import Robot
from adcc.signatures import REFERENCE_RATE, REFERENCE_STEP
from adcc.surfaces import Surface
from adcc.tasks import ForceProfile, Path
from adcc.types import (
    Observation,
    Reference,
    obs_depth,
    obs_fn,
    pack_observation,
    reference_size,
    unpack_reference,
)

if TYPE_CHECKING:
    from adcc.sim.record import RunRecord

__all__ = [
    "P_GENERATOR",
    "P_HEAD",
    "P_TARGET",
    "ROW_SIZE",
    "UnknownStiffnessPlanner",
    "online_rate",
    "online_rates",
    "online_step",
]

# -- parameter layout ---------------------------------------------------------------------------
_N = 0
_HANDLE = 1
_M = 2
_REDUNDANT = 3
_KC = 4
_KNULL = 5
_SIGMA = 6
_ROWS = 7
_TP = 13
_GP = _TP + TP_SIZE  # 33
_CATCH = _GP + GENERATOR_N_PARAMS  # 42: the correction's bounds [m/s], [rad/s]
_QREST = _CATCH + 2  # 44
#: Offset of the generator's contact latch in the state, after q_d (n): n + _LATCH.
_LATCH = GENERATOR_N_STATE + 2
#: Offset of the tool target's parameters (20) in ``p``.
P_TARGET = _TP
#: Offset of the generator's parameters (9) in ``p``.
P_GENERATOR = _GP
#: Offset of the correction's bounds v̄_c [m/s], ω̄_c [rad/s] in ``p``.
P_CATCH = _CATCH
#: Length of the parameter vector without q_rest (which adds n).
P_HEAD = _QREST
#: Length of a row of :meth:`UnknownStiffnessPlanner.compute_rows`.
ROW_SIZE = 7

#: Default bounds of the correction K_c e_x [m/s], [rad/s] (module docstring).
CATCH_UP_SPEED = 0.05
CATCH_UP_RATE = 0.5

#: Return code: the reference became non-finite (the loop's reason 4).
CODE_NON_FINITE = 4
#: Return code: the target or the kinematics could not be evaluated (the loop's reason 6).
CODE_FAILED = 6


@inline
def _bound_scale(speed, bound):
    """The factor that brings a correction of norm ``speed`` within ``bound`` (1 inside)."""
    return 1.0 if speed <= bound else bound / speed


@jit
def _handle(p):
    return float_bits(p[_HANDLE])


@jit
def _factor_damped(Jm, sigma, A, L, events, t):
    """Cholesky factor L of A = J_x J_xᵀ + λ²I, damped only where σ_min(J_x) < σ̄.

    σ_min ≥ σ̄ iff J_x J_xᵀ − σ̄²I is positive definite (no eigenvalues needed); otherwise
    λ² = σ̄² − σ_min², and the damped step is counted in ``events[0]`` (the time of the first
    in ``events[1]``).

    Args:
        Jm: J_x, shape (m, n); sigma: σ̄; A, L: (m·m,) outputs, row-major.
        events: The planner's two event entries; t: time [s].

    Returns:
        False if A could not be factored.
    """
    m = Jm.shape[0]
    sigma2 = sigma * sigma
    ok = factor_damped_gram(Jm, -sigma2, A, L)
    for a in range(m):
        A[a * m + a] += sigma2
    if ok:
        cholesky_factor(A, L, m)
        return True
    lam_min = np.linalg.eigvalsh(A.reshape((m, m)))[0]
    s2_min = max(lam_min, 0.0)  # σ_min²
    if s2_min < sigma2:
        for a in range(m):
            A[a * m + a] += sigma2 - s2_min  # damping λ² = σ̄² − σ_min²
        events[0] += 1.0
        if events[1] < 0.0:
            events[1] = t
    return cholesky_factor(A, L, m)


@jit
def online_rates(
    p: np.ndarray,
    s: np.ndarray,
    q_d: np.ndarray,
    row: np.ndarray,
    t: float,
    f_m: float,
    out: np.ndarray,
) -> int:
    """Rates of the planner state: q̇_d of (3.34) (corrected) and δ̇_d of (3.33).

    Counts a damped pseudo-inverse in ``s`` (and the time of the first); reads the generator
    state in ``s`` and the joint reference from ``q_d``.

    Args:
        p: Planner parameters (module layout).
        s: Planner state (module layout); its two event entries are updated.
        q_d: Joint reference at which the rates are evaluated, shape (n,) [rad].
        row: Task values at t, ``[f_nd, x_cd (2), ẋ_cd (2), offset, offset rate]``.
        t: Time [s] (recorded for the first damped step).
        f_m: Measured normal force [N].
        out: Output, ``[q̇_d (n) [rad/s], δ̇_d [m/s]]``, shape (n + 1,) (δ̇_d: the generator's
            rate, without the offset's).

    Returns:
        0, or :data:`CODE_FAILED` (target undefined or kinematics failed).
    """
    n = int(p[_N])
    m = int(p[_M])
    gp = p[_GP : _GP + GENERATOR_N_PARAMS]
    gs = s[n : n + GENERATOR_N_STATE]
    latch = s[n + _LATCH : n + _LATCH + GENERATOR_N_LATCH]
    rate = generator_hold(gp, gs, latch, generator_rate(gp, gs, row[0], f_m))  # δ̇_d (3.33)
    # work: 2-D for the target (chart, R_d), flat for the rest (J_x viewed as m×n once)
    w2 = np.empty((3, TW_SHAPE[1] + 3))
    R_d = w2[:, TW_SHAPE[1] :]
    w = np.empty(45 + 13 * n + 2 * m * m)
    pos = w[0:3]
    R = w[3:12]  # row-major, as the shim writes it
    M = w[12:21]
    e_r = w[21:24]
    tw = w[24:30]
    p_d = w[30:33]
    y = w[33:39]
    c = w[39:45]
    J = w[45 : 45 + 6 * n]  # row-major 6×n
    z = w[45 + 6 * n : 45 + 7 * n]
    Jx = w[45 + 7 * n : 45 + 13 * n]  # the m rows of J the task controls, row-major m×n
    A = w[45 + 13 * n : 45 + 13 * n + m * m]  # J_x J_xᵀ (+ λ²I), row-major
    L = w[45 + 13 * n + m * m :]  # its Cholesky factor
    # x_d and ẋ_d: pose and twist of the target at (x_cd, δ_d), rates (ẋ_cd, δ̇_d)
    code = target_pose_twist(p[_TP:_GP], row[1:3], row[3:5], gs[0] + row[5], rate + row[6],
                             w2[:, : TW_SHAPE[1]], p_d, R_d, tw)  # fmt: skip
    if code != 0:
        return CODE_FAILED
    if pin_tool_kinematics(_handle(p), q_d.ctypes, pos.ctypes, R.ctypes, J.ctypes) != 0:
        return CODE_FAILED
    # e_x = [p_d − p; log₃(R_d Rᵀ)] (CLIK error, world axes)
    for i in range(3):
        for j in range(3):
            M[3 * i + j] = (R_d[i, 0] * R[3 * j] + R_d[i, 1] * R[3 * j + 1]
                            + R_d[i, 2] * R[3 * j + 2])  # fmt: skip
    if pin_log3(M.ctypes, e_r.ctypes) != 0:
        return CODE_FAILED
    # the correction K_c e_x, its translation bounded by v̄_c and its rotation by ω̄_c (the
    # catch-up after a feed hold; near the path it is µm/s and the bounds do not act)
    kc = p[_KC]
    e2_lin, e2_ang = 0.0, 0.0
    for a in range(m):
        r = int(p[_ROWS + a])
        e = p_d[r] - pos[r] if r < 3 else e_r[r - 3]
        if r < 3:
            e2_lin += e * e
        else:
            e2_ang += e * e
    s_lin = _bound_scale(kc * math.sqrt(e2_lin), p[_CATCH])
    s_ang = _bound_scale(kc * math.sqrt(e2_ang), p[_CATCH + 1])
    for a in range(m):
        r = int(p[_ROWS + a])
        e = p_d[r] - pos[r] if r < 3 else e_r[r - 3]
        y[a] = tw[r] + kc * e * (s_lin if r < 3 else s_ang)  # ẋ_d + K_c e_x (bounded)
        for j in range(n):
            Jx[a * n + j] = J[r * n + j]
    # J_x J_xᵀ (+ λ²I where σ_min < σ̄) and its Cholesky factor
    Jm = Jx[: m * n].reshape((m, n))
    if not _factor_damped(Jm, p[_SIGMA], A, L, s[n + GENERATOR_N_STATE :], t):
        return CODE_FAILED
    # q̇_d = J_xᵀ (J_xJ_xᵀ + λ²I)⁻¹ (ẋ_d + K_c e_x)        (3.34), corrected
    apply_damped_pinv(Jm, L, y, c, out, m, n)
    if p[_REDUNDANT] != 0.0:
        # + (I − J_x⁺J_x) z with z = k_null (q_rest − q_d)
        kn = p[_KNULL]
        for j in range(n):
            z[j] = kn * (p[_QREST + j] - q_d[j])
        add_null_projection(Jm, L, z, c, out, m, n)
    out[n] = rate
    return 0


@inline
def _put_reference(n, s, rates, row, ref):
    """The Reference ``[q_d, q̇_d, x_cd, f_nd, δ_d (+ the approach offset)]`` at the state s."""
    for i in range(n):
        ref[i] = s[i]
        ref[n + i] = rates[i]
    ref[2 * n] = row[1]
    ref[2 * n + 1] = row[2]
    ref[2 * n + 2] = row[0]
    ref[2 * n + 3] = s[n] + row[5]


@kernel(REFERENCE_STEP)
def online_step(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    row: np.ndarray,
    t: float,
    dt: float,
    ref: np.ndarray,
    sig: np.ndarray,
) -> int:
    """One control period of the planner (signature REFERENCE_STEP).

    Updates the stiffness estimate from the sensed force and depth, writes the Reference
    ``[q_d, q̇_d, x_cd, f_nd, δ_d]`` at t (q_d and δ_d before they advance), then advances
    q_d ← q_d + dt q̇_d and δ_d ← δ_d + dt δ̇_d (explicit Euler). Signals: δ_d and k̂_f at the
    instant (before the update).

    Returns:
        0; :data:`CODE_NON_FINITE` if q_d became non-finite; :data:`CODE_FAILED` if the rates
        could not be evaluated (nothing written to ``ref``).
    """
    n = int(p[_N])
    gp = p[_GP : _GP + GENERATOR_N_PARAMS]
    gs = s[n : n + GENERATOR_N_STATE]
    f_m = obs[obs_fn(n)]
    if sig.size >= 2:
        sig[0] = gs[0]
        sig[1] = generator_stiffness_estimate(gp, gs)
    generator_update_estimate(gp, gs, f_m, obs[obs_depth(n)], dt)
    generator_update_contact(gp, gs, s[n + _LATCH : n + _LATCH + GENERATOR_N_LATCH], row[0], f_m)
    out = np.empty(n + 1)
    code = online_rates(p, s, s[:n], row, t, f_m, out)
    if code != 0:
        return code
    _put_reference(n, s, out, row, ref)  # δ_d (+ the approach offset) before it advances
    finite = True
    for i in range(n):
        s[i] += dt * out[i]
        if not math.isfinite(s[i]):
            finite = False
    generator_advance(gp, gs, out[n], dt)
    return 0 if finite else CODE_NON_FINITE


@kernel(REFERENCE_RATE)
def online_rate(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    row: np.ndarray,
    t: float,
    ref: np.ndarray,
    ds: np.ndarray,
) -> int:
    """The Reference at t and the state's derivative (signature REFERENCE_RATE, continuous).

    The same rates as :func:`online_step`: ``ds = [q̇_d (n), δ̇_d (under the no-contact hold
    of the latch in s), d⟨fδ⟩/dt, d⟨δ²⟩/dt (the limit of the estimate's update), 0 …]``; the
    event counters and the latch are not integrated (the latch changes at the contact guards,
    :mod:`adcc.sim.continuous`). A damped pseudo-inverse is counted in s.

    Returns:
        0, or :data:`CODE_FAILED` if the rates could not be evaluated.
    """
    n = int(p[_N])
    gp = p[_GP : _GP + GENERATOR_N_PARAMS]
    gs = s[n : n + GENERATOR_N_STATE]
    code = online_rates(p, s, s[:n], row, t, obs[obs_fn(n)], ds)
    if code != 0:
        return code
    _put_reference(n, s, ds, row, ref)
    generator_estimate_derivative(gp, gs, obs[obs_fn(n)], obs[obs_depth(n)],
                                  ds[n + 1 : n + GENERATOR_N_STATE])  # fmt: skip
    for i in range(n + GENERATOR_N_STATE, s.size):
        ds[i] = 0.0
    return 0


class UnknownStiffnessPlanner(ReferenceSource):
    """Generator + resolved-rate planner, stepped at the control rate or as part of an ODE.

    The generator's state is a view of the planner's state (entries n … n + 2): the two are
    always the same numbers.

    Args:
        robot: The arm (kinematics only).
        surface: The surface geometry (its stiffness is NOT used).
        force: Wanted normal force f_nd(t).
        path: Wanted path x_cd(t).
        generator: The motion modification generator.
        q_start: Initial guess for q_d(t0) = Ψ⁻¹(x_d(t0)); default the rest posture.
        clik_gain: K_c [1/s] of the task-error feedback.
        null_gain: k_null [1/s] of the posture term (redundant arms).
        posture: ``"coupling"``: a redundant arm's q_d(t0) is chosen on its self-motion
            (:mod:`adcc.planning.posture`) and kept as the null-space rest posture, unless
            ``q_start`` is given; ``"rest"``: the solution nearest the rest posture.
        singular_value: Threshold σ̄ on the smallest singular value of J_x below which the
            pseudo-inverse is damped.
        approach: The approach from above the surface (:class:`adcc.tasks.approach.Approach`),
            or None; ``force`` and ``path`` are then the delayed ones.
        catch_up_speed: v̄_c [m/s], the bound on the translation of the correction K_c e_x.
        catch_up_rate: ω̄_c [rad/s], the bound on its rotation.

    Attributes:
        robot: The arm.
        generator: The motion modification generator (its state: a view of :attr:`state`).
        target: The tool target x_d(x_cd, δ_d) (:class:`~adcc.planning.targets.ToolTarget`).
        ik: The inverse kinematics that solved q_d(t0).
        q_initial: q_d(t0) [rad].
        params, state: The flat parameters and state of :func:`online_step` (module layout).
    """

    namespace = "generator"
    signal_units: ClassVar[dict[str, str]] = {"depth_d": "m", "stiffness_estimate": "N/m"}
    step_kernel = online_step
    rate_kernel = online_rate

    def __init__(
        self,
        robot: Robot,
        surface: Surface,
        force: ForceProfile,
        path: Path,
        generator: MotionModificationGenerator,
        q_start=None,
        clik_gain: float = 50.0,
        null_gain: float = 1.0,
        singular_value: float = 1.0e-2,
        posture: str = "coupling",
        approach=None,
        catch_up_speed: float = CATCH_UP_SPEED,
        catch_up_rate: float = CATCH_UP_RATE,
    ):
        self.robot = robot
        self.approach = approach
        self.force = force
        self.path = path
        self.generator = generator
        self.clik_gain = float(clik_gain)
        self.null_gain = float(null_gain)
        self.singular_value = float(singular_value)
        for name, value in (("catch_up_speed", catch_up_speed), ("catch_up_rate", catch_up_rate)):
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if not (ok and value > 0.0):  # inf: unbounded
                raise ConfigError(name, value, "a number > 0 [m/s or rad/s] (inf: no bound)")
        self.catch_up_speed = float(catch_up_speed)
        self.catch_up_rate = float(catch_up_rate)
        self.n = robot.nq
        self.ik = InverseKinematics(robot, rest_posture=robot.q_rest)
        q_guess = np.array(robot.q_rest if q_start is None else q_start, float)
        _, R0 = robot.tool_pose(q_guess)
        self.target = ToolTarget(surface, robot.planar, reference_axis=R0[:, 0])
        offset0 = 0.0 if approach is None else -approach.height
        p, R = self.target.compute_pose(path.compute(0.0), offset0, 0.0)
        self.q_initial = self.ik.solve(p, R, q_guess, 0.0)  # q_d(t0) = Ψ⁻¹(x_d(t0))
        if posture == "coupling" and q_start is None:  # adcc.planning.posture
            self.q_initial = choose_posture(self.ik, self.q_initial)
            self.ik.q_rest = self.q_initial.copy()
        self.params = self._build_params()
        self.reset()

    def __deepcopy__(self, memo):
        """A copy with its own kinematics handle (the IK's), rebound in its parameters."""
        new = copy_fields(self, memo)
        new.params[_HANDLE : _HANDLE + 1] = np.array([new.ik.handle], np.int64).view(np.float64)
        n = new.n  # the generator's state and latch are views of the planner's state again
        new.generator.state = new.state[n : n + GENERATOR_N_STATE]
        new.generator.latch = new.state[n + _LATCH : n + _LATCH + GENERATOR_N_LATCH]
        return new

    def _build_params(self) -> np.ndarray:
        n = self.n
        p = np.zeros(P_HEAD + n)
        p[_N] = n
        p[_HANDLE : _HANDLE + 1] = np.array([self.ik.handle], dtype=np.int64).view(np.float64)
        rows = self.ik.rows
        p[_M] = rows.size
        p[_REDUNDANT] = 1.0 if self.ik.redundant else 0.0
        p[_KC] = self.clik_gain
        p[_KNULL] = self.null_gain
        p[_SIGMA] = self.singular_value
        p[_ROWS : _ROWS + 6] = -1.0
        p[_ROWS : _ROWS + rows.size] = rows
        p[_TP:_GP] = self.target.kernel_params()
        p[_GP:_CATCH] = self.generator.kernel_params()
        p[_CATCH] = self.catch_up_speed
        p[_CATCH + 1] = self.catch_up_rate
        p[_QREST:] = self.ik.q_rest
        return p

    # -- ReferenceSource ----------------------------------------------------------------------
    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        """δ_d [m] and k̂_f [N/m] at the instant."""
        return {"depth_d": (), "stiffness_estimate": ()}

    def compute_rows(self, t: np.ndarray) -> np.ndarray:
        """``[f_nd, x_cd (2), ẋ_cd (2), offset, offset rate]`` at the times t [s], (len(t), 7)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        rows = np.zeros((t.size, ROW_SIZE))
        idx = self.target.coordinate_index
        rows[:, 0] = self.force.compute_array(t)
        rows[:, 1 + idx] = self.path.compute_array(t)
        rows[:, 3 + idx] = self.path.compute_velocity_array(t)
        if self.approach is not None:
            rows[:, 5], rows[:, 6] = self.approach.compute_offset_array(t)
        return rows

    def compute_initial_state(self) -> np.ndarray:
        """``[q_d(t0), δ_d = 0 and the estimate at its guess, 0 damped steps, −1, latch 0]``."""
        return np.concatenate([self.q_initial, self.generator.kernel_state(), [0.0, -1.0],
                               np.zeros(GENERATOR_N_LATCH)])  # fmt: skip

    def reset(self) -> None:
        """q_d back to q_d(t0), δ_d to 0, the estimate to its guess, events cleared."""
        super().reset()
        n = self.n
        self.generator.state = self.state[n : n + GENERATOR_N_STATE]
        self.generator.latch = self.state[n + _LATCH : n + _LATCH + GENERATOR_N_LATCH]

    def step(self, t: float, observation: Observation, dt: float) -> Reference:
        """The Reference at t [s] from the sensed Observation, then advance by dt [s].

        Raises:
            PlanningError: The reference became non-finite, or the target or the kinematics
                could not be evaluated.
        """
        n = self.n
        row = np.ascontiguousarray(self.compute_rows(np.array([float(t)]))[0])
        ref = np.zeros(reference_size(n))
        sig = np.zeros(self.signal_size)
        code = online_step(self.params, self.state, pack_observation(observation), row,
                           float(t), float(dt), ref, sig)  # fmt: skip
        self._raise(code, t, row)
        return unpack_reference(ref, n)

    def _raise(self, code: int, t: float, row: np.ndarray) -> None:
        if code == 0:
            return
        if code == CODE_NON_FINITE:
            raise PlanningError(f"t = {t:.4f} s: the online reference became non-finite", time=t)
        if not self.target.planar:  # raises with the target's message if the target failed
            self.target.compute_pose(row[1:3], self.generator.depth + row[5], t)
        raise PlanningError(f"t = {t:.4f} s: the planner's kinematics failed "
                            f"({dynamics.last_error()})", time=t)  # fmt: skip

    # -- report hooks (adcc.report) -------------------------------------------------------------
    def _residual(self, record: RunRecord) -> float | None:
        """|f_n − f_nd| [N] that the paper's generator leaves in steady state, when it applies.

        The closed form f_nd λ_f / (λ_f + κ_f k_f) (docs/derivation.md §10) holds for the
        ``paper`` variant on a constant stiffness (``record.info["contact_stiffness"]``, the
        plant's, read after the run for the report only), with f_nd taken at the end of the
        run; None otherwise.
        """
        gen = self.generator
        k_f = record.info.get("contact_stiffness")
        duration = record.info.get("duration")
        if gen.variant != "paper" or k_f is None or duration is None:
            return None
        f_end = self.force.compute(duration)
        return abs(predicted_residual(f_end, gen.lambda_f, gen.gain, float(k_f)))

    def compute_metrics(self, record: RunRecord) -> dict[str, float]:
        """``force_residual_predicted`` [N] where the paper's closed form applies."""
        residual = self._residual(record)
        return {} if residual is None else {"force_residual_predicted": residual}

    def compute_summary(self, record: RunRecord, metrics: dict) -> list[str]:
        """The steady force error the paper's generator leaves by design."""
        residual = metrics.get("force_residual_predicted")
        if residual is None:
            return []
        return [
            f"the paper's generator (3.33) leaves a steady force error "
            f"f_nd·λ_f/(λ_f + κ_f·k_f) = {residual:.4g} N by design "
            "(controller.generator.variant: estimated_stiffness or integral removes it)"
        ]

    def compute_warnings(self, record: RunRecord, metrics: dict) -> list[str]:
        """Rate evaluations with a damped pseudo-inverse (near a singularity)."""
        damped = record.info.get("damped_steps")
        if not damped:
            return []
        return [f"the online planner passed near a singularity: its pseudo-inverse was damped "
                f"in {damped} control steps, first at t = "
                f"{record.info['first_damped_time']:.4f} s"]  # fmt: skip

    def compute_overlays(self, record: RunRecord, metrics: dict) -> list[Overlay]:
        """The paper's predicted steady force on ``force.png``."""
        residual = metrics.get("force_residual_predicted")
        if residual is None or record.f_nd.size == 0 or not record.f_nd[-1] > 0:
            return []
        ratio = 1.0 - residual / record.f_nd[-1]  # κ_f k_f / (λ_f + κ_f k_f)
        return [Overlay("force.png", f"paper's predicted steady force ({ratio:.3g}·$f_{{nd}}$)",
                        record.t, ratio * record.f_nd, "C2:")]  # fmt: skip

    def compute_figures(self, record: RunRecord, metrics: dict) -> list[Figure]:
        """``generator.png``: the scheduled depth δ_d against the depth, and the force the
        generator was driven by (measured, where the sensors report it) against f_n, f_nd."""
        depth_d = record.signal(f"{self.namespace}.depth_d")
        if depth_d is None:
            return []
        f_m = record.signal("sensor.f_n")  # what the generator read (3.33)
        title = record.info.get("scenario", "")

        def draw(plt: Any) -> Any:
            from adcc.drawing import legend_outside, line

            t = record.t
            fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
            line(a1, t, depth_d * 1e3, "k--", lw=1.5, label=r"scheduled $\delta_d$")
            line(a1, t, record.delta * 1e3, "C0", lw=1.0, label=r"depth $\delta$")
            a1.set_ylabel("depth [mm]")
            a1.set_title(f"{title}: motion modification generator")
            legend_outside(a1)
            if f_m is not None:
                line(a2, t, f_m, "C7", lw=0.6, label="measured (sensor)")
            line(a2, t, record.f_n, "C0", lw=1.2, label="true $f_n$")
            line(a2, t, record.f_nd, "k--", lw=1.5, label="wanted $f_{nd}$")
            a2.set_ylabel("normal force [N]")
            a2.set_xlabel("time [s]")
            legend_outside(a2)
            return fig

        return [Figure("generator.png", draw)]

    def compute_plausibility(self, record: RunRecord, metrics: dict) -> list[str]:
        """The generator's depth at its guard ``max_depth`` at the end of the run."""
        depth = record.signals.get("generator.depth_d")
        if depth is None or depth.size == 0:
            return []
        guard = float(self.generator.kernel_params()[GEN_MAX_DEPTH])
        if abs(float(depth[-1])) >= 0.999 * guard:
            return [
                f"the generator's depth ends at its guard max_depth = {guard:.4g} m (the "
                "surface is much softer than its guess or out of reach, or contact is "
                "lost: raise controller.generator.max_depth or check the surface)"
            ]
        return []

    def info(self) -> dict:
        """``{"damped_steps": int, "first_damped_time": float | None}``."""
        return {"damped_steps": self.damped_steps, "first_damped_time": self.first_damped_time}

    # -- state ------------------------------------------------------------------------------
    @property
    def q_d(self) -> np.ndarray:
        """The joint reference q_d [rad] (a copy)."""
        return self.state[: self.n].copy()

    @q_d.setter
    def q_d(self, value: ArrayLike) -> None:
        self.state[: self.n] = value

    @property
    def damped_steps(self) -> int:
        """Number of rate evaluations with a damped pseudo-inverse since the reset."""
        return int(self.state[self.n + GENERATOR_N_STATE])

    @damped_steps.setter
    def damped_steps(self, value: int) -> None:
        self.state[self.n + GENERATOR_N_STATE] = float(value)

    @property
    def first_damped_time(self) -> float | None:
        """Time [s] of the first damped pseudo-inverse, None if none."""
        v = float(self.state[self.n + GENERATOR_N_STATE + 1])
        return None if v < 0.0 else v

    @first_damped_time.setter
    def first_damped_time(self, value: float | None) -> None:
        self.state[self.n + GENERATOR_N_STATE + 1] = -1.0 if value is None else float(value)

    # -- Python evaluation of the same compiled law ---------------------------------------------
    def compute_rates(self, t: float, q_d: np.ndarray, f_m: float) -> tuple[np.ndarray, float]:
        """(q̇_d (n,) [rad/s], δ̇_d [m/s]) at time t for q_d and the generator's state.

        A damped pseudo-inverse is counted as in :func:`online_step`.

        Raises:
            PlanningError: The target or the kinematics could not be evaluated.
        """
        row = np.ascontiguousarray(self.compute_rows(np.array([float(t)]))[0])
        out = np.empty(self.n + 1)
        q = np.ascontiguousarray(q_d, dtype=np.float64)
        self._raise(online_rates(self.params, self.state, q, row, float(t), float(f_m), out),
                    t, row)  # fmt: skip
        return out[: self.n], float(out[self.n])

    # -- continuous mode: the latch changes where contact starts or ends ----------------------
    @property
    def event_entries(self) -> slice:
        """The damped-step counter and the time of the first (not integrated)."""
        return slice(self.n + GENERATOR_N_STATE, self.n + GENERATOR_N_STATE + 2)

    def guards(self, obs: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The latch's guards at the flat Observation and row: (values, directions).

        ``[f_m − f_c, f_nd − f_c]``: where the first crosses zero in its direction, contact
        starts (+1, from no contact) or ends (−1); where the second falls through zero while
        the generator holds, the wanted force is gone and the hold ends. Direction 0: not
        watched.
        """
        f_c = self.generator.contact_force
        latch = self.generator.latch
        values = np.array([obs[obs_fn(self.n)] - f_c, row[0] - f_c])
        contact = latch[LATCH_CONTACT] != 0.0
        return values, np.array([-1.0 if contact else 1.0, -1.0 if self.generator.holding else 0.0])

    def cross_guard(self, i: int, obs: np.ndarray, row: np.ndarray) -> None:
        """The latch after guard i is crossed, in place (:func:`generator_update_contact`).

        At the crossing the measured force is f_c: the last instant in contact (f_m just
        above f_c, which sets δ_c = δ_d) and then the first without (f_m = f_c), the law of
        the sampled loop's periods applied at the two sides of the crossing.
        """
        f_c = self.generator.contact_force
        above = math.nextafter(f_c, math.inf)
        if i == 0:
            if self.generator.latch[LATCH_CONTACT] != 0.0:  # contact ends
                self.generator.update_contact(row[0], above)
                self.generator.update_contact(row[0], f_c)
            else:  # contact starts
                self.generator.update_contact(row[0], above)
        else:  # no force wanted any more
            self.generator.update_contact(f_c, min(float(obs[obs_fn(self.n)]), f_c))

    def start_continuous(self, obs: np.ndarray, row: np.ndarray) -> None:
        """The latch at t0 from the first Observation, as the sampled loop's first period."""
        self.generator.update_contact(row[0], obs[obs_fn(self.n)])

    def record(self) -> dict[str, float]:
        """The signals at this instant: ``depth_d`` [m], ``stiffness_estimate`` [N/m]."""
        return {"depth_d": self.generator.depth,
                "stiffness_estimate": self.generator.stiffness_estimate}  # fmt: skip

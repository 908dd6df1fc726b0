"""The Pinocchio engine: the arm (2.1) with the compliant contact (2.4), the disturbance (2.2)
and joint friction.

M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + J_p(q)ᵀ f(q) + d(t, q, q̇) + τ_f(q̇)        (2.1)

with f the unilateral contact force of (2.4) on the tool (our sign convention: f = k_f δ n_out,
see :mod:`adcc.contact`). The rigid-body algorithms are Pinocchio's (ABA and frame kinematics,
called from compiled code through :mod:`adcc.dynamics`); contact, disturbance and the
integrators are the compiled laws of :mod:`adcc.contact`, :mod:`adcc.sim.disturbance` and
:mod:`adcc.sim.integrators`. The joint friction τ_f,i = −b_i q̇_i − f_c,i tanh(q̇_i / v_s,i)
(:class:`adcc.sim.disturbance.JointFriction`) is a stiff law near q̇ = 0: where its slope
needs it, each physics step h is split into m equal steps so that (h/m) λ_f ≤ 1, with λ_f the
largest eigenvalue of M⁻¹ diag(b + f_c/v_s) at the start posture times 1.5 (a margin for the
postures the arm moves through); λ_f = 0 without friction. The engine knows everything about
the plant; no controller imports it.

The actuators are part of the plant: each drive applies the commanded torque limited to
±τ_max,i and, in sampled mode, changed by at most τ̇_max,i·T per control period T; the plant
integrates the applied torque and the Observation reports it (a drive measures its own torque).

Parameters ``p``: the layout every engine shares (:mod:`adcc.engines.plant_laws`: n, the
handle of the arm (int64 bits), the integrator id, the surface, stiffness, disturbance,
drives' limits, joint friction, λ_f, the friction at the tool [μ, v_s, c_t], then the payload
changes' times and the handles of the arm with the new payloads; offsets ``tmax_at`` …
``tail_at`` there).

State ``x``: [q (n), q̇ (n), τ applied over the last period (n)].

Workspace ``w``: p (3), R (9), J (6n), f (3), x_c (2), τ_total (n), τ_applied (n), the pose
cache (1 + n: a flag, then the q at which p and R were computed), the integrator's 9n, then
the disturbance and the friction (n each), then the tool point's velocity (3; friction at the
tool).

Per RK4 stage the engine runs ABA's first pass (``pin_aba_first_pass``: it holds the forward
kinematics, hence the tool pose), the contact force f at that pose, and the rest of ABA with f
as an external force on the tool frame (``pin_aba_tool_force``): J_pᵀ f without the frame
Jacobian, and no forward kinematics beside ABA's. The observation at t_k and the first stage of
the step from t_k are at the same (q_k, q̇_k): the observation runs the first pass, the pose
cache tells the stage that the pose is there, and the shim finishes ABA from the pass it kept.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import types
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc._jit import F8, F8_2D, address, float_bits, inline, jit, kernel, view
from adcc.contact import ContactModel
from adcc.dynamics import (
    pin_aba_first_pass,
    pin_aba_tool_force,
    pin_rnea,
    pin_tool_kinematics,
)
from adcc.engines.plant_laws import (
    add_tool_friction,
    apply_actuator_limits,
    compute_loads,
    drags,
    next_change,
    observe_at_pose,
    payload_slot,
    plant_params,
    tail_at,
    tool_contact,
)
from adcc.engines.plant_laws import split as step_split
from adcc.engines.registry import ENGINES
from adcc.engines.rigid_body import RigidBodyEngine
from adcc.exceptions import ConfigError, ModelError
from adcc.signatures import ENGINE_ACCELERATION, ENGINE_OBSERVE, ENGINE_STEP
from adcc.sim.integrators import (
    EULER,
    WORKSPACE_PER_JOINT,
    euler_finish,
    rk4_slot,
    rk_finish,
    rk_point,
    stage_count,
    stage_point,
)

if TYPE_CHECKING:
    from adcc.sim.record import RunRecord


@inline
def _cache_at(n):
    """Offset of the pose cache in the workspace: [flag (1: valid), q (n)]."""
    return 17 + 8 * n


@inline
def _integrator_at(n):
    """Offset of the integrator's workspace."""
    return 18 + 9 * n


@inline
def _loads_at(n):
    """Offset of the disturbance d (n) and the friction τ_f (n) in the workspace."""
    return _integrator_at(n) + WORKSPACE_PER_JOINT * n


@inline
def _first_pass_cached(h, q, v, w, n):
    """ABA's first pass at (q, q̇) on handle h; the tool pose at q into w[0:3] (p [m]) and
    w[3:12] (R, row-major).

    Skips the pass when the workspace already holds the pose at exactly this q (the
    observation at t_k and the first RK4 stage from t_k): ``pin_aba_tool_force`` then finishes
    the pass that the shim kept, or runs it again if the handle's last pass was elsewhere.
    Every handle of the engine (the payload changes) has the same kinematics, so the pose does
    not depend on which one.
    """
    c = _cache_at(n)
    if w[c] == 1.0:
        same = True
        for i in range(n):
            if w[c + 1 + i] != q[i]:
                same = False
                break
        if same:
            return 0
    code = pin_aba_first_pass(h, address(q, 0), address(v, 0), address(w, 0), address(w, 3))
    for i in range(n):
        w[c + 1 + i] = q[i]
    w[c] = 1.0 if code == 0 else 0.0
    return code


@inline
def _velocity_at(n):
    """Offset of the tool point's velocity (3) [m/s] in the workspace (friction at the tool)."""
    return _loads_at(n) + 2 * n


@inline
def _tool_velocity(h, q, v, w, n):
    """The tool point's velocity J_p(q) q̇ (3) [m/s] into the workspace (:func:`_velocity_at`),
    from the frame Jacobian at q (friction at the tool only: an extra kinematics pass, after
    which ABA's next call runs its first pass again)."""
    jac = view(w, 12, 12 + 6 * n)
    code = pin_tool_kinematics(h, address(q, 0), address(w, 0), address(w, 3), address(jac, 0))
    vel = view(w, _velocity_at(n), _velocity_at(n) + 3)
    for a in range(3):
        s = 0.0
        for i in range(n):
            s += jac[a * n + i] * v[i]
        vel[a] = s
    return code


@inline
def _handle(p):
    return float_bits(p[1])


@inline
def pin_acceleration(
    p: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    t: float,
    w: np.ndarray,
    qdd: np.ndarray,
    tm: float,
) -> int:
    """q̈ of (2.1) at (q, q̇) under τ: contact force on the tool, disturbance, friction, ABA.

    Args:
        p: Engine parameters.
        q, v: Joint positions [rad] and velocities [rad/s] (n,).
        tau: Actuator torque (n,) [N·m].
        t: Time [s] (the disturbance's sine).
        w: Engine workspace.
        qdd: Output (n,) [rad/s²].
        tm: The time [s] whose arm (payload) acts: the step's, so that a step's stages see
            one arm (steps are cut at the changes: :func:`engine_step`).

    Returns:
        0, or the dynamics' nonzero code (a Pinocchio call failed).
    """
    n = int(p[0])
    h = payload_slot(p, tm)
    pos = view(w, 0, 3)
    f = view(w, 12 + 6 * n, 15 + 6 * n)
    xc = view(w, 15 + 6 * n, 17 + 6 * n)
    tt = view(w, 17 + 6 * n, 17 + 7 * n)
    code = _first_pass_cached(h, q, v, w, n)
    tool_contact(p, pos, f, xc)
    if drags(p) and (f[0] != 0.0 or f[1] != 0.0 or f[2] != 0.0):
        code |= _tool_velocity(h, q, v, w, n)
        add_tool_friction(p, f, view(w, _velocity_at(n), _velocity_at(n) + 3))
    dist = view(w, _loads_at(n), _loads_at(n) + n)
    fric = view(w, _loads_at(n) + n, _loads_at(n) + 2 * n)
    compute_loads(p, n, t, q, v, tau, dist, fric, tt)
    # J_pᵀ f as ABA's external force on the tool (no Jacobian; f = 0 out of contact)
    return code | pin_aba_tool_force(h, address(q, 0), address(v, 0), address(tt, 0),
                                     address(f, 0), address(qdd, 0))  # fmt: skip


@inline
def engine_step(
    p: np.ndarray, x: np.ndarray, w: np.ndarray, tau: np.ndarray, t: float, h: float, n_sub: int
) -> int:
    """Integrate the plant over n_sub steps of h under the held τ; 0, or 8 (Pinocchio failed).

    Each step of h is split into m = ⌈h λ_f⌉ equal steps where the friction is stiff (module
    docstring); m = 1 without friction. A step is cut where a payload changes
    (:func:`adcc.engines.plant_laws.next_change`): every stage of a piece sees one arm.
    """
    n = int(p[0])
    iw = view(w, _integrator_at(n), w.size)
    q = view(x, 0, n)
    v = view(x, n, 2 * n)
    applied = view(x, 2 * n, 3 * n)
    apply_actuator_limits(p, tau, applied, h * n_sub, applied)
    tau = applied
    method = int(p[2])
    m = step_split(p, h, view(w, 12 + 6 * n, 15 + 6 * n))  # (the last contact force)
    h = h / m
    for k in range(n_sub * m):
        a = t + k * h
        end = a + h
        while True:  # the step's pieces between payload changes, each with one arm
            b = next_change(p, a, end)
            if _piece(p, q, v, tau, w, iw, method, a, b - a, 0.5 * (a + b), n) != 0:
                return 8
            if b >= end:
                break
            a = b
    return 0


@inline
def _piece(p, q, v, tau, w, iw, method, a, h, tm, n):
    """One step of h [s] from a [s] with the arm of tm; 0, or 8 (Pinocchio failed). One call
    of :func:`pin_acceleration` for every method (its code is inlined once)."""
    euler = method == EULER
    for stage in range(1 if euler else stage_count(method)):
        if euler:
            dt, qs, vs = 0.0, q, v
        else:
            dt = rk_point(method, stage, h, q, v, iw)
            qs, vs = stage_point(iw, n)
        if pin_acceleration(p, qs, vs, tau, a + dt, w, rk4_slot(stage, iw, n), tm) != 0:
            return 8
    if euler:
        euler_finish(h, q, v, rk4_slot(0, iw, n))
    else:
        rk_finish(method, h, q, v, iw)
    return 0


@kernel(ENGINE_STEP)
def pin_engine_step(
    p: np.ndarray, x: np.ndarray, w: np.ndarray, tau: np.ndarray, t: float, h: float, n_sub: int
) -> int:
    """:func:`engine_step` as the loop's compiled law (signature ENGINE_STEP)."""
    return engine_step(p, x, w, tau, t, h, n_sub)


#: Signatures of the rollouts: the compiled ENGINE_STEP law is an argument (a first-class
#: function, as the loop takes it), so the step is compiled once, not inlined here again.
_ROLLOUT = types.int64(types.FunctionType(ENGINE_STEP), F8, F8, F8, F8, types.float64,
                       types.float64, types.int64, F8_2D)  # fmt: skip
_ROLLOUTS = types.int64(types.FunctionType(ENGINE_STEP), F8, F8, F8, F8, F8_2D, types.float64,
                        types.int64, types.float64[:, :, ::1])  # fmt: skip


@kernel(_ROLLOUT)
def _rollout(step, p, x, w, tau, t, h, steps, out):
    """``steps`` periods of h from t under the held τ; q after each into out (steps, n).

    ``step`` is the compiled ENGINE_STEP law (:data:`pin_engine_step`'s dispatcher), called as
    the loop calls it: the step law is compiled once, not again inlined here.
    """
    n = out.shape[1]
    for k in range(steps):
        code = step(p, x, w, tau, t + k * h, h, 1)
        if code != 0:
            return code
        for i in range(n):
            out[k, i] = x[i]
    return 0


@kernel(_ROLLOUTS)
def _rollouts(step, p, x, w, x0, taus, h, steps, out):
    """For each row of taus (P, n): from the state x0, ``steps`` periods of h from t = 0 under
    it held (:func:`_rollout`); q after each into out (P, steps, n)."""
    n = out.shape[2]
    for k in range(taus.shape[0]):
        for i in range(x0.size):
            x[i] = x0[i]
        for s in range(steps):
            code = step(p, x, w, taus[k], s * h, h, 1)
            if code != 0:
                return code
            for i in range(n):
                out[k, s, i] = x[i]
    return 0


@kernel(ENGINE_OBSERVE)
def pin_engine_observe(
    p: np.ndarray, x: np.ndarray, w: np.ndarray, t: float, obs: np.ndarray
) -> int:
    """The true Observation at x (signature ENGINE_OBSERVE).

    Its pose comes from ABA's first pass on the handle of the arm at t, which the first RK4
    stage from t finishes.
    """
    n = int(p[0])
    h = payload_slot(p, t)
    if _first_pass_cached(h, view(x, 0, n), view(x, n, 2 * n), w, n) != 0:
        return 8
    vel = view(w, _velocity_at(n), _velocity_at(n) + 3)
    if drags(p):
        if _tool_velocity(h, view(x, 0, n), view(x, n, 2 * n), w, n) != 0:
            return 8
    observe_at_pose(p, x, t, view(w, 0, 3), vel, obs)
    return 0


@kernel(ENGINE_ACCELERATION)
def pin_engine_acceleration(
    p: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    t: float,
    w: np.ndarray,
    qdd: np.ndarray,
) -> int:
    """q̈ at (q, q̇) under the commanded τ, limited to ±τ_max (signature ENGINE_ACCELERATION)."""
    n = int(p[0])
    applied = w[17 + 7 * n : 17 + 8 * n]
    apply_actuator_limits(p, tau, applied, 0.0, applied)
    return pin_acceleration(p, q, v, applied, t, w, qdd, t)


@jit
def _holding_torque(p, q, w, out):
    """τ that holds the arm at rest at q: g(q) − J_pᵀ f(q) − d(q, 0) (what a drive measures)."""
    n = int(p[0])
    h = _handle(p)
    zero = np.zeros(n)
    pos = w[0:3]
    jac = w[12 : 12 + 6 * n]
    f = w[12 + 6 * n : 15 + 6 * n]
    xc = w[15 + 6 * n : 17 + 6 * n]
    code = pin_tool_kinematics(h, q.ctypes, pos.ctypes, w[3:12].ctypes, jac.ctypes)
    w[_cache_at(n)] = 0.0  # p, R overwritten: the pose cache no longer says where they are
    tool_contact(p, pos, f, xc)
    code |= pin_rnea(h, q.ctypes, zero.ctypes, zero.ctypes, out.ctypes)
    dist, fric, load = np.zeros(n), np.zeros(n), np.zeros(n)
    compute_loads(p, n, 0.0, q, zero, zero, dist, fric, load)  # d(q, 0) (no friction at rest)
    for i in range(n):
        jtf = jac[i] * f[0] + jac[n + i] * f[1] + jac[2 * n + i] * f[2]
        out[i] = out[i] - jtf - load[i]
    return code


@ENGINES.register
class PinocchioEngine(RigidBodyEngine):
    """The arm on Pinocchio in contact with a compliant surface.

    Args:
        robot: The plant's arm (payload included in its model).
        contact: Surface and stiffness (constant or a patch).
        disturbance: Input disturbance d; None for none.
        friction: Joint friction (:class:`~adcc.sim.disturbance.JointFriction`); None: the
            robot's own ``friction`` attribute if it has one, else none.
        integrator: ``"rk4"``, ``"heun"``, ``"rk3"`` or ``"euler"`` (semi-implicit).
        torque_limit: τ_max (n,) [N·m] of the drives; None: no limit.
        torque_rate_limit: τ̇_max (n,) [N·m/s]; None: no limit.
        changes: ``[(t_k [s], robot_k), ...]``, increasing t_k: from t_k on the plant is
            ``robot_k`` (the same arm with another payload: a payload picked up or put down).
    """

    name = "pinocchio"
    step_kernel = pin_engine_step
    observe_kernel = pin_engine_observe
    acceleration_kernel = pin_engine_acceleration

    def __init__(self, robot, contact: ContactModel, disturbance=None, integrator: str = "rk4",
                 torque_limit=None, torque_rate_limit=None, changes=(),
                 friction=None):  # fmt: skip
        times = self._set_plant(robot, contact, disturbance, integrator, torque_limit,
                                torque_rate_limit, changes, friction)  # fmt: skip
        self._handle = dynamics.Handle(robot.model, int(robot.tool_frame_id))
        head = self._head(self._handle.as_float())
        self._changes = [dynamics.Handle(r.model, int(r.tool_frame_id)) for _, r in changes]
        self.params = plant_params(
            head,
            contact,
            self.disturbance,
            self.torque_limit,
            self.torque_rate_limit,
            self.friction,
            times,
            [h.as_float() for h in self._changes],
        )
        self.workspace = np.zeros(_velocity_at(self.n) + 3)
        self.reset(robot.q_rest)

    def __deepcopy__(self, memo):
        """A copy with its own Pinocchio handle, rebound in its parameters."""
        new = dynamics.copy_fields(self, memo)
        new.params[1] = new._handle.as_float()
        k0 = tail_at(self.n) + 1 + len(self._changes)
        for k, h in enumerate(new._changes):
            new.params[k0 + k] = h.as_float()
        return new

    def mass_matrix_at(self, q: np.ndarray) -> np.ndarray:
        """M(q) of the plant (Pinocchio's CRBA)."""
        return self.robot.mass_matrix(q)

    def tool_jacobian_at(self, q: np.ndarray) -> np.ndarray:
        """J_p(q) (3, n) of the plant (Pinocchio's frame Jacobian)."""
        return self.robot.tool_jacobian(q)[:3]

    def compute_warnings(self, record: RunRecord, metrics: dict) -> list[str]:
        """Pinocchio called through its Python bindings (no compiled shim): a slower run."""
        if record.info.get("dynamics") != "python":
            return []
        return ["Pinocchio is called through its Python bindings "
                f"({dynamics.fallback_reason()}); the run is slower than with the compiled shim "
                "(reinstall with a C++ compiler: pip install .)"]  # fmt: skip

    def holding_torque(self, q: ArrayLike) -> np.ndarray:
        """The torque each drive holds, at rest at q, to keep the arm still [N·m] (n,).

        What the drives measure when their brakes release at the start (the plant reports it:
        g(q) − J_pᵀ f(q) − d(q, 0) of the real arm, contact and disturbance included; the
        friction is zero at rest).
        """
        out = np.zeros(self.n)
        _holding_torque(self.params, self.joint_vector(q, "q"), self.workspace, out)
        return out

    def rollout(self, tau: ArrayLike, steps: int, h: float, t: float = 0.0) -> np.ndarray:
        """:meth:`Engine.rollout` in one compiled call (the same step law, the same numbers)."""
        out = np.zeros((int(steps), self.n))
        code = _rollout(pin_engine_step.dispatcher, self.params, self.state, self.workspace,
                        self.joint_vector(tau), float(t), float(h), int(steps), out)  # fmt: skip
        if code != 0:
            raise ModelError(f"Pinocchio failed during a rollout: {dynamics.last_error()}")
        return out

    def rollouts_from(self, q: ArrayLike, taus: ArrayLike, steps: int, h: float) -> np.ndarray:
        """:meth:`rollout` from rest at q under each row of ``taus`` (P, n) [N·m] in turn, in
        one compiled call (the same numbers as P pairs of :meth:`reset` and :meth:`rollout`).

        Returns:
            (P, steps, n) joint positions [rad] after each step; the engine is left at the
            end of the last rollout.
        """
        self.reset(q)
        taus = np.ascontiguousarray(np.atleast_2d(np.asarray(taus, dtype=np.float64)))
        if taus.ndim != 2 or taus.shape[1] != self.n:
            raise ConfigError("tau", list(taus.shape), f"rows of {self.n} torques [N·m]")
        out = np.zeros((taus.shape[0], int(steps), self.n))
        code = _rollouts(pin_engine_step.dispatcher, self.params, self.state, self.workspace,
                         self.state.copy(), taus, float(h), int(steps), out)  # fmt: skip
        if code != 0:
            raise ModelError(f"Pinocchio failed during a rollout: {dynamics.last_error()}")
        return out

    def describe(self) -> dict:
        return {"engine": self.name, "dynamics": dynamics.backend()}

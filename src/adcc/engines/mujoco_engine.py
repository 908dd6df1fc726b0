"""The MuJoCo engine: the same plant (2.1) as the Pinocchio engine, by independent code.

M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + J_p(q)ᵀ f(q) + d(t, q, q̇) + τ_f(q̇)        (2.1)

MuJoCo (its C library, called from compiled code: :mod:`adcc.engines.mujoco_model`) computes
the kinematics, the inertia and its factorization, the bias forces, the Jacobian of the tool
force and q̈; the laws around them are the ones the Pinocchio engine applies
(:mod:`adcc.engines.plant_laws`: the contact (2.4) at the tool, the disturbance (2.2), joint
friction, the drives' limits, the payload changes), and the integrators are adcc's
(:mod:`adcc.sim.integrators`: RK4, Heun, RK3 or semi-implicit Euler, the friction's split of
a step), so that the same integrator means the same scheme on both engines: a cross-check.

Per evaluation of q̈ at (q, q̇) under τ (every RK4 stage): qpos, qvel ← (q, q̇); MuJoCo's
``mj_kinematics`` (the tool site's pose), ``mj_comPos``, ``mj_crb`` (M(q), armature
included), ``mj_factorM`` and ``mj_comVel``; the contact force f at the tool position (with
friction at the tool: the site's velocity by ``mj_objectVelocity``); qfrc_applied ← τ + d +
τ_f, then ``mj_applyFT`` adds J_pᵀ f for f at the tool point; ``mj_rne`` (C q̇ + g);
q̈ = M⁻¹(qfrc_applied − C q̇ − g) by ``mj_solveM``. That is ``mj_forward`` of a model
without passive forces, actuators, constraints or contacts, less the stages such a model does
not need (with ``mj_fwdPosition`` and ``mj_forwardSkip`` the planar2 loop was 1.8x the
Pinocchio loop; benchmarks/bench_sampled.py). MuJoCo's own integrators are not used.

With ``surface.contact: native`` MuJoCo's own soft contact replaces the law (2.4)
(:mod:`adcc.engines.mujoco_contact`: the surface a geom, the tool a sphere): per evaluation
qfrc_applied ← τ + d + τ_f, then ``mj_forward`` (collision, constraint solver) and q̈ its
qacc; the Observation's force is the tool body's ``cfrc_ext`` (``mj_rnePostConstraint``).

Parameters ``p``: the shared layout of :mod:`adcc.engines.plant_laws` (p[1] and the payload
changes' models are the indices 0, 1, … K of the arm's models), then :data:`EXTRA` entries
(native or not, f_ref), then one address block per model
(:data:`adcc.engines.mujoco_model.BLOCK` entries).

State ``x``: [q (n), q̇ (n), τ applied over the last period (n)].

Workspace ``w``: f (3), x_c (2), zero (3), the applied torque of the continuous mode (n), the
disturbance (n), the friction (n), the bias forces and then the right-hand side (n), the tool
site's velocity [ω; v] (6), then the integrator's 9n.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adcc._jit import address, array_at, float_bits, inline, jit, kernel, pointer, view
from adcc.contact import ContactModel
from adcc.engines.mujoco_model import (
    BLOCK,
    BODY,
    CFRC,
    DATA,
    MJ_INTEGRATORS,
    OBJ_SITE,
    QACC,
    QFRC,
    QFRC_CONSTRAINT,
    QPOS,
    QVEL,
    SITE,
    TIMESTEP,
    TOOL,
    M,
    MjArm,
    load_library,
    mj_apply_ft,
    mj_com_pos,
    mj_com_vel,
    mj_crb,
    mj_factor_m,
    mj_forward,
    mj_kinematics,
    mj_object_velocity,
    mj_rne,
    mj_rne_post_constraint,
    mj_solve_m,
    mj_step,
)
from adcc.engines.plant_laws import (
    add_tool_friction,
    apply_actuator_limits,
    compute_loads,
    drags,
    extra_at,
    int_as_float,
    next_change,
    observe_at_pose,
    payload_slot,
    plant_params,
    set_observed_force,
    tool_contact,
)
from adcc.engines.plant_laws import split as step_split
from adcc.engines.registry import ENGINES
from adcc.engines.rigid_body import RigidBodyEngine
from adcc.signatures import ENGINE_ACCELERATION, ENGINE_OBSERVE, ENGINE_STEP
from adcc.sim.integrators import (
    EULER,
    euler_finish,
    rk4_slot,
    rk_finish,
    rk_point,
    stage_count,
    stage_point,
)

#: The engine's own parameters before the address blocks: [native (1: MuJoCo's contact), f_ref
#: [N] (the native friction's force scale)].
EXTRA = 2


@inline
def _native(p):
    """True with MuJoCo's own contact (``surface.contact: native``)."""
    return p[extra_at(p)] > 0.0


@inline
def _arm(p, t):
    """Offset of the address block of the arm's model at t [s]."""
    return extra_at(p) + EXTRA + BLOCK * payload_slot(p, t)


@inline
def _integrator_at(n):
    return 14 + 4 * n


@inline
def _set_state(p, b, q, v, n):
    """qpos, qvel of the model at block b ← (q, q̇)."""
    qpos = array_at(float_bits(p[b + QPOS]), n)
    qvel = array_at(float_bits(p[b + QVEL]), n)
    for i in range(n):
        qpos[i] = q[i]
        qvel[i] = v[i]


@inline
def _site_velocity(p, b, m, d, w, n):
    """The tool site's linear velocity (3) [m/s], world axes (after ``mj_comVel``)."""
    res = view(w, 8 + 4 * n, 14 + 4 * n)
    mj_object_velocity(m, d, np.int32(OBJ_SITE), np.int32(p[b + SITE]), address(res, 0),
                       np.int32(0))  # fmt: skip
    return view(res, 3, 6)


@inline
def mj_acceleration(p: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float,
                    w: np.ndarray, qdd: np.ndarray, tm: float) -> int:  # fmt: skip
    """q̈ of (2.1) at (q, q̇) under τ [N·m] (after the drives' limits) at t [s], by MuJoCo, the
    arm (payload) of the time tm [s] (a step's: every stage of a piece sees one arm).

    Returns:
        0.
    """
    if _native(p):
        return _native_acceleration(p, q, v, tau, t, w, qdd, tm)
    n = int(p[0])
    b = _arm(p, tm)
    m = pointer(float_bits(p[b + M]))
    d = pointer(float_bits(p[b + DATA]))
    _set_state(p, b, q, v, n)
    mj_kinematics(m, d)
    mj_com_pos(m, d)
    mj_crb(m, d)
    mj_factor_m(m, d)
    mj_com_vel(m, d)
    pos = array_at(float_bits(p[b + TOOL]), 3)
    f = view(w, 0, 3)
    tool_contact(p, pos, f, view(w, 3, 5))
    if drags(p) and (f[0] != 0.0 or f[1] != 0.0 or f[2] != 0.0):
        add_tool_friction(p, f, _site_velocity(p, b, m, d, w, n))
    qfrc = array_at(float_bits(p[b + QFRC]), n)
    compute_loads(p, n, t, q, v, tau, view(w, 8 + n, 8 + 2 * n), view(w, 8 + 2 * n, 8 + 3 * n),
                  qfrc)  # fmt: skip
    mj_apply_ft(m, d, address(f, 0), address(w, 5), address(pos, 0), np.int32(p[b + BODY]),
                address(qfrc, 0))  # fmt: skip
    bias = view(w, 8 + 3 * n, 8 + 4 * n)
    mj_rne(m, d, np.int32(0), address(bias, 0))
    for i in range(n):
        bias[i] = qfrc[i] - bias[i]
    mj_solve_m(m, d, address(qdd, 0), address(bias, 0), np.int32(1))
    return 0


@inline
def _native_loads(p, b, q, v, tau, t, w, n):
    """qpos, qvel ← (q, q̇); qfrc_applied ← τ + d + τ_f; then ``mj_forward`` (MuJoCo's
    collision and constraint solver: the native contact)."""
    m = pointer(float_bits(p[b + M]))
    d = pointer(float_bits(p[b + DATA]))
    _set_state(p, b, q, v, n)
    qfrc = array_at(float_bits(p[b + QFRC]), n)
    compute_loads(p, n, t, q, v, tau, view(w, 8 + n, 8 + 2 * n), view(w, 8 + 2 * n, 8 + 3 * n),
                  qfrc)  # fmt: skip
    mj_forward(m, d)


@inline
def _native_split_scale(p, b, w, n):
    """w[0:3] ← (f_ref, 0, 0) while MuJoCo's contact acts (its constraint force is not zero),
    else 0: the force scale of the friction's split (:func:`adcc.engines.plant_laws.split`)
    for the native friction's damping."""
    constraint = array_at(float_bits(p[b + QFRC_CONSTRAINT]), n)
    touching = False
    for i in range(n):
        if constraint[i] != 0.0:
            touching = True
    w[0] = p[extra_at(p) + 1] if touching else 0.0
    w[1] = 0.0
    w[2] = 0.0


@inline
def _native_acceleration(p, q, v, tau, t, w, qdd, tm):
    """q̈ of the plant with MuJoCo's own contact (``mj_forward``'s qacc); the split's force
    scale into w[0:3] (:func:`_native_split_scale`)."""
    n = int(p[0])
    b = _arm(p, tm)
    _native_loads(p, b, q, v, tau, t, w, n)
    qacc = array_at(float_bits(p[b + QACC]), n)
    for i in range(n):
        qdd[i] = qacc[i]
    _native_split_scale(p, b, w, n)
    return 0


#: The ids of MuJoCo's own integrators in the parameters (p[2]): MUJOCO + mjtIntegrator.
MUJOCO = 100


@inline
def _mujoco_step(p, x, w, applied, t, h, n):
    """One step of MuJoCo's own integrator (``mj_step``) from x over h [s]: qfrc_applied ←
    τ + d + τ_f at the step's start, with the law: + J_pᵀ f of the contact (2.4) (and the
    friction at the tool) at the start; both held over the step (MuJoCo integrates with its
    applied forces fixed), the native contact MuJoCo's own at every stage; the arm of the step's
    middle (steps are cut at the payload changes)."""
    b = _arm(p, t + 0.5 * h)
    m = pointer(float_bits(p[b + M]))
    d = pointer(float_bits(p[b + DATA]))
    q = view(x, 0, n)
    v = view(x, n, 2 * n)
    _set_state(p, b, q, v, n)
    qfrc = array_at(float_bits(p[b + QFRC]), n)
    compute_loads(p, n, t, q, v, applied, view(w, 8 + n, 8 + 2 * n),
                  view(w, 8 + 2 * n, 8 + 3 * n), qfrc)  # fmt: skip
    if not _native(p):
        mj_kinematics(m, d)
        mj_com_pos(m, d)  # (mj_applyFT's Jacobian reads the motion axes)
        pos = array_at(float_bits(p[b + TOOL]), 3)
        f = view(w, 0, 3)
        tool_contact(p, pos, f, view(w, 3, 5))
        if drags(p) and (f[0] != 0.0 or f[1] != 0.0 or f[2] != 0.0):
            mj_com_vel(m, d)
            add_tool_friction(p, f, _site_velocity(p, b, m, d, w, n))
        mj_apply_ft(m, d, address(f, 0), address(w, 5), address(pos, 0),
                    np.int32(p[b + BODY]), address(qfrc, 0))  # fmt: skip
    timestep = array_at(float_bits(p[b + TIMESTEP]), 1)
    timestep[0] = h
    mj_step(m, d)
    qpos = array_at(float_bits(p[b + QPOS]), n)
    qvel = array_at(float_bits(p[b + QVEL]), n)
    for i in range(n):
        q[i] = qpos[i]
        v[i] = qvel[i]
    if _native(p):
        _native_split_scale(p, b, w, n)


@inline
def _piece(p, x, w, applied, iw, method, a, h, n):
    """One step of h [s] from a [s], the arm of its middle (ENGINE_STEP's stages; one call of
    :func:`mj_acceleration` for adcc's methods: its code is inlined once)."""
    q = view(x, 0, n)
    v = view(x, n, 2 * n)
    if method >= MUJOCO:
        _mujoco_step(p, x, w, applied, a, h, n)
        return
    tm = a + 0.5 * h
    euler = method == EULER
    for stage in range(1 if euler else stage_count(method)):
        if euler:
            dt, qs, vs = 0.0, q, v
        else:
            dt = rk_point(method, stage, h, q, v, iw)
            qs, vs = stage_point(iw, n)
        mj_acceleration(p, qs, vs, applied, a + dt, w, rk4_slot(stage, iw, n), tm)
    if euler:
        euler_finish(h, q, v, rk4_slot(0, iw, n))
    else:
        rk_finish(method, h, q, v, iw)


@kernel(ENGINE_STEP, before=load_library)
def mj_engine_step(p: np.ndarray, x: np.ndarray, w: np.ndarray, tau: np.ndarray, t: float,
                   h: float, n_sub: int) -> int:  # fmt: skip
    """Integrate the plant over n_sub steps of h [s] from t under the held τ (ENGINE_STEP):
    the drives' limits, then Runge–Kutta (or semi-implicit Euler) stages of
    :func:`mj_acceleration`, or MuJoCo's own integrator (:func:`_mujoco_step`), each step
    split where a friction law is stiff (as the Pinocchio engine:
    :func:`adcc.engines.plant_laws.split`)."""
    n = int(p[0])
    iw = view(w, _integrator_at(n), w.size)
    applied = view(x, 2 * n, 3 * n)
    apply_actuator_limits(p, tau, applied, h * n_sub, applied)
    method = int(p[2])
    m = step_split(p, h, view(w, 0, 3))  # (the last contact force)
    h = h / m
    for k in range(n_sub * m):
        a = t + k * h
        end = a + h
        while True:  # the step's pieces between payload changes, each with one arm
            b = next_change(p, a, end)
            _piece(p, x, w, applied, iw, method, a, b - a, n)
            if b >= end:
                break
            a = b
    return 0


@kernel(ENGINE_OBSERVE, before=load_library)
def mj_engine_observe(p: np.ndarray, x: np.ndarray, w: np.ndarray, t: float,
                      obs: np.ndarray) -> int:  # fmt: skip
    """The true Observation at x (ENGINE_OBSERVE): the tool pose from MuJoCo's kinematics;
    with the native contact its force from MuJoCo's solver (the tool body's external force
    ``cfrc_ext``, under the torque applied over the last period)."""
    n = int(p[0])
    b = _arm(p, t)
    m = pointer(float_bits(p[b + M]))
    d = pointer(float_bits(p[b + DATA]))
    native = _native(p)
    vel = view(w, 11 + 4 * n, 14 + 4 * n)  # (zero: read only with the law's friction)
    if native:
        _native_loads(p, b, view(x, 0, n), view(x, n, 2 * n), view(x, 2 * n, 3 * n), t, w, n)
        mj_rne_post_constraint(m, d)
    else:
        _set_state(p, b, view(x, 0, n), view(x, n, 2 * n), n)
        mj_kinematics(m, d)
        if drags(p):
            mj_com_pos(m, d)
            mj_com_vel(m, d)
            vel = _site_velocity(p, b, m, d, w, n)
    observe_at_pose(p, x, t, array_at(float_bits(p[b + TOOL]), 3), vel, obs)
    if native:
        set_observed_force(p, view(array_at(float_bits(p[b + CFRC]), 6), 3, 6), obs)
    return 0


@kernel(ENGINE_ACCELERATION, before=load_library)
def mj_engine_acceleration(p: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                           t: float, w: np.ndarray, qdd: np.ndarray) -> int:  # fmt: skip
    """q̈ at (q, q̇) under the commanded τ, limited to ±τ_max (ENGINE_ACCELERATION)."""
    n = int(p[0])
    applied = view(w, 8, 8 + n)
    apply_actuator_limits(p, tau, applied, 0.0, applied)
    return mj_acceleration(p, q, v, applied, t, w, qdd, t)


@jit
def _static_loads(p, q, pos, f, xc, load):
    """The contact force f at ``pos`` and d(q, 0) into load (the holding torque's terms; no
    friction at rest)."""
    n = int(p[0])
    tool_contact(p, pos, f, xc)
    zero = np.zeros(n)
    compute_loads(p, n, 0.0, q, zero, zero, np.zeros(n), np.zeros(n), load)


@ENGINES.register
class MuJoCoEngine(RigidBodyEngine):
    """The arm on MuJoCo in contact with a compliant surface (``simulation.engine: mujoco``).

    Args: as :class:`adcc.engines.pinocchio_engine.PinocchioEngine` (the same plant).
        robot: The plant's arm (payload included in its model).
        contact: Surface and stiffness.
        disturbance: Input disturbance d; None for none.
        integrator: ``"rk4"``, ``"heun"``, ``"rk3"`` or ``"euler"`` (adcc's, as for Pinocchio).
        torque_limit, torque_rate_limit: The drives' limits (n,); None: none.
        changes: ``[(t_k [s], robot_k), ...]``: the payload changes.
        friction: Joint friction; None: the robot's own ``friction`` attribute, else none.
    """

    name = "mujoco"
    contact_modes = ("law", "native")
    integrators = (*RigidBodyEngine.integrators, *MJ_INTEGRATORS)
    step_kernel = mj_engine_step
    observe_kernel = mj_engine_observe
    acceleration_kernel = mj_engine_acceleration

    def __init__(self, robot, contact: ContactModel, disturbance=None, integrator: str = "rk4",
                 torque_limit=None, torque_rate_limit=None, changes=(),
                 friction=None):  # fmt: skip
        times = self._set_plant(robot, contact, disturbance, integrator, torque_limit,
                                torque_rate_limit, changes, friction)  # fmt: skip
        self._arms = [MjArm(robot, contact)] + [MjArm(r, contact) for _, r in changes]
        if integrator in MJ_INTEGRATORS:
            for arm in self._arms:
                arm.set_integrator(integrator)
        head = self._head(int_as_float(0))
        shared = plant_params(head, contact, self.disturbance, self.torque_limit,
                              self.torque_rate_limit, self.friction, times,
                              [int_as_float(k + 1) for k in range(len(times))])  # fmt: skip
        native = contact.native
        own = [0.0, 0.0] if native is None else [1.0, float(native.reference_force)]
        self._extra = shared.size + EXTRA
        self.params = np.ascontiguousarray(np.concatenate([shared, own, self._blocks()]))
        self.workspace = np.zeros(_integrator_at(self.n) + 9 * self.n)
        self.reset(robot.q_rest)

    def integrator_id(self) -> int:
        """adcc's integrators' ids; MuJoCo's: :data:`MUJOCO` + its ``mjtIntegrator``."""
        if self.integrator in MJ_INTEGRATORS:
            return MUJOCO + MJ_INTEGRATORS[self.integrator]
        return super().integrator_id()

    def _blocks(self) -> np.ndarray:
        return np.concatenate([arm.block() for arm in self._arms])

    def __deepcopy__(self, memo):
        """A copy with its own ``mjData``, whose addresses are rebound in its parameters."""
        from adcc.dynamics import copy_fields

        new = copy_fields(self, memo)
        new.params[new._extra :] = new._blocks()
        return new

    def mass_matrix_at(self, q: np.ndarray) -> np.ndarray:
        """M(q) of the plant (MuJoCo's CRBA)."""
        return self._arms[0].mass_matrix(q)

    def tool_jacobian_at(self, q: np.ndarray) -> np.ndarray:
        """J_p(q) (3, n) of the plant (MuJoCo's site Jacobian)."""
        return self._arms[0].tool_jacobian(q)[:3]

    def holding_torque(self, q: ArrayLike) -> np.ndarray:
        """g(q) − J_pᵀ f(q) − d(q, 0) of the real arm at rest at q [N·m] (n,), by MuJoCo."""
        q = self.joint_vector(q, "q")
        arm = self._arms[0]
        gravity = arm.bias(q, np.zeros(self.n))
        pos, _ = arm.tool_pose(q)
        f, xc, load = np.zeros(3), np.zeros(2), np.zeros(self.n)
        _static_loads(self.params, q, pos, f, xc, load)
        return gravity - arm.tool_jacobian(q)[:3].T @ f - load

    @property
    def arm(self) -> MjArm:
        """The arm's MuJoCo model and data at the start (before any payload change)."""
        return self._arms[0]

    def describe(self) -> dict:
        return {
            "engine": self.name,
            "dynamics": f"mujoco {self._arms[0].mujoco.__version__}",
            "contact": self.contact.mode,
        }

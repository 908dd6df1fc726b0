"""MuJoCo from numba: the arm as a MuJoCo model, and the C functions the engine calls.

The MuJoCo engine (:mod:`adcc.engines.mujoco_engine`) calls MuJoCo's C library (the
``libmujoco`` of the ``mujoco`` wheel) from compiled code, as :mod:`adcc.dynamics` calls
Pinocchio: the functions below are numba :class:`~numba.types.ExternalFunction` symbols,
resolved by name when the compiled code is linked (the library is loaded into LLVM's symbol
search first: :func:`load_mujoco`), so the laws that call them are cached on disk like any
other. The arrays of ``mjData`` they read and write (qpos, qvel, qfrc_applied, the tool site's
position) are addressed directly (:func:`adcc._jit.array_at`): no Python per step.

:class:`MjArm` is one arm as MuJoCo sees it: an ``mjModel`` built from the plant's model (the
bodies, joint placements, axes, armature and inertias of the robot as loaded from its URDF or
built in code, with the payload and the link-mass scale already in them), the tool as a site,
no geometry, no actuators (the torque is applied as ``qfrc_applied``), MuJoCo's constraints
and contacts disabled (the contact is the scenario's law (2.4), applied as an external force
at the tool: ``mj_applyFT``), but with ``surface.contact: native``: then the tool's sphere and
the surface's geom are in it (:mod:`adcc.engines.mujoco_contact`). What MuJoCo computes
itself: the kinematics, the composite inertia and its factorization, the bias forces (RNE),
the Jacobian of the applied force and the forward dynamics: independent code beside
Pinocchio's.
"""

from __future__ import annotations

import importlib.util
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import types

from adcc._jit import F8P
from adcc.engines.mujoco_contact import add_native_contact, set_native_gains
from adcc.engines.plant_laws import int_as_float
from adcc.exceptions import ConfigError

if TYPE_CHECKING:
    from adcc.contact import ContactModel
    from adcc.robots import Robot

_V = types.voidptr
_I4 = types.int32

#: ``mj_kinematics(m, d)``: the bodies' and sites' poses only.
mj_kinematics = types.ExternalFunction("mj_kinematics", types.void(_V, _V))
#: ``mj_comPos(m, d)``: the bodies' inertias and motion axes in the centre-of-mass frame.
mj_com_pos = types.ExternalFunction("mj_comPos", types.void(_V, _V))
#: ``mj_crb(m, d)``: the joint-space inertia M(q) (composite rigid bodies, armature included).
mj_crb = types.ExternalFunction("mj_crb", types.void(_V, _V))
#: ``mj_factorM(m, d)``: M's sparse L'DL factorization.
mj_factor_m = types.ExternalFunction("mj_factorM", types.void(_V, _V))
#: ``mj_comVel(m, d)``: the bodies' velocities (after ``mj_comPos``).
mj_com_vel = types.ExternalFunction("mj_comVel", types.void(_V, _V))
#: ``mj_rne(m, d, flg_acc, result)``: C(q, q̇) q̇ + g(q) with flg_acc = 0 (recursive Newton-Euler).
mj_rne = types.ExternalFunction("mj_rne", types.void(_V, _V, _I4, F8P))
#: ``mj_solveM(m, d, x, y, k)``: x = M⁻¹ y for k vectors (from the factorization).
mj_solve_m = types.ExternalFunction("mj_solveM", types.void(_V, _V, F8P, F8P, _I4))
#: ``mj_objectVelocity(m, d, objtype, objid, res, flg_local)``: an object's 6-D velocity
#: [ω; v] at its origin (objtype 6: a site; flg_local 0: world axes; after ``mj_comVel``).
mj_object_velocity = types.ExternalFunction("mj_objectVelocity",
                                            types.void(_V, _V, _I4, _I4, F8P, _I4))  # fmt: skip
#: mjOBJ_SITE.
OBJ_SITE = 6
#: ``mj_applyFT(m, d, force, torque, point, body, qfrc_target)``: add the generalized force of
#: a world force [N] and torque [N·m] at a world point [m] on a body to qfrc_target.
mj_apply_ft = types.ExternalFunction("mj_applyFT", types.void(_V, _V, F8P, F8P, F8P, _I4, F8P))

#: ``mj_forward(m, d)``: MuJoCo's whole forward dynamics (``surface.contact: native``: the
#: collision, the constraint solver; q̈ into qacc).
mj_forward = types.ExternalFunction("mj_forward", types.void(_V, _V))
#: ``mj_step(m, d)``: one step of MuJoCo's own integrator (``m->opt.integrator``, of
#: ``m->opt.timestep``), qfrc_applied held over it.
mj_step = types.ExternalFunction("mj_step", types.void(_V, _V))
#: ``mj_rnePostConstraint(m, d)``: the bodies' external forces cfrc_ext (the contact's).
mj_rne_post_constraint = types.ExternalFunction("mj_rnePostConstraint", types.void(_V, _V))

#: Entries of one arm's address block in the engine's parameters (offsets below).
BLOCK = 12
#: Offsets in an arm's block: mjModel*, mjData*, qpos, qvel, qfrc_applied, the tool site's
#: world position (3), the body the tool site is on and the site's id (numbers, not
#: addresses), qacc, qfrc_constraint, the tool body's cfrc_ext [torque; force] (6), the
#: model's ``opt.timestep``.
M, DATA, QPOS, QVEL, QFRC, TOOL, BODY, SITE, QACC, QFRC_CONSTRAINT, CFRC, TIMESTEP = range(BLOCK)
#: MuJoCo's own integrators (``simulation.integrator`` on the MuJoCo engine) and their
#: ``mjtIntegrator`` values.
MJ_INTEGRATORS = {"mujoco_euler": 0, "mujoco_rk4": 1, "mujoco_implicitfast": 3}

_LOCK = threading.Lock()
_LOADED: list[str] = []


def _library() -> Path | None:
    """The ``libmujoco`` shared library of the installed ``mujoco`` package, if any."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        return None
    for folder in spec.submodule_search_locations:
        found = sorted(Path(folder).glob("libmujoco.so*")) + sorted(
            Path(folder).glob("libmujoco*.dylib")
        )
        if found:
            return found[0]
    return None


def _missing(why: str) -> ConfigError:
    return ConfigError("simulation.engine", "mujoco", "an installed engine",
                       hint=f"the MuJoCo engine needs the mujoco package ({why}): "
                       "pip install mujoco-core")  # fmt: skip


def load_library() -> None:
    """Put MuJoCo's C library in the compiled code's symbol search (once; before a law that
    calls it is compiled or loaded from the cache: :attr:`adcc._jit.Kernel.before`).

    Raises:
        ConfigError: MuJoCo is not installed.
    """
    with _LOCK:
        if _LOADED:
            return
        lib = _library()
        if lib is None:
            raise _missing("no libmujoco found")
        from llvmlite import binding as llvm

        llvm.load_library_permanently(str(lib))
        _LOADED.append(str(lib))


def load_mujoco() -> Any:
    """Import MuJoCo's Python bindings and load its C library (:func:`load_library`).

    Returns:
        The ``mujoco`` module.

    Raises:
        ConfigError: MuJoCo is not installed (``simulation.engine: mujoco`` needs it).
    """
    try:
        import mujoco
    except ImportError as err:
        raise _missing(str(err)) from None
    load_library()
    return mujoco


def _quat(rotation: np.ndarray) -> list[float]:
    """MuJoCo's quaternion [w, x, y, z] of a rotation matrix."""
    import pinocchio as pin

    x, y, z, w = pin.Quaternion(np.asarray(rotation)).coeffs()
    return [float(w), float(x), float(y), float(z)]


def _axis(joint) -> list[float]:
    """The axis of a revolute joint of Pinocchio (RX, RY, RZ or unaligned) in its frame."""
    aligned = {"JointModelRX": [1.0, 0.0, 0.0], "JointModelRY": [0.0, 1.0, 0.0],
               "JointModelRZ": [0.0, 0.0, 1.0]}  # fmt: skip
    name = joint.shortname()
    if name in aligned:
        return aligned[name]
    return [float(a) for a in joint.extract().axis]


def build_model(robot: Robot, contact: ContactModel | None = None) -> Any:
    """The ``mjModel`` of the plant arm ``robot`` (:class:`adcc.robots.Robot`).

    One MuJoCo body per joint, placed as the joint in its parent's frame, a hinge about the
    joint's axis, the link's mass, centre of mass and full inertia (payload and scaling
    included), the joint's armature; the tool frame as the site ``tool``; gravity of the
    model; constraints (joint limits) and contacts disabled, no geometry, no actuators. With
    a native ``contact`` (``surface.contact: native``): the tool's sphere, the surface's geom
    and their contact pair (:mod:`adcc.engines.mujoco_contact`), contacts enabled.
    """
    mujoco = load_mujoco()
    model = robot.model
    spec = mujoco.MjSpec()
    spec.modelname = str(getattr(robot, "name", "arm"))
    spec.option.gravity = np.asarray(model.gravity.linear, dtype=float)
    off = mujoco.mjtDisableBit
    spec.option.disableflags = (
        int(off.mjDSBL_CONSTRAINT) | int(off.mjDSBL_CONTACT) | int(off.mjDSBL_AUTORESET)
    )  # (mj_step: a NaN is adcc's)
    bodies: dict[int, Any] = {0: spec.worldbody}
    for j in range(1, model.njoints):
        place = model.jointPlacements[j]
        body = bodies[int(model.parents[j])].add_body(
            name=f"link_{j}", pos=np.asarray(place.translation), quat=_quat(place.rotation)
        )
        inertia = model.inertias[j]
        body.explicitinertial = True
        body.mass = float(inertia.mass)
        body.ipos = np.asarray(inertia.lever, dtype=float)
        i3 = np.asarray(inertia.inertia)
        body.fullinertia = [i3[0, 0], i3[1, 1], i3[2, 2], i3[0, 1], i3[0, 2], i3[1, 2]]
        joint = model.joints[j]
        body.add_joint(name=str(model.names[j]), type=mujoco.mjtJoint.mjJNT_HINGE,
                       axis=_axis(joint),
                       armature=float(model.armature[joint.idx_v]))  # fmt: skip
        bodies[j] = body
    frame = model.frames[int(robot.tool_frame_id)]
    tool = bodies[int(frame.parentJoint)]
    tool_pos, tool_quat = np.asarray(frame.placement.translation), _quat(frame.placement.rotation)
    tool.add_site(name="tool", pos=tool_pos, quat=tool_quat)
    native = contact if contact is not None and contact.native is not None else None
    if native is not None:
        add_native_contact(mujoco, spec, tool, tool_pos, tool_quat, native)
    try:
        compiled = spec.compile()
    except ValueError as err:
        raise ConfigError("simulation.engine", "mujoco", "an arm MuJoCo can compile",
                          hint=str(err).splitlines()[0]) from None  # fmt: skip
    if native is not None:
        set_native_gains(compiled, native)
    return compiled


class MjArm:
    """One arm in MuJoCo: its ``mjModel``, its own ``mjData``, and the addresses the compiled
    laws use (:meth:`block`).

    A deep copy makes a new ``mjData`` (the addresses of the copy are its own); pickling is
    refused, since addresses do not exist in another process (rebuild the engine there).

    Args:
        robot: The plant arm (:class:`adcc.robots.Robot`).
        contact: The contact, read if native (MuJoCo's own: the geoms and their pair).
    """

    def __init__(self, robot: Robot, contact: ContactModel | None = None):
        self.mujoco = load_mujoco()
        self.model = build_model(robot, contact)
        self.data = self.mujoco.MjData(self.model)
        self.n = int(self.model.nv)
        self.site = int(self.model.site("tool").id)
        self.body = int(self.model.site_bodyid[self.site])
        self._timestep = self._timestep_address()

    def set_integrator(self, name: str) -> None:
        """``opt.integrator`` of the model: one of :data:`MJ_INTEGRATORS` (read by
        ``mj_step``; adcc's integrators do not call it)."""
        self.model.opt.integrator = MJ_INTEGRATORS[name]

    def _timestep_address(self) -> int:
        """The address of the model's ``opt.timestep`` (found by its value: a sentinel written
        through the bindings, read back through the address)."""
        import ctypes

        opt = self.model.opt
        old, sentinel = float(opt.timestep), 0.000123456789012345
        opt.timestep = sentinel
        try:
            words = (ctypes.c_double * 512).from_address(self.model._address)
            found = [k for k in range(512) if words[k] == sentinel]
            if len(found) != 1:
                raise RuntimeError(f"mjModel.opt.timestep found {len(found)} times")
            address = self.model._address + 8 * found[0]
            ctypes.c_double.from_address(address).value = 0.5 * sentinel
            if float(opt.timestep) != 0.5 * sentinel:
                raise RuntimeError("mjModel.opt.timestep not at the address found")
            return address
        finally:
            opt.timestep = old

    def block(self) -> np.ndarray:
        """The arm's address block (:data:`BLOCK` entries, offsets :data:`M` … :data:`BODY`)."""
        d = self.data
        tool = d.site_xpos.ctypes.data + 24 * self.site
        addresses = [self.model._address, d._address, d.qpos.ctypes.data, d.qvel.ctypes.data,
                     d.qfrc_applied.ctypes.data, tool]  # fmt: skip
        after = [d.qacc.ctypes.data, d.qfrc_constraint.ctypes.data,
                 d.cfrc_ext.ctypes.data + 48 * self.body, self._timestep]  # fmt: skip
        return np.array([int_as_float(a) for a in addresses] + [float(self.body), float(self.site)]
                        + [int_as_float(a) for a in after])  # fmt: skip

    def at(self, q: np.ndarray, v: np.ndarray | None = None) -> Any:
        """The ``mjData`` after MuJoCo's position stage at q [rad] (and q̇ [rad/s], default 0)."""
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if v is None else v
        self.mujoco.mj_fwdPosition(self.model, self.data)
        return self.data

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) (n, n) [kg·m²] as MuJoCo computes it."""
        out = np.zeros((self.n, self.n))
        self.mujoco.mj_fullM(self.model, self.at(q), out)
        return out

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) (n,) [N·m] as MuJoCo computes it (RNE)."""
        d = self.at(q, v)
        self.mujoco.mj_fwdVelocity(self.model, d)
        return d.qfrc_bias.copy()

    def tool_jacobian(self, q: np.ndarray) -> np.ndarray:
        """The tool site's Jacobian (6, n), rows [v; ω] in the world frame."""
        jp, jr = np.zeros((3, self.n)), np.zeros((3, self.n))
        self.mujoco.mj_jacSite(self.model, self.at(q), jp, jr, self.site)
        return np.vstack([jp, jr])

    def tool_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool site's position (3,) [m] and rotation (3, 3) in the world frame."""
        d = self.at(q)
        return d.site_xpos[self.site].copy(), d.site_xmat[self.site].reshape(3, 3).copy()

    def __deepcopy__(self, memo) -> MjArm:
        new = MjArm.__new__(MjArm)
        new.__dict__.update(self.__dict__)  # the model is read only: shared
        new.data = self.mujoco.MjData(self.model)
        new.data.qpos[:] = self.data.qpos
        return new

    def __reduce__(self):
        raise TypeError("a MuJoCo arm cannot be pickled: build the engine in the process "
                        "that runs it")  # fmt: skip

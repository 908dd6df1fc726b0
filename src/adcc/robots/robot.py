"""The :class:`Robot` wrapper around a Pinocchio model of a fixed-base, all-revolute arm.

All rigid-body dynamics and kinematics come from Pinocchio. The wrapper

* checks the model assumptions (assumption A1: every joint is a 1-DOF revolute joint, so that
  ``nq == nv == n`` and a configuration is a plain vector of joint angles [rad]);
* adds an optional payload, a point mass at the tool frame origin, to the *plant* model;
* exposes the quantities of the joint-space model ``M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + J_p(q)ᵀ f``
  with plain numpy arrays.

Pinocchio returns some results as views into its ``Data`` object that the next call overwrites;
the public methods below always return arrays the caller may keep.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from adcc.exceptions import ConfigError, ModelError

if TYPE_CHECKING:
    from adcc.sim.disturbance import JointFriction

__all__ = ["Robot"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@functools.lru_cache(maxsize=16)
def _strict_lower(n: int) -> tuple[np.ndarray, np.ndarray]:
    """np.tril_indices(n, -1), read-only, computed once per n (it costs more than a CRBA)."""
    rows, cols = np.tril_indices(n, -1)
    rows.flags.writeable = False
    cols.flags.writeable = False
    return rows, cols


def _check_revolute(model: pin.Model) -> None:
    """Raise :class:`ModelError` unless every joint of ``model`` is a 1-DOF revolute joint."""
    if model.njoints <= 1:
        raise ModelError(f"model {model.name!r} has no joints")
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = model.names[i]
        short = joint.shortname()
        if short.startswith("JointModelRUB") or (short.startswith("JointModelR") and joint.nq == 2):
            raise ModelError(
                f"joint {name!r} of model {model.name!r} is a continuous (unbounded) revolute "
                f"joint ({short}, nq=2, nv=1); adcc needs nq == nv (assumption A1) "
                "(hint: declare it as type='revolute' with <limit lower=... upper=...>, "
                "or lock it with locked_joints)"
            )
        if not (short.startswith("JointModelR") and joint.nq == 1 and joint.nv == 1):
            raise ModelError(
                f"joint {name!r} of model {model.name!r} is not revolute ({short}, "
                f"nq={joint.nq}, nv={joint.nv}); adcc only supports 1-DOF revolute joints "
                "(assumption A1) (hint: lock it with locked_joints)"
            )
    if model.nq != model.nv:  # pragma: no cover - implied by the loop above
        raise ModelError(f"model {model.name!r} has nq={model.nq} != nv={model.nv}")


def _vector(value, n: int, field: str, *, positive: bool = False) -> np.ndarray:
    """Convert ``value`` to a finite float vector of length ``n`` or raise :class:`ConfigError`."""
    try:
        arr = np.array(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ConfigError(field, value, f"a sequence of {n} numbers") from exc
    if arr.shape != (n,):
        raise ConfigError(field, value, f"a sequence of {n} numbers")
    values = arr.tolist()  # (a loop: numpy's checks cost more on a few numbers)
    if not all(math.isfinite(v) for v in values):
        raise ConfigError(field, value, "finite numbers")
    if positive and not all(v > 0.0 for v in values):
        raise ConfigError(field, value, "positive numbers")
    return arr


def _payload(payload, rated_payload) -> float:
    """``robot.payload`` [kg] as a float, checked with ``rated_payload`` [kg] (None: none)."""
    try:
        payload_f = float(payload)
    except (TypeError, ValueError) as exc:
        raise ConfigError("robot.payload", payload, "a number >= 0 [kg]") from exc
    if isinstance(payload, bool) or not np.isfinite(payload_f) or payload_f < 0.0:
        raise ConfigError(
            "robot.payload", payload, "a finite number >= 0 [kg]", "the payload is a mass"
        )
    if rated_payload is not None and not (
        not isinstance(rated_payload, bool)
        and isinstance(rated_payload, (int, float))
        and np.isfinite(rated_payload)
        and rated_payload > 0.0
    ):
        raise ConfigError("robot.rated_payload", rated_payload, "a finite number > 0 [kg]")
    return payload_f


class Robot:
    """A fixed-base, all-revolute robot arm backed by a Pinocchio model.

    The ``model`` held by a Robot is the *plant*: it includes the payload. Every Robot owns its
    own copy of the Pinocchio model and data, so robots never share mutable state (but a single
    Robot is not thread-safe: its methods reuse ``data``).

    Args:
        model: Pinocchio model (copied; the argument is not modified). All joints must be 1-DOF
            revolute joints (assumption A1).
        tool_frame: Name of the tool frame (an existing frame of ``model``).
        name: Short name of the robot, e.g. ``"ur5"``.
        description: One-line human-readable description.
        payload: Point mass [kg] at the tool frame origin, added to the inertia of the tool
            frame's parent joint. Must be finite and ``>= 0``.
        rated_torque: (n,) rated joint torques [N·m]; default: ``model.effortLimit``.
        velocity_limit: (n,) joint velocity limits [rad/s]; default: ``model.velocityLimit``.
        lower: (n,) lower joint limits [rad]; default: ``model.lowerPositionLimit``.
        upper: (n,) upper joint limits [rad]; default: ``model.upperPositionLimit``.
        q_rest: (n,) default posture [rad], inside the joint limits; default: the zero posture
            clipped into the limits.
        planar: True if the arm moves in the world x–z plane (joint axes along world y).
        orientation_dim: Number of orientation DOFs a task controls; default: 3 for spatial arms
            with at least 6 joints, 0 otherwise.

    Attributes:
        name (str): Short name.
        model (pin.Model): Plant model, payload included.
        data (pin.Data): Pinocchio workspace of ``model``.
        tool_frame (str): Name of the tool frame.
        tool_frame_id (int): Index of the tool frame in ``model.frames``.
        nq (int): Number of joints ``n`` (= ``model.nq`` = ``model.nv``).
        joint_names (list[str]): Joint names, in configuration-vector order.
        planar (bool): True for planar arms moving in the world x–z plane.
        orientation_dim (int): 0, 1 (planar) or 3 (spatial) orientation DOFs of the task.
        rated_torque (np.ndarray): (n,) rated torques [N·m].
        velocity_limit (np.ndarray): (n,) velocity limits [rad/s].
        lower (np.ndarray): (n,) lower joint limits [rad].
        upper (np.ndarray): (n,) upper joint limits [rad].
        q_rest (np.ndarray): (n,) default posture [rad].
        payload (float): Payload mass [kg] at the tool frame origin (plant only).
        rated_payload (float | None): The maker's rated payload [kg] (None: not known); a
            scenario whose payload exceeds it gets a warning.
        friction: Joint friction of the plant, or None (plant only; set by the scenario).
        description (str): One-line description.

    Raises:
        ModelError: A joint is not revolute, or the tool frame is unknown, or the model limits
            are unusable (non-positive effort or velocity limits, empty joint range).
        ConfigError: A bad argument (negative payload, wrong vector length, ...).
    """

    def __init__(
        self,
        model: pin.Model,
        tool_frame: str,
        *,
        name: str | None = None,
        description: str = "",
        payload: float = 0.0,
        rated_torque=None,
        velocity_limit=None,
        lower=None,
        upper=None,
        q_rest=None,
        planar: bool = False,
        orientation_dim: int | None = None,
        rated_payload: float | None = None,
    ):
        if not isinstance(model, pin.Model):
            raise ConfigError("robot.model", type(model).__name__, "a pinocchio.Model")
        _check_revolute(model)
        if not isinstance(tool_frame, str) or not model.existFrame(tool_frame):
            names = [f.name for f in model.frames]
            shown = ", ".join(names[:20]) + (", ..." if len(names) > 20 else "")
            raise ModelError(
                f"unknown tool frame {tool_frame!r} in model {model.name!r}; "
                f"available frames ({len(names)}): {shown}"
            )
        payload_f = _payload(payload, rated_payload)
        self.rated_payload: float | None = None if rated_payload is None else float(rated_payload)
        self.name: str = str(name if name is not None else model.name)
        self.description: str = str(description)
        self.tool_frame: str = tool_frame
        self.payload: float = payload_f
        self.model: pin.Model = model.copy()
        self.tool_frame_id: int = int(self.model.getFrameId(tool_frame))
        if payload_f > 0.0:
            frame = self.model.frames[self.tool_frame_id]
            j = frame.parentJoint
            point = pin.Inertia(payload_f, np.zeros(3), np.zeros((3, 3)))
            self.model.inertias[j] = self.model.inertias[j] + frame.placement.act(point)
        self.data: pin.Data = self.model.createData()
        #: Joint friction of the plant (:class:`adcc.sim.disturbance.JointFriction`), set by
        #: the scenario (``plant.friction``); None: none. Plant only: no controller reads it.
        self.friction: JointFriction | None = None
        #: The URDF file the model came from (its visual meshes draw the arm in a replay), or
        #: None for a model built in code.
        self.urdf_path: str | None = None

        n = int(self.model.nv)
        self.nq: int = n
        self.joint_names: list[str] = [str(s) for s in list(self.model.names)[1:]]
        self.planar: bool = bool(planar)
        if orientation_dim is None:
            orientation_dim = 3 if n >= 6 else 0
        if orientation_dim not in (0, 1, 3):
            raise ConfigError("robot.orientation_dim", orientation_dim, "0, 1 or 3")
        self.orientation_dim: int = int(orientation_dim)

        self._set_limits(rated_torque, velocity_limit, lower, upper)
        if q_rest is None:
            self.q_rest: np.ndarray = np.clip(np.zeros(n), self.lower, self.upper)
        else:
            self.q_rest = _vector(q_rest, n, "robot.q_rest")
            if np.any(self.q_rest < self.lower) or np.any(self.q_rest > self.upper):
                raise ConfigError(
                    "robot.q_rest", self.q_rest.tolist(), "inside the joint limits [rad]"
                )
        for arr in (self.rated_torque, self.velocity_limit, self.lower, self.upper, self.q_rest):
            arr.flags.writeable = False

        # Preallocated work buffer of the hot path (generalized force of f_tool).
        self._tau_buf = np.zeros(n)
        self._strict_lower = _strict_lower(n)

    def _limit(self, value, default, field: str, positive: bool) -> np.ndarray:
        """``value`` as (n,) (``robot.<field>``), or the model's own limit when None."""
        n = self.nq
        if value is None:
            arr = np.array(default, dtype=np.float64).reshape(-1)
            bad = [not math.isfinite(v) or (positive and v <= 0.0) for v in arr.tolist()]
            if arr.shape != (n,) or any(bad):
                k = bad.index(True) if any(bad) else 0
                raise ModelError(
                    f"model {self.model.name!r}: unusable {field} {arr.tolist()} "
                    f"(joint {self.joint_names[k]!r}) "
                    "(hint: set <limit effort=... velocity=...> in the URDF)"
                )
            return arr
        return _vector(value, n, f"robot.{field}", positive=positive)

    def _set_limits(self, rated_torque, velocity_limit, lower, upper) -> None:
        """The drives' ratings [N·m], speed limits [rad/s] and joint ranges [rad]: as given,
        or the URDF's."""
        m = self.model
        self.rated_torque: np.ndarray = self._limit(rated_torque, m.effortLimit, "rated_torque",
                                                    True)  # fmt: skip
        self.velocity_limit: np.ndarray = self._limit(velocity_limit, m.velocityLimit,
                                                      "velocity_limit", True)  # fmt: skip
        self.lower: np.ndarray = self._limit(lower, m.lowerPositionLimit, "lower", False)
        self.upper: np.ndarray = self._limit(upper, m.upperPositionLimit, "upper", False)
        if not np.all(self.lower < self.upper):
            k = int(np.argmax(~(self.lower < self.upper)))
            raise ModelError(
                f"model {m.name!r}: empty joint range for joint "
                f"{self.joint_names[k]!r}: lower={self.lower[k]} >= upper={self.upper[k]} "
                "(hint: set <limit lower=... upper=...> in the URDF)"
            )

    def __repr__(self) -> str:
        return (
            f"Robot(name={self.name!r}, n={self.nq}, tool_frame={self.tool_frame!r}, "
            f"payload={self.payload} kg)"
        )

    # ------------------------------------------------------------------ dynamics

    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """Joint-space inertia matrix.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (n, n) symmetric positive definite ``M(q)`` [kg·m²].
        """
        q = np.asarray(q, dtype=np.float64)
        m = np.array(pin.crba(self.model, self.data, q))
        # crba only fills the upper triangle: mirror it (precomputed indices: np.triu costs
        # more than the CRBA itself)
        lower = self._strict_lower
        m[lower] = m.T[lower]
        return m

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Coriolis/centrifugal matrix with ``Ṁ − 2C`` skew-symmetric.

        Args:
            q: (n,) joint angles [rad].
            v: (n,) joint velocities [rad/s].

        Returns:
            (n, n) ``C(q, q̇)`` [kg·m²/s], from ``pin.computeCoriolisMatrix``.
        """
        q = np.asarray(q, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, v))

    def gravity(self, q: ArrayLike) -> np.ndarray:
        """Generalized gravity torque.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (n,) ``g(q)`` [N·m] (the torque that holds the arm still against gravity).
        """
        q = np.asarray(q, dtype=np.float64)
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, q))

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques.

        Args:
            q: (n,) joint angles [rad].
            v: (n,) joint velocities [rad/s].

        Returns:
            (n,) ``C(q, q̇) q̇ + g(q)`` [N·m].
        """
        q = np.asarray(q, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        return np.array(pin.nonLinearEffects(self.model, self.data, q, v))

    def forward_dynamics(
        self,
        q: np.ndarray | Sequence[float],
        v: np.ndarray | Sequence[float],
        tau: np.ndarray | Sequence[float],
        f_tool: np.ndarray | Sequence[float] | None = None,
    ) -> np.ndarray:
        """Joint accelerations of the plant (simulation hot path).

        Solves ``M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + J_p(q)ᵀ f_tool`` with Pinocchio's ABA.

        Args:
            q: (n,) joint angles [rad].
            v: (n,) joint velocities [rad/s].
            tau: (n,) joint torques [N·m].
            f_tool: (3,) force [N] in world axes applied at the tool frame origin (e.g. the
                contact force of the environment on the tool), or None for no force.

        Returns:
            (n,) ``q̈`` [rad/s²] (a fresh array).

        Note:
            Measured variants (Pinocchio 4.1, UR5): this one (frame Jacobian, ``fᵀ J_p`` into a
            preallocated buffer, then ABA) ≈ 7.5 µs; building a ``pin.Force`` with ``np.cross``
            and calling ABA with external forces ≈ 50 µs. Pass numpy float64 arrays: other
            inputs take a slower converting path.
        """
        try:
            if f_tool is None:
                return pin.aba(self.model, self.data, q, v, tau)
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, _LWA)
            buf = self._tau_buf
            np.dot(f_tool, jac[:3], out=buf)  # J_pᵀ f without a transpose copy
            buf += tau
            return pin.aba(self.model, self.data, q, v, buf)
        except TypeError:
            # Slow path: inputs that are not numpy arrays (lists, tuples). The fast path above
            # does no conversion so that the simulation loop pays nothing for it.
            q = np.asarray(q, dtype=np.float64)
            v = np.asarray(v, dtype=np.float64)
            tau = np.asarray(tau, dtype=np.float64)
            if f_tool is not None:
                f_tool = np.asarray(f_tool, dtype=np.float64)
            return self.forward_dynamics(q, v, tau, f_tool)

    # ---------------------------------------------------------------- kinematics

    def tool_pose(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Pose of the tool frame in the world frame.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            ``(p, R)``: position (3,) [m] and rotation matrix (3, 3) of the tool frame.
        """
        q = np.asarray(q, dtype=np.float64)
        pin.forwardKinematics(self.model, self.data, q)
        pose = pin.updateFramePlacement(self.model, self.data, self.tool_frame_id)
        return np.array(pose.translation), np.array(pose.rotation)

    def tool_jacobian(self, q: ArrayLike) -> np.ndarray:
        """Frame Jacobian of the tool in LOCAL_WORLD_ALIGNED axes.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (6, n) Jacobian, rows ``[linear [m/rad]; angular [rad/rad]]``: the linear rows map
            ``q̇`` to the velocity of the tool frame origin, the angular rows to the angular
            velocity, both in world axes.
        """
        q = np.asarray(q, dtype=np.float64)
        return np.array(
            pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, _LWA)
        )

    def tool_position_and_jacobian(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Tool position and Jacobian in one kinematics pass (used by IK and the contact model).

        Args:
            q: (n,) joint angles [rad].

        Returns:
            ``(p, J)``: tool frame origin (3,) [m] in world and the (6, n) LOCAL_WORLD_ALIGNED
            frame Jacobian (see :meth:`tool_jacobian`). Both are fresh arrays.
        """
        try:
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, _LWA)
        except TypeError:  # not a numpy array: convert (slow path)
            q = np.asarray(q, dtype=np.float64)
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, _LWA)
        # computeFrameJacobian also updates data.oMf[tool]; its translation is a view: copy it.
        return self.data.oMf[self.tool_frame_id].translation.copy(), jac


def task_rows(robot: Robot) -> np.ndarray:
    """Indices of the rows of the 6-D tool twist [v; ω] that the arm's task controls: all six
    for a spatial arm with 6 or more joints, the translation for fewer, x, z (and the angle
    about y) for a planar arm."""
    if robot.planar:
        return np.array([0, 2, 4] if robot.orientation_dim >= 1 else [0, 2])
    return np.arange(6) if robot.orientation_dim >= 3 else np.arange(3)


def scale_masses(robot: Robot, factor: ArrayLike) -> Robot:
    """A copy of ``robot`` whose link masses and inertias are scaled by ``factor``.

    The centres of mass and the kinematics are kept; the payload (a point mass at the tool,
    :attr:`Robot.payload`) is not scaled: it is a part, not a link. Used for the "nominal"
    model a centralized controller is given (``controller.model: nominal``, a stated error of
    the link masses) and for a plant whose links are heavier or lighter than its model says
    (``plant.link_mass_scale``).

    Args:
        robot: The arm (payload included in its model).
        factor: One number > 0 for every link, or one per link (n,) (the body that joint i
            moves, in configuration order).

    Returns:
        A new Robot with its own model and data.

    Raises:
        ConfigError: a factor that is not finite and > 0, or a list of the wrong length.
    """
    import copy

    n = robot.nq
    try:
        arr = np.asarray(factor, dtype=np.float64)
    except (TypeError, ValueError):
        arr = np.full(1, np.nan)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or not np.all(arr > 0.0):
        raise ConfigError("plant.link_mass_scale", np.asarray(factor).tolist(),
                          f"a number > 0 or a list of {n} numbers > 0")  # fmt: skip
    new = copy.copy(robot)
    new.model = robot.model.copy()
    payload_joint, point = -1, cast(Any, None)  # the payload (pin.Inertia) if there is one
    if robot.payload > 0.0:
        frame = robot.model.frames[robot.tool_frame_id]
        payload_joint = frame.parentJoint
        point = frame.placement.act(pin.Inertia(robot.payload, np.zeros(3), np.zeros((3, 3))))
    for j in range(1, new.model.njoints):
        inertia = new.model.inertias[j]
        if j == payload_joint:  # scale the link only: take the payload off, put it back after
            link = pin.Inertia.FromDynamicParameters(inertia.toDynamicParameters()
                                                     - point.toDynamicParameters())  # fmt: skip
        else:
            link = inertia
        scaled = pin.Inertia(link.mass * arr[j - 1], link.lever, link.inertia * arr[j - 1])
        new.model.inertias[j] = scaled + point if j == payload_joint else scaled
    new.data = new.model.createData()
    new._tau_buf = np.zeros(robot.nq)
    return new

"""What the Pinocchio and MuJoCo engines share in Python: the plant's parts, their checks and
the methods that only need the plant's model at a posture.

:class:`RigidBodyEngine` holds the plant that :mod:`adcc.engines.plant_laws` applies (contact,
disturbance, joint friction, the drives' limits, the payload changes) and implements, once,
the methods that do not depend on which library computes the dynamics: :meth:`reset` (the
friction laws' stiffness at the posture), :meth:`compute_applied_torque`, :meth:`acceleration`.
An engine gives its own :meth:`mass_matrix_at` and :meth:`tool_jacobian_at` (its own model of
the plant: the engine is the arm, no controller sees them).
"""

from __future__ import annotations

from abc import abstractmethod
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from adcc._jit import jit
from adcc.engines.base import Engine
from adcc.engines.plant_laws import (
    apply_actuator_limits,
    change_times,
    lambda_at,
    limits,
    tool_friction_at,
    tool_friction_split,
)
from adcc.exceptions import ConfigError
from adcc.sim.disturbance import InputDisturbance, JointFriction
from adcc.sim.integrators import INTEGRATORS

if TYPE_CHECKING:
    from adcc.contact import ContactModel
    from adcc.robots import Robot


@jit
def _applied(p, tau, previous, period, out):
    apply_actuator_limits(p, tau, previous, period, out)


class RigidBodyEngine(Engine):
    """An engine of the plant (2.1) whose compiled laws use the layout of
    :mod:`adcc.engines.plant_laws` (state [q, q̇, τ applied]).

    Subclasses call :meth:`_set_plant` first in their constructor, then build ``params``,
    ``workspace`` and call :meth:`reset`.
    """

    integrators = tuple(INTEGRATORS)

    robot: Robot
    contact: ContactModel
    disturbance: InputDisturbance
    friction: JointFriction
    integrator: str
    torque_limit: np.ndarray
    torque_rate_limit: np.ndarray

    def _set_plant(self, robot: Robot, contact: ContactModel, disturbance, integrator: str,
                   torque_limit, torque_rate_limit, changes,
                   friction) -> list[float]:  # fmt: skip
        """Keep and check the plant's parts (arguments of the engines' constructors); returns
        the times [s] of the payload changes.

        Raises:
            ConfigError: an unknown integrator, a contact mode the engine has not, friction
                for another number of joints, bad limits or payload changes.
        """
        if integrator not in self.integrators:
            raise ConfigError("simulation.integrator", integrator,
                              f"one of {list(self.integrators)}")  # fmt: skip
        if contact.mode not in self.contact_modes:
            raise ConfigError("surface.contact", contact.mode,
                              f"one of {list(self.contact_modes)} with simulation.engine: "
                              f"{self.name}", hint="native is MuJoCo's own contact: set "
                              "simulation.engine: mujoco")  # fmt: skip
        self.robot = robot
        self.contact = contact
        self.n = robot.nq
        self.disturbance = disturbance or InputDisturbance(self.n)
        if friction is None:
            friction = getattr(robot, "friction", None)
        self.friction = friction or JointFriction(self.n)
        if self.friction.n != self.n:
            raise ConfigError("plant.friction", self.friction.n, f"friction for {self.n} joints")
        self.integrator = integrator
        self.torque_limit = limits("actuators.torque_limit", torque_limit, self.n)
        self.torque_rate_limit = limits("actuators.torque_rate_limit", torque_rate_limit, self.n)
        return change_times(robot, changes)

    def integrator_id(self) -> int:
        """The id of :attr:`integrator` in the compiled laws (adcc's: :data:`INTEGRATORS`)."""
        return INTEGRATORS[self.integrator]

    def _head(self, model: float) -> np.ndarray:
        """[n, the arm's model (a float carrying int64 bits), integrator id]."""
        return np.array([float(self.n), model, float(self.integrator_id())])

    @abstractmethod
    def mass_matrix_at(self, q: np.ndarray) -> np.ndarray:
        """M(q) (n, n) [kg·m²] of the plant, as this engine computes it."""

    @abstractmethod
    def tool_jacobian_at(self, q: np.ndarray) -> np.ndarray:
        """J_p(q) (3, n) [m/rad], the tool point's linear rows, as this engine computes it."""

    def reset(self, q: ArrayLike, qdot: ArrayLike | None = None) -> None:
        """Put the plant at (q, q̇) (see :meth:`Engine.reset`); the friction laws' stiffness
        (λ_f, c_t) is set for the posture q."""
        super().reset(q, qdot)
        self.params[lambda_at(self.n)] = self.friction_stiffness(q)
        if self.contact.friction.mu > 0.0:  # (the plant reads its model only then)
            q = np.asarray(q, dtype=float)
            self.params[tool_friction_at(self.n) + 2] = tool_friction_split(
                self.contact, self.mass_matrix_at(q), self.tool_jacobian_at(q)
            )

    def friction_stiffness(self, q: ArrayLike) -> float:
        """λ_f [1/s]: 1.5 λ_max(M(q)⁻¹ diag(b + f_c/v_s)) of the plant at q; 0 without friction."""
        if not self.friction.active:
            return 0.0
        s = np.sqrt(self.friction.slope)
        m = self.mass_matrix_at(np.asarray(q, dtype=float))
        return 1.5 * float(np.linalg.eigvalsh(s[:, None] * np.linalg.inv(m) * s[None, :])[-1])

    def tool_friction_stiffness(self) -> float:
        """c_t [1/(s·N)]: the friction at the tool's stiffness per newton of normal force at
        the posture of the last :meth:`reset` (:func:`adcc.engines.plant_laws.split`); 0
        without friction at the tool."""
        return float(self.params[tool_friction_at(self.n) + 2])

    def compute_applied_torque(
        self, tau: ArrayLike, previous: ArrayLike | None = None, period: float = 0.0
    ) -> np.ndarray:
        out = np.zeros(self.n)
        prev = np.zeros(self.n) if previous is None else self.joint_vector(previous, "previous")
        _applied(self.params, self.joint_vector(tau), prev, float(period), out)
        return out

    def acceleration(self, t: float, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """q̈ (n,) [rad/s²] at (t, q, q̇) under τ, after the actuator limits (state unchanged)."""
        qdd = np.zeros(self.n)
        self.acceleration_kernel(
            self.params, self.joint_vector(q, "q"), self.joint_vector(qdot, "qdot"),
            self.joint_vector(tau), float(t), self.workspace, qdd,
        )  # fmt: skip
        return qdd

    @property
    def state_size(self) -> int:
        """[q, q̇, τ applied]: 3n."""
        return 3 * self.n

"""The plant behind one boundary: an Engine integrates the arm in contact with its surface.

The loop knows an engine only through this interface and its two compiled laws (signatures
ENGINE_STEP, ENGINE_OBSERVE and, for the continuous mode, ENGINE_ACCELERATION of
:mod:`adcc.signatures`): parameters :attr:`Engine.params`,
state :attr:`Engine.state` = [q (n), q̇ (n)], workspace :attr:`Engine.workspace`. Two engines
provide them (:class:`adcc.engines.pinocchio_engine.PinocchioEngine`,
:class:`adcc.engines.mujoco_engine.MuJoCoEngine`) with no change to the loop; what they apply
besides the rigid-body dynamics is one copy in :mod:`adcc.engines.plant_laws`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike
from pydantic import ConfigDict, Field, ValidationInfo, field_validator

from adcc._jit import Kernel
from adcc.exceptions import ConfigError, ModelError
from adcc.parts import Part
from adcc.sim.disturbance import DisturbanceSpec, FrictionSpec
from adcc.spec import Spec, expect, joints, per_joint_length, refuse
from adcc.types import Observation, observation_size, unpack_observation

_Positive = Annotated[float, Field(gt=0.0)]


class PayloadChangeSpec(Spec):
    """One entry of ``plant.payload_changes``: from ``time`` [s] on, the payload is ``payload``
    [kg] (a part picked up or put down)."""

    #: Run time [s] from which the payload applies (t = 0 at the start of the run, approach
    #: included).
    time: float = Field(ge=0.0)
    #: The payload [kg] from then on, a point mass at the tool frame (in place of robot.payload).
    payload: float = Field(ge=0.0)


class PlantSpec(Spec):
    """``plant``: what acts on the arm besides the controller.

    ``link_mass_scale``: the real arm's link masses and inertias are this factor (one number or
    one per link) times the model's (the payload is not scaled); the controllers' design
    inputs and the nominal model stay what they were (``controller.model: exact`` sees it).
    """

    #: The input disturbance d of (2.1), in the class (2.2) (default: none).
    disturbance: DisturbanceSpec = DisturbanceSpec()
    #: Payload steps during the run, at increasing times (default: none).
    payload_changes: list[PayloadChangeSpec] = Field(default_factory=list)
    #: Factor [-] on the real arm's link masses and inertias, one number or one per link; 1: the
    #: model's.
    link_mass_scale: list[_Positive] | _Positive = 1.0
    #: Joint friction τ_f,i = −b_i q̇_i − f_c,i tanh(q̇_i / v_s,i) (default: none).
    friction: FrictionSpec = FrictionSpec()


def _limits(expected: str) -> Callable[..., Any]:
    def check(cls, value, info: ValidationInfo):
        if value is None or isinstance(value, str):
            return value
        values = value if isinstance(value, list) else [value]
        if any(v != v or v <= 0 for v in values):  # NaN or not > 0
            raise refuse(expected)
        why = per_joint_length(value, joints(info))
        if why:
            raise refuse(expected.replace("a list of numbers > 0, one per joint", why))
        return value

    return check


class ActuatorsSpec(Spec):
    """``actuators``: the drives' limits; the plant receives the limited torque.

    ``torque_limit``: ``urdf`` (the URDF's effort limits, the registry's stated limits for the
    planar arms), one number or one per joint [N·m], or null for none; ``torque_rate_limit``:
    null (none), one number or one per joint [N·m/s] (sampled mode).
    """

    model_config = ConfigDict(allow_inf_nan=True)
    #: τ_max,i [N·m], the most each drive applies (the plant gets the limited torque), one number or
    #: one per joint; ``urdf``: the arm's effort limits (the URDF's); null: none.
    torque_limit: Literal["urdf"] | list[float] | float | None = Field(
        "urdf", json_schema_extra=expect("'urdf', null, or a number > 0 or a list of numbers > 0, "
                                         "one per joint [N·m]"))  # fmt: skip
    #: The most each drive's torque can change [N·m/s] (sampled mode), one number or one per joint;
    #: null: none.
    torque_rate_limit: list[float] | float | None = Field(
        None, json_schema_extra=expect("null, or a number > 0 or a list of numbers > 0, one per "
                                       "joint [N·m/s]"))  # fmt: skip

    _torque = field_validator("torque_limit")(
        classmethod(
            _limits("'urdf', null, or a number > 0 or a list of numbers > 0, one per joint [N·m]")
        )
    )
    _rate = field_validator("torque_rate_limit")(
        classmethod(
            _limits("null, or a number > 0 or a list of numbers > 0, one per joint [N·m/s]")
        )
    )


class Engine(Part, ABC):
    """A simulated plant: reset, step under a held torque, observe.

    Attributes:
        name: Registry name of the engine (``simulation.engine``).
        step_kernel, observe_kernel: The compiled laws.
        n: Number of joints.
        params, state, workspace: Flat float64 arrays of the compiled laws.
    """

    name: ClassVar[str] = "engine"
    namespace: ClassVar[str] = "engine"
    #: The integrators ``simulation.integrator`` may name for this engine.
    integrators: ClassVar[tuple[str, ...]] = ()
    #: The contact modes ``surface.contact`` may name for this engine (``law``: (2.4), adcc's).
    contact_modes: ClassVar[tuple[str, ...]] = ("law",)
    step_kernel: ClassVar[Kernel]
    #: The torque the drives hold at t0 (set for a bumpless start; unset: zero) [N·m] (n,).
    initial_torque: np.ndarray
    observe_kernel: ClassVar[Kernel]
    acceleration_kernel: ClassVar[Kernel]

    n: int
    params: np.ndarray
    state: np.ndarray
    workspace: np.ndarray

    @classmethod
    def compiled_laws(cls, mode: str) -> list[Kernel]:
        """The compiled laws a run in ``mode`` (``sampled``, ``continuous``) calls."""
        if mode == "continuous":
            return [cls.acceleration_kernel, cls.observe_kernel]
        return [cls.step_kernel, cls.observe_kernel]

    @property
    def state_size(self) -> int:
        """Length of the state: [q (n), q̇ (n), then the engine's own (e.g. the actuators')]."""
        return 2 * self.n

    def reset(self, q: ArrayLike, qdot: ArrayLike | None = None) -> None:
        """Put the plant at joint positions q [rad] and velocities q̇ [rad/s] (default 0).

        The engine's own states start at zero, except the torque the actuators applied last,
        which is :attr:`initial_torque` when set (the drives already hold the arm: a bumpless
        start).
        """
        n = self.n
        self.state = np.zeros(self.state_size)
        initial = getattr(self, "initial_torque", None)
        if initial is not None and self.state_size >= 3 * n:
            self.state[2 * n : 3 * n] = np.asarray(initial, dtype=float)
        self.state[:n] = np.asarray(q, dtype=float)
        if qdot is not None:
            self.state[n : 2 * n] = np.asarray(qdot, dtype=float)

    def joint_vector(self, value: ArrayLike, name: str = "tau") -> np.ndarray:
        """``value`` as the contiguous float64 (n,) array the compiled laws read.

        Raises:
            ConfigError: it does not have n entries (the compiled code does not check sizes:
                a shorter array would be read past its end).
        """
        arr = np.ascontiguousarray(value, dtype=np.float64)
        if arr.shape != (self.n,):
            raise ConfigError(name, np.asarray(value).tolist(), f"{self.n} numbers (one per joint)")
        return arr

    @property
    def q(self) -> np.ndarray:
        """Joint positions (n,) [rad] (a copy)."""
        return self.state[: self.n].copy()

    @property
    def qdot(self) -> np.ndarray:
        """Joint velocities (n,) [rad/s] (a copy)."""
        return self.state[self.n : 2 * self.n].copy()

    def step(self, tau: ArrayLike, n_substeps: int, h: float, t: float = 0.0) -> int:
        """Integrate n_substeps steps of h [s] from time t [s] under the held torque τ [N·m].

        Returns:
            0, or the engine's nonzero failure code.
        """
        tau = self.joint_vector(tau)
        return int(self.step_kernel(self.params, self.state, self.workspace, tau, float(t),
                                    float(h), int(n_substeps)))  # fmt: skip

    def rollout(self, tau: ArrayLike, steps: int, h: float, t: float = 0.0) -> np.ndarray:
        """``steps`` periods of h [s] from time t [s] under the held τ [N·m], one physics step
        per period; the joint positions after each, (steps, n) [rad].

        What a drive records during a pulse test (:mod:`adcc.procedures.identification`).
        Engines may override it with one compiled call.

        Raises:
            ModelError: the engine failed.
        """
        out = np.zeros((int(steps), self.n))
        for k in range(int(steps)):
            code = self.step(tau, 1, h, t + k * h)
            if code != 0:
                raise ModelError(f"{type(self).__name__} failed during a rollout (code {code})")
            out[k] = self.state[: self.n]
        return out

    def rollouts_from(self, q: ArrayLike, taus: ArrayLike, steps: int, h: float) -> np.ndarray:
        """:meth:`rollout` from rest at q under each row of ``taus`` (P, n) [N·m] in turn (a
        drive's pulse tests); engines may override it with one compiled call.

        Returns:
            (P, steps, n) joint positions [rad] after each step; the engine is left at the
            end of the last rollout.
        """
        rows = np.atleast_2d(np.asarray(taus, dtype=np.float64))
        if rows.ndim != 2 or rows.shape[1] != self.n:
            raise ConfigError("tau", list(rows.shape), f"rows of {self.n} torques [N·m]")
        out = np.zeros((rows.shape[0], int(steps), self.n))
        for k, tau in enumerate(rows):
            self.reset(q)
            out[k] = self.rollout(tau, steps, h)
        return out

    def observe(self, t: float = 0.0) -> Observation:
        """The true :class:`Observation` at the current state (time t [s])."""
        obs = np.zeros(observation_size(self.n))
        self.observe_kernel(self.params, self.state, self.workspace, float(t), obs)
        return unpack_observation(obs, self.n)

    def holding_torque(self, q: ArrayLike) -> np.ndarray:
        """The torque each drive holds, at rest at q, to keep the arm still [N·m] (n,).

        What a drive measures when its brake releases under a holding loop at q (the plant
        reports it); engines that cannot report it raise.
        """
        raise NotImplementedError(f"{type(self).__name__} does not report its holding torque")

    def compute_applied_torque(
        self, tau: ArrayLike, previous: ArrayLike | None = None, period: float = 0.0
    ) -> np.ndarray:
        """The torque the drives apply for a command τ [N·m] (default: no actuator limits).

        Args:
            tau: Commanded torque (n,) [N·m].
            previous: Torque applied over the last period (n,) (for a rate limit).
            period: The period the command is held [s]; 0: no rate limit.
        """
        return np.array(tau, dtype=float)

    @abstractmethod
    def acceleration(self, t: float, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """q̈ (n,) [rad/s²] at (t, q, q̇) under τ (the state is not changed)."""

    def describe(self) -> dict:
        """What the outputs say about this engine."""
        return {"engine": self.name}

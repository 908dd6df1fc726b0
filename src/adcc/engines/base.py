"""The plant behind one boundary: an Engine integrates the arm in contact with its surface.

The loop knows an engine only through this interface and its two compiled laws (signatures
ENGINE_STEP, ENGINE_OBSERVE and, for the continuous mode, ENGINE_ACCELERATION of
:mod:`adcc.signatures`): parameters :attr:`Engine.params`,
state :attr:`Engine.state` = [q (n), q̇ (n)], workspace :attr:`Engine.workspace`. Pinocchio is
the engine today (:class:`adcc.engines.pinocchio_engine.PinocchioEngine`); another engine
(e.g. MuJoCo) provides the same and needs no change to the loop.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from adcc._jit import Kernel
from adcc.exceptions import ConfigError, ModelError
from adcc.types import Observation, observation_size, unpack_observation


class Engine(ABC):
    """A simulated plant: reset, step under a held torque, observe.

    Attributes:
        name: Registry name of the engine (``simulation.engine``).
        step_kernel, observe_kernel: The compiled laws.
        n: Number of joints.
        params, state, workspace: Flat float64 arrays of the compiled laws.
    """

    name: ClassVar[str] = "engine"
    step_kernel: ClassVar[Kernel]
    observe_kernel: ClassVar[Kernel]
    acceleration_kernel: ClassVar[Kernel]

    n: int
    params: np.ndarray
    state: np.ndarray
    workspace: np.ndarray

    @property
    def state_size(self) -> int:
        """Length of the state: [q (n), q̇ (n), then the engine's own (e.g. the actuators')]."""
        return 2 * self.n

    def reset(self, q, qdot=None) -> None:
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

    def joint_vector(self, value, name: str = "tau") -> np.ndarray:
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

    def step(self, tau, n_substeps: int, h: float, t: float = 0.0) -> int:
        """Integrate n_substeps steps of h [s] from time t [s] under the held torque τ [N·m].

        Returns:
            0, or the engine's nonzero failure code.
        """
        tau = self.joint_vector(tau)
        return int(self.step_kernel(self.params, self.state, self.workspace, tau, float(t),
                                    float(h), int(n_substeps)))  # fmt: skip

    def rollout(self, tau, steps: int, h: float, t: float = 0.0) -> np.ndarray:
        """``steps`` periods of h [s] from time t [s] under the held τ [N·m], one physics step
        per period; the joint positions after each, (steps, n) [rad].

        What a drive records during a pulse test (:mod:`adcc.controllers.identification`).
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

    def observe(self, t: float = 0.0) -> Observation:
        """The true :class:`Observation` at the current state (time t [s])."""
        obs = np.zeros(observation_size(self.n))
        self.observe_kernel(self.params, self.state, self.workspace, float(t), obs)
        return unpack_observation(obs, self.n)

    def holding_torque(self, q) -> np.ndarray:
        """The torque each drive holds, at rest at q, to keep the arm still [N·m] (n,).

        What a drive measures when its brake releases under a holding loop at q (the plant
        reports it); engines that cannot report it raise.
        """
        raise NotImplementedError(f"{type(self).__name__} does not report its holding torque")

    def compute_applied_torque(self, tau, previous=None, period: float = 0.0) -> np.ndarray:
        """The torque the drives apply for a command τ [N·m] (default: no actuator limits).

        Args:
            tau: Commanded torque (n,) [N·m].
            previous: Torque applied over the last period (n,) (for a rate limit).
            period: The period the command is held [s]; 0: no rate limit.
        """
        return np.array(tau, dtype=float)

    @abstractmethod
    def acceleration(self, t: float, q, qdot, tau) -> np.ndarray:
        """q̈ (n,) [rad/s²] at (t, q, q̇) under τ (the state is not changed)."""

    def describe(self) -> dict:
        """What the outputs say about this engine."""
        return {"engine": self.name}

"""Base class of the joint-torque controllers.

A controller maps the sensed :class:`~adcc.types.Observation` and the
:class:`~adcc.types.Reference` to joint torques, a :class:`~adcc.types.Command`. Its law is a
compiled function (signatures in :mod:`adcc.signatures`) over its parameter vector
:attr:`Controller.params` and its state :attr:`Controller.state`; the Python methods below and
the compiled loop call that same function. The simulation drives it in one of two ways:

* **sampled** (what hardware does): :meth:`Controller.compute` once per control period ``dt``
  returns τ for the coming period (zero-order hold) and advances the state by ``dt``.
* **continuous** (what the theorems speak of): the state is part of one ODE;
  :meth:`Controller.compute_output` and :meth:`Controller.compute_state_derivative` evaluate
  the law without changing it.

A decentralized controller never sees the plant: no mass, no stiffness, no model. A
model-based controller is handed its own (nominal) robot model when it is built.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from adcc._jit import Kernel
from adcc.exceptions import ConfigError
from adcc.parts import Part
from adcc.types import (
    Command,
    Observation,
    Reference,
    observation_size,
    pack_observation,
    pack_reference,
    reference_size,
)


class Controller(Part, ABC):
    """Joint-space controller: Observation and Reference in, τ out.

    Subclasses set the class attributes and implement :meth:`compute_params` (and, with a
    state, :meth:`compute_initial_state` and :meth:`signal_shapes`).

    Attributes:
        name: Registry name (``controller.type``).
        namespace: Prefix of the controller's signals in the record (e.g. ``"adaptive"``).
        model_knowledge: What the controller needs to know: ``"nothing"``, ``"gravity"``,
            ``"full model"``, ``"force sensor"``.
        step_kernel, output_kernel, derivative_kernel: The compiled law (sampled step,
            output at the current state, state derivative).
        n: Number of joints.
        params: Flat parameter vector (the layout is the subclass's).
        state: Flat state vector, updated in place by the sampled step.
    """

    name: ClassVar[str] = "controller"
    namespace: ClassVar[str] = "controller"
    model_knowledge: ClassVar[str] = "nothing"
    step_kernel: ClassVar[Kernel]
    output_kernel: ClassVar[Kernel]
    derivative_kernel: ClassVar[Kernel | None] = None
    #: Names of the gains this controller takes from ``controller.gains`` (None: all of
    #: :class:`~adcc.controllers.gains.AdaptiveGains`).
    gain_names: ClassVar[tuple[str, ...] | None] = None
    #: Whether the controller is handed its own model of the arm (``controller.model``).
    needs_model: ClassVar[bool] = False
    #: Whether its reference is planned with the contact (the depth f_nd/k_f of (3.1)); a pure
    #: position servo's is not (``adaptive_position``).
    uses_contact: ClassVar[bool] = True

    def __init__(self, n: int):
        self.n = int(n)
        if self.n < 1:
            raise ConfigError("controller", self.n, "at least one joint")
        self.params = np.ascontiguousarray(self.compute_params(), dtype=np.float64)
        self.reset()

    @classmethod
    def from_gains(cls, gains) -> Controller:
        """The controller built from the default gain design (:func:`default_gains`)."""
        return cls(gains)

    @classmethod
    def from_design(cls, design) -> Controller:
        """The controller of the default design (a :class:`ControllerDesign`).

        Per-joint controllers use the per-joint gains only (:meth:`from_gains`); model-based
        ones override this to use their model.
        """
        return cls.from_gains(design.gains)

    @abstractmethod
    def compute_params(self) -> np.ndarray:
        """The flat parameter vector of the law."""

    def compute_initial_state(self) -> np.ndarray:
        """The flat state at t0 (default: no state)."""
        return np.zeros(0)

    def reset(self) -> None:
        """Put the state back to its initial value."""
        self.state = np.ascontiguousarray(self.compute_initial_state(), dtype=np.float64)

    def _pack(self, observation: Observation, reference: Reference):
        """Flat Observation and Reference, checked against the number of joints.

        The compiled law does not check sizes, so a mismatch is refused here.
        """
        obs = pack_observation(observation)
        ref = pack_reference(reference)
        if obs.size != observation_size(self.n) or np.size(observation.qdot) != self.n:
            raise ConfigError("observation", f"q of {np.size(observation.q)} joints",
                              f"q and q̇ of {self.n} joints")  # fmt: skip
        if ref.size != reference_size(self.n) or np.size(reference.qdot_d) != self.n:
            raise ConfigError("reference", f"q_d of {np.size(reference.q_d)} joints",
                              f"q_d and q̇_d of {self.n} joints")  # fmt: skip
        return obs, ref

    def compute(self, observation: Observation, reference: Reference, dt: float) -> Command:
        """One sampled control step: τ for the coming period, then the state advanced by dt [s]."""
        obs, ref = self._pack(observation, reference)
        tau = np.zeros(self.n)
        sig = np.zeros(self.signal_size)
        self.step_kernel(self.params, self.state, obs, ref, float(dt), tau, sig)
        return Command(tau, self.split_signals(sig))

    def compute_output(self, observation: Observation, reference: Reference) -> Command:
        """τ at the current state, without changing it (continuous mode)."""
        obs, ref = self._pack(observation, reference)
        tau = np.zeros(self.n)
        sig = np.zeros(self.signal_size)
        self.output_kernel(self.params, self.state, obs, ref, tau, sig)
        return Command(tau, self.split_signals(sig))

    def compute_state_derivative(self, observation: Observation, reference: Reference):
        """Time derivative of the flat state at the current state (continuous mode)."""
        obs, ref = self._pack(observation, reference)
        ds = np.zeros(self.state.size)
        if self.derivative_kernel is not None:
            self.derivative_kernel(self.params, self.state, obs, ref, ds)
        return ds

    def compute_initial_torque(self) -> np.ndarray:
        """τ at t0 with zero errors (the torque a bumpless start applies; default 0) [N·m]."""
        return np.zeros(self.n)

    def get_state(self) -> np.ndarray:
        """Copy of the flat state."""
        return self.state.copy()

    def set_state(self, x: np.ndarray) -> None:
        """Overwrite the flat state (same size as :meth:`compute_initial_state`)."""
        x = np.array(x, dtype=np.float64).ravel()
        if x.size != self.state.size:
            raise ConfigError("controller state", f"{x.size} values",
                              f"{self.state.size} values")  # fmt: skip
        self.state = x

    def compute_metrics(self, record) -> dict[str, float]:
        """This controller's own metrics of a finished run (a
        :class:`~adcc.sim.record.RunRecord`), named ``namespace.name``; default none."""
        return {}

    def compute_warnings(self, record, metrics: dict) -> list[str]:
        """What a user should look at in a finished run, as far as this controller's own
        state goes (an estimate held at its bound); default none. ``metrics`` holds
        :meth:`compute_metrics`' entries too."""
        return []

    def compute_notes(self, record, metrics: dict) -> list[str]:
        """What this controller's own state did in a finished run that explains its results
        but needs no action (estimates that never moved); default none."""
        return []

    def describe(self) -> dict:
        """What the outputs say about this controller (name, what it knows)."""
        return {"type": self.name, "model_knowledge": self.model_knowledge}

"""Reference sources: where the servos' Reference (q_d, q̇_d, x_cd, f_nd, δ_d) comes from.

A source precomputes, for the control instants, what does not depend on the run (its
``rows``: the open-loop task values, or the whole planned reference), and its compiled law
(signature REFERENCE_STEP) turns a row and the sensed Observation into the Reference, advancing
its own state (an online planner integrates q_d). Offline and online planners are used the
same way: ``reset``, then ``step(t, observation, dt)`` or the compiled loop.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from adcc._jit import Kernel
from adcc.parts import Part
from adcc.types import Observation, Reference, pack_observation, reference_size, unpack_reference

if TYPE_CHECKING:
    pass


class ReferenceSource(Part, ABC):
    """A source of the servos' Reference.

    Attributes:
        namespace: Prefix of the source's own signals in the record.
        step_kernel: The compiled law (REFERENCE_STEP).
        n: Number of joints.
        params, state: Flat float64 arrays of the law.
    """

    namespace: ClassVar[str] = "reference"
    step_kernel: ClassVar[Kernel]
    #: True if the Reference depends on time only (not on the Observation nor on a state).
    open_loop: ClassVar[bool] = False

    n: int
    params: np.ndarray
    state: np.ndarray

    @abstractmethod
    def compute_rows(self, t: np.ndarray) -> np.ndarray:
        """The precomputed rows (len(t), m) at the times t [s]."""

    def compute_initial_state(self) -> np.ndarray:
        """The flat state at t0 (default: none)."""
        return np.zeros(0)

    def reset(self) -> None:
        """State back to t0."""
        self.state = np.ascontiguousarray(self.compute_initial_state(), dtype=np.float64)

    def step(self, t: float, observation: Observation, dt: float) -> Reference:
        """The Reference at t [s], then the state advanced by dt [s]."""
        row = np.ascontiguousarray(self.compute_rows(np.array([float(t)]))[0])
        ref = np.zeros(reference_size(self.n))
        sig = np.zeros(self.signal_size)
        self.step_kernel(self.params, self.state, pack_observation(observation), row, float(t),
                         float(dt), ref, sig)  # fmt: skip
        return unpack_reference(ref, self.n)

    def compute_continuous(self, t: float, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous mode: (flat Reference, state derivative) at t [s] for the true flat obs.

        The default serves sources without a state (a planned table).
        """
        row = np.ascontiguousarray(self.compute_rows(np.array([float(t)]))[0])
        ref = np.zeros(reference_size(self.n))
        sig = np.zeros(self.signal_size)
        self.step_kernel(self.params, self.state, obs, row, float(t), 0.0, ref, sig)
        return ref, np.zeros(self.state.size)

    def compute_signals(self, t: float, obs: np.ndarray) -> np.ndarray:
        """The source's own signals at t [s] for the flat Observation, its state unchanged.

        (What the continuous mode records: the compiled law evaluated with dt = 0 on a copy
        of the state.)
        """
        row = np.ascontiguousarray(self.compute_rows(np.array([float(t)]))[0])
        ref = np.zeros(reference_size(self.n))
        sig = np.zeros(self.signal_size)
        self.step_kernel(self.params, self.state.copy(), obs, row, float(t), 0.0, ref, sig)
        return sig

    def info(self) -> dict:
        """Scalars worth reporting after a run (e.g. singular-configuration events)."""
        return {}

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
from adcc.exceptions import PlanningError
from adcc.parts import Part
from adcc.types import Observation, Reference, pack_observation, reference_size, unpack_reference

if TYPE_CHECKING:
    pass


class ReferenceSource(Part, ABC):
    """A source of the servos' Reference.

    Attributes:
        namespace: Prefix of the source's own signals in the record.
        step_kernel: The compiled law (REFERENCE_STEP).
        rate_kernel: The compiled rate law of the continuous mode (REFERENCE_RATE).
        n: Number of joints.
        params, state: Flat float64 arrays of the law.
    """

    namespace: ClassVar[str] = "reference"
    step_kernel: ClassVar[Kernel]
    #: The compiled rate law of the continuous mode (REFERENCE_RATE).
    rate_kernel: ClassVar[Kernel]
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

    def compute_rate(self, t: float, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous mode: (flat Reference, state derivative) at t [s] for the flat obs.

        Calls the compiled rate law (REFERENCE_RATE) on a copy of the state, the law that the
        compiled closed loop (:mod:`adcc.sim.closed_loop`) composes.
        """
        row = np.ascontiguousarray(self.compute_rows(np.array([float(t)]))[0])
        ref = np.zeros(reference_size(self.n))
        ds = np.zeros(self.state.size)
        code = self.rate_kernel(self.params, self.state.copy(),
                                np.ascontiguousarray(obs, dtype=np.float64), row, float(t), ref,
                                ds)  # fmt: skip
        if code != 0:
            raise PlanningError(f"t = {t:.4f} s: the reference source failed (code {code})",
                                time=t)  # fmt: skip
        return ref, ds

    # -- continuous mode: guards of the source's discrete state (default: none) --------------
    @property
    def event_entries(self) -> slice:
        """Entries of the state that count events (not integrated; none by default)."""
        return slice(0, 0)

    def guards(self, obs: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values and directions (+1 up, −1 down, 0 not watched) of the source's guards: where
        one crosses zero, the solver stops and :meth:`cross_guard` updates the state."""
        return np.zeros(0), np.zeros(0)

    def cross_guard(self, i: int, obs: np.ndarray, row: np.ndarray) -> None:
        """The state after guard i is crossed (in place)."""

    def start_continuous(self, obs: np.ndarray, row: np.ndarray) -> None:
        """The discrete state at t0 from the first Observation (in place)."""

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

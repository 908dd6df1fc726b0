"""A planned reference, followed as it was planned (known stiffness, (3.1)–(3.2)).

Rows: ``[q_d (n), q̇_d (n), x_cd (2), f_nd, δ_d]``, i.e. the Reference itself, from the
planned trajectory (cubic Hermite through the planning samples) and the task's profiles; the
compiled law copies the row. No state, no signals.
"""

from __future__ import annotations

import numpy as np

from adcc._jit import kernel
from adcc.planning.base import ReferenceSource
from adcc.planning.reference import ReferenceTrajectory
from adcc.signatures import REFERENCE_RATE, REFERENCE_STEP


@kernel(REFERENCE_STEP)
def table_step(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    row: np.ndarray,
    t: float,
    dt: float,
    ref: np.ndarray,
    sig: np.ndarray,
) -> int:
    """The Reference is the precomputed row (signature REFERENCE_STEP)."""
    for i in range(ref.size):
        ref[i] = row[i]
    return 0


@kernel(REFERENCE_RATE)
def table_rate(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    row: np.ndarray,
    t: float,
    ref: np.ndarray,
    ds: np.ndarray,
) -> int:
    """The Reference is the precomputed row; no state (signature REFERENCE_RATE)."""
    for i in range(ref.size):
        ref[i] = row[i]
    return 0


class PlannedReference(ReferenceSource):
    """Follows a :class:`ReferenceTrajectory` planned before the run.

    Args:
        trajectory: The planned joint reference (and its task values at the planning knots).
        force: Wanted force profile f_nd(t).
        path: Wanted path x_cd(t).
        target: The tool target (maps the path's coordinates to both surface coordinates).
    """

    namespace = "planner"
    step_kernel = table_step
    rate_kernel = table_rate
    open_loop = True

    def __init__(self, trajectory: ReferenceTrajectory, force, path, target):
        self.trajectory = trajectory
        self.force = force
        self.path = path
        self.target = target
        self.n = trajectory.q_d.shape[1]
        self.params = np.zeros(1)
        self.reset()

    @property
    def q_initial(self) -> np.ndarray:
        """q_d(t0) [rad]."""
        return self.trajectory.q_d[0].copy()

    def compute_rows(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        q_d, v_d = self.trajectory.resample(t)
        n = q_d.shape[1]
        rows = np.zeros((t.size, 2 * n + 4))  # [q_d, q̇_d, x_c (2), f_nd, δ*_d], C order
        rows[:, :n] = q_d
        rows[:, n : 2 * n] = v_d
        cols = 2 * n + np.atleast_1d(self.target.coordinate_index)
        rows[:, cols] = np.reshape(self.path.compute_array(t), (t.size, cols.size))
        rows[:, 2 * n + 2] = self.force.compute_array(t)
        rows[:, 2 * n + 3] = np.interp(t, self.trajectory.t, self.trajectory.depth_d)
        return rows

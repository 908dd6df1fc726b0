"""The metrics of ``metrics.json``, computed from a run record (SI units).

Names are a public contract:

* ``force_rms_error`` [N]: RMS of f_n − f_nd over the run.
* ``force_final_error`` [N]: mean |f_n − f_nd| over the last 10 % of the run.
* ``force_final_bias`` [N]: mean f_n − f_nd over the last 10 % of the run (signed: the
  residual of Theorem 3.2's generator, negative when the tool presses too little).
* ``force_max_error`` [N]: max |f_n − f_nd|.
* ``force_settling_time`` [s]: the first time after which |f_n − f_nd| stays within 5 % of
  f_nd (the tolerance band follows f_nd(t)); the duration of the run if it never settles.
* ``position_rms_error`` [m], ``position_final_error`` [m]: RMS over the run and mean over the
  last 10 % of ‖x_c − x_cd‖ (complementary position, surface coordinates).
* ``joint_rms_error`` [rad]: RMS over time of ‖q − q_d‖.
* ``force_peak`` [N]: the largest normal force of the run (first contact, a spike).
* ``max_torque`` [N·m]: max |τ_i| of the commanded torque over joints and time.
* ``saturation_time`` [s]: total time during which some drive was at its torque limit, or
  applied another torque than commanded (its rate limit).
* ``contact_lost_time`` [s]: total time with δ ≤ 0 (no contact), after the approach from
  free space if the task has one (``info["approach_time"]``).
* ``wall_time`` [s]: wall-clock time of the simulation loop.
* ``realtime_factor``: simulated time / wall time.
"""

from __future__ import annotations

import numpy as np

from adcc.sim.record import RunRecord

METRIC_NAMES = (
    "force_rms_error",
    "force_final_error",
    "force_final_bias",
    "force_max_error",
    "force_settling_time",
    "position_rms_error",
    "position_final_error",
    "joint_rms_error",
    "force_peak",
    "max_torque",
    "saturation_time",
    "contact_lost_time",
    "wall_time",
    "realtime_factor",
)


def compute_settling_time(t: np.ndarray, error: np.ndarray, band: np.ndarray) -> float:
    """First time after which |error| ≤ band for good; t[-1] + dt if never.

    Args:
        t: Times (N,) [s].
        error: Signed error (N,).
        band: Tolerance (N,), same unit as the error.
    """
    outside = np.abs(error) > band
    if not outside.any():
        return float(t[0])
    last = int(np.nonzero(outside)[0][-1])
    if last + 1 >= t.size:
        dt = t[-1] - t[-2] if t.size > 1 else 0.0
        return float(t[-1] + dt)
    return float(t[last + 1])


def _saturated(record: RunRecord) -> np.ndarray:
    """(N,) True where some drive was at its limit or applied another torque than commanded.

    A servo that knows its drive's limit (the adaptive one) clips its own command, so the
    command alone does not show saturation; the limit reached does.
    """
    gap = np.abs(record.tau - record.tau_applied)
    off = (gap > 1e-9 * (1.0 + np.abs(record.tau))).any(axis=1)
    limit = record.info.get("torque_limit")
    if limit is None:
        return off
    at_limit = np.abs(record.tau_applied) >= np.asarray(limit, dtype=float) * (1.0 - 1e-9)
    return off | at_limit.any(axis=1)


def compute_metrics(record: RunRecord) -> dict[str, float]:
    """All metrics of a record (see the module docstring)."""
    t = record.t
    N = t.size
    dt = (t[-1] - t[0]) / (N - 1) if N > 1 else 0.0
    duration = float(record.info.get("duration", N * dt))
    tail = slice(int(np.floor(0.9 * N)), N)
    ef = record.f_n - record.f_nd
    ep = np.linalg.norm(record.x_c - record.x_cd, axis=1)
    ej = np.linalg.norm(record.q - record.q_d, axis=1)
    wall = float(record.info.get("wall_time", float("nan")))
    return {
        "force_rms_error": float(np.sqrt(np.mean(ef**2))),
        "force_final_error": float(np.mean(np.abs(ef[tail]))),
        "force_final_bias": float(np.mean(ef[tail])),
        "force_max_error": float(np.max(np.abs(ef))),
        "force_settling_time": compute_settling_time(t, ef, 0.05 * np.abs(record.f_nd)),
        "position_rms_error": float(np.sqrt(np.mean(ep**2))),
        "position_final_error": float(np.mean(ep[tail])),
        "joint_rms_error": float(np.sqrt(np.mean(ej**2))),
        "force_peak": float(np.max(record.f_n)),
        "max_torque": float(np.max(np.abs(record.tau))),
        "saturation_time": float(np.count_nonzero(_saturated(record)) * dt),
        "contact_lost_time": float(
            np.count_nonzero((record.delta <= 0.0) & (t >= record.info.get("approach_time", 0.0)))
            * dt
        ),
        "wall_time": wall,
        "realtime_factor": float(duration / wall) if wall > 0 else float("nan"),
    }

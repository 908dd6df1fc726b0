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
  last 10 % of ‖x_c − x_cd‖ (complementary position, surface coordinates; a periodic
  coordinate, the angle of a cylinder or a sphere, is differenced modulo its period 2πR, so
  crossing the chart's seam costs nothing: ``info["chart_period"]``).
* ``joint_rms_error`` [rad]: RMS over time of ‖q − q_d‖.
* ``force_peak`` [N]: the largest normal force of the run (first contact, a spike).
* ``max_torque`` [N·m]: max |τ_i| of the commanded torque over joints and time.
* ``max_torque_ratio``: max |τ_i| / τ_rated,i of the commanded torque over joints and time
  (the drives' ratings, ``info["rated_torque"]``: 1 is a drive at its rating; NaN without
  ratings).
* ``torque_variation`` [N·m/s]: the total variation of the commanded torque per second of
  run, Σ_k Σ_i |τ_i(t_k) − τ_i(t_k−1)| / (t_N − t_0): chatter raises it (a smooth torque
  profile has a small one whatever its size).
* ``saturation_time`` [s]: total time during which some drive was at its torque limit, or
  applied another torque than commanded (its rate limit).
* ``contact_lost_time`` [s]: total time with no contact force (δ ≤ 0, or no surface there:
  a gap), after the approach from free space if the task has one (``info["approach_time"]``).
* ``contact_lost_unplanned_time`` [s]: the part of it while the wanted path was on the surface
  and a force was wanted (f_nd > 5 % of its largest value): a gap of ``surface.gaps`` or
  ``surface.extent`` under x_cd, or a wanted zero force, is planned loss
  (``info["surface_regions"]``, :func:`planned_no_contact`).
* ``contact_losses``: number of times contact was lost after the approach (a bounce during the
  approach that leaves the tool off the surface when the task starts counts as one).
* ``recontact_force_peak`` [N]: the largest normal force within :data:`RECONTACT_WINDOW`
  after a re-contact (0 if contact was never lost and regained).
* ``wall_time`` [s]: wall-clock time of the simulation loop.
* ``realtime_factor``: simulated time / wall time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc.sim.record import RunRecord
from adcc.surfaces.charts import chart_points, wrap_difference

if TYPE_CHECKING:
    from adcc.scenario.build import RunSetup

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
    "max_torque_ratio",
    "torque_variation",
    "saturation_time",
    "contact_lost_time",
    "contact_lost_unplanned_time",
    "contact_losses",
    "recontact_force_peak",
    "wall_time",
    "realtime_factor",
)


#: Units of the metrics (the headers of ``comparison.md``, the report pages).
UNITS = {
    "force_rms_error": "N", "force_final_error": "N", "force_max_error": "N",
    "force_settling_time": "s", "position_rms_error": "m", "position_final_error": "m",
    "joint_rms_error": "rad", "force_peak": "N", "max_torque": "N·m", "saturation_time": "s",
    "contact_lost_time": "s", "wall_time": "s", "realtime_factor": "-", "step_cost_us": "µs",
    "recontact_force_peak": "N", "contact_lost_unplanned_time": "s", "contact_losses": "-",
    "force_final_bias": "N", "fault_events": "-", "max_torque_ratio": "-",
    "torque_variation": "N·m/s",
}  # fmt: skip


def unit_of(metric: str) -> str | None:
    """The unit of a metric: :data:`UNITS`, or [s] for a part's own ``namespace.*_time``."""
    if metric in UNITS:
        return UNITS[metric]
    return "s" if "." in metric and metric.endswith("_time") else None


#: Window after a re-contact in which its force peak is taken [s].
RECONTACT_WINDOW = 0.2
#: A wanted force below this share of its largest value counts as no force wanted.
NO_FORCE_SHARE = 0.05


def transition_info(setup: RunSetup) -> dict:
    """What the metrics and the warnings need of a setup: the drives' ratings, the joints'
    names, chart periods and the surface's holes.

    Returns:
        ``{"rated_torque": [per joint, N·m], "joint_names": [...],
        "chart_period": [per x_c column, m],
        "surface_regions": {"gaps": [...],
        "extent": [...] | None}, "coordinate_index": [...]}`` (plain lists, for
        ``RunRecord.info``).
    """
    ci = [int(i) for i in np.atleast_1d(setup.coordinate_index)]
    period = setup.surface.chart_period()
    regions = getattr(setup.contact, "regions", None)
    return {
        "rated_torque": [float(x) for x in np.atleast_1d(setup.robot.rated_torque)],
        "joint_names": [str(x) for x in setup.robot.joint_names],
        "chart_period": [float(period[i]) for i in ci],
        "coordinate_index": ci,
        "surface_regions": None if regions is None else {
            "gaps": [list(g) for g in regions.gaps], "extent": regions.extent},
    }  # fmt: skip


def planned_off_surface(record: RunRecord) -> np.ndarray:
    """(N,) True where the planned path x_cd runs over no surface: a gap of ``surface.gaps``
    or outside the surface's extent (all False on a surface without regions)."""
    off = np.zeros(record.t.size, dtype=bool)
    regions = record.info.get("surface_regions")
    if regions:
        from adcc.surfaces.stiffness import _region_mask

        ci = record.info.get("coordinate_index", list(range(record.x_cd.shape[1])))
        full = chart_points(record.x_cd, ci, record.info.get("chart_period", [0.0] * len(ci)))
        if regions.get("extent") is not None:
            off |= ~_region_mask(regions["extent"], full, closed=True)
        for g in regions.get("gaps", ()):
            off |= _region_mask(g, full, closed=False)
    return off


def intervals(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """The maximal runs of True in ``mask`` (N,) as [t_first, t_last] pairs [s]."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    edges = np.flatnonzero(np.diff(np.r_[False, m, False].astype(np.int8)))
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def planned_no_contact(record: RunRecord) -> np.ndarray:
    """(N,) True where loss of contact is planned: x_cd over no surface, or no force wanted."""
    planned = record.f_nd <= NO_FORCE_SHARE * max(float(np.max(record.f_nd)), 0.0)
    return planned | planned_off_surface(record)


def _contact_transitions(record: RunRecord, after: np.ndarray, dt: float) -> dict[str, float]:
    """contact_lost_time, its unplanned part, the number of losses and the re-contact peak."""
    contact = (record.delta > 0.0) & (record.f_n > 0.0)  # a gap: δ > 0 but no force
    lost = ~contact & after
    unplanned = lost & ~planned_no_contact(record)
    idx = np.nonzero(after)[0]
    losses, peak = 0, 0.0
    if idx.size > 1:
        c = contact[idx]
        lose = np.nonzero(c[:-1] & ~c[1:])[0]
        if idx[0] > 0 and not c[0] and contact[: idx[0]].any():
            lose = np.r_[-1, lose]  # touched during the approach, off when the task starts
        losses = int(lose.size)
        window = max(1, round(RECONTACT_WINDOW / dt)) if dt > 0 else 1
        for k in np.nonzero(~c[:-1] & c[1:])[0] + 1:
            if losses and lose[0] < k:  # a re-contact, not the first touch
                i = idx[k]
                peak = max(peak, float(np.max(record.f_n[i : i + window])))
    return {
        "contact_lost_time": float(np.count_nonzero(lost) * dt),
        "contact_lost_unplanned_time": float(np.count_nonzero(unplanned) * dt),
        "contact_losses": float(losses),
        "recontact_force_peak": peak,
    }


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


def _torque_ratio(record: RunRecord) -> float:
    """max |τ_i| / τ_rated,i over joints and time (NaN without the ratings)."""
    rated = record.info.get("rated_torque")
    if rated is None or record.tau.size == 0:
        return float("nan")
    return float(np.max(np.abs(record.tau) / np.asarray(rated, dtype=float)))


def _torque_variation(record: RunRecord) -> float:
    """Σ_k Σ_i |τ_i(t_k) − τ_i(t_k−1)| / (t_N − t_0) [N·m/s] (0 for a single sample)."""
    t = record.t
    if t.size < 2 or t[-1] <= t[0]:
        return 0.0
    return float(np.sum(np.abs(np.diff(record.tau, axis=0))) / (t[-1] - t[0]))


def final_window(n: int) -> slice:
    """The samples of "the last 10 % of the run" among ``n`` (the ``*_final_*`` metrics, and
    the plausibility and warnings that read them)."""
    return slice(int(np.floor(0.9 * n)), n)


def compute_metrics(record: RunRecord) -> dict[str, float]:
    """All metrics of a record (see the module docstring)."""
    t = record.t
    N = t.size
    dt = (t[-1] - t[0]) / (N - 1) if N > 1 else 0.0
    duration = float(record.info.get("duration", N * dt))
    tail = final_window(N)
    ef = record.f_n - record.f_nd
    ep = np.linalg.norm(
        wrap_difference(record.x_c - record.x_cd, record.info.get("chart_period", ())), axis=1
    )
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
        "max_torque_ratio": _torque_ratio(record),
        "torque_variation": _torque_variation(record),
        "saturation_time": float(np.count_nonzero(_saturated(record)) * dt),
        **_contact_transitions(record, t >= record.info.get("approach_time", 0.0), dt),
        "wall_time": wall,
        "realtime_factor": float(duration / wall) if wall > 0 else float("nan"),
    }

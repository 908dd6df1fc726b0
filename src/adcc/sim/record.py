"""The record of a run: time series at the control rate, with fixed names and units.

Core signals have fixed names (:data:`SIGNALS`); each part's own signals are kept under its
namespace, e.g. ``adaptive.beta_hat`` (the paper's controller), ``generator.depth_d`` (the
unknown-stiffness planner), ``sensor.f_n`` (the measured force), ``sensor.flags`` (what the
input guard found at each sample, :mod:`adcc.sensors.guard`). The core signals are the true
state; what the controller read is under ``sensor.`` (``sensor.q``, ``sensor.qdot`` with
non-ideal encoders).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from adcc.types import observation_fields

#: Core signals (the contract of ``timeseries.npz``): shape, unit, meaning.
SIGNALS = {
    "t": ("(N,)", "s", "time"),
    "q": ("(N, n)", "rad", "joint positions"),
    "qdot": ("(N, n)", "rad/s", "joint velocities q̇"),
    "q_d": ("(N, n)", "rad", "desired joint positions"),
    "qdot_d": ("(N, n)", "rad/s", "desired joint velocities q̇_d"),
    "tau": ("(N, n)", "N·m", "commanded torque τ"),
    "tau_applied": ("(N, n)", "N·m", "torque the drives applied (after the actuator limits)"),
    "f_n": ("(N,)", "N", "normal contact force magnitude k_f·max(δ, 0)"),
    "f_nd": ("(N,)", "N", "wanted normal force"),
    "delta": ("(N,)", "m", "contact depth δ (negative: no contact)"),
    "x_c": ("(N, k)", "m", "surface coordinates of the tool"),
    "x_cd": ("(N, k)", "m", "wanted surface coordinates"),
    "contact_force": ("(N, 3)", "N", "force of the surface on the tool, world frame"),
    "position": ("(N, 3)", "m", "tool position, world frame"),
    "depth_d": ("(N,)", "m", "desired depth δ_d of the reference"),
}

#: Statuses of a run (``metrics.json`` ``status``).
STATUSES = ("ok", "diverged", "stalled")


@dataclass(frozen=True)
class RunRecord:
    """Recorded signals of one run, all sampled at the control (record) instants t_k.

    Attributes are the arrays listed in :data:`SIGNALS`; ``signals`` holds each part's own
    signals under ``namespace.name`` with their units in ``units``; ``info`` holds scalars
    (wall time, mode, backend, counts). ``status`` is ``"ok"`` or ``"diverged"`` (then
    ``reason`` says why and ``stop_time`` [s] when; the arrays end there).
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    q_d: np.ndarray
    qdot_d: np.ndarray
    tau: np.ndarray
    tau_applied: np.ndarray
    f_n: np.ndarray
    f_nd: np.ndarray
    delta: np.ndarray
    x_c: np.ndarray
    x_cd: np.ndarray
    contact_force: np.ndarray
    position: np.ndarray
    depth_d: np.ndarray
    signals: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    status: str = "ok"
    reason: str | None = None
    stop_time: float | None = None

    NAMES = tuple(SIGNALS)

    def arrays(self) -> dict[str, np.ndarray]:
        """All signals by their npz name (core ones first, then the namespaced ones)."""
        out = {k: getattr(self, k) for k in self.NAMES}
        out.update(self.signals)
        return out

    def all_units(self) -> dict[str, str]:
        """Unit of every signal of :meth:`arrays` (``units.json``)."""
        out = {k: v[1] for k, v in SIGNALS.items()}
        out.update(self.units)
        return out

    def signal(self, name: str) -> np.ndarray | None:
        """A namespaced signal, or None if the run has none of that name."""
        return self.signals.get(name)


def read_record(path: str | Path) -> RunRecord:
    """The record a run folder's ``timeseries.npz`` holds (its status is not in it: ``ok``).

    Raises:
        ConfigError: The file is missing, not an npz, or lacks a core signal (named).
    """
    from adcc.exceptions import ConfigError

    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError) as err:
        raise ConfigError("timeseries.npz", str(path), "a timeseries.npz written by adcc run",
                          hint=next(iter(str(err).splitlines()), None)) from None  # fmt: skip
    missing = [k for k in SIGNALS if k not in arrays]
    if missing:
        raise ConfigError("timeseries.npz", str(path), "a timeseries.npz written by adcc run",
                          hint=f"it has no {missing[0]!r} signal")  # fmt: skip
    core = {k: arrays.pop(k) for k in SIGNALS}
    return RunRecord(**core, signals=arrays)


def build_record(
    t: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    tau: np.ndarray,
    tau_applied: np.ndarray,
    n: int,
    coordinate_index: ArrayLike,
    signals: dict[str, np.ndarray],
    units: dict[str, str],
    info: dict,
    status: str = "ok",
    reason: str | None = None,
    stop_time: float | None = None,
) -> RunRecord:
    """A :class:`RunRecord` from the flat records of the loop (layouts of :mod:`adcc.types`).

    Args:
        t: (N,) [s]. obs: (N, 3n+20) true Observations. ref: (N, 2n+4) References.
        tau: (N, n) commanded [N·m]. tau_applied: (N, n) applied by the drives [N·m].
        n: joints. coordinate_index: which surface coordinates form x_c.
        signals, units: The parts' namespaced signals and their units.
        info: Scalars. status, reason, stop_time: How the run ended.
    """
    ci = np.asarray(coordinate_index)
    o = observation_fields(n)
    x_c = cast(slice, o["x_c"])
    xc = np.arange(x_c.start, x_c.stop)[ci]
    # views into the loop's records where a slice gives one (the records are fresh per run
    # and nothing else holds them: a copy would cost more than the metrics)
    return RunRecord(
        t=t, q=obs[:, o["q"]], qdot=obs[:, o["qdot"]],
        q_d=ref[:, :n], qdot_d=ref[:, n : 2 * n], tau=tau,
        tau_applied=np.asarray(tau_applied, dtype=float).reshape(tau.shape),
        f_n=obs[:, o["f_n"]], f_nd=ref[:, 2 * n + 2],
        delta=obs[:, o["depth"]], x_c=obs[:, xc],
        x_cd=ref[:, 2 * n + ci], contact_force=obs[:, o["force"]],
        position=obs[:, o["position"]], depth_d=ref[:, 2 * n + 3],
        signals=signals, units=units, info=info, status=status, reason=reason,
        stop_time=stop_time,
    )  # fmt: skip

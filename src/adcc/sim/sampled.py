"""Sampled-data simulation: a digital controller with zero-order hold on a continuous plant.

Per control period T = 1/control_rate the compiled loop (:mod:`adcc.sim.loop`) reads the
sensors at t_k, asks the reference source and the controller, and holds τ_k while the engine
integrates n = T / physics_dt fixed steps (RK4 by default). T must be an integer multiple of
physics_dt (:func:`~adcc.sim.integrators.compute_n_steps`). The loop runs in chunks, so that
progress can be reported between them.
"""

from __future__ import annotations

import contextlib
import itertools
import signal
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc.exceptions import ConfigError
from adcc.sim.integrators import compute_n_steps
from adcc.sim.loop import STATUS_REASONS, compiled_loop
from adcc.sim.record import RunRecord, build_record
from adcc.types import observation_fields, observation_size, reference_size

if TYPE_CHECKING:
    from adcc.controllers import Controller
    from adcc.engines.base import Engine
    from adcc.parts import Part
    from adcc.planning.base import ReferenceSource
    from adcc.sensors.suite import SensorSuite


def check_sizes(engine: Engine, *parts: Controller | ReferenceSource | SensorSuite) -> None:
    """Refuse parts built for another number of joints than the engine's arm.

    The compiled laws index their arrays by n without bounds checks, so a mismatch must stop
    here.
    """
    for part in parts:
        if part.n != engine.n:
            raise ConfigError(type(part).__name__, f"{part.n} joints",
                              f"{engine.n} joints, as the engine's arm")  # fmt: skip


def prefixed_signals(part: Part, flat: np.ndarray) -> tuple[dict, dict]:
    """A part's signals and units under its namespace (``namespace.name``)."""
    sig = {f"{part.namespace}.{k}": v for k, v in part.split_signals(flat).items()}
    units = {f"{part.namespace}.{k}": part.signal_units.get(k, "") for k in part.signal_shapes()}
    return sig, units


@contextlib.contextmanager
def _interrupt_between_chunks():
    """Ctrl-C (SIGINT) during the run takes effect between two chunks of the compiled loop.

    A KeyboardInterrupt raised while numba's dispatcher prepares a call (it resolves the laws'
    first-class function addresses) surfaces as an unrelated TypeError; so, in the main thread
    and where SIGINT is not ignored, the signal only sets a flag, which the caller checks after
    each chunk. Yields the flag (call it; ``ignored``: SIGINT is not this run's to handle).
    """
    hit: list[int] = []

    class _Flag:
        ignored = False

        def __call__(self) -> bool:
            return bool(hit)

    flag = _Flag()
    main = threading.current_thread() is threading.main_thread()
    old = signal.getsignal(signal.SIGINT) if main else None
    if not main or old in (signal.SIG_IGN, None):
        flag.ignored = True
        yield flag
        return
    signal.signal(signal.SIGINT, lambda signum, frame: hit.append(signum))
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, old)


def simulate_sampled(
    engine: Engine,
    controller: Controller,
    reference: ReferenceSource,
    sensors: SensorSuite,
    duration: float,
    control_rate: float,
    physics_dt: float,
    q0: np.ndarray,
    coordinate_index: ArrayLike,
    v0: np.ndarray | None = None,
    v_max: np.ndarray | None = None,
    progress: Callable[[float], None] | None = None,
    chunks: int | None = None,
) -> RunRecord:
    """Run the sampled loop for ``duration`` seconds.

    Args:
        engine: The plant (:class:`~adcc.engines.base.Engine`).
        controller: The controller (:class:`~adcc.controllers.Controller`), reset here.
        reference: The reference source (:class:`~adcc.planning.base.ReferenceSource`), reset
            here.
        sensors: The sensors (:class:`~adcc.sensors.suite.SensorSuite`), reset here.
        duration: Simulated time [s].
        control_rate: Controller rate [Hz].
        physics_dt: Integrator step [s], a divisor of 1/control_rate.
        q0: Initial joint positions (n,) [rad].
        coordinate_index: Which surface coordinates form the recorded x_c.
        v0: Initial joint velocities (n,) [rad/s]; zeros by default.
        v_max: Joint speeds (n,) [rad/s] beyond which the run is stopped as diverged
            (default 100 rad/s: no arm moves that fast).
        progress: Called with the completed fraction between chunks.
        chunks: Number of chunks the run is cut into for progress reports and Ctrl-C
            (default: 10; 1 without a progress callback where SIGINT is ignored or not ours,
            e.g. in a sweep's worker). Each call of the compiled loop from Python costs
            about 0.2 ms (numba resolves the five first-class functions), so a few chunks are
            cheap and many are not.

    Returns:
        The record at the control instants t_k = k T; ``status`` is ``"diverged"`` (with the
        reason and the time) if the loop stopped early.
    """
    check_sizes(engine, controller, reference, sensors)
    T = 1.0 / control_rate
    n_sub = compute_n_steps(T, physics_dt)
    h = T / n_sub
    N = round(duration * control_rate)
    n = engine.n
    t_k = np.arange(N) * T
    controller.reset()
    reference.reset()
    sensors.reset()
    engine.reset(q0, v0)
    rows = np.ascontiguousarray(reference.compute_rows(t_k), dtype=np.float64)
    noise = sensors.draw_noise(N)
    vmax = np.full(n, 100.0) if v_max is None else np.ascontiguousarray(v_max, dtype=float)
    # the loop writes every entry of these three rows before it may stop (the rows it keeps,
    # m below): no zeroing (about 5 MB per 10 s run at 1 kHz); the parts' own signals are
    # zeroed (a part need not write each of them in each period)
    rec_obs = np.empty((N, observation_size(n)))
    rec_ref = np.empty((N, reference_size(n)))
    rec_tau = np.empty((N, n))
    rec_c = np.zeros((N, controller.signal_size))
    rec_r = np.zeros((N, reference.signal_size))
    rec_s = np.zeros((N, sensors.signal_size))
    status = np.zeros(2)
    loop = compiled_loop()
    laws = (*controller.laws(), reference.step_kernel.dispatcher,
            sensors.step_kernel.dispatcher, engine.step_kernel.dispatcher,
            engine.observe_kernel.dispatcher)  # fmt: skip
    wall0 = time.perf_counter()
    done = 0
    with _interrupt_between_chunks() as interrupted:
        if chunks is None:  # progress and a deferred Ctrl-C act between chunks
            chunks = 1 if progress is None and interrupted.ignored else 10
        bounds = np.linspace(0, N, min(chunks, N) + 1).astype(int)
        for k0, k1 in itertools.pairwise(bounds):
            done = loop(*laws, controller.params, controller.state, reference.params,
                        reference.state, rows, sensors.params, sensors.state, noise,
                        engine.params, engine.state, engine.workspace, T, h, n_sub, vmax,
                        int(k0), int(k1), rec_obs, rec_ref, rec_tau, rec_c, rec_r, rec_s,
                        status)  # fmt: skip
            if interrupted():
                raise KeyboardInterrupt
            if status[0] != 0:
                break
            if progress is not None:
                progress(k1 / N)
    wall = time.perf_counter() - wall0
    records = (t_k, rec_obs, rec_ref, rec_tau, rec_c, rec_r, rec_s)
    return _finish(engine, controller, reference, sensors, records, done, status, T, duration,
                   control_rate, h, wall, coordinate_index)  # fmt: skip


def _finish(
    engine: Engine,
    controller: Controller,
    reference: ReferenceSource,
    sensors: SensorSuite,
    records: tuple[np.ndarray, ...],
    done: int,
    status: np.ndarray,
    T: float,
    duration: float,
    control_rate: float,
    h: float,
    wall: float,
    coordinate_index: ArrayLike,
) -> RunRecord:
    """The :class:`RunRecord` of a finished (or stopped) loop: the kept rows, the torque the
    drives applied, the parts' signals under their namespaces and the run's info."""
    t_k, rec_obs, rec_ref, rec_tau, rec_c, rec_r, rec_s = records
    n = engine.n
    code = int(status[0])
    m = done if code else t_k.size
    # the torque the drives applied in period k is what they report at k + 1
    last = np.zeros(observation_size(n))
    engine.observe_kernel(engine.params, engine.state, engine.workspace, float(m * T), last)
    torque = observation_fields(n)["torque"]
    applied = np.vstack([rec_obs[1:m, torque], last[None, torque]])
    signals, units = {}, {}
    for part, flat in ((controller, rec_c), (reference, rec_r), (sensors, rec_s)):
        s, u = prefixed_signals(part, flat[:m])
        signals.update(s)
        units.update(u)
    simulated = float(status[1]) if code else duration
    info = {"mode": "sampled", "wall_time": wall, "duration": simulated,
            "control_rate": control_rate, "physics_dt": h,
            "integrator": getattr(engine, "integrator", None),
            "backend": "compiled", "dynamics": dynamics.backend()}  # fmt: skip
    info.update(reference.info())
    limit = getattr(engine, "torque_limit", None)
    if limit is not None:
        info["torque_limit"] = np.asarray(limit, dtype=float).tolist()
    return build_record(
        t_k[:m], rec_obs[:m], rec_ref[:m], rec_tau[:m], applied, n, coordinate_index, signals,
        units, info, status="diverged" if code else "ok",
        reason=STATUS_REASONS.get(code) if code else None,
        stop_time=float(status[1]) if code else None,
    )  # fmt: skip

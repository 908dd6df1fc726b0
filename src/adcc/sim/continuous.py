"""Continuous-time simulation: plant, controller and reference states integrated as one ODE.

This is the setting of Theorems 3.1/3.2: the controller acts continuously, ε_i(t) decays as in
(3.14), and the closed loop becomes stiff as ε_i shrinks (the boundary-layer gain ρ̂²/ε grows
without bound), so a stiff-capable implicit solver is used (Radau IIA by default; BDF and
LSODA are available). The state is y = [q, q̇, controller state, reference state]; its
right-hand side and Jacobian are one compiled function (:mod:`adcc.sim.closed_loop`) of the
same compiled laws as the sampled loop; Python only gives it the reference source's row at t
(the open-loop task values, as the sampled loop's precomputed rows). The sensors are ideal.

A reference source's discrete state (the generator's no-contact latch) is not integrated: it
changes where one of the source's guards crosses zero (contact starts or ends, the wanted
force goes), which the solver finds as a terminal event; the source updates its state there
(:meth:`~adcc.planning.base.ReferenceSource.cross_guard`) and the integration restarts from
that point. So the generator's hold engages in continuous mode as in the sampled loop.

The solve runs in chunks: progress is reported between them, and a chunk that fails (a
non-finite state, a solver failure) ends the run as ``"diverged"`` with what was recorded.
"""

from __future__ import annotations

import functools
import itertools
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc.exceptions import AdccError, SimulationError
from adcc.signatures import (
    CONTROL_DERIVATIVE,
    CONTROL_OUTPUT,
    ENGINE_ACCELERATION,
    ENGINE_OBSERVE,
    NO_DERIVATIVE,
    REFERENCE_RATE,
)
from adcc.sim.closed_loop import bind_laws, compiled_closed_loop
from adcc.sim.record import RunRecord, build_record
from adcc.sim.sampled import check_sizes, prefixed_signals
from adcc.types import observation_size, reference_size

if TYPE_CHECKING:
    from adcc.controllers import Controller
    from adcc.engines.base import Engine
    from adcc.planning.base import ReferenceSource

#: At most this many guard crossings per chunk (beyond: the run is stopped as chattering).
MAX_CROSSINGS = 1000
#: The solver's error on q and q̇ is held below this fraction of the law's narrowest smooth piece
#: (:meth:`~adcc.controllers.Controller.continuous_resolution`; measured, bench_continuous).
RESOLUTION_FRACTION = 0.05
#: The smallest relative tolerance a solver is given (SciPy's floor, 100 machine epsilons).
RTOL_FLOOR = 100 * float(np.finfo(float).eps)


#: The reason's start for a solve stopped by its wall-time budget (status ``"stalled"``).
STALLED = "the solver ran past simulation.max_wall_time"


class OutOfTime(Exception):
    """The solve ran past its wall-time budget (raised inside SciPy's solver, caught here)."""


def _status(reason: str | None) -> str:
    """The record's status of a solve that stopped for ``reason`` (None: it did not)."""
    if reason is None:
        return "ok"
    return "stalled" if reason.startswith(STALLED) else "diverged"


class ClosedLoopODE:
    """The closed loop as an ODE for SciPy: y0, ẏ, ∂ẏ/∂y and the guards' events.

    The parts are reset and y0 = [q0, v0, controller state, reference state] is built, with
    the reference source's discrete state at t0 (:meth:`ReferenceSource.start_continuous`).
    :meth:`rhs` and :meth:`jac` are the one compiled function of :mod:`adcc.sim.closed_loop`;
    after a call, :attr:`obs`, :attr:`ref`, :attr:`tau` and :attr:`sig` hold the Observation,
    the Reference, τ and the controller's signals at that y.

    Args:
        engine, controller, reference, q0, v0: As in :func:`simulate_continuous`.
    """

    def __init__(self, engine, controller, reference, q0, v0=None):
        check_sizes(engine, controller, reference)
        self.engine, self.controller, self.reference = engine, controller, reference
        #: perf_counter() time past which :meth:`rhs` raises :class:`OutOfTime` (None: never).
        self.deadline: float | None = None
        n = self.n = engine.n
        controller.reset()
        reference.reset()
        engine.reset(q0, v0)
        v0 = np.zeros(n) if v0 is None else np.asarray(v0, float)
        self.obs = np.zeros(observation_size(n))
        self.ref = np.zeros(reference_size(n))
        self.tau = np.zeros(n)
        self.sig = np.zeros(controller.signal_size)
        #: Where the reference state starts in y.
        self.m = 2 * n + controller.state.size
        self.counts = {"rhs": 0, "jac": 0, "crossings": 0}
        self._closed = compiled_closed_loop()
        self._laws = bind_laws(
            (engine.observe_kernel.dispatcher, ENGINE_OBSERVE),
            (engine.acceleration_kernel.dispatcher, ENGINE_ACCELERATION),
            (controller.output_kernel.dispatcher, CONTROL_OUTPUT),
            ((controller.derivative_kernel or NO_DERIVATIVE).dispatcher, CONTROL_DERIVATIVE),
            (reference.rate_kernel.dispatcher, REFERENCE_RATE),
        )
        self._ex = engine.state.copy()
        #: The reference state's work copy (what the rate law counted at the last call).
        self.rs = reference.state.copy()
        self._parts = (engine.params, self._ex, engine.workspace, controller.params,
                       controller.state.copy(), reference.params, self.rs)  # fmt: skip
        y0 = np.concatenate([np.asarray(q0, float), v0, controller.state, reference.state])
        reference.start_continuous(self.observe(0.0, y0), self.row(0.0))
        y0[self.m :] = reference.state
        self.y0 = y0
        self._f = np.zeros((1, y0.size))
        self._j = np.zeros((y0.size, y0.size))

    def row(self, t: float) -> np.ndarray:
        """The reference source's row at t [s] (its open-loop task values)."""
        return np.ascontiguousarray(self.reference.compute_rows(np.array([float(t)]))[0])

    def evaluate(self, t: float, y: np.ndarray, out: np.ndarray) -> np.ndarray:
        """ẏ into out (1, M) or ∂ẏ/∂y into out (M, M) at (t, y); obs, ref, τ, sig at y.

        Raises:
            SimulationError: A law failed.
        """
        code = self._closed(*self._laws, *self._parts, self.row(t), float(t),
                            np.ascontiguousarray(y, dtype=float), self.obs, self.ref, self.tau,
                            self.sig, out)  # fmt: skip
        if code != 0:
            raise SimulationError(f"t = {float(t):.4f} s: a law failed (code {code})")
        return out

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """ẏ at (t, y); raises :class:`OutOfTime` past :attr:`deadline` (checked every 64th)."""
        self.counts["rhs"] += 1
        if self.deadline is not None and self.counts["rhs"] % 64 == 0:
            if time.perf_counter() > self.deadline:
                raise OutOfTime(f"at t = {t:.6g} s after {self.counts['rhs']:,} right-hand sides")
        return self.evaluate(t, y, self._f)[0].copy()

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        """∂ẏ/∂y at (t, y) (:mod:`adcc.sim.closed_loop`)."""
        self.counts["jac"] += 1
        return self.evaluate(t, y, self._j).copy()

    def resolution(self, t: float, y: np.ndarray, horizon: float) -> tuple | None:
        """The controller's :meth:`~adcc.controllers.Controller.continuous_resolution` at (t, y)."""
        self.evaluate(t, y, np.zeros((1, y.size)))
        return self.controller.continuous_resolution(
            np.asarray(y[2 * self.n : self.m], dtype=float), self.sig, horizon
        )

    def observe(self, t: float, y: np.ndarray) -> np.ndarray:
        """The true flat Observation at (t, y) (into :attr:`obs`)."""
        self._ex[: 2 * self.n] = y[: 2 * self.n]
        self.engine.observe_kernel(self.engine.params, self._ex, self.engine.workspace,
                                   float(t), self.obs)  # fmt: skip
        return self.obs

    def events(self) -> list:
        """The solver's terminal events for the source's guards in its present state."""
        _, dirs = self.reference.guards(self.obs, self.row(0.0))
        evs = []
        for i, d in enumerate(dirs):
            if d == 0.0:
                continue

            def g(t: float, y: np.ndarray, i: int = i) -> float:
                return float(self.reference.guards(self.observe(t, y), self.row(t))[0][i])

            event: Any = g  # solve_ivp reads these attributes of an event function
            event.terminal, event.direction, event.index = True, float(d), i
            evs.append(g)
        return evs

    def cross(self, g: Any, t: float, y: np.ndarray) -> np.ndarray:
        """y after the guard of event g crossed at t: the source's state updated."""
        y = np.array(y, dtype=float)
        self.reference.state[:] = y[self.m :]
        self.reference.cross_guard(g.index, self.observe(t, y), self.row(t))
        y[self.m :] = self.reference.state
        self.counts["crossings"] += 1
        return y


def joint_tolerances(
    y: np.ndarray, n: int, rtol: float, atol: float, resolution: tuple | None
) -> tuple[Any, Any]:
    """The solver's (rtol, atol) for y = [q, q̇, …]: per component where the law needs it.

    The closed loop is only piecewise smooth where the law has a kink (the boundary layer's edge
    of (3.13), half-width ε_eff/ρ̂ in q, which (3.14) shrinks towards 0). A step whose error on
    z = e1 + γ e2 exceeds that width leaves the layer, and the solver must then cross the kink
    again, where its Newton iteration does not converge: it cuts the step to 10⁻¹¹ s and
    stalls (``benchmarks/bench_continuous.py``). So the error on q_i and q̇_i is held below
    :data:`RESOLUTION_FRACTION` of the joint's widths (relative and absolute, the relative one
    not below :data:`RTOL_FLOOR`). The controller's and the source's states are smooth, and keep
    rtol, atol: what the user reads (the contact force, the joint angles) only gets more
    accurate. Where the widths ask for nothing tighter (or the law has none: ``resolution``
    None), the scalars are returned unchanged.

    Returns:
        rtol, atol: floats, or arrays of y's size.
    """
    if resolution is None:
        return rtol, atol
    wq, wv = (RESOLUTION_FRACTION * np.asarray(w, dtype=float) for w in resolution)
    q, v = np.abs(y[:n]), np.abs(y[n : 2 * n])
    with np.errstate(divide="ignore", invalid="ignore"):
        rq = np.clip(np.where(q > 0.0, wq / q, rtol), RTOL_FLOOR, rtol)
        rv = np.clip(np.where(v > 0.0, wv / v, rtol), RTOL_FLOOR, rtol)
    aq, av = np.minimum(wq, atol), np.minimum(wv, atol)
    if min(rq.min(), rv.min()) >= rtol and min(aq.min(), av.min()) >= atol:
        return rtol, atol
    r, a = np.full(y.size, rtol), np.full(y.size, atol)
    r[:n], r[n : 2 * n], a[:n], a[n : 2 * n] = rq, rv, aq, av
    return r, a


@functools.cache
def _solver_class(method: str) -> Any:
    """SciPy's Radau or BDF, taking a relative tolerance per component (``rtol_vector``).

    SciPy's own classes take one rtol (their Newton tolerance is set from it), but weigh each
    component's error by atol + rtol |y| in their steps, so a vector set after construction
    weighs each component by its own (the Newton tolerance stays that of the scalar rtol).
    """
    from scipy.integrate import BDF, Radau

    base = {"Radau": Radau, "BDF": BDF}[method]

    class PerComponent(base):  # type: ignore[valid-type, misc]
        def __init__(self, *args: Any, rtol_vector: np.ndarray | None = None, **kw: Any):
            super().__init__(*args, **kw)
            if rtol_vector is not None:
                self.rtol = np.asarray(rtol_vector, dtype=float)

    PerComponent.__name__ = f"{method}PerComponent"
    return PerComponent


def simulate_continuous(
    engine: Engine,
    controller: Controller,
    reference: ReferenceSource,
    duration: float,
    record_rate: float,
    q0: np.ndarray,
    coordinate_index: ArrayLike,
    v0: np.ndarray | None = None,
    v_max: np.ndarray | None = None,
    method: str = "Radau",
    rtol: float = 1e-7,
    atol: float = 1e-9,
    max_step: float = 0.01,
    progress: Callable[[float], None] | None = None,
    chunks: int = 10,
    max_wall_time: float | None = None,
) -> RunRecord:
    """Integrate the closed loop as one ODE and record it at ``record_rate``.

    Args:
        engine, controller, reference, duration, q0, coordinate_index, v0, v_max, progress:
            As in :func:`adcc.sim.sampled.simulate_sampled`.
        record_rate: Rate of the recorded samples [Hz].
        method: solve_ivp method ("Radau", "BDF", "LSODA").
        rtol, atol: Solver tolerances.
        max_step: Largest solver step [s].
        chunks: Number of solver calls the run is cut into.
        max_wall_time: The most wall time [s] the solve may take (None: no limit); past it
            the run stops with status ``"stalled"`` and what was recorded.
    """
    ode = ClosedLoopODE(engine, controller, reference, q0, v0)
    if max_wall_time is not None:
        ode.deadline = time.perf_counter() + max_wall_time
    vmax = np.full(ode.n, 100.0) if v_max is None else np.asarray(v_max, float)
    use_jac = method in ("Radau", "BDF")
    solver = {"method": method, "rtol": rtol, "atol": atol, "max_step": max_step,
              "jac": ode.jac if use_jac else None}  # fmt: skip
    N = round(duration * record_rate)
    t_eval = np.arange(N) / record_rate
    t_end = t_eval[-1] if N > 1 else duration
    bounds = np.linspace(0.0, t_end, min(chunks, max(N - 1, 1)) + 1)
    wall0 = time.perf_counter()
    Y, t_rec, reason, stop = _integrate(ode, t_eval, bounds, solver, vmax, duration, progress)
    wall = time.perf_counter() - wall0
    keep = np.isfinite(Y).all(axis=1)
    if not keep.all():
        first = int(np.argmin(keep))
        Y, t_rec = Y[:first], t_rec[:first]
        reason = reason or "the state became non-finite"
    rec_obs, rec_ref, rec_tau, rec_applied, signals, units = _record(ode, Y, t_rec)
    if progress is not None and reason is None:
        progress(1.0)
    simulated = float(t_rec[-1]) if reason and t_rec.size else duration
    info = {"mode": "continuous", "wall_time": wall, "duration": simulated, "method": method,
            "rhs_evaluations": ode.counts["rhs"], "jacobian_evaluations": ode.counts["jac"],
            "guard_crossings": ode.counts["crossings"],
            "compiled_jacobian": use_jac, "record_rate": record_rate,
            "backend": "compiled laws, scipy solver", "dynamics": dynamics.backend()}  # fmt: skip
    info.update(reference.info())
    limit = getattr(engine, "torque_limit", None)
    if limit is not None:
        info["torque_limit"] = np.asarray(limit, dtype=float).tolist()
    return build_record(t_rec, rec_obs, rec_ref, rec_tau, rec_applied, ode.n, coordinate_index,
                        signals, units, info, status=_status(reason),
                        reason=reason, stop_time=stop)  # fmt: skip


def _integrate(
    ode: ClosedLoopODE,
    t_eval: np.ndarray,
    bounds: np.ndarray,
    solver: dict[str, Any],
    vmax: np.ndarray,
    duration: float,
    progress: Callable[[float], None] | None,
) -> tuple[np.ndarray, np.ndarray, str | None, float | None]:
    """The solve, chunk by chunk between ``bounds``: the states at ``t_eval`` and their times.

    Returns:
        Y (K, M), t (K,) (the samples recorded before a stop), the reason the run stopped (None:
        it did not) and the time [s] it stopped at.
    """
    n = ode.n
    ys, ts = [ode.y0[None, :]], [np.zeros(1)]
    reason, stop = None, None
    y = ode.y0
    for ta, tb in itertools.pairwise(bounds):
        sel = t_eval[(t_eval > ta) & (t_eval <= tb)]
        y, reason, stop = _solve_chunk(ode, y, float(ta), float(tb), sel, solver, ys, ts)
        if reason is not None:
            break
        if not np.isfinite(y).all():
            reason, stop = "the state became non-finite", float(tb)
            break
        if (np.abs(y[n : 2 * n]) > vmax).any():
            reason, stop = "a joint speed ran away (beyond its bound)", float(tb)
            break
        if progress is not None:
            progress(min(tb / duration, 1.0))
    return np.concatenate(ys), np.concatenate(ts), reason, stop


def _solve_chunk(
    ode: ClosedLoopODE,
    y: np.ndarray,
    ta: float,
    tb: float,
    sel: np.ndarray,
    solver: dict[str, Any],
    ys: list[np.ndarray],
    ts: list[np.ndarray],
) -> tuple[np.ndarray, str | None, float | None]:
    """One chunk from (ta, y) to tb, restarted where a guard crosses; samples at sel into ys, ts.

    Returns:
        y at tb (or where the chunk stopped), the reason it stopped (None: it did not), the time
        [s] it stopped at.
    """
    from scipy.integrate import solve_ivp

    method = solver["method"]
    t0 = ta
    crossings = 0
    while True:
        todo = sel[sel > t0]
        extra = todo.size == 0 or todo[-1] < tb  # the chunk's end, to restart from exactly tb
        te = np.append(todo, tb) if extra else todo
        evs = ode.events()
        try:
            options = _chunk_options(ode, solver, t0, tb, y)
            sol = solve_ivp(ode.rhs, (t0, tb), y, t_eval=te, events=evs or None, **options)
        except (AdccError, ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            return y, f"the {method} solver failed: {err}", float(t0)
        except OutOfTime as late:
            return y, f"{STALLED}: {late}", float(t0)
        sol_t, sol_y = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float)
        sol_y = sol_y.reshape(y.size, -1)
        k = int(np.count_nonzero(np.isin(sol_t, todo)))
        if k:
            ys.append(sol_y[:, :k].T)
            ts.append(sol_t[:k])
        if sol.status == 1:  # a guard crossed: the source's state changes, then go on
            hit = next(j for j, g in enumerate(evs) if len(sol.t_events[j]))
            t0 = float(sol.t_events[hit][0])
            y = ode.cross(evs[hit], t0, sol.y_events[hit][0])
            crossings += 1
            if crossings > MAX_CROSSINGS:
                return y, "the contact guards chattered (too many crossings)", t0
            continue
        if not sol.success:
            stop = float(sol_t[-1]) if sol_t.size else float(t0)
            return y, f"the {method} solver failed: {sol.message}", stop
        return sol_y[:, -1], None, None


def _chunk_options(
    ode: ClosedLoopODE, solver: dict[str, Any], t0: float, tb: float, y: np.ndarray
) -> dict[str, Any]:
    """solve_ivp's options from (t0, y) to tb: the tolerances of :func:`joint_tolerances`."""
    rtol, atol = joint_tolerances(y, ode.n, solver["rtol"], solver["atol"],
                                  ode.resolution(t0, y, tb - t0))  # fmt: skip
    if np.ndim(rtol) == 0 and np.ndim(atol) == 0:
        return solver
    options = dict(solver, atol=atol)
    if solver["method"] == "LSODA":  # (its rtol is one number: the per-component atol only)
        return options
    options.update(method=_solver_class(solver["method"]), rtol=solver["rtol"], rtol_vector=rtol)
    return options


def _record(
    ode: ClosedLoopODE, Y: np.ndarray, t_rec: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict, dict]:
    """The recorded Observation, Reference, τ, applied τ and the parts' signals at (t_rec, Y).

    The source's event counters count at the recorded instants, not at the solver's stages; the
    reference source is left in its state at the last sample.
    """
    engine, controller, reference = ode.engine, ode.controller, ode.reference
    n, m = ode.n, ode.m
    n_rec = t_rec.size
    rec_obs = np.zeros((n_rec, observation_size(n)))
    rec_ref = np.zeros((n_rec, reference_size(n)))
    rec_tau = np.zeros((n_rec, n))
    rec_applied = np.zeros((n_rec, n))
    rec_c = np.zeros((n_rec, controller.signal_size))
    rec_r = np.zeros((n_rec, reference.signal_size))
    counters = reference.event_entries
    carried = reference.compute_initial_state()[counters]
    for k in range(n_rec):
        yk = Y[k].copy()
        yk[m:][counters] = carried
        ode.evaluate(t_rec[k], yk, np.zeros((1, yk.size)))
        carried = ode.rs[counters].copy()
        rec_obs[k], rec_ref[k], rec_tau[k], rec_c[k] = ode.obs, ode.ref, ode.tau, ode.sig
        rec_applied[k] = engine.compute_applied_torque(ode.tau)
        if reference.signal_size:
            reference.state[:] = yk[m:]
            rec_r[k] = reference.compute_signals(t_rec[k], ode.obs)
    if n_rec:
        reference.state[:] = Y[-1, m:]
    reference.state[counters] = carried
    signals, units = {}, {}
    for part, flat in ((controller, rec_c), (reference, rec_r)):
        part_signals, part_units = prefixed_signals(part, flat)
        signals.update(part_signals)
        units.update(part_units)
    return rec_obs, rec_ref, rec_tau, rec_applied, signals, units

"""Continuous-time simulation: plant, controller and reference states integrated as one ODE.

This is the setting of Theorems 3.1/3.2: the controller acts continuously, ε_i(t) decays as in
(3.14), and the closed loop becomes stiff as ε_i shrinks (the boundary-layer gain ρ̂²/ε grows
without bound), so a stiff-capable implicit solver is used (Radau IIA by default; BDF and
LSODA are available). The state is x = [q, q̇, controller state, reference state]; the
right-hand side evaluates the same compiled laws as the sampled loop (the controller's output
and state derivative, the engine's acceleration). The sensors are ideal.

The solve runs in chunks: progress is reported between them, and a chunk that fails (a
non-finite state, a solver failure) ends the run as ``"diverged"`` with what was recorded.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc._jit import kernel
from adcc.exceptions import AdccError
from adcc.signatures import CONTROL_DERIVATIVE
from adcc.sim.closed_loop import compiled_closed_loop
from adcc.sim.record import RunRecord, build_record
from adcc.sim.sampled import check_sizes, prefixed_signals
from adcc.types import observation_size, reference_size

if TYPE_CHECKING:
    from adcc.controllers import Controller
    from adcc.engines.base import Engine
    from adcc.planning.base import ReferenceSource


@kernel(CONTROL_DERIVATIVE)
def _no_derivative(p, s, obs, ref, ds):
    """A controller without a state has no derivative."""
    return 0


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
    """
    from scipy.integrate import solve_ivp

    check_sizes(engine, controller, reference)
    n = engine.n
    controller.reset()
    reference.reset()
    engine.reset(q0, v0)
    nc = controller.state.size
    v0 = np.zeros(n) if v0 is None else np.asarray(v0, float)
    vmax = np.full(n, 100.0) if v_max is None else np.asarray(v_max, float)
    y0 = np.concatenate([np.asarray(q0, float), v0, controller.state, reference.state])
    obs = np.zeros(observation_size(n))
    tau = np.zeros(n)
    sig = np.zeros(controller.signal_size)
    m = 2 * n + nc
    jac_out = np.zeros((m, m))
    counts = {"rhs": 0, "jac": 0}
    closed = compiled_closed_loop()
    laws = (engine.observe_kernel.dispatcher, engine.acceleration_kernel.dispatcher,
            controller.output_kernel.dispatcher,
            (controller.derivative_kernel or _no_derivative).dispatcher)  # fmt: skip
    ex = engine.state.copy()
    cs = controller.state.copy()

    def evaluate(t, y):
        """Observation, Reference and torque at (t, y), for the record and the reference."""
        engine.state[: 2 * n] = y[: 2 * n]
        controller.state[:] = y[2 * n : m]
        reference.state[:] = y[m:]
        engine.observe_kernel(engine.params, engine.state, engine.workspace, float(t), obs)
        ref, dr = reference.compute_continuous(t, obs)
        controller.output_kernel(controller.params, controller.state, obs, ref, tau, sig)
        return ref, dr

    qdd = np.zeros(n)
    ds = np.zeros(nc)

    def rhs(t, y):
        counts["rhs"] += 1
        ref, dr = evaluate(t, y)
        engine.acceleration_kernel(engine.params, engine.state[:n], engine.state[n : 2 * n], tau,
                                   float(t), engine.workspace, qdd)  # fmt: skip
        if controller.derivative_kernel is not None:
            controller.derivative_kernel(controller.params, controller.state, obs, ref, ds)
        return np.concatenate([y[n : 2 * n], qdd, ds, dr])

    def jac(t, y):
        counts["jac"] += 1
        ref, _ = evaluate(t, y)
        closed(*laws, engine.params, ex, engine.workspace, controller.params, cs, ref, sig,
               float(t), np.ascontiguousarray(y[:m]), jac_out)  # fmt: skip
        return jac_out.copy()

    use_jac = reference.open_loop and method in ("Radau", "BDF")
    N = round(duration * record_rate)
    t_eval = np.arange(N) / record_rate
    t_end = t_eval[-1] if N > 1 else duration
    bounds = np.linspace(0.0, t_end, min(chunks, max(N - 1, 1)) + 1)
    ys, ts = [y0[None, :]], [np.zeros(1)]
    reason, stop = None, None
    wall0 = time.perf_counter()
    y = y0
    for ta, tb in itertools.pairwise(bounds):
        sel = t_eval[(t_eval > ta) & (t_eval <= tb)]
        extra = sel.size == 0 or sel[-1] < tb  # the chunk's end, to restart from exactly tb
        te = np.append(sel, tb) if extra else sel
        try:
            sol = solve_ivp(rhs, (ta, tb), y, method=method, t_eval=te, rtol=rtol, atol=atol,
                            max_step=max_step, jac=jac if use_jac else None)  # fmt: skip
        except (AdccError, ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            reason, stop = f"the {method} solver failed: {err}", float(ta)
            break
        sol_t, sol_y = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float)
        k = min(sol_t.size, sel.size)
        if k:
            ys.append(sol_y.reshape(y.size, -1)[:, :k].T)
            ts.append(sol_t[:k])
        if not sol.success:
            reason = f"the {method} solver failed: {sol.message}"
            stop = float(sol_t[-1]) if sol_t.size else float(ta)
            break
        y = sol_y.reshape(y.size, -1)[:, -1]
        if not np.isfinite(y).all():
            reason, stop = "the state became non-finite", float(tb)
            break
        if (np.abs(y[n : 2 * n]) > vmax).any():
            reason, stop = "a joint speed ran away (beyond its bound)", float(tb)
            break
        if progress is not None:
            progress(min(tb / duration, 1.0))
    wall = time.perf_counter() - wall0
    Y = np.concatenate(ys)
    t_rec = np.concatenate(ts)
    keep = np.isfinite(Y).all(axis=1)
    if not keep.all():
        first = int(np.argmin(keep))
        Y, t_rec = Y[:first], t_rec[:first]
        reason = reason or "the state became non-finite"
    n_rec = t_rec.size
    rec_obs = np.zeros((n_rec, observation_size(n)))
    rec_ref = np.zeros((n_rec, reference_size(n)))
    rec_tau = np.zeros((n_rec, n))
    rec_applied = np.zeros((n_rec, n))
    rec_c = np.zeros((n_rec, controller.signal_size))
    rec_r = np.zeros((n_rec, reference.signal_size))
    for k in range(n_rec):
        ref, _ = evaluate(t_rec[k], Y[k])
        rec_obs[k], rec_ref[k], rec_tau[k], rec_c[k] = obs, ref, tau, sig
        rec_applied[k] = engine.compute_applied_torque(tau)
        if reference.signal_size:
            rec_r[k] = reference.compute_signals(t_rec[k], obs)
    signals: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for part, flat in ((controller, rec_c), (reference, rec_r)):
        part_signals, part_units = prefixed_signals(part, flat)
        signals.update(part_signals)
        units.update(part_units)
    if progress is not None and reason is None:
        progress(1.0)
    simulated = float(t_rec[-1]) if reason and n_rec else duration
    info = {"mode": "continuous", "wall_time": wall, "duration": simulated, "method": method,
            "rhs_evaluations": counts["rhs"], "jacobian_evaluations": counts["jac"],
            "compiled_jacobian": use_jac, "record_rate": record_rate,
            "backend": "compiled laws, scipy solver", "dynamics": dynamics.backend()}  # fmt: skip
    info.update(reference.info())
    limit = getattr(engine, "torque_limit", None)
    if limit is not None:
        info["torque_limit"] = np.asarray(limit, dtype=float).tolist()
    return build_record(t_rec, rec_obs, rec_ref, rec_tau, rec_applied, n, coordinate_index,
                        signals, units, info, status="diverged" if reason else "ok",
                        reason=reason, stop_time=stop)  # fmt: skip

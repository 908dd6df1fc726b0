"""The sampled loop, compiled once for every controller, reference source, sensor and engine.

Per control period T: the engine reports the true Observation at t_k, the sensors turn it into
the sensed one, the reference source gives the Reference, the controller the torque τ_k, which
the engine holds while it integrates n_sub steps of h = T / n_sub. Every part is a compiled law
passed in as a first-class function (:mod:`adcc.signatures`), so this function is compiled
once, cached on disk, and a new controller needs no change here.

The loop stops early, and says why in ``status``, when a part returns a nonzero code, the state
becomes non-finite, or a joint speed exceeds its bound ``v_max`` (a runaway).

When the sensors' input guard flags an input (the sensor law returns ``SENSE_HELD``: a
non-finite or stale force, a rejected encoder sample, :mod:`adcc.sensors.guard`), the reference
source and the controller compute the Reference and τ from the held Observation and their
states are restored afterwards: the generator's depth, the online planner's q_d, the
controller's estimates, integrators and filters are frozen for that period (as the paper's
servo does while its drive saturates), whatever the parts. A reference source with a state is
then in a feed hold: its q_d stands still, so its q̇_d is set to 0 (a source without a state,
the offline plan, goes on along its path).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adcc._jit import Kernel, inline, jit, row
from adcc.signatures import LOOP, SENSE_HELD, step_controller
from adcc.types import observation_size, reference_size

#: Why a run stopped (``status[0]``); 0 = it did not.
STATUS_REASONS = {
    1: "the state became non-finite",
    2: "a joint speed ran away (beyond its bound)",
    3: "the controller returned a non-finite torque",
    4: "the reference became non-finite",
    5: "the controller failed",
    6: "the reference source failed",
    7: "the sensor failed",
    8: "the engine failed",
}


@jit
def _reason(code, default):
    """0 for 0; a part's own code when it names a reason of :data:`STATUS_REASONS`; else the
    part's reason ``default``."""
    return code if 0 <= code <= 8 else default


@inline
def _put(dst, src):
    """dst[i] = src[i] for every i of src."""
    for i in range(src.size):
        dst[i] = src[i]


@jit
def _finite(a):
    for i in range(a.size):
        if not np.isfinite(a[i]):
            return False
    return True


@jit
def _stop(status, code, t, k):
    """Writes why and when the run stopped into ``status``; returns the periods recorded, k."""
    status[0] = code
    status[1] = t
    return k


@jit
def _output_reason(ref, tau):
    """Why the period's outputs stop the run: 4 (non-finite Reference), 3 (torque) or 0."""
    if not _finite(ref):
        return 4
    if not _finite(tau):
        return 3
    return 0


@jit
def _state_reason(ex, v_max, n):
    """Why the engine's new state stops the run: 1 (non-finite), 2 (a runaway joint) or 0."""
    if not _finite(ex):
        return 1
    for i in range(n):
        if abs(ex[n + i]) > v_max[i]:
            return 2
    return 0


def run_loop(
    control_step: Any,
    control_output: Any,
    control_derivative: Any,
    euler: bool,
    reference_step: Any,
    sense: Any,
    engine_step: Any,
    engine_observe: Any,
    cp: np.ndarray,
    cs: np.ndarray,
    rp: np.ndarray,
    rs: np.ndarray,
    rows: np.ndarray,
    sp: np.ndarray,
    ss: np.ndarray,
    noise: np.ndarray,
    ep: np.ndarray,
    ex: np.ndarray,
    ew: np.ndarray,
    T: float,
    h: float,
    n_sub: int,
    v_max: np.ndarray,
    k0: int,
    k1: int,
    rec_obs: np.ndarray,
    rec_ref: np.ndarray,
    rec_tau: np.ndarray,
    rec_c: np.ndarray,
    rec_r: np.ndarray,
    rec_s: np.ndarray,
    status: np.ndarray,
) -> int:
    """Run control periods k0 … k1−1; returns the number of periods recorded.

    Args:
        control_step, control_output, control_derivative: The controller's compiled laws.
        euler: True if the controller has no step law of its own: a period is its output and
            an explicit Euler step of its derivative (:func:`adcc.signatures.step_controller`).
        reference_step, sense, engine_step, engine_observe: The other parts' compiled laws.
        cp, cs: Controller parameters and state.
        rp, rs, rows: Reference source parameters, state, and its precomputed rows (N, m).
        sp, ss, noise: Sensor parameters, state, and its pre-drawn noise (N, m).
        ep, ex, ew: Engine parameters, state [q, q̇], workspace.
        T: Control period [s]; h: physics step [s]; n_sub: physics steps per period.
        v_max: Bound on |q̇_i| (n,) [rad/s] beyond which the run is stopped as a runaway.
        k0, k1: Periods to run.
        rec_obs, rec_ref, rec_tau: (N, ·) records of the true Observation, the Reference, τ.
        rec_c, rec_r, rec_s: (N, ·) records of the parts' own signals.
        status: (2,) output: [reason code (0: none), time [s]].
    """
    n = int(ep[0])
    obs_true = np.zeros(observation_size(n))
    obs = np.zeros(observation_size(n))
    ref = np.zeros(reference_size(n))
    tau = np.zeros(n)
    held_state = np.empty(cs.size)
    held_ref = np.empty(rs.size)
    ds = np.empty(cs.size)
    for k in range(k0, k1):
        t = k * T
        held = False
        code = _reason(engine_observe(ep, ex, ew, t, obs_true), 8)
        if code == 0:
            code = sense(sp, ss, obs_true, row(noise, k), T, obs, row(rec_s, k))
            held = code == SENSE_HELD
            code = 0 if held else _reason(code, 7)
        if code == 0:
            if held:
                _put(held_ref, rs)
            code = _reason(reference_step(rp, rs, obs, row(rows, k), t, T, ref, row(rec_r, k)), 6)
            if held and rs.size > 0:  # a feed hold: q_d stands still, so q̇_d = 0
                _put(rs, held_ref)
                for i in range(n):
                    ref[n + i] = 0.0
        if code == 0:
            if held:
                _put(held_state, cs)
            code = step_controller(control_step, control_output, control_derivative, euler,
                                   cp, cs, obs, ref, T, tau, row(rec_c, k), ds)  # fmt: skip
            code = _reason(code, 5)
            if held:
                _put(cs, held_state)
        if code != 0:
            return _stop(status, code, t, k)
        _put(row(rec_obs, k), obs_true)
        _put(row(rec_ref, k), ref)
        _put(row(rec_tau, k), tau)
        code = _output_reason(ref, tau)
        if code != 0:
            return _stop(status, code, t, k + 1)
        code = _reason(engine_step(ep, ex, ew, tau, t, h, n_sub), 8)
        if code == 0:
            code = _state_reason(ex, v_max, n)
        if code != 0:
            return _stop(status, code, t + T, k + 1)
    return k1


#: :func:`run_loop` as a :class:`~adcc._jit.Kernel` of :data:`~adcc.signatures.LOOP`.
LOOP_KERNEL = Kernel(LOOP, run_loop)


def compiled_loop() -> Any:
    """The compiled :func:`run_loop` (compiled, or loaded from the cache, on first use)."""
    return LOOP_KERNEL.dispatcher

"""Signatures of the compiled laws that the loop calls (numba first-class function types).

Every part of a run hands the loop its law as a compiled function of one of these types, with
its parameters ``p`` (constant during a run) and its state ``s`` (updated in place) as flat
float64 arrays whose layout only that part knows. Return value: 0 on success, a nonzero code
that the loop reports as the reason it stopped.

* controller step ``(p, s, obs, ref, dt, tau, sig) -> int``: τ for the coming period from the
  sensed Observation and the Reference (layouts in :mod:`adcc.types`), then advance ``s`` by
  ``dt`` [s]; its own signals into ``sig``. A controller whose state follows its derivative
  (or that has none) needs no step of its own: the period is its output, then an explicit
  Euler step of its derivative (:func:`step_controller`, the same for the loop and the Python
  methods).
* controller output ``(p, s, obs, ref, tau, sig) -> int``: τ at the current state, ``s``
  unchanged (continuous mode).
* controller derivative ``(p, s, obs, ref, ds) -> int``: ṡ (continuous mode).
* reference step ``(p, s, obs, row, t, dt, ref, sig) -> int``: the Reference at t from the
  sensed Observation and ``row``, the open-loop task values at t precomputed by the source
  (e.g. f_nd, x_cd); then advance its own state by dt.
* reference rate ``(p, s, obs, row, t, ref, ds) -> int``: the Reference at t and ṡ, the
  derivative of the source's state, ``s`` unchanged but for its event counters (continuous
  mode; entries that are not integrated get 0).
* sensor ``(p, s, obs_true, noise, dt, obs_sensed, sig) -> int``: what the sensors report;
  ``noise`` holds this sample's standard-normal draws (drawn beforehand from the scenario's
  seeded generator). Besides 0 it may return :data:`SENSE_HELD`: an input was flagged by the
  input guard and ``obs_sensed`` holds last good values in its place; the loop then runs the
  controller on it with the controller's state frozen (restored after the step).
* engine step ``(p, x, w, tau, t, h, n_sub) -> int``: integrate the plant state x = [q, q̇, …]
  over n_sub steps of h [s] under the held torque; ``w`` is the engine's workspace.
* engine observe ``(p, x, w, t, obs) -> int``: the true Observation at the state x.
* engine acceleration ``(p, q, v, tau, t, w, qdd) -> int``: q̈ at (q, q̇) under τ
  (continuous mode).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import types

from adcc._jit import F8, F8_2D, Kernel, inline

#: What the sensor law returns when the Observation holds flagged (held) inputs.
SENSE_HELD = -1

_i8 = types.int64
_f8 = types.float64

CONTROL_STEP = _i8(F8, F8, F8, F8, _f8, F8, F8)
CONTROL_OUTPUT = _i8(F8, F8, F8, F8, F8, F8)
CONTROL_DERIVATIVE = _i8(F8, F8, F8, F8, F8)
REFERENCE_STEP = _i8(F8, F8, F8, F8, _f8, _f8, F8, F8)
REFERENCE_RATE = _i8(F8, F8, F8, F8, _f8, F8, F8)
SENSE = _i8(F8, F8, F8, F8, _f8, F8, F8)
ENGINE_STEP = _i8(F8, F8, F8, F8, _f8, _f8, _i8)
ENGINE_OBSERVE = _i8(F8, F8, F8, _f8, F8)
ENGINE_ACCELERATION = _i8(F8, F8, F8, F8, _f8, F8, F8)

#: The loop's own signature (see :func:`adcc.sim.loop.run_loop`).
LOOP = _i8(
    types.FunctionType(CONTROL_STEP),
    types.FunctionType(CONTROL_OUTPUT),
    types.FunctionType(CONTROL_DERIVATIVE),
    types.boolean,  # the controller is stepped by its output and derivative (no step law)
    types.FunctionType(REFERENCE_STEP),
    types.FunctionType(SENSE),
    types.FunctionType(ENGINE_STEP),
    types.FunctionType(ENGINE_OBSERVE),
    F8, F8,  # controller p, s
    F8, F8, F8_2D,  # reference p, s, rows (N, m)
    F8, F8, F8_2D,  # sensor p, s, noise (N, m)
    F8, F8, F8,  # engine p, x, w
    _f8, _f8, _i8, F8,  # T, h, n_sub, v_max (n,)
    _i8, _i8,  # k0, k1
    F8_2D, F8_2D, F8_2D, F8_2D, F8_2D, F8_2D,  # records: obs, ref, tau, controller, ref, sensor
    F8,  # status [code, time]
)  # fmt: skip

#: The continuous mode's right-hand side and Jacobian (see :mod:`adcc.sim.closed_loop`).
CLOSED_LOOP = _i8(
    types.FunctionType(ENGINE_OBSERVE),
    types.FunctionType(ENGINE_ACCELERATION),
    types.FunctionType(CONTROL_OUTPUT),
    types.FunctionType(CONTROL_DERIVATIVE),
    types.FunctionType(REFERENCE_RATE),
    F8, F8, F8,  # engine p, x (work copy), w
    F8, F8,  # controller p, s (work copy)
    F8, F8, F8,  # reference p, s (work copy), its row at t
    _f8, F8,  # t, y = [q, q̇, controller state, reference state]
    F8, F8, F8, F8,  # outputs at y: Observation, Reference, τ, the controller's signals
    F8_2D,  # output: (1, m) ẏ, or (m, m) ∂ẏ/∂y
)  # fmt: skip


def _no_step(p, s, obs, ref, dt, tau, sig):
    """The step of a controller that has none (never called: :func:`step_controller`)."""
    return 5


def _no_derivative(p, s, obs, ref, ds):
    """The derivative of a controller without a state: nothing."""
    return 0


#: Stand-ins where a controller has no step law or no state (first-class function values).
NO_STEP = Kernel(CONTROL_STEP, _no_step)
NO_DERIVATIVE = Kernel(CONTROL_DERIVATIVE, _no_derivative)


@inline
def step_controller(
    step: Any,
    output: Any,
    derivative: Any,
    euler: bool,
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    dt: float,
    tau: np.ndarray,
    sig: np.ndarray,
    ds: np.ndarray,
) -> int:
    """One control period of a controller: its own step law, or (``euler``) its output at the
    current state and then an explicit Euler step of its state by its derivative,
    s ← s + dt ṡ (``ds``: a workspace of the state's size). Returns the law's code."""
    if not euler:
        return step(p, s, obs, ref, dt, tau, sig)
    code = output(p, s, obs, ref, tau, sig)
    if code == 0 and s.size > 0:
        code = derivative(p, s, obs, ref, ds)
        for i in range(s.size):
            s[i] += dt * ds[i]
    return code


def _controller_period(step, output, derivative, euler, p, s, obs, ref, dt, tau, sig):
    ds = np.empty(s.size)
    return step_controller(step, output, derivative, euler, p, s, obs, ref, dt, tau, sig, ds)


#: :func:`step_controller` called from Python (what ``Controller.compute`` runs).
CONTROLLER_PERIOD = Kernel(
    _i8(types.FunctionType(CONTROL_STEP), types.FunctionType(CONTROL_OUTPUT),
        types.FunctionType(CONTROL_DERIVATIVE), types.boolean, F8, F8, F8, F8, _f8, F8, F8),
    _controller_period,
)  # fmt: skip

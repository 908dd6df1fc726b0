"""The closed loop's right-hand side and its Jacobian, compiled (continuous mode).

For y = [q, q̇, controller state] and a Reference held at its value at t:

    ẏ = [q̇, q̈(q, q̇, τ), ṡ_c],   τ = controller output(s_c, observation(q, q̇), reference)

The Jacobian ∂ẏ/∂y is taken by forward differences inside compiled code, one column per
state, so that the stiff solver's Newton iterations do not call Python once per column. It
holds the Reference fixed: exact for a planned reference (which does not depend on y); for an
online planner the solver differentiates by itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adcc._jit import Kernel, jit
from adcc.signatures import CLOSED_LOOP
from adcc.types import observation_size


def _evaluate(observe, accel, output, derivative, ep, ex, ew, cp, cs, ref, t, y, dy, obs, tau,
              sig):  # fmt: skip
    n = int(ep[0])
    m = y.size
    for i in range(2 * n):
        ex[i] = y[i]
    for i in range(m - 2 * n):
        cs[i] = y[2 * n + i]
    observe(ep, ex, ew, t, obs)
    output(cp, cs, obs, ref, tau, sig)
    for i in range(n):
        dy[i] = y[n + i]
    accel(ep, y[:n], y[n : 2 * n], tau, t, ew, dy[n : 2 * n])
    if m > 2 * n:
        derivative(cp, cs, obs, ref, dy[2 * n :])


_evaluate_jit = jit(_evaluate)


def closed_loop(
    observe: Any,
    accel: Any,
    output: Any,
    derivative: Any,
    ep: np.ndarray,
    ex: np.ndarray,
    ew: np.ndarray,
    cp: np.ndarray,
    cs: np.ndarray,
    ref: np.ndarray,
    sig: np.ndarray,
    t: float,
    y: np.ndarray,
    out: np.ndarray,
) -> int:
    """ẏ into out (1, m), or ∂ẏ/∂y into out (m, m) by forward differences."""
    n = int(ep[0])
    m = y.size
    obs = np.empty(observation_size(n))
    tau = np.empty(n)
    f0 = np.empty(m)
    _evaluate_jit(observe, accel, output, derivative, ep, ex, ew, cp, cs, ref, t, y, f0, obs,
                  tau, sig)  # fmt: skip
    if out.shape[0] == 1:
        for i in range(m):
            out[0, i] = f0[i]
        return 0
    yp = y.copy()
    f1 = np.empty(m)
    for j in range(m):
        h = 1.4901161193847656e-08 * max(1.0, abs(y[j]))
        yp[j] = y[j] + h
        h = yp[j] - y[j]
        _evaluate_jit(observe, accel, output, derivative, ep, ex, ew, cp, cs, ref, t, yp, f1,
                      obs, tau, sig)  # fmt: skip
        for i in range(m):
            out[i, j] = (f1[i] - f0[i]) / h
        yp[j] = y[j]
    return 0


_KERNEL = Kernel(CLOSED_LOOP, closed_loop)


def compiled_closed_loop() -> Any:
    """The compiled :func:`closed_loop` (compiled, or loaded from the cache, on first use)."""
    return _KERNEL.dispatcher

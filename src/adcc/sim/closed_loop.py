"""The closed loop's right-hand side and its Jacobian, compiled (continuous mode).

For y = [q, q̇, controller state s_c, reference state s_r] and the open-loop task values at t
(the reference source's row, a function of t only):

    obs = observation(q, q̇),   ref, ṡ_r = reference rate(s_r, obs, row),
    τ = controller output(s_c, obs, ref),
    ẏ = [q̇, q̈(q, q̇, τ), controller derivative(s_c, obs, ref), ṡ_r]

composed here once, from the same compiled laws that the sampled loop calls (the engine's
observation and acceleration, the controller's output and derivative, the reference source's
rate law: :mod:`adcc.signatures`); nothing of it is restated in Python.

The Jacobian ∂ẏ/∂y is taken by differences inside compiled code, one column per state, so
that the stiff solver's Newton iterations do not call Python once per column. The closed loop
is only piecewise smooth: the boundary layer of (3.13) is a kink of τ in z at ρ̂|z| = ε, of
half-width ε/ρ̂ in q, which the decay (3.14) makes as thin as 10⁻⁹ rad, while a fixed step
√eps·max(1, |y_j|) is 1.5·10⁻⁸ rad and more: it then spans the layer, the difference sees
the slope outside it (≈ 0) instead of ρ̂²/ε inside, Radau's Newton iteration cannot
converge, and the solver cuts its step until it stalls (``benchmarks/bench_continuous.py``;
the same holds for ε's own column once ε < 10⁻⁶). So each column is a central difference
whose step is chosen: the forward and the backward differences are compared, and while they
disagree by more than :data:`AGREEMENT` of the column's size the step is cut by 100, up to
:data:`CUTS` times (10⁻¹⁶ max(1, |y_j|), for a layer as thin as 10⁻¹³ rad: ε ~ 10⁻¹¹) or
until a smaller step agrees worse than a step that already agreed to :data:`ROUNDING`
(rounding has set in); the step that agreed best is kept. Where the kink is at y itself
(|q̇_i| at q̇_i = 0, |z_i| at z_i = 0: at t0) no step resolves it and the average of the two
one-sided slopes is kept. On a smooth column the first step agrees: two evaluations.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba.core.types import WrapperAddressProtocol
from numba.experimental.function_type import _get_wrapper_address

from adcc._jit import Kernel, jit
from adcc.signatures import CLOSED_LOOP

#: The first step of a column: √eps · max(1, |y_j|).
SQRT_EPS = 1.4901161193847656e-08
#: A column is accepted when its forward and backward differences agree to this fraction.
AGREEMENT = 1.0e-3
#: At most this many cuts of the step by :data:`CUT` per column (down to 10⁻¹⁶ max(1, |y_j|)).
CUTS = 4
CUT = 1.0e-2
#: Once a step agrees to this fraction, a smaller one that agrees worse stops the search.
ROUNDING = 0.05


@jit
def _evaluate(observe, accel, output, derivative, rate, ep, ex, ew, cp, cs, rp, rs, row, t, y,
              dy, obs, ref, tau, sig):  # fmt: skip
    """ẏ into dy at (t, y); obs, ref, τ and the controller's signals at y. Returns a code."""
    n = int(ep[0])
    nc = cs.size
    nr = rs.size
    for i in range(2 * n):
        ex[i] = y[i]
    for i in range(nc):
        cs[i] = y[2 * n + i]
    for i in range(nr):
        rs[i] = y[2 * n + nc + i]
    code = observe(ep, ex, ew, t, obs)
    if code != 0:
        return code
    code = rate(rp, rs, obs, row, t, ref, dy[2 * n + nc :])
    if code != 0:
        return code
    code = output(cp, cs, obs, ref, tau, sig)
    if code != 0:
        return code
    for i in range(n):
        dy[i] = y[n + i]
    code = accel(ep, y[:n], y[n : 2 * n], tau, t, ew, dy[n : 2 * n])
    if code != 0:
        return code
    if nc > 0:
        code = derivative(cp, cs, obs, ref, dy[2 * n : 2 * n + nc])
    return code


def closed_loop(observe: Any, accel: Any, output: Any, derivative: Any, rate: Any,
                ep: np.ndarray, ex: np.ndarray, ew: np.ndarray, cp: np.ndarray, cs: np.ndarray,
                rp: np.ndarray, rs: np.ndarray, row: np.ndarray, t: float, y: np.ndarray,
                obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray,
                out: np.ndarray) -> int:  # fmt: skip
    """ẏ into out (1, m), or ∂ẏ/∂y into out (m, m) (module docstring); obs, ref, τ, sig at y.

    Returns:
        0, or the code of the law that failed.
    """
    m = y.size
    f0 = np.empty(m)
    code = _evaluate(observe, accel, output, derivative, rate, ep, ex, ew, cp, cs, rp, rs, row,
                     t, y, f0, obs, ref, tau, sig)  # fmt: skip
    if code != 0 or out.shape[0] == 1:
        for i in range(m):
            out[0, i] = f0[i]
        return code
    # scratch outputs for the perturbed evaluations (obs, ref, τ, sig keep their values at y)
    o2, r2, t2, s2 = np.empty(obs.size), np.empty(ref.size), np.empty(tau.size), np.empty(sig.size)
    yp = y.copy()
    fp = np.empty(m)
    fm = np.empty(m)
    for j in range(m):
        h = SQRT_EPS * max(1.0, abs(y[j]))
        best = np.inf
        for _ in range(CUTS + 1):
            yp[j] = y[j] + h
            hp = yp[j] - y[j]
            code = _evaluate(observe, accel, output, derivative, rate, ep, ex, ew, cp, cs, rp,
                             rs, row, t, yp, fp, o2, r2, t2, s2)  # fmt: skip
            if code != 0:
                return code
            yp[j] = y[j] - h
            hm = y[j] - yp[j]
            code = _evaluate(observe, accel, output, derivative, rate, ep, ex, ew, cp, cs, rp,
                             rs, row, t, yp, fm, o2, r2, t2, s2)  # fmt: skip
            if code != 0:
                return code
            gap, size = 0.0, 0.0
            for i in range(m):
                a = (fp[i] - f0[i]) / hp
                b = (f0[i] - fm[i]) / hm
                gap = max(gap, abs(a - b))
                size = max(size, abs(a), abs(b))
            miss = gap / size if size > 0.0 else 0.0
            if miss < best:
                best = miss
                for i in range(m):
                    out[i, j] = (fp[i] - fm[i]) / (hp + hm)
            elif best <= ROUNDING:  # no better with a smaller step: rounding has set in
                break
            if miss <= AGREEMENT:
                break
            h *= CUT
            if y[j] + h == y[j] or y[j] - h == y[j]:  # the step is below y_j's last digit
                break
        yp[j] = y[j]
    return 0


_KERNEL = Kernel(CLOSED_LOOP, closed_loop)


class BoundLaw(WrapperAddressProtocol):
    """A compiled law as a first-class function value whose address is resolved once.

    Passing a numba dispatcher as a first-class function argument makes numba resolve its
    address at every call (about 0.05 ms per law: 0.24 ms of the 0.46 ms of one right-hand
    side of the five laws here, called some 10⁴ times per run); this value carries the address
    (numba's wrapper address protocol).

    Args:
        dispatcher: The compiled law (``Kernel.dispatcher``).
        signature: Its numba signature.
    """

    def __init__(self, dispatcher: Any, signature: Any):
        self._signature = signature
        self._address = _get_wrapper_address(dispatcher, signature)
        self.dispatcher = dispatcher  # keeps the compiled code alive

    def __wrapper_address__(self) -> int:
        return self._address

    def signature(self) -> Any:
        return self._signature


def bind_laws(*laws: tuple[Any, Any]) -> tuple[BoundLaw, ...]:
    """:class:`BoundLaw` values of (dispatcher, signature) pairs, in order."""
    return tuple(BoundLaw(d, sig) for d, sig in laws)


def compiled_closed_loop() -> Any:
    """The compiled :func:`closed_loop` (compiled, or loaded from the cache, on first use)."""
    return _KERNEL.dispatcher

"""The first-order low-pass filter that every sensor of adcc uses (one copy of the law).

y_k = y_{k−1} + a (x_k − y_{k−1}),  a = 1 − exp(−2π f_c T),

the exact discretization (zero-order hold on the input) of τ ẏ = x − y with τ = 1/(2π f_c): a
unit step from rest gives y_k = 1 − (1 − a)^k. The force sensor filters its readings with it
and the joint encoders their differenced velocities.
"""

from __future__ import annotations

import math

from adcc._jit import inline


@inline
def low_pass_gain(cutoff_hz: float, dt: float) -> float:
    """a = 1 − exp(−2π f_c T) [-] of a filter of cut-off ``cutoff_hz`` [Hz] sampled every dt [s]."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


@inline
def low_pass(y: float, x: float, cutoff_hz: float, dt: float) -> float:
    """One step of the filter: the new output from the last one ``y`` and the input ``x``.

    Args:
        y: The filter's last output (same unit as x).
        x: This sample's input.
        cutoff_hz: Cut-off frequency [Hz] (> 0).
        dt: Sampling period [s].

    Returns:
        y + a (x − y), a = 1 − exp(−2π f_c dt).
    """
    return y + low_pass_gain(cutoff_hz, dt) * (x - y)

"""Motion modification generator, eq. (3.33) with its gain made explicit, and two variants.

As printed, (3.33) adds a force [N] to a depth rate [m/s]; the hidden gain is κ_f [m/(N·s)]:

* ``paper``:                δ̇_d = −λ_f δ_d + κ_f (f_nd − f_m)
* ``integral``:             δ̇_d = κ_f (f_nd − f_m), δ_d clamped to [−max_depth, max_depth]
                            (anti-windup; a lost contact makes δ_d seek the surface at most
                            max_depth deep)
* ``estimated_stiffness``:  δ̇_d = (α / k̂_f)(f_nd − f_m) − λ_f (δ_d − f_nd / k̂_f), with k̂_f an
                            online least-squares estimate of k_f from the measured force and
                            depth: the loop gain α [1/s] no longer depends on k_f and
                            δ_d → f_nd / k̂_f, i.e. (3.1) with the estimate.

f_m is the measured normal force, δ_d(t0) = 0. Steady state of ``paper`` when the servo tracks
δ = δ_d exactly: f_m − f_nd = −f_nd λ_f / (λ_f + κ_f k_f) (docs/derivation.md §10).

The laws are written once, as compiled kernels over float64 vectors (nopython, allocation-free,
callable from numba code); :class:`MotionModificationGenerator` validates the configuration,
holds the state and calls them.

Parameter vector ``p`` (float64, length :data:`GENERATOR_N_PARAMS`), see
:meth:`MotionModificationGenerator.kernel_params`:

====  ==================  =================================================================
idx   name                meaning
====  ==================  =================================================================
0     ``variant``         0 = ``paper``, 1 = ``integral``, 2 = ``estimated_stiffness``
1     ``lambda_f``        λ_f [1/s]
2     ``gain``            κ_f [m/(N·s)] (``paper``, ``integral``) or α [1/s]
3     ``max_depth``       bound on |δ_d| [m]
4     ``stiffness_guess`` initial k̂_f [N/m]
5     ``estimator_time``  time constant of the k̂_f averages [s]
6     ``min_depth``       depth below which a sample does not update k̂_f [m]
====  ==================  =================================================================

State vector ``s`` (float64, length :data:`GENERATOR_N_STATE`), held in
:attr:`MotionModificationGenerator.state`: ``[δ_d [m], ⟨fδ⟩ [N·m], ⟨δ²⟩ [m²]]``; the
estimate is k̂_f = ⟨fδ⟩ / ⟨δ²⟩ [N/m].

Kernels: :func:`generator_reset`, :func:`generator_rate`, :func:`generator_update_estimate`
(sampled mode), :func:`generator_estimate_derivative` (continuous mode),
:func:`generator_advance`, :func:`generator_stiffness_estimate`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types

from adcc._jit import F8, jit
from adcc.exceptions import ConfigError

VARIANTS = ("paper", "integral", "estimated_stiffness")

# -- parameter layout ---------------------------------------------------------------------------
#: Index of the variant id (0 paper, 1 integral, 2 estimated_stiffness = index in VARIANTS).
GEN_VARIANT = 0
#: Index of λ_f [1/s].
GEN_LAMBDA_F = 1
#: Index of κ_f [m/(N·s)] or α [1/s].
GEN_GAIN = 2
#: Index of max_depth [m].
GEN_MAX_DEPTH = 3
#: Index of the initial k̂_f [N/m].
GEN_STIFFNESS_GUESS = 4
#: Index of the estimator time constant [s].
GEN_ESTIMATOR_TIME = 5
#: Index of min_depth [m].
GEN_MIN_DEPTH = 6
#: Length of the parameter vector.
GENERATOR_N_PARAMS = 7

# -- state layout -------------------------------------------------------------------------------
#: Index of δ_d [m] in the state vector.
GEN_DEPTH = 0
#: Index of the running ⟨f δ⟩ [N·m].
GEN_S_FD = 1
#: Index of the running ⟨δ²⟩ [m²].
GEN_S_DD = 2
#: Length of the state vector.
GENERATOR_N_STATE = 3

# -- kernel signatures --------------------------------------------------------------------------
# The kernels compile lazily, on first call (importing adcc costs no compilation); these are
# the types they are written for (contiguous float64 vectors, float64 scalars), e.g. for a
# first-class function type or an eager compile.
#: numba signature of :func:`generator_reset`.
GENERATOR_RESET_SIG = types.void(F8, F8)
#: numba signature of :func:`generator_stiffness_estimate`.
GENERATOR_STIFFNESS_ESTIMATE_SIG = types.float64(F8, F8)
#: numba signature of :func:`generator_rate`.
GENERATOR_RATE_SIG = types.float64(F8, F8, types.float64, types.float64)
#: numba signature of :func:`generator_update_estimate`.
GENERATOR_UPDATE_ESTIMATE_SIG = types.void(F8, F8, types.float64, types.float64, types.float64)
#: numba signature of :func:`generator_estimate_derivative`.
GENERATOR_ESTIMATE_DERIVATIVE_SIG = types.void(F8, F8, types.float64, types.float64, F8)
#: numba signature of :func:`generator_advance`.
GENERATOR_ADVANCE_SIG = types.void(F8, F8, types.float64, types.float64)

_PAPER, _INTEGRAL, _ESTIMATED = 0.0, 1.0, 2.0


def predicted_residual(f_nd: float, lambda_f: float, gain: float, stiffness: float) -> float:
    """Steady force error f_m − f_nd [N] of the ``paper`` variant with exact position tracking."""
    return -f_nd * lambda_f / (lambda_f + gain * stiffness)


# ------------------------------------------------------------------------------ kernels


@jit
def generator_reset(p, s):
    """δ_d = 0 (3.33) and the stiffness averages back to the guess, in place.

    ⟨δ²⟩ starts at min_depth·min_depth and ⟨fδ⟩ at stiffness_guess·min_depth·min_depth (the
    product is the correctly rounded square, like the update's δ·δ).

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩], overwritten.
    """
    m2 = p[GEN_MIN_DEPTH] * p[GEN_MIN_DEPTH]
    s[GEN_DEPTH] = 0.0
    s[GEN_S_FD] = p[GEN_STIFFNESS_GUESS] * m2  # running ⟨f δ⟩
    s[GEN_S_DD] = m2  # running ⟨δ²⟩


@jit
def generator_stiffness_estimate(p, s):
    """k̂_f = ⟨fδ⟩ / ⟨δ²⟩ [N/m] (meaningful for ``estimated_stiffness``).

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩].

    Returns:
        k̂_f [N/m].
    """
    return s[GEN_S_FD] / s[GEN_S_DD]


@jit
def generator_rate(p, s, f_nd, f_m):
    """δ̇_d [m/s] at the state ``s``; zero where it would push |δ_d| past max_depth.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩] (read only).
        f_nd: Desired normal force [N].
        f_m: Measured normal force [N].

    Returns:
        δ̇_d [m/s] of the variant ``p[0]``.
    """
    variant = p[GEN_VARIANT]
    lam = p[GEN_LAMBDA_F]
    gain = p[GEN_GAIN]
    max_depth = p[GEN_MAX_DEPTH]
    depth = s[GEN_DEPTH]
    if variant == _PAPER:
        rate = -lam * depth + gain * (f_nd - f_m)
    elif variant == _INTEGRAL:
        rate = gain * (f_nd - f_m)
    else:
        k = generator_stiffness_estimate(p, s)
        rate = (gain / k) * (f_nd - f_m) - lam * (depth - f_nd / k)
    if (depth >= max_depth and rate > 0) or (depth <= -max_depth and rate < 0):
        return 0.0  # anti-windup (integral) / safety clamp (the others)
    return rate


@jit
def generator_update_estimate(p, s, f_m, depth_measured, dt):
    """Exponentially weighted least squares of f = k δ over samples in contact, in place.

    Only ``estimated_stiffness`` updates; samples with depth_measured < min_depth or f_m <= 0
    are ignored.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩]; ⟨fδ⟩ and ⟨δ²⟩ are updated.
        f_m: Measured normal force [N].
        depth_measured: Depth of the tool in the surface [m].
        dt: Control period [s].
    """
    if p[GEN_VARIANT] != _ESTIMATED or depth_measured < p[GEN_MIN_DEPTH] or f_m <= 0:
        return
    a = 1.0 - math.exp(-dt / p[GEN_ESTIMATOR_TIME])
    s[GEN_S_FD] += a * (f_m * depth_measured - s[GEN_S_FD])
    s[GEN_S_DD] += a * (depth_measured * depth_measured - s[GEN_S_DD])


@jit
def generator_estimate_derivative(p, s, f_m, depth_measured, out2):
    """Continuous-mode d/dt of (⟨fδ⟩, ⟨δ²⟩) [N·m/s, m²/s], the limit of the sampled update.

    Zero unless ``estimated_stiffness`` with depth_measured >= min_depth and f_m > 0.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩] (read only).
        f_m: Measured normal force [N].
        depth_measured: Depth of the tool in the surface [m].
        out2: Output (2,): overwritten with the two derivatives.
    """
    if p[GEN_VARIANT] == _ESTIMATED and depth_measured >= p[GEN_MIN_DEPTH] and f_m > 0:
        tau = p[GEN_ESTIMATOR_TIME]
        out2[0] = (f_m * depth_measured - s[GEN_S_FD]) / tau
        out2[1] = (depth_measured * depth_measured - s[GEN_S_DD]) / tau
    else:
        out2[0] = 0.0
        out2[1] = 0.0


@jit
def generator_advance(p, s, rate, dt):
    """δ_d ← δ_d + dt·rate (explicit Euler), clamped to ±max_depth, in place.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩]; δ_d is updated.
        rate: δ̇_d [m/s].
        dt: Step [s].
    """
    max_depth = p[GEN_MAX_DEPTH]
    depth = s[GEN_DEPTH] + dt * rate
    if -max_depth > depth:  # same comparisons (and NaN behaviour) as min(max(., −m), m)
        depth = -max_depth
    if max_depth < depth:
        depth = max_depth
    s[GEN_DEPTH] = depth


# ------------------------------------------------------------------------------ class


class MotionModificationGenerator:
    """Scheduled contact depth δ_d from the measured force (Section 3.B).

    The configuration is fixed at construction; read it through the properties or
    :meth:`kernel_params`. The state lives in :attr:`state`.

    Args:
        variant: ``"paper"``, ``"integral"`` or ``"estimated_stiffness"``.
        lambda_f: λ_f [1/s] (> 0 for ``paper``; >= 0 otherwise).
        gain: κ_f [m/(N·s)] for ``paper`` and ``integral``; α [1/s] for
            ``estimated_stiffness``. None: :func:`default_gain` for a 1 kHz loop (the scenario
            builder passes the default for its own control rate).
        max_depth: Anti-windup bound on |δ_d| [m] (``integral``; also a safety clamp for the
            others).
        stiffness_guess: Initial k̂_f [N/m] (``estimated_stiffness``).
        estimator_time: Time constant of the k̂_f averages [s] (``estimated_stiffness``).
        min_depth: Depth below which a sample does not update k̂_f [m].

    Attributes:
        state: float64 (3,) [δ_d [m], ⟨fδ⟩ [N·m], ⟨δ²⟩ [m²]], updated in place by the methods.
    """

    def __init__(
        self,
        variant: str = "estimated_stiffness",
        lambda_f: float = 1.0,
        gain: float | None = None,
        max_depth: float = 0.02,
        stiffness_guess: float = 1.0e4,
        estimator_time: float = 0.2,
        min_depth: float = 1.0e-5,
    ):
        if variant not in VARIANTS:
            raise ConfigError("controller.generator.variant", variant, f"one of {list(VARIANTS)}")
        if gain is None:
            gain = default_gain(variant, 1.0e-3)
        if not (math.isfinite(lambda_f) and lambda_f >= 0) or (
            variant == "paper" and lambda_f == 0
        ):
            raise ConfigError(
                "controller.generator.lambda_f", lambda_f,
                "a number > 0 [1/s] (>= 0 for integral/estimated_stiffness)",
            )  # fmt: skip
        if not (math.isfinite(gain) and gain > 0):
            raise ConfigError("controller.generator.gain", gain, "a number > 0")
        checks = (("max_depth", max_depth), ("stiffness_guess", stiffness_guess),
                  ("estimator_time", estimator_time), ("min_depth", min_depth))  # fmt: skip
        for name, val in checks:
            if not (math.isfinite(val) and val > 0):
                raise ConfigError(f"controller.generator.{name}", val, "a number > 0")
        self._variant = variant
        self._params = np.array(
            [float(VARIANTS.index(variant)), lambda_f, gain, max_depth, stiffness_guess,
             estimator_time, min_depth], dtype=np.float64,
        )  # fmt: skip
        self.state = np.zeros(GENERATOR_N_STATE)
        self.reset()

    # -- configuration (read only) ------------------------------------------------------------
    @property
    def variant(self) -> str:
        """``"paper"``, ``"integral"`` or ``"estimated_stiffness"``."""
        return self._variant

    @property
    def lambda_f(self) -> float:
        """λ_f [1/s]."""
        return float(self._params[GEN_LAMBDA_F])

    @property
    def gain(self) -> float:
        """κ_f [m/(N·s)] (``paper``, ``integral``) or α [1/s] (``estimated_stiffness``)."""
        return float(self._params[GEN_GAIN])

    @property
    def max_depth(self) -> float:
        """Bound on |δ_d| [m]."""
        return float(self._params[GEN_MAX_DEPTH])

    @property
    def stiffness_guess(self) -> float:
        """Initial k̂_f [N/m]."""
        return float(self._params[GEN_STIFFNESS_GUESS])

    @property
    def estimator_time(self) -> float:
        """Time constant of the k̂_f averages [s]."""
        return float(self._params[GEN_ESTIMATOR_TIME])

    @property
    def min_depth(self) -> float:
        """Depth below which a sample does not update k̂_f [m]."""
        return float(self._params[GEN_MIN_DEPTH])

    def kernel_params(self) -> np.ndarray:
        """Parameter vector of the kernels (a copy; module layout)."""
        return self._params.copy()

    def kernel_state(self) -> np.ndarray:
        """A fresh state vector (δ_d = 0, estimate at its guess), independent of :attr:`state`."""
        s = np.empty(GENERATOR_N_STATE)
        generator_reset(self._params, s)
        return s

    # -- state ----------------------------------------------------------------------------------
    @property
    def depth(self) -> float:
        """δ_d [m] (``state[0]``)."""
        return float(self.state[GEN_DEPTH])

    @depth.setter
    def depth(self, value: float) -> None:
        self.state[GEN_DEPTH] = value

    @property
    def s_fd(self) -> float:
        """Running ⟨f δ⟩ [N·m] (``state[1]``)."""
        return float(self.state[GEN_S_FD])

    @s_fd.setter
    def s_fd(self, value: float) -> None:
        self.state[GEN_S_FD] = value

    @property
    def s_dd(self) -> float:
        """Running ⟨δ²⟩ [m²] (``state[2]``)."""
        return float(self.state[GEN_S_DD])

    @s_dd.setter
    def s_dd(self, value: float) -> None:
        self.state[GEN_S_DD] = value

    @property
    def stiffness_estimate(self) -> float:
        """k̂_f [N/m] (meaningful for ``estimated_stiffness``)."""
        return generator_stiffness_estimate(self._params, self.state)

    # -- laws -----------------------------------------------------------------------------------
    def reset(self) -> None:
        """δ_d = 0 (3.33) and the stiffness estimate back to its guess."""
        generator_reset(self._params, self.state)

    def compute_rate(self, f_nd: float, f_m: float) -> float:
        """δ̇_d [m/s] at the current state; zero where it would push |δ_d| past max_depth."""
        return generator_rate(self._params, self.state, float(f_nd), float(f_m))

    def update_estimate(self, f_m: float, depth_measured: float, dt: float) -> None:
        """Exponentially weighted least squares of f = k δ over samples in contact."""
        generator_update_estimate(
            self._params, self.state, float(f_m), float(depth_measured), float(dt)
        )

    def estimate_derivative(self, f_m: float, depth_measured: float) -> np.ndarray:
        """Continuous-mode d/dt of (⟨fδ⟩, ⟨δ²⟩) [N·m/s, m²/s] at the current state, shape (2,)."""
        out = np.empty(2)
        generator_estimate_derivative(
            self._params, self.state, float(f_m), float(depth_measured), out
        )
        return out

    def advance(self, rate: float, dt: float) -> None:
        """δ_d ← δ_d + dt·rate (explicit Euler), clamped to ±max_depth."""
        generator_advance(self._params, self.state, float(rate), float(dt))


#: Largest environment stiffness the default gains are designed for [N/m].
STIFFNESS_MAX = 1.0e6


def default_gain(variant: str, control_period: float) -> float:
    """Default κ_f [m/(N·s)], or α [1/s] for ``estimated_stiffness`` (docs/derivation.md §10).

    The force loop's gain is κ_f k_f [1/s] (α with the estimate). Sampled at T it needs
    T (λ_f + κ_f k_f) < 2 (G3). The defaults keep T κ_f k_f ≤ 0.1 up to k_f = 10⁶ N/m
    (κ_f = 10⁻⁴ m/(N·s) at 1 kHz, a loop gain of at most 100 1/s = 2ω with the servo
    bandwidth ω = 0.05/T) and α T = 0.03 (α = 30 1/s = 0.6ω at 1 kHz); both were measured
    stable with the servo lag (docs/derivation.md §10.3, §10.5).
    """
    if variant == "estimated_stiffness":
        return 0.03 / control_period
    return 0.1 / (control_period * STIFFNESS_MAX)

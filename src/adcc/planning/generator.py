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

No contact (all variants; docs/derivation.md, "the generator without contact"). A measured
force f_m ≤ f_c (``contact_force``) carries no information on the depth: every depth beyond the
surface's edge gives f_m = 0, so δ̇_d = κ_f f_nd > 0 would integrate blindly, to max_depth
(``integral``), to κ_f f_nd / λ_f (``paper``) or, for ``estimated_stiffness``, to
(1 + α/λ_f) f_nd / k̂_f. The rule: when contact is lost under a wanted force (f_m ≤ f_c after a
sample with f_m > f_c, while f_nd > f_c), the generator *holds*: δ̇_d = min(δ̇_d, 0) once
δ_d ≥ δ_c + f_s / k̂_f, with δ_c the depth at the last contact, f_s ``search_force`` and k̂_f
the stiffness estimate (``estimated_stiffness``) or ``stiffness_guess`` (the others): the
hold may search a depth f_s / k̂_f deeper, which costs at most about f_s at re-contact on a
surface that goes on at the same level (f_s = 0: frozen). Contact measured again, or
f_nd ≤ f_c (no force wanted, so a loss is planned and the generator must seek the surface
when the force comes back), ends the hold. So across a gap δ_d stays within f_s / k̂_f of
the depth that gave f_nd, and the re-contact force is about k_f δ_c + f_s ≈ f_nd + f_s; from
free space and after a wanted zero force the generator seeks the surface as (3.33) does
(the search also ends a hold that a loss of the last fraction of a newton started just as
the wanted force came back). Samples with f_m ≤ f_c do not update k̂_f. The latch is
updated at each control period (sampled mode), or where contact starts or ends (continuous
mode: :meth:`adcc.planning.online.UnknownStiffnessPlanner.cross_guard` at solver events).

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
7     ``contact_force``   f_c: a measured force ≤ f_c is no contact [N]
8     ``search_force``    f_s: a hold may go f_s / k̂_f deeper than δ_c [N]
====  ==================  =================================================================

State vector ``s`` (float64, length :data:`GENERATOR_N_STATE`), held in
:attr:`MotionModificationGenerator.state`: ``[δ_d [m], ⟨fδ⟩ [N·m], ⟨δ²⟩ [m²]]``; the
estimate is k̂_f = ⟨fδ⟩ / ⟨δ²⟩ [N/m]. Contact latch (float64, length
:data:`GENERATOR_N_LATCH`), :attr:`MotionModificationGenerator.latch`:
``[holding (0/1), δ_c [m], contact at the last sample (0/1)]``.

Kernels: :func:`generator_reset`, :func:`generator_rate`, :func:`generator_update_estimate`
(sampled mode), :func:`generator_estimate_derivative` (continuous mode),
:func:`generator_advance`, :func:`generator_stiffness_estimate`, :func:`generator_update_contact`,
:func:`generator_hold`.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import types
from pydantic import Field

from adcc._jit import F8, jit
from adcc.exceptions import ConfigError
from adcc.spec import Spec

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
#: Index of the no-contact force threshold f_c [N].
GEN_CONTACT_FORCE = 7
#: Index of the search force f_s [N].
GEN_SEARCH_FORCE = 8
#: Length of the parameter vector.
GENERATOR_N_PARAMS = 9

# -- state layout -------------------------------------------------------------------------------
#: Index of δ_d [m] in the state vector.
GEN_DEPTH = 0
#: Index of the running ⟨f δ⟩ [N·m].
GEN_S_FD = 1
#: Index of the running ⟨δ²⟩ [m²].
GEN_S_DD = 2
#: Length of the state vector.
GENERATOR_N_STATE = 3

# -- contact latch layout -----------------------------------------------------------------------
#: Index of the hold flag (1: contact lost under a wanted force).
LATCH_HOLDING = 0
#: Index of δ_c, the depth δ_d at the last sample in contact [m].
LATCH_DEPTH = 1
#: Index of the contact flag of the last sample.
LATCH_CONTACT = 2
#: Length of the contact latch.
GENERATOR_N_LATCH = 3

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
def generator_reset(p: np.ndarray, s: np.ndarray) -> None:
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
def generator_stiffness_estimate(p: np.ndarray, s: np.ndarray) -> float:
    """k̂_f = ⟨fδ⟩ / ⟨δ²⟩ [N/m] (meaningful for ``estimated_stiffness``).

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩].

    Returns:
        k̂_f [N/m].
    """
    return s[GEN_S_FD] / s[GEN_S_DD]


@jit
def generator_rate(p: np.ndarray, s: np.ndarray, f_nd: float, f_m: float) -> float:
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
def generator_update_estimate(
    p: np.ndarray, s: np.ndarray, f_m: float, depth_measured: float, dt: float
) -> None:
    """Exponentially weighted least squares of f = k δ over samples in contact, in place.

    Only ``estimated_stiffness`` updates; samples with depth_measured < min_depth or
    f_m <= contact_force (no contact) are ignored.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩]; ⟨fδ⟩ and ⟨δ²⟩ are updated.
        f_m: Measured normal force [N].
        depth_measured: Depth of the tool in the surface [m].
        dt: Control period [s].
    """
    if (
        p[GEN_VARIANT] != _ESTIMATED
        or depth_measured < p[GEN_MIN_DEPTH]
        or f_m <= p[GEN_CONTACT_FORCE]
    ):
        return
    a = 1.0 - math.exp(-dt / p[GEN_ESTIMATOR_TIME])
    s[GEN_S_FD] += a * (f_m * depth_measured - s[GEN_S_FD])
    s[GEN_S_DD] += a * (depth_measured * depth_measured - s[GEN_S_DD])


@jit
def generator_estimate_derivative(
    p: np.ndarray, s: np.ndarray, f_m: float, depth_measured: float, out2: np.ndarray
) -> None:
    """Continuous-mode d/dt of (⟨fδ⟩, ⟨δ²⟩) [N·m/s, m²/s], the limit of the sampled update.

    Zero unless ``estimated_stiffness`` with depth_measured >= min_depth and
    f_m > contact_force.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩] (read only).
        f_m: Measured normal force [N].
        depth_measured: Depth of the tool in the surface [m].
        out2: Output (2,): overwritten with the two derivatives.
    """
    if (
        p[GEN_VARIANT] == _ESTIMATED
        and depth_measured >= p[GEN_MIN_DEPTH]
        and f_m > p[GEN_CONTACT_FORCE]
    ):
        tau = p[GEN_ESTIMATOR_TIME]
        out2[0] = (f_m * depth_measured - s[GEN_S_FD]) / tau
        out2[1] = (depth_measured * depth_measured - s[GEN_S_DD]) / tau
    else:
        out2[0] = 0.0
        out2[1] = 0.0


@jit
def generator_advance(p: np.ndarray, s: np.ndarray, rate: float, dt: float) -> None:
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


@jit
def generator_update_contact(
    p: np.ndarray, s: np.ndarray, latch: np.ndarray, f_nd: float, f_m: float
) -> None:
    """The contact latch after a sample (module docstring, "No contact"), in place.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩] (read only).
        latch: Contact latch [holding, δ_c, contact], updated.
        f_nd: Wanted normal force [N].
        f_m: Measured normal force [N].
    """
    f_c = p[GEN_CONTACT_FORCE]
    contact = f_m > f_c
    if contact:
        latch[LATCH_HOLDING] = 0.0
        latch[LATCH_DEPTH] = s[GEN_DEPTH]
    elif f_nd <= f_c:
        latch[LATCH_HOLDING] = 0.0  # no force wanted: a loss is planned, seek when it returns
    elif latch[LATCH_CONTACT] != 0.0:
        latch[LATCH_HOLDING] = 1.0  # lost under a wanted force
    latch[LATCH_CONTACT] = 1.0 if contact else 0.0


@jit
def generator_hold(p: np.ndarray, s: np.ndarray, latch: np.ndarray, rate: float) -> float:
    """δ̇_d under the no-contact rule: min(rate, 0) while holding at δ_d ≥ δ_c + f_s / k̂_f.

    Args:
        p: Parameter vector (module layout).
        s: State vector [δ_d, ⟨fδ⟩, ⟨δ²⟩] (read only).
        latch: Contact latch [holding, δ_c, contact] (read only).
        rate: δ̇_d of the variant [m/s].

    Returns:
        δ̇_d [m/s].
    """
    if latch[LATCH_HOLDING] == 0.0 or rate <= 0.0:
        return rate
    if p[GEN_VARIANT] == _ESTIMATED:
        k = generator_stiffness_estimate(p, s)
    else:
        k = p[GEN_STIFFNESS_GUESS]
    if s[GEN_DEPTH] >= latch[LATCH_DEPTH] + p[GEN_SEARCH_FORCE] / k:
        return 0.0
    return rate


# ------------------------------------------------------------------------------ class


class GeneratorSpec(Spec):
    """``controller.generator``: the motion modification generator (3.33), unknown stiffness."""

    #: λ_f [1/s] of (3.33): δ_d's pull towards 0 (paper, > 0 there) or towards f_nd/k̂_f
    #: (estimated_stiffness); integral has none.
    lambda_f: float = Field(1.0, ge=0.0)
    #: κ_f [m/(N·s)], the hidden gain of (3.33) (paper, integral), or α [1/s] (estimated_stiffness);
    #: null: κ_f = 0.1/(T·10⁶ N/m), α = 0.03/T (docs/derivation.md §10.3).
    gain: float | None = Field(None, gt=0.0)
    #: The default leaves no residual force error; ``paper`` is (3.33) as printed, for study.
    variant: Literal["paper", "integral", "estimated_stiffness"] = "estimated_stiffness"
    #: Anti-windup bound on |δ_d| [m] (integral); a safety clamp for the other variants.
    max_depth: float = Field(0.02, gt=0.0)
    #: k̂_f(t0) [N/m], the first stiffness estimate (estimated_stiffness; the others' k̂_f in the
    #: no-contact hold), and the k_f the controllers' design uses.
    stiffness_guess: float = Field(1.0e4, gt=0.0)
    #: Time constant [s] of the averages ⟨fδ⟩, ⟨δ²⟩ whose ratio is k̂_f (estimated_stiffness).
    estimator_time: float = Field(0.2, gt=0.0)
    #: No-contact rule (docs/derivation.md, "the generator without contact"): a measured force
    #: at most ``contact_force`` [N] is no contact; after a loss under a wanted force the depth
    #: is held, at most search_force / k̂_f deeper than at the last contact (search_force [N]).
    contact_force: float = Field(0.2, gt=0.0)
    #: f_s [N]: after a contact loss under a wanted force, δ_d goes at most f_s/k̂_f deeper than at
    #: the last contact (0: frozen).
    search_force: float = Field(1.0, ge=0.0)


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
        contact_force: f_c: a measured force at most this is no contact [N] (above the
            sensor's noise and bias).
        search_force: f_s: after a loss under a wanted force, δ_d goes at most f_s / k̂_f
            deeper than at the last contact [N] (0: it is frozen).

    Attributes:
        state: float64 (3,) [δ_d [m], ⟨fδ⟩ [N·m], ⟨δ²⟩ [m²]], updated in place by the methods.
        latch: float64 (3,) [holding, δ_c [m], contact], the no-contact rule's latch.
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
        contact_force: float = 0.2,
        search_force: float = 1.0,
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
        if not (math.isfinite(contact_force) and contact_force > 0):
            raise ConfigError("controller.generator.contact_force", contact_force,
                              "a number > 0 [N]")  # fmt: skip
        if not (math.isfinite(search_force) and search_force >= 0):
            raise ConfigError("controller.generator.search_force", search_force,
                              "a number >= 0 [N]")  # fmt: skip
        self._variant = variant
        self._params = np.array(
            [float(VARIANTS.index(variant)), lambda_f, gain, max_depth, stiffness_guess,
             estimator_time, min_depth, contact_force, search_force], dtype=np.float64,
        )  # fmt: skip
        self.state = np.zeros(GENERATOR_N_STATE)
        self.latch = np.zeros(GENERATOR_N_LATCH)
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
        """δ_d = 0 (3.33), the stiffness estimate back to its guess, the latch cleared."""
        generator_reset(self._params, self.state)
        self.latch[:] = 0.0

    @property
    def contact_force(self) -> float:
        """f_c [N]: a measured force at most this is no contact."""
        return float(self._params[GEN_CONTACT_FORCE])

    @property
    def search_force(self) -> float:
        """f_s [N]: a hold may go f_s / k̂_f deeper than at the last contact."""
        return float(self._params[GEN_SEARCH_FORCE])

    @property
    def holding(self) -> bool:
        """Whether the no-contact rule holds the depth (contact lost under a wanted force)."""
        return bool(self.latch[LATCH_HOLDING] != 0.0)

    def update_contact(self, f_nd: float, f_m: float) -> None:
        """The latch after a sample with wanted force f_nd [N] and measured f_m [N]."""
        generator_update_contact(self._params, self.state, self.latch, float(f_nd), float(f_m))

    def hold(self, rate: float) -> float:
        """δ̇_d [m/s] under the no-contact rule (:func:`generator_hold`)."""
        return generator_hold(self._params, self.state, self.latch, float(rate))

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

"""Gains of the adaptive decentralized controller and how the defaults are chosen.

The controller receives no model parameter. Its *gains* are tuned, as on any servo drive, from
two numbers per joint that a user can know without a dynamic model:

* a rough inertia m̄_i [kg·m²] seen by joint i (a datasheet or CAD figure; within a factor of a
  few is enough), and
* the rated torque τ_r,i [N·m] of the drive,

together with the control period T [s]. The rules (docs/derivation.md, "Default gains"):

* PD bandwidth ω = ``bandwidth_factor`` / T (0.05/T: 50 rad/s at 1 kHz), critically damped:
  K_P,i = m̄_i ω², K_D,i = 2 m̄_i ω (R3, K_P = κ K_D with κ = ω/2).
* γ = ``gamma_factor`` / ω, which makes γ K_D − M positive definite, the lower-right block of
  (3.23), whenever the true inertia matrix M is less than ``2·gamma_factor`` times the rough
  diagonal in the sense D^{-1/2} M D^{-1/2} ≤ 2·gamma_factor·I; also then P of (3.20) > 0.
* Adaptation rates Γ_i = Γ̄_i = ``adaptation_rate`` · τ_r,i [N·m/(rad·s)] per regressor entry.
* ε_i(t0) = ``epsilon0_factor`` · τ_r,i [N·m·rad]; decay g_i = ``epsilon_decay`` [1/s] (2 1/s).
* Sampled-loop remedies (law ``sampled``): boundary-layer gain limit
  k_max,i = η m̄_i / (γ T) (η = ``floor_margin``); leakage σ; projection of every estimate
  component onto [0, τ_r,i]; integral sliding variable z = e1 + γ e2 + κ_I ∫e1 with
  κ_I = ``integral_factor`` · ω and anti-windup |κ_I ∫e1| ≤ τ_r,i / k_max,i (the integral then
  supplies at most the rated torque through the layer gain).
* Noise dead zone of the adaptation (law ``sampled``): Δ_i = ``dead_zone_factor`` · σ_z,i [rad],
  σ_z,i the standard deviation that joint i's own encoder puts on its z
  (:func:`noise_dead_zone`, docs/derivation.md §6.5); 0 with ideal encoders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field, ValidationInfo, field_validator

from adcc.exceptions import ConfigError
from adcc.spec import PerJointPositive, Spec, expect, joints, per_joint_length, refuse


def _valid(values: list[float], positive: bool, allow_inf: bool) -> bool:
    """Every value finite (or +inf where allowed) and > 0 (positive) or >= 0 (a plain loop:
    these vectors have a few entries, and numpy's checks cost about 20 µs each, for every one
    of the 87 vectors a sweep run's gains validate)."""
    for v in values:
        if not (math.isfinite(v) or (allow_inf and v == math.inf)):
            return False
        if v < 0.0 or (positive and v == 0.0):
            return False
    return True


def _vec(name: str, value, n: int, positive: bool = True, allow_inf: bool = False) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ConfigError(f"controller.gains.{name}", value, f"a number or a list of {n} numbers")
    if not _valid(arr.tolist(), positive, allow_inf):
        rng = "> 0" if positive else ">= 0"
        raise ConfigError(f"controller.gains.{name}", value, f"finite values {rng}")
    return arr


def _mat(name: str, value, n: int, allow_inf: bool = False) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim <= 1:
        arr = np.broadcast_to(arr, (3,)) if arr.ndim == 1 and arr.shape == (3,) else arr
        arr = np.broadcast_to(arr, (n, 3)).copy()
    if arr.shape != (n, 3):
        raise ConfigError(
            f"controller.gains.{name}", value, f"a number, 3 numbers or {n} rows of 3 numbers"
        )
    if not _valid(arr.ravel().tolist(), False, allow_inf):
        raise ConfigError(f"controller.gains.{name}", value, "finite values >= 0")
    return arr


@dataclass(frozen=True)
class AdaptiveGains:
    """All gains and initial states of the adaptive decentralized controller.

    Attributes:
        kp: Proportional gains K_P, shape (n,) [N·m/rad] (A2).
        kd: Derivative gains K_D, shape (n,) [N·m·s/rad] (A2).
        gamma: γ of z = e1 + γ e2 (N6) [s].
        gain_beta: Diagonals of Γ_i, shape (n, 3) [N·m/(rad·s), N·m/(rad²·s), N·m·s/(rad²·s)].
        gain_d: Diagonals of Γ̄_i, shape (n, 3), same units.
        epsilon_decay: g_i of (3.14), shape (n,) [1/s].
        epsilon0: ε_i(t0) of (3.14), shape (n,) [N·m·rad].
        beta0: β̂_i(t0), shape (n, 3).
        d0: d̂_i(t0), shape (n, 3).
        sigma: Leakage rate σ_i of the σ-modification, shape (n,) [1/s]; 0 = paper's law.
        upper_beta: Projection bounds of β̂_i, shape (n, 3); inf = no projection.
        upper_d: Projection bounds of d̂_i, shape (n, 3); inf = no projection.
        gain_limit: Boundary-layer gain limit k_max,i, shape (n,) [N·m/rad]; inf = paper's
            law (ε_i decays to zero).
        integral_rate: κ_I,i of the integral sliding variable z = e1 + γ e2 + κ_I ∫e1, shape
            (n,) [1/s]; 0 = the paper's z (N6).
        integral_limit: Anti-windup bound on |κ_I,i ∫e1|, shape (n,) [rad]; inf = none.
        torque_limit: τ_max,i, the torque the drive can apply, shape (n,) [N·m]; the servo
            applies at most that and holds its integrators while it saturates; inf = none.
        torque_step_limit: Δτ_max,i, the most the drive's torque can change in one control
            period (its rate limit × T), shape (n,) [N·m]; while the law asks for a larger
            change the servo holds its integrators; inf = none.
        integral0: ∫e1(t0), shape (n,) [rad·s]; with β̂(t0) it sets the torque the servo
            applies at t0 (the bumpless start, :func:`bumpless_start`); 0 = none.
        dead_zone: Δ_i, shape (n,) [rad]: the adaptation is driven by how far |z_i| is outside
            the floored layer *and* this noise floor, (S10); 0 = none (the paper's law).
    """

    kp: np.ndarray
    kd: np.ndarray
    gamma: float
    gain_beta: np.ndarray
    gain_d: np.ndarray
    epsilon_decay: np.ndarray
    epsilon0: np.ndarray
    beta0: np.ndarray = field(default=None)  # type: ignore[arg-type]
    d0: np.ndarray = field(default=None)  # type: ignore[arg-type]
    sigma: np.ndarray = field(default=None)  # type: ignore[arg-type]
    upper_beta: np.ndarray = field(default=None)  # type: ignore[arg-type]
    upper_d: np.ndarray = field(default=None)  # type: ignore[arg-type]
    gain_limit: np.ndarray = field(default=None)  # type: ignore[arg-type]
    integral_rate: np.ndarray = field(default=None)  # type: ignore[arg-type]
    integral_limit: np.ndarray = field(default=None)  # type: ignore[arg-type]
    torque_limit: np.ndarray = field(default=None)  # type: ignore[arg-type]
    integral0: np.ndarray = field(default=None)  # type: ignore[arg-type]
    torque_step_limit: np.ndarray = field(default=None)  # type: ignore[arg-type]
    dead_zone: np.ndarray = field(default=None)  # type: ignore[arg-type]

    def __post_init__(self):
        n = np.size(self.kp)
        if n < 1:
            raise ConfigError("controller.gains.kp", self.kp, "at least one joint")
        if not (np.isfinite(self.gamma) and self.gamma > 0):
            raise ConfigError("controller.gains.gamma", self.gamma, "a finite number > 0 [s]")
        put = object.__setattr__
        put(self, "kp", _vec("kp", self.kp, n))
        put(self, "kd", _vec("kd", self.kd, n))
        put(self, "gamma", float(self.gamma))
        put(self, "gain_beta", _mat("gain_beta", self.gain_beta, n))
        put(self, "gain_d", _mat("gain_d", self.gain_d, n))
        put(self, "epsilon_decay", _vec("epsilon_decay", self.epsilon_decay, n))
        put(self, "epsilon0", _vec("epsilon0", self.epsilon0, n))
        put(self, "beta0", _mat("beta0", 0.0 if self.beta0 is None else self.beta0, n))
        put(self, "d0", _mat("d0", 0.0 if self.d0 is None else self.d0, n))
        put(self, "sigma", _vec("sigma", 0.0 if self.sigma is None else self.sigma, n, False))
        inf = np.inf
        ub = inf if self.upper_beta is None else self.upper_beta
        ud = inf if self.upper_d is None else self.upper_d
        put(self, "upper_beta", _mat("upper_beta", ub, n, allow_inf=True))
        put(self, "upper_d", _mat("upper_d", ud, n, allow_inf=True))
        gl = inf if self.gain_limit is None else self.gain_limit
        put(self, "gain_limit", _vec("gain_limit", gl, n, allow_inf=True))
        ir = 0.0 if self.integral_rate is None else self.integral_rate
        put(self, "integral_rate", _vec("integral_rate", ir, n, positive=False))
        il = inf if self.integral_limit is None else self.integral_limit
        put(self, "integral_limit", _vec("integral_limit", il, n, allow_inf=True))
        tl = inf if self.torque_limit is None else self.torque_limit
        put(self, "torque_limit", _vec("torque_limit", tl, n, allow_inf=True))
        sl = inf if self.torque_step_limit is None else self.torque_step_limit
        put(self, "torque_step_limit", _vec("torque_step_limit", sl, n, allow_inf=True))
        i0 = np.zeros(n) if self.integral0 is None else np.asarray(self.integral0, dtype=float)
        if i0.shape != (n,) or not np.isfinite(i0).all():
            raise ConfigError("controller.gains.integral0", self.integral0, f"{n} finite numbers")
        put(self, "integral0", i0)
        dz = 0.0 if self.dead_zone is None else self.dead_zone
        put(self, "dead_zone", _vec("dead_zone", dz, n, positive=False))
        if (self.beta0 > self.upper_beta).any() or (self.d0 > self.upper_d).any():
            raise ConfigError(
                "controller.gains.beta0", self.beta0.tolist(), "initial estimates within bounds"
            )

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.kp.shape[0]

    def for_joint(self, i: int) -> dict:
        """The gains of joint i alone (scalars and (3,) vectors), for one joint's servo."""
        return {
            "kp": float(self.kp[i]),
            "kd": float(self.kd[i]),
            "gamma": self.gamma,
            "gain_beta": self.gain_beta[i].copy(),
            "gain_d": self.gain_d[i].copy(),
            "epsilon_decay": float(self.epsilon_decay[i]),
            "epsilon0": float(self.epsilon0[i]),
            "beta0": self.beta0[i].copy(),
            "d0": self.d0[i].copy(),
            "sigma": float(self.sigma[i]),
            "upper_beta": self.upper_beta[i].copy(),
            "upper_d": self.upper_d[i].copy(),
            "gain_limit": float(self.gain_limit[i]),
            "integral_rate": float(self.integral_rate[i]),
            "integral_limit": float(self.integral_limit[i]),
            "torque_limit": float(self.torque_limit[i]),
            "integral0": float(self.integral0[i]),
            "torque_step_limit": float(self.torque_step_limit[i]),
            "dead_zone": float(self.dead_zone[i]),
        }


@dataclass(frozen=True)
class GainRules:
    """Factors of the default-gain rules (module docstring). All dimensionless unless noted."""

    bandwidth_factor: float = 0.05  # ω T
    gamma_factor: float = 2.0  # γ ω
    adaptation_rate: float = 200.0  # Γ / τ_r [1/(rad·s)]
    epsilon0_factor: float = 1.0e-3  # ε(t0) / τ_r [rad]
    epsilon_decay: float = 2.0  # g [1/s]
    floor_margin: float = 0.05  # η: k_max γ T / m̄
    sigma: float = 0.05  # [1/s] leakage in the sampled law
    integral_factor: float = 0.2  # κ_I / ω in the sampled law
    dead_zone_factor: float = 3.0  # Δ / σ_z in the sampled law (noise_dead_zone)


LAWS = ("paper", "sampled")


def default_gains(
    rough_inertia: ArrayLike,
    rated_torque: ArrayLike,
    control_period: float,
    law: str = "sampled",
    rules: GainRules | None = None,
    torque_limit: np.ndarray | None = None,
) -> AdaptiveGains:
    """Default gains from rough inertias, rated torques and the control period.

    Args:
        rough_inertia: m̄_i, shape (n,) [kg·m²].
        rated_torque: τ_r,i, shape (n,) [N·m].
        control_period: T [s] (in continuous mode: the period the gains are designed for).
        law: ``"paper"`` (pure law of (3.13)–(3.16): ε → 0, no leakage, no projection) or
            ``"sampled"`` (boundary-layer floor, σ-modification, projection, integral sliding
            variable; the default for sampled loops).
        rules: Factors of the rules; defaults of :class:`GainRules`.
        torque_limit: τ_max,i of the drives (n,) [N·m]; default: the rated torques.

    Returns:
        The gains.
    """
    rules = rules or GainRules()
    m = _vec("rough_inertia", rough_inertia, np.size(rough_inertia))
    n = m.shape[0]
    tr = _vec("rated_torque", rated_torque, n)
    if not (np.isfinite(control_period) and control_period > 0):
        raise ConfigError("simulation.control_rate", control_period, "a period > 0 [s]")
    if law not in LAWS:
        raise ConfigError("controller.law", law, f"one of {list(LAWS)}")
    omega = rules.bandwidth_factor / control_period
    gamma = rules.gamma_factor / omega
    rate = rules.adaptation_rate * np.repeat(tr[:, None], 3, axis=1)
    sampled = law == "sampled"
    k_max = rules.floor_margin * m / (gamma * control_period)
    return AdaptiveGains(
        kp=m * omega**2,
        kd=2.0 * m * omega,
        gamma=gamma,
        gain_beta=rate,
        gain_d=rate.copy(),
        epsilon_decay=np.full(n, rules.epsilon_decay),
        epsilon0=rules.epsilon0_factor * tr,
        sigma=np.full(n, rules.sigma if sampled else 0.0),
        upper_beta=np.repeat(tr[:, None], 3, axis=1) if sampled else None,  # type: ignore[arg-type]  # None: the default
        upper_d=np.repeat(tr[:, None], 3, axis=1) if sampled else None,  # type: ignore[arg-type]  # None: the default
        gain_limit=k_max if sampled else None,  # type: ignore[arg-type]  # None: the default
        integral_rate=rules.integral_factor * omega if sampled else None,  # type: ignore[arg-type]  # None: the default
        integral_limit=tr / k_max if sampled else None,  # type: ignore[arg-type]  # None: the default
        torque_limit=tr if torque_limit is None else torque_limit,
    )


def bumpless_start(gains: AdaptiveGains, holding_torque: ArrayLike) -> AdaptiveGains:
    """The gains with initial states that make each servo apply its drive's holding torque.

    Industrial drives start from the torque they already produce (brake release with the
    holding torque measured, or an integrator preset: Åström & Hägglund, *Advanced PID
    Control*, ch. 3, "bumpless transfer"). Here each drive's measured holding torque τ_h,i
    (the static torque of :mod:`adcc.procedures.identification`) sets
    β̂_i,1(t0) = max(|τ_h,i| + h_i, √(ε_i(t0) k_max,i)), so that ρ̂_i(t0) ≥ |τ_h,i| (the state
    starts inside the boundary layer, where adaptation rests), with a headroom
    h_i = min(k_max,i Δ_i, ½ (τ_r,i − |τ_h,i|)): Δ_i (the noise dead zone, (S10)) between the
    holding point z = τ_h/k_max and the layer's edge, so that noise on z neither saturates the
    compensation nor drives the adaptation, but never more than half the room left below the
    projection bound τ_r,i (which the estimate must stay away from); and the floor
    ε_eff = ρ̂²/k_max is active (the layer gain is k_max whatever ε(t) does later), and
    ∫e1(t0) = −τ_h,i / (k_max,i κ_I,i),
    so that at e = 0 the compensation is u_i = −k_max,i κ_I,i ∫e1 = τ_h,i: the first torque
    holds the arm where it is. Only for the law with the floor and the integral sliding variable
    (k_max finite, κ_I > 0); other gains are returned unchanged.

    Args:
        gains: The gains (their β̂(t0) and ∫e1(t0) are replaced).
        holding_torque: τ_h (n,) [N·m], what each drive measured it holds at t0.
    """
    tau = np.asarray(holding_torque, dtype=float)
    if not ((gains.integral_rate > 0).all() and np.isfinite(gains.gain_limit).all()):
        return gains
    beta0 = gains.beta0.copy()
    floor = np.sqrt(gains.epsilon0 * gains.gain_limit)  # ρ̂ from which ε_eff = ρ̂²/k_max
    room = np.maximum(gains.upper_beta[:, 0] - np.abs(tau), 0.0)
    # (T2) with the headroom k_max Δ, at most half the room left below the bound
    hold = np.abs(tau) + np.minimum(gains.gain_limit * gains.dead_zone, 0.5 * room)
    beta0[:, 0] = np.minimum(np.maximum.reduce([beta0[:, 0], hold, floor]),
                             gains.upper_beta[:, 0])  # fmt: skip
    integral0 = -tau / (gains.gain_limit * gains.integral_rate)
    bound = gains.integral_limit / gains.integral_rate
    integral0 = np.clip(integral0, -bound, bound)
    fields = {f: getattr(gains, f) for f in gains.__dataclass_fields__}
    fields.update(beta0=beta0, integral0=integral0)
    return AdaptiveGains(**fields)


def noise_dead_zone(
    gamma: float,
    control_period: float,
    position_noise: ArrayLike = 0.0,
    resolution: ArrayLike = 0.0,
    velocity: str = "true",
    velocity_cutoff_hz: float | None = None,
    factor: float = GainRules.dead_zone_factor,
) -> np.ndarray:
    """The dead zone Δ_i = factor · σ_z,i [rad] from each joint's own encoder, (S10).

    A drive knows its encoder's noise floor (its datasheet, or the spread of its readings at
    rest): σ_q,i [rad] of noise and a quantization step r_i (uniform error, r/√12). It knows how
    it forms its velocity: the true q̇ (σ_v = 0), or differenced positions
    v_k = (q_k − q_{k−1})/T, σ_v = √2 σ_p / T, through a first-order low-pass with
    α = 1 − exp(−2π f_c T), which leaves σ_v = σ_p √(2α²/(2 − α)) / T. With z = e1 + γ e2 + κ_I∫e1
    the integral averages the noise away, so σ_z ≤ σ_p + γ σ_v (the two are correlated; the sum
    is the bound). The reference is not a joint sensor: force-sensor noise reaches z only
    through the planner's q_d, which the generator filters (docs/adaptation.md).

    Args:
        gamma: γ [s].
        control_period: T [s].
        position_noise: σ_q,i [rad], one number or one per joint.
        resolution: r_i [rad], one number or one per joint.
        velocity: ``"true"`` or ``"differenced"``.
        velocity_cutoff_hz: f_c [Hz] of the velocity filter; None: none.
        factor: Δ / σ_z (3: a Gaussian z passes Δ in 0.27 % of the samples, and then by
            little: the mean drive it leaves is 8e-4 σ_z).

    Returns:
        Δ (n,) or a scalar array [rad]; 0 where the encoder is ideal.
    """
    sq = np.asarray(position_noise, dtype=float)
    r = np.asarray(resolution, dtype=float)
    sp = np.sqrt(sq**2 + r**2 / 12.0)
    if velocity == "differenced":
        a = 1.0 if not velocity_cutoff_hz else 1.0 - np.exp(-2 * np.pi * velocity_cutoff_hz
                                                            * control_period)  # fmt: skip
        sv = sp * np.sqrt(2.0 * a * a / (2.0 - a)) / control_period
    else:
        sv = np.zeros_like(sp)
    return factor * (sp + gamma * sv)


def round_up_inertia(diagonal: ArrayLike, significant: int = 1) -> np.ndarray:
    """Round inertias up to ``significant`` figures, with a floor of 1e-3 kg·m².

    What a drive reports of what it measured (two figures, :mod:`identification`), or what a
    user reads off a datasheet (one figure, the ``rough_inertia: model`` option).
    """
    d = np.maximum(np.asarray(diagonal, dtype=float), 1.0e-3)
    exp = np.floor(np.log10(d)) - (significant - 1)
    scale = 10.0**exp
    return np.round(np.ceil(d / scale - 1e-9) * scale, 12)


#: How :class:`AdaptiveGains` checks each gain a scenario may set: (shape, > 0, inf allowed),
#: shape ``vec`` (one per joint) or ``mat`` (3 per joint); the spec checks with the same rules.
GAIN_RULES = {
    "kp": ("vec", True, False), "kd": ("vec", True, False), "gamma": ("scalar", True, False),
    "gain_beta": ("mat", False, False), "gain_d": ("mat", False, False),
    "epsilon_decay": ("vec", True, False), "epsilon0": ("vec", True, False),
    "beta0": ("mat", False, False), "d0": ("mat", False, False),
    "sigma": ("vec", False, False), "upper_beta": ("mat", False, True),
    "upper_d": ("mat", False, True), "gain_limit": ("vec", True, True),
    "integral_rate": ("vec", False, False), "integral_limit": ("vec", True, True),
    "integral0": ("any", False, False), "dead_zone": ("vec", False, False),
}  # fmt: skip


def check_gain(name: str, value: Any, n: int | None) -> str | None:
    """Why ``value`` is not a valid gain ``name`` of an n-joint servo (:data:`GAIN_RULES`, the
    checks of :class:`AdaptiveGains`), or None."""
    shape, positive, allow_inf = GAIN_RULES[name]
    if any(isinstance(v, float) and math.isnan(v) for v in _flat(value)):
        return "NaN"
    size = n or (len(value) if isinstance(value, list) else 1)
    try:
        if shape == "vec":
            _vec(name, value, size, positive, allow_inf)
        elif shape == "mat":
            _mat(name, value, size, allow_inf)
        elif shape == "scalar":
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(name, value, "a finite number > 0 [s]")
        else:
            arr = np.asarray(value, dtype=float)
            if arr.ndim > 1 or (arr.ndim == 1 and arr.shape != (size,)) \
                    or not np.isfinite(arr).all():  # fmt: skip
                raise ConfigError(name, value, f"a number or a list of {size} finite numbers")
    except ConfigError as err:
        return err.expected
    return None


def _flat(value):
    if isinstance(value, list):
        for v in value:
            yield from _flat(v)
    else:
        yield value


#: A gain of 3 per joint: one number (all), 3 numbers (each joint), or n rows of 3.
Triple = float | list[float] | list[list[float]]


class DesignGains(Spec):
    """``controller.gains`` that every controller takes: what its default design starts from.

    Infinite values are allowed where a gain means "no limit" (``.inf``); NaN never is.
    """

    model_config = Spec.model_config | {"allow_inf_nan": True}

    #: m̄_i [kg·m²]: a guess (one number or one per joint), ``identify`` (the default: each
    #: drive measures it, :mod:`adcc.procedures.identification`) or ``model`` (diag M(q0) of
    #: the arm's model without payload, rounded up: reads the model, asked for by name).
    rough_inertia: PerJointPositive | Literal["identify", "model"] | None = Field(
        None, json_schema_extra=expect("'identify', 'model', or a number > 0 or a list of "
                                       "numbers > 0, one per joint [kg·m²]"))  # fmt: skip
    #: τ_r,i [N·m] (default: the arm's rated torques, the URDF's effort limits).
    rated_torque: PerJointPositive | None = None

    @field_validator("rough_inertia", "rated_torque")
    @classmethod
    def _design_values(cls, value, info: ValidationInfo):
        """Finite values > 0, one per joint."""
        if value is None or isinstance(value, str):
            return value
        values = value if isinstance(value, list) else [value]
        if not all(np.isfinite(v) and v > 0 for v in values):
            raise refuse("a number > 0 or a list of numbers > 0, one per joint")
        why = per_joint_length(value, joints(info), "numbers > 0")
        if why:
            raise refuse(why)
        return value

    def design_overrides(self) -> dict:
        """The gains given that the per-joint design (:class:`AdaptiveGains`) takes, by name
        (``rough_inertia`` and ``rated_torque`` feed the design itself: not among them)."""
        names = set(AdaptiveGains.__dataclass_fields__) - {"torque_limit", "torque_step_limit"}
        return {k: v for k, v in self.model_dump().items() if k in names and v is not None}


class AdaptiveGainsSpec(DesignGains):
    """``controller.gains`` of the paper's servo and its per-joint relatives (every gain
    optional; the defaults come from the rules of this module's docstring).

    Infinite values are allowed where they mean "no limit" (``upper_beta``, ``upper_d``,
    ``gain_limit``, ``integral_limit``: ``.inf``, as the paper's law has); NaN never.
    """

    #: K_P,i of (3.5) [N·m/rad], one number or one per joint; null: m̄_i ω² with ω = 0.05/T
    #: (docs/derivation.md §8).
    kp: list[float] | float | None = None
    #: K_D,i of (3.5) [N·m·s/rad], one number or one per joint; null: 2 m̄_i ω (critically damped).
    kd: list[float] | float | None = None
    #: γ of the sliding variable z = e1 + γ e2 (N6) [s], one for all joints; null: 2/ω.
    gamma: float | None = None
    #: Γ_i of (3.15), the adaptation rates of β̂_i [N·m/(rad·s), N·m/(rad²·s), N·m·s/(rad²·s)], one
    #: number, 3 numbers (each joint) or a row of 3 per joint; null: 200 τ_r,i each.
    gain_beta: Triple | None = None
    #: Γ̄_i of (3.16), the adaptation rates of d̂_i (units and shapes of gain_beta); null: 200 τ_r,i
    #: each.
    gain_d: Triple | None = None
    #: g_i of (3.14) [1/s], the decay rate of ε_i, one number or one per joint; null: 2.
    epsilon_decay: list[float] | float | None = None
    #: ε_i(t0) of (3.14) [N·m·rad], one number or one per joint; null: 1e-3 τ_r,i.
    epsilon0: list[float] | float | None = None
    #: β̂_i(t0), the first estimate of β of (3.12) [N·m, N·m/rad, N·m·s/rad], one number, 3 numbers
    #: (each joint) or a row of 3 per joint; null: 0, with start: bumpless β̂_i,1(t0) holding the
    #: drive's holding torque.
    beta0: Triple | None = None
    #: d̂_i(t0), the first estimate of d_i of (2.2) [N·m, N·m/rad, N·m·s/rad], one number, 3 numbers
    #: (each joint) or a row of 3 per joint; null: 0.
    d0: Triple | None = None
    #: σ_i [1/s], the leakage of the σ-modification (docs/derivation.md §6.2), one number or one per
    #: joint; null: 0.05 with the sampled law, 0 (the paper's) with law: paper.
    sigma: list[float] | float | None = None
    #: Projection bound of each entry of β̂_i (units of beta0; .inf: none; §6.2), one number, 3
    #: numbers (each joint) or a row of 3 per joint; null: τ_r,i with the sampled law, .inf with
    #: law: paper.
    upper_beta: Triple | None = None
    #: Projection bound of each entry of d̂_i (units of d0; .inf: none; §6.2), one number, 3 numbers
    #: (each joint) or a row of 3 per joint; null: τ_r,i with the sampled law, .inf with law: paper.
    upper_d: Triple | None = None
    #: k_max,i [N·m/rad], the boundary layer's gain limit (§6.1, (S6)), one number or one per joint,
    #: .inf: none; null: 0.05 m̄_i/(γ T) with the sampled law, .inf (ε_i → 0) with law: paper.
    gain_limit: list[float] | float | None = None
    #: κ_I,i [1/s] of the integral sliding variable z = e1 + γ e2 + κ_I ∫e1 (§6.3), one number or
    #: one per joint; null: 0.2 ω with the sampled law, 0 (the paper's z, N6) with law: paper.
    integral_rate: list[float] | float | None = None
    #: Anti-windup bound on |κ_I,i ∫e1| [rad], one number or one per joint, .inf: none; null:
    #: τ_r,i / k_max,i with the sampled law, .inf with law: paper.
    integral_limit: list[float] | float | None = None
    #: ∫e1(t0) [rad·s], one number or one per joint; null: 0, with start: bumpless and the sampled
    #: law −τ_h,i/(k_max,i κ_I,i), so that the first torque holds the arm (dob_decentralized: 0).
    integral0: list[float] | float | None = None
    #: Δ_i [rad], the noise dead zone of the adaptation (docs/derivation.md §6.5, (S10)): one
    #: number or one per joint; ``auto`` (the default, null): with the sampled law, from each
    #: joint's own encoder (``sensors.encoders``), 3 σ of the noise it puts on z, 0 with ideal
    #: encoders; the paper's pure law (``controller.law: paper``) has no Δ.
    dead_zone: list[float] | float | Literal["auto"] | None = None

    @field_validator(*GAIN_RULES)
    @classmethod
    def _gain_values(cls, value, info: ValidationInfo):
        """The checks of :class:`AdaptiveGains`, for the arm of the scenario."""
        if value is None or (isinstance(value, str) and info.field_name == "dead_zone"):
            return value
        name = cast(str, info.field_name)  # a field validator's: always set
        why = check_gain(name, value, joints(info))
        if why == "NaN":
            raise refuse(_describe_rule(name), ".nan is not a gain (.inf is: no limit)")
        if why:
            raise refuse(why)
        return value


def _describe_rule(name: str) -> str:
    shape, positive, allow_inf = GAIN_RULES[name]
    bound = "> 0" if positive else ">= 0"
    inf = " (.inf: no limit)" if allow_inf else ""
    if shape == "mat":
        return f"a number {bound}, 3 numbers or a row of 3 per joint{inf}"
    if shape == "scalar":
        return f"a number {bound}"
    return f"a number {bound} or a list of numbers {bound}, one per joint{inf}"


class JointPDGains(DesignGains):
    """``controller.gains`` of a joint PD (``pd``, ``pd_gravity``; the null-space PD of the
    task-space laws): K_P [N·m/rad] and K_D [N·m·s/rad], one number or one per joint; default
    the paper's servo's rule (K_P = m̄ ω², K_D = 2 m̄ ω)."""

    #: K_P,i [N·m/rad] of the joint PD (task-space laws: on the null space; admittance: its inner
    #: loop), one number or one per joint; null: m̄_i ω² with ω = 0.05/T.
    kp: list[float] | float | None = None
    #: K_D,i [N·m·s/rad] of the joint PD, one number or one per joint; null: 2 m̄_i ω.
    kd: list[float] | float | None = None

    @field_validator("kp", "kd")
    @classmethod
    def _pd_values(cls, value, info: ValidationInfo):
        """Finite values > 0, one per joint."""
        if value is None:
            return value
        name = cast(str, info.field_name)  # a field validator's: always set
        why = check_gain(name, value, joints(info))
        if why == "NaN":
            raise refuse(_describe_rule(name))
        if why:
            raise refuse(why)
        return value


class BandwidthGains(DesignGains):
    """``controller.gains`` of a law tuned by one bandwidth: ω [rad/s] (default 0.05/T, the
    per-joint design's) and the damping ratio ζ [-] (default 1: critically damped)."""

    #: ω [rad/s] the law is tuned for (computed_torque: K_P = ω², K_D = 2ζω; task-space laws:
    #: K = ω²Λ₀, D = 2ζωΛ₀); null: 0.05/T, the per-joint design's.
    bandwidth: float | None = Field(None, gt=0.0, allow_inf_nan=False)
    #: ζ [-] of that tuning (K_D = 2ζω, D = 2ζωΛ₀); 1: critically damped.
    damping_ratio: float = Field(1.0, gt=0.0, allow_inf_nan=False)

    def omega(self, control_period: float) -> float:
        """ω [rad/s]: the given bandwidth, or the per-joint design's 0.05/T."""
        return 0.05 / control_period if self.bandwidth is None else float(self.bandwidth)


class TaskSpaceGains(BandwidthGains, JointPDGains):
    """``controller.gains`` of a task-space law (``impedance``, ``hybrid``, ``parallel``):
    K = ω²Λ₀ and D = 2ζωΛ₀ at the start posture (``bandwidth`` ω, ``damping_ratio`` ζ), and
    the joint PD (``kp``, ``kd``) that holds a redundant arm's self-motion in the null space."""


def force_bandwidth_default(control_period: float) -> float:
    """λ [1/s] of the force loops by default: ω/5 of the per-joint design (0.2 · 0.05/T)."""
    return 0.2 * 0.05 / control_period


class ForceLoopGains(TaskSpaceGains):
    """``controller.gains`` of a task-space law with a force PI loop (``hybrid``,
    ``parallel``): its pole λ_f (``force_bandwidth`` [1/s], default ω/5 = 0.01/T), its
    anti-windup bound (``force_limit`` [N], default 100) and its proportional gain
    (``force_proportional`` k_fp [-], default 0: the feedforward f_nd carries it)."""

    #: λ_f [1/s], the pole of the force PI loop (k_fi = λ_f (k_n + k_f) / k_f); null: ω/5 = 0.01/T.
    force_bandwidth: float | None = Field(None, gt=0.0, allow_inf_nan=False)
    #: Anti-windup bound [N] on the force loop's integral term |k_fi ∫(f_nd − f_m) dt|.
    force_limit: float = Field(100.0, gt=0.0)
    #: k_fp [-], the force loop's proportional gain on f_nd − f_m; 0: none (the feedforward f_nd
    #: carries it).
    force_proportional: float = Field(0.0, ge=0.0, allow_inf_nan=False)

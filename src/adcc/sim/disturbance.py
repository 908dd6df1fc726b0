"""Input disturbance d of (2.1), of the class bounded by (2.2), and joint friction.

d_i(t, q, q̇) = d¹_i + d²_i q_i + d³_i q̇_i + a_i sin(2π t / P_i)   [N·m]

so that |d_i| ≤ (d¹_i + |a_i|) + d²_i |q_i| + d³_i |q̇_i|: the per-joint ("decentralized") form
of (2.2), with each joint's disturbance depending on the activity of that joint only, as the
paper's motivation says. Positive d³ is anti-damping, the hardest sign for the controller. The
sine (``plant.disturbance.sine: {amplitude, period}``) is a time-varying load that no constant
estimate can cancel: what adaptation has to follow.

Joint friction (``plant.friction``, :class:`JointFriction`) is a plant law of its own,
τ_f,i = −b_i q̇_i − f_c,i tanh(q̇_i / v_s,i): always dissipative, inside the (2.2) class
(viscous within the d³ |q̇| bound, Coulomb within the constant d¹).
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field, ValidationInfo, field_validator

from adcc._jit import inline
from adcc.exceptions import ConfigError
from adcc.spec import Spec, joints, per_joint_length, refuse

_Positive = Annotated[float, Field(gt=0.0)]
_NonNegative = Annotated[float, Field(ge=0.0)]


def _per_joint_check(value, info: ValidationInfo):
    why = per_joint_length(value, joints(info))
    if why:
        raise refuse(why)
    return value


class SineSpec(Spec):
    """``plant.disturbance.sine``: a(t) = amplitude sin(2π t / period) per joint."""

    #: a_i [N·m], one number or one per joint.
    amplitude: list[float] | float
    #: P_i [s] > 0, one number or one per joint.
    period: list[_Positive] | _Positive

    _joints = field_validator("amplitude", "period")(_per_joint_check)


class DisturbanceSpec(Spec):
    """``plant.disturbance``: d¹, d², d³ of (2.2) per joint, and a time-varying sine."""

    #: d¹_i of (2.2) [N·m], a constant torque, one number or one per joint; null: 0.
    constant: list[float] | float | None = None
    #: d²_i of (2.2) [N·m/rad], the term d²_i q_i, one number or one per joint; null: 0.
    position: list[float] | float | None = None
    #: d³_i of (2.2) [N·m·s/rad], the term d³_i q̇_i (> 0: anti-damping), one number or one per
    #: joint; null: 0.
    velocity: list[float] | float | None = None
    #: a_i sin(2π t / P_i) [N·m], a time-varying load that no constant estimate cancels; null: none.
    sine: SineSpec | None = None

    _joints = field_validator("constant", "position", "velocity")(_per_joint_check)


class FrictionSpec(Spec):
    """``plant.friction``: τ_f,i = −b_i q̇_i − f_c,i tanh(q̇_i / v_s) of each joint.

    ``viscous`` b [N·m·s/rad] and ``coulomb`` f_c [N·m]: one number or one per joint, ≥ 0;
    ``smoothing_velocity`` v_s [rad/s] > 0 (one or per joint) of the tanh.
    """

    #: b_i [N·m·s/rad] ≥ 0, one number or one per joint; 0: none.
    viscous: list[_NonNegative] | _NonNegative = 0.0
    #: f_c,i [N·m] ≥ 0, one number or one per joint; 0: none.
    coulomb: list[_NonNegative] | _NonNegative = 0.0
    #: v_s,i [rad/s] of the tanh that smooths the Coulomb term, one number or one per joint (a
    #: smaller one needs more physics steps).
    smoothing_velocity: list[_Positive] | _Positive = 0.01

    _joints = field_validator("viscous", "coulomb", "smoothing_velocity")(_per_joint_check)


#: Length of the disturbance's parameter block per joint: [d¹, d², d³, a, ω] (each n long).
PARAMS_PER_JOINT = 5


@inline
def compute_disturbance(
    dp: np.ndarray, n: int, t: float, q: np.ndarray, v: np.ndarray, out: np.ndarray
) -> None:
    """d_i(t, q, q̇) [N·m] of every joint into out (n,), from the block
    dp = [d¹, d², d³, a, ω = 2π/P] (5n,).

    All joints at once, the linear part in a loop of its own: written per joint with the sine's
    test inside, this law and the friction's took 4.3 ms per 40,000 RK4 stages (a 10 s UR5 run)
    in a microbenchmark, and 0.8 ms so (the same numbers: each d_i is summed in the same
    order).
    """
    for i in range(n):
        out[i] = dp[i] + dp[n + i] * q[i] + dp[2 * n + i] * v[i]
    for i in range(n):
        a = dp[3 * n + i]
        if a != 0.0:  # most runs have no sine: skip its sin()
            out[i] += a * math.sin(dp[4 * n + i] * t)


class InputDisturbance:
    """Disturbance torque added to the actuator torque.

    Args:
        n: Number of joints.
        constant: d¹ (n,) [N·m].
        position: d² (n,) [N·m/rad].
        velocity: d³ (n,) [N·m·s/rad].
        amplitude: a (n,) [N·m] of the sine.
        period: P (n,) [s] of the sine (> 0 where a ≠ 0).
    """

    def __init__(self, n: int, constant=None, position=None, velocity=None, amplitude=None,
                 period=None):  # fmt: skip
        self.n = n
        self.constant = self._check("constant", constant)
        self.position = self._check("position", position)
        self.velocity = self._check("velocity", velocity)
        self.amplitude = self._check("sine.amplitude", amplitude)
        period = np.ones(n) if period is None else self._check("sine.period", period)
        if (period <= 0.0).any():
            raise ConfigError("plant.disturbance.sine.period", np.asarray(period).tolist(),
                              "periods > 0 [s]")  # fmt: skip
        self.period = period
        self.active = bool(np.any(self.constant) or np.any(self.position)
                           or np.any(self.velocity) or np.any(self.amplitude))  # fmt: skip

    def _check(self, name, value) -> np.ndarray:
        if value is None:
            return np.zeros(self.n)
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            arr = np.full(self.n, float(arr))
        if arr.shape != (self.n,) or not np.isfinite(arr).all():
            raise ConfigError(
                f"plant.disturbance.{name}", value, f"a number or a list of {self.n} finite numbers"
            )
        return arr

    def kernel_params(self) -> np.ndarray:
        """[d¹, d², d³, a, ω = 2π/P] (5n,) for :func:`compute_disturbance`."""
        return np.concatenate([self.constant, self.position, self.velocity, self.amplitude,
                               2.0 * np.pi / self.period])  # fmt: skip

    def compute(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """d(t, q, q̇), shape (n,) [N·m]."""
        q = np.ascontiguousarray(q, dtype=float)
        v = np.ascontiguousarray(v, dtype=float)
        out = np.zeros(self.n)
        compute_disturbance(self.kernel_params(), self.n, float(t), q, v, out)
        return out


#: Length of the friction's parameter block per joint: [b, f_c, v_s] (each n long).
FRICTION_PER_JOINT = 3


@inline
def compute_friction(fp: np.ndarray, n: int, v: np.ndarray, out: np.ndarray) -> None:
    """τ_f,i = −b_i q̇_i − f_c,i tanh(q̇_i / v_s,i) [N·m] of every joint into out (n,), from
    fp = [b, f_c, v_s] (3n,) (all joints at once, as :func:`compute_disturbance`)."""
    for i in range(n):
        out[i] = -fp[i] * v[i]
    for i in range(n):
        c = fp[n + i]
        if c != 0.0:
            out[i] -= c * math.tanh(v[i] / fp[2 * n + i])


class JointFriction:
    """Joint friction of the plant: viscous and (smoothed) Coulomb, per joint.

    τ_f,i(q̇_i) = −b_i q̇_i − f_c,i tanh(q̇_i / v_s,i)   [N·m]

    It always dissipates (q̇_i τ_f,i ≤ 0) and vanishes at rest, so the holding torque a drive
    measures at rest does not see it. In the terms of (2.2): |τ_f,i| ≤ f_c,i + b_i |q̇_i|, i.e.
    viscous friction is inside the d³ q̇ bound and Coulomb friction inside the constant d¹.
    The smoothing makes the friction a stiff law near q̇ = 0 (slope b + f_c/v_s): the engine
    splits its physics step where that slope needs it (:attr:`slope`).

    Args:
        n: Number of joints.
        viscous: b (n,) or one number [N·m·s/rad], ≥ 0.
        coulomb: f_c (n,) or one number [N·m], ≥ 0.
        smoothing_velocity: v_s (n,) or one number [rad/s], > 0.
    """

    def __init__(self, n: int, viscous=None, coulomb=None, smoothing_velocity=0.01):
        self.n = n
        self.viscous = self._check("viscous", viscous, "numbers >= 0 [N·m·s/rad]")
        self.coulomb = self._check("coulomb", coulomb, "numbers >= 0 [N·m]")
        self.smoothing_velocity = self._check("smoothing_velocity", smoothing_velocity,
                                              "numbers > 0 [rad/s]", positive=True)  # fmt: skip
        self.active = bool(np.any(self.viscous) or np.any(self.coulomb))

    def _check(self, name, value, valid, positive=False) -> np.ndarray:
        if value is None:
            return np.zeros(self.n)
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            arr = np.full(self.n, float(arr))
        bad = arr.shape != (self.n,) or not np.isfinite(arr).all()
        if bad or (arr <= 0.0 if positive else arr < 0.0).any():
            raise ConfigError(f"plant.friction.{name}", value,
                              f"a number or a list of {self.n} {valid}")  # fmt: skip
        return arr

    @property
    def slope(self) -> np.ndarray:
        """The largest |∂τ_f,i/∂q̇_i| = b_i + f_c,i / v_s,i (at q̇_i = 0), (n,) [N·m·s/rad]."""
        return self.viscous + self.coulomb / self.smoothing_velocity

    def subset(self, joints: ArrayLike) -> JointFriction:
        """The friction of some joints only (e.g. one joint with the others locked)."""
        idx = np.asarray(joints, dtype=int)
        return JointFriction(idx.size, self.viscous[idx], self.coulomb[idx],
                             self.smoothing_velocity[idx])  # fmt: skip

    def kernel_params(self) -> np.ndarray:
        """[b, f_c, v_s] (3n,) for :func:`compute_friction`."""
        return np.concatenate([self.viscous, self.coulomb, self.smoothing_velocity])

    def compute(self, v: np.ndarray) -> np.ndarray:
        """τ_f(q̇), shape (n,) [N·m]."""
        v = np.ascontiguousarray(v, dtype=float)
        out = np.zeros(self.n)
        compute_friction(self.kernel_params(), self.n, v, out)
        return out

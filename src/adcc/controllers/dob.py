"""``dob_decentralized``: the paper's servo with a per-joint disturbance observer.

Each joint treats everything but its own inertia as a disturbance, m̄_i q̈_i = τ_i + d_i
(gravity, coupling, contact, friction, the plant's disturbance), and estimates it from its own
encoder and the torque its drive reports it applied (Ohnishi, Shibata & Murakami 1996):

    d̂_i = z_i + L m̄_i q̇_i,     ż_i = −L z_i − L (L m̄_i q̇_i + τ_m,i),

so that d/dt d̂_i = L (d_i − d̂_i): a first-order low-pass of d_i with bandwidth L. The torque is
τ_i = τ_servo,i − d̂_i, with τ_servo,i the paper's servo ((3.5), (3.13)–(3.16), the sampled
remedies of derivation §6) acting on what the observer leaves; the total is limited to ±τ_max.
This is the structure of Yang, Fukushima & Qin (IEEE TCST 20(5), 2012): a disturbance observer
plus an adaptive robust sliding term; here the sliding term is the paper's own, so it is also
"the paper's servo with a disturbance observer" — still decentralized and model-free (m̄_i is
the drive's identified inertia).

Design: L = ω (the servo's bandwidth, 0.05/T: the observer does not outrun the loop it serves;
a faster observer with m̄_i = M_ii against the coupled inertia is not covered by any check
here). Bumpless start: d̂_i(t0) = −τ_h,i (the holding torque the drive measured: at rest
d_i = −τ_i), and the servo starts from zero (∫e1(t0) = 0, ρ̂ at its floor), so that the first
torque is τ_h. The servo's anti-windup looks at its own part; with a rate limit it is told the
servo's share of the applied torque (τ_m,i + d̂_i).

Parameters: those of :class:`AdaptiveDecentralizedController`, then ``m̄ (n), L (n)``; state:
the servo's (8 per joint), then ``z (n)``; signals: the servo's and ``disturbance_estimate``
(n) [N·m].
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field

from adcc._jit import jit, kernel, stack_empty, view
from adcc.controllers import adaptive_law as law
from adcc.controllers.adaptive_decentralized import (
    JO,
    JS,
    OUT,
    PARAMS,
    SIGNALS,
    AdaptiveDecentralizedController,
    AdaptiveServoSpec,
    _joint,
    _put_signals,
)
from adcc.controllers.gains import AdaptiveGains, AdaptiveGainsSpec
from adcc.controllers.registry import CONTROLLERS
from adcc.layout import at
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP
from adcc.spec import Positive
from adcc.types import obs_torque

if TYPE_CHECKING:
    from adcc.controllers.design import ControllerDesign

#: Where d̂ (n) follows the servo's signals (:data:`SIGNALS`).
_S_DIST = SIGNALS.coefficients("size")
#: Where the observer's m̄ (n) and L (n) follow the servo's parameters (:data:`PARAMS`).
_P_OBSERVER = PARAMS.coefficients("size")


@jit
def _observer(p, s, obs, i, n):
    """(d̂_i [N·m], ż_i) of joint i from its state, its q̇_i and its drive's τ_m,i.

    The observer's parameters follow the servo's (``[n, jp_0 … jp_{n−1}]``): m̄ (n), then
    L (n); its state z (n) follows the servo's states.
    """
    k = at(_P_OBSERVER, n)
    mbar = p[k + i]
    gain = p[k + n + i]
    z = s[JS * n + i]
    v = obs[1 + n + i]
    d_hat = z + gain * mbar * v
    rate = -gain * z - gain * (gain * mbar * v + obs[obs_torque(n) + i])
    return d_hat, rate


@kernel(CONTROL_STEP)
def dob_step(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    dt: float,
    tau: np.ndarray,
    sig: np.ndarray,
) -> int:
    """Sampled step (signature CONTROL_STEP)."""
    n = int(p[0])
    m = obs_torque(n)
    out = stack_empty(JO)
    ds = stack_empty(JS)
    for i in range(n):
        jp, js = _joint(p, s, i)
        d_hat, rate = _observer(p, s, obs, i, n)
        law.joint_step(jp, js, obs[1 + i], obs[1 + n + i], ref[i], ref[n + i],
                       obs[m + i] + d_hat, dt, out, ds)  # fmt: skip
        limit = jp[law.JOINT.torque_limit]
        tau[i] = min(max(out[OUT.tau] - d_hat, -limit), limit)
        s[JS * n + i] += dt * rate
        if sig.size > 0:
            _put_signals(sig, i, n, out, js)
            sig[at(_S_DIST, n) + i] = d_hat
    return 0


@kernel(CONTROL_OUTPUT)
def dob_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """Torque at the current state (signature CONTROL_OUTPUT)."""
    n = int(p[0])
    m = obs_torque(n)
    out = stack_empty(JO)
    for i in range(n):
        jp, js = _joint(p, s, i)
        d_hat, _ = _observer(p, s, obs, i, n)
        law.joint_output(jp, js, obs[1 + i], obs[1 + n + i], ref[i], ref[n + i],
                         obs[m + i] + d_hat, out)  # fmt: skip
        limit = jp[law.JOINT.torque_limit]
        tau[i] = min(max(out[OUT.tau] - d_hat, -limit), limit)
        if sig.size > 0:
            _put_signals(sig, i, n, out, js)
            sig[at(_S_DIST, n) + i] = d_hat
    return 0


@kernel(CONTROL_DERIVATIVE)
def dob_derivative(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, ds: np.ndarray
) -> int:
    """State derivative (signature CONTROL_DERIVATIVE)."""
    n = int(p[0])
    m = obs_torque(n)
    out = stack_empty(JO)
    for i in range(n):
        jp, js = _joint(p, s, i)
        q, v, qd, vd = obs[1 + i], obs[1 + n + i], ref[i], ref[n + i]
        d_hat, rate = _observer(p, s, obs, i, n)
        law.joint_output(jp, js, q, v, qd, vd, obs[m + i] + d_hat, out)
        law.joint_rates(jp, js, q, v, qd, vd, out[OUT.z], out[OUT.rho],
                        out[OUT.saturated] > 0.0, view(ds, JS * i, JS * (i + 1)))  # fmt: skip
        ds[JS * n + i] = rate
    return 0


class DOBGains(AdaptiveGainsSpec):
    """``controller.gains`` of ``dob_decentralized``: the paper's servo's, and its observer's."""

    #: L_i [1/s], the observer's bandwidth (one number or one per joint; default ω = 0.05/T,
    #: the servo's: a faster observer is not covered by any check here).
    observer_bandwidth: list[Positive] | Positive | None = Field(None)


class DOBSpec(AdaptiveServoSpec):
    """``controller`` of ``dob_decentralized``."""

    #: The servo's gains (those of adaptive_decentralized) and the observer's bandwidth L_i.
    gains: DOBGains = DOBGains()


@CONTROLLERS.register
class DOBDecentralizedController(AdaptiveDecentralizedController):
    """The paper's servo plus a per-joint disturbance observer (module docstring).

    Args:
        gains: The servo's gains.
        inertia: m̄ (n,) [kg·m²] of the observers (the drives' identified inertias).
        bandwidth: L (n,) [1/s].
        disturbance0: d̂(t0) (n,) [N·m] (the bumpless start: −τ_h).
    """

    name = "dob_decentralized"
    namespace = "dob"
    Spec = DOBSpec
    step_kernel = dob_step
    output_kernel = dob_output
    derivative_kernel = dob_derivative
    signal_units: ClassVar[dict[str, str]] = {
        **AdaptiveDecentralizedController.signal_units,
        "disturbance_estimate": "N·m",
    }

    @classmethod
    def from_design(
        cls,
        design: ControllerDesign,
        spec: Any = None,  # a spec of cls.Spec, or None
    ) -> DOBDecentralizedController:
        """The per-joint design's gains, L = ω (or ``gains.observer_bandwidth``), the observer
        started on the holding torque."""
        g = design.gains
        n = g.n
        fields = {f: getattr(g, f) for f in AdaptiveGains.__dataclass_fields__}
        beta0 = g.beta0.copy()
        if np.isfinite(g.gain_limit).all():  # the floor only: the observer holds the load
            beta0[:, 0] = np.minimum(np.sqrt(g.epsilon0 * g.gain_limit), g.upper_beta[:, 0])
        fields.update(beta0=beta0, integral0=np.zeros(n))
        hold = np.zeros(n) if design.holding_torque is None else design.holding_torque
        given = None if spec is None else spec.gains.observer_bandwidth
        bandwidth = np.broadcast_to(np.asarray(0.05 / design.control_period if given is None
                                               else given, dtype=float), (n,)).copy()  # fmt: skip
        return cls(AdaptiveGains(**fields), design.rough_inertia, bandwidth, -hold)

    def __init__(self, gains: AdaptiveGains, inertia, bandwidth, disturbance0):
        self.observer_inertia = np.asarray(inertia, dtype=float)
        self.observer_bandwidth = np.asarray(bandwidth, dtype=float)
        self.disturbance0 = np.asarray(disturbance0, dtype=float)
        super().__init__(gains)

    def compute_params(self) -> np.ndarray:
        return np.concatenate([super().compute_params(), self.observer_inertia,
                               self.observer_bandwidth])  # fmt: skip

    def compute_initial_state(self) -> np.ndarray:
        return np.concatenate([super().compute_initial_state(), self.disturbance0])  # q̇ = 0

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        return {**super().signal_shapes(), "disturbance_estimate": (self.n,)}

    def compute_initial_torque(self) -> np.ndarray:
        """τ at t0 with e = 0 and q̇ = 0: the servo's part minus d̂(t0) [N·m]."""
        return super().compute_initial_torque() - self.disturbance0

    def _joint_states(self) -> np.ndarray:
        return self.state[: JS * self.n].reshape(self.n, JS)

    def compute_gains_used(self, design: ControllerDesign) -> dict[str, Any]:
        """The servo's gains and the observer's bandwidth L [1/s]."""
        return {**super().compute_gains_used(design),
                "observer_bandwidth": self.observer_bandwidth.tolist()}  # fmt: skip

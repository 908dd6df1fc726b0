"""The paper's controller: per-joint PD plus adaptive smoothed sliding compensation.

τ = u − K_P e1 − K_D e2                                     (3.5)
u_i from (3.13) (sign corrected), ε_i from (3.14), β̂_i and d̂_i from (3.15)–(3.16).

Decentralized: the n-joint law is a loop of n joint servos
(:func:`adcc.controllers.adaptive_law.joint_step`), each reading its own joint's signals, gains
and states only. No model parameter enters.

Parameters ``p``: ``[n, jp_0 (31), …, jp_{n−1} (31)]``; state ``s``: ``[js_0 (8), …]``
(layouts in :mod:`adcc.controllers.adaptive_law`). Signals: ``u, z, rho, epsilon`` (n,) and
``beta_hat, d_hat`` (n, 3), the estimates after the step.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from adcc._jit import inline, jit, kernel, stack_empty, view
from adcc.controllers import adaptive_law as law
from adcc.controllers.controller import Controller, ControllerSpec
from adcc.controllers.gains import AdaptiveGains, AdaptiveGainsSpec
from adcc.controllers.registry import CONTROLLERS
from adcc.layout import at, joint_layout
from adcc.parts import (
    BUMPLESS,
    HAS_ESTIMATES,
    JOINT_GAINS,
    PAPER_GAINS,
    PER_JOINT,
    PLANS_CONTACT,
    Figure,
)
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP
from adcc.types import obs_torque

if TYPE_CHECKING:
    from adcc.sim.record import RunRecord

JP = law.JOINT_PARAMS
JS = law.JOINT_STATE
JO = law.JOINT_OUTPUT
OUT = law.OUT
STATE = law.STATE

#: The servo's signals, per joint: u, z, ρ̂, ε_eff (1 each), β̂ and d̂ (3 each).
SIGNALS = joint_layout("AdaptiveSignals", u=(0, 1), z=(0, 1), rho=(0, 1), epsilon=(0, 1),
                       beta_hat=(0, 3), d_hat=(0, 3))  # fmt: skip
_S_U, _S_Z, _S_RHO, _S_EPS, _S_BETA, _S_D = (SIGNALS.coefficients(k) for k in SIGNALS.fields)


#: The servo's parameters: ``[n, jp_0 (JP), …, jp_{n−1}]``; its state ``[js_0 (JS), …]``.
PARAMS = joint_layout("AdaptiveParams", n=(1, 0), joints=(0, JP))
_P_JOINTS = PARAMS.offset("joints", 0)


@inline
def _joint(p, s, i):
    """Joint i's gains (JP,) and state (JS,): views of the servo's parameters and state."""
    k = _P_JOINTS + JP * i
    return view(p, k, k + JP), view(s, JS * i, JS * (i + 1))


@jit
def _put_signals(sig, i, n, out, js):
    """Joint i's signals (:data:`SIGNALS`) from its output and its state after the step."""
    sig[at(_S_U, n) + i] = out[OUT.u]
    sig[at(_S_Z, n) + i] = out[OUT.z]
    sig[at(_S_RHO, n) + i] = out[OUT.rho]
    sig[at(_S_EPS, n) + i] = out[OUT.epsilon]
    for j in range(3):
        sig[at(_S_BETA, n) + 3 * i + j] = js[STATE.beta_hat + j]
        sig[at(_S_D, n) + 3 * i + j] = js[STATE.d_hat + j]


@kernel(CONTROL_STEP)
def adaptive_step(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    dt: float,
    tau: np.ndarray,
    sig: np.ndarray,
) -> int:
    """Sampled step of the n joint servos (signature CONTROL_STEP)."""
    n = int(p[0])
    m = obs_torque(n)
    out = stack_empty(JO)
    ds = stack_empty(JS)
    for i in range(n):
        jp, js = _joint(p, s, i)
        law.joint_step(jp, js, obs[1 + i], obs[1 + n + i], ref[i], ref[n + i], obs[m + i], dt,
                       out, ds)  # fmt: skip
        tau[i] = out[OUT.tau]
        if sig.size > 0:
            _put_signals(sig, i, n, out, js)
    return 0


@kernel(CONTROL_OUTPUT)
def adaptive_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """Torque at the current state (signature CONTROL_OUTPUT)."""
    n = int(p[0])
    m = obs_torque(n)
    out = stack_empty(JO)
    for i in range(n):
        jp, js = _joint(p, s, i)
        law.joint_output(jp, js, obs[1 + i], obs[1 + n + i], ref[i], ref[n + i], obs[m + i], out)
        tau[i] = out[OUT.tau]
        if sig.size > 0:
            _put_signals(sig, i, n, out, js)
    return 0


@kernel(CONTROL_DERIVATIVE)
def adaptive_derivative(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, ds: np.ndarray
) -> int:
    """State derivative (signature CONTROL_DERIVATIVE)."""
    n = int(p[0])
    m = obs_torque(n)
    out = stack_empty(JO)
    for i in range(n):
        jp, js = _joint(p, s, i)
        q, v, qd, vd = obs[1 + i], obs[1 + n + i], ref[i], ref[n + i]
        law.joint_output(jp, js, q, v, qd, vd, obs[m + i], out)
        law.joint_rates(jp, js, q, v, qd, vd, out[OUT.z], out[OUT.rho],
                        out[OUT.saturated] > 0.0, view(ds, JS * i, JS * (i + 1)))  # fmt: skip
    return 0


@jit
def _at_threshold(x, threshold, held):
    """Or into the (N,) flags ``held`` the rows of x (N, m) with a component at or above its
    threshold (m,): one pass over a strided record (numpy's reductions over the record's view
    cost about 2 ms per 10 s run)."""
    N, m = x.shape
    for k in range(N):
        for j in range(m):
            if x[k, j] >= threshold[j]:
                held[k] = True
                break


@jit
def _changes(x):
    """Whether some row of x (N, m) differs from the first (stops at the first change)."""
    N, m = x.shape
    for k in range(1, N):
        for j in range(m):
            if x[k, j] != x[0, j]:
                return True
    return False


@jit
def _driven(z, rho, gain_limit, dead_zone, out):
    """(N,) True where some joint's adaptation drive |z|_Φ,Δ (law.compute_adaptation_drive, the
    law's own function, on the recorded z and ρ̂ (N, n)) is positive."""
    N, n = z.shape
    for k in range(N):
        for i in range(n):
            if law.compute_adaptation_drive(z[k, i], rho[k, i], gain_limit[i], dead_zone[i]) > 0:
                out[k] = True
                break


#: Share of the run with an estimate on its projection bound above which a run warns.
BOUND_SHARE = 0.2


class AdaptiveServoSpec(ControllerSpec):
    """``controller`` of the paper's servo and of its per-joint relatives (``pid``,
    ``dob_decentralized``, ``adaptive_position``): the paper's gains and how the law is run."""

    #: ``paper``: (3.13)–(3.16) as derived (ε → 0, no leakage, no projection); ``sampled``:
    #: with the sampled-loop remedies (docs/derivation.md §6); ``auto``: ``sampled`` in
    #: sampled mode, ``paper`` in continuous mode.
    law: Literal["auto", "paper", "sampled"] = "auto"
    #: ``off``: the same gains with the estimates frozen at their initial values (Γ = Γ̄ = 0,
    #: σ = 0), to see what adaptation changes.
    adaptation: Literal["on", "off"] = "on"
    #: ``bumpless``: each servo starts from the torque its drive measured it holds at q0
    #: (docs/derivation.md §8); ``zero``: from zero torque (the arm sags at the start).
    start: Literal["bumpless", "zero"] = "bumpless"
    #: The paper's per-joint gains; each one left out follows the rules of adcc.controllers.gains
    #: (docs/derivation.md §8).
    gains: AdaptiveGainsSpec = AdaptiveGainsSpec()


@CONTROLLERS.register
class AdaptiveDecentralizedController(Controller):
    """Adaptive decentralized compliant controller of the paper, all joints at once.

    Args:
        gains: The gains and initial states (:class:`AdaptiveGains`).
    """

    name = "adaptive_decentralized"
    namespace = "adaptive"
    model_knowledge = "nothing"
    tags = frozenset({PLANS_CONTACT, PAPER_GAINS, HAS_ESTIMATES, BUMPLESS, PER_JOINT, JOINT_GAINS})
    Spec: ClassVar[type[ControllerSpec]] = AdaptiveServoSpec
    signal_units: ClassVar[dict[str, str]] = {
        "u": "N·m",
        "z": "rad",
        "rho": "N·m",
        "epsilon": "N·m·rad",
        "beta_hat": "N·m, N·m/rad, N·m·s/rad",
        "d_hat": "N·m, N·m/rad, N·m·s/rad",
    }
    step_kernel = adaptive_step
    output_kernel = adaptive_output
    derivative_kernel = adaptive_derivative

    def __init__(self, gains: AdaptiveGains):
        self.gains = gains
        super().__init__(gains.n)

    def compute_params(self) -> np.ndarray:
        g = self.gains
        rows = [law.pack_joint_params(g.for_joint(i)) for i in range(g.n)]
        return np.concatenate([[float(g.n)], *rows])  # PARAMS

    def compute_initial_state(self) -> np.ndarray:
        n = self.n
        k = _P_JOINTS
        return np.concatenate([law.initial_joint_state(self.params[k + JP * i : k + JP * (i + 1)])
                               for i in range(n)])  # fmt: skip

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        n = self.n
        return {k: (n,) if per == 1 else (n, per) for k, (_, per) in SIGNALS.fields.items()}

    def compute_initial_torque(self) -> np.ndarray:
        """τ at t0 with e = 0: u from the initial states (the bumpless start) [N·m]."""
        out = np.zeros(law.JOINT_OUTPUT)
        tau = np.zeros(self.n)
        state = self.compute_initial_state()
        for i in range(self.n):
            jp = self.params[_P_JOINTS + JP * i : _P_JOINTS + JP * (i + 1)]
            law.joint_output(jp, state[JS * i : JS * (i + 1)], 0.0, 0.0, 0.0, 0.0, 0.0, out)
            tau[i] = out[OUT.tau]
        return tau

    def continuous_resolution(
        self, state: np.ndarray, signals: np.ndarray, horizon: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The boundary layers' half-widths ε_eff,i/ρ̂_i in q [rad], and that over γ in q̇ [rad/s].

        (3.13) has a kink at ρ̂_i|z_i| = ε_eff,i: inside it u_i is the spring −(ρ̂²/ε) z_i, outside
        the constant −ρ̂_i sign z_i; in z = e1 + γ e2 the layer is ε_eff/ρ̂ wide on either side,
        so in q alone ε_eff/ρ̂ and in q̇ alone ε_eff/(ρ̂ γ). ε_i is taken where it will be after
        ``horizon`` (ε e^(−g horizon), (3.14); floored at ρ̂²/k_max as in ε_eff); a joint with
        ρ̂_i = 0 has no layer (inf).
        """
        sig = self.split_signals(np.asarray(signals, dtype=float))
        rho = np.abs(np.asarray(sig["rho"], dtype=float))
        g = self.gains
        eps = state.reshape(self.n, JS)[:, STATE.epsilon] * np.exp(
            -np.asarray(g.epsilon_decay, dtype=float) * horizon
        )
        eps = np.maximum(eps, rho * rho / np.asarray(g.gain_limit, dtype=float))
        with np.errstate(divide="ignore", invalid="ignore"):
            width = np.where(rho > 0.0, eps / rho, np.inf)
        return width, width / float(g.gamma)

    def _joint_states(self) -> np.ndarray:
        return self.state.reshape(self.n, JS)

    # -- what a finished run's estimates did ------------------------------------------------
    def _adapts(self) -> bool:
        g = self.gains
        return bool(np.any(np.asarray(g.gain_beta) > 0.0) or np.any(np.asarray(g.gain_d) > 0.0))

    def _estimates(self, record) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """(name, its bound's gain name, samples (N, n, 3), upper bounds (n, 3)) of β̂, d̂."""
        out = []
        g = self.gains
        for name, bound, ub in (("beta_hat", "upper_beta", g.upper_beta),
                                ("d_hat", "upper_d", g.upper_d)):  # fmt: skip
            x = record.signals.get(f"{self.namespace}.{name}")
            if x is not None and len(x) > 0 and ub is not None:
                out.append((name, bound, np.asarray(x, float).reshape(len(x), self.n, 3),
                            np.asarray(ub, float).reshape(self.n, 3)))  # fmt: skip
        return out

    @staticmethod
    def _bound_threshold(ub: np.ndarray) -> np.ndarray:
        """The value (n, 3) at which an estimate sits on its projection bound: a finite,
        positive bound to round-off (a bound of 0 switches its component off: inf, never)."""
        live = np.isfinite(ub) & (ub > 0.0)
        return np.where(live, ub, np.inf) * (1.0 - 1e-9)

    def compute_metrics(self, record: RunRecord) -> dict[str, float]:
        """``<namespace>.adapting_time`` [s]: the time during which the adaptation law of some
        joint was driven, i.e. its |z|_Φ,Δ (3.15)–(3.16), (S9)–(S10) was positive: z outside
        the floored boundary layer and the noise dead zone (where it is zero the estimates only
        leak back towards their start at σ, or stay); ``<namespace>.at_bound_time`` [s]: the
        time during which some estimate (β̂ or d̂) sat on its projection bound (``upper_beta``,
        ``upper_d``; finite and positive ones). None for a law that does not adapt
        (adaptation off, pid)."""
        if record.status != "ok":  # (a record that stopped early: no share of a run)
            return {}
        est = self._estimates(record)
        t = record.t
        z = record.signals.get(f"{self.namespace}.z")
        rho = record.signals.get(f"{self.namespace}.rho")
        if not est or z is None or rho is None or not self._adapts() or t.size < 2:
            return {}
        held = np.zeros(t.size, dtype=bool)
        for _, _, x, ub in est:
            _at_threshold(x.reshape(t.size, -1), self._bound_threshold(ub).ravel(), held)
        driven = np.zeros(t.size, dtype=bool)
        g = self.gains
        _driven(np.asarray(z, float).reshape(t.size, self.n),
                np.asarray(rho, float).reshape(t.size, self.n),
                np.ascontiguousarray(g.gain_limit, dtype=float),
                np.ascontiguousarray(g.dead_zone, dtype=float), driven)  # fmt: skip
        dt = float(t[-1] - t[0]) / (t.size - 1)
        ns = self.namespace
        return {f"{ns}.adapting_time": float(np.count_nonzero(driven) * dt),
                f"{ns}.at_bound_time": float(np.count_nonzero(held) * dt)}  # fmt: skip

    def compute_warnings(self, record: RunRecord, metrics: dict) -> list[str]:
        """Estimates on their projection bounds for more than :data:`BOUND_SHARE` of the
        run: the compensation is capped there, not adapted."""
        held = metrics.get(f"{self.namespace}.at_bound_time", 0.0)
        t = record.t
        if t.size < 2 or held <= BOUND_SHARE * float(t[-1] - t[0]):
            return []
        dt = float(t[-1] - t[0]) / (t.size - 1)
        worst = max(((name, bound, (i, c), float(np.count_nonzero(on[:, i, c]) * dt), ub[i, c])
                     for name, bound, x, ub in self._estimates(record)
                     for on in [x >= self._bound_threshold(ub)]
                     for i in range(self.n) for c in range(3)), key=lambda w: w[3])  # fmt: skip
        name, bound, (i, c), time, value = worst
        names = record.info.get("joint_names") or []  # the run's (a controller has none)
        joint = names[i] if i < len(names) else str(i + 1)
        return [f"the adaptive estimates sat on their projection bounds for {held:.3g} s of "
                f"{t[-1] - t[0]:.3g} s (joint {joint}'s {name}[{c}] for {time:.3g} s at "
                f"{bound} = {value:.4g}): the compensation is capped there, not adapted "
                f"(raise controller.gains.{bound}, or the load is more than the bounds "
                "allow)"]  # fmt: skip

    def compute_notes(self, record: RunRecord, metrics: dict) -> list[str]:
        """Estimates that never moved: what a run under a constant load shows."""
        if f"{self.namespace}.adapting_time" not in metrics:  # a law that does not adapt
            return []
        if any(_changes(x.reshape(len(x), -1)) for _, _, x, _ in self._estimates(record)):
            return []
        return ["the adaptive estimates did not move in this run: the servos' state stayed "
                "inside the floored boundary layer, where the adaptation law is zero; they "
                "move when the load changes (docs/adaptation.md)"]  # fmt: skip

    def compute_figures(self, record: RunRecord, metrics: dict) -> list[Figure]:
        """``adaptive_estimates.png``: β̂_i1, d̂_i1 and the boundary layer ε_i in use."""
        ns = self.namespace
        beta, d_hat, eps = (record.signal(f"{ns}.{k}") for k in ("beta_hat", "d_hat", "epsilon"))
        if beta is None or d_hat is None or eps is None:
            return []
        title = record.info.get("scenario", "")

        def draw(plt: Any) -> Any:
            from adcc.drawing import legend_outside, line, semilogy

            t = record.t
            fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
            for j in range(beta.shape[1]):
                line(a1, t, beta[:, j, 0], lw=1.0, label=f"joint {j + 1}")
                line(a2, t, d_hat[:, j, 0], lw=1.0)
                semilogy(a3, t, np.maximum(eps[:, j], 1e-300), lw=1.0)
            a1.set_ylabel(r"$\hat\beta_{i,1}$ [N·m]")
            legend_outside(a1)
            a1.set_title(f"{title}: adaptive estimates and boundary layer")
            a2.set_ylabel(r"$\hat d_{i,1}$ [N·m]")
            a3.set_ylabel(r"$\varepsilon_i$ in use [N·m·rad]")
            a3.set_xlabel("time [s]")
            return fig

        return [Figure("adaptive_estimates.png", draw)]

    @property
    def beta_hat(self) -> np.ndarray:
        """β̂_i, shape (n, 3) (a copy)."""
        return self._joint_states()[:, STATE.beta_hat : STATE.beta_hat + 3].copy()

    @property
    def d_hat(self) -> np.ndarray:
        """d̂_i, shape (n, 3) (a copy)."""
        return self._joint_states()[:, STATE.d_hat : STATE.d_hat + 3].copy()

    @property
    def epsilon(self) -> np.ndarray:
        """ε_i of (3.14), shape (n,) (a copy)."""
        return self._joint_states()[:, STATE.epsilon].copy()

    @property
    def integral(self) -> np.ndarray:
        """∫e1 dt per joint, shape (n,) (a copy)."""
        return self._joint_states()[:, STATE.integral].copy()


class AdaptiveJointServo:
    """One joint's servo: the same law with scalars, as it would run on a joint drive.

    This is the hardware-facing form (item 5 of the project's users): it needs only the joint's
    own encoder signals and references. It calls the same compiled joint law
    (:func:`adcc.controllers.adaptive_law.joint_step`) as the n-joint controller.

    Args:
        kp, kd, gamma, gain_beta, gain_d, epsilon_decay, epsilon0, beta0, d0, sigma,
        upper_beta, upper_d, gain_limit, integral_rate, integral_limit, torque_limit,
        torque_step_limit, integral0, dead_zone: As in
            :class:`AdaptiveGains`, for one joint (see :meth:`AdaptiveGains.for_joint`).
    """

    def __init__(self, **params):
        one: dict[str, Any] = {k: (np.asarray(v, dtype=float)[None] if k != "gamma" else v)
               for k, v in params.items()}  # fmt: skip
        checked = AdaptiveGains(**one)  # the same checks as for n joints
        self.params = law.pack_joint_params(checked.for_joint(0))
        self._out = np.zeros(law.JOINT_OUTPUT)
        self._ds = np.zeros(JS)
        self.reset()

    def reset(self) -> None:
        """States back to their initial values."""
        self.state = law.initial_joint_state(self.params)

    @property
    def beta_hat(self) -> np.ndarray:
        """β̂ (3,)."""
        return self.state[STATE.beta_hat : STATE.beta_hat + 3].copy()

    @property
    def d_hat(self) -> np.ndarray:
        """d̂ (3,)."""
        return self.state[STATE.d_hat : STATE.d_hat + 3].copy()

    @property
    def epsilon(self) -> float:
        """ε of (3.14)."""
        return float(self.state[STATE.epsilon])

    @property
    def integral(self) -> float:
        """∫e1 dt [rad·s]."""
        return float(self.state[STATE.integral])

    def compute_torque(self, q: float, v: float, q_d: float, v_d: float, dt: float,
                       tau_applied: float = 0.0) -> float:  # fmt: skip
        """Torque [N·m] of this joint for the next period dt [s]; advances the joint's states.

        ``tau_applied`` [N·m] is the torque the drive reports it applied over the last period;
        only a rate limit (``torque_step_limit``) reads it.
        """
        law.joint_step(self.params, self.state, float(q), float(v), float(q_d), float(v_d),
                       float(tau_applied), float(dt), self._out, self._ds)  # fmt: skip
        return float(self._out[OUT.tau])

"""``pid``: the paper's servo with adaptation off — same gains, same integral term.

The per-joint law of :mod:`adcc.controllers.adaptive_law` with Γ = Γ̄ = 0 and σ = 0: the
estimates stay at their initial (bumpless) values, so the compensation is a fixed robust term
of ceiling ρ̂(t0), and the integral sliding variable makes the servo a saturated decentralized
PID. What it lacks against ``adaptive_decentralized`` is what adaptation earns
(docs/adaptation.md); equivalent to ``controller.adaptation: off``.
"""

from __future__ import annotations

from adcc.controllers.adaptive_decentralized import AdaptiveDecentralizedController
from adcc.controllers.gains import AdaptiveGains
from adcc.controllers.registry import CONTROLLERS
from adcc.parts import BUMPLESS, JOINT_GAINS, PAPER_GAINS, PER_JOINT, PLANS_CONTACT


@CONTROLLERS.register
class PIDController(AdaptiveDecentralizedController):
    """The paper's per-joint servo with its estimates frozen at their initial values."""

    name = "pid"
    namespace = "pid"
    #: Its estimates are frozen: no ``has_estimates``.
    tags = frozenset({PLANS_CONTACT, PAPER_GAINS, BUMPLESS, PER_JOINT, JOINT_GAINS})

    @classmethod
    def from_gains(cls, gains: AdaptiveGains) -> PIDController:
        fields = {f: getattr(gains, f) for f in AdaptiveGains.__dataclass_fields__}
        fields.update(gain_beta=0.0 * gains.gain_beta, gain_d=0.0 * gains.gain_d,
                      sigma=0.0 * gains.sigma)  # fmt: skip
        return cls(AdaptiveGains(**fields))

"""Joint-torque controllers and their registry."""

from adcc.controllers.adaptive_decentralized import (
    AdaptiveDecentralizedController,
    AdaptiveJointServo,
)
from adcc.controllers.controller import Controller
from adcc.controllers.gains import (
    AdaptiveGains,
    GainRules,
    bumpless_start,
    default_gains,
    round_up_inertia,
)
from adcc.controllers.pd import PDController

#: Controller types by the name used in scenario files (``controller.type``).
CONTROLLERS: dict[str, type[Controller]] = {
    cls.name: cls for cls in (AdaptiveDecentralizedController, PDController)
}

__all__ = [
    "CONTROLLERS",
    "AdaptiveDecentralizedController",
    "AdaptiveGains",
    "AdaptiveJointServo",
    "Controller",
    "GainRules",
    "PDController",
    "bumpless_start",
    "default_gains",
    "round_up_inertia",
]

"""Joint-torque controllers and their registry (:data:`CONTROLLERS`, ``controller.type``).

Each controller module registers its class (``@CONTROLLERS.register``); importing this package
imports them all.
"""

from adcc.controllers.adaptive_decentralized import (
    AdaptiveDecentralizedController,
    AdaptiveJointServo,
)
from adcc.controllers.adaptive_position import AdaptivePositionController
from adcc.controllers.admittance import AdmittanceController
from adcc.controllers.computed_torque import ComputedTorqueController
from adcc.controllers.controller import Controller, ControllerSpec
from adcc.controllers.design import ControllerDesign
from adcc.controllers.dob import DOBDecentralizedController
from adcc.controllers.exported import ExportedController
from adcc.controllers.gains import (
    AdaptiveGains,
    GainRules,
    bumpless_start,
    default_gains,
    round_up_inertia,
)
from adcc.controllers.hybrid import HybridController
from adcc.controllers.impedance import ImpedanceController
from adcc.controllers.model_based import ModelBasedController
from adcc.controllers.parallel import ParallelController
from adcc.controllers.pd import PDController
from adcc.controllers.pd_gravity import PDGravityController
from adcc.controllers.pid import PIDController
from adcc.controllers.registry import CONTROLLERS

__all__ = [
    "CONTROLLERS",
    "AdaptiveDecentralizedController",
    "AdaptiveGains",
    "AdaptiveJointServo",
    "AdaptivePositionController",
    "AdmittanceController",
    "ComputedTorqueController",
    "Controller",
    "ControllerDesign",
    "ControllerSpec",
    "DOBDecentralizedController",
    "ExportedController",
    "GainRules",
    "HybridController",
    "ImpedanceController",
    "ModelBasedController",
    "PDController",
    "PDGravityController",
    "PIDController",
    "ParallelController",
    "bumpless_start",
    "default_gains",
    "round_up_inertia",
]

"""What a controller's default design may use: :class:`ControllerDesign`.

Every controller is built from the same information (issue: fair comparisons), assembled once
by :mod:`adcc.scenario`: the per-joint design of the paper's servo (its gains, from rough
inertias, rated torques and the control period), the stiffness knowledge of the scenario and,
for a model-based controller only, its own model of the arm (nominal or exact, never the
plant object itself).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from adcc.controllers.gains import AdaptiveGains, DesignGains

__all__ = ["ControllerDesign", "DesignGains"]


@dataclass(frozen=True)
class ControllerDesign:
    """The inputs of a controller's default design.

    Attributes:
        gains: The paper's servo's per-joint design (:func:`default_gains`), also the source
            of the joint PD gains of the other per-joint controllers.
        rough_inertia: m̄ (n,) [kg·m²] that the per-joint design used.
        rated_torque: τ_r (n,) [N·m].
        control_period: T [s].
        stiffness: k_f [N/m]: the known value (``controller.stiffness: known``) or the
            generator's guess (unknown).
        stiffness_known: Whether ``stiffness`` is the true k_f.
        q0: The start posture (n,) [rad] (a model-based design may evaluate its model there).
        model: The controller's own model of the arm (a :class:`~adcc.robots.Robot`), for a
            controller whose ``needs_model`` is true; None otherwise.
        model_name: ``"exact"`` or ``"nominal"`` (what ``model`` is), or None.
        holding_torque: The torque (n,) [N·m] each drive measured it holds at q0 (the bumpless
            start), or None.
    """

    gains: AdaptiveGains
    rough_inertia: np.ndarray
    rated_torque: np.ndarray
    control_period: float
    stiffness: float
    stiffness_known: bool
    q0: np.ndarray
    model: Any = None  # a Robot for a model-based design, else None
    model_name: str | None = None
    holding_torque: np.ndarray | None = None

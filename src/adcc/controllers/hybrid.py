"""Hybrid position/force control (Raibert & Craig 1981): selection in the surface frame.

Along the surface normal a force PI loop on the measured normal force (f_cmd = f_nd +
k_fp (f_nd − f_m) + k_fi ∫(f_nd − f_m)) with active damping; along the surface (and the tool's
orientation) a position PD on the reference pose, with the selection P = n nᵀ of the surface
normal at the tool, recomputed each period from the surface frame:

    F = (I − P)(K e + D ė) + P D ė + f_cmd n_in,   τ = J_xᵀ F + ĝ(q) (+ null space).

Needs gravity, the Jacobian and a force sensor (``model_knowledge: gravity + force sensor``);
works in both stiffness cases (the force loop uses the measured force; k_f, known or guessed,
only sets k_fi).

Parameters, state and signal: :mod:`adcc.controllers.force_position` (select = 1).
"""

from __future__ import annotations

import numpy as np

from adcc.controllers.force_position import ForcePositionController
from adcc.controllers.registry import CONTROLLERS


@CONTROLLERS.register
class HybridController(ForcePositionController):
    """Hybrid position/force control with the selection in the surface frame."""

    name = "hybrid"
    namespace = "hybrid"
    select = 1.0

    @classmethod
    def normal_stiffness(cls, K: np.ndarray, rows: np.ndarray) -> float:
        """k_n = 0: there is no position loop along the normal."""
        return 0.0

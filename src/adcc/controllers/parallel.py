"""Parallel force/position control (Chiaverini & Sciavicco 1993).

A position PD on the whole reference pose in parallel with a force PI loop along the
surface normal; where they conflict (along the normal) the force loop's integral dominates, so
the force converges to f_nd while the position follows the surface:

    F = K e + D ė + f_cmd n_in,   f_cmd = f_nd + k_fp (f_nd − f_m) + k_fi ∫(f_nd − f_m),
    τ = J_xᵀ F + ĝ(q) (+ null space).

Needs gravity, the Jacobian and a force sensor (``model_knowledge: gravity + force sensor``);
works in both stiffness cases.

Parameters, state and signal: :mod:`adcc.controllers.force_position` (select = 0).
"""

from __future__ import annotations

import numpy as np

from adcc.controllers.force_position import ForcePositionController
from adcc.controllers.registry import CONTROLLERS


@CONTROLLERS.register
class ParallelController(ForcePositionController):
    """Parallel force/position control: position PD everywhere, force PI along the normal."""

    name = "parallel"
    namespace = "parallel"
    select = 0.0

    @classmethod
    def normal_stiffness(cls, K: np.ndarray, rows: np.ndarray) -> float:
        """k_n: the position loop's smallest translational stiffness at q0."""
        return float(np.min(np.diag(K)[np.asarray(rows) < 3]))

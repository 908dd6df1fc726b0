"""``adaptive_position``: a decentralized adaptive position servo without contact information.

The scheme the paper builds on ("Fu [9]", docs/references.md) is a decentralized adaptive
*position* servo: each joint tracks its reference with an adaptive robust compensation, and
nothing in the loop knows that the tool touches a surface. Here it is the paper's per-joint
law with the same gains (docs/derivation.md §8), following a reference planned **without the
contact**: the tool on the surface along the path (δ_d = 0), not the depth f_nd/k_f of (3.1).
What it shows is what the paper adds: without the contact in the plan the servo holds the tool
on the surface and the force is whatever its residual errors leave (about 0.1–0.6 N of 10 N on
the shipped scenarios, with contact lost part of the time). It runs with k_f known (and
ignores it); with unknown stiffness it is refused (it has no force loop and no generator to
give one).
"""

from __future__ import annotations

from adcc.controllers.adaptive_decentralized import AdaptiveDecentralizedController
from adcc.controllers.registry import CONTROLLERS
from adcc.parts import BUMPLESS, HAS_ESTIMATES, JOINT_GAINS, PAPER_GAINS, PER_JOINT


@CONTROLLERS.register
class AdaptivePositionController(AdaptiveDecentralizedController):
    """The paper's per-joint law on a reference planned without the contact."""

    name = "adaptive_position"
    namespace = "adaptive"
    #: No ``plans_contact``: the reference is planned without the contact depth (module
    #: docstring).
    tags = frozenset({PAPER_GAINS, HAS_ESTIMATES, BUMPLESS, PER_JOINT, JOINT_GAINS})

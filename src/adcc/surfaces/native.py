"""MuJoCo's own soft contact in place of the law (2.4): what a scenario sets, what a run uses.

``surface.contact: native`` (with ``simulation.engine: mujoco``) makes the surface a MuJoCo
geom and the tool a small sphere, and lets MuJoCo's constraint solver compute the contact
force (its soft contact: a reference acceleration a_ref = −B v − K d r blended with the
unconstrained one by the impedance d; friction in an elliptic cone). Its parameters are
chosen so that, frictionless, it is (2.4) up to O(d) (docs/engines.md, "MuJoCo's own
contact"):

* ``solref = (−k_f Ã, −b_n Ã)``, MuJoCo's direct stiffness and damping, scaled by Ã, the
  contact's approximate inverse inertia (``body_invweight0`` of the tool's body): the force
  is then k_f δ − b_n v_n up to O(d), with b_n = 2 ζ √(k_f/Ã) (ζ: ``damping_ratio``);
* ``solimp = (d, d, ·)``: a constant impedance d (``impedance``; MuJoCo's smallest, 1e-4, is
  the closest to (2.4));
* with ``surface.friction.mu`` = μ > 0: condim 3, an elliptic cone of μ, and a friction
  damping ``solreffriction = (−1, −b_t Ã)`` with b_t = μ f_ref / v_s, the slope of the law's
  regularized Coulomb force at zero sliding speed at the task's largest wanted force f_ref.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import Field

from adcc.exceptions import ConfigError
from adcc.spec import Spec

__all__ = ["MIN_IMPEDANCE", "NativeContact", "NativeContactSpec"]

#: MuJoCo's smallest impedance (mjMINIMP): d is clamped to [1e-4, 0.9999].
MIN_IMPEDANCE = 1.0e-4


class NativeContactSpec(Spec):
    """``surface.native``: MuJoCo's soft contact (read only with ``surface.contact: native``)."""

    #: ζ [-]: the normal damping b_n = 2 ζ √(k_f/Ã) [N·s/m] (0: none, as (2.4)).
    damping_ratio: float = Field(0.0, ge=0.0, le=10.0)
    #: d [-]: MuJoCo's constraint impedance, constant over the penetration; the force differs
    #: from (2.4) by O(d) (1e-4: MuJoCo's smallest, the closest to (2.4); MuJoCo's own default
    #: ramps 0.9 → 0.95 over 1 mm).
    impedance: float = Field(MIN_IMPEDANCE, ge=MIN_IMPEDANCE, le=0.9999)


@dataclass(frozen=True)
class NativeContact:
    """The native contact of a run (:class:`NativeContactSpec` and the task's force scale).

    Attributes:
        damping_ratio: ζ [-] of the normal damping.
        impedance: d [-], MuJoCo's constant impedance.
        reference_force: f_ref [N] > 0, the task's largest wanted force (the friction
            damping's scale: b_t = μ f_ref / v_s).
    """

    damping_ratio: float = 0.0
    impedance: float = MIN_IMPEDANCE
    reference_force: float = 10.0

    def __post_init__(self):
        if not MIN_IMPEDANCE <= self.impedance <= 0.9999:
            raise ConfigError("surface.native.impedance", self.impedance,
                              f"in [{MIN_IMPEDANCE}, 0.9999] (MuJoCo's range)")  # fmt: skip
        if not 0.0 <= self.damping_ratio <= 10.0:
            raise ConfigError("surface.native.damping_ratio", self.damping_ratio, "in [0, 10]")
        if not self.reference_force > 0.0:
            raise ConfigError("task.force", self.reference_force,
                              "a largest wanted force > 0 [N] (the native friction's "
                              "scale)")  # fmt: skip

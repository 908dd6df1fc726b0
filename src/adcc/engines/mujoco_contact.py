"""MuJoCo's own soft contact (``surface.contact: native``): the surface as a geom, the tool as
a sphere, the solver's parameters from k_f.

The law (2.4) is a spring at the tool point; MuJoCo's contact is a soft constraint solved for
at every evaluation of the dynamics (``mj_forward``). For one contact row of position r = −δ
[m] and velocity v = J q̇ [m/s] along the outward normal, with impedance d (constant here),
MuJoCo's direct stiffness and damping (``solref = (−k_s, −b_s)``: K = k_s/d², B = b_s/d) and
the reference acceleration a_ref = −B v − K d r, its force (while f > 0) is

    f = (a_ref − a₀) / (A + R),        R = (1 − d)/d · Ã,

with A = J M⁻¹ Jᵀ the contact's inverse inertia, Ã MuJoCo's approximation of it
(``body_invweight0`` of the tool's body, a constant of the model) and a₀ = J M⁻¹(τ − C q̇ − g)
the contact point's acceleration without the contact. With k_s = k_f Ã and b_s = b_n Ã:

    f = (k_f δ − b_n v − (d/Ã) a₀) / (1 + d (A/Ã − 1))                  (native)

(2.4) with b_n = 0 up to terms of order d: at MuJoCo's smallest impedance d = 1e-4, a few
millinewtons on the UR5 at 10 N (docs/engines.md derives the bound). With friction (condim 3,
an elliptic cone of μ, ``solreffriction = (−1, −b_t Ã)``) the tangential rows give the viscous
force −b_t v_t, and the solver puts the unconstrained force (f_n, −b_t v_t) back into the cone
nearly by its Euclidean projection (it minimises in the metric A + R, and R, the same for the
three rows, dominates A by 1/d; within 0.2 % measured): while the tool slides faster than
μ f_n / b_t, the normal force grows to (f_n + μ b_t ‖v_t‖)/(1 + μ²) — MuJoCo's soft cone
pushes the tool out of a compliant surface, which (2.4) with Coulomb friction does not.

The geometry is exact: the tool is a sphere of radius ρ (:data:`TOOL_RADIUS`) at the tool
point, and the surface geom is the scenario's shape moved inward by ρ (a plane shifted by ρ
along −n_out, a sphere or cylinder of radius R − ρ), so MuJoCo's contact distance is −δ.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from adcc.exceptions import ConfigError
from adcc.surfaces import Cylinder, Plane, Sphere

if TYPE_CHECKING:
    from adcc.contact import ContactModel

__all__ = ["CYLINDER_HALF_LENGTH", "TOOL_RADIUS", "add_native_contact", "set_native_gains"]

#: ρ [m], the radius of the tool's sphere (its moment about the tool point: ρ ‖f_t‖).
TOOL_RADIUS = 1.0e-4
#: Half the length [m] of a cylinder surface's geom (the scenario's cylinder is infinite).
CYLINDER_HALF_LENGTH = 20.0
#: MuJoCo's solver tolerance and iterations (Newton; one frictionless row converges in one).
SOLVER_TOLERANCE = 1.0e-12
SOLVER_ITERATIONS = 100


def _z_to(direction: np.ndarray) -> list[float]:
    """MuJoCo's quaternion [w, x, y, z] of a rotation taking the z axis to ``direction``."""
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    w = 1.0 + d[2]
    if w < 1e-12:  # z → −z: a half turn about x
        return [0.0, 1.0, 0.0, 0.0]
    q = np.array([w, -d[1], d[0], 0.0])  # (1 + z·d, z × d)
    return (q / np.linalg.norm(q)).tolist()


def add_native_contact(mujoco: Any, spec: Any, tool_body: Any, tool_pos: np.ndarray,
                       tool_quat: list[float], contact: ContactModel) -> None:  # fmt: skip
    """Add the tool's sphere, the surface geom and their contact pair to an arm's ``MjSpec``
    (the solver's stiffness and damping are set after compiling: :func:`set_native_gains`).

    Raises:
        ConfigError: the surface has no MuJoCo geom, or a radius is not larger than ρ.
    """
    surface, rho = contact.surface, TOOL_RADIUS
    if not isinstance(contact.stiffness, int | float):
        raise ConfigError("surface.stiffness", type(contact.stiffness).__name__,
                          "one k_f [N/m] with surface.contact: native")  # fmt: skip
    geom = mujoco.mjtGeom
    tool_body.add_geom(name="tool", type=geom.mjGEOM_SPHERE, size=[rho, 0.0, 0.0],
                       pos=np.asarray(tool_pos, dtype=float), quat=tool_quat, contype=0,
                       conaffinity=0, mass=0.0)  # fmt: skip
    world = spec.worldbody
    if isinstance(surface, Sphere | Cylinder) and surface.radius <= 2.0 * rho:
        raise ConfigError("surface.radius", surface.radius, f"> {2.0 * rho} m with "
                          "surface.contact: native (the tool's sphere)")  # fmt: skip
    if isinstance(surface, Plane):
        world.add_geom(name="surface", type=geom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0],
                       pos=surface.point - rho * surface.normal, quat=_z_to(surface.normal),
                       contype=0, conaffinity=0)  # fmt: skip
    elif isinstance(surface, Sphere):
        world.add_geom(name="surface", type=geom.mjGEOM_SPHERE,
                       size=[surface.radius - rho, 0.0, 0.0], pos=surface.center, contype=0,
                       conaffinity=0)  # fmt: skip
    elif isinstance(surface, Cylinder):
        world.add_geom(name="surface", type=geom.mjGEOM_CYLINDER,
                       size=[surface.radius - rho, CYLINDER_HALF_LENGTH, 0.0],
                       pos=surface.point, quat=_z_to(surface.axis), contype=0,
                       conaffinity=0)  # fmt: skip
    else:
        raise ConfigError("surface.shape", surface.name, "plane, sphere or cylinder with "
                          "surface.contact: native", hint="MuJoCo has no geom for it: use "
                          "surface.contact: law")  # fmt: skip
    mu = float(contact.friction.mu)
    native = contact.native
    assert native is not None
    d = float(native.impedance)
    pair = spec.add_pair(geomname1="surface", geomname2="tool", condim=3 if mu > 0.0 else 1)
    pair.solimp = [d, d, 0.001, 0.5, 2.0]
    pair.friction = [max(mu, 1e-5), max(mu, 1e-5), 0.0, 0.0, 0.0]
    option = spec.option
    option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    option.tolerance = SOLVER_TOLERANCE
    option.iterations = SOLVER_ITERATIONS
    off = mujoco.mjtDisableBit
    kept = int(option.disableflags) & ~(int(off.mjDSBL_CONSTRAINT) | int(off.mjDSBL_CONTACT))
    option.disableflags = (kept | int(off.mjDSBL_WARMSTART) | int(off.mjDSBL_AUTORESET)
                           | int(off.mjDSBL_LIMIT) | int(off.mjDSBL_EQUALITY))  # fmt: skip
    # Ã is MuJoCo's approximate diagonal (body_invweight0), not the exact one: k_s = k_f Ã
    option.enableflags = int(option.enableflags) & ~int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)


def inverse_weight(model: Any) -> float:
    """Ã [1/kg]: MuJoCo's approximate inverse inertia of the tool's contact (the translational
    ``body_invweight0`` of the tool's body; the world's is 0)."""
    body = int(model.geom_bodyid[model.geom("tool").id])
    return float(model.body_invweight0[body, 0])


def set_native_gains(model: Any, contact: ContactModel) -> None:
    """The pair's ``solref`` (−k_f Ã, −b_n Ã) and ``solreffriction`` (−1, −b_t Ã) in the
    compiled model (module docstring; k_f [N/m] of the surface, b_n = 2 ζ √(k_f/Ã) [N·s/m],
    b_t = μ f_ref / v_s [N·s/m])."""
    native = contact.native
    assert native is not None
    k_f = float(cast(float, contact.stiffness))  # (one number: add_native_contact)
    w = inverse_weight(model)
    b_n = 2.0 * native.damping_ratio * math.sqrt(k_f / w)
    mu, v_s = contact.friction.kernel_params()
    b_t = mu * native.reference_force / v_s
    model.pair_solref[0] = [-k_f * w, -b_n * w]
    model.pair_solreffriction[0] = [-1.0, -b_t * w]

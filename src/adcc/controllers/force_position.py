"""The force/position controllers' shared kernels and class (``hybrid``, ``parallel``).

One compiled law, :func:`adcc.controllers.task_space.force_position_torque`, whose selection
(hybrid: the position loop off the surface normal; parallel: everywhere) is a parameter; this
module steps it and integrates its force loop. :class:`ForcePositionController` holds what
both controllers share; :mod:`adcc.controllers.hybrid` and :mod:`adcc.controllers.parallel` say
what differs (the selection and the position stiffness the force loop's gain is designed for).

State ``[∫(f_nd − f_m) dt]``; signal ``force_command`` [N] (f_cmd).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field

from adcc._jit import kernel
from adcc.controllers.gains import ForceLoopGains, force_bandwidth_default
from adcc.controllers.model_based import ModelBasedController, ModelBasedSpec
from adcc.controllers.task_space import (
    CONTACT_FORCE,
    force_gains,
    force_gains_of,
    force_integral_rate,
    force_position_params,
    force_position_torque,
    task_space_gains,
)
from adcc.parts import NEEDS_MODEL, PLANS_CONTACT, READS_FORCE_SENSOR
from adcc.robots import task_rows
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT
from adcc.types import obs_fn

if TYPE_CHECKING:
    from adcc.controllers.design import ControllerDesign


@kernel(CONTROL_OUTPUT)
def force_position_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """τ at the current state (signature CONTROL_OUTPUT)."""
    code, f_cmd = force_position_torque(p, s, obs, ref, tau)
    if sig.size > 0:
        sig[0] = f_cmd
    return code


@kernel(CONTROL_DERIVATIVE)
def force_position_derivative(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, ds: np.ndarray
) -> int:
    """d/dt of the state (signature CONTROL_DERIVATIVE)."""
    n = int(p[0])
    ds[0] = force_integral_rate(force_gains_of(p), s[0], ref[2 * n + 2], obs[obs_fn(n)])
    return 0


class ForceLoopSpec(ModelBasedSpec):
    """``controller`` of a controller with a force loop (``hybrid``, ``parallel``,
    ``admittance``)."""

    #: The force loop's no-contact threshold [N]: at or below this measured normal force it
    #: holds its integral (over a gap); set it above the force sensor's noise and bias. The
    #: generator has its own, ``controller.generator.contact_force`` (the same default).
    contact_force: float = Field(CONTACT_FORCE, gt=0.0)


class ForcePositionSpec(ForceLoopSpec):
    """``controller`` of ``hybrid`` and ``parallel``."""

    #: The task-space tuning (ω, ζ), the null-space joint PD and the force PI loop (λ_f, its bound,
    #: k_fp).
    gains: ForceLoopGains = ForceLoopGains()


class ForcePositionController(ModelBasedController):
    """A task-space position PD with a force PI loop along the surface normal.

    Args:
        robot: The controller's model of the arm.
        stiffness: K (m, m) [N/m, N/rad].
        damping: D (m, m) [N·s/m, N·m·s/rad].
        kp, kd: The null-space joint PD (n,) [N·m/rad], [N·m·s/rad].
        force_gains: [k_fp [-], k_fi [1/s], limit [N], f_contact [N]] of the force PI loop
            (:func:`~adcc.controllers.task_space.force_gains`).
    """

    #: 1: the position loop acts off the normal only (hybrid); 0: everywhere (parallel).
    select: ClassVar[float] = 0.0
    model_knowledge = "gravity + force sensor"
    tags = frozenset({PLANS_CONTACT, NEEDS_MODEL, READS_FORCE_SENSOR})
    Spec = ForcePositionSpec
    #: The design's task-space gains (set by ``from_design``).
    gains_used: dict[str, float]
    output_kernel = force_position_output
    derivative_kernel = force_position_derivative
    signal_units: ClassVar[dict[str, str]] = {"force_command": "N"}

    @classmethod
    def normal_stiffness(cls, K: np.ndarray, rows: np.ndarray) -> float:
        """k_n [N/m]: the position loop's stiffness along the normal, for the force gain."""
        raise NotImplementedError

    @classmethod
    def from_design(
        cls,
        design: ControllerDesign,
        spec: Any = None,  # a spec of cls.Spec, or None
    ) -> ForcePositionController:
        """K = ω²Λ₀, D = 2ζωΛ₀ at q0; the force PI of :func:`force_gains` for k_n."""
        spec = spec or cls.Spec()
        g = spec.gains
        robot = design.model
        rows = task_rows(robot)
        omega = g.omega(design.control_period)
        K, D = task_space_gains(robot, design.q0, rows, omega, g.damping_ratio)
        lam = force_bandwidth_default(design.control_period) if g.force_bandwidth is None \
            else float(g.force_bandwidth)  # fmt: skip
        gains = force_gains(design.stiffness, cls.normal_stiffness(K, rows), lam,
                            limit=g.force_limit, contact_force=spec.contact_force,
                            proportional=g.force_proportional)  # fmt: skip
        new = cls(robot, K, D, design.gains.kp, design.gains.kd, gains)
        new.gains_used = {"bandwidth": omega, "damping_ratio": float(g.damping_ratio),
                          "force_bandwidth": lam, "force_limit": float(g.force_limit),
                          "force_proportional": float(g.force_proportional)}  # fmt: skip
        return new

    def compute_gains_used(self, design: ControllerDesign) -> dict[str, Any]:
        """The design gains, the null-space PD, ω, ζ and the force loop's gains."""
        return {**super().compute_gains_used(design), **getattr(self, "gains_used", {})}

    def __init__(self, robot, stiffness, damping, kp, kd, force_gains):
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.damping = np.asarray(damping, dtype=float)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self.force_gains = np.asarray(force_gains, dtype=float)
        super().__init__(robot)

    def compute_params(self) -> np.ndarray:
        return force_position_params(self, self.select)

    def compute_initial_state(self) -> np.ndarray:
        return np.zeros(1)

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"force_command": ()}

"""Building the controller of a run: the per-joint design every controller starts from, and
the controller of ``controller.type`` built from it and its own spec.

The design (:class:`~adcc.controllers.design.ControllerDesign`) is made the same way for every
controller, from what a user can know without the arm's model: each drive measures the inertia
it moves and the torque it holds (:mod:`adcc.procedures.identification`, run on the scenario's
engine), or the user gives rough inertias; rated torques; the control period. The paper's
servo's rules (:func:`~adcc.controllers.gains.default_gains`) make the per-joint gains; the
gains a controller's spec names that are per-joint gains (its ``design_gains``) replace them;
then the noise dead zone, the bumpless start and the drives' rate limit. A controller then
takes from the design what it uses, and from its spec its own gains (a bandwidth, a force
loop's pole).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np

from adcc.controllers import CONTROLLERS, ControllerDesign, bumpless_start, default_gains
from adcc.controllers.gains import AdaptiveGains, noise_dead_zone, round_up_inertia
from adcc.exceptions import ConfigError
from adcc.parts import NEEDS_MODEL
from adcc.robots import Robot, scale_masses
from adcc.scenario.plant import build_plant, build_torque_limit

if TYPE_CHECKING:
    from adcc.controllers import Controller
    from adcc.engines.base import Engine
    from adcc.scenario.schema import Scenario

if TYPE_CHECKING:
    from adcc.procedures.identification import JointIdentification

__all__ = ["TUNING_SOURCES", "build_controller", "build_design", "build_gains", "tuning_source"]

#: Where the rough inertia of the gain design came from (``metrics.json`` ``tuning``).
TUNING_SOURCES = {"identify": "identified by the drives", "model": "model (diag M(q0))",
                  "guess": "user's guess"}  # fmt: skip


def tuning_source(scn: Scenario) -> str:
    """``identify``, ``model`` or ``guess``: what the gain design was given."""
    value = scn.controller.gains.rough_inertia
    return "identify" if value is None else value if isinstance(value, str) else "guess"


def _per_joint(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ConfigError(f"controller.gains.{name}", value,
                          f"a number or a list of {n} numbers (one per joint)")  # fmt: skip
    return arr


def build_rough_inertia(
    scn: Scenario,
    robot: Robot,
    nominal: Robot,
    q0: np.ndarray,
    measured: JointIdentification | None,
) -> np.ndarray:
    """m̄ (n,) [kg·m²] of the gain design: measured by the drives, a guess, or the model.

    Only ``rough_inertia: model`` reads a mass matrix, and it is asked for by name.
    """
    source = tuning_source(scn)
    if source == "identify":
        return round_up_inertia(cast("JointIdentification", measured).inertia, significant=2)
    if source == "model":
        return round_up_inertia(np.diag(nominal.mass_matrix(q0)))
    return _per_joint("rough_inertia", scn.controller.gains.rough_inertia, robot.nq)


def _law(scn) -> str:
    law = getattr(scn.controller, "law", "auto")
    if law == "auto":
        law = "sampled" if scn.simulation.mode == "sampled" else "paper"
    return law


def build_gains(
    scn: Scenario,
    robot: Robot,
    nominal: Robot,
    q0: np.ndarray,
    holding: np.ndarray | None = None,
    engine: type[Engine] | None = None,
) -> tuple[AdaptiveGains, np.ndarray, np.ndarray]:
    """The per-joint gains: defaults from rough inertia, rated torque and control period, then
    the spec's per-joint gains, the dead zone, the bumpless start and the rate limit.

    Args:
        holding: The torque (n,) [N·m] the drives measure they hold at q0 when their brakes
            release (the bumpless start); None: the static torque of their pulse experiment.
        engine: The engine class the drives' pulse experiment runs on.

    Returns:
        (the :class:`AdaptiveGains`, the rough inertias (n,) [kg·m²], the rated torques (n,)
        [N·m]) that the design used.
    """
    ctrl = scn.controller
    g = ctrl.gains
    law = _law(scn)
    n = robot.nq
    period = 1.0 / scn.simulation.control_rate
    from adcc.procedures.identification import identify_joints

    # what the drives measure on their own before the task (inertia, holding torque), when
    # the design needs it (a drive that cannot measure, e.g. through friction, says so)
    measured = None
    if tuning_source(scn) == "identify" or holding is None:
        measured = identify_joints(robot, q0, period, engine=engine)
    rough = build_rough_inertia(scn, robot, nominal, q0, measured)
    rated = _per_joint("rated_torque", robot.rated_torque if g.rated_torque is None
                       else g.rated_torque, n)  # fmt: skip
    base = default_gains(rough, rated, period, law=law,
                         torque_limit=build_torque_limit(scn, robot))  # fmt: skip
    overrides = CONTROLLERS.resolve(ctrl.type).design_gains(ctrl)
    overrides.pop("dead_zone", None)
    for key in ("kp", "kd", "epsilon_decay", "epsilon0", "sigma", "gain_limit", "integral_rate",
                "integral_limit", "integral0"):  # fmt: skip
        if key in overrides:
            overrides[key] = _per_joint(key, overrides[key], n)
    # the user's gains first, so that Δ and the bumpless start are made with the gains in use
    # (γ, k_max, κ_I); the values the start sets (β̂(t0), ∫e1(t0)) are the user's if given
    late: dict[str, Any] = {k: overrides.pop(k) for k in ("beta0", "integral0") if k in overrides}
    fields: dict[str, Any] = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(overrides)
    base = AdaptiveGains(**fields)
    dead_zone = getattr(g, "dead_zone", None)
    dz: np.ndarray | float
    if dead_zone not in (None, "auto"):  # Δ (S10): before the start, which leaves headroom Δ
        dz = _per_joint("dead_zone", dead_zone, n)
    elif law == "sampled":  # each joint's own noise floor (the paper's pure law has no Δ)
        enc = scn.sensors.encoders
        dz = noise_dead_zone(base.gamma, period, enc.noise_std, enc.resolution, enc.velocity,
                             enc.velocity_cutoff_hz)  # fmt: skip
    else:
        dz = 0.0
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields["dead_zone"] = np.broadcast_to(dz, (n,)).copy()
    base = AdaptiveGains(**fields)
    if getattr(ctrl, "start", "bumpless") == "bumpless":  # a user's beta0 / integral0 win
        held = (holding if holding is not None
                else cast("JointIdentification", measured).static_torque)  # fmt: skip
        base = bumpless_start(base, held)
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(late)
    rate_limit = scn.actuators.torque_rate_limit
    if rate_limit is not None:  # the drive's rating: the most its torque moves in one period
        fields["torque_step_limit"] = (np.broadcast_to(np.asarray(rate_limit, float), (n,))
                                       / scn.simulation.control_rate)  # fmt: skip
    if getattr(ctrl, "adaptation", "on") == "off":
        fields.update(gain_beta=0.0, gain_d=0.0, sigma=0.0)
    return AdaptiveGains(**fields), rough, rated


def _controller_model(scn, nominal: Robot):
    """(the model a centralized controller is handed, its name), or (None, None)."""
    ctrl = scn.controller
    if NEEDS_MODEL not in CONTROLLERS.resolve(ctrl.type).tags:
        return None, None
    if ctrl.model == "exact":  # a model of its own with the plant's parameters
        model = build_plant(scn)
        model.friction = None  # (a rigid-body model: M, C, g; no friction law)
        return model, "exact"
    return scale_masses(nominal, ctrl.model_mass_scale), "nominal"


def build_design(
    scn: Scenario,
    robot: Robot,
    nominal: Robot,
    q0: np.ndarray,
    holding: np.ndarray | None = None,
    engine: type[Engine] | None = None,
) -> ControllerDesign:
    """The :class:`ControllerDesign` of a scenario (module docstring)."""
    gains, rough, rated = build_gains(scn, robot, nominal, q0, holding, engine)
    ctrl = scn.controller
    model, model_name = _controller_model(scn, nominal)
    if ctrl.stiffness == "known":
        stiffness, known = float(scn.surface.stiffness), True
    else:
        from adcc.planning.generator import GeneratorSpec

        stiffness, known = float((ctrl.generator or GeneratorSpec()).stiffness_guess), False
    return ControllerDesign(gains=gains, rough_inertia=rough, rated_torque=rated,
                            control_period=1.0 / scn.simulation.control_rate,
                            stiffness=stiffness, stiffness_known=known,
                            q0=np.asarray(q0, float), model=model, model_name=model_name,
                            holding_torque=None if holding is None else np.asarray(holding),
                            )  # fmt: skip


def build_controller(
    scn: Scenario,
    robot: Robot,
    nominal: Robot,
    q0: np.ndarray,
    holding: np.ndarray | None = None,
    engine: type[Engine] | None = None,
) -> tuple[Controller, dict[str, Any]]:
    """The controller of ``controller.type`` (its spec: ``scn.controller``) from the design,
    and its gains as used (names → values, the run folder's scenario.yaml)."""
    design = build_design(scn, robot, nominal, q0, holding, engine)
    cls = CONTROLLERS.resolve(scn.controller.type)
    controller = cls.from_design(design, scn.controller)
    controller.model_name = design.model_name
    controller.spec = scn.controller  # its section of the scenario, as validated
    return controller, controller.compute_gains_used(design)

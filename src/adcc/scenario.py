"""The scenario file (YAML): pydantic models, loading, validation, and building the run objects.

Only this module knows the YAML. The field names are a public contract (README, "Scenario
format"). Unknown keys are errors. Every error is raised as :class:`adcc.ConfigError` with the
dotted field name and the bad value, so that the CLI can print it on one line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from adcc.contact import ContactModel
from adcc.controllers import (
    CONTROLLERS,
    AdaptiveGains,
    Controller,
    ControllerDesign,
    bumpless_start,
    default_gains,
    round_up_inertia,
)
from adcc.coupling import CouplingCheck, check_coupling
from adcc.engines.base import Engine
from adcc.engines.registry import ENGINES
from adcc.exceptions import AdccError, ConfigError, PlanningError
from adcc.planning import (
    KnownStiffnessPlanner,
    MotionModificationGenerator,
    UnknownStiffnessPlanner,
    default_gain,
)
from adcc.planning.base import ReferenceSource
from adcc.planning.offline import PlannedReference
from adcc.robots import Robot, load_robot, load_urdf, robot_names, scale_masses
from adcc.robots.registry import joint_axes
from adcc.sensors import ForceSensor
from adcc.sensors.suite import SensorSuite
from adcc.sim.disturbance import InputDisturbance
from adcc.sim.integrators import compute_n_steps
from adcc.surfaces import PatchStiffness, Surface, make_surface
from adcc.tasks import ForceProfile, make_force_profile, make_path
from adcc.tasks import Path as TaskPath
from adcc.tasks.approach import Approach, DelayedForce, DelayedPath


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that reads ``1.0e1`` and ``3e3`` as numbers (YAML 1.2 floats).

    PyYAML follows YAML 1.1, where an exponent needs a sign (``1.0e+1``) and ``3.0e3`` is a
    string; a scenario's numbers are numbers wherever they are written.
    """


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml(text: str):
    """Parse YAML text with the scenario loader (safe: no tag runs code)."""
    return yaml.load(text, Loader=_Loader)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class RobotSpec(_Strict):
    """``robot``: a registry model or a URDF with a tool frame; payload [kg]; initial_q [rad].

    ``posture``: how a redundant arm's start posture is chosen when ``initial_q`` is not given:
    ``coupling`` (on its self-motion, the posture the per-joint gains hold best:
    :mod:`adcc.planning.posture`) or ``rest`` (the IK solution nearest the rest posture).
    """

    model: str | None = None
    urdf: str | None = None
    tool_frame: str | None = None
    payload: float = Field(0.0, ge=0.0)
    initial_q: list[float] | None = None
    posture: Literal["coupling", "rest"] = "coupling"
    #: A URDF chain whose joint axes are all along world y runs as a planar arm (x–z plane).
    planar: bool = False


class SurfaceSpec(BaseModel):
    """``surface``: shape, its geometry parameters [m], and stiffness k_f [N/m]."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)
    shape: str
    stiffness: float = Field(gt=0.0)


class ProfileSpec(BaseModel):
    """A force profile or a path: ``profile`` plus that profile's parameters."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)
    profile: str


class ApproachSpec(_Strict):
    """``task.approach``: start ``height`` [m] above the first contact point and descend at a
    mean ``speed`` [m/s] before the task (:mod:`adcc.tasks.approach`)."""

    height: float = Field(gt=0.0)
    speed: float = Field(gt=0.0)


class TaskSpec(_Strict):
    """``task``: duration [s], wanted force [N], wanted path in surface coordinates [m], and
    an optional approach from free space (its time comes before ``duration``)."""

    duration: float = Field(gt=0.0)
    force: ProfileSpec
    path: ProfileSpec
    approach: ApproachSpec | None = None


class GainsSpec(_Strict):
    """``controller.gains``: every gain optional; defaults from the rules in adcc.controllers.

    Infinite values are allowed (``.inf``: no limit, as the paper's law has); NaN is refused
    where the gains are checked.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=True)

    #: m̄_i [kg·m²]: a guess (one number or one per joint), ``identify`` (the default: each
    #: drive measures it, :mod:`adcc.controllers.identification`) or ``model`` (diag M(q0)
    #: of the arm's model without payload, rounded up: reads the model, asked for by name).
    rough_inertia: list[float] | float | Literal["identify", "model"] | None = None
    rated_torque: list[float] | float | None = None
    kp: list[float] | float | None = None
    kd: list[float] | float | None = None
    gamma: float | None = None
    gain_beta: Any = None
    gain_d: Any = None
    epsilon_decay: list[float] | float | None = None
    epsilon0: list[float] | float | None = None
    beta0: Any = None
    d0: Any = None
    sigma: list[float] | float | None = None
    upper_beta: Any = None
    upper_d: Any = None
    gain_limit: list[float] | float | None = None
    integral_rate: list[float] | float | None = None
    integral_limit: list[float] | float | None = None
    integral0: list[float] | float | None = None


class GeneratorSpec(_Strict):
    """``controller.generator``: the motion modification generator (3.33), unknown stiffness."""

    lambda_f: float = Field(1.0, ge=0.0)
    gain: float | None = Field(None, gt=0.0)
    #: The default leaves no residual force error; ``paper`` is (3.33) as printed, for study.
    variant: Literal["paper", "integral", "estimated_stiffness"] = "estimated_stiffness"
    max_depth: float = Field(0.02, gt=0.0)
    stiffness_guess: float = Field(1.0e4, gt=0.0)
    estimator_time: float = Field(0.2, gt=0.0)


class ControllerSpec(_Strict):
    """``controller``: type, stiffness knowledge, law (auto/paper/sampled), gains, generator."""

    type: str = "adaptive_decentralized"
    stiffness: Literal["known", "unknown"] = "known"
    law: Literal["auto", "paper", "sampled"] = "auto"
    #: ``off``: the same gains with the estimates frozen at their initial values (Γ = Γ̄ = 0,
    #: σ = 0), to see what adaptation changes.
    adaptation: Literal["on", "off"] = "on"
    #: ``bumpless``: each servo starts from the torque its drive measured it holds at q0
    #: (docs/derivation.md §8); ``zero``: from zero torque (the arm sags at the start).
    start: Literal["bumpless", "zero"] = "bumpless"
    #: What to do when the sampled-damping condition (S8) of docs/derivation.md §8 fails at a
    #: planned posture (:mod:`adcc.coupling`): ``refuse`` (a one-line error before the run),
    #: ``warn`` (run, and say so), ``off`` (do not check). (S3) failing only warns.
    coupling_check: Literal["refuse", "warn", "off"] = "refuse"
    #: The model a centralized controller is handed (``needs_model``): ``nominal`` (default:
    #: the arm without payload, link masses and inertias scaled by ``model_mass_scale``) or
    #: ``exact`` (the plant's parameters at t0, payload included). Refused for the per-joint
    #: controllers, which have none.
    model: Literal["exact", "nominal"] | None = None
    model_mass_scale: float = Field(0.9, gt=0.0, allow_inf_nan=False)
    gains: GainsSpec = GainsSpec()
    generator: GeneratorSpec | None = None


class ForceSensorSpec(_Strict):
    """``sensors.force``: the tool force sensor (unknown stiffness)."""

    noise_std: float = Field(0.0, ge=0.0)
    bias: float = 0.0
    cutoff_hz: float | None = Field(None, gt=0.0)
    delay_steps: int = Field(0, ge=0)


class SensorsSpec(_Strict):
    """``sensors``: what the controller measures besides the joints."""

    force: ForceSensorSpec = ForceSensorSpec()


class SineSpec(_Strict):
    """``plant.disturbance.sine``: a(t) = amplitude sin(2π t / period) per joint."""

    amplitude: list[float] | float
    period: list[float] | float


class DisturbanceSpec(_Strict):
    """``plant.disturbance``: d¹, d², d³ of (2.2) per joint, and a time-varying sine."""

    constant: list[float] | float | None = None
    position: list[float] | float | None = None
    velocity: list[float] | float | None = None
    sine: SineSpec | None = None


class ActuatorsSpec(_Strict):
    """``actuators``: the drives' limits; the plant receives the limited torque.

    ``torque_limit``: ``urdf`` (the URDF's effort limits, the registry's stated limits for the
    planar arms), one number or one per joint [N·m], or null for none; ``torque_rate_limit``:
    null (none), one number or one per joint [N·m/s] (sampled mode).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=True)
    torque_limit: Literal["urdf"] | list[float] | float | None = "urdf"
    torque_rate_limit: list[float] | float | None = None


class PayloadChangeSpec(_Strict):
    """One entry of ``plant.payload_changes``: from ``time`` [s] on, the payload is ``payload``
    [kg] (a part picked up or put down)."""

    time: float = Field(ge=0.0)
    payload: float = Field(ge=0.0)


class PlantSpec(_Strict):
    """``plant``: what acts on the arm besides the controller."""

    disturbance: DisturbanceSpec = DisturbanceSpec()
    payload_changes: list[PayloadChangeSpec] = []


class SimulationSpec(_Strict):
    """``simulation``: mode, rates [Hz], steps [s], integrator and solver options."""

    mode: Literal["sampled", "continuous"] = "sampled"
    control_rate: float = Field(1000.0, gt=0.0)
    physics_dt: float | None = Field(None, gt=0.0)
    integrator: Literal["rk4", "euler"] = "rk4"
    backend: str = "auto"
    engine: str = "pinocchio"
    planning_rate: float = Field(200.0, gt=0.0)
    solver: Literal["Radau", "BDF", "LSODA"] = "Radau"
    rtol: float = Field(1e-7, gt=0.0)
    atol: float = Field(1e-9, gt=0.0)


class Scenario(_Strict):
    """A whole scenario file."""

    name: str = Field(min_length=1)
    seed: int = 0
    robot: RobotSpec
    surface: SurfaceSpec
    task: TaskSpec
    controller: ControllerSpec = ControllerSpec()
    sensors: SensorsSpec = SensorsSpec()
    plant: PlantSpec = PlantSpec()
    actuators: ActuatorsSpec = ActuatorsSpec()
    simulation: SimulationSpec = SimulationSpec()


def _format_validation_error(err: ValidationError) -> ConfigError:
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first["loc"])
    value = first.get("input")
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        return ConfigError(loc, value, "no such field", hint="unknown keys are errors")
    if first["type"] == "missing":
        return ConfigError(loc, None, "a value", hint="this field is required")
    return ConfigError(loc, value, msg[0].lower() + msg[1:])


def merge_updates(data: dict, updates: dict) -> dict:
    """Nested update of a scenario mapping, in place (returns it).

    Mappings are merged key by key, except a mapping with a ``profile`` key (a force profile or
    a path), which replaces the old one whole; other values replace. Used for sweeps and studies.
    """
    for key, value in updates.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict) and "profile" not in value:
            merge_updates(data[key], value)
        else:
            data[key] = value
    return data


def parse_scenario(data: Any) -> Scenario:
    """Validate a mapping (parsed YAML) into a :class:`Scenario`.

    Raises:
        ConfigError: naming the first bad field and its value.
    """
    if not isinstance(data, dict):
        raise ConfigError("scenario", type(data).__name__, "a mapping of fields")
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise _format_validation_error(err) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a YAML scenario file.

    Raises:
        ConfigError: the file is missing, not YAML, or has a bad field.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError("scenario", str(p), "an existing YAML file")
    try:
        data = load_yaml(p.read_text())
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "?"
        raise ConfigError("scenario", str(p), f"valid YAML (parse error at {where})") from None
    return parse_scenario(data)


@dataclass(frozen=True)
class RunSetup:
    """Everything a run needs, built from a scenario (one way: scenario → objects).

    Attributes:
        scenario: The validated scenario.
        robot: The plant's arm (payload included).
        surface: The contact surface.
        contact: Surface + stiffness (the plant's contact law).
        force: Wanted force profile f_nd(t).
        path: Wanted path x_cd(t).
        reference: The reference source (planned before the run with known stiffness, the
            online planner with unknown stiffness).
        controller: The controller.
        engine: The plant's engine.
        sensors: What the controller's sensors report.
        q0: Initial joint positions (n,) [rad].
        coordinate_index: Which surface coordinates form x_c (planar arms: one).
        gains: The controller's gains as used (names → values), also written to the run
            folder's scenario.yaml.
        rng: The run's seeded random generator.
        duration: Simulated time [s]: the approach (if any), then ``task.duration``.
        coupling: The coupling check of the planned postures (:mod:`adcc.coupling`), or None
            (``controller.coupling_check: off``, or a controller without a per-joint design).
    """

    scenario: Scenario
    robot: Robot
    surface: Surface
    contact: ContactModel
    force: ForceProfile
    path: TaskPath
    reference: ReferenceSource
    controller: Controller
    engine: Engine
    sensors: SensorSuite
    q0: np.ndarray
    coordinate_index: np.ndarray
    gains: dict
    rng: np.random.Generator
    duration: float = 0.0
    coupling: CouplingCheck | None = None

    @property
    def sensor(self) -> ForceSensor:
        """The tool force sensor."""
        return self.sensors.force


def build_robot(spec: RobotSpec, payload: float | None = None) -> Robot:
    """The arm of a ``robot`` spec (``payload`` overrides the spec's)."""
    m = spec.payload if payload is None else payload
    if (spec.model is None) == (spec.urdf is None):
        raise ConfigError(
            "robot", spec.model or spec.urdf, "exactly one of robot.model or robot.urdf"
        )
    if spec.model is not None:
        if spec.model not in robot_names():
            raise ConfigError("robot.model", spec.model, f"one of {robot_names()}")
        if spec.tool_frame is not None:
            raise ConfigError("robot.tool_frame", spec.tool_frame, "only with robot.urdf")
        if spec.planar:
            raise ConfigError(
                "robot.planar",
                True,
                "only with robot.urdf",
                hint="the registry's arms say themselves whether they are planar",
            )
        return load_robot(spec.model, payload=m)
    if not spec.tool_frame:
        raise ConfigError("robot.tool_frame", None, "a frame name of the URDF")
    robot = load_urdf(spec.urdf, spec.tool_frame, payload=m, planar=spec.planar)
    axes = joint_axes(robot.model)
    if not spec.planar and robot.nq < 6 and np.all(np.abs(np.abs(axes[:, 1]) - 1.0) < 1e-9):
        raise ConfigError("robot.planar", False,
                          "true for this URDF: all its joint axes are parallel to world y",
                          hint="a planar chain cannot be planned as a spatial arm")  # fmt: skip
    return robot


def build_stiffness(scn: Scenario, robot: Robot):
    """k_f [N/m], or a :class:`PatchStiffness` of the surface coordinates (``stiffness_patch``)."""
    stiffness = scn.surface.stiffness  # checked by the schema
    patch = scn.surface.model_dump().get("stiffness_patch")
    if patch is None:
        return stiffness
    keys = {"center", "radius", "stiffness", "blend"}
    if (
        not isinstance(patch, dict)
        or not set(patch) <= keys
        or not {"radius", "stiffness"} <= set(patch)
    ):
        raise ConfigError("surface.stiffness_patch", patch,
                          "a mapping {center, radius, stiffness[, blend]}")  # fmt: skip
    try:
        center = [float(c) for c in np.atleast_1d(patch.get("center", [0.0, 0.0]))]
        values = {k: float(patch[k]) for k in ("radius", "stiffness", "blend") if k in patch}
    except (TypeError, ValueError):
        raise ConfigError("surface.stiffness_patch", patch, "numbers") from None
    if robot.planar and len(center) == 1:
        center = [center[0], 0.0]
    return PatchStiffness(stiffness, center, **values)


def _per_joint(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ConfigError(f"controller.gains.{name}", value,
                          f"a number or a list of {n} numbers (one per joint)")  # fmt: skip
    return arr


#: Gains every controller accepts (they tune the default design).
_DESIGN_KEYS = ("rough_inertia", "rated_torque")


def build_torque_limit(scn: Scenario, robot: Robot) -> np.ndarray:
    """τ_max (n,) [N·m] of the drives from ``actuators.torque_limit`` (inf: no limit)."""
    value = scn.actuators.torque_limit
    if value == "urdf":
        return np.asarray(robot.rated_torque, dtype=float).copy()
    if value is None:
        return np.full(robot.nq, np.inf)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(robot.nq, float(arr))
    if arr.shape != (robot.nq,) or np.isnan(arr).any() or (arr <= 0).any():
        raise ConfigError("actuators.torque_limit", value,
                          f"'urdf', null, or a number or {robot.nq} numbers > 0 [N·m]")  # fmt: skip
    return arr


#: Where the rough inertia of the gain design came from (``metrics.json`` ``tuning``).
TUNING_SOURCES = {"identify": "identified by the drives", "model": "model (diag M(q0))",
                  "guess": "user's guess"}  # fmt: skip


def tuning_source(scn: Scenario) -> str:
    """``identify``, ``model`` or ``guess``: what the gain design was given."""
    value = scn.controller.gains.rough_inertia
    return "identify" if value is None else value if isinstance(value, str) else "guess"


def build_rough_inertia(scn: Scenario, robot: Robot, nominal: Robot, q0: np.ndarray, measured):
    """m̄ (n,) [kg·m²] of the gain design: measured by the drives, a guess, or the model.

    Only ``rough_inertia: model`` reads a mass matrix, and it is asked for by name.
    """
    source = tuning_source(scn)
    if source == "identify":
        return round_up_inertia(measured.inertia, significant=2)
    if source == "model":
        return round_up_inertia(np.diag(nominal.mass_matrix(q0)))
    return _per_joint("rough_inertia", scn.controller.gains.rough_inertia, robot.nq)


def build_gains(scn: Scenario, robot: Robot, nominal: Robot, q0: np.ndarray, holding=None):
    """Gains: defaults from rough inertia, rated torque and control period, then overrides.

    Args:
        holding: The torque (n,) [N·m] the drives measure they hold at q0 when their brakes
            release (the bumpless start); None: the static torque of their pulse experiment.

    Returns:
        (the :class:`AdaptiveGains`, the rough inertias (n,) [kg·m²], the rated torques (n,)
        [N·m]) that the design used.
    """
    g = scn.controller.gains
    law = scn.controller.law
    if law == "auto":
        law = "sampled" if scn.simulation.mode == "sampled" else "paper"
    n = robot.nq
    from adcc.controllers.identification import identify_joints

    # what the drives measure on their own before the task (inertia, holding torque)
    measured = identify_joints(robot, q0, 1.0 / scn.simulation.control_rate)
    rough = build_rough_inertia(scn, robot, nominal, q0, measured)
    rated = _per_joint("rated_torque", robot.rated_torque if g.rated_torque is None
                       else g.rated_torque, n)  # fmt: skip
    base = default_gains(rough, rated, 1.0 / scn.simulation.control_rate, law=law,
                         torque_limit=build_torque_limit(scn, robot))  # fmt: skip
    if scn.controller.start == "bumpless":  # before the overrides: a user's beta0 wins
        base = bumpless_start(base, measured.static_torque if holding is None else holding)
    overrides = {
        k: v for k, v in g.model_dump().items() if v is not None and k not in _DESIGN_KEYS
    }  # fmt: skip
    for key in ("kp", "kd", "epsilon_decay", "epsilon0", "sigma", "gain_limit", "integral_rate",
                "integral_limit", "integral0"):  # fmt: skip
        if key in overrides:
            overrides[key] = _per_joint(key, overrides[key], n)
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(overrides)
    rate_limit = scn.actuators.torque_rate_limit
    if rate_limit is not None:  # the drive's rating: the most its torque moves in one period
        # (the engine, built first, has checked the values)
        fields["torque_step_limit"] = (np.broadcast_to(np.asarray(rate_limit, float), (n,))
                                       / scn.simulation.control_rate)  # fmt: skip
    if scn.controller.adaptation == "off":
        fields.update(gain_beta=0.0, gain_d=0.0, sigma=0.0)
    return AdaptiveGains(**fields), rough, rated


def _gains_used(gains: AdaptiveGains, rough, rated) -> dict:
    out = {"rough_inertia": rough, "rated_torque": rated}
    # τ_max and Δτ_max come from ``actuators`` (the drive's rating), not from the gains
    out.update({f: getattr(gains, f) for f in gains.__dataclass_fields__
                if f not in ("torque_limit", "torque_step_limit")})  # fmt: skip
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def build_controller(scn: Scenario, robot: Robot, nominal: Robot, q0: np.ndarray, holding=None):
    """The controller of ``controller.type`` from the registry, and its gains as used.

    Raises:
        ConfigError: unknown type, or a gain that this type does not have.
    """
    kind = scn.controller.type
    if kind not in CONTROLLERS:
        raise ConfigError("controller.type", kind, f"one of {sorted(CONTROLLERS)}")
    gains, rough, rated = build_gains(scn, robot, nominal, q0, holding)
    g = scn.controller.gains
    cls = CONTROLLERS[kind]
    names = cls.gain_names
    if names is not None and scn.controller.adaptation != "on":
        raise ConfigError("controller.adaptation", scn.controller.adaptation,
                          f"'on' for controller.type {kind} (it does not adapt)")  # fmt: skip
    if names is not None:
        for key, value in g.model_dump().items():
            if value is not None and key not in (*_DESIGN_KEYS, *names):
                allowed = list(_DESIGN_KEYS + tuple(names))
                raise ConfigError(f"controller.gains.{key}", value,
                                  f"no such gain for controller.type {kind}",
                                  hint=f"{kind} has {allowed}")  # fmt: skip
    used = _gains_used(gains, rough.tolist(), rated.tolist())
    if names is not None:
        used = {k: v for k, v in used.items() if k in (*_DESIGN_KEYS, *names)}
    ctrl = scn.controller
    model, model_name = None, None
    if cls.needs_model:
        model_name = ctrl.model or "nominal"
        if model_name == "exact":  # a model of its own with the plant's parameters
            model = build_robot(scn.robot)
        else:
            model = scale_masses(nominal, ctrl.model_mass_scale)
    elif ctrl.model is not None:
        raise ConfigError("controller.model", ctrl.model,
                          f"no model for controller.type {kind} (it uses none)",
                          hint="only the centralized controllers take one")  # fmt: skip
    if ctrl.stiffness == "known":
        stiffness, known = float(scn.surface.stiffness), True
    else:
        stiffness, known = float((ctrl.generator or GeneratorSpec()).stiffness_guess), False
    design = ControllerDesign(gains=gains, rough_inertia=rough, rated_torque=rated,
                              control_period=1.0 / scn.simulation.control_rate,
                              stiffness=stiffness, stiffness_known=known,
                              q0=np.asarray(q0, float), model=model,
                              model_name=model_name,
                              holding_torque=None if holding is None else np.asarray(holding),
                              )  # fmt: skip
    controller = cls.from_design(design)
    controller.model_name = model_name
    return controller, used


def build_setup(scn: Scenario) -> RunSetup:
    """Build robot, surface, task, reference source, controller, sensors and engine.

    The reference is planned here, so an unreachable target is reported before simulating.

    Raises:
        AdccError: a bad field (ConfigError), model (ModelError) or target (PlanningError).
    """
    rng = np.random.default_rng(scn.seed)
    robot = build_robot(scn.robot)
    nominal = build_robot(scn.robot, payload=0.0)
    n = robot.nq
    surf_params = {k: v for k, v in scn.surface.model_dump().items()
                   if k not in ("shape", "stiffness", "stiffness_patch")}  # fmt: skip
    surface = make_surface(scn.surface.shape, **surf_params)
    contact = ContactModel(surface, build_stiffness(scn, robot))
    fp = scn.task.force.model_dump()
    force = make_force_profile(fp.pop("profile"), **fp)
    pp = scn.task.path.model_dump()
    if "duration" in pp:
        raise ConfigError("task.path.duration", pp["duration"], "no such field",
                          hint="a path's duration is task.duration")  # fmt: skip
    path = make_path(pp.pop("profile"), scn.task.duration, **pp)
    want_dim = 1 if robot.planar else 2
    if path.dim != want_dim:
        raise ConfigError(
            "task.path", scn.task.path.model_dump(),
            f"{want_dim} surface coordinate(s) per point for robot {robot.name!r}",
        )  # fmt: skip
    sim = scn.simulation
    if scn.task.duration * sim.control_rate < 2:
        raise ConfigError("task.duration", scn.task.duration,
                          f"at least 2 control periods ({2 / sim.control_rate:g} s)")  # fmt: skip
    if sim.mode == "sampled":
        compute_n_steps(1.0 / sim.control_rate, sim.physics_dt or 1.0 / sim.control_rate)
    if sim.backend not in ("auto", "compiled"):
        raise ConfigError("simulation.backend", sim.backend, "'auto' or 'compiled'",
                          hint="there is one compiled loop now; ADCC_DYNAMICS=python runs it on "
                          "Pinocchio's Python bindings")  # fmt: skip
    if sim.engine not in ENGINES:
        raise ConfigError("simulation.engine", sim.engine, f"one of {sorted(ENGINES)}")
    q_init = None
    if scn.robot.initial_q is not None:
        q_init = np.asarray(scn.robot.initial_q, float)
        if q_init.shape != (n,):
            raise ConfigError("robot.initial_q", scn.robot.initial_q, f"a list of {n} angles")
    ctrl = scn.controller
    approach = None
    duration = scn.task.duration
    if scn.task.approach is not None:
        approach = Approach(scn.task.approach.height, scn.task.approach.speed)
        force = DelayedForce(force, approach.duration)
        path = DelayedPath(path, approach.duration)
        duration = approach.duration + scn.task.duration
    force_sensor = ForceSensor(**scn.sensors.force.model_dump(), rng=rng)
    if ctrl.stiffness == "known":
        if ctrl.generator is not None:
            raise ConfigError("controller.generator", ctrl.generator.model_dump(),
                              "no generator with controller.stiffness: known")  # fmt: skip
        # the planners use kinematics only, of the arm as the user knows it (no payload)
        planner = KnownStiffnessPlanner(nominal, contact, force, path, q_start=q_init,
                                        rate=sim.planning_rate, approach=approach,
                                        posture=scn.robot.posture)  # fmt: skip
        trajectory = planner.compute_reference(duration)
        reference = PlannedReference(trajectory, force, path, planner.target)
        planned = (trajectory.t, trajectory.q_d)
    else:
        gen_spec = (ctrl.generator or GeneratorSpec()).model_dump()
        if gen_spec["gain"] is None:
            gen_spec["gain"] = default_gain(gen_spec["variant"], 1.0 / sim.control_rate)
        generator = MotionModificationGenerator(**gen_spec)
        planner = UnknownStiffnessPlanner(nominal, surface, force, path, generator,
                                          q_start=q_init, posture=scn.robot.posture,
                                          approach=approach)  # fmt: skip
        reference = planner
    q0 = reference.q_initial.copy() if q_init is None else q_init
    if ctrl.stiffness != "known":
        planned = (np.zeros(1), q0[None, :])  # the online planner's later postures are unknown
    if sim.mode == "continuous" and not force_sensor.ideal:
        raise ConfigError(
            "sensors.force", scn.sensors.force.model_dump(),
            "an ideal sensor in continuous mode",
            hint="noise, bias, filter and delay are sampled-mode effects",
        )  # fmt: skip
    d = scn.plant.disturbance
    disturbance = InputDisturbance(n, d.constant, d.position, d.velocity,
                                   d.sine.amplitude if d.sine else None,
                                   d.sine.period if d.sine else None)  # fmt: skip
    rate_limit = scn.actuators.torque_rate_limit
    if rate_limit is not None and sim.mode == "continuous":
        raise ConfigError("actuators.torque_rate_limit", rate_limit, "null in continuous mode",
                          hint="a rate limit acts per control period (sampled mode)")  # fmt: skip
    for k, c in enumerate(scn.plant.payload_changes):
        if not 0.0 < c.time < duration:
            raise ConfigError(f"plant.payload_changes.{k}.time", c.time,
                              f"a time inside the run, 0 < t < {duration:g} s",
                              hint="the payload at t = 0 is robot.payload")  # fmt: skip
    changes = [(c.time, build_robot(scn.robot, payload=c.payload))
               for c in scn.plant.payload_changes]  # fmt: skip
    engine = ENGINES[sim.engine](robot, contact, disturbance, integrator=sim.integrator,
                                 torque_limit=build_torque_limit(scn, robot),
                                 torque_rate_limit=rate_limit, changes=changes)  # fmt: skip
    # the drives measure the torque they hold when their brakes release at q0 (in contact)
    controller, gains = build_controller(scn, robot, nominal, q0, engine.holding_torque(q0))
    coupling = None
    if ctrl.coupling_check != "off":
        times, postures = planned
        coupling = check_coupling(robot, times, postures, gains, 1.0 / sim.control_rate,
                                  stride=max(1, len(times) // 200))  # fmt: skip
        if coupling is not None and not coupling.holds and ctrl.coupling_check == "refuse":
            raise PlanningError(
                f"coupling check: {coupling.describe()}; move the contact point, choose "
                "another posture (robot.posture: coupling, or robot.initial_q), or set "
                "controller.coupling_check: warn to run anyway"
            )
    if scn.controller.start == "bumpless" and "integral0" in gains:
        # the drives already hold the arm at t0 (this matters with a rate limit)
        engine.initial_torque = controller.compute_initial_torque()
    sensors = SensorSuite(n, force_sensor)
    return RunSetup(scn, robot, surface, contact, force, path, reference, controller, engine,
                    sensors, q0, planner.target.coordinate_index, gains, rng,
                    duration, coupling)  # fmt: skip


def validate_file(path: str | Path) -> RunSetup:
    """Load a scenario and build everything a run needs, without simulating."""
    scn = load_scenario(path)
    try:
        return build_setup(scn)
    except AdccError:
        raise
    except (TypeError, ValueError) as err:  # pragma: no cover - last-resort guard
        raise ConfigError("scenario", str(path), f"valid values ({err})") from None

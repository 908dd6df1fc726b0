"""The scenario file (YAML): pydantic models, loading, validation, and building the run objects.

Only this module knows the YAML. The field names are a public contract (README, "Scenario
format"). Unknown keys are errors. Every error is raised as :class:`adcc.ConfigError` with the
dotted field name and the bad value, so that the CLI can print it on one line.
"""

from __future__ import annotations

import copy
import functools
import inspect
import re
import types
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    field_validator,
    model_validator,
)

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
from adcc.controllers.gains import noise_dead_zone
from adcc.controllers.task_space import CONTACT_FORCE
from adcc.coupling import CouplingCheck, check_coupling
from adcc.engines.base import Engine
from adcc.engines.registry import ENGINES
from adcc.exceptions import (
    AdccError,
    ConfigError,
    FieldModelError,
    FieldPlanningError,
    ModelError,
    PlanningError,
    Said,
)
from adcc.planning import (
    KnownStiffnessPlanner,
    MotionModificationGenerator,
    UnknownStiffnessPlanner,
    default_gain,
)
from adcc.planning.base import ReferenceSource
from adcc.planning.known_stiffness import DEFAULT_RATE as PLANNING_DEFAULT_RATE
from adcc.planning.offline import PlannedReference
from adcc.robots import Robot, load_robot, load_urdf, robot_names, scale_masses
from adcc.robots.registry import _parse_urdf, joint_axes
from adcc.sensors import ForceSensor
from adcc.sensors.encoders import Encoders
from adcc.sensors.guard import EncoderGlitch, ForceDropout, Guard, fault_table
from adcc.sensors.suite import SensorSuite
from adcc.sim.disturbance import InputDisturbance
from adcc.sim.integrators import compute_n_steps
from adcc.surfaces import PatchStiffness, Surface, make_surface
from adcc.surfaces.registry import SURFACES
from adcc.surfaces.stiffness import SurfaceRegions
from adcc.tasks import ForceProfile, make_force_profile, make_path
from adcc.tasks import Path as TaskPath
from adcc.tasks.approach import Approach, DelayedForce, DelayedPath

#: The largest scenario file adcc reads [bytes] (a scenario is a few kB).
MAX_FILE_BYTES = 1_000_000
#: The most values (mappings, lists, scalars) a YAML text may hold, each use of an alias
#: counted again: an alias bomb expands a few lines into billions.
MAX_VALUES = 100_000
#: The deepest nesting of mappings and lists in a YAML text.
MAX_DEPTH = 50
#: The most samples a run may allocate: control periods of the run (its time series) and
#: postures planned before it (``simulation.planning_rate``); about 2 kB each at most.
MAX_SAMPLES = 1_000_000
#: The most physics steps per control period (``simulation.physics_dt``).
MAX_SUBSTEPS = 10_000

_YAML_BASE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when installed: faster


class _Loader(_YAML_BASE):
    """Safe YAML loader with the scalars of YAML 1.2 (core schema): no tag runs code.

    PyYAML follows YAML 1.1, where an exponent needs a sign (``3.0e3`` is a string),
    ``on``/``off``/``yes``/``no`` are booleans (``controller.adaptation: off`` would be
    False), ``010`` is octal and ``2024-01-01`` a date. Here numbers are numbers wherever they
    are written (``1.0e1``, ``3e3``, ``.inf``), only ``true``/``false`` are booleans, and every
    other word is text.
    """


_Loader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in (
    ("bool", r"true|True|TRUE|false|False|FALSE", "tTfF"),
    ("int", r"[-+]?[0-9][0-9_]*|0o[0-7]+|0x[0-9a-fA-F]+", "-+0123456789"),
    ("float", r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)(?:[eE][-+]?[0-9]+)?"
              r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", "-+0123456789."),
    ("null", r"~|null|Null|NULL|", ["~", "n", "N", ""]),
    ("merge", r"<<", "<"),
):  # fmt: skip
    _Loader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}", re.compile(f"^(?:{_pattern})$"),
                                  list(_first))  # fmt: skip


def _construct_int(loader, node) -> int:
    text = loader.construct_scalar(node).replace("_", "")
    if text[:2] in ("0o", "0x"):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text)  # 010 is ten, as in YAML 1.2


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _dotted(path: tuple, indices: bool = True) -> str:
    """``("controller", "gains", "kp")`` → ``controller.gains.kp`` (list indices kept or not)."""
    return ".".join(str(p) for p in path if indices or not isinstance(p, int))


def _check_nodes(root: yaml.Node, source: str) -> None:
    """Refuse a YAML node graph that is not a plain tree of reasonable size.

    Raises:
        ConfigError: a key given twice in one mapping (YAML keeps the last one silently),
            more than :data:`MAX_VALUES` values once aliases are expanded, an alias that
            contains itself, nesting deeper than :data:`MAX_DEPTH`.
    """
    count = 0
    stack: list = [(root, ())]
    open_ids: set[int] = set()  # the collections on the path being walked (a cycle: again)
    while stack:
        node, path = stack.pop()
        if node is None:  # the end of a collection
            open_ids.discard(path)
            continue
        count += 1
        if count > MAX_VALUES:
            raise ConfigError(_dotted(path, indices=False) or "scenario",
                              Said(f"more than {MAX_VALUES} values once its aliases are "
                                   "expanded"),
                              f"at most {MAX_VALUES} values in a scenario",
                              hint=f"in {source}; a YAML alias (*name) repeats its anchor's "
                              "value each time it is used")  # fmt: skip
        if isinstance(node, yaml.ScalarNode):
            continue
        line = node.start_mark.line + 1
        if id(node) in open_ids:
            raise ConfigError(_dotted(path, indices=False) or "scenario",
                              Said(f"an alias inside the value it names (line {line})"),
                              "a value that does not contain itself")  # fmt: skip
        if len(path) > MAX_DEPTH:
            raise ConfigError(_dotted(path[:MAX_DEPTH], indices=False) or "scenario",
                              Said(f"lists or mappings nested {len(path)} deep (line {line})"),
                              f"at most {MAX_DEPTH} levels")  # fmt: skip
        open_ids.add(id(node))
        stack.append((None, id(node)))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((child, (*path, k)) for k, child in reversed(list(enumerate(node.value))))
            continue
        seen: dict[str, int] = {}
        for key, child in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else "?"
            if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                if name in seen:
                    raise ConfigError(_dotted((*path, name)),
                                      Said(f"a second value on line {key.start_mark.line + 1}"),
                                      "each key once in a mapping",
                                      hint=f"the first is on line {seen[name]}; YAML would "
                                      "keep the last one silently")  # fmt: skip
                seen[name] = key.start_mark.line + 1
            stack.append((child, (*path, name)))


def load_yaml(text: str, source: str = "the YAML text"):
    """Parse YAML text with the scenario loader (safe: no tag runs code; YAML 1.2 scalars).

    Args:
        text: The YAML text.
        source: What the text is, for messages (e.g. the file name).

    Raises:
        yaml.YAMLError: the text is not YAML (the error's marks say where).
        ConfigError: a key given twice in a mapping, too many values (an alias bomb), an
            alias that contains itself, too deep a nesting (:func:`_check_nodes`).
    """
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_nodes(node, source)
        return loader.construct_document(node)
    except RecursionError:  # the pure-Python parser on deep nesting (libyaml refuses it)
        raise ConfigError("scenario", source, f"at most {MAX_DEPTH} levels of nesting") from None
    finally:
        loader.dispose()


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
    planar: StrictBool = False


#: The fields of every ``surface`` section beside its shape's own parameters.
SURFACE_FIELDS = ("shape", "stiffness", "stiffness_patch", "gaps", "extent")


class SurfaceSpec(BaseModel):
    """``surface``: shape, its geometry parameters [m], and stiffness k_f [N/m].

    Optional ``gaps: [{from, to[, axis]}]`` and ``extent: {from, to[, axis]}`` in surface
    coordinates [m] (:class:`~adcc.surfaces.stiffness.SurfaceRegions`): no surface inside a
    gap or outside the extent (k_f = 0 there).
    """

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
    #: Δ_i [rad], the noise dead zone of the adaptation (docs/derivation.md §6.5, (S10)): one
    #: number or one per joint; ``auto`` (the default, null): with the sampled law, from each
    #: joint's own encoder (``sensors.encoders``), 3 σ of the noise it puts on z, 0 with ideal
    #: encoders; the paper's pure law (``controller.law: paper``) has no Δ.
    dead_zone: list[float] | float | Literal["auto"] | None = None


class GeneratorSpec(_Strict):
    """``controller.generator``: the motion modification generator (3.33), unknown stiffness."""

    lambda_f: float = Field(1.0, ge=0.0)
    gain: float | None = Field(None, gt=0.0)
    #: The default leaves no residual force error; ``paper`` is (3.33) as printed, for study.
    variant: Literal["paper", "integral", "estimated_stiffness"] = "estimated_stiffness"
    max_depth: float = Field(0.02, gt=0.0)
    stiffness_guess: float = Field(1.0e4, gt=0.0)
    estimator_time: float = Field(0.2, gt=0.0)
    #: No-contact rule (docs/derivation.md, "the generator without contact"): a measured force
    #: at most ``contact_force`` [N] is no contact; after a loss under a wanted force the depth
    #: is held, at most search_force / k̂_f deeper than at the last contact (search_force [N]).
    contact_force: float = Field(CONTACT_FORCE, gt=0.0)
    search_force: float = Field(1.0, ge=0.0)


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
    #: The force loops' no-contact threshold [N] (``hybrid``, ``parallel``, ``admittance``):
    #: at or below this measured normal force they hold their integrals (over a gap); set it
    #: above the force sensor's noise and bias. The generator has its own,
    #: ``controller.generator.contact_force`` (the same default).
    contact_force: float = Field(CONTACT_FORCE, gt=0.0, allow_inf_nan=False)
    gains: GainsSpec = GainsSpec()
    generator: GeneratorSpec | None = None


class ForceSensorSpec(_Strict):
    """``sensors.force``: the tool force sensor: noise [N], bias [N], low-pass cut-off [Hz],
    delay [control samples], and its ``rate`` [Hz] (null: the control rate; else a rate that
    divides it: a new reading every control_rate/rate samples, held in between)."""

    noise_std: float = Field(0.0, ge=0.0)
    bias: float = 0.0
    cutoff_hz: float | None = Field(None, gt=0.0)
    delay_steps: int = Field(0, ge=0)
    rate: float | None = Field(None, gt=0.0)


class EncodersSpec(_Strict):
    """``sensors.encoders``: the joint encoders (:mod:`adcc.sensors.encoders`): ``resolution``
    (quantization step [rad]) and ``noise_std`` [rad], one or one per joint; ``velocity``:
    ``true`` (the drive reports q̇) or ``differenced`` ((q_k − q_{k−1})/T of the sensed
    positions), low-pass filtered at ``velocity_cutoff_hz`` [Hz] if set."""

    resolution: list[Annotated[float, Field(ge=0.0)]] | Annotated[float, Field(ge=0.0)] = 0.0
    noise_std: list[Annotated[float, Field(ge=0.0)]] | Annotated[float, Field(ge=0.0)] = 0.0
    #: ``true`` (a YAML boolean, or the string) or ``differenced``; stored as the string.
    velocity: Literal["true", "differenced"] | bool = "true"
    velocity_cutoff_hz: float | None = Field(None, gt=0.0)

    @field_validator("velocity", mode="before")
    @classmethod
    def _velocity_true(cls, value):
        """``velocity: true`` (a YAML boolean) is the mode ``"true"``; false names no mode."""
        if value is True:
            return "true"
        if value is False:
            raise ValueError("false is not a velocity source")
        return value


class SensorsSpec(_Strict):
    """``sensors``: what the controller measures: the tool force, the joint encoders."""

    force: ForceSensorSpec = ForceSensorSpec()
    encoders: EncodersSpec = EncodersSpec()


class ForceDropoutSpec(_Strict):
    """One entry of ``faults.force_dropout``: from ``start`` [s] for ``duration`` [s] the force
    sensor reads NaN (``reading: nan``) or stays frozen (``reading: frozen``)."""

    start: float = Field(gt=0.0)
    duration: float = Field(gt=0.0)
    reading: Literal["nan", "frozen"] = "nan"


class EncoderGlitchSpec(_Strict):
    """One entry of ``faults.encoder_glitch``: at ``time`` [s] one sample of joint ``joint``
    (0-based) reads ``jump`` [rad] off."""

    time: float = Field(gt=0.0)
    joint: int = Field(ge=0)
    jump: float


class GuardSpec(_Strict):
    """``faults.guard``: the input guard between the sensors and the controller
    (:mod:`adcc.sensors.guard`).

    ``encoder_check``: reject impossible joint-position jumps: ``auto`` (on when the encoders
    are not ideal or a glitch is configured: an ideal encoder cannot glitch), ``on``, ``off``;
    ``max_joint_speed`` [rad/s] (null: the URDF's velocity limits); ``stale_after`` [s] (null:
    three force sensor periods); ``resync_after`` [samples].
    """

    enabled: StrictBool = True
    encoder_check: Literal["auto", "on", "off"] = "auto"
    max_joint_speed: list[Annotated[float, Field(gt=0.0)]] | Annotated[
        float, Field(gt=0.0)] | None = None  # fmt: skip
    stale_after: float | None = Field(None, gt=0.0)
    resync_after: int = Field(5, ge=1)


class FaultsSpec(_Strict):
    """``faults``: sensor faults injected into a run, and the guard that handles them."""

    force_dropout: list[ForceDropoutSpec] = []
    encoder_glitch: list[EncoderGlitchSpec] = []
    guard: GuardSpec = GuardSpec()


#: A number > 0 (an item of a per-joint list too).
_Positive = Annotated[float, Field(gt=0.0)]


class SineSpec(_Strict):
    """``plant.disturbance.sine``: a(t) = amplitude sin(2π t / period) per joint."""

    amplitude: list[float] | float
    period: list[_Positive] | _Positive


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


class FrictionSpec(_Strict):
    """``plant.friction``: τ_f,i = −b_i q̇_i − f_c,i tanh(q̇_i / v_s) of each joint.

    ``viscous`` b [N·m·s/rad] and ``coulomb`` f_c [N·m]: one number or one per joint, ≥ 0;
    ``smoothing_velocity`` v_s [rad/s] > 0 (one or per joint) of the tanh.
    """

    viscous: list[Annotated[float, Field(ge=0.0)]] | Annotated[float, Field(ge=0.0)] = 0.0
    coulomb: list[Annotated[float, Field(ge=0.0)]] | Annotated[float, Field(ge=0.0)] = 0.0
    smoothing_velocity: list[_Positive] | _Positive = 0.01


class PlantSpec(_Strict):
    """``plant``: what acts on the arm besides the controller.

    ``link_mass_scale``: the real arm's link masses and inertias are this factor (one number or
    one per link) times the model's (the payload is not scaled); the controllers' design
    inputs and the nominal model stay what they were (``controller.model: exact`` sees it).
    """

    disturbance: DisturbanceSpec = DisturbanceSpec()
    payload_changes: list[PayloadChangeSpec] = []
    link_mass_scale: list[_Positive] | _Positive = 1.0
    friction: FrictionSpec = FrictionSpec()


#: The default ``simulation.planning_rate`` [Hz] by mode. The plan's cubic Hermite spline
#: through (q_d, q̇_d) at 100 Hz is as exact as the IK itself at 1 kHz sampled control (q_d
#: within 3e-11 rad and q̇_d within 6e-9 rad/s of the IK at every control instant on the
#: shipped UR5 and planar scenarios; the Panda's 1e-8 rad and 3e-6 rad/s, as at 200 Hz, come
#: from its null-space rates' central differences; docs/derivation.md §9); continuous mode,
#: whose solver resolves the spline's knots, keeps 200 Hz (at 100 Hz its torque moves by up to
#: 0.04 N·m where the path ends).
PLANNING_RATES = {"sampled": PLANNING_DEFAULT_RATE, "continuous": 200.0}


class SimulationSpec(_Strict):
    """``simulation``: mode, rates [Hz], steps [s], integrator and solver options.

    ``planning_rate`` left out (or null) is the mode's :data:`PLANNING_RATES` entry.
    """

    mode: Literal["sampled", "continuous"] = "sampled"
    control_rate: float = Field(1000.0, gt=0.0)
    physics_dt: float | None = Field(None, gt=0.0)
    integrator: Literal["rk4", "euler"] = "rk4"
    backend: str = "auto"
    engine: str = "pinocchio"
    planning_rate: float = Field(PLANNING_RATES["sampled"], gt=0.0)
    solver: Literal["Radau", "BDF", "LSODA"] = "Radau"
    rtol: float = Field(1e-7, gt=0.0)
    atol: float = Field(1e-9, gt=0.0)

    @model_validator(mode="before")
    @classmethod
    def _mode_planning_rate(cls, data):
        """The mode's default planning rate where none is given."""
        if isinstance(data, dict) and data.get("planning_rate") is None:
            mode = data.get("mode", "sampled")
            if isinstance(mode, str) and mode in PLANNING_RATES:  # (else: the schema says)
                data = {**data, "planning_rate": PLANNING_RATES[mode]}
        return data


class Scenario(_Strict):
    """A whole scenario file."""

    #: A name, not a path: the default output folder is ``runs/<name>/``.
    name: str = Field(min_length=1, max_length=100, pattern=r"^\w[\w.+=@-]*$")
    seed: int = Field(0, ge=0)
    robot: RobotSpec
    surface: SurfaceSpec
    task: TaskSpec
    controller: ControllerSpec = ControllerSpec()
    sensors: SensorsSpec = SensorsSpec()
    faults: FaultsSpec = FaultsSpec()
    plant: PlantSpec = PlantSpec()
    actuators: ActuatorsSpec = ActuatorsSpec()
    simulation: SimulationSpec = SimulationSpec()


# ------------------------------------------------------------------ messages of the schema

#: What is valid, in words, where the type alone does not say it well (dotted field names).
_EXPECTED = {
    "sensors.encoders.velocity": "true (the drive reports the velocity) or differenced",
    "name": "a name: letters, digits and . _ - + = @, at most 100 characters (not a path)",
    "controller.gains.rough_inertia": "'identify', 'model', or a number > 0 or a list of "
                                      "numbers > 0, one per joint [kg·m²]",
    "actuators.torque_limit": "'urdf', null, or a number > 0 or a list of numbers > 0, one per "
                              "joint [N·m]",
    "actuators.torque_rate_limit": "null, or a number > 0 or a list of numbers > 0, one per "
                                   "joint [N·m/s]",
}  # fmt: skip
#: The free-form gains (per joint: 3 numbers each, or one number for all).
_FREE_GAINS = "a number, or per joint a list of numbers (3 each)"


def _strip_optional(ann):
    if get_origin(ann) in (Union, types.UnionType):
        members = [a for a in get_args(ann) if a is not type(None)]
        if len(members) == 1:
            return members[0]
    return ann


def _is_model(ann) -> bool:
    return isinstance(ann, type) and issubclass(ann, BaseModel)


def _flatten_annotated(ann, metadata=()):
    """(the type, its constraints) of an ``Annotated[...]`` (or of a plain type)."""
    if get_origin(ann) is Annotated:
        base, *extra = get_args(ann)
        flat = list(metadata)
        for m in extra:
            flat.extend(getattr(m, "metadata", None) or [m])  # Field(gt=0) or annotated_types
        return _flatten_annotated(base, flat)
    return ann, list(metadata)


def _bounds(metadata) -> str:
    parts = []
    for m in metadata:
        for attr, sign in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            bound = getattr(m, attr, None)
            if isinstance(bound, int | float):
                parts.append(f"{sign} {bound:g}")
    return (" " + " and ".join(parts)) if parts else ""


def _members(ann) -> list:
    if get_origin(ann) in (Union, types.UnionType):
        return [a for a in get_args(ann) if a is not type(None)]
    return [ann]


def _describe(ann, metadata=(), plural: bool = False) -> str:
    """What a value of type ``ann`` is, in words: ``a number > 0``, ``'known' or 'unknown'``."""
    ann, metadata = _flatten_annotated(ann, metadata)
    if ann is Any:
        return "numbers" if plural else _FREE_GAINS
    members = _members(ann)
    if len(members) == 1 and members[0] is not ann:  # X | None: X (null is leaving it out)
        return _describe(members[0], metadata, plural)
    if len(members) > 1:
        words = [_describe(m, metadata) for m in members]
        numbers = [m for m in members if _flatten_annotated(m)[0] in (float, int)]
        lists = [m for m in members if get_origin(_flatten_annotated(m)[0]) is list]
        if numbers and lists and len(members) == 2:
            return f"{_describe(numbers[0], metadata)} or {_describe(lists[0], metadata)}, one " \
                   "per joint"  # fmt: skip
        return ", ".join(words[:-1]) + " or " + words[-1]
    if ann is type(None):
        return "null"
    if ann is bool:
        return "true or false"
    if ann is float:
        return ("numbers" if plural else "a number") + _bounds(metadata)
    if ann is int:
        return ("integers" if plural else "an integer") + _bounds(metadata)
    if ann is str:
        return "texts" if plural else "a text"
    if get_origin(ann) is Literal:
        values = [repr(v) for v in get_args(ann)]
        return values[0] if len(values) == 1 else ", ".join(values[:-1]) + " or " + values[-1]
    if get_origin(ann) is list:
        return "a list of " + _describe(get_args(ann)[0], plural=True)
    if _is_model(ann):
        fields = ", ".join(ann.model_fields)
        return f"mappings {{{fields}}}" if plural else f"a mapping {{{fields}}}"
    return getattr(ann, "__name__", str(ann))  # pragma: no cover - every field type is above


def _numbers_only(ann) -> bool:
    """True if every value the type takes is a number or a list of numbers (no words)."""
    ann = _flatten_annotated(ann)[0]
    out = []
    for m in _members(ann):
        m = _flatten_annotated(m)[0]
        if get_origin(m) is list:
            m = _flatten_annotated(get_args(m)[0])[0]
        out.append(m in (float, int))
    return bool(out) and all(out)


def _takes_bool(ann) -> bool:
    return any(_flatten_annotated(m)[0] is bool for m in _members(_flatten_annotated(ann)[0]))


def _field_of(loc) -> tuple[tuple, Any]:
    """The scenario field that a location (pydantic's, or a path in the data) is in.

    Returns:
        (its path: the mapping keys down to the field, with the index of an item of a list of
        mappings such as ``plant.payload_changes.0.time``; its ``FieldInfo``, or None if the
        location is not a field of the schema).
    """
    model, path, info = Scenario, [], None
    items = list(loc)
    while items and model is not None:
        key = items.pop(0)
        if not (isinstance(key, str) and key in model.model_fields):
            return tuple(path), None
        info = model.model_fields[key]
        path.append(key)
        ann = _strip_optional(info.annotation)
        model = None
        if _is_model(ann):
            model = ann
        elif get_origin(ann) is list and _is_model(get_args(ann)[0]) and items \
                and isinstance(items[0], int):  # fmt: skip
            path.append(items.pop(0))
            model, info = get_args(ann)[0], None
    return tuple(path), info


def _expected(path: tuple, info) -> str:
    name = _dotted(path, indices=False)
    if name in _EXPECTED:
        return _EXPECTED[name]
    return _describe(info.annotation, info.metadata)


def _value_at(data, path: tuple, default=None):
    node = data
    for key in path:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return default
    return node


def _model_at(path: tuple):
    """The schema's model of the mapping at ``path`` (list indices skipped), or None."""
    model = Scenario
    for key in path:
        if isinstance(key, int):
            continue
        info = model.model_fields.get(key) if isinstance(key, str) else None
        if info is None:
            return None
        ann = _strip_optional(info.annotation)
        if get_origin(ann) is list:
            ann = get_args(ann)[0]
        if not _is_model(ann):
            return None
        model = ann
    return model


def _valid_keys(path: tuple) -> set[str]:
    """The keys that are fields of the mapping at ``path`` (for ``surface``: its common fields
    and every shape's parameters too), so that a hint never calls one of them a typo."""
    model = _model_at(path)
    keys = set(model.model_fields) if model is not None else set()
    if model is SurfaceSpec:
        keys.update(SURFACE_FIELDS)
        for cls in SURFACES.values():
            keys.update(inspect.signature(cls).parameters)
    return keys


def _field_names(path: tuple) -> str:
    """``unknown keys are errors; the fields of robot are model, urdf, ...`` (at ``path``)."""
    model = _model_at(path)
    if model is None:  # pragma: no cover - pydantic reports unknown keys of models only
        return "unknown keys are errors"
    where = _dotted(path) or "a scenario"
    return f"unknown keys are errors; the fields of {where} are {', '.join(model.model_fields)}"


def _format_validation_error(err: ValidationError, data: Any = None) -> ConfigError:
    """The first error of pydantic as a :class:`ConfigError` in the user's words.

    The field is the user's dotted key path (pydantic's union tags such as ``list[float]`` or
    ``literal['urdf']`` are not fields), the value is what the user wrote there, and
    "expected" says what is valid (every option of a union, the bounds of a number).
    """
    first = err.errors()[0]
    loc = tuple(first["loc"])
    kind = first["type"]
    if kind in ("extra_forbidden", "invalid_key"):
        path = tuple(p for p in loc if not (isinstance(p, str) and "[" in p))
        value = first.get("input")
        if kind == "invalid_key":
            value = Said(f"the key {value!r}")
        return ConfigError(_dotted(path), value, "no such field", hint=_field_names(path[:-1]))
    path, info = _field_of(loc)
    if info is None:  # pragma: no cover - every location pydantic reports is a field
        msg = re.sub(r"^Input should be ", "", first["msg"])
        return ConfigError(_dotted(loc), first.get("input"), msg[0].lower() + msg[1:])
    field = _dotted(path)
    expected = _expected(path, info)
    if kind == "missing":
        hint = "this field is required"
        parent = _value_at(data, path[:-1]) if data is not None else None
        if isinstance(parent, dict):  # a typo of the missing key, kept as an extra field?
            import difflib

            keys = [k for k in parent if isinstance(k, str) and k not in _valid_keys(path[:-1])]
            near = difflib.get_close_matches(str(path[-1]), keys, n=1, cutoff=0.75)
            if near:
                hint = f"this field is required; {_dotted((*path[:-1], near[0]))} is set: a typo?"
        return ConfigError(field, Said("nothing"), expected, hint=hint)
    value = _value_at(data, path, first.get("input")) if data is not None else first.get("input")
    hint = None
    if any(e["type"] == "finite_number" and _field_of(e["loc"])[0] == path for e in err.errors()):
        hint = "finite: not .nan or .inf"
    elif isinstance(value, str) and _numbers_only(info.annotation):
        hint = _text_hint(value)
    return ConfigError(field, value, expected, hint=hint)


def _text_hint(text: str) -> str | None:
    """Advice for text written where a number is meant."""
    if re.fullmatch(r"\s*[-+]?\d+,\d*\s*", text):
        return "the decimal mark is a point: 0.5"
    try:
        float(text)
    except ValueError:
        if re.match(r"\s*[-+]?\.?\d", text):
            return "write the number alone: units are SI and implied"
        return None
    return "a number in quotes is text: write it without quotes"


#: A number as YAML 1.2 writes it (``1.0e4``, ``3e3``, ``-2``): text of this form where a number
#: is meant is that number (PyYAML's ``safe_load`` reads ``1.0e4`` as text).
_NUMBER = re.compile(
    r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)"
)


def _numbers_in(value):
    """``value`` with every text written as a number (:data:`_NUMBER`) read as that number."""
    if isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
        text = value.strip().replace("_", "")
        return float(text) if re.search(r"[.eEnN]", text) else int(text)
    if isinstance(value, list):
        return [_numbers_in(v) for v in value]
    if isinstance(value, dict):
        return {k: _numbers_in(v) for k, v in value.items()}
    return value


#: How :func:`_checked_values` treats a field (:func:`_field_kind`).
_MODEL, _MODEL_LIST, _FREE, _LEAF, _PASS = range(5)


@functools.cache
def _field_kind(model, key) -> tuple[int, Any]:
    """How :func:`_checked_values` treats field ``key`` of ``model`` (its annotation read once
    per field and process, not per value: a sweep validates thousands of points).

    Returns:
        (kind, what it needs): (_MODEL, the sub-model), (_MODEL_LIST, the item model),
        (_FREE, None) for free-form values, (_LEAF, the FieldInfo) for a field that does not
        take booleans, (_PASS, None) for one that does, or for a key that is not a field.
    """
    info = model.model_fields.get(key)
    if info is None:
        return (_FREE if model.model_config.get("extra") == "allow" else _PASS), None
    ann = _strip_optional(info.annotation)
    if _is_model(ann):
        return _MODEL, ann
    if get_origin(ann) is list and _is_model(get_args(ann)[0]):
        return _MODEL_LIST, get_args(ann)[0]
    if ann is Any:
        return _FREE, None
    return (_PASS, None) if _takes_bool(ann) else (_LEAF, info)


def _plain_copy(value):
    """A deep copy of parsed YAML (mappings, lists, scalars); anything else by copy.deepcopy."""
    if isinstance(value, dict):
        return {k: _plain_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain_copy(v) for v in value]
    if value is None or isinstance(value, str | int | float):  # immutable (bool is an int)
        return value
    return copy.deepcopy(value)


def _checked_values(data: dict) -> dict:
    """A copy of ``data`` ready for the schema: booleans where numbers are meant are refused
    (pydantic would read ``true`` as 1), and in the free-form values (a surface's and a
    profile's parameters, the matrix gains) a number written as text (``'1.0e4'``) is read as
    that number, as the schema's own number fields read it. Unknown keys are left to the
    schema (its error says so).
    """
    try:
        data = _plain_copy(data)
    except RecursionError:  # a mapping that contains itself (from Python; YAML refuses it)
        data = copy.deepcopy(data)
    stack: list = [(data, (), Scenario)]
    while stack:
        value, path, model = stack.pop()
        if not isinstance(value, dict):
            continue
        for key, item in value.items():
            kind, what = _field_kind(model, key)
            if kind == _PASS:
                continue
            where = (*path, key)
            if kind == _MODEL:
                stack.append((item, where, what))
            elif kind == _MODEL_LIST:
                if isinstance(item, list):
                    stack.extend((x, (*where, k), what) for k, x in enumerate(item))
            elif kind == _FREE:
                # free-form: an unknown key of a model that allows extras (numbers), or Any
                expected = _FREE_GAINS if key in model.model_fields else "numbers"
                _check_free(where, item, expected)
                value[key] = _numbers_in(item)
            else:
                _check_leaf(where, item, what)
    return data


def _scalars(value):
    """The scalars inside nested lists and mappings (the node check bounds their number)."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list | tuple):
            stack.extend(v)
        else:
            yield v


def _check_free(path: tuple, value, expected: str) -> None:
    if any(isinstance(v, bool) for v in _scalars(value)):
        raise ConfigError(_dotted(path), value, expected, hint="true and false are not numbers")


def _check_leaf(path: tuple, value, info) -> None:
    scalars = list(_scalars(value)) if isinstance(value, list | dict) else [value]
    if any(isinstance(v, bool) for v in scalars):
        hint = "true and false are not numbers" if _numbers_only(info.annotation) else None
        raise ConfigError(_dotted(path), value, _expected(path, info), hint=hint)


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
        ConfigError: naming the first bad field, echoing what was written there and saying
            what is valid. Booleans are refused where numbers are meant.
    """
    if not isinstance(data, dict):
        raise ConfigError("scenario", type(data).__name__, "a mapping of fields")
    try:
        scn = Scenario.model_validate(_checked_values(data))
    except ValidationError as err:
        raise _format_validation_error(err, data) from None
    _check_gains(scn.controller.gains, data)
    _check_sizes(scn, data)
    return scn


def _decode(raw: bytes, source: str) -> str:
    """The text of a scenario file's bytes: UTF-8 (a byte order mark is skipped)."""
    for bom, encoding in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                          (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):  # fmt: skip
        if raw.startswith(bom):
            raise ConfigError("scenario", source, "a UTF-8 text file",
                              hint=f"this one is {encoding}: save it as UTF-8")  # fmt: skip
    if b"\x00" in raw:
        line = raw[: raw.index(b"\x00")].count(b"\n") + 1
        raise ConfigError("scenario", source, "a UTF-8 text file",
                          hint=f"a NUL byte on line {line}: UTF-16 or not a text file; save it "
                          "as UTF-8")  # fmt: skip
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ConfigError("scenario", source, "a UTF-8 text file",
                          hint=f"byte 0x{raw[err.start]:02x} on line {line} is not UTF-8; save "
                          "the file as UTF-8") from None  # fmt: skip


def read_scenario_text(path: str | Path) -> str:
    """The text of a scenario (or sweep) file, checked before it is parsed.

    Raises:
        ConfigError: the file is missing or not a file, larger than :data:`MAX_FILE_BYTES`, or
            not UTF-8 text (UTF-16, NUL bytes, bytes that are not UTF-8).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError("scenario", str(p), "an existing YAML file")
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise ConfigError("scenario", str(p), "a file that can be read",
                          hint=err.strerror or str(err)) from None  # fmt: skip
    if len(raw) > MAX_FILE_BYTES:
        size = max(p.stat().st_size, len(raw))
        raise ConfigError("scenario", str(p), f"a scenario file of at most "
                          f"{MAX_FILE_BYTES / 1e6:g} MB", hint=f"this one has "
                          f"{size / 1e6:.3g} MB")  # fmt: skip
    return _decode(raw, str(p))


def _yaml_problem(err: yaml.YAMLError) -> str:
    """``parse error at line 3: mapping values are not allowed here`` for a YAML error."""
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    where = f"line {mark.line + 1}" if mark is not None else "?"
    problem = getattr(err, "problem", None) or getattr(err, "reason", None) or ""
    problem = " ".join(str(problem).split())[:100]
    return f"parse error at {where}" + (f": {problem}" if problem else "")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a YAML scenario file.

    Raises:
        ConfigError: the file is missing, too large, not UTF-8 or not YAML
            (:func:`read_scenario_text`, :func:`load_yaml`), or has a bad field.
    """
    text = read_scenario_text(path)
    try:
        data = load_yaml(text, source=str(path))
    except yaml.YAMLError as err:
        raise ConfigError("scenario", str(path), f"valid YAML ({_yaml_problem(err)})") from None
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


def build_plant(scn: Scenario, payload: float | None = None) -> Robot:
    """The real arm: ``robot`` with ``plant.link_mass_scale`` and ``plant.friction``.

    Args:
        scn: The scenario.
        payload: Overrides ``robot.payload`` [kg] (a payload change).
    """
    from adcc.sim.disturbance import JointFriction

    robot = build_robot(scn.robot, payload=payload)
    scale = scn.plant.link_mass_scale
    if isinstance(scale, list) or scale != 1.0:  # (a list: its length is checked)
        robot = scale_masses(robot, scale)
    f = scn.plant.friction
    friction = JointFriction(robot.nq, f.viscous, f.coulomb, f.smoothing_velocity)
    robot.friction = friction if friction.active else None
    return robot


def _check_friction_steps(scn: Scenario, engine, q0) -> None:
    """Refuse a friction so stiff (small ``smoothing_velocity``) that the engine would split a
    control period into more than :data:`MAX_SUBSTEPS` steps (its rule: (h/m) λ_f ≤ 1)."""
    lam = getattr(engine, "friction_stiffness", lambda q: 0.0)(q0)
    period = 1.0 / scn.simulation.control_rate
    if scn.simulation.mode != "sampled" or lam * period <= MAX_SUBSTEPS:
        return
    v_s = np.asarray(scn.plant.friction.smoothing_velocity, dtype=float)
    smallest = float(np.max(v_s)) * lam * period / MAX_SUBSTEPS
    raise ConfigError("plant.friction.smoothing_velocity", scn.plant.friction.smoothing_velocity,
                      f"at least about {smallest:.3g} rad/s with this friction and arm",
                      hint=f"a smaller one needs more than {MAX_SUBSTEPS} physics steps per "
                      "control period (the smoothed Coulomb law is stiff near q̇ = 0)")  # fmt: skip


def build_robot(spec: RobotSpec, payload: float | None = None) -> Robot:
    """The arm of a ``robot`` spec (``payload`` overrides the spec's)."""
    m = spec.payload if payload is None else payload
    if (spec.model is None) == (spec.urdf is None):
        raise ConfigError(
            "robot", spec.model_dump(exclude_unset=True), "exactly one of robot.model or robot.urdf"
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
    try:
        robot = load_urdf(spec.urdf, spec.tool_frame, payload=m, planar=spec.planar)
    except ModelError as err:
        raise _urdf_error(spec, err) from None
    axes = joint_axes(robot.model)
    if not spec.planar and robot.nq < 6 and np.all(np.abs(np.abs(axes[:, 1]) - 1.0) < 1e-9):
        raise ConfigError("robot.planar", False,
                          "true for this URDF: all its joint axes are parallel to world y",
                          hint="a planar chain cannot be planned as a spatial arm")  # fmt: skip
    return robot


def _urdf_error(spec: RobotSpec, err: ModelError) -> FieldModelError:
    """The field behind a URDF that cannot be loaded: ``robot.urdf`` or ``robot.tool_frame``."""
    path = Path(spec.urdf).expanduser()
    if not path.is_file():
        hint = None if path.is_absolute() else f"a relative path is read from {Path.cwd()}"
        return FieldModelError("robot.urdf", spec.urdf, "an existing URDF file", hint=hint)
    try:
        model = _parse_urdf(path)
    except ModelError as parse:
        return FieldModelError("robot.urdf", spec.urdf, "a URDF file that parses",
                               hint=str(parse))  # fmt: skip
    if not model.existFrame(spec.tool_frame):
        frames = [f.name for f in model.frames if f.name != "universe"]
        shown = ", ".join(frames[:12]) + (", ..." if len(frames) > 12 else "")
        return FieldModelError("robot.tool_frame", spec.tool_frame,
                               f"a frame of the URDF: {shown}")  # fmt: skip
    return FieldModelError("robot.urdf", spec.urdf,
                           "the URDF of a fixed-base arm of revolute joints with <limit> tags",
                           hint=str(err))  # fmt: skip


@contextmanager
def _planning_fields(scn: Scenario, approach: Approach | None):
    """Name the field behind a planning error: ``task.approach.height`` when the descent
    fails, ``task.path`` when a point of the task does, the robot when the task needs more
    joints than the arm has."""
    try:
        yield
    except FieldPlanningError:
        raise
    except PlanningError as err:
        text = str(err)
        match = re.match(r"t = ([-+0-9.eE]+) s: ", text)
        if match is None:
            field = "robot.urdf" if scn.robot.urdf else "robot.model"
            value = scn.robot.urdf or scn.robot.model
            raise FieldPlanningError(field, value, "an arm that can follow the task",
                                     hint=text) from None  # fmt: skip
        if approach is not None and float(match.group(1)) < approach.duration:
            raise FieldPlanningError("task.approach.height", scn.task.approach.height,
                                     "a start height the arm can reach above the path's first "
                                     "point", hint=text) from None  # fmt: skip
        raise FieldPlanningError("task.path", scn.task.path.model_dump(),
                                 "a path on the surface that the arm can reach and follow",
                                 hint=text) from None  # fmt: skip


def _check_sizes(scn: Scenario, data: dict | None = None) -> None:
    """Refuse a run that would allocate more than :data:`MAX_SAMPLES` samples or take more
    than :data:`MAX_SUBSTEPS` physics steps per control period, naming the field to change
    (and echoing what ``data``, the parsed YAML if at hand, says there)."""

    def refuse(field: str, value, expected: str, hint: str) -> ConfigError:
        if data is not None:
            value = _value_at(data, tuple(field.split(".")), value)
        return ConfigError(field, value, expected, hint=hint)

    sim, task = scn.simulation, scn.task
    approach = task.approach.height / task.approach.speed if task.approach else 0.0
    total = approach + task.duration
    rate = sim.control_rate
    why = f"a run records at most {MAX_SAMPLES} samples, one per control period"
    if total * rate > MAX_SAMPLES:
        if rate / 1000.0 > total / 10.0:  # the rate is the odd one out
            raise refuse(
                "simulation.control_rate",
                rate,
                f"at most {MAX_SAMPLES / total:.4g} Hz for a run of {total:.4g} s",
                why,
            )
        if approach > task.duration:
            slowest = task.approach.height * rate / MAX_SAMPLES
            raise refuse(
                "task.approach.speed",
                task.approach.speed,
                f"at least {slowest:.4g} m/s at simulation.control_rate = {rate:g} Hz "
                f"(the approach lasts {approach:.4g} s)",
                why,
            )
        raise refuse(
            "task.duration",
            task.duration,
            f"at most {MAX_SAMPLES / rate - approach:.4g}"
            f" s at simulation.control_rate = {rate:g} Hz",
            why,
        )
    plan_rate = sim.planning_rate
    if scn.controller.stiffness == "known" and total * plan_rate > MAX_SAMPLES:
        why = f"the plan holds at most {MAX_SAMPLES} postures"
        if plan_rate / PLANNING_RATES[sim.mode] > total / 10.0:
            raise refuse(
                "simulation.planning_rate",
                plan_rate,
                f"at most {MAX_SAMPLES / total:.4g} Hz for a run of {total:.4g} s",
                why,
            )
        raise refuse(
            "task.duration",
            task.duration,
            f"at most "
            f"{MAX_SAMPLES / plan_rate - approach:.4g} s at simulation.planning_rate = "
            f"{plan_rate:g} Hz",
            why,
        )
    dt = sim.physics_dt
    if sim.mode == "sampled" and dt is not None and 1.0 / (rate * dt) > MAX_SUBSTEPS * 1.000001:
        raise refuse(
            "simulation.physics_dt",
            dt,
            f"at least {1.0 / (rate * MAX_SUBSTEPS):.4g} s "
            f"at simulation.control_rate = {rate:g} Hz",
            f"at most {MAX_SUBSTEPS} physics steps per control period",
        )


def build_stiffness(scn: Scenario, robot: Robot):
    """k_f [N/m], a :class:`PatchStiffness` of the surface coordinates (``stiffness_patch``),
    either of them with holes (``surface.gaps``, ``surface.extent``: :class:`SurfaceRegions`)."""
    stiffness = _build_patch(scn, robot)
    dump = scn.surface.model_dump()
    if dump.get("gaps") is None and dump.get("extent") is None:
        return stiffness
    return SurfaceRegions(stiffness, dump.get("gaps"), dump.get("extent"))


def _build_patch(scn: Scenario, robot: Robot):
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


def _per_joint(name: str, value, n: int, positive: bool = False) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ConfigError(f"controller.gains.{name}", value,
                          f"a number or a list of {n} numbers (one per joint)")  # fmt: skip
    if positive and not (np.isfinite(arr).all() and (arr > 0).all()):
        raise ConfigError(f"controller.gains.{name}", value,
                          f"a number > 0 or a list of {n} numbers > 0 (one per joint)")  # fmt: skip
    return arr


def _check_gains(gains: GainsSpec, data: dict | None = None) -> None:
    """Refuse NaN in any gain (``.inf`` is allowed: no limit), and a design gain that is not
    > 0, echoing what was written (``data``: the parsed YAML, if at hand)."""
    for key, value in gains.model_dump().items():
        if value is None or (isinstance(value, str) and key in ("rough_inertia", "dead_zone")):
            continue
        path = ("controller", "gains", key)
        value = _value_at(data, path, value) if data is not None else value
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(_dotted(path), value,
                              _expected(path, GainsSpec.model_fields[key])) from None  # fmt: skip
        if np.isnan(arr).any():
            raise ConfigError(_dotted(path), value, _expected(path, GainsSpec.model_fields[key]),
                              hint=".nan is not a gain (.inf is: no limit)")  # fmt: skip
        if key in _DESIGN_KEYS and not (np.isfinite(arr).all() and (arr > 0).all()):
            raise ConfigError(_dotted(path), value, _expected(path, GainsSpec.model_fields[key]))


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
    return _per_joint("rough_inertia", scn.controller.gains.rough_inertia, robot.nq,
                      positive=True)  # fmt: skip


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

    # what the drives measure on their own before the task (inertia, holding torque), when
    # the design needs it (a drive that cannot measure, e.g. through friction, says so)
    measured = None
    if tuning_source(scn) == "identify" or holding is None:
        measured = identify_joints(robot, q0, 1.0 / scn.simulation.control_rate)
    rough = build_rough_inertia(scn, robot, nominal, q0, measured)
    rated = _per_joint("rated_torque", robot.rated_torque if g.rated_torque is None
                       else g.rated_torque, n, positive=True)  # fmt: skip
    base = default_gains(rough, rated, 1.0 / scn.simulation.control_rate, law=law,
                         torque_limit=build_torque_limit(scn, robot))  # fmt: skip
    overrides = {
        k: v for k, v in g.model_dump().items()
        if v is not None and k not in (*_DESIGN_KEYS, "dead_zone")
    }  # fmt: skip
    for key in ("kp", "kd", "epsilon_decay", "epsilon0", "sigma", "gain_limit", "integral_rate",
                "integral_limit", "integral0"):  # fmt: skip
        if key in overrides:
            overrides[key] = _per_joint(key, overrides[key], n)
    # the user's gains first, so that Δ and the bumpless start are made with the gains in use
    # (γ, k_max, κ_I); the values the start sets (β̂(t0), ∫e1(t0)) are the user's if given
    late = {k: overrides.pop(k) for k in ("beta0", "integral0") if k in overrides}
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(overrides)
    base = AdaptiveGains(**fields)
    if g.dead_zone not in (None, "auto"):  # Δ (S10): before the start, which leaves headroom Δ
        dz = _per_joint("dead_zone", g.dead_zone, n)
    elif law == "sampled":  # each joint's own noise floor (the paper's pure law has no Δ)
        enc = scn.sensors.encoders
        dz = noise_dead_zone(base.gamma, 1.0 / scn.simulation.control_rate, enc.noise_std,
                             enc.resolution, enc.velocity, enc.velocity_cutoff_hz)  # fmt: skip
    else:
        dz = 0.0
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    base = AdaptiveGains(**(fields | {"dead_zone": np.broadcast_to(dz, (n,)).copy()}))
    if scn.controller.start == "bumpless":  # a user's beta0 / integral0 win (below)
        base = bumpless_start(base, measured.static_torque if holding is None else holding)
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(late)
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
            model = build_plant(scn)
            model.friction = None  # (a rigid-body model: M, C, g; no friction law)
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
                              contact_force=float(ctrl.contact_force),
                              )  # fmt: skip
    controller = cls.from_design(design)
    controller.model_name = model_name
    return controller, used


#: The force profile a pure position servo is planned with (the tool on the surface).
_NO_FORCE = make_force_profile("constant", value=0.0)


def build_setup(scn: Scenario) -> RunSetup:
    """Build robot, surface, task, reference source, controller, sensors and engine.

    The reference is planned here, so an unreachable target is reported before simulating.

    Raises:
        AdccError: a bad field (ConfigError), model (ModelError) or target (PlanningError);
            a model or planning error names the field behind it too (``FieldModelError``,
            ``FieldPlanningError``).
    """
    _check_sizes(scn)
    _check_gains(scn.controller.gains)
    rng = np.random.default_rng(scn.seed)
    robot = build_plant(scn)
    nominal = build_robot(scn.robot, payload=0.0)
    n = robot.nq
    common = SURFACE_FIELDS
    surf_params = {k: v for k, v in scn.surface.model_dump().items() if k not in common}
    surface = make_surface(scn.surface.shape, also=common, **surf_params)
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
    if path.dim == 2:  # a path through the chart's singular set (a sphere's pole) is refused
        surface.check_path(path.compute_array(np.linspace(0.0, scn.task.duration, 401)))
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
    if ctrl.type not in CONTROLLERS:
        raise ConfigError("controller.type", ctrl.type, f"one of {sorted(CONTROLLERS)}")
    approach = None
    duration = scn.task.duration
    if scn.task.approach is not None:
        approach = Approach(scn.task.approach.height, scn.task.approach.speed)
        force = DelayedForce(force, approach.duration)
        path = DelayedPath(path, approach.duration)
        duration = approach.duration + scn.task.duration
    force_sensor = ForceSensor(**scn.sensors.force.model_dump(exclude={"rate"}), rng=rng)
    if ctrl.stiffness == "known":
        if ctrl.generator is not None:
            raise ConfigError("controller.generator", ctrl.generator.model_dump(exclude_unset=True),
                              "no generator with controller.stiffness: known")  # fmt: skip
        # the planners use kinematics only, of the arm as the user knows it (no payload); a
        # pure position servo's plan keeps the tool on the surface (no contact depth)
        planned_force = force if CONTROLLERS[ctrl.type].uses_contact else _NO_FORCE
        with _planning_fields(scn, approach):
            planner = KnownStiffnessPlanner(nominal, contact, planned_force, path,
                                            q_start=q_init, rate=sim.planning_rate,
                                            approach=approach,
                                            posture=scn.robot.posture)  # fmt: skip
            trajectory = planner.compute_reference(duration)
        reference = PlannedReference(trajectory, force, path, planner.target)
        planned = (trajectory.t, trajectory.q_d)
    else:
        if not CONTROLLERS[ctrl.type].uses_contact:
            raise ConfigError(
                "controller.type", ctrl.type,
                "a controller with a force loop or contact planning with "
                "controller.stiffness: unknown",
                hint="a pure position servo has no way to reach the force",
            )  # fmt: skip
        gen_spec = (ctrl.generator or GeneratorSpec()).model_dump()
        if gen_spec["gain"] is None:
            gen_spec["gain"] = default_gain(gen_spec["variant"], 1.0 / sim.control_rate)
        generator = MotionModificationGenerator(**gen_spec)
        with _planning_fields(scn, approach):
            planner = UnknownStiffnessPlanner(nominal, surface, force, path, generator,
                                              q_start=q_init, posture=scn.robot.posture,
                                              approach=approach)  # fmt: skip
        reference = planner
    q0 = reference.q_initial.copy() if q_init is None else q_init
    if ctrl.stiffness != "known":
        planned = (np.zeros(1), q0[None, :])  # the online planner's later postures are unknown
    if sim.mode == "continuous" and not force_sensor.ideal:
        raise ConfigError(
            "sensors.force", scn.sensors.force.model_dump(exclude_unset=True),
            "an ideal sensor in continuous mode",
            hint="noise, bias, filter and delay are sampled-mode effects",
        )  # fmt: skip
    sensors = build_sensors(scn, robot, force_sensor, duration)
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
    changes = [(c.time, build_plant(scn, payload=c.payload))
               for c in scn.plant.payload_changes]  # fmt: skip
    engine = ENGINES[sim.engine](robot, contact, disturbance, integrator=sim.integrator,
                                 torque_limit=build_torque_limit(scn, robot),
                                 torque_rate_limit=rate_limit, changes=changes)  # fmt: skip
    _check_friction_steps(scn, engine, q0)
    # the drives measure the torque they hold when their brakes release at q0 (in contact)
    controller, gains = build_controller(scn, robot, nominal, q0, engine.holding_torque(q0))
    coupling = None
    if ctrl.coupling_check != "off":
        times, postures = planned
        coupling = check_coupling(robot, times, postures, gains, 1.0 / sim.control_rate,
                                  stride=max(1, len(times) // 200))  # fmt: skip
        if coupling is not None and not coupling.holds and ctrl.coupling_check == "refuse":
            rated = getattr(robot, "rated_payload", None)
            if rated is not None and scn.robot.payload > rated:  # the likely cause: name it
                raise FieldPlanningError(
                    "robot.payload", scn.robot.payload,
                    f"a payload the per-joint gains can hold at these postures (the "
                    f"{robot.name} is rated {rated:g} kg; docs/derivation.md §8)",
                    hint=f"coupling check: {coupling.describe()}; a payload above the rating "
                    "is the likely cause; the posture can be one too (robot.posture: coupling, "
                    "or robot.initial_q); controller.coupling_check: warn runs it anyway (an "
                    "overload study)",
                )  # fmt: skip
            raise FieldPlanningError(
                "controller.coupling_check", ctrl.coupling_check,
                "gains and postures that pass the coupling check (docs/derivation.md §8)",
                hint=f"coupling check: {coupling.describe()}; move the contact point, choose "
                "another posture (robot.posture: coupling, or robot.initial_q), or set "
                "controller.coupling_check: warn to run anyway",
            )  # fmt: skip
    if scn.controller.start == "bumpless" and "integral0" in gains:
        # the drives already hold the arm at t0 (this matters with a rate limit)
        engine.initial_torque = controller.compute_initial_torque()
    return RunSetup(scn, robot, surface, contact, force, path, reference, controller, engine,
                    sensors, q0, planner.target.coordinate_index, gains, rng,
                    duration, coupling)  # fmt: skip


def build_sensors(scn: Scenario, robot: Robot, force_sensor: ForceSensor,
                  duration: float) -> SensorSuite:  # fmt: skip
    """The sensor suite of a scenario: ``sensors`` (force sensor, its rate, the encoders) and
    ``faults`` (the injected faults and the input guard).

    The encoders draw their noise from their own generator, seeded from the scenario's seed
    (``default_rng([seed, 1])``), so adding encoder noise leaves the force noise unchanged.

    Raises:
        ConfigError: a field of ``sensors`` or ``faults`` that this arm or run cannot take
            (a list of the wrong length, a force rate that does not divide the control rate, a
            fault outside the run or on a joint the arm has not, non-ideal sensors or faults
            in continuous mode).
    """
    n = robot.nq
    sim = scn.simulation
    dt = 1.0 / sim.control_rate
    spec = scn.sensors
    enc = spec.encoders
    filters = [("sensors.encoders.velocity_cutoff_hz", enc.velocity_cutoff_hz)]
    if sim.mode == "sampled":  # continuous mode refuses a filtered force sensor (below)
        filters.append(("sensors.force.cutoff_hz", spec.force.cutoff_hz))
    for field, cutoff in filters:
        if cutoff is not None and cutoff >= 0.5 * sim.control_rate:
            raise ConfigError(field, cutoff,
                              f"a cut-off below half the control rate ({0.5 * sim.control_rate:g} "
                              "Hz)", hint="a filter sampled at the control rate cannot pass "
                              "more; a cut-off in rad/s?")  # fmt: skip
    encoders = Encoders(n, enc.resolution, enc.noise_std, enc.velocity, enc.velocity_cutoff_hz,
                        rng=np.random.default_rng([scn.seed, 1]))  # fmt: skip
    faults = scn.faults
    table = fault_table(
        n, duration, dt,
        [ForceDropout(d.start, d.duration, d.reading) for d in faults.force_dropout],
        [EncoderGlitch(g.time, g.joint, g.jump) for g in faults.encoder_glitch],
    )  # fmt: skip
    gs = faults.guard
    speed = robot.velocity_limit if gs.max_joint_speed is None else gs.max_joint_speed
    if np.ndim(speed) == 1 and len(speed) != n:
        raise ConfigError("faults.guard.max_joint_speed", gs.max_joint_speed,
                          f"one number or a list of {n} speeds [rad/s]")  # fmt: skip
    speed = np.broadcast_to(np.asarray(speed, dtype=float), (n,))
    speed = np.where(np.isfinite(speed) & (speed > 0), speed, 100.0)  # no limit: the runaway's
    check = gs.encoder_check == "on" or (
        gs.encoder_check == "auto" and (not encoders.ideal or bool(faults.encoder_glitch))
    )
    guard = Guard(enabled=gs.enabled, encoder_check=check, max_joint_speed=speed,
                  stale_after=gs.stale_after, resync_after=gs.resync_after)  # fmt: skip
    suite = SensorSuite(n, force_sensor, encoders, dt=dt, force_rate=spec.force.rate,
                        faults=table, guard=guard)  # fmt: skip
    if sim.mode == "continuous" and not suite.ideal:
        raise ConfigError(
            "sensors" if table.size == 0 else "faults",
            spec.model_dump(exclude_unset=True) if table.size == 0
            else faults.model_dump(exclude_unset=True),
            "ideal sensors and no faults in continuous mode",
            hint="quantization, noise, differencing, sensor rates and faults are sampled-mode "
            "effects",
        )  # fmt: skip
    return suite


def validate_file(path: str | Path) -> RunSetup:
    """Load a scenario and build everything a run needs, without simulating."""
    scn = load_scenario(path)
    try:
        return build_setup(scn)
    except AdccError:
        raise
    except (TypeError, ValueError) as err:  # pragma: no cover - last-resort guard
        raise ConfigError("scenario", str(path), f"valid values ({err})") from None


def input_warnings(setup: RunSetup) -> list[str]:
    """What in a valid scenario is likely not what the user meant (one line each, field first).

    * a force sensor whose bias and noise (|bias| + 3σ) reach the no-contact threshold of a
      part that reads the force (``controller.contact_force`` of the force loops,
      ``controller.generator.contact_force`` with unknown stiffness): a lost contact is not
      seen, and the loop winds up into a gap (docs/controllers.md);
    * force sensor settings in a run where nothing reads the force sensor (known stiffness
      and a controller without a force loop: they change nothing);
    * a force sensor delay as long as the run, approach included (no reading ever arrives);
    * a force dropout that runs past the end of the run;
    * a gap (or an extent) that the planned path never crosses (a unit slip, cm for m);
    * a payload (``robot.payload``, ``plant.payload_changes``) above the arm's rated payload
      (:attr:`Robot.rated_payload`, the maker's datasheet): the run goes on (an overload
      study); its drives may reach their rated torque.
    """
    scn = setup.scenario
    out: list[str] = []
    rated = getattr(setup.robot, "rated_payload", None)
    if rated is not None:
        loads = [("robot.payload", scn.robot.payload)]
        loads += [(f"plant.payload_changes.{k}.payload", c.payload)
                  for k, c in enumerate(scn.plant.payload_changes)]  # fmt: skip
        for field, mass in loads:
            if mass > rated:
                out.append(f"{field}: {mass:g} kg is above the {setup.robot.name}'s rated "
                           f"payload of {rated:g} kg (the maker's datasheet): the arm is not "
                           "made to carry it (its drives may reach their rated "
                           "torque)")  # fmt: skip
    fs = scn.sensors.force
    floor = abs(fs.bias) + 3.0 * fs.noise_std
    from adcc.plausibility import reads_force_sensor

    readers = []
    if reads_force_sensor(setup.controller):
        readers.append(("controller.contact_force", scn.controller.contact_force))
    if scn.controller.stiffness == "unknown":
        gen = scn.controller.generator or GeneratorSpec()
        readers.append(("controller.generator.contact_force", gen.contact_force))
    for field, threshold in readers:
        if floor >= threshold:
            out.append(f"sensors.force: |bias| + 3·noise_std = {floor:.3g} N reaches {field} = "
                       f"{threshold:.3g} N: a lost contact would not be seen (raise {field} "
                       "above the sensor's bias and noise)")  # fmt: skip
    force_set = sorted(fs.model_dump(exclude_defaults=True))
    if force_set and not readers and not scn.faults.force_dropout:
        out.append(f"sensors.force: {', '.join(force_set)} set, but nothing in this run reads "
                   f"the force sensor (controller {scn.controller.type} with known stiffness "
                   "plans the force through k_f): they change nothing")  # fmt: skip
    rate = float(scn.simulation.control_rate)
    if fs.delay_steps / rate >= setup.duration:  # the run: the approach and the task
        out.append(f"sensors.force.delay_steps: {fs.delay_steps} samples = "
                   f"{fs.delay_steps / rate:.4g} s, as long as the run's "
                   f"{setup.duration:.4g} s: no reading ever arrives (a delay in "
                   "ms?)")  # fmt: skip
    for k, d in enumerate(scn.faults.force_dropout):
        if d.start + d.duration > scn.task.duration + 1e-12:
            out.append(f"faults.force_dropout.{k}: ends at {d.start + d.duration:.4g} s, after "
                       f"the task's {scn.task.duration:.4g} s (a duration in ms?)")  # fmt: skip
    regions = getattr(setup.contact, "regions", None)
    if regions is not None and (regions.gaps or regions.extent is not None):
        from adcc.metrics import chart_points, transition_info
        from adcc.surfaces.stiffness import _region_mask

        info = transition_info(setup)
        t = np.linspace(0.0, scn.task.duration, 501)
        full = chart_points(setup.path.compute_array(t), info["coordinate_index"],
                            info["chart_period"])  # fmt: skip
        for k, g in enumerate(regions.gaps):
            if not _region_mask(g, full, closed=False).any():
                out.append(f"surface.gaps.{k}: the planned path never crosses this gap "
                           "(surface coordinates are in m)")  # fmt: skip
        if regions.extent is not None and not _region_mask(regions.extent, full, True).any():
            out.append("surface.extent: the planned path is never on the surface (surface "
                       "coordinates are in m)")  # fmt: skip
    return out

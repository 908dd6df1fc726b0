"""The scenario's schema: its sections, assembled from the parts' own specs.

Each part declares its section beside its law (:mod:`adcc.spec`); the scenario is assembled
from them here, with the parts of one kind as a discriminated union on their registry name
(:mod:`adcc.registry`): ``controller`` on ``type``, ``surface`` on ``shape``, ``task.force`` and
``task.path`` on ``profile``. The assembled model is rebuilt when a registry gains a member
(another package's part, a test's, a class named by its import path), so
:func:`scenario_model` always has every registered part.

:func:`parse_scenario` validates a mapping (parsed YAML) without building anything that needs
the arm's model: every field's type and range, every part's own checks (its constructor's:
cheap), the lists with one entry per joint against the arm's joint count, and the checks
across sections (:mod:`adcc.scenario.checks`). What only the build can tell (a target out of
reach, the coupling check, a drive that cannot identify its inertia) is a
:class:`~adcc.exceptions.FieldPlanningError` or :class:`~adcc.exceptions.FieldModelError` of
:func:`adcc.scenario.build.build_setup`, naming its field too.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any, Literal, cast

from pydantic import Field, create_model, model_validator

from adcc.controllers import CONTROLLERS
from adcc.engines.base import ActuatorsSpec, PlantSpec
from adcc.exceptions import ConfigError
from adcc.planning.generator import GeneratorSpec
from adcc.planning.known_stiffness import DEFAULT_RATE as PLANNING_DEFAULT_RATE
from adcc.robots.spec import RobotSpec
from adcc.sensors.guard import FaultsSpec
from adcc.sensors.suite import SensorsSpec
from adcc.spec import Spec, expect
from adcc.surfaces.registry import SURFACES
from adcc.tasks.approach import ApproachSpec
from adcc.tasks.registry import FORCE_PROFILES, PATHS
from adcc.validation import validate

__all__ = [
    "DEFAULT_CONTROLLER",
    "PLANNING_RATES",
    "Scenario",
    "SimulationSpec",
    "merge_updates",
    "parse_scenario",
    "scenario_json_schema",
    "scenario_model",
]

#: ``controller.type`` when a scenario does not say.
DEFAULT_CONTROLLER = "adaptive_decentralized"

#: The default ``simulation.planning_rate`` [Hz] by mode. The plan's cubic Hermite spline
#: through (q_d, q̇_d) at 100 Hz is as exact as the IK itself at 1 kHz sampled control (q_d
#: within 3e-11 rad and q̇_d within 6e-9 rad/s of the IK at every control instant on the
#: shipped UR5 and planar scenarios; the Panda's 1e-8 rad and 3e-6 rad/s, as at 200 Hz, come
#: from its null-space rates' central differences; docs/derivation.md §9); continuous mode,
#: whose solver resolves the spline's knots, keeps 200 Hz (at 100 Hz its torque moves by up to
#: 0.04 N·m where the path ends).
PLANNING_RATES = {"sampled": PLANNING_DEFAULT_RATE, "continuous": 200.0}


class SimulationSpec(Spec):
    """``simulation``: mode, rates [Hz], steps [s], engine, integrator and solver options.

    ``planning_rate`` left out (or null) is the mode's :data:`PLANNING_RATES` entry.
    """

    #: ``sampled``: the controller runs once per control period (zero-order hold), the plant in
    #: physics_dt steps; ``continuous``: both in one ODE (the theorems' setting).
    mode: Literal["sampled", "continuous"] = "sampled"
    #: 1/T [Hz], the controller's rate; in continuous mode the rate of the record and the one the
    #: gains are designed for.
    control_rate: float = Field(1000.0, gt=0.0)
    #: The plant's integrator step [s] (sampled mode), a divisor of 1/control_rate; null: one step
    #: per control period.
    physics_dt: float | None = Field(None, gt=0.0)
    #: One of the engine's integrators (``pinocchio``, ``mujoco``: ``rk4``, ``rk3``, ``heun``,
    #: ``euler``: classical RK4, Kutta's third order, Heun's second order, semi-implicit Euler;
    #: ``mujoco`` also MuJoCo's own ``mujoco_euler``, ``mujoco_rk4``, ``mujoco_implicitfast``,
    #: the applied forces held over each step: docs/engines.md).
    integrator: str = "rk4"
    #: Kept for old scenario files: ``auto`` and ``compiled`` both run the one compiled loop.
    backend: Literal["auto", "compiled"] = "auto"
    #: A name of the engine registry (``pinocchio``, ``mujoco``: the same plant by MuJoCo).
    engine: str = "pinocchio"
    #: Rate [Hz] of the plan with known stiffness (IK samples joined by cubic Hermite splines,
    #: docs/derivation.md §9); null: 100 Hz sampled, 200 Hz continuous.
    planning_rate: float = Field(PLANNING_RATES["sampled"], gt=0.0)
    #: scipy's solve_ivp method in continuous mode.
    solver: Literal["Radau", "BDF", "LSODA"] = "Radau"
    #: Relative tolerance [-] of the continuous mode's solver (on q and q̇ tighter where the law's
    #: boundary layer is thinner: docs/derivation.md §12).
    rtol: float = Field(1e-7, gt=0.0)
    #: Absolute tolerance of the continuous mode's solver (in the units of each state entry; on q
    #: and q̇ tighter where the law's boundary layer is thinner).
    atol: float = Field(1e-9, gt=0.0)
    #: The most wall time [s] a continuous-mode solve may take; past it the run stops with
    #: status ``stalled``, the reason and its series up to the last finished chunk (exit code 3).
    #: No shipped scenario takes more than a few seconds; null: no limit.
    max_wall_time: float | None = Field(600.0, gt=0.0)

    @model_validator(mode="before")
    @classmethod
    def _mode_planning_rate(cls, data):
        """The mode's default planning rate where none is given."""
        if isinstance(data, dict) and data.get("planning_rate") is None:
            mode = data.get("mode", "sampled")
            if isinstance(mode, str) and mode in PLANNING_RATES:  # (else: the schema says)
                data = {**data, "planning_rate": PLANNING_RATES[mode]}
        return data

    @model_validator(mode="after")
    def _engine_and_integrator(self):
        """The engine is registered and has the integrator."""
        from adcc.engines.registry import ENGINES

        cls = ENGINES.resolve(self.engine)
        if self.integrator not in cls.integrators:
            raise ConfigError("simulation.integrator", self.integrator,
                              f"one of {list(cls.integrators)} for simulation.engine "
                              f"{self.engine}")  # fmt: skip
        return self


class TaskBase(Spec):
    """``task``: duration [s], wanted force [N], wanted path in surface coordinates [m], and
    an optional approach from free space (its time comes before ``duration``)."""

    #: Length of the task [s], after the approach if there is one; the force profile's and the
    #: path's times start with it.
    duration: float = Field(gt=0.0)
    #: A descent from free space before the task; null: none, the tool starts at the path's first
    #: point, on the surface.
    approach: ApproachSpec | None = None

    @model_validator(mode="after")
    def _path_builds(self):
        """The path's own checks, for a task of this duration."""
        self.path.build(self.duration)  # type: ignore[attr-defined]
        return self


class ScenarioBase(Spec):
    """A whole scenario file (:func:`scenario_model` adds the parts' unions)."""

    #: A name, not a path: the default output folder is ``runs/<name>/``.
    name: str = Field(min_length=1, max_length=100, pattern=r"^\w[\w.+=@-]*$",
                      json_schema_extra=expect("a name: letters, digits and . _ - + = @, at "
                                               "most 100 characters (not a path)"))  # fmt: skip
    #: Seed of the run's np.random.Generator (the sensors' noise): the same seed gives the same run.
    seed: int = Field(0, ge=0)
    #: The arm: a registered model or a URDF with a tool frame.
    robot: RobotSpec
    #: What the controller measures: the tool force and the joint encoders (default: ideal).
    sensors: SensorsSpec = SensorsSpec()
    #: Sensor faults injected into the run, and the input guard that handles them (default: no
    #: faults).
    faults: FaultsSpec = FaultsSpec()
    #: What acts on the arm besides the controller: disturbance, friction, payload changes, link
    #: mass error (default: none).
    plant: PlantSpec = PlantSpec()
    #: The drives' torque and torque-rate limits.
    actuators: ActuatorsSpec = ActuatorsSpec()
    #: Mode, rates, steps, engine, integrator and solver.
    simulation: SimulationSpec = SimulationSpec()
    if TYPE_CHECKING:  # the sections scenario_model() composes from the registries
        surface: Any
        task: Any
        controller: Any

    @model_validator(mode="before")
    @classmethod
    def _controller_type(cls, data):
        """``controller`` without a ``type`` is the default controller's."""
        if isinstance(data, dict):
            ctrl = data.get("controller")
            if isinstance(ctrl, dict) and "type" not in ctrl:
                data = {**data, "controller": {"type": DEFAULT_CONTROLLER, **ctrl}}
        return data

    @model_validator(mode="after")
    def _across_sections(self):
        """The checks that read more than one section (:mod:`adcc.scenario.checks`)."""
        from adcc.scenario.checks import check_scenario

        check_scenario(self)
        return self


#: Type of a validated scenario (an instance of :func:`scenario_model`).
Scenario = ScenarioBase


def _registry_versions() -> tuple[int, ...]:
    return tuple(r.version for r in (CONTROLLERS, SURFACES, FORCE_PROFILES, PATHS))


_FORCE_TEXT = (
    "The wanted normal force f_nd(t) [N]: a profile of task.force.profile "
    "(constant, ramp, steps, sine, ...)."
)
_PATH_TEXT = (
    "The wanted path x_cd(t) along the surface, in its coordinates [m]: a profile of "
    "task.path.profile (line, circle, sine, hold, ...)."
)
_GENERATOR_TEXT = (
    "The motion modification generator (3.33) of controller.stiffness: unknown "
    "(null: its defaults); its stiffness_guess is also the k_f every default "
    "design uses then."
)
_SURFACE_TEXT = (
    "The compliant surface: surface.shape (plane, sphere, cylinder, ...), its "
    "geometry [m] and stiffness k_f [N/m] of (2.4)."
)
_TASK_TEXT = "What the tool should do: duration [s], force profile, path, optional approach."
_CONTROLLER_TEXT = (
    "The controller: controller.type and its own settings and gains (default: "
    "the paper's servo, adaptive_decentralized)."
)


@functools.lru_cache(maxsize=4)
def _assemble(versions: tuple[int, ...]):
    """The scenario model for the registries at these versions."""
    del versions  # the cache key
    task = create_model(
        "TaskSpec", __base__=TaskBase, __module__=__name__,
        force=(FORCE_PROFILES.union(), Field(..., description=_FORCE_TEXT)),
        path=(PATHS.union(), Field(..., description=_PATH_TEXT)),
    )  # fmt: skip
    task.__doc__ = TaskBase.__doc__
    members = []
    for name in CONTROLLERS.names():
        spec = CONTROLLERS.spec(name)
        member = create_model(spec.__name__, __base__=spec, __module__=spec.__module__,
                              generator=(GeneratorSpec | None,
                                         Field(None, description=_GENERATOR_TEXT)))  # fmt: skip
        member.tag_field = "type"  # type: ignore[attr-defined]  # (a Spec subclass made here)
        member.__doc__ = spec.__doc__
        members.append(member)
    from typing import Annotated, Union

    union: Any = members[0] if len(members) == 1 else \
        Annotated[Union[tuple(members)], Field(discriminator="type")]  # noqa: UP007  # fmt: skip
    default = next(m for m in members
                   if m.model_fields["type"].default == DEFAULT_CONTROLLER)  # fmt: skip
    model = create_model(
        "Scenario", __base__=ScenarioBase, __module__=__name__,
        surface=(SURFACES.union(), Field(..., description=_SURFACE_TEXT)),
        task=(task, Field(..., description=_TASK_TEXT)),
        controller=(union, Field(default_factory=default, description=_CONTROLLER_TEXT)),
    )  # fmt: skip
    model.__doc__ = ScenarioBase.__doc__
    return model


def scenario_model() -> type[Scenario]:
    """The scenario's pydantic model with every registered part (rebuilt when a registry
    changes)."""
    return _assemble(_registry_versions())


def _import_paths(data) -> None:
    """Register the parts a scenario names by import path (``module:Class``) or that an
    installed package declares as an entry point, before its union is assembled."""
    for registry, path in ((CONTROLLERS, ("controller", "type")), (SURFACES, ("surface", "shape")),
                           (FORCE_PROFILES, ("task", "force", "profile")),
                           (PATHS, ("task", "path", "profile"))):  # fmt: skip
        node: Any = data
        for key in path:
            node = node.get(key) if isinstance(node, dict) else None
        if isinstance(node, str) and ":" in node:
            registry.resolve(node)
        elif isinstance(node, str) and node not in registry:
            registry.load_entry_points()  # a plugin's name (an unknown one: the union says)


def parse_scenario(data: Any) -> Scenario:
    """Validate a mapping (parsed YAML) into a scenario (an instance of
    :func:`scenario_model`), without building it (module docstring).

    Raises:
        ConfigError: naming the first bad field, echoing what was written there and saying
            what is valid.
    """
    if not isinstance(data, dict):
        raise ConfigError("scenario", type(data).__name__, "a mapping of fields")
    _import_paths(data)
    joints = None
    robot = data.get("robot")
    if isinstance(robot, dict):
        try:
            joints = RobotSpec.model_validate(robot).joint_count()
        except Exception:  # the whole scenario's validation names what is wrong
            joints = None
    return validate(scenario_model(), data, context={"joints": joints})


def validate_section(name: str, data: Any, joints: int | None = None) -> Any:
    """One top-level section (``surface``, ``controller``, ...) validated alone."""
    field = scenario_model().model_fields[name]
    from pydantic import TypeAdapter

    adapter: TypeAdapter[Any] = TypeAdapter(cast(Any, field.annotation))
    from adcc.validation import format_error

    try:
        return adapter.validate_python(data, context={"joints": joints})
    except Exception as err:
        from pydantic import ValidationError

        if isinstance(err, ValidationError):
            holder = create_model("Section", **{name: (field.annotation, ...)})  # type: ignore[call-overload]
            raise format_error(err, holder, {name: data}) from None
        raise


def merge_updates(data: dict, updates: dict) -> dict:
    """Nested update of a scenario mapping, in place (returns it).

    Mappings are merged key by key, except a mapping that names a part (a ``profile``: a force
    profile or a path; a ``type``: a controller; a ``shape``: a surface) with another name,
    which replaces the old one whole; other values replace. Used for sweeps and studies.
    """
    for key, value in updates.items():
        old = data.get(key)
        if isinstance(value, dict) and isinstance(old, dict) and not _renames(old, value):
            merge_updates(old, value)
        else:
            data[key] = value
    return data


def _renames(old: dict, new: dict) -> bool:
    """Whether ``new`` names another part than ``old`` (or a profile at all, as before)."""
    if "profile" in new:
        return True
    return any(tag in new and new[tag] != old.get(tag, new[tag]) for tag in ("shape",))


def scenario_json_schema() -> dict:
    """The JSON Schema of a scenario file, with every registered part and each field's
    description (``adcc validate --schema``; :mod:`adcc.scenario.fields`)."""
    from adcc.scenario.fields import scenario_json_schema as schema

    return schema()


#: Gains of ``controller.gains`` every controller takes (they feed every default design).
DESIGN_GAINS = ("rough_inertia", "rated_torque")


def with_controller(scn: Scenario, kind: str) -> tuple[dict, str]:
    """A scenario's mapping run with ``controller.type: kind``, and a note of what changed.

    The controller's section keeps what the other type's spec has: its settings, and of the
    gains the design keys (:data:`DESIGN_GAINS`) only, except between controllers that share
    the paper's per-joint gains (tag ``paper_gains``: ``adaptive_decentralized``, ``pid``,
    ``dob_decentralized``, ``adaptive_position``), which keep every gain both have. What is
    dropped and was set (not at its default) is said in the note.

    Args:
        scn: The scenario (validated).
        kind: The controller type to run it with.
    """
    from adcc.parts import PAPER_GAINS

    data = scn.model_dump(by_alias=True)
    ctrl = data["controller"]
    if kind == scn.controller.type:
        return data, ""
    own, other = CONTROLLERS.resolve(scn.controller.type), CONTROLLERS.resolve(kind)
    spec = CONTROLLERS.spec(kind)
    gains_spec: Any = spec.model_fields["gains"].annotation
    family = PAPER_GAINS in own.tags and PAPER_GAINS in other.tags
    keep = set(gains_spec.model_fields) if family else set(DESIGN_GAINS)
    gains = ctrl.get("gains") or {}
    set_gains = {k: v for k, v in gains.items() if v is not None}
    dropped = [k for k in set_gains if k not in keep]
    note = []
    if dropped:
        note.append(f"controller.gains {', '.join(dropped)} of {scn.controller.type} not used")
    new = {"type": kind, "gains": {k: v for k, v in set_gains.items() if k in keep}}
    # (the dump's keys are the fields' aliases where they have one: ``exported``'s ``from``)
    fields = {f.alias or k: f for k, f in type(scn.controller).model_fields.items()}
    keys = {f.alias or k for k, f in spec.model_fields.items()}
    for key, value in ctrl.items():
        if key in ("type", "gains"):
            continue
        if key in keys or key == "generator":
            new[key] = value
        elif value != fields[key].default:
            note.append(f"controller.{key}: {value!r} dropped ({kind} has no such setting)")
    data["controller"] = new
    return data, "; ".join(note)

"""Building a run from a validated scenario: :func:`build_setup` composes the parts' builds.

In order: the plant's arm and the arm as the user knows it (no payload), the contact, the task
(with the approach from free space), the sensors, the reference source (planned before the
run with known stiffness: an unreachable target is reported before anything is simulated; the
online planner with unknown stiffness), the engine, the controller from the per-joint design
(:mod:`adcc.scenario.control`), and the coupling check of the planned postures. Each step is a
function of its own; a planning or model error names the field behind it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcc._jit import compile_elsewhere
from adcc.contact import ContactModel
from adcc.controllers import CONTROLLERS, Controller
from adcc.engines.base import Engine
from adcc.engines.registry import ENGINES
from adcc.exceptions import AdccError, ConfigError, FieldPlanningError, PlanningError
from adcc.parts import BUMPLESS, JOINT_GAINS
from adcc.planning import (
    KnownStiffnessPlanner,
    MotionModificationGenerator,
    UnknownStiffnessPlanner,
    default_gain,
)
from adcc.planning.base import ReferenceSource
from adcc.planning.generator import GeneratorSpec
from adcc.planning.offline import PlannedReference
from adcc.planning.targets import ToolTarget
from adcc.procedures.coupling import CouplingCheck, check_coupling
from adcc.robots import Robot
from adcc.scenario.checks import run_duration
from adcc.scenario.control import build_controller
from adcc.scenario.plant import build_contact, build_engine, build_plant, build_robot
from adcc.scenario.schema import Scenario
from adcc.scenario.sensing import build_sensors
from adcc.sensors import ForceSensor
from adcc.sensors.suite import SensorSuite
from adcc.surfaces import Surface
from adcc.surfaces.stiffness import SurfaceRegions
from adcc.tasks import ForceProfile, make_force_profile
from adcc.tasks import Path as TaskPath
from adcc.tasks.approach import Approach, DelayedForce, DelayedPath

__all__ = ["RunSetup", "build_setup", "validate_file"]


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
        coupling: The coupling check of the planned postures (:mod:`adcc.procedures.coupling`),
            or None (``controller.coupling_check: off``, or a controller without joint gains).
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

    @property
    def parts(self) -> tuple:
        """The run's parts that report on it (:mod:`adcc.parts`), in the order they report."""
        return (self.controller, self.reference, self.sensors, self.engine)


@contextmanager
def _planning_fields(scn, approach: Approach | None) -> Iterator[None]:
    """Name the field behind a planning error from the time it carries: ``task.approach.height``
    when the descent fails, ``task.path`` when a point of the task does, the robot when the
    task needs more joints than the arm has (no time)."""
    try:
        yield
    except FieldPlanningError:
        raise
    except PlanningError as err:
        text = str(err)
        if err.time is None:
            field = "robot.urdf" if scn.robot.urdf else "robot.model"
            value = scn.robot.urdf or scn.robot.model
            raise FieldPlanningError(field, value, "an arm that can follow the task",
                                     hint=text) from None  # fmt: skip
        if approach is not None and err.time < approach.duration:
            raise FieldPlanningError("task.approach.height", scn.task.approach.height,
                                     "a start height the arm can reach above the path's first "
                                     "point", hint=text) from None  # fmt: skip
        raise FieldPlanningError("task.path", scn.task.path.model_dump(),
                                 "a path on the surface that the arm can reach and follow",
                                 hint=text) from None  # fmt: skip


#: The force profile a pure position servo is planned with (the tool on the surface).
_NO_FORCE = make_force_profile("constant", value=0.0)


def build_task(scn: Scenario) -> tuple[ForceProfile, TaskPath, Approach | None]:
    """(f_nd(t), x_cd(t), the approach or None) of ``task``: with an approach, the task's
    profiles start after the descent."""
    force = scn.task.force.build()
    path = scn.task.path.build(scn.task.duration)
    if scn.task.approach is None:
        return force, path, None
    approach = Approach(scn.task.approach.height, scn.task.approach.speed)
    return DelayedForce(force, approach.duration), DelayedPath(path, approach.duration), approach


def build_reference(
    scn: Scenario,
    nominal: Robot,
    contact: ContactModel,
    force: ForceProfile,
    path: TaskPath,
    approach: Approach | None,
    q_init: np.ndarray | None,
) -> tuple[PlannedReference | UnknownStiffnessPlanner, ToolTarget, tuple]:
    """(the reference source, its tool target, (times, postures) it plans) of the scenario.

    Known stiffness: planned before the run by IK with the kinematics of the arm as the user
    knows it (no payload; a pure position servo's plan keeps the tool on the surface); unknown
    stiffness: the generator and the online planner (its later postures are unknown).
    """
    ctrl, sim = scn.controller, scn.simulation
    if ctrl.stiffness == "known":
        plans_contact = CONTROLLERS.resolve(ctrl.type).plans_contact(ctrl)
        with _planning_fields(scn, approach):
            planner = KnownStiffnessPlanner(nominal, contact, force if plans_contact else _NO_FORCE,
                                            path, q_start=q_init, rate=sim.planning_rate,
                                            approach=approach,
                                            posture=scn.robot.posture)  # fmt: skip
            trajectory = planner.compute_reference(run_duration(scn))
        reference = PlannedReference(trajectory, force, path, planner.target)
        return reference, planner.target, (trajectory.t, trajectory.q_d)
    gen_spec = (ctrl.generator or GeneratorSpec()).model_dump()
    if gen_spec["gain"] is None:
        gen_spec["gain"] = default_gain(gen_spec["variant"], 1.0 / sim.control_rate)
    generator = MotionModificationGenerator(**gen_spec)
    with _planning_fields(scn, approach):
        online = UnknownStiffnessPlanner(nominal, contact.surface, force, path, generator,
                                         q_start=q_init, posture=scn.robot.posture,
                                         approach=approach)  # fmt: skip
    q0 = online.q_initial.copy() if q_init is None else q_init
    return online, online.target, (np.zeros(1), q0[None, :])


#: Instants per second at which :func:`check_contact_happens` looks at the path.
CONTACT_CHECK_RATE = 1000.0


def check_contact_happens(
    scn: Scenario,
    contact: ContactModel,
    force: ForceProfile,
    path: TaskPath,
    target: ToolTarget,
    duration: float,
) -> None:
    """Refuse a task whose wanted contact never happens: wherever a force is wanted, the path
    runs where the surface has a gap or beyond its extent (a run would report ``ok`` with no
    force at all: the loss counts as planned). Names ``surface.extent`` when the extent alone
    misses the path, else ``surface.gaps``."""
    regions = contact.regions
    if regions is None:
        return
    t = np.linspace(0.0, duration, max(2, int(duration * CONTACT_CHECK_RATE) + 1))
    wanted = force.compute_array(t) > 0.0
    if not wanted.any():
        return
    x = np.zeros((t.size, 2))
    x[:, np.asarray(target.coordinate_index, dtype=int)] = path.compute_array(t).reshape(t.size, -1)
    present = regions.present_array(x)
    if (present & wanted).any():
        return
    surface = scn.surface
    if surface.extent is not None:
        inside = SurfaceRegions(regions.stiffness, (), surface.region_values("extent"))
        if not (inside.present_array(x) & wanted).any():
            raise ConfigError("surface.extent", surface.region_values("extent"),
                              "a region the path enters while a force is wanted",
                              hint="the tool would never touch the surface")  # fmt: skip
    raise ConfigError("surface.gaps", surface.region_values("gaps"),
                      "gaps that leave some of the path on the surface while a force is wanted",
                      hint="the tool would never touch the surface")  # fmt: skip


def check_approach_speed(
    scn: Scenario, robot: Robot, planned: tuple, approach: Approach | None
) -> None:
    """Refuse an approach (``task.approach``) whose planned joint speeds exceed the arm's
    limits (``robot.velocity_limit``), naming ``task.approach.speed``. Only a plan made before
    the run (known stiffness) is checked; a task too fast after the approach runs and ends
    ``implausible`` (:mod:`adcc.plausibility`)."""
    times, postures = planned
    limit = getattr(robot, "velocity_limit", None)
    if approach is None or limit is None or len(times) < 2:
        return
    speed = np.abs(np.diff(postures, axis=0)) / np.diff(times)[:, None]
    over = (speed > np.asarray(limit, dtype=float)[None, :]) & (
        times[:-1, None] < approach.duration
    )
    if not over.any():
        return
    k, j = np.argwhere(over)[0]
    raise ConfigError("task.approach.speed", approach.speed,
                      f"a slower approach: joint {robot.joint_names[j]} would need "
                      f"{speed[k, j]:.3g} rad/s at t = {times[k]:.3g} s, beyond its limit "
                      f"{limit[j]:.3g} rad/s", hint="the arm could not follow it")  # fmt: skip


def check_postures(
    scn: Scenario, robot: Robot, controller: Controller, gains: dict, planned: tuple
) -> CouplingCheck | None:
    """The coupling check of the planned postures (``controller.coupling_check``), for a
    controller of joint gains; refused, when it fails, with the likely cause named."""
    ctrl = scn.controller
    if ctrl.coupling_check == "off" or JOINT_GAINS not in controller.tags:
        return None
    times, postures = planned
    coupling = check_coupling(robot, times, postures, gains, 1.0 / scn.simulation.control_rate,
                              stride=max(1, len(times) // 200))  # fmt: skip
    if coupling is None or coupling.holds or ctrl.coupling_check != "refuse":
        return coupling
    rated = getattr(robot, "rated_payload", None)
    if rated is not None and scn.robot.payload > rated:  # the likely cause: name it
        raise FieldPlanningError(
            "robot.payload", scn.robot.payload,
            f"a payload the per-joint gains can hold at these postures (the {robot.name} is "
            f"rated {rated:g} kg; docs/derivation.md §8)",
            hint=f"coupling check: {coupling.describe()}; a payload above the rating is the "
            "likely cause; the posture can be one too (robot.posture: coupling, or "
            "robot.initial_q); controller.coupling_check: warn runs it anyway (an overload "
            "study)",
        )  # fmt: skip
    raise FieldPlanningError(
        "controller.coupling_check", ctrl.coupling_check,
        "gains and postures that pass the coupling check (docs/derivation.md §8)",
        hint=f"coupling check: {coupling.describe()}; move the contact point, choose another "
        "posture (robot.posture: coupling, or robot.initial_q), or set "
        "controller.coupling_check: warn to run anyway",
    )  # fmt: skip


def build_setup(scn: Scenario) -> RunSetup:
    """Build robot, surface, task, reference source, controller, sensors and engine of a
    validated scenario (:func:`adcc.scenario.schema.parse_scenario`).

    Raises:
        AdccError: a model (ModelError) or target (PlanningError) that the build finds, naming
            the field behind it (``FieldModelError``, ``FieldPlanningError``); a ConfigError
            for a value only the built arm can refuse (a friction too stiff for its physics
            step).
    """
    engine_cls = ENGINES.resolve(scn.simulation.engine)
    rng = np.random.default_rng(scn.seed)
    robot = build_plant(scn)
    nominal = build_robot(scn.robot, payload=0.0)
    contact = build_contact(scn, robot)
    force, path, approach = build_task(scn)
    q_init = None if scn.robot.initial_q is None else np.asarray(scn.robot.initial_q, float)
    duration = run_duration(scn)
    reference, target, planned = build_reference(scn, nominal, contact, force, path, approach,
                                                 q_init)  # fmt: skip
    check_contact_happens(scn, contact, force, path, target, duration)
    check_approach_speed(scn, robot, planned, approach)
    q0 = reference.q_initial.copy() if q_init is None else q_init
    sensors = build_sensors(scn, robot.nq, duration, velocity_limit=robot.velocity_limit,
                            rng=rng)  # fmt: skip
    engine = build_engine(scn, robot, contact, q0)
    # the drives measure the torque they hold when their brakes release at q0 (in contact)
    controller, gains = build_controller(scn, robot, nominal, q0, engine.holding_torque(q0),
                                         engine=engine_cls)  # fmt: skip
    coupling = check_postures(scn, robot, controller, gains, planned)
    if BUMPLESS in controller.tags and getattr(scn.controller, "start", "bumpless") == "bumpless":
        # the drives already hold the arm at t0 (this matters with a rate limit)
        engine.initial_torque = controller.compute_initial_torque()
    return RunSetup(scn, robot, contact.surface, contact, force, path, reference, controller,
                    engine, sensors, q0, target.coordinate_index, gains, rng, duration,
                    coupling)  # fmt: skip


def compile_ahead(scn: Scenario) -> bool:
    """Before a run is built: on a cache without them, the laws the run will call compile in a
    child process (:func:`adcc._jit.compile_elsewhere`) while this one plans the reference.

    The engine's laws first (the builder's identification steps the engine), then, in sampled
    mode, the loop, the sensors' law and the controller's laws; the reference source's laws
    compile here, with the planning that calls the same helpers. Only where a run follows
    (``adcc run``, :func:`adcc.run.run_scenario`), not for a validation.
    """
    sim = scn.simulation
    kernels = list(ENGINES.resolve(sim.engine).compiled_laws(sim.mode))
    if sim.mode == "sampled":
        from adcc.sim.loop import LOOP_KERNEL

        ctrl = CONTROLLERS.resolve(scn.controller.type)
        laws = (ctrl.step_kernel, ctrl.output_kernel, ctrl.derivative_kernel)
        kernels += [LOOP_KERNEL, SensorSuite.step_kernel, *(k for k in laws if k is not None)]
    return compile_elsewhere(kernels)


def build_from(scn: Scenario, source: str | Path) -> RunSetup:
    """:func:`build_setup`, with an unexpected error as a ConfigError naming ``source`` (the
    file the scenario came from)."""
    try:
        return build_setup(scn)
    except AdccError:
        raise
    except (TypeError, ValueError) as err:  # pragma: no cover - last-resort guard
        raise ConfigError("scenario", str(source), f"valid values ({err})") from None


def validate_file(path: str | Path) -> RunSetup:
    """Load a scenario and build everything a run needs, without simulating."""
    from adcc.scenario.load import load_scenario

    return build_from(load_scenario(path), path)

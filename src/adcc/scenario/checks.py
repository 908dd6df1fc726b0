"""The checks of a scenario that read more than one section, made before anything is built.

Each check raises a :class:`~adcc.exceptions.ConfigError` naming the field to change (the one
that makes the run impossible, not the one that happened to notice): the sizes a run may
allocate, the physics step against the control rate, the path against the arm and the
surface, the controller against the stiffness knowledge, what continuous mode cannot take,
the sensors and faults against the run's length.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc.controllers import CONTROLLERS
from adcc.exceptions import ConfigError

if TYPE_CHECKING:
    from adcc.scenario.schema import Scenario

__all__ = ["MAX_SAMPLES", "MAX_SUBSTEPS", "check_scenario", "run_duration"]

#: The most samples a run may allocate: control periods of the run (its time series) and
#: postures planned before it (``simulation.planning_rate``); about 2 kB each at most.
MAX_SAMPLES = 1_000_000
#: The most physics steps per control period (``simulation.physics_dt``).
MAX_SUBSTEPS = 10_000


def run_duration(scn: Scenario) -> float:
    """Simulated time [s]: the approach (``height / speed``), then ``task.duration``."""
    task = scn.task
    return (task.approach.height / task.approach.speed if task.approach else 0.0) + task.duration


def check_scenario(scn: Scenario) -> None:
    """Every check of this module, in the order a user would fix them."""
    check_sizes(scn)
    check_robot(scn)
    check_task(scn)
    check_controller(scn)
    check_plant(scn)
    check_sensors(scn)


def check_sizes(scn: Scenario) -> None:
    """Refuse a run that would allocate more than :data:`MAX_SAMPLES` samples or take more
    than :data:`MAX_SUBSTEPS` physics steps per control period, naming the field to change."""
    sim, task = scn.simulation, scn.task
    approach = task.approach.height / task.approach.speed if task.approach else 0.0
    total = approach + task.duration
    rate = sim.control_rate
    why = f"a run records at most {MAX_SAMPLES} samples, one per control period"
    if total * rate > MAX_SAMPLES:
        if rate / 1000.0 > total / 10.0:  # the rate is the odd one out
            raise ConfigError("simulation.control_rate", rate,
                              f"at most {MAX_SAMPLES / total:.4g} Hz for a run of {total:.4g} s",
                              hint=why)  # fmt: skip
        if approach > task.duration:
            slowest = task.approach.height * rate / MAX_SAMPLES
            raise ConfigError("task.approach.speed", task.approach.speed,
                              f"at least {slowest:.4g} m/s at simulation.control_rate = "
                              f"{rate:g} Hz (the approach lasts {approach:.4g} s)",
                              hint=why)  # fmt: skip
        raise ConfigError("task.duration", task.duration,
                          f"at most {MAX_SAMPLES / rate - approach:.4g} s at "
                          f"simulation.control_rate = {rate:g} Hz", hint=why)  # fmt: skip
    plan_rate = sim.planning_rate
    if scn.controller.stiffness == "known" and total * plan_rate > MAX_SAMPLES:
        from adcc.scenario.schema import PLANNING_RATES

        why = f"the plan holds at most {MAX_SAMPLES} postures"
        if plan_rate / PLANNING_RATES[sim.mode] > total / 10.0:
            raise ConfigError("simulation.planning_rate", plan_rate,
                              f"at most {MAX_SAMPLES / total:.4g} Hz for a run of {total:.4g} s",
                              hint=why)  # fmt: skip
        raise ConfigError("task.duration", task.duration,
                          f"at most {MAX_SAMPLES / plan_rate - approach:.4g} s at "
                          f"simulation.planning_rate = {plan_rate:g} Hz", hint=why)  # fmt: skip
    dt = sim.physics_dt
    if sim.mode == "sampled" and dt is not None and 1.0 / (rate * dt) > MAX_SUBSTEPS * 1.000001:
        raise ConfigError("simulation.physics_dt", dt,
                          f"at least {1.0 / (rate * MAX_SUBSTEPS):.4g} s at "
                          f"simulation.control_rate = {rate:g} Hz",
                          hint=f"at most {MAX_SUBSTEPS} physics steps per "
                          "control period")  # fmt: skip
    if task.duration * rate < 2:
        raise ConfigError("task.duration", task.duration,
                          f"at least 2 control periods ({2 / rate:g} s)")  # fmt: skip
    if sim.mode == "sampled":
        from adcc.sim.integrators import compute_n_steps

        compute_n_steps(1.0 / rate, sim.physics_dt or 1.0 / rate)


def check_robot(scn: Scenario) -> None:
    """One arm: a registered model or a URDF with a tool frame, and a start posture of its
    joints."""
    spec = scn.robot
    from adcc.robots.registry import robot_names

    if (spec.model is None) == (spec.urdf is None):
        raise ConfigError("robot", spec.model_dump(exclude_unset=True),
                          "exactly one of robot.model or robot.urdf")  # fmt: skip
    if spec.model is not None:
        if spec.model not in robot_names():
            raise ConfigError("robot.model", spec.model, f"one of {robot_names()}")
        if spec.tool_frame is not None:
            raise ConfigError("robot.tool_frame", spec.tool_frame, "only with robot.urdf")
        if spec.planar:
            raise ConfigError("robot.planar", True, "only with robot.urdf",
                              hint="the registry's arms say themselves whether they are "
                              "planar")  # fmt: skip
    elif not spec.tool_frame:
        raise ConfigError("robot.tool_frame", None, "a frame name of the URDF")
    else:  # the URDF itself (parsed once, cached): its errors name robot.urdf or tool_frame
        from adcc.scenario.plant import build_robot

        build_robot(spec, payload=0.0)
    n = spec.joint_count()
    if spec.initial_q is not None and n is not None and len(spec.initial_q) != n:
        raise ConfigError("robot.initial_q", spec.initial_q, f"a list of {n} angles")


def _planar(scn) -> bool:
    from adcc.robots.registry import PLANAR

    return scn.robot.planar if scn.robot.model is None else scn.robot.model in PLANAR


def check_task(scn: Scenario) -> None:
    """The path has as many coordinates as the arm moves in, and keeps off a chart's
    singular set (a sphere's poles)."""
    path = scn.task.path.build(scn.task.duration)
    want = 1 if _planar(scn) else 2
    if path.dim != want:
        raise ConfigError("task.path", scn.task.path.model_dump(),
                          f"{want} surface coordinate(s) per point for robot "
                          f"{scn.robot.model or scn.robot.urdf!r}")  # fmt: skip
    if path.dim == 2:
        surface = scn.surface.build()
        surface.check_path(path.compute_array(np.linspace(0.0, scn.task.duration, 401)))


def check_controller(scn: Scenario) -> None:
    """The controller's type against the stiffness knowledge and the simulation mode."""
    ctrl = scn.controller
    cls = CONTROLLERS.resolve(ctrl.type)
    if ctrl.stiffness == "known" and ctrl.generator is not None:
        raise ConfigError("controller.generator", ctrl.generator.model_dump(exclude_unset=True),
                          "no generator with controller.stiffness: known")  # fmt: skip
    if ctrl.stiffness == "unknown" and not cls.plans_contact(ctrl):
        raise ConfigError("controller.type", ctrl.type,
                          "a controller with a force loop or contact planning with "
                          "controller.stiffness: unknown",
                          hint="a pure position servo has no way to reach the force")  # fmt: skip
    if scn.simulation.mode == "continuous" and cls.step_kernel is not None \
            and cls.derivative_kernel is None:  # fmt: skip
        raise ConfigError("simulation.mode", "continuous", f"sampled for {ctrl.type}",
                          hint="its state is advanced only by its sampled step (a sampled "
                          "law)")  # fmt: skip


def check_plant(scn: Scenario) -> None:
    """What continuous mode cannot take, and the payload changes inside the run."""
    sim = scn.simulation
    rate_limit = scn.actuators.torque_rate_limit
    if rate_limit is not None and sim.mode == "continuous":
        raise ConfigError("actuators.torque_rate_limit", rate_limit, "null in continuous mode",
                          hint="a rate limit acts per control period (sampled mode)")  # fmt: skip
    duration = run_duration(scn)
    for k, c in enumerate(scn.plant.payload_changes):
        if not 0.0 < c.time < duration:
            raise ConfigError(f"plant.payload_changes.{k}.time", c.time,
                              f"a time inside the run, 0 < t < {duration:g} s",
                              hint="the payload at t = 0 is robot.payload")  # fmt: skip
    scale = scn.plant.link_mass_scale
    n = scn.robot.joint_count()
    if isinstance(scale, list) and n is not None and len(scale) != n:
        raise ConfigError("plant.link_mass_scale", scale,
                          f"one number or a list of {n} numbers > 0 (one per link)")  # fmt: skip


def check_sensors(scn: Scenario) -> None:
    """The sensors and faults as the sensor suite takes them (its constructors' checks), and
    only ideal ones in continuous mode."""
    from adcc.scenario.sensing import build_sensors

    n = scn.robot.joint_count()
    if n is None:
        return  # the build loads the arm and says what is wrong with it
    build_sensors(scn, n, run_duration(scn), velocity_limit=None)

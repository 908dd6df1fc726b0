"""Building the plant of a run: the arm (``robot``, ``plant.link_mass_scale``,
``plant.friction``), the contact (``surface``), the drives' limits (``actuators``) and the
engine (``simulation.engine``) with the disturbance and the payload changes."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from adcc.contact import ContactModel
from adcc.engines.base import Engine
from adcc.engines.registry import ENGINES
from adcc.exceptions import ConfigError, FieldModelError, ModelError
from adcc.robots import Robot, load_robot, load_urdf, robot_names, scale_masses
from adcc.robots.registry import _parse_urdf, joint_axes
from adcc.scenario.checks import MAX_SUBSTEPS
from adcc.sim.disturbance import InputDisturbance, JointFriction
from adcc.surfaces import PatchStiffness
from adcc.surfaces.native import NativeContact, NativeContactSpec
from adcc.surfaces.stiffness import SurfaceRegions

if TYPE_CHECKING:
    from adcc.robots.spec import RobotSpec
    from adcc.scenario.schema import Scenario

__all__ = ["build_contact", "build_engine", "build_plant", "build_robot", "build_torque_limit"]


def build_plant(scn: Scenario, payload: float | None = None) -> Robot:
    """The real arm: ``robot`` with ``plant.link_mass_scale`` and ``plant.friction``.

    Args:
        scn: The scenario.
        payload: Overrides ``robot.payload`` [kg] (a payload change).
    """
    robot = build_robot(scn.robot, payload=payload)
    scale = scn.plant.link_mass_scale
    if isinstance(scale, list) or scale != 1.0:  # (a list: its length is checked)
        robot = scale_masses(robot, scale)
    f = scn.plant.friction
    rated = np.asarray(robot.rated_torque, dtype=float)
    coulomb = np.asarray(f.coulomb, dtype=float)  # (a list of another length: JointFriction's)
    if coulomb.shape in ((), rated.shape) and (coulomb >= rated).any():  # a joint cannot move
        raise ConfigError("plant.friction.coulomb", f.coulomb,
                          f"less than each joint's rated torque {rated.round(3).tolist()} [N·m]",
                          hint="a joint whose friction reaches its drive's rating cannot "
                          "move")  # fmt: skip
    friction = JointFriction(robot.nq, f.viscous, f.coulomb, f.smoothing_velocity)
    robot.friction = friction if friction.active else None
    return robot


def _check_friction_steps(scn, engine, q0) -> None:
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


def _check_tool_friction_steps(scn, engine) -> None:
    """Refuse a friction at the tool so stiff (small ``surface.friction.smoothing_velocity``)
    that the engine would split a control period into more than :data:`MAX_SUBSTEPS` steps at
    twice the largest wanted force (its rule: (h/m) c_t ‖f‖ ≤ 1)."""
    rate = getattr(engine, "tool_friction_stiffness", lambda: 0.0)()
    if rate <= 0.0 or scn.simulation.mode != "sampled":
        return
    period = 1.0 / scn.simulation.control_rate
    t = np.linspace(0.0, scn.task.duration, 201)
    force = 2.0 * float(np.max(scn.task.force.build().compute_array(t)))
    if rate * force * period <= MAX_SUBSTEPS:
        return
    f = scn.surface.friction
    smallest = f.smoothing_velocity * rate * force * period / MAX_SUBSTEPS
    raise ConfigError("surface.friction.smoothing_velocity", f.smoothing_velocity,
                      f"at least about {smallest:.3g} m/s with this friction, force and arm",
                      hint=f"a smaller one needs more than {MAX_SUBSTEPS} physics steps per "
                      "control period (the smoothed Coulomb law is stiff near zero sliding "
                      "speed)")  # fmt: skip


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
        robot = load_urdf(cast(str, spec.urdf), spec.tool_frame, payload=m, planar=spec.planar)
    except ModelError as err:
        raise _urdf_error(spec, err) from None
    axes = joint_axes(robot.model)
    if not spec.planar and robot.nq < 6 and np.all(np.abs(np.abs(axes[:, 1]) - 1.0) < 1e-9):
        raise ConfigError("robot.planar", False,
                          "true for this URDF: all its joint axes are parallel to world y",
                          hint="a planar chain cannot be planned as a spatial arm")  # fmt: skip
    return robot


def _urdf_error(spec, err: ModelError) -> FieldModelError:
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


def build_stiffness(scn: Scenario, robot: Robot) -> PatchStiffness | SurfaceRegions:
    """k_f [N/m], a :class:`PatchStiffness` of the surface coordinates (``stiffness_patch``),
    either of them with holes (``surface.gaps``, ``surface.extent``: :class:`SurfaceRegions`)."""
    stiffness = _build_patch(scn, robot)
    surface = scn.surface
    if surface.gaps is None and surface.extent is None:
        return stiffness
    return SurfaceRegions(stiffness, surface.region_values("gaps"),
                          surface.region_values("extent"))  # fmt: skip


def _build_patch(scn, robot: Robot):
    stiffness = scn.surface.stiffness
    patch = scn.surface.stiffness_patch
    if patch is None:
        return stiffness
    center = list(patch.center)
    if robot.planar and len(center) == 1:
        center = [center[0], 0.0]
    return PatchStiffness(stiffness, center, radius=patch.radius, stiffness=patch.stiffness,
                          blend=patch.blend)  # fmt: skip


def build_contact(scn: Scenario, robot: Robot) -> ContactModel:
    """The surface of ``surface`` with its stiffness law (the plant's contact, (2.4)), or
    MuJoCo's own contact in its place (``surface.contact: native``)."""
    native = None
    if scn.surface.contact == "native":
        t = np.linspace(0.0, scn.task.duration, 201)
        largest = float(np.max(scn.task.force.build().compute_array(t)))
        spec = scn.surface.native or NativeContactSpec()
        native = NativeContact(spec.damping_ratio, spec.impedance, largest)
    return ContactModel(scn.surface.build(), build_stiffness(scn, robot), scn.surface.friction,
                        native)  # fmt: skip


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


def build_engine(scn: Scenario, robot: Robot, contact: ContactModel, q0: np.ndarray) -> Engine:
    """The engine of ``simulation.engine`` for the plant: the disturbance (2.2), the drives'
    limits and the payload changes; refused when its friction needs too many steps."""

    n = robot.nq
    d = scn.plant.disturbance
    disturbance = InputDisturbance(n, d.constant, d.position, d.velocity,
                                   d.sine.amplitude if d.sine else None,
                                   d.sine.period if d.sine else None)  # fmt: skip
    changes = [(c.time, build_plant(scn, payload=c.payload)) for c in scn.plant.payload_changes]
    sim = scn.simulation
    engine_cls: Callable[..., Engine] = ENGINES.resolve(sim.engine)  # its own constructor
    engine = engine_cls(
        robot, contact, disturbance, integrator=sim.integrator,
        torque_limit=build_torque_limit(scn, robot),
        torque_rate_limit=scn.actuators.torque_rate_limit, changes=changes,
    )  # fmt: skip
    _check_friction_steps(scn, engine, q0)
    engine.reset(q0)
    _check_tool_friction_steps(scn, engine)
    return engine

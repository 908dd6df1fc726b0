"""adcc ships ``py.typed``: every public function of ``src/adcc`` annotates its parameters and
its return (``mypy src/adcc`` checks them; this test keeps them there).

A function is public when its name has no leading underscore and it is defined at a module's
top level or in a public class (methods: ``self``/``cls`` need no annotation). Functions inside
functions are not API and are not checked.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "adcc"


def untyped_functions(source: str, module: str) -> list[str]:
    """``module:qualified.name`` of each public function of ``source`` that lacks a parameter
    or return annotation."""
    found: list[str] = []

    def visit(node: ast.AST, prefix: str, in_class: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef) and not child.name.startswith("_"):
                visit(child, f"{prefix}{child.name}.", True)
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                if child.name.startswith("_"):
                    continue
                args = child.args
                params = [*args.posonlyargs, *args.args]
                static = any(isinstance(d, ast.Name) and d.id == "staticmethod"
                             for d in child.decorator_list)  # fmt: skip
                if in_class and not static and params:
                    params = params[1:]  # self / cls
                params += [*args.kwonlyargs, *(a for a in (args.vararg, args.kwarg) if a)]
                if child.returns is None or any(a.annotation is None for a in params):
                    found.append(f"{module}:{prefix}{child.name}")

    visit(ast.parse(source), "", False)
    return found


def _all_untyped() -> set[str]:
    out: set[str] = set()
    for path in sorted(SRC.rglob("*.py")):
        module = ".".join(("adcc", *path.relative_to(SRC).with_suffix("").parts))
        out.update(untyped_functions(path.read_text(encoding="utf-8"), module))
    return out


def test_the_check_finds_untyped_public_functions():
    source = (
        "def f(x: int) -> int: ...\n"
        "def g(x) -> int: ...\n"
        "def h(x: int): ...\n"
        "def k(*args: int, **kw) -> None: ...\n"
        "def _private(x): ...\n"
        "class A:\n"
        "    def m(self, y: float) -> float: ...\n"
        "    def n(self, y): ...\n"
        "    @staticmethod\n"
        "    def s(y) -> None: ...\n"
        "    def _p(self, y): ...\n"
        "class _B:\n"
        "    def m(self, y): ...\n"
        "def outer() -> None:\n"
        "    def inner(z): ...\n"
    )
    assert untyped_functions(source, "m") == ["m:g", "m:h", "m:k", "m:A.n", "m:A.s"]


def test_public_functions_are_annotated():
    missing = _all_untyped()
    new = sorted(missing - NOT_YET_TYPED)
    assert not new, f"public functions without annotations: {new}"
    done = sorted(NOT_YET_TYPED - missing)
    assert not done, f"typed now: remove from NOT_YET_TYPED: {done}"


#: Public functions not annotated yet (this list only shrinks).
NOT_YET_TYPED: set[str] = {
    "adcc._jit:Kernel.dispatcher",
    "adcc._jit:address",
    "adcc._jit:float_bits",
    "adcc._jit:inline",
    "adcc._jit:jit",
    "adcc._jit:kernel",
    "adcc._jit:row",
    "adcc._jit:stack_empty",
    "adcc._jit:view",
    "adcc.compare:build_for",
    "adcc.compare:describe_scenario",
    "adcc.compare:measure_step_cost",
    "adcc.compare:run_comparison",
    "adcc.compare:sample_inputs",
    "adcc.compare:scenario_for",
    "adcc.contact:contact_force",
    "adcc.controllers.adaptive_decentralized:AdaptiveDecentralizedController.compute_metrics",
    "adcc.controllers.adaptive_decentralized:AdaptiveDecentralizedController.compute_notes",
    "adcc.controllers.adaptive_decentralized:AdaptiveDecentralizedController.compute_warnings",
    "adcc.controllers.adaptive_decentralized:adaptive_derivative",
    "adcc.controllers.adaptive_decentralized:adaptive_output",
    "adcc.controllers.adaptive_decentralized:adaptive_step",
    "adcc.controllers.admittance:AdmittanceController.compute_gains_used",
    "adcc.controllers.admittance:AdmittanceController.from_design",
    "adcc.controllers.admittance:admittance_derivative",
    "adcc.controllers.admittance:admittance_output",
    "adcc.controllers.admittance:admittance_torque",
    "adcc.controllers.admittance:shift_rate",
    "adcc.controllers.computed_torque:ComputedTorqueController.compute_gains_used",
    "adcc.controllers.computed_torque:ComputedTorqueController.from_design",
    "adcc.controllers.computed_torque:computed_torque_output",
    "adcc.controllers.computed_torque:computed_torque_torque",
    "adcc.controllers.controller:Controller.compute_state_derivative",
    "adcc.controllers.controller:Controller.from_gains",
    "adcc.controllers.dob:DOBDecentralizedController.compute_gains_used",
    "adcc.controllers.dob:DOBDecentralizedController.from_design",
    "adcc.controllers.dob:dob_derivative",
    "adcc.controllers.dob:dob_output",
    "adcc.controllers.dob:dob_step",
    "adcc.controllers.force_position:ForcePositionController.compute_gains_used",
    "adcc.controllers.force_position:ForcePositionController.from_design",
    "adcc.controllers.force_position:force_position_derivative",
    "adcc.controllers.force_position:force_position_output",
    "adcc.controllers.gains:bumpless_start",
    "adcc.controllers.gains:check_gain",
    "adcc.controllers.gains:default_gains",
    "adcc.controllers.gains:noise_dead_zone",
    "adcc.controllers.gains:round_up_inertia",
    "adcc.controllers.impedance:ImpedanceController.compute_gains_used",
    "adcc.controllers.impedance:ImpedanceController.from_design",
    "adcc.controllers.impedance:impedance_output",
    "adcc.controllers.impedance:impedance_torque",
    "adcc.controllers.model_based:model_handle",
    "adcc.controllers.pd:PDController.from_gains",
    "adcc.controllers.pd:compute_pd_torque",
    "adcc.controllers.pd:pd_output",
    "adcc.controllers.pd_gravity:PDGravityController.from_design",
    "adcc.controllers.pd_gravity:pd_gravity_output",
    "adcc.controllers.pd_gravity:pd_gravity_torque",
    "adcc.dynamics:aba",
    "adcc.dynamics:aba_first_pass",
    "adcc.dynamics:aba_tool_force",
    "adcc.dynamics:crba",
    "adcc.dynamics:gravity",
    "adcc.dynamics:log3",
    "adcc.dynamics:rnea",
    "adcc.dynamics:tool_kinematics",
    "adcc.dynamics:tool_pose",
    "adcc.layout:at",
    "adcc.linalg:add_null_projection",
    "adcc.linalg:add_residual",
    "adcc.linalg:apply_damped_pinv",
    "adcc.linalg:cholesky_factor",
    "adcc.linalg:cholesky_solve",
    "adcc.linalg:factor_damped_gram",
    "adcc.linalg:singular_values_at_least",
    "adcc.metrics:transition_info",
    "adcc.parts:Part.compute_figures",
    "adcc.parts:Part.compute_metrics",
    "adcc.parts:Part.compute_notes",
    "adcc.parts:Part.compute_overlays",
    "adcc.parts:Part.compute_plausibility",
    "adcc.parts:Part.compute_summary",
    "adcc.parts:Part.compute_warnings",
    "adcc.planning.base:ReferenceSource.check_plausibility",
    "adcc.planning.generator:generator_advance",
    "adcc.planning.generator:generator_estimate_derivative",
    "adcc.planning.generator:generator_hold",
    "adcc.planning.generator:generator_rate",
    "adcc.planning.generator:generator_reset",
    "adcc.planning.generator:generator_stiffness_estimate",
    "adcc.planning.generator:generator_update_contact",
    "adcc.planning.generator:generator_update_estimate",
    "adcc.planning.known_stiffness:KnownStiffnessPlanner.compute_depth",
    "adcc.planning.known_stiffness:add_null_space_rates",
    "adcc.planning.known_stiffness:plan_samples",
    "adcc.planning.offline:table_step",
    "adcc.planning.online:UnknownStiffnessPlanner.check_plausibility",
    "adcc.planning.online:UnknownStiffnessPlanner.compute_state_derivative",
    "adcc.planning.online:UnknownStiffnessPlanner.q_d",
    "adcc.planning.online:online_rates",
    "adcc.planning.online:online_step",
    "adcc.planning.posture:choose_posture",
    "adcc.planning.posture:kinematic_coupling",
    "adcc.planning.reference:hermite_evaluate",
    "adcc.planning.targets:ToolTarget.compute_pose",
    "adcc.planning.targets:ToolTarget.compute_twist",
    "adcc.planning.targets:ToolTarget.full_coordinates",
    "adcc.planning.targets:target_pose_twist",
    "adcc.plausibility:check_plausibility",
    "adcc.plausibility:run_warnings",
    "adcc.plots:envelope",
    "adcc.plots:plot_run",
    "adcc.procedures.coupling:check_coupling",
    "adcc.procedures.coupling:mass_matrices",
    "adcc.procedures.identification:identify_joints",
    "adcc.robots.robot:Robot.coriolis_matrix",
    "adcc.robots.robot:Robot.forward_dynamics",
    "adcc.robots.robot:Robot.gravity",
    "adcc.robots.robot:Robot.mass_matrix",
    "adcc.robots.robot:Robot.nonlinear_effects",
    "adcc.robots.robot:Robot.tool_jacobian",
    "adcc.robots.robot:Robot.tool_pose",
    "adcc.robots.robot:Robot.tool_position_and_jacobian",
    "adcc.robots.robot:scale_masses",
    "adcc.run:controller_model_text",
    "adcc.scenario.build:build_reference",
    "adcc.scenario.build:build_setup",
    "adcc.scenario.build:build_task",
    "adcc.scenario.build:check_postures",
    "adcc.scenario.build:validate_file",
    "adcc.scenario.checks:check_controller",
    "adcc.scenario.checks:check_plant",
    "adcc.scenario.checks:check_robot",
    "adcc.scenario.checks:check_scenario",
    "adcc.scenario.checks:check_sensors",
    "adcc.scenario.checks:check_sizes",
    "adcc.scenario.checks:check_task",
    "adcc.scenario.checks:run_duration",
    "adcc.scenario.control:build_controller",
    "adcc.scenario.control:build_design",
    "adcc.scenario.control:build_gains",
    "adcc.scenario.control:build_rough_inertia",
    "adcc.scenario.control:tuning_source",
    "adcc.scenario.load:load_scenario",
    "adcc.scenario.load:load_yaml",
    "adcc.scenario.plant:build_contact",
    "adcc.scenario.plant:build_engine",
    "adcc.scenario.plant:build_plant",
    "adcc.scenario.plant:build_robot",
    "adcc.scenario.plant:build_stiffness",
    "adcc.scenario.plant:build_torque_limit",
    "adcc.scenario.schema:parse_scenario",
    "adcc.scenario.schema:scenario_model",
    "adcc.scenario.schema:validate_section",
    "adcc.scenario.schema:with_controller",
    "adcc.scenario.sensing:build_sensors",
    "adcc.scenario.warnings:input_warnings",
    "adcc.sensors.encoders:encoder_position",
    "adcc.sensors.encoders:encoder_velocity",
    "adcc.sensors.filters:low_pass",
    "adcc.sensors.filters:low_pass_gain",
    "adcc.sensors.force_sensor:force_sensor_measure",
    "adcc.sensors.force_sensor:force_sensor_reset",
    "adcc.sensors.guard:fault_events",
    "adcc.sensors.guard:fault_table",
    "adcc.sensors.suite:sense",
    "adcc.signatures:step_controller",
    "adcc.sim.closed_loop:closed_loop",
    "adcc.sim.closed_loop:compiled_closed_loop",
    "adcc.sim.continuous:simulate_continuous",
    "adcc.sim.disturbance:JointFriction.subset",
    "adcc.sim.disturbance:compute_disturbance",
    "adcc.sim.disturbance:compute_friction",
    "adcc.sim.integrators:euler_finish",
    "adcc.sim.integrators:rk4_finish",
    "adcc.sim.integrators:rk4_point",
    "adcc.sim.integrators:rk4_slot",
    "adcc.sim.integrators:stage_point",
    "adcc.sim.loop:compiled_loop",
    "adcc.sim.loop:run_loop",
    "adcc.sim.record:build_record",
    "adcc.sim.sampled:check_sizes",
    "adcc.sim.sampled:prefixed_signals",
    "adcc.sim.sampled:simulate_sampled",
    "adcc.spec:per_joint_length",
    "adcc.studies.residual:residual_sweep",
    "adcc.studies.residual:run_residual_study",
    "adcc.surfaces.charts:chart_points",
    "adcc.surfaces.charts:wrap_difference",
    "adcc.surfaces.stiffness:SurfaceRegions.is_present",
    "adcc.surfaces.stiffness:stiffness_at",
    "adcc.surfaces.stiffness:surface_present",
    "adcc.surfaces.surface:SurfaceSpec.region_values",
    "adcc.sweep.__init__:run_sweep",
    "adcc.sweep.execute:dask_client",
    "adcc.sweep.execute:execute",
    "adcc.sweep.execute:run_dask",
    "adcc.sweep.store:build_table",
    "adcc.sweep.store:read_table",
    "adcc.sweep.store:write_table",
    "adcc.sweep.summary:controllers_of",
    "adcc.sweep.summary:metric_names",
    "adcc.sweep.summary:plot_distributions",
    "adcc.sweep.summary:plot_heatmap",
    "adcc.sweep.summary:plot_sweep",
    "adcc.sweep.summary:plot_versus",
    "adcc.sweep.summary:statistics",
    "adcc.sweep.summary:summarize",
    "adcc.sweep.summary:write_csv",
    "adcc.sweep.summary:write_markdown",
    "adcc.sweep.summary:write_summary",
    "adcc.tasks.approach:Approach.compute_offset_array",
    "adcc.validation:describe",
    "adcc.validation:format_error",
    "adcc.validation:validate",
    "adcc.validation:value_at",
}

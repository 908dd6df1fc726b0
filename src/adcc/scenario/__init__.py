"""The scenario file: reading it, its schema (assembled from the parts' own specs), building a
run from it, and the warnings it draws.

* :mod:`adcc.scenario.load`: the hardened YAML loader and the file checks;
* :mod:`adcc.scenario.schema`: the scenario model (discriminated unions of the registered
  parts' specs), :func:`parse_scenario` (validation without a build), the JSON Schema;
* :mod:`adcc.scenario.checks`: the checks across sections;
* :mod:`adcc.scenario.build`: :func:`build_setup`, composed of the parts' build steps
  (:mod:`adcc.scenario.plant`, :mod:`adcc.scenario.control`, :mod:`adcc.scenario.sensing`);
* :mod:`adcc.scenario.warnings`: what a valid scenario likely did not mean.

Only this package knows the YAML. The field names are a public contract (README, "Scenario
format"). Unknown keys are errors. Every error is a :class:`adcc.ConfigError` with the dotted
field name and the bad value, so that the CLI can print it on one line.
"""

from adcc.scenario.build import RunSetup, build_setup, validate_file
from adcc.scenario.checks import MAX_SAMPLES, MAX_SUBSTEPS, run_duration
from adcc.scenario.control import TUNING_SOURCES, build_controller, build_gains, tuning_source
from adcc.scenario.load import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_VALUES,
    YAMLError,
    dump_yaml,
    load_scenario,
    load_yaml,
    read_scenario_text,
)
from adcc.scenario.plant import build_plant, build_robot, build_torque_limit
from adcc.scenario.schema import (
    DEFAULT_CONTROLLER,
    PLANNING_RATES,
    Scenario,
    SimulationSpec,
    merge_updates,
    parse_scenario,
    scenario_json_schema,
    scenario_model,
)
from adcc.scenario.warnings import input_warnings

__all__ = [
    "DEFAULT_CONTROLLER",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_SAMPLES",
    "MAX_SUBSTEPS",
    "MAX_VALUES",
    "PLANNING_RATES",
    "TUNING_SOURCES",
    "RunSetup",
    "Scenario",
    "SimulationSpec",
    "YAMLError",
    "build_controller",
    "build_gains",
    "build_plant",
    "build_robot",
    "build_setup",
    "build_torque_limit",
    "dump_yaml",
    "input_warnings",
    "load_scenario",
    "load_yaml",
    "merge_updates",
    "parse_scenario",
    "read_scenario_text",
    "run_duration",
    "scenario_json_schema",
    "scenario_model",
    "tuning_source",
    "validate_file",
]

"""The C99 export of the per-joint servos (``adcc export SCENARIO --target c --out DIR``).

The law's C source is fixed (``src/adcc/export/c/adcc_servo.[ch]``: a port, operation for
operation, of :func:`adcc.controllers.adaptive_law.joint_step` and of the observer of
:mod:`adcc.controllers.dob`); what the export writes beside it is each joint's parameters, read
from the parameter vector of the controller that the scenario's builder made, i.e. exactly the
numbers the simulator's loop runs: the gains from the rated torques and the drives'
identification, the noise dead zone, the sampled-mode remedies, the bumpless preset.

Files: ``adcc_servo.h``, ``adcc_servo.c`` (the law), ``adcc_tune.h``, ``adcc_tune.c`` (the
drive's own pulse experiment: its inertia and static load), ``adcc_params.h``,
``adcc_params.c`` (the per-joint parameter table), ``adcc_sil.c`` (the entry points of the
simulator's ``exported`` controller), ``demo.c``, ``Makefile``, ``params.json``.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from adcc import __version__
from adcc.controllers import adaptive_law as law
from adcc.exceptions import ConfigError

if TYPE_CHECKING:
    from adcc.controllers import Controller
    from adcc.scenario.build import RunSetup

#: The export targets (``--target``).
TARGETS = ("c",)
#: The controller types whose servo is exported: the per-joint law of adaptive_law.
EXPORTABLE = ("adaptive_decentralized", "pid", "dob_decentralized", "adaptive_position")
#: The fields of ``adcc_servo_params`` after the law's own (:data:`adcc_law.JOINT`), in order.
EXTRA_FIELDS = ("observer_inertia", "observer_bandwidth", "disturbance0", "dt_max")
#: The longest sample time a servo accepts, in control periods (longer: the state is held).
DT_MAX_PERIODS = 3.0
#: The drive's pulse experiment (adcc_tune): A / rated torque and the pulse's length [s], as
#: adcc.procedures.identification.identify_joints makes them by default.
TUNE_AMPLITUDE = 0.05
TUNE_DURATION = 0.02
#: The fixed sources copied into every export.
SOURCES = ("adcc_servo.h", "adcc_servo.c", "adcc_tune.h", "adcc_tune.c", "adcc_sil.c", "demo.c",
           "Makefile")  # fmt: skip
#: Every file an export writes (the set :func:`adcc.output.replace_folder` replaces).
FILES = (*SOURCES, "adcc_params.h", "adcc_params.c", "params.json")

_HERE = Path(__file__).resolve().parent / "c"


def param_fields() -> list[tuple[str, int]]:
    """(name, size) of the fields of ``adcc_servo_params``, in the struct's order."""
    return [*law.JOINT.sizes.items(), *((k, 1) for k in EXTRA_FIELDS)]


def joint_parameters(controller: Controller, control_period: float) -> list[dict[str, Any]]:
    """Each joint's parameters (name → float or list of 3) from ``controller``'s parameter
    vector, the one the loop runs.

    Raises:
        ConfigError: ``controller.type`` is not one of :data:`EXPORTABLE`.
    """
    if controller.name not in EXPORTABLE:
        raise ConfigError("controller.type", controller.name,
                          f"one of {list(EXPORTABLE)} (a per-joint servo)",
                          hint="adcc export writes the per-joint servos")  # fmt: skip
    n, p = controller.n, controller.params
    inertia = getattr(controller, "observer_inertia", np.zeros(n))
    bandwidth = getattr(controller, "observer_bandwidth", np.zeros(n))
    hold = getattr(controller, "disturbance0", np.zeros(n))
    joints = []
    for i in range(n):
        jp = p[1 + law.JOINT_PARAMS * i : 1 + law.JOINT_PARAMS * (i + 1)]
        row: dict[str, Any] = {}
        for name, size in law.JOINT.sizes.items():
            k = law.JOINT[name]
            row[name] = float(jp[k]) if size == 1 else [float(x) for x in jp[k : k + size]]
        row.update(observer_inertia=float(inertia[i]), observer_bandwidth=float(bandwidth[i]),
                   disturbance0=float(hold[i]),
                   dt_max=DT_MAX_PERIODS * float(control_period))  # fmt: skip
        joints.append(row)
    return joints


def _c_number(x: float) -> str:
    """A C literal that reads back to the double x exactly."""
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(float(x))


def _json_number(x: float) -> float | str:
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf")


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _params_c(joints: list[dict], names: list[str], rough: np.ndarray, tune: list[tuple],
              design: list[tuple]) -> str:  # fmt: skip
    lines = ["/* adcc_params.c: each joint's servo parameters, baked by `adcc export` from the",
             " * design of the scenario's builder (params.json holds the same numbers). */",
             "#include <math.h>", "", '#include "adcc_params.h"', "",
             "const adcc_servo_params adcc_joint_params[ADCC_N_JOINTS] = {"]  # fmt: skip
    for i, row in enumerate(joints):
        lines.append(f"    {{ /* joint {i + 1}: {names[i]} */")
        for name, size in param_fields():
            v = row[name]
            text = _c_number(v) if size == 1 else "{" + ", ".join(_c_number(x) for x in v) + "}"
            lines.append(f"        .{name} = {text},")
        lines.append("    },")
    lines += ["};", "", "const char adcc_joint_names[ADCC_N_JOINTS][ADCC_NAME_SIZE] = {",
              *(f"    {_c_string(x)}," for x in names), "};", "",
              "const adcc_real adcc_rough_inertia[ADCC_N_JOINTS] = {",
              *(f"    {_c_number(x)}," for x in rough), "};", "",
              "const adcc_tune_params adcc_joint_tune[ADCC_N_JOINTS] = {",
              *(f"    {{.amplitude = {_c_number(a)}, .period = {_c_number(t)}, .steps = {k}}},"
                for a, t, k in tune), "};", "",
              "const adcc_design_inputs adcc_joint_design[ADCC_N_JOINTS] = {",
              *("    {" + ", ".join(_c_number(x) for x in row) + "}," for row in design),
              "};", ""]  # fmt: skip
    return "\n".join(lines)


def _params_h(n: int, period: float, info: dict, names: list[str]) -> str:
    return "\n".join([
        "/* adcc_params.h: the exported joints (written by `adcc export`). */",
        "#ifndef ADCC_PARAMS_H", "#define ADCC_PARAMS_H", "", '#include "adcc_servo.h"',
        '#include "adcc_tune.h"', "",
        f"/* scenario {info['scenario']}, controller {info['controller']}, adcc {__version__} */",
        f"#define ADCC_N_JOINTS {n}",
        f"#define ADCC_CONTROL_PERIOD {_c_number(period)} /* [s] */",
        f"#define ADCC_NAME_SIZE {max(len(x.encode()) for x in names) + 1}", "",
        "/* Joint i's parameters (read-only data; a drive keeps its own joint's entry). */",
        "extern const adcc_servo_params adcc_joint_params[ADCC_N_JOINTS];",
        "extern const char adcc_joint_names[ADCC_N_JOINTS][ADCC_NAME_SIZE];",
        "/* The rough inertias m_bar [kg*m^2] the gains were designed from (the demo's load). */",
        "extern const adcc_real adcc_rough_inertia[ADCC_N_JOINTS];",
        "/* Each drive's pulse experiment (adcc_tune.h): A, T, samples per pulse. */",
        "extern const adcc_tune_params adcc_joint_tune[ADCC_N_JOINTS];",
        "/* What each drive's own gain design needs besides its measurement (adcc_tune.h). */",
        "extern const adcc_design_inputs adcc_joint_design[ADCC_N_JOINTS];", "",
        "#endif /* ADCC_PARAMS_H */", "",
    ])  # fmt: skip


def _json(joints: list[dict], names: list[str], period: float, info: dict) -> str:
    data = {**info, "adcc_version": __version__, "control_period": period,
            "precision": "adcc_real: double, or float with -DADCC_FLOAT",
            "fields": [name for name, _ in param_fields()],
            "joints": [{"name": names[i],
                        "params": {k: ([_json_number(x) for x in v] if isinstance(v, list)
                                       else _json_number(v)) for k, v in row.items()}}
                       for i, row in enumerate(joints)]}  # fmt: skip
    return json.dumps(data, indent=2) + "\n"


def _design_inputs(setup: RunSetup, joints: list[dict]) -> list[tuple]:
    """Per joint (τ_r, τ_max, Δτ_max, σ_q, r, differenced, f_c): what ``adcc_tune_design``
    needs besides the drive's measurement (``adcc_design_inputs``)."""
    n = len(joints)
    enc = setup.scenario.sensors.encoders
    rated = np.broadcast_to(np.asarray(setup.gains.get("rated_torque", np.zeros(n)), float), (n,))
    noise = np.broadcast_to(np.asarray(enc.noise_std, float), (n,))
    step = np.broadcast_to(np.asarray(enc.resolution, float), (n,))
    diff = 1.0 if enc.velocity == "differenced" else 0.0
    cutoff = float(enc.velocity_cutoff_hz or 0.0)
    return [(float(rated[i]), row["torque_limit"], row["torque_step_limit"], float(noise[i]),
             float(step[i]), diff, cutoff) for i, row in enumerate(joints)]  # fmt: skip


def write_c(setup: RunSetup, folder: Path) -> list[str]:
    """Write the C export of ``setup``'s controller into ``folder``; returns the file names."""
    scn = setup.scenario
    period = 1.0 / scn.simulation.control_rate
    joints = joint_parameters(setup.controller, period)
    n = len(joints)
    names = list(setup.robot.joint_names) if getattr(setup.robot, "joint_names", None) else []
    names = names if len(names) == n else [f"joint{i + 1}" for i in range(n)]
    rough = np.asarray(setup.gains.get("rough_inertia", np.ones(n)), dtype=float).reshape(n)
    info = {"scenario": scn.name, "controller": setup.controller.name,
            "stiffness": scn.controller.stiffness,
            "rated_torque": [float(x) for x in setup.gains.get("rated_torque", [])],
            "rough_inertia": [float(x) for x in rough]}  # fmt: skip
    for name in SOURCES:
        shutil.copyfile(_HERE / name, folder / name)
    (folder / "adcc_params.h").write_text(_params_h(n, period, info, names), encoding="utf-8")
    rated = np.asarray(setup.robot.rated_torque, dtype=float)
    steps = max(round(TUNE_DURATION / period), 4)  # as identify_joints
    tune = [(TUNE_AMPLITUDE * float(r), period, steps) for r in rated]
    design = _design_inputs(setup, joints)
    (folder / "adcc_params.c").write_text(_params_c(joints, names, rough, tune, design),
                                          encoding="utf-8")  # fmt: skip
    (folder / "params.json").write_text(_json(joints, names, period, info), encoding="utf-8")
    return list(FILES)


def export_scenario(setup: RunSetup, out: str | Path, target: str = "c") -> list[str]:
    """Export ``setup``'s per-joint servos into the folder ``out`` (replaced as a whole set:
    :func:`adcc.output.replace_folder`); returns the file names.

    Raises:
        ConfigError: an unknown target, a controller that is not a per-joint servo, an output
            folder that cannot take the set.
    """
    from adcc.output import replace_folder

    if target not in TARGETS:
        raise ConfigError("--target", target, f"one of {list(TARGETS)}")
    joint_parameters(setup.controller, 1.0)  # refuse before the folder is touched

    def ours(folder: Path) -> set[str] | None:
        return set(FILES) if (folder / "params.json").exists() else None

    return replace_folder(out, lambda folder: write_c(setup, folder), ours)

"""``adcc compare``: one scenario run once per controller, side by side.

For each controller named (a ``controller.type`` of :data:`adcc.controllers.CONTROLLERS`) the
scenario is run with that type, on the same robot, surface, task, disturbance and seed:

* ``controller`` keeps what the other type's spec has
  (:func:`adcc.scenario.schema.with_controller`): of the gains, the design keys (the rough
  inertia and the rated torque, which every controller's default design reads), so that each
  controller runs on its own default gains from the same information; the scenario's own type
  keeps all its gains, and so do the per-joint servos that share the paper's gains (tag
  ``paper_gains``: ``pid``, ``dob_decentralized``, ``adaptive_position`` beside
  ``adaptive_decentralized``): the servo with adaptation off is then the same servo with the
  same gains. A setting the other type does not have (``adaptation``, ``law``, ``model``) is
  dropped, and the row says so when it was set.
* a setup that cannot be built (any :class:`~adcc.exceptions.AdccError`) is a row with status
  ``refused`` and the message; a run that stops early is a row ``diverged`` with its reason;
  the other controllers still run.

Each row holds every metric of :func:`adcc.metrics.compute_metrics`, what the controller needs
to know (``model_knowledge``) and ``step_cost_us``, the median compute time [µs] of one step
of its compiled law (:func:`measure_step_cost`). :func:`write_comparison` writes
``comparison.csv``, ``comparison.md`` and the overlay figures (:data:`FIGURES`) into a folder,
replacing an earlier comparison there as a whole.
"""

from __future__ import annotations

import copy
import csv
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from time import perf_counter
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numba import types

from adcc._jit import F8, Kernel
from adcc.exceptions import AdccError, ConfigError, SimulationError
from adcc.metrics import METRIC_NAMES, UNITS, unit_of
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP, step_controller
from adcc.types import Observation, Reference, pack_observation, pack_reference

if TYPE_CHECKING:
    from adcc.controllers import Controller
    from adcc.scenario import RunSetup, Scenario
    from adcc.sim.record import RunRecord

if TYPE_CHECKING:
    from adcc.run import RunResult

#: Statuses of a row.
STATUSES = ("ok", "implausible", "diverged", "stalled", "refused")
#: Statuses of a run that went to its end (its metrics describe the whole task).
FINISHED = ("ok", "implausible")
#: Columns of ``comparison.csv``, in this order (a public contract; ``engine``: the row's
#: ``simulation.engine``, after the others so that they keep their places; a part's own
#: metrics follow it).
COLUMNS = ("controller", "status", "message", *METRIC_NAMES, "model_knowledge", "step_cost_us",
           "engine")  # fmt: skip
#: Columns of the table in ``comparison.md``.
TABLE_COLUMNS = (
    "controller",
    "status",
    "model_knowledge",
    "force_final_error",
    "force_rms_error",
    "force_peak",
    "position_final_error",
    "max_torque",
    "saturation_time",
    "contact_lost_time",
    "recontact_force_peak",
    "step_cost_us",
)
#: Units of the numeric columns (headers of ``comparison.md``): :data:`adcc.metrics.UNITS`.


#: The data files of a comparison folder.
DATA_FILES = ("comparison.csv", "comparison.md")
#: The overlay figures of a comparison folder (not written with ``plots=False``).
FIGURES = ("compare-force.png", "compare-position.png", "compare-torque.png")

#: Calls per timed batch, at least; a batch is lengthened until it takes
#: :data:`MIN_BATCH_TIME`.
STEP_CALLS = 200
#: Timed batches (the median is reported).
STEP_BATCHES = 21
#: Shortest timed batch [s]: calling compiled code from Python costs ~40 µs, which a batch
#: this long makes small (and which is measured and subtracted besides).
MIN_BATCH_TIME = 1.0e-3
#: Most calls per batch.
MAX_STEP_CALLS = 1 << 22


@dataclass(frozen=True)
class ComparisonRow:
    """One controller's line of the comparison.

    Attributes:
        controller: The controller type (registry name).
        status: ``ok``, ``implausible`` (finished, but not what a real arm could do:
            :mod:`adcc.plausibility`), ``diverged`` or ``refused`` (:data:`STATUSES`).
        message: Why a row is refused, diverged or implausible; then, for a finished row,
            what its run warns of (:func:`adcc.plausibility.run_warnings`) and what was
            changed in the scenario for this type (empty if nothing).
        metrics: The run's metrics (``metrics.json``'s: those of
            :func:`adcc.metrics.compute_metrics` and the controller's own; empty when refused;
            of the series up to the stop when diverged).
        model_knowledge: What the controller needs to know (its class attribute; for a
            model-based law, with the model it was handed).
        step_cost_us: Median compute time of one control step of its compiled law [µs]
            (NaN when refused).
        result: The run (:class:`adcc.run.RunResult`), None when refused.
        engine: The engine it ran on (``simulation.engine``).
    """

    controller: str
    status: str
    message: str
    metrics: dict[str, float]
    model_knowledge: str
    step_cost_us: float
    result: RunResult | None = field(default=None, repr=False, compare=False)
    engine: str = "pinocchio"

    def label(self, engines: int = 1) -> str:
        """The row's name: its controller, and its engine when ``engines`` > 1 were compared."""
        return self.controller if engines <= 1 else f"{self.controller} on {self.engine}"

    def values(self) -> dict[str, object]:
        """The row by column of :data:`COLUMNS` (None where a value does not apply)."""
        out: dict[str, object] = {"controller": self.controller, "status": self.status,
                                  "message": self.message}  # fmt: skip
        for name in METRIC_NAMES:
            out[name] = self.metrics.get(name)
        out["model_knowledge"] = self.model_knowledge
        out["step_cost_us"] = None if self.status == "refused" else self.step_cost_us
        out["engine"] = self.engine
        for name in sorted(set(self.metrics) - set(METRIC_NAMES)):  # fault_events, a part's own
            out[name] = self.metrics[name]
        return out


@dataclass(frozen=True)
class Comparison:
    """The result of :func:`run_comparison`.

    Attributes:
        scenario: Name of the scenario.
        description: One line about the scenario (robot, surface, duration, mode).
        rows: One row per controller (and engine), in the order asked for: every controller
            on the first engine, then on the next.
    """

    scenario: str
    description: str
    rows: tuple[ComparisonRow, ...]

    @property
    def engines(self) -> int:
        """How many engines the rows ran on."""
        return len({row.engine for row in self.rows})


def parse_controllers(text: str) -> list[str]:
    """The controller names of ``--controllers a,b,c``, checked against the registry.

    Args:
        text: Names separated by commas (blanks around a name are ignored).

    Raises:
        ConfigError: an empty list, an empty or repeated name, or a name that is not a
            ``controller.type`` of :data:`adcc.controllers.CONTROLLERS`.
    """
    from adcc.controllers import CONTROLLERS

    known = sorted(CONTROLLERS)
    names = [s.strip() for s in str(text).split(",")]
    if not any(names):
        raise ConfigError("--controllers", text, f"a comma-separated list of {known}")
    for name in names:
        try:  # a registered name, an installed plugin's or an import path (module:Class)
            CONTROLLERS.resolve(name)
        except ConfigError:
            raise ConfigError("--controllers", text, f"names of {known} separated by commas",
                              hint=f"{name!r} is not a controller type (nor a module:Class "
                              "import path of one)") from None  # fmt: skip
    if len(set(names)) != len(names):
        raise ConfigError("--controllers", text, "each controller once")
    return names


def parse_engines(text: str) -> list[str]:
    """The engine names of ``--engines a,b``, checked against the registry.

    Raises:
        ConfigError: an empty list, a name that is not a ``simulation.engine``, or a repeat.
    """
    from adcc.engines.registry import ENGINES

    known = ENGINES.names()
    names = [part.strip() for part in str(text).split(",")]
    if not names or any(not name or name not in known for name in names):
        raise ConfigError("--engines", text, f"engines of {known} separated by commas")
    if len(set(names)) != len(names):
        raise ConfigError("--engines", text, "each engine once")
    return names


def on_engine(scn: Scenario, engine: str) -> Scenario:
    """``scn`` with ``simulation.engine: engine`` (validated as a scenario file would be)."""
    from adcc.scenario import parse_scenario

    if engine == scn.simulation.engine:
        return scn
    data = scn.model_dump(mode="python", exclude_unset=True)
    data.setdefault("simulation", {})["engine"] = engine
    return parse_scenario(data)


def scenario_for(scn: Scenario, kind: str) -> tuple[dict, str]:
    """The scenario's mapping with ``controller.type: kind``, and a note of what changed
    (:func:`adcc.scenario.schema.with_controller`)."""
    from adcc.scenario.schema import with_controller

    return with_controller(scn, kind)


def build_for(scn: Scenario, kind: str) -> tuple[RunSetup, str]:
    """The :class:`~adcc.scenario.RunSetup` of ``scn`` run with ``controller.type: kind``.

    Returns:
        (the setup, a note of what was changed in the scenario, or "").

    Raises:
        AdccError: the setup cannot be built for this type.
    """
    from adcc.scenario import build_setup, parse_scenario

    if kind == scn.controller.type:  # the scenario as it is: nothing to change or drop
        return build_setup(scn), ""
    data, note = scenario_for(scn, kind)
    try:
        return build_setup(parse_scenario(data)), note
    except (TypeError, ValueError) as err:  # last-resort guard, as adcc validate's
        if isinstance(err, ConfigError):
            raise
        raise ConfigError("scenario", scn.name, f"valid values for {kind} ({err})") from None


def _repeat_step(step, output, derivative, euler, p, s, obs, ref, dt, tau, sig, count):
    """Run the control period ``count`` times (:func:`adcc.signatures.step_controller`, as the
    loop does); returns the OR of the return codes."""
    ds = np.empty(s.size)
    code = 0
    for _ in range(count):
        code |= step_controller(step, output, derivative, euler, p, s, obs, ref, dt, tau, sig, ds)
    return code


#: The laws passed as first-class functions (as the loop receives them): an indirect call per
#: law, the same for every controller, nothing inlined or hoisted out of the loop.
_REPEAT = Kernel(
    types.int64(types.FunctionType(CONTROL_STEP), types.FunctionType(CONTROL_OUTPUT),
                types.FunctionType(CONTROL_DERIVATIVE), types.boolean, F8, F8, F8, F8,
                types.float64, F8, F8, types.int64),
    _repeat_step,
)  # fmt: skip


def sample_inputs(
    setup: RunSetup, record: RunRecord, k: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Flat Observation and Reference of a record's instant ``k`` (default: the middle).

    The surface frame and both surface coordinates are recomputed from the recorded tool
    position; the drives' measured torque is the torque applied over the period before.

    Args:
        setup: The run's setup (its surface and surface coordinates).
        record: The run's :class:`~adcc.sim.record.RunRecord` (at least one instant).
        k: The instant's index.
    """
    N = record.t.size
    k = N // 2 if k is None else int(k)
    pos = np.asarray(record.position[k], dtype=float)
    x_c = setup.surface.compute_coordinates(pos)
    obs = Observation(
        t=float(record.t[k]), q=record.q[k], qdot=record.qdot[k],
        force=record.contact_force[k], f_n=float(record.f_n[k]),
        frame=setup.surface.compute_frame(x_c), x_c=x_c, depth=float(record.delta[k]),
        position=pos, torque=record.tau_applied[max(k - 1, 0)],
    )  # fmt: skip
    x_cd = np.zeros(2)
    x_cd[np.asarray(setup.coordinate_index)] = record.x_cd[k]
    ref = Reference(q_d=record.q_d[k], qdot_d=record.qdot_d[k], x_cd=x_cd,
                    f_nd=float(record.f_nd[k]), depth_d=float(record.depth_d[k]))  # fmt: skip
    return pack_observation(obs), pack_reference(ref)


def measure_step_cost(
    controller: Controller,
    obs: np.ndarray,
    ref: np.ndarray,
    dt: float,
    batches: int = STEP_BATCHES,
    calls: int = STEP_CALLS,
    min_batch_time: float = MIN_BATCH_TIME,
) -> float:
    """Median compute time of one control step of ``controller``'s compiled law [µs].

    A compiled function calls the law (:attr:`~adcc.controllers.Controller.step_kernel`,
    through numba's first-class function type, as the loop does) on a copy of the controller,
    reset to its initial state before each batch, with the same Observation and Reference
    every call. Each batch has at least ``calls`` calls and lasts at least ``min_batch_time``
    [s]; the time of an empty batch (the cost of calling compiled code from Python) is
    measured just before each batch and subtracted. No Python runs between two steps.

    Args:
        controller: The controller (not changed).
        obs: Flat Observation (:func:`adcc.types.pack_observation`).
        ref: Flat Reference (:func:`adcc.types.pack_reference`).
        dt: Control period passed to the law [s].
        batches: Number of timed batches.
        calls: Fewest calls per batch.
        min_batch_time: Shortest batch [s].
    """
    c = copy.deepcopy(controller)
    c.reset()
    s = c.state
    s0 = s.copy()
    p = c.params
    obs = np.ascontiguousarray(obs, dtype=np.float64)
    ref = np.ascontiguousarray(ref, dtype=np.float64)
    tau = np.zeros(c.n)
    sig = np.zeros(c.signal_size)
    run = _REPEAT.dispatcher
    laws = c.laws()
    dt = float(dt)
    count = max(int(calls), 1)
    run(*laws, p, s, obs, ref, dt, tau, sig, count)  # warm-up (and compile on first use)
    while count < MAX_STEP_CALLS:
        s[:] = s0
        t0 = perf_counter()
        run(*laws, p, s, obs, ref, dt, tau, sig, count)
        if perf_counter() - t0 >= min_batch_time:
            break
        count *= 2
    net, gross = [], []
    for _ in range(max(int(batches), 1)):
        s[:] = s0
        t0 = perf_counter()
        run(*laws, p, s, obs, ref, dt, tau, sig, 0)
        t1 = perf_counter()
        run(*laws, p, s, obs, ref, dt, tau, sig, count)
        t2 = perf_counter()
        net.append((t2 - t1) - (t1 - t0))
        gross.append(t2 - t1)
    per_call = float(np.median(net)) / count
    if not per_call > 0.0:  # the law is too cheap to tell from the noise of the call cost
        per_call = float(np.median(gross)) / count
    return per_call * 1e6


def _row_for(scn, kind: str) -> ComparisonRow:
    """Build, run and time one controller (on the scenario's engine)."""
    import dataclasses

    row = _run_row(scn, kind)
    return dataclasses.replace(row, engine=scn.simulation.engine)


def _run_row(scn, kind: str) -> ComparisonRow:
    from adcc.controllers import CONTROLLERS
    from adcc.run import run_setup

    knowledge = str(CONTROLLERS[kind].model_knowledge)
    try:
        setup, note = build_for(scn, kind)
    except AdccError as err:
        return ComparisonRow(kind, "refused", str(err), {}, knowledge, math.nan)
    knowledge = str(setup.controller.model_knowledge)
    if getattr(setup.controller, "model_name", None) is not None:  # which model it was handed
        from adcc.run import controller_model_text

        knowledge += f": {controller_model_text(setup)}"
    try:
        result = run_setup(setup)
    except SimulationError as err:
        return ComparisonRow(kind, "diverged", str(err), {}, knowledge, math.nan)
    rec = result.record
    cost = math.nan
    if rec.t.size > 0:
        obs, ref = sample_inputs(setup, rec)
        cost = measure_step_cost(setup.controller, obs, ref, 1.0 / scn.simulation.control_rate)
    metrics = {k: float(v) for k, v in result.metrics.items()}  # a part's own ones too
    if rec.status != "ok":
        message = f"{rec.reason} at t = {rec.stop_time:.4f} s"
        return ComparisonRow(kind, rec.status, message, metrics, knowledge, cost, result)
    message = "; ".join(filter(None, [*result.implausible, *result.warnings, note]))
    if result.implausible:  # finished, but not what a real arm could do (adcc.plausibility)
        return ComparisonRow(kind, "implausible", message, metrics, knowledge, cost, result)
    return ComparisonRow(kind, "ok", message, metrics, knowledge, cost, result)


def describe_scenario(scn: Scenario) -> str:
    """One line about a scenario: robot, surface, stiffness knowledge, duration, mode."""
    robot = scn.robot.model or Path(scn.robot.urdf or "?").name
    return (f"robot {robot}, surface {scn.surface.shape}, {scn.controller.stiffness} "
            f"stiffness, {scn.task.duration:g} s, {scn.simulation.mode} mode at "
            f"{scn.simulation.control_rate:g} Hz, seed {scn.seed}")  # fmt: skip


def run_comparison(
    scn: Scenario,
    controllers: list[str],
    progress: Callable[[ComparisonRow, int, int], None] | None = None,
    engines: list[str] | None = None,
) -> Comparison:
    """Run the scenario once per controller and engine.

    Args:
        scn: The scenario (:class:`~adcc.scenario.Scenario`).
        controllers: Registry names (checked here too, see :func:`parse_controllers`).
        progress: Called after each run with (its row, rows done, rows total).
        engines: ``simulation.engine`` names (:func:`parse_engines`); None: the scenario's.

    Raises:
        ConfigError: a name that is not a controller type or an engine, or no names.
    """
    names = parse_controllers(",".join(controllers))
    kinds = [scn.simulation.engine] if engines is None else parse_engines(",".join(engines))
    scenarios = [on_engine(scn, engine) for engine in kinds]
    rows: list[ComparisonRow] = []
    total = len(names) * len(scenarios)
    for each in scenarios:
        for kind in names:
            row = _row_for(each, kind)
            rows.append(row)
            if progress is not None:
                progress(row, len(rows), total)
    return Comparison(scn.name, describe_scenario(scn), tuple(rows))


def format_row(row: ComparisonRow, engines: int = 1) -> str:
    """One line about a row (what ``adcc compare`` prints as it goes; its engine named when
    ``engines`` > 1 are compared)."""
    name = row.label(engines)
    if row.status == "refused":
        return f"{name}: refused: {row.message}"
    m = row.metrics
    cost = f"step {row.step_cost_us:.3g} µs"
    if row.status == "diverged":
        return f"{name}: diverged: {row.message} ({cost})"
    text = (f"{name}: {row.status}, force final error {m['force_final_error']:.4g} N "
            f"(rms {m['force_rms_error']:.4g} N, peak {m['force_peak']:.4g} N), position final "
            f"error {m['position_final_error'] * 1e3:.4g} mm, max torque "
            f"{m['max_torque']:.4g} N·m, {cost}")  # fmt: skip
    return text + (f" ({row.message})" if row.message else "")


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    return repr(float(value))  # shortest text that reads back to the same float


def _md_number(value) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.4g}"


def _md_text(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def write_csv(comparison: Comparison, path: Path) -> None:
    """``comparison.csv``: a header of :data:`COLUMNS` and then every other metric a row has
    (``fault_events``, ``force_residual_predicted``, a part's own ``namespace.name``; empty
    where a row has not got it), then one line per controller."""
    extra = sorted({k for row in comparison.rows for k in row.metrics} - set(METRIC_NAMES))
    columns = (*COLUMNS, *extra)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in comparison.rows:
            values = row.values()
            w.writerow([_csv_cell(values.get(c)) for c in columns])


def write_markdown(comparison: Comparison, path: Path) -> None:
    """``comparison.md``: the table of :data:`TABLE_COLUMNS` (4 significant digits)."""
    head = [f"{c} [{UNITS[c]}]" if c in UNITS else c for c in TABLE_COLUMNS]
    lines = [
        f"# Controllers compared: {comparison.scenario}",
        "",
        f"{comparison.description}; one run per controller"
        + (f" on each of {comparison.engines} engines" if comparison.engines > 1 else "")
        + " (`adcc compare`).",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    notes = []
    for row in comparison.rows:
        values = row.values()
        cells = []
        for c in TABLE_COLUMNS:
            if c == "status":
                ok = row.status == "ok"
                cells.append(row.status if ok else f"{row.status}: {_md_text(row.message)}")
            elif c == "controller":
                cells.append(_md_text(row.label(comparison.engines)))
            elif c == "model_knowledge":
                cells.append(_md_text(values[c]))
            elif c == "step_cost_us" or row.status in FINISHED:
                cells.append(_md_number(values[c]))
            else:  # the metrics of a run that stopped early describe no finished task
                cells.append("—")
        lines.append("| " + " | ".join(cells) + " |")
        if row.status == "ok" and row.message:
            notes.append(f"* {row.label(comparison.engines)}: {row.message}")
    lines += [
        "",
        "Errors: final = mean over the last 10 % of the run, position error ‖x_c − x_cd‖ on "
        "the surface; max_torque: the largest commanded |τ_i|; step_cost_us: median compute "
        "time of one control step of the controller's compiled law on this machine. All "
        "metrics (and the full messages) are in comparison.csv.",
    ]
    if notes:
        lines += ["", "What was changed in the scenario for a controller, and what its run "
                  "warns of:", "", *notes]  # fmt: skip
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


#: Line styles of the controllers' curves in the overlays, in turn: (dash pattern, width
#: [pt]). A thinner line is drawn over a thicker one and dashes leave gaps, so two controllers
#: with the same curve both stay in sight (with ten colours: 30 controllers stay apart).
LINE_STYLES = (("-", 3.0), ((0, (6, 2)), 2.2), ((0, (1.5, 1.5)), 1.7), ((0, (7, 2, 1.5, 2)), 1.3),
               ((0, (3, 1.5)), 1.0), ("-", 0.7))  # fmt: skip


def line_style(i: int) -> dict[str, object]:
    """Colour, dash pattern, width and draw order of controller ``i``'s curve (thinner on
    top)."""
    ls, lw = LINE_STYLES[i % len(LINE_STYLES)]
    return {"color": f"C{i % 10}", "ls": ls, "lw": lw, "zorder": 2.0 + 1.0 / lw}


def _series() -> dict[str, tuple]:
    """Per overlay figure: (the value of a record, None for the torque ratio; y label;
    title)."""
    return {
        "compare-force.png": (lambda r: r.f_n, "normal force $f_n$ [N]", "normal force"),
        "compare-position.png": (
            lambda r: np.linalg.norm(r.x_c - r.x_cd, axis=1) * 1e3,
            r"position error $\|x_c - x_{cd}\|$ [mm]", "position error on the surface",
        ),
        "compare-torque.png": (
            None, r"$\max_i |\tau_i| / \tau_{rated,i}$ [-]", "largest joint torque / rated",
        ),
    }  # fmt: skip


def _overlay_figure(comparison: Comparison, ran: list, name: str) -> Any:
    """One overlay figure of :data:`FIGURES`: every controller that ran, the legend right
    of the axes."""
    from adcc.plots import legend_outside, line, new_figure

    def rated(row):
        setup = row.result.setup
        value = setup.gains.get("rated_torque", setup.robot.rated_torque)
        return np.asarray(value, dtype=float)

    get, ylabel, title = _series()[name]
    fig = new_figure((8.0, 4.5))
    ax = fig.subplots()
    ok_lo, ok_hi = math.inf, -math.inf
    clipped = False
    for i, row in ran:
        r = cast("RunResult", row.result).record  # a row that ran
        y = np.max(np.abs(r.tau) / rated(row), axis=1) if get is None else get(r)
        label = row.label(comparison.engines)
        stop = float(r.t[-1] if r.stop_time is None else r.stop_time)
        if row.status not in FINISHED:
            label += f" (diverged at\nt = {stop:.4f} s)"
        line(ax, r.t, y, label=label, **line_style(i))
        if row.status in FINISHED:
            ok_lo, ok_hi = min(ok_lo, float(np.min(y))), max(ok_hi, float(np.max(y)))
        else:
            ax.axvline(stop, color=f"C{i % 10}", ls=":", lw=1.0)
            clipped = True
    if name == "compare-force.png":
        r = max((cast("RunResult", row.result).record for _, row in ran),
                key=lambda rec: rec.t.size)  # fmt: skip
        line(ax, r.t, r.f_nd, "k--", lw=1.2, zorder=4.0, label="wanted $f_{nd}$")
        ok_lo, ok_hi = min(ok_lo, float(np.min(r.f_nd))), max(ok_hi, float(np.max(r.f_nd)))
    if name == "compare-torque.png":
        ax.axhline(1.0, color="k", ls="--", lw=1.0, label="rated torque")
        ok_lo, ok_hi = min(ok_lo, 0.0), max(ok_hi, 1.0)
    if clipped and ok_hi > ok_lo:
        pad = 0.1 * (ok_hi - ok_lo)
        ax.set_ylim(ok_lo - pad, ok_hi + pad)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(f"{comparison.scenario}: {title}")
    legend_outside(ax)
    ax.grid(True, alpha=0.3)
    return fig


def build_comparison_figures(comparison: Comparison) -> list[tuple[str, Any]]:
    """The overlay figures of every controller that ran (:data:`FIGURES`), not yet saved.

    Each controller has its colour and line style (:func:`line_style`); a diverged run is
    drawn up to its stop (a dotted vertical line marks it); the vertical range then follows
    the runs that finished, so that a blow-up does not flatten them. The legend is right of
    the axes: it hides no curve.

    Returns:
        ``[(file name, matplotlib Figure)]``, empty when no controller ran.
    """
    ran = [(i, row) for i, row in enumerate(comparison.rows) if row.result is not None
           and row.result.record.t.size > 0]  # fmt: skip
    if not ran:
        return []
    return [(name, _overlay_figure(comparison, ran, name)) for name in FIGURES]


def plot_comparison(comparison: Comparison, folder: str | Path) -> list[str]:
    """Write the overlay figures (:func:`build_comparison_figures`); returns their names.

    Args:
        comparison: The comparison.
        folder: Where to write the PNG files.
    """
    from adcc.plots import save_figure

    names = []
    for name, fig in build_comparison_figures(comparison):
        save_figure(fig, Path(folder) / name)
        names.append(name)
    return names


def write_page(comparison: Comparison, folder: Path, figures: list[str]) -> str:
    """``report.html`` of a comparison: the table of ``comparison.csv`` (every column, sorted
    by the RMS force error; any column on the page), the rows that are not ok, the overlays."""
    import pandas as pd

    from adcc.pages import frame_table, table_block, text_block, write_folder_page

    df = pd.read_csv(folder / "comparison.csv")
    if "message" in df.columns:  # the long text last
        df = df[[c for c in df.columns if c != "message"] + ["message"]]
    several = comparison.engines > 1
    if several:  # the engine beside the controller: the rows are told apart at first sight
        df = df[["controller", "engine", *(c for c in df.columns if c not in ("controller",
                                                                          "engine"))]]  # fmt: skip
    bad = [r for r in comparison.rows if r.status != "ok"]
    status = "ok" if not bad else f"{len(bad)} of {len(comparison.rows)} not ok"
    blocks = [
        text_block("Scenario", [comparison.description]),
        table_block("Controllers", frame_table(df, "comparison", sort_by="force_rms_error",
                    units={c: u for c in df.columns if (u := unit_of(str(c)))}),
                    note=f"One run per controller{' and engine' if several else ''}; click a "
                    "header or choose a column to sort."),
    ]  # fmt: skip
    if bad:
        lines = [f"{r.label(comparison.engines)}: {r.status}: {r.message}" for r in bad]
        blocks.append(text_block("Not ok", lines))
    return write_folder_page(folder, f"Controllers compared: {comparison.scenario}", status,
                             blocks, figures, DATA_FILES)  # fmt: skip


def write_comparison(comparison: Comparison, out_dir: str | Path, plots: bool = True) -> list[Path]:
    """Write ``comparison.csv``, ``comparison.md`` and (``plots``) the figures into a folder.

    The comparison replaces an earlier one as a whole set (:func:`adcc.output.replace_folder`):
    the folder holds the old set or the new one, never a mix, even after a ``kill -9``; the
    figures of an earlier comparison that this one does not write (after ``plots=False``) are
    gone with the old set, and every other entry of the folder (the user's) is kept.

    Args:
        comparison: The comparison (:func:`run_comparison`).
        out_dir: The output folder (created if needed).
        plots: Write the figures of :data:`FIGURES`.

    Returns:
        The paths written.
    """
    from adcc.output import replace_folder, static_names

    def fill(tmp: Path) -> list[str]:
        write_csv(comparison, tmp / "comparison.csv")
        write_markdown(comparison, tmp / "comparison.md")
        names = list(DATA_FILES)
        if plots:
            names += plot_comparison(comparison, tmp)
        names.append(write_page(comparison, tmp, [n for n in names if n.endswith(".png")]))
        return names

    names = replace_folder(out_dir, fill, static_names((*DATA_FILES, *FIGURES, "report.html")))
    return [Path(out_dir) / name for name in names]

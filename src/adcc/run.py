"""The top-level function: scenario → setup → simulation → metrics → files.

A run flows one way: :func:`adcc.scenario.build_setup` builds the objects (and plans the
reference), :func:`run_setup` simulates in the chosen mode, :func:`adcc.metrics.compute_metrics`
reads the record, and :func:`write_results` writes the output folder as a whole set
(:mod:`adcc.output`).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adcc.metrics import transition_info
from adcc.report import RunReport, compute_report
from adcc.scenario import (
    TUNING_SOURCES,
    RunSetup,
    Scenario,
    build_setup,
    load_scenario,
    tuning_source,
)
from adcc.sim.record import RunRecord


@dataclass(frozen=True)
class RunResult:
    """The outcome of a run.

    Attributes:
        setup: The objects the run was built from.
        record: Time series at the control (record) rate.
        report: What the run says about itself (:class:`adcc.report.RunReport`): metrics,
            plausibility, warnings, notes, summary lines, events, the parts' figures.
    """

    setup: RunSetup
    record: RunRecord
    report: RunReport

    @property
    def metrics(self) -> dict[str, float]:
        """The numeric metrics of ``metrics.json`` (:attr:`RunReport.metrics`); the run's
        status and description are in :attr:`status` and :meth:`metrics_json`."""
        return self.report.metrics

    @property
    def implausible(self) -> tuple[str, ...]:
        """Why a finished run is implausible (:mod:`adcc.plausibility`, the parts' own)."""
        return self.report.implausible

    @property
    def events(self) -> tuple[dict, ...]:
        """What the sensors' input guard found and did (``events.json``)."""
        return self.report.events

    @property
    def warnings(self) -> tuple[str, ...]:
        """What a user should look at in a finished run."""
        return self.report.warnings

    @property
    def notes(self) -> tuple[str, ...]:
        """What a part's own state did that explains the results, needing no action."""
        return self.report.notes

    @property
    def status(self) -> str:
        """``"diverged"`` or ``"stalled"`` (the run stopped), ``"implausible"`` or ``"ok"``."""
        if self.record.status != "ok":
            return self.record.status
        return "implausible" if self.implausible else "ok"

    def metrics_json(self) -> dict:
        """What ``metrics.json`` holds (but its list of files): :func:`describe_run` (status,
        versions, controller, engine, ...) and every metric."""
        out = describe_run(self)
        out.update(self.metrics)
        return out


def library_notes(caught: list[warnings.WarningMessage]) -> list[str]:
    """The warnings a library raised during a run, once each, as notes for metrics.json
    (``<category> from <module>: <message>``, and how many times it came)."""
    counts: dict[str, int] = {}
    for w in caught:
        module = Path(w.filename).stem
        text = f"{w.category.__name__} from {module}: {' '.join(str(w.message).split())[:200]}"
        counts[text] = counts.get(text, 0) + 1
    return [t if n == 1 else f"{t} ({n} times)" for t, n in counts.items()]


def run_setup(setup: RunSetup, progress: Callable[[float], None] | None = None) -> RunResult:
    """Simulate a built setup in its scenario's mode and report on it.

    A run that diverges is a result, not an exception: its record ends where it stopped and
    the metrics say ``"status": "diverged"`` with the reason and the time.
    """
    scn = setup.scenario
    sim = scn.simulation
    common: dict[str, Any] = dict(
        engine=setup.engine, controller=setup.controller, reference=setup.reference,
        duration=setup.duration, q0=setup.q0, coordinate_index=setup.coordinate_index,
        v_max=None, progress=progress,
    )  # fmt: skip
    with warnings.catch_warnings(record=True) as caught:  # a library's: a note, not a raw line
        warnings.simplefilter("always")
        if sim.mode == "sampled":
            from adcc.sim.sampled import simulate_sampled

            record = simulate_sampled(
                sensors=setup.sensors,
                control_rate=sim.control_rate,
                physics_dt=sim.physics_dt or 1.0 / sim.control_rate,
                **common,
            )
        else:
            from adcc.sim.continuous import simulate_continuous

            record = simulate_continuous(
                record_rate=sim.control_rate, method=sim.solver, rtol=sim.rtol, atol=sim.atol,
                max_wall_time=sim.max_wall_time, **common,
            )  # fmt: skip
    record.info["library_warnings"] = library_notes(caught)
    record.info["approach_time"] = setup.duration - scn.task.duration
    record.info.update(transition_info(setup))  # chart periods and gaps for the metrics
    record.info["scenario"] = scn.name
    record.info["duration"] = setup.duration
    stiffness = setup.contact.stiffness  # the plant's, for the reports after the run
    record.info["contact_stiffness"] = None if callable(stiffness) else float(stiffness)
    return RunResult(setup=setup, record=record, report=compute_report(setup, record))


def run_scenario(
    scenario: Scenario | str | Path, progress: Callable[[float], None] | None = None
) -> RunResult:
    """Load (if a path), build and simulate a scenario."""
    from adcc.scenario.build import compile_ahead

    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    compile_ahead(scn)
    return run_setup(build_setup(scn), progress)


def _plain(obj):
    """Scenario dump with numpy values turned into plain Python (inf stays inf for YAML)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


def _start(setup) -> str:
    """``bumpless`` if the servos started from their drives' holding torque, else ``zero``
    (``controller.start: zero``, or a law without the integral to preset: the pure law; a
    preset of zero, as in continuous mode). This is the torque the run started from;
    ``scenario.yaml`` keeps the setting where re-running it needs it (:func:`scenario_as_used`)."""
    initial = getattr(setup.engine, "initial_torque", None)
    return "bumpless" if initial is not None and np.any(np.asarray(initial) != 0.0) else "zero"


def controller_model_text(setup: RunSetup) -> str:
    """What model the controller was handed (``controller.model``), in words."""
    name = getattr(setup.controller, "model_name", None)
    if name is None:
        return "none"
    if name == "exact":
        return "exact (the plant's parameters at t0, payload included)"
    return f"nominal (no payload, link masses ×{setup.scenario.controller.model_mass_scale:g})"


def describe_run(result: RunResult) -> dict:
    """What ``metrics.json`` says about the run itself: version, controller, engine, backend."""
    from adcc import __version__

    rec = result.record
    out = {
        "status": result.status,
        "scenario": result.setup.scenario.name,
        "adcc_version": __version__,
        "mode": rec.info.get("mode"),
        "controller": result.setup.controller.name,
        "model_knowledge": result.setup.controller.model_knowledge,
        "controller_model": controller_model_text(result.setup),
        "tuning": TUNING_SOURCES[tuning_source(result.setup.scenario)],
        "start": _start(result.setup),
        "engine": result.setup.engine.name,
        "contact": result.setup.contact.mode,
        "backend": rec.info.get("backend"),
        "dynamics": rec.info.get("dynamics"),
    }
    if result.setup.coupling is not None:  # the simulator's check, with the plant's model
        out["coupling"] = result.setup.coupling.as_dict()
    if rec.status != "ok":
        out["reason"] = rec.reason
        out["stop_time"] = rec.stop_time
    if result.implausible:
        out["implausible_reasons"] = list(result.implausible)
    if result.warnings:  # what adcc run warns of after a run
        out["warnings"] = list(result.warnings)
    if result.notes:
        out["notes"] = list(result.notes)
    from adcc.scenario import input_warnings

    warnings = input_warnings(result.setup)
    if warnings:  # what adcc run and adcc validate warn of before a run
        out["input_warnings"] = warnings
    return out


def scenario_as_used(result: RunResult) -> dict:
    """The scenario as it ran (plain Python): the gains the controller actually used, its
    start as :func:`_start` reports it (a law without an integral to preset starts from its
    own torque whatever ``controller.start`` says) and the model it was handed."""
    setup = result.setup
    data = _plain(setup.scenario.model_dump(by_alias=True))
    ctrl = data["controller"]
    ctrl["gains"] = _plain(setup.gains)
    if "start" in ctrl and getattr(setup.engine, "initial_torque", None) is None:
        ctrl["start"] = "zero"
    name = getattr(setup.controller, "model_name", None)
    if name is not None:
        ctrl["model"] = name
    return data


#: The files every run writes besides its figures (the folder's contract, README).
DATA_FILES = ("metrics.json", "timeseries.npz", "units.json", "scenario.yaml", "events.json")
#: ``metrics.json``'s list of the files adcc wrote into the folder: the next run replaces
#: those and keeps every other entry (the user's own).
FILES_KEY = "files"


def summary_lines(result: RunResult, out: str | Path, notes: bool = True) -> list[str]:
    """What ``adcc run`` prints after a finished run (and ``report.html`` shows): the summary
    line, contact losses, input-guard events, then the parts' own lines and (with ``notes``)
    the notes."""
    m = result.metrics
    rec = result.record
    name = result.setup.scenario.name
    settled = m["force_settling_time"] <= float(rec.t[-1]) if rec.t.size else False
    settling = (f"settling {m['force_settling_time']:.3g} s" if settled
                else "never settled within 5 % of f_nd")  # fmt: skip
    lines = [
        f"{name}: force final error {m['force_final_error']:.4g} N "
        f"(rms {m['force_rms_error']:.4g} N, {settling}), "
        f"peak {m['force_peak']:.4g} N, position final error "
        f"{m['position_final_error'] * 1e3:.4g} mm, "
        f"real-time factor {m['realtime_factor']:.3g}"
    ]
    if m.get("contact_losses", 0) > 0:
        lines.append(
            f"  contact lost {int(m['contact_losses'])}× for {m['contact_lost_time']:.3g} s "
            f"({m['contact_lost_unplanned_time']:.3g} s unplanned), re-contact peak "
            f"{m['recontact_force_peak']:.4g} N"
        )
    if m.get("fault_events", 0) > 0:
        kinds = sorted({e.get("kind", "?") for e in result.events})
        lines.append(
            f"  {int(m['fault_events'])} input guard events ({', '.join(kinds)}): {out}/events.json"
        )
    lines += [f"  {line}" for line in (*result.report.summary, *(result.notes if notes else ()))]
    return lines


def write_results(
    result: RunResult, out_dir: str | Path, plots: bool = True, replay: bool = False
) -> list[Path]:
    """Write metrics.json, timeseries.npz, units.json, scenario.yaml, events.json (what the
    input guard found and did: a list of {time [s], kind, sensor, joint, duration [s],
    samples, action}, empty when nothing happened), the figures and ``report.html`` (with
    ``plots``), and ``replay.html`` (with ``replay``: :mod:`adcc.replay`).

    The result replaces an earlier one as a whole set (:func:`adcc.output.replace_folder`:
    written and fsync'd in a folder beside ``out_dir``, then swapped in by one atomic
    exchange): the folder holds the old set or the new one, never a mix, even after a
    ``kill -9``; the next write cleans what a killed one left. Files that adcc did not write
    (not listed under ``"files"`` in the old metrics.json) are carried into the new folder and
    never deleted; figures of an earlier run that this one does not write (``--no-plots``, a
    controller without estimates) are gone with the old set.

    Returns:
        The paths written (in ``out_dir``).

    Raises:
        ConfigError: ``out_dir`` cannot hold the result (:func:`check_out_dir`), or holds a
            file of its own under a name that this run writes (nothing is changed).
    """
    from adcc.output import replace_folder

    scene = _replay_scene(result) if replay else None  # before the set: a failure loses no data

    def fill(tmp: Path) -> list[str]:
        names = []
        with open(tmp / "timeseries.npz", "wb") as fh:
            np.savez(fh, **result.record.arrays())  # type: ignore[arg-type]  # numpy stubs: allow_pickle
        names.append("timeseries.npz")
        (tmp / "units.json").write_text(
            json.dumps(result.record.all_units(), indent=2, ensure_ascii=False) + "\n"
        )
        names.append("units.json")
        from adcc.scenario import dump_yaml

        (tmp / "scenario.yaml").write_text(dump_yaml(scenario_as_used(result)))
        names.append("scenario.yaml")
        (tmp / "events.json").write_text(  # every run: [] when nothing happened
            json.dumps(list(result.events), indent=2, ensure_ascii=False) + "\n"
        )
        names.append("events.json")
        if plots:
            from adcc.plots import plot_run

            names += plot_run(result, tmp)
        if scene is not None:
            from adcc.replay import write_replay

            names.append(write_replay(scene, tmp))
        if plots:
            names.append(REPORT_PAGE)
        names.append("metrics.json")  # its list of files marks the set complete
        metrics = result.metrics_json()
        metrics[FILES_KEY] = sorted(names)
        if result.status == "ok":
            metrics["summary"] = [s.strip() for s in summary_lines(result, out_dir, notes=False)]
        (tmp / "metrics.json").write_text(
            json.dumps(metrics, indent=2, default=_json_default) + "\n"
        )
        if plots:
            write_run_page(tmp, tmp)
        return names

    names = replace_folder(out_dir, fill, _adcc_names)
    return [Path(out_dir) / name for name in names]


def _replay_scene(result: RunResult) -> Any:
    """The run's :class:`adcc.replay.ReplayScene`, or None with a warning (``UserWarning``:
    the CLI prints it) if it cannot be made; the run's results are written either way."""
    from adcc.replay import compute_scene

    setup = result.setup
    try:
        return compute_scene(setup.robot, setup.contact, result.record, result.status,
                             setup.scenario.name)  # fmt: skip
    except (ValueError, RuntimeError, OSError) as err:
        warnings.warn(f"no replay.html: {err}", UserWarning, stacklevel=3)
        return None


#: The run's report page (``adcc.pages``), written with the figures.
REPORT_PAGE = "report.html"
#: The run's 3D replay (``adcc.replay``): ``adcc run --replay`` or ``adcc view``.
REPLAY_PAGE = "replay.html"


def write_run_page(folder: Path, files: Path) -> None:
    """Write ``report.html`` into ``folder`` from the run set in ``files`` (the same folder, or
    the old set whose figures a new page shows): status, summary, warnings, every metric with
    its unit, the figures, the scenario as run, links to the replay and the raw files."""
    from adcc.metrics import unit_of
    from adcc.pages import Table, build_page, figures_block, table_block, text_block

    metrics = json.loads((folder / "metrics.json").read_text())
    listed = list(metrics.get(FILES_KEY, ()))
    status = str(metrics.get("status", "?"))
    if metrics.get("implausible_reasons"):
        status = "implausible"
    blocks = []
    said = [*metrics.get("summary", ())]
    if metrics.get("reason"):
        said.append(f"stopped at t = {metrics.get('stop_time')} s: {metrics['reason']}")
    blocks.append(text_block("Summary", said))
    headings = {"implausible_reasons": "Implausible", "warnings": "Warnings",
                "input_warnings": "Warnings before the run", "notes": "Notes"}  # fmt: skip
    for key, heading in headings.items():
        if metrics.get(key):
            blocks.append(text_block(heading, metrics[key]))
    rows = [(k, v, unit_of(k) or "") for k, v in metrics.items()
            if isinstance(v, int | float) and not isinstance(v, bool)]  # fmt: skip
    blocks.append(table_block("Metrics", Table(("metric", "value", "unit"), rows, name="metrics")))
    about = [(k, str(metrics[k])) for k in ("scenario", "controller", "model_knowledge",
             "controller_model", "tuning", "start", "mode", "engine", "contact", "backend",
             "dynamics", "adcc_version") if k in metrics]  # fmt: skip
    blocks.append(table_block("Run", Table(("field", "value"), about, name="run")))
    figures = [files / n for n in listed if n.endswith(".png")]
    blocks.append(figures_block("Figures", figures))
    links = [(REPLAY_PAGE, "3D replay")] if REPLAY_PAGE in listed else []
    links += [(n, n) for n in listed if n in DATA_FILES]
    scenario = (files / "scenario.yaml").read_text() if (files / "scenario.yaml").is_file() else ""
    blocks.append(text_block("Files", links=links))
    blocks.append(text_block("Scenario as run", pre=scenario))
    title = str(metrics.get("scenario", "run"))
    sub = (f"{metrics.get('controller', '')} on {metrics.get('engine', '')}, "
           f"{metrics.get('mode', '')} mode")  # fmt: skip
    page = build_page(title, status, blocks, subtitle=sub)
    (folder / REPORT_PAGE).write_text(page, encoding="utf-8")


def _stamp(path: Path) -> tuple[int, int]:
    """(inode, modification time [ns]) of a file: another write changes it."""
    st = path.stat()
    return st.st_ino, st.st_mtime_ns


def write_view(out_dir: str | Path) -> Path:
    """Add ``replay.html`` to a run folder (``adcc view``): the folder's set is replaced as a
    whole by the same set with the replay (and a report page that links it).

    Raises:
        ConfigError: ``out_dir`` holds no run of adcc (no metrics.json of adcc), or its
            scenario or series cannot be read.
    """
    from adcc.exceptions import ConfigError
    from adcc.output import replace_folder
    from adcc.replay import compute_scene, write_replay
    from adcc.scenario import load_scenario
    from adcc.scenario.plant import build_contact, build_robot
    from adcc.sim.record import read_record

    folder = Path(out_dir)
    listed = _adcc_names(folder) if folder.is_dir() else None
    if listed is None:
        raise ConfigError("RUN_DIR", str(out_dir), "a folder written by adcc run",
                          hint="it has no metrics.json of adcc")  # fmt: skip
    stamp = _stamp(folder / "metrics.json")
    metrics = json.loads((folder / "metrics.json").read_text())
    present = sorted(n for n in listed if (folder / n).exists())  # what the set holds now
    scn = load_scenario(folder / "scenario.yaml")
    robot = build_robot(scn.robot)
    contact = build_contact(scn, robot)
    record = read_record(folder / "timeseries.npz")
    scene = compute_scene(robot, contact, record, str(metrics.get("status", "?")), scn.name)
    old = folder.resolve()

    def ours(f: Path) -> set[str]:
        return {n for n in (REPLAY_PAGE, REPORT_PAGE, "metrics.json") if (f / n).exists()}

    def fill(tmp: Path) -> list[str]:
        if _stamp(old / "metrics.json") != stamp:  # another command wrote the folder meanwhile
            raise ConfigError("RUN_DIR", str(out_dir), "a run folder no other command writes "
                              "while adcc view reads it", hint="run adcc view again")  # fmt: skip
        write_replay(scene, tmp)
        names = sorted({*present, REPLAY_PAGE, "metrics.json"})
        new = dict(metrics, **{FILES_KEY: names})
        (tmp / "metrics.json").write_text(json.dumps(new, indent=2) + "\n")
        written = [REPLAY_PAGE, "metrics.json"]
        if REPORT_PAGE in names:
            write_run_page(tmp, old)
            written.append(REPORT_PAGE)
        return written

    replace_folder(folder, fill, ours, option="RUN_DIR")
    return folder / REPLAY_PAGE


def check_out_dir(out: str | Path) -> None:
    """Refuse an output folder that cannot take a result as a whole set, before any time is
    spent on a run (:func:`adcc.output.check_out_dir`).

    Raises:
        ConfigError: ``--out`` with what is wrong.
    """
    from adcc.output import check_out_dir as check

    check(out)


def _adcc_names(folder: Path) -> set[str] | None:
    """The names adcc wrote into ``folder`` (its metrics.json's list; for a folder written by an
    adcc without that list, the contract's names present), or None if it holds no adcc result."""
    try:
        metrics = json.loads((folder / "metrics.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(metrics, dict) or "adcc_version" not in metrics:
        return None
    listed = metrics.get(FILES_KEY)
    if isinstance(listed, list) and all(isinstance(n, str) for n in listed):
        return set(listed) | {"metrics.json"}
    from adcc.plots import ALL_FIGURES

    return {*DATA_FILES, *ALL_FIGURES, REPORT_PAGE, REPLAY_PAGE}

"""The top-level function: scenario → setup → simulation → metrics → files.

A run flows one way: :func:`adcc.scenario.build_setup` builds the objects (and plans the
reference), :func:`run_setup` simulates in the chosen mode, :func:`adcc.metrics.compute_metrics`
reads the record, and :func:`write_results` writes the output folder atomically.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adcc.exceptions import ConfigError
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
        """``"diverged"`` (the simulation stopped), ``"implausible"`` or ``"ok"``."""
        if self.record.status != "ok":
            return self.record.status
        return "implausible" if self.implausible else "ok"

    def metrics_json(self) -> dict:
        """What ``metrics.json`` holds (but its list of files): :func:`describe_run` (status,
        versions, controller, engine, ...) and every metric."""
        out = describe_run(self)
        out.update(self.metrics)
        return out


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
            **common,
        )  # fmt: skip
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
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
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


def write_results(result: RunResult, out_dir: str | Path, plots: bool = True) -> list[Path]:
    """Write metrics.json, timeseries.npz, units.json, scenario.yaml, events.json (what the
    input guard found and did: a list of {time [s], kind, sensor, joint, duration [s],
    samples, action}, empty when nothing happened) and the figures.

    The result replaces an earlier one as a whole set, in one step: every file is written
    into a new folder beside ``out_dir`` (``.<name>.adcc-new-…``), which then takes the old
    folder's place by one rename (an atomic exchange where the system has one). A reader sees
    the old set or the new one, never a mix; a failure or Ctrl-C before the exchange leaves
    the old folder untouched and no temporary folder behind; a run killed meanwhile leaves one,
    which the next run into the same folder cleans (:func:`_recover`). Files that adcc did not
    write (not listed under ``"files"`` in the old metrics.json) are moved over into the new
    folder and never deleted; figures of an earlier run that this one does not write
    (``--no-plots``, a controller without estimates) are gone with the old set.

    Returns:
        The paths written (in ``out_dir``).

    Raises:
        ConfigError: ``out_dir`` cannot hold the result (:func:`check_out_dir`), or holds a
            file of its own under a name that this run writes (nothing is changed).
    """
    given = Path(out_dir)
    out = Path(os.path.realpath(given))  # a link to a folder: the folder it names
    check_out_dir(out)
    created = _make_parents(out.parent)
    _recover(out)
    tmp = _new_sibling(out, "new")
    try:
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
        names.append("metrics.json")  # last: its list of files marks the set complete
        metrics = result.metrics_json()
        metrics[FILES_KEY] = sorted(names)
        (tmp / "metrics.json").write_text(
            json.dumps(metrics, indent=2, default=_json_default) + "\n"
        )
        keep = _foreign_entries(out)
        clash = sorted(set(keep) & set(names))
        if clash:
            raise ConfigError("--out", str(given), "a folder whose files named like adcc's "
                              "results are adcc's", hint=f"{clash[0]} is not from an adcc run: "
                              "move it away or choose another --out")  # fmt: skip
        _swap_in(tmp, out, keep)
        return [given / name for name in names]
    except BaseException:
        _rmtree_quietly(tmp)
        for folder in reversed(created):  # the parents this call made, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    finally:
        _rmtree_quietly(tmp)
        _ACTIVE.discard(tmp.name)


def check_out_dir(out: str | Path) -> None:
    """Refuse an output folder that cannot take a result as a whole set, before any time is
    spent on a run.

    The folder is replaced by renames in its parent folder, so that parent (or, if it does
    not exist yet, the nearest existing ancestor) must be a folder where a folder can be
    created, and the output folder cannot be a mount point or hold the current folder.

    Raises:
        ConfigError: ``--out`` with what is wrong.
    """
    given = str(out)
    real = Path(os.path.realpath(out))
    if real.exists() and not real.is_dir():
        raise ConfigError("--out", given, "a folder (an existing file is in the way)")
    if real.is_dir():
        if os.path.ismount(real):
            raise ConfigError("--out", given, "a folder that is not a mount point",
                              hint="the result replaces the folder by a rename; name a folder "
                              "inside it")  # fmt: skip
        cwd = Path(os.path.realpath(os.getcwd()))
        if cwd == real or real in cwd.parents:
            raise ConfigError("--out", given, "a folder that does not hold the current folder",
                              hint="the result replaces the folder as a whole")  # fmt: skip
    parent = real.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError("--out", given, "a folder that can be created and written",
                          hint=f"{parent} is a file")  # fmt: skip
    try:  # the only sure test: make a folder where the new result would be written
        os.rmdir(tempfile.mkdtemp(prefix=".adcc-probe-", dir=parent))
    except OSError as err:
        raise ConfigError("--out", given, "a folder that can be created and written",
                          hint=f"{parent}: {err.strerror or err}") from None  # fmt: skip


#: Sibling folders this process is writing (a folder of a dead process is stale).
_ACTIVE: set[str] = set()


def _host_tag() -> str:
    import hashlib
    import socket

    return hashlib.sha1(socket.gethostname().encode()).hexdigest()[:8]


def _sibling_pattern(out: Path):
    import re

    return re.compile(rf"^\.{re.escape(out.name)}\.adcc-(new|old)-([0-9a-f]{{8}})-(\d+)-\w+$")


def _new_sibling(out: Path, kind: str) -> Path:
    """A new empty folder beside ``out`` named for this process (mode as ``out``'s)."""
    import secrets
    import stat

    tag = f"{_host_tag()}-{os.getpid()}-{secrets.token_hex(4)}"
    path = out.parent / f".{out.name}.adcc-{kind}-{tag}"
    os.mkdir(path)  # the umask's mode, as a folder made by hand
    _ACTIVE.add(path.name)
    if out.is_dir():
        os.chmod(path, stat.S_IMODE(out.stat().st_mode))
    return path


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns those it created (outermost first)."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for path in reversed(missing):
        os.mkdir(path)
    return list(reversed(missing))


def _rmtree_quietly(path: Path) -> None:
    if path.exists():
        shutil.rmtree(path, ignore_errors=True)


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

    return {*DATA_FILES, *ALL_FIGURES}


def _foreign_entries(folder: Path) -> list[str]:
    """The entries of ``folder`` that adcc did not write (kept across runs)."""
    if not folder.is_dir():
        return []
    ours = _adcc_names(folder) or set()
    return sorted(p.name for p in folder.iterdir() if p.name not in ours)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one atomic step (Linux renameat2 RENAME_EXCHANGE); False if the
    system or the file system cannot."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if rc == 0:
        return True
    import errno

    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(b))


@contextlib.contextmanager
def _ctrl_c_deferred():
    """Hold Ctrl-C (SIGINT) until the block is done: the swap is never left half-way."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(signal.SIGINT, None)  # the default handler raises KeyboardInterrupt


def _swap_in(new: Path, out: Path, keep: list[str]) -> None:
    """Put the folder ``new`` in the place of ``out``, with the entries ``keep`` of the old
    folder (the user's) in it too; on any failure everything stays or goes back as it was.

    The user's entries are hard-linked into ``new`` (folders mirrored, their files linked), so
    they never leave ``out`` until it is replaced; where a link cannot be made (another
    owner's file, a file system without links) the entry is moved over just before the swap,
    and moved back if the swap fails.
    """
    linked = [name for name in keep if _link_tree(out / name, new / name)]
    with _ctrl_c_deferred():
        moved = []
        try:
            for name in keep:
                if name not in linked:
                    os.rename(out / name, new / name)
                    moved.append(name)
            if not out.exists():
                os.rename(new, out)
            elif not _exchange(new, out):
                _swap_by_renames(new, out)
        except BaseException:
            for name in moved:
                with contextlib.suppress(OSError):
                    os.rename(new / name, out / name)
            raise


def _link_tree(src: Path, dst: Path) -> bool:
    """Hard-link ``src`` (a file, a link, or a folder: mirrored) as ``dst``; False (and nothing
    left at ``dst``) where that cannot be done."""
    try:
        if src.is_dir() and not src.is_symlink():
            os.mkdir(dst)
            for entry in os.scandir(src):
                if not _link_tree(Path(entry.path), dst / entry.name):
                    raise OSError(f"cannot link {entry.path}")
            shutil.copystat(src, dst, follow_symlinks=False)
        else:
            os.link(src, dst, follow_symlinks=False)
        return True
    except OSError:
        if dst.is_dir() and not dst.is_symlink():
            shutil.rmtree(dst, ignore_errors=True)
        elif dst.exists() or dst.is_symlink():
            with contextlib.suppress(OSError):
                dst.unlink()
        return False


def _swap_by_renames(new: Path, out: Path) -> None:
    """Where folders cannot be exchanged: the old set waits aside while the new one moves in
    (a kill in between leaves ``out`` missing; :func:`_recover` puts the old set back)."""
    old = _new_sibling(out, "old")
    aside = False
    try:
        os.rename(out, old)  # onto the empty folder just made
        aside = True
        try:
            os.rename(new, out)
        except BaseException:
            os.rename(old, out)
            aside = False
            raise
    finally:
        if aside or not any(old.iterdir()):  # the old set (now replaced), or still empty
            _rmtree_quietly(old)
        _ACTIVE.discard(old.name)


def _recover(out: Path) -> None:
    """Clean the folders beside ``out`` that a killed run left (its process is gone).

    An old set waiting aside (killed between the two renames) goes back in place if ``out``
    is missing; a new folder is removed after the entries it holds that adcc did not write
    (the user's, moved over just before the kill) are moved back into ``out``.
    """
    if not out.parent.is_dir():
        return
    pattern = _sibling_pattern(out)
    stale = []
    for path in out.parent.iterdir():
        match = pattern.match(path.name)
        if match and path.is_dir() and not _alive(match, path.name):
            stale.append((match.group(1), path))
    for kind, path in sorted(stale, key=lambda item: item[0] != "old"):
        if kind == "old" and not out.exists():
            os.rename(path, out)
            continue
        ours = _adcc_names(path)
        if ours is not None and out.is_dir():
            for entry in path.iterdir():
                if entry.name not in ours and not (out / entry.name).exists():
                    os.rename(entry, out / entry.name)
        _rmtree_quietly(path)


def _alive(match, name: str) -> bool:
    """True if the process that made a sibling folder may still be writing it."""
    if match.group(2) != _host_tag():
        return True  # another machine's (a shared file system): not ours to judge
    pid = int(match.group(3))
    if pid == os.getpid():
        return name in _ACTIVE
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True

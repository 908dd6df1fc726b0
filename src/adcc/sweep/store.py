"""The results store of a sweep: a journal of finished runs and the table ``results.parquet``.

The folder has two parts:

* The journal (``.journal/<point_id>.json``, one small JSON file per finished run) and, with
  ``--keep-timeseries``, ``series/<point_id>.npz``: the sweep's working state, added to run by
  run. A writer thread (:class:`Journal`) writes each file beside its place, fsyncs it, moves
  it in with :func:`os.replace` and fsyncs the folder, off the path that hands runs to the
  workers (a bounded queue; flushed before every table write and at the end or on an error).
  A run is in the journal whole or not at all; ``kill -9`` loses only the runs still running
  and those queued and not yet fsync'd (they run again on resume), and every entry written
  before the kill stays readable, also after a power loss.
* The set: ``results.parquet`` with ``summary.csv``, ``summary.md`` and the figures
  (``sweep-*.png``) of a finished sweep, or ``residual.csv``, ``residual.md``,
  ``residual.png`` of a finished study. It is replaced as a whole (:func:`write_set`,
  :func:`adcc.output.replace_folder`: the journal, the series and the user's files are carried
  over). While a sweep runs, the folder keeps its earlier set for the first minute; then
  its set is the table of the runs done so far alone (written every minute or so, and when
  the sweep is interrupted); at the end, the full table with the summaries. The table's rows
  are in the sweep's own order (point, then controller), so a resumed sweep ends with the
  same table as one that ran through.

The journal stays (a rerun of a finished sweep skips every run); after the final set, entries
of runs that are no longer part of the sweep (an edited sweep file) are removed
(:func:`prune`), so the folder describes one sweep.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import queue
import tempfile
import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from adcc.output import fsync_path
from adcc.sweep.spec import SweepRun

if TYPE_CHECKING:
    import pandas as pd

JOURNAL = ".journal"
SERIES = "series"
RESULTS = "results.parquet"
#: The files of a sweep's or a study's set besides :data:`RESULTS` (with ``sweep-*.png``).
SET_FILES = (
    "summary.csv",
    "summary.md",
    "residual.csv",
    "residual.md",
    "residual.png",
    "report.html",
)
#: Rows a journal holds in memory, waiting for the disk, before :meth:`Journal.add` waits.
JOURNAL_DEPTH = 256
#: Statuses of a row: ``ok``, ``diverged`` (the run stopped early: a non-finite state, a speed
#: bound), ``refused`` (its setup could not be built: a value this point or controller does
#: not accept, an unreachable target, the coupling check), ``error`` (an unexpected exception
#: in the run, or its worker process died). A run may also report a status of its own, such as
#: ``implausible`` (a finished run that a real arm could not have made).
STATUSES = ("ok", "diverged", "stalled", "refused", "error")
#: Columns whose values measure the machine, not the run (they differ from run to run).
TIMING_COLUMNS = ("wall_time", "realtime_factor", "build_time")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Permissions of the files a sweep writes (those of an ordinary new file; mkstemp's are 0600).
FILE_MODE = 0o666 & ~_umask()


def atomic_write_bytes(path: Path, data: bytes, sync: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it and :func:`os.replace`
    (``sync``: the file fsync'd before it is moved in; the caller fsyncs the folder)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            if sync:
                fh.flush()
                os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class Journal:
    """The finished runs of a sweep in ``<out>/.journal/`` (one JSON file per run), written and
    fsync'd by a thread of its own.

    :meth:`add` queues a row (and its series); the thread writes what is queued, fsyncs each
    file, moves it in, and fsyncs the folders once per batch. A failed write is raised by the
    next :meth:`add`, :meth:`flush` or :meth:`close`. Use as a context manager (or call
    :meth:`close`): the rows queued are on the disk when it ends.

    Args:
        out: The sweep's output folder (created).
        depth: Rows queued before :meth:`add` waits for the disk.
    """

    def __init__(self, out: Path, depth: int = JOURNAL_DEPTH):
        self.out = Path(out)
        self.folder = self.out / JOURNAL
        self.folder.mkdir(parents=True, exist_ok=True)
        #: The journal files :meth:`load` found damaged (their runs are done again).
        self.damaged: list[str] = []
        for stale in self.folder.glob(".*.tmp"):  # a write interrupted by a kill
            stale.unlink(missing_ok=True)
        series = self.out / SERIES
        if series.is_dir():
            for stale in series.glob(".*.tmp"):
                stale.unlink(missing_ok=True)
        self._queue: queue.Queue = queue.Queue(maxsize=depth)
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc) -> None:
        self.close(raise_error=exc[0] is None)

    def load(self) -> dict[str, dict]:
        """The rows in the journal by point id; a row that is not one (:func:`valid_row`) is
        left out, so that its run is done again, and named in :attr:`damaged`."""
        rows = {}
        for path in sorted(self.folder.glob("*.json")):
            try:
                row = json.loads(path.read_text())
            except (OSError, ValueError):  # not JSON (writes are atomic: edited by hand)
                self.damaged.append(path.name)
                continue
            if valid_row(row, path.stem):
                rows[path.stem] = row
            else:  # damaged (edited, or from another version): the run is done again
                self.damaged.append(path.name)
        return rows

    def add(self, row: dict, series: dict | None = None, units: dict | None = None) -> None:
        """Queue one finished run for the journal (whole or not at all), with its series
        (``series/<point_id>.npz``, written before the row) and their units."""
        self._raise()
        text = json.dumps(row, allow_nan=True, default=_plain)
        if self._thread is None:
            self._thread = threading.Thread(target=self._write_all, name="adcc-journal",
                                            daemon=True)  # fmt: skip
            self._thread.start()
        self._queue.put((row["point_id"], text.encode(), series, units))

    def flush(self) -> None:
        """Wait until every row queued is on the disk (fsync'd)."""
        if self._thread is not None:
            self._queue.join()
        self._raise()

    def close(self, raise_error: bool = True) -> None:
        """Flush and end the writer thread (``raise_error``: raise a failed write)."""
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
        if raise_error:
            self._raise()

    def _raise(self) -> None:
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    def _write_all(self) -> None:
        """The writer thread: batches of what is queued, each file fsync'd, then its folders."""
        while True:
            batch = [self._queue.get()]
            with contextlib.suppress(queue.Empty):
                while len(batch) < 64:
                    batch.append(self._queue.get_nowait())
            try:
                folders: set[Path] = set()
                for item in batch:
                    if item is not None and self._error is None:
                        self._write(item, folders)
                for folder in sorted(folders, key=lambda p: -len(p.parts)):
                    fsync_path(folder)
            except BaseException as err:  # raised in the caller's thread
                self._error = err
            finally:
                for _ in batch:
                    self._queue.task_done()
            if any(item is None for item in batch):
                return

    def _write(self, item, folders: set[Path]) -> None:
        point_id, text, series, units = item
        if series is not None:
            import numpy as np

            folder = self.out / SERIES
            if not folder.is_dir():
                folder.mkdir()
                folders.add(self.out)
            buf = io.BytesIO()
            np.savez(buf, **series)
            atomic_write_bytes(folder / f"{point_id}.npz", buf.getvalue(), sync=True)
            if units is not None and not (folder / "units.json").exists():
                data = (json.dumps(units, indent=2, ensure_ascii=False) + "\n").encode()
                atomic_write_bytes(folder / "units.json", data, sync=True)
            folders.add(folder)
        atomic_write_bytes(self.folder / f"{point_id}.json", text, sync=True)
        folders.add(self.folder)

    def prune(self, keep: set[str]) -> None:
        """Remove the entries (and kept series) of runs that are not in ``keep``."""
        prune(self.out, keep)


def check_store(out: str | Path) -> None:
    """Refuse an output folder whose store entries are of the wrong kind (a folder named
    results.parquet, a file named series or .journal), before the first run."""
    from adcc.exceptions import ConfigError

    out = Path(out)
    for name, folder in ((RESULTS, False), (JOURNAL, True), (SERIES, True)):
        path = out / name
        if path.exists() and path.is_dir() != folder:
            kind, other = ("folder", "file") if folder else ("file", "folder")
            raise ConfigError("--out", str(out), f"a folder whose {name} is a {kind} or absent "
                              f"(it is a {other})", hint="remove it or choose another "
                              "--out")  # fmt: skip


#: Bytes per recorded sample and joint of a kept series, and per sample besides (the record's
#: arrays and the parts' signals, float64): 10 s of the UR5 at 1 kHz, about 12 MiB.
SERIES_BYTES_PER_JOINT, SERIES_BYTES_BASE = 160, 200


def series_bytes(scenario: dict, joints: int) -> int:
    """About how many bytes the kept series of one run take (``--keep-timeseries``)."""
    task, sim = scenario.get("task") or {}, scenario.get("simulation") or {}
    approach = task.get("approach") or {}
    duration = float(task.get("duration", 0.0))
    if approach.get("speed"):
        duration += float(approach.get("height", 0.0)) / float(approach["speed"])
    samples = duration * float(sim.get("control_rate") or 1000.0)
    return int(samples * (SERIES_BYTES_PER_JOINT * joints + SERIES_BYTES_BASE))


def check_series_space(out: str | Path, sizes: list[int]) -> None:
    """Refuse ``--keep-timeseries`` when the series of the runs (``sizes`` [bytes], about)
    would not fit on the disk of ``out``, before the first run."""
    import shutil

    from adcc.exceptions import ConfigError

    need = sum(sizes)
    where = Path(out)
    while not where.exists() and where != where.parent:
        where = where.parent
    free = shutil.disk_usage(where).free
    if need > free:
        raise ConfigError("--keep-timeseries", f"about {need / 1e9:.3g} GB of series for "
                          f"{len(sizes):,} runs", f"at most the {free / 1e9:.3g} GB free on "
                          f"{where}", hint="keep the series of fewer runs, or drop "
                          "--keep-timeseries")  # fmt: skip


def _number_or_none(value: Any) -> bool:
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def valid_row(row: Any, point_id: str) -> bool:
    """Whether a journal entry is a finished run's row: a mapping with its ``point_id``, a
    ``controller`` and a ``status`` (text), a text ``message`` if any, ``metrics`` a mapping of
    names to numbers (or null) if any, and a number ``build_time`` if any."""
    if not isinstance(row, dict) or row.get("point_id") != point_id:
        return False
    if not isinstance(row.get("controller"), str) or not isinstance(row.get("status"), str):
        return False
    if not isinstance(row.get("message", ""), str):
        return False
    metrics = row.get("metrics", {})
    if not isinstance(metrics, dict) or not all(
        isinstance(k, str) and _number_or_none(v) for k, v in metrics.items()
    ):
        return False
    return _number_or_none(row.get("build_time"))


def _plain(obj):
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)


def _param_cell(value: Any) -> Any:
    """A swept value as a table cell: numbers and strings as they are, others as JSON."""
    if value is None or isinstance(value, str | bool | int | float):
        return value
    return json.dumps(value, sort_keys=True, default=str)


def _param_column(values: list) -> list:
    """One dtype per column: numbers (int or float), strings, or JSON text for a mix."""
    cells = [_param_cell(v) for v in values]
    kinds = {type(c) for c in cells if c is not None}
    if kinds <= {int} or kinds <= {float} or kinds <= {str} or kinds <= {bool}:
        return cells
    if kinds <= {int, float}:
        return [None if c is None else float(c) for c in cells]
    return [None if c is None else json.dumps(c) if not isinstance(c, str) else c
            for c in cells]  # fmt: skip


def metric_columns(rows: list[dict]) -> list[str]:
    """The metric columns: :data:`adcc.metrics.METRIC_NAMES`, then any other metric a row has
    (``force_residual_predicted``), sorted."""
    from adcc.metrics import METRIC_NAMES  # (numba's import: not for the pool's start)

    extra = sorted({k for r in rows for k in r.get("metrics", {})} - set(METRIC_NAMES))
    return [*METRIC_NAMES, *extra]


def build_table(
    runs: list[SweepRun], rows: dict[str, dict], fields: list[str], random: bool
) -> pd.DataFrame:
    """The results table (a pandas DataFrame) of the finished runs, in the sweep's order.

    Columns: ``point_id``, ``point``, ``sample`` (with random draws), ``controller``, the swept
    fields (dotted names), ``status``, ``message``, every metric, ``build_time`` [s] (building
    the run: the robot, the identification, the planning, the checks).
    """
    import pandas as pd

    done = [r for r in runs if r.run_id in rows]
    found = [rows[r.run_id] for r in done]
    metrics = metric_columns(found)
    table: dict[str, list] = {"point_id": [r.run_id for r in done],
                              "point": [r.point for r in done]}  # fmt: skip
    if random:
        table["sample"] = [r.sample for r in done]
    table["controller"] = [r.controller for r in done]
    for name in fields:
        table[name] = _param_column([r.params.get(name) for r in done])
    table["status"] = [row["status"] for row in found]
    table["message"] = [row.get("message", "") for row in found]
    for name in metrics:
        table[name] = [_float(row.get("metrics", {}).get(name)) for row in found]
    table["build_time"] = [_float(row.get("build_time")) for row in found]
    df = pd.DataFrame(table)
    for name in ("point", "sample"):
        if name in df:
            df[name] = df[name].astype("int64")
    for name in (*metrics, "build_time"):
        df[name] = df[name].astype("float64")
    return df


def _float(value) -> float:
    if value is None:
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def set_names(folder: Path) -> set[str]:
    """The entries of a sweep folder that belong to its set (:data:`RESULTS`,
    :data:`SET_FILES`, ``sweep-*.png``); the others are carried over to the next set."""
    if not Path(folder).is_dir():
        return set()
    return {n for n in os.listdir(folder) if n == RESULTS or n in SET_FILES
            or (n.startswith("sweep-") and n.endswith(".png"))}  # fmt: skip


def write_set(
    out: Path,
    table: pd.DataFrame | None = None,
    fill: Callable[[Path], Iterable[str]] | None = None,
    journal: Journal | None = None,
) -> list[str]:
    """Replace the folder's set as a whole (:func:`adcc.output.replace_folder`) by
    ``results.parquet`` of ``table`` (unless None) and what ``fill`` writes into the new folder
    (its names returned); the journal (flushed first: nothing is written into the folder
    during the swap), the series and the user's files are carried over.

    Returns:
        The names written, ``results.parquet`` first.
    """
    from adcc.output import replace_folder

    if journal is not None:
        journal.flush()

    def write(tmp: Path) -> list[str]:
        names = []
        if table is not None:
            table.to_parquet(tmp / RESULTS, index=False)
            names.append(RESULTS)
        if fill is not None:
            names += list(fill(tmp))
        return names

    return replace_folder(out, write, set_names)


def write_table(df: pd.DataFrame, out: Path, journal: Journal | None = None) -> Path:
    """Write ``results.parquet`` alone as the folder's set (the table of a sweep still running;
    the summaries of an earlier sweep go with the old set)."""
    write_set(Path(out), df, journal=journal)
    return Path(out) / RESULTS


def prune(out: Path, keep: set[str]) -> None:
    """Remove the journal entries and series of runs not in ``keep`` (after the final set; a
    folder without a journal is left as it is)."""
    for folder, suffix in ((Path(out) / JOURNAL, ".json"), (Path(out) / SERIES, ".npz")):
        if folder.is_dir():
            for path in folder.glob(f"*{suffix}"):
                if path.stem not in keep:
                    path.unlink(missing_ok=True)


def read_table(out: str | Path) -> pd.DataFrame:
    """``results.parquet`` of a sweep folder as a pandas DataFrame."""
    import pandas as pd

    return pd.read_parquet(Path(out) / RESULTS)

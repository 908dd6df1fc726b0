"""The results store of a sweep: a journal of finished runs and the table ``results.parquet``.

Each finished run is one small JSON file ``.journal/<point_id>.json`` in the output folder,
written beside its place and moved in with :func:`os.replace`: a run is in the journal whole or
not at all, and a sweep killed at any moment (``kill -9``) loses only the runs that were still
running. The table is made from the journal (:func:`build_table`) and written atomically as
``results.parquet`` on start (a resumed sweep), every minute or so while running, and at the
end; its rows are in the sweep's own order (point, then controller), so a resumed sweep ends
with the same table as one that ran through. The journal stays (a rerun of a finished sweep
skips every run); at the end, entries of runs that are no longer part of the sweep (an edited
sweep file) are removed, so the folder describes one sweep.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from adcc.sweep.spec import SweepRun

if TYPE_CHECKING:
    import pandas as pd

JOURNAL = ".journal"
SERIES = "series"
RESULTS = "results.parquet"
#: Statuses of a row: ``ok``, ``diverged`` (the run stopped early: a non-finite state, a speed
#: bound), ``refused`` (its setup could not be built: a value this point or controller does
#: not accept, an unreachable target, the coupling check), ``error`` (an unexpected exception
#: in the run, or its worker process died). A run may also report a status of its own, such as
#: ``implausible`` (a finished run that a real arm could not have made).
STATUSES = ("ok", "diverged", "refused", "error")
#: Columns whose values measure the machine, not the run (they differ from run to run).
TIMING_COLUMNS = ("wall_time", "realtime_factor", "build_time")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Permissions of the files a sweep writes (those of an ordinary new file; mkstemp's are 0600).
FILE_MODE = 0o666 & ~_umask()


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it and :func:`os.replace`."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class Journal:
    """The finished runs of a sweep in ``<out>/.journal/`` (one JSON file per run).

    Args:
        out: The sweep's output folder (created).
    """

    def __init__(self, out: Path):
        self.out = Path(out)
        self.folder = self.out / JOURNAL
        self.folder.mkdir(parents=True, exist_ok=True)
        for stale in self.folder.glob(".*.tmp"):  # a write interrupted by a kill
            stale.unlink(missing_ok=True)

    def load(self) -> dict[str, dict]:
        """The rows in the journal by point id."""
        rows = {}
        for path in sorted(self.folder.glob("*.json")):
            try:
                row = json.loads(path.read_text())
            except (OSError, ValueError):  # pragma: no cover - writes are atomic
                continue
            if isinstance(row, dict) and row.get("point_id") == path.stem:
                rows[path.stem] = row
        return rows

    def add(self, row: dict) -> None:
        """Journal one finished run (whole or not at all)."""
        text = json.dumps(row, allow_nan=True, default=_plain)
        atomic_write_bytes(self.folder / f"{row['point_id']}.json", text.encode())

    def prune(self, keep: set[str]) -> None:
        """Remove the entries (and kept series) of runs that are not in ``keep``."""
        for path in self.folder.glob("*.json"):
            if path.stem not in keep:
                path.unlink(missing_ok=True)
        series = self.out / SERIES
        if series.is_dir():
            for path in series.glob("*.npz"):
                if path.stem not in keep:
                    path.unlink(missing_ok=True)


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


def write_table(df: pd.DataFrame, out: Path) -> Path:
    """Write ``results.parquet`` atomically (temporary file beside it, then os.replace)."""
    path = Path(out) / RESULTS
    fd, tmp = tempfile.mkstemp(prefix=f".{RESULTS}.", suffix=".tmp", dir=out)
    os.close(fd)
    try:
        df.to_parquet(tmp, index=False)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_table(out: str | Path) -> pd.DataFrame:
    """``results.parquet`` of a sweep folder as a pandas DataFrame."""
    import pandas as pd

    return pd.read_parquet(Path(out) / RESULTS)

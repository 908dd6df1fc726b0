"""``adcc sweep``: a scenario over a grid and Monte Carlo draws, resumable, on all cores.

* :mod:`adcc.sweep.spec`: the sweep file, dotted-field overrides (``--set``), the points and
  their stable ids; every point validated before any run.
* :mod:`adcc.sweep.execute`: one run in a worker, the local process pool, Dask, progress.
* :mod:`adcc.sweep.store`: the journal of finished runs and ``results.parquet``.
* :mod:`adcc.sweep.summary`: ``summary.csv``, ``summary.md`` and the figures.

Library use::

    from adcc.sweep import load_sweep, run_sweep
    table = run_sweep("study.yaml", "runs/study", workers=2)   # a pandas DataFrame
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from adcc.sweep.spec import (
    SweepRun,
    SweepSpec,
    apply_overrides,
    check_builds,
    expand,
    first_runs,
    load_sweep,
    parse_assignment,
    parse_sweep,
    run_id,
    set_field,
)
from adcc.sweep.store import RESULTS, STATUSES, TIMING_COLUMNS, read_table

if TYPE_CHECKING:
    from adcc.sweep.execute import LocalPool, Progress

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes:
        table: The results table (pandas DataFrame, as in ``results.parquet``).
        ran: Runs that were run now (the others were in the journal already).
        written: Paths of the summary files and figures.
    """

    table: pd.DataFrame
    ran: int
    written: list[Path]


def joints_of(scenario: dict) -> int:
    """The joints of a scenario mapping's arm (for the series' size; 7 for a URDF or a model
    that does not load: an upper bound of the registry's)."""
    from adcc.robots import load_robot

    robot = scenario.get("robot") or {}
    try:
        return int(load_robot(robot["model"]).nq) if robot.get("model") else 7
    except Exception:  # a URDF or an unknown model: an upper bound for the estimate
        return 7


def run_sweep(
    sweep: SweepSpec | str | Path,
    out: str | Path,
    workers: int | None = None,
    client: Any = None,
    keep_series: bool = False,
    plots: bool = True,
    progress: Callable[[int, int], Progress] | None = None,
    runs: list[SweepRun] | None = None,
    announce: Callable[[str], object] | None = None,
    pool: LocalPool | None = None,
) -> SweepResult:
    """Run a sweep (what the folder's journal does not hold yet) and write its summaries.

    Args:
        sweep: A sweep file or its :class:`SweepSpec`.
        out: The output folder.
        workers: Local worker processes (default: the cores); ignored with ``client``.
        client: A ``distributed.Client``: run on its cluster instead of the local pool.
        keep_series: Keep each run's time series (``series/<point_id>.npz``).
        plots: Write the figures.
        progress: Called with (runs done before, total); returns a
            :class:`~adcc.sweep.execute.SweepProgress`.
        runs: The expanded runs (default: :func:`expand` of the spec).
        announce: Called with a line before a long step that reports no progress of its own
            (the summaries and figures: several seconds for a few dozen runs).
        pool: Local workers started ahead (:class:`~adcc.sweep.execute.LocalPool`), used
            instead of new ones (without ``client``), and closed once the runs are done.

    Raises:
        ConfigError: a bad sweep file or point (before anything is run or written).
    """
    from adcc.sweep.execute import execute
    from adcc.sweep.summary import write_summary

    spec = sweep if isinstance(sweep, SweepSpec) else load_sweep(sweep)
    runs = expand(spec) if runs is None else runs
    if keep_series:  # the series must fit on the disk, known before the first run
        from adcc.sweep.store import check_series_space, series_bytes

        joints = joints_of(runs[0].scenario) if runs else 7
        check_series_space(out, [series_bytes(r.scenario, joints) for r in runs])
    table, ran = execute(runs, Path(out), spec.fields, bool(spec.draws), workers=workers,
                         client=client, keep_series=keep_series, progress=progress,
                         pool=pool, announce=announce)  # fmt: skip
    if pool is not None:  # the runs are done: the workers need not wait for the figures
        pool.close()
    if announce is not None:
        announce("writing the summaries" + (" and figures" if plots else ""))
    written = write_summary(table, spec, out, plots=plots)
    return SweepResult(table, ran, written)


__all__ = [
    "RESULTS",
    "STATUSES",
    "TIMING_COLUMNS",
    "SweepResult",
    "SweepRun",
    "SweepSpec",
    "apply_overrides",
    "check_builds",
    "expand",
    "first_runs",
    "joints_of",
    "load_sweep",
    "parse_assignment",
    "parse_sweep",
    "read_table",
    "run_id",
    "run_sweep",
    "set_field",
]

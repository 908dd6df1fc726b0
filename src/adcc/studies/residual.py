"""Study of the residual force error of Theorem 3.2 over a grid of k_f and λ_f: a sweep.

For the ``paper`` generator, f_n − f_nd → −f_nd λ_f / (λ_f + κ_f k_f) when the servos track the
scheduled depth exactly (docs/derivation.md §10). This study is an ``adcc sweep`` with a fixed
grid: the scenario (unknown stiffness, ``paper`` variant forced) for every (k_f, λ_f), run on
the sweep's worker pool with its journal (an interrupted study resumes) and its
``results.parquet``. The simulated steady error is the run's metric ``force_final_bias`` (mean
f_n − f_nd over the last 10 %), the closed form its ``force_residual_predicted``; the study's
own summary is ``residual.csv``, ``residual.md`` and ``residual.png``.
"""

from __future__ import annotations

import csv
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike

from adcc.exceptions import ConfigError
from adcc.planning import predicted_residual
from adcc.scenario import Scenario, build_setup, parse_scenario

if TYPE_CHECKING:
    from adcc.sweep.spec import SweepRun, SweepSpec

if TYPE_CHECKING:
    import pandas as pd

    from adcc.planning import UnknownStiffnessPlanner

#: The swept fields of the study (the columns of its results.parquet).
STIFFNESS_FIELD = "surface.stiffness"
LAMBDA_FIELD = "controller.generator.lambda_f"


@dataclass(frozen=True)
class ResidualStudy:
    """Result of :func:`run_residual_study`.

    Attributes:
        scenario: Name of the base scenario.
        stiffness: k_f values, shape (K,) [N/m].
        lambda_f: λ_f values, shape (L,) [1/s].
        gain: κ_f [m/(N·s)].
        f_nd: Wanted force at the end of the runs [N].
        simulated: Mean f_n − f_nd over the last 10 % of each run, shape (K, L) [N] (NaN for
            a run that did not finish: diverged, refused).
        predicted: Closed form −f_nd λ_f / (λ_f + κ_f k_f), shape (K, L) [N].
        mode: Simulation mode of the runs.
        status: Status of each run (``ok``, ``diverged``, ...), shape (K, L).
        table: The sweep's results table (pandas DataFrame, as in ``results.parquet``).
    """

    scenario: str
    stiffness: np.ndarray
    lambda_f: np.ndarray
    gain: float
    f_nd: float
    simulated: np.ndarray
    predicted: np.ndarray
    mode: str
    status: np.ndarray
    table: pd.DataFrame | None = None

    @property
    def relative_error(self) -> np.ndarray:
        """|simulated − predicted| / |predicted|, shape (K, L)."""
        return np.abs(self.simulated - self.predicted) / np.abs(self.predicted)


def _base(scn: Scenario, duration: float | None) -> dict:
    """The study's base scenario mapping: unknown stiffness, the ``paper`` generator."""
    data = scn.model_dump(by_alias=True)
    data["surface"].pop("stiffness_patch", None)
    gen = dict(data["controller"].get("generator") or {})
    gen.update(variant="paper")
    data["controller"]["generator"] = {k: v for k, v in gen.items() if v is not None}
    data["controller"]["stiffness"] = "unknown"
    if duration is not None:
        if not (np.isfinite(duration) and duration > 0):
            raise ConfigError("--duration", duration, "a number > 0 [s]")
        data["task"]["duration"] = duration
    return data


def residual_sweep(
    scn: Scenario, stiffness: ArrayLike, lambda_f: ArrayLike, duration: float | None = None
) -> tuple[SweepSpec, list[SweepRun]]:
    """The study as a sweep: its :class:`~adcc.sweep.SweepSpec` and its expanded runs.

    Raises:
        ConfigError: a bad grid value (``--stiffness``, ``--lambda-f``, ``--duration``) or a
            point that is not a valid scenario.
    """
    from adcc.sweep import SweepSpec, expand
    from adcc.sweep.spec import check_budget

    ks = np.asarray(stiffness, dtype=float)
    ls = np.asarray(lambda_f, dtype=float)
    if ks.size == 0 or (ks <= 0).any() or not np.isfinite(ks).all():
        raise ConfigError("--stiffness", ks.tolist(), "one or more numbers > 0 [N/m]")
    if ls.size == 0 or (ls <= 0).any() or not np.isfinite(ls).all():
        raise ConfigError("--lambda-f", ls.tolist(), "one or more numbers > 0 [1/s]")
    if np.unique(ks).size != ks.size or np.unique(ls).size != ls.size:
        raise ConfigError("--stiffness/--lambda-f", [ks.tolist(), ls.tolist()],
                          "each value once")  # fmt: skip
    base = _base(scn, duration)
    grid = {STIFFNESS_FIELD: [float(k) for k in ks], LAMBDA_FIELD: [float(v) for v in ls]}
    spec = SweepSpec(Path(f"{scn.name}-residual.yaml"), Path(f"{scn.name}.yaml"), base, grid)
    check_budget(spec, "--stiffness/--lambda-f")
    return spec, expand(spec)


def run_residual_study(
    scn: Scenario,
    stiffness: ArrayLike,
    lambda_f: ArrayLike,
    duration: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    out: str | Path | None = None,
    workers: int | None = None,
) -> ResidualStudy:
    """Run the grid as a sweep and return the table.

    Args:
        scn: Base scenario (its generator gain is kept; variant forced to ``paper``).
        stiffness: k_f values [N/m].
        lambda_f: λ_f values [1/s].
        duration: Override of task.duration [s] (long enough to reach steady state).
        progress: Called with (runs done, runs total) as runs finish.
        out: The sweep's folder (its journal: a rerun resumes; :func:`write_residual_study`
            writes results.parquet with the study's files). Default: a temporary folder,
            removed at the end.
        workers: Local worker processes (default: the cores, at most one per run).
    """
    from adcc.sweep.execute import execute

    spec, runs = residual_sweep(scn, stiffness, lambda_f, duration)
    ks = np.asarray(spec.grid[STIFFNESS_FIELD])
    ls = np.asarray(spec.grid[LAMBDA_FIELD])
    # κ_f and f_nd at the end: the same for every point (the design does not read k_f)
    first = build_setup(parse_scenario(runs[0].scenario))
    gain = float(cast("UnknownStiffnessPlanner", first.reference).generator.gain)
    f_nd = float(first.force.compute(first.scenario.task.duration))

    class _Count:  # the sweep's progress interface, reporting (done, total)
        def __init__(self, done: int, total: int):
            self.done, self.total = done, total

        def update(self, row: dict) -> None:
            self.done += 1
            if progress is not None:
                progress(self.done, self.total)

        def close(self) -> None:
            pass

    tmp = None
    if out is None:
        tmp = Path(tempfile.mkdtemp(prefix="adcc-residual-"))
    try:
        folder = Path(out) if out is not None else cast(Path, tmp)
        table, _ = execute(runs, folder, spec.fields, False, workers=workers,
                           progress=_Count)  # fmt: skip
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    sim = np.full((ks.size, ls.size), np.nan)
    status = np.empty((ks.size, ls.size), dtype=object)
    for _, row in table.iterrows():
        i = int(np.flatnonzero(ks == row[STIFFNESS_FIELD])[0])
        j = int(np.flatnonzero(ls == row[LAMBDA_FIELD])[0])
        status[i, j] = row["status"]
        if row["status"] in ("ok", "implausible"):  # a finished run has its steady error
            sim[i, j] = float(row["force_final_bias"])
    pred = np.array([[predicted_residual(f_nd, float(lam), gain, float(k)) for lam in ls]
                     for k in ks])  # fmt: skip
    return ResidualStudy(scn.name, ks, ls, gain, f_nd, sim, pred, scn.simulation.mode, status,
                         table)  # fmt: skip


def residual_figure(study: ResidualStudy, status: np.ndarray | None = None) -> Any:
    """``residual.png``: |steady force error| against k_f, simulated (dots; hollow: a run that
    did not end ok) and the closed form (lines), one colour per λ_f; on the run figures'
    canvas (:func:`adcc.plots.new_figure`), its legend right of the axes. Save it with
    :func:`adcc.plots.save_figure` (margins fitted to its text).

    Args:
        study: The study.
        status: Each run's status (K, L) (default the study's; "" where not known).
    """
    from adcc.drawing import legend_outside
    from adcc.plots import new_figure

    if status is None:
        status = study.status if study.status is not None else \
            np.full(study.simulated.shape, "", dtype=object)  # fmt: skip
    fig = new_figure((8.0, 4.5))
    ax = fig.subplots()
    kk = np.geomspace(study.stiffness.min() / 2, study.stiffness.max() * 2, 200)
    for j, lam in enumerate(study.lambda_f):
        line = ax.semilogx(kk, [abs(predicted_residual(study.f_nd, lam, study.gain, k))
                                for k in kk], "-", lw=1)[0]  # fmt: skip
        ok = np.array([str(status[i, j]) in ("ok", "") for i in range(status.shape[0])])
        y = np.abs(study.simulated[:, j])
        ax.semilogx(study.stiffness[ok], y[ok], "o", color=line.get_color(),
                    label=f"λ_f = {lam:g} 1/s")  # fmt: skip
        if (~ok).any():  # runs that did not end ok: no measurement (hollow)
            ax.semilogx(study.stiffness[~ok], y[~ok], "o", mfc="none",
                        color=line.get_color())  # fmt: skip
    ax.set_xlabel("environment stiffness $k_f$ [N/m]")
    ax.set_ylabel("|steady force error| [N]")
    ax.set_title(f"{study.scenario}: simulated (dots; hollow: run not ok) vs closed form "
                 "(lines)", fontsize=9)  # fmt: skip
    legend_outside(ax)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def _write_page(study: ResidualStudy, status: np.ndarray, tmp: Path) -> str:
    """``report.html`` of the study: its table (``residual.csv``) and figure."""
    import pandas as pd

    from adcc.pages import frame_table, table_block, text_block, write_folder_page

    df = pd.read_csv(tmp / "residual.csv")
    bad = int(sum(str(s) not in ("ok", "") for s in np.ravel(status)))
    blocks = [
        text_block("Study", [f"Residual force error of the paper's generator, mode "
                   f"{study.mode}, κ_f = {study.gain:g} m/(N·s), f_nd = {study.f_nd:g} N; "
                   "closed form −f_nd λ_f / (λ_f + κ_f k_f)."]),
        table_block("Simulated against the closed form", frame_table(df, "residual")),
    ]  # fmt: skip
    links = ["residual.csv", "residual.md"]
    if study.table is not None:
        links.append("results.parquet")
    page = write_folder_page(tmp, f"Residual study: {study.scenario}",
                             "ok" if bad == 0 else f"{bad} runs not ok", blocks,
                             ["residual.png"], links)  # fmt: skip
    return page


def write_residual_study(study: ResidualStudy, out_dir: str | Path) -> list[Path]:
    """Write the study's set: results.parquet (its table, if it has one), residual.csv,
    residual.md and residual.png, replacing the folder's earlier set as a whole
    (:func:`adcc.sweep.store.write_set`: the old set or the new one, never a mix, even after a
    ``kill -9``; the journal and the user's files are kept). Then the journal entries of runs
    not in the table are removed.

    Returns:
        The paths of the three residual files.
    """
    from adcc.sweep.store import RESULTS, prune, write_set

    out = Path(out_dir)

    status = study.status
    if status is None:  # a study built by hand: its runs' statuses are not known
        status = np.full(study.simulated.shape, "", dtype=object)
    rows = [(k, lam, study.simulated[i, j], study.predicted[i, j], study.relative_error[i, j],
             str(status[i, j]))
            for i, k in enumerate(study.stiffness)
            for j, lam in enumerate(study.lambda_f)]  # fmt: skip

    def write_csv(path):
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["k_f [N/m]", "lambda_f [1/s]", "simulated [N]", "predicted [N]",
                        "relative error [-]", "status"])  # fmt: skip
            for row in rows:
                w.writerow([f"{row[0]:g}", f"{row[1]:g}", *[f"{x:.6g}" for x in row[2:5]],
                            row[5]])  # fmt: skip

    def write_md(path):
        lines = [
            f"# Residual force error of the paper's generator: {study.scenario}",
            "",
            f"Mode {study.mode}, κ_f = {study.gain:g} m/(N·s), f_nd = {study.f_nd:g} N; "
            "closed form −f_nd λ_f / (λ_f + κ_f k_f). A run whose status is not ok is no "
            "measurement of the steady error (an implausible run finished, but a real arm "
            "could not have made it: its message in results.parquet says why).",
            "",
            "| k_f [N/m] | λ_f [1/s] | simulated [N] | predicted [N] | relative error | status |",
            "|---|---|---|---|---|---|",
        ]
        for row in rows:
            lines.append(f"| {row[0]:g} | {row[1]:g} | {row[2]:.4g} | {row[3]:.4g} | "
                         f"{100 * row[4]:.2f} % | {row[5]} |")  # fmt: skip
        Path(path).write_text("\n".join(lines) + "\n")

    def fill(tmp: Path) -> list[str]:
        write_csv(tmp / "residual.csv")
        write_md(tmp / "residual.md")
        from adcc.plots import save_figure

        save_figure(residual_figure(study, status), tmp / "residual.png")
        page = _write_page(study, status, tmp)
        return ["residual.csv", "residual.md", "residual.png", page]

    names = write_set(out, study.table, fill)
    if study.table is not None:
        prune(out, set(study.table["point_id"]))
    return [out / name for name in names if name != RESULTS]

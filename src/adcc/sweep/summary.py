"""Summaries of a sweep: ``summary.csv``, ``summary.md`` and the figures.

Statistics are over the runs with status ``ok`` of each controller (a diverged run's metrics
describe a run cut short): the median, the 95th percentile towards the bad end
(``numpy.percentile``, linear interpolation) and the worst value. For most metrics the bad end
is the large one; for :data:`HIGHER_IS_BETTER` (``realtime_factor``) it is the small one (``p95``
is then the 5th percentile, ``worst`` the smallest); for :data:`SIGNED` (``force_final_bias``)
it is the large magnitude (``p95`` is the 95th percentile of |value|, ``worst`` the value of
largest magnitude, with its sign). NaN values are left out. The counts of each status are in
both files.

Figures (PNG, ``plots=True``):

* ``sweep-vs-<field>.png`` for each swept field with two or more values: every metric against
  that field, one colour per controller (dots: the runs; line: the median per grid value), on
  a log axis for a field drawn log-uniformly or spanning 20× or more;
* ``sweep-heatmap.png`` for a grid of exactly two fields: the median of the headline metrics
  (:data:`HEADLINE`) over each grid cell, one column per controller (a cell without an ok run
  is grey; on a grid of at most 64 cells every cell is labelled, with its value or, when grey,
  its runs' status; a metric with one value everywhere takes the colour map's middle);
* ``sweep-distributions.png`` with random draws: the empirical distribution (CDF) of every
  metric, one line per controller.

Every axis names its unit (:func:`adcc.metrics.unit_of`, :func:`field_unit`); fonts are
:data:`TICK_PT` and :data:`LABEL_PT` at least.

The figures leave out the metrics of the machine (wall time, real-time factor) and name, in
a line below the panels, the metrics that have one value in every ok run.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike

from adcc.metrics import unit_of
from adcc.sweep.store import STATUSES, TIMING_COLUMNS

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from adcc.sweep.spec import SweepSpec

#: Metrics where larger is better (their worst value is the smallest).
HIGHER_IS_BETTER = ("realtime_factor",)
#: Signed metrics, whose bad end is either sign (their worst value is the largest in magnitude).
SIGNED = ("force_final_bias",)
#: The metrics of the heat map.
HEADLINE = ("force_rms_error", "force_final_error", "force_peak", "position_rms_error")
#: Statistics of each metric, in the column order of ``summary.csv``.
STATS = ("median", "p95", "worst")
#: Figure names of a sweep folder start with this (earlier ones are replaced as a set).
FIGURE_PREFIX = "sweep-"
#: Font sizes of the sweep's figures [pt]: tick labels and cell values, axis labels and
#: legends, the figure's title, the note of the metrics left out.
TICK_PT, LABEL_PT, TITLE_PT, NOTE_PT = 8.0, 9.0, 11.0, 8.0
#: Pixels per inch of the sweep's figures.
SWEEP_DPI = 100


def metric_names(table: pd.DataFrame) -> list[str]:
    """The metric columns of a results table (between ``message`` and ``build_time``)."""
    cols = list(table.columns)
    return cols[cols.index("message") + 1 : cols.index("build_time")]


def statistics(values: ArrayLike, metric: str) -> dict[str, float]:
    """Median, 95th percentile and worst of one metric's values (NaN left out)."""
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return dict.fromkeys(STATS, math.nan)
    if metric in HIGHER_IS_BETTER:
        p95, worst = np.percentile(x, 5), np.min(x)
    elif metric in SIGNED:
        p95, worst = np.percentile(np.abs(x), 95), x[np.argmax(np.abs(x))]
    else:
        p95, worst = np.percentile(x, 95), np.max(x)
    return {"median": float(np.median(x)), "p95": float(p95), "worst": float(worst)}


def controllers_of(table: pd.DataFrame) -> list[str]:
    """The controllers of a table in their order of first appearance."""
    return list(dict.fromkeys(table["controller"]))


def summarize(table: pd.DataFrame) -> pd.DataFrame:
    """The summary table (pandas DataFrame): one row per controller, the counts of each
    status (``runs``, ``ok``, ``diverged``, ``refused``, ``error``, and any other status a run
    reported), then ``<metric>_median``, ``<metric>_p95``, ``<metric>_worst`` of each metric."""
    import pandas as pd

    metrics = metric_names(table)
    statuses = [*STATUSES, *sorted(set(table["status"]) - set(STATUSES))]
    rows = []
    for ctrl in controllers_of(table):
        part = table[table["controller"] == ctrl]
        row: dict[str, object] = {"controller": ctrl, "runs": len(part)}
        for s in statuses:
            row[s] = int((part["status"] == s).sum())
        ok = part[part["status"] == "ok"]
        for m in metrics:
            for stat, value in statistics(ok[m].to_numpy(), m).items():
                row[f"{m}_{stat}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def _num(value: float) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.4g}"


def _md_text(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def write_csv(summary: pd.DataFrame, path: Path) -> None:
    """``summary.csv``: the summary table, numbers with 6 significant digits."""
    summary.to_csv(path, index=False, float_format="%.6g")


def write_markdown(
    table: pd.DataFrame, summary: pd.DataFrame, spec: SweepSpec, path: Path, failures: int = 10
) -> None:
    """``summary.md``: what was swept, the counts, the statistics, the first failures."""
    from adcc.compare import unit_of

    metrics = metric_names(table)
    neutral = [m for m in metrics if m.endswith(".adapting_time")]
    ctrls = list(summary["controller"])
    statuses = [c for c in summary.columns[2:] if not any(c.startswith(f"{m}_") for m in metrics)]
    lines = [f"# Sweep {spec.name}", "",
             f"Base scenario `{spec.base_path.name}`; {len(table)} runs."]  # fmt: skip
    if spec.grid:
        lines.append("")
        lines.append("Grid: " + "; ".join(f"`{k}` ∈ {v}" for k, v in spec.grid.items()) + ".")
    if spec.draws:
        lines.append("")
        lines.append(
            f"Random draws ({spec.samples} samples per grid point, seed {spec.seed}): "
            + "; ".join(f"`{d.field}` ~ {d.describe()}" for d in spec.draws)
            + "."
        )
    lines += ["", "## Runs by status", "",
              "| controller | runs | " + " | ".join(statuses) + " |",
              "|---|" + "---|" * (len(statuses) + 1)]  # fmt: skip
    for _, row in summary.iterrows():
        cells = [str(int(row["runs"])), *[str(int(row[s])) for s in statuses]]
        lines.append(f"| {row['controller']} | " + " | ".join(cells) + " |")
    ends = ("The 95th percentile and the worst value are taken towards the bad end: the large "
            "values, the small ones for `realtime_factor`, the large magnitudes for the signed "
            "`force_final_bias` (its worst value keeps its sign)")  # fmt: skip
    if neutral:  # no bad end: the large values, said as such
        ends += ("; for the time an adaptation law was driven (`" + "`, `".join(neutral)
                 + "`), which is neither good nor bad, the large values")  # fmt: skip
    lines += ["", "## Metrics over the ok runs: median / 95th percentile / worst", "",
              ends + ". Runs that did not end ok (the counts above) are left out: a controller "
              "with many of them is worse than its numbers here.", "",
              "| metric | " + " | ".join(ctrls) + " |", "|---|" + "---|" * len(ctrls)]  # fmt: skip
    for m in metrics:
        unit = unit_of(m)
        name = f"{m} [{unit}]" if unit else m
        cells = [" / ".join(_num(row[f"{m}_{s}"]) for s in STATS) for _, row in summary.iterrows()]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    bad = table[table["status"] != "ok"]
    if len(bad):
        lines += ["", f"## Failed runs ({len(bad)}; the first {min(failures, len(bad))})", "",
                  "| point_id | point | controller | status | message |",
                  "|---|---|---|---|---|"]  # fmt: skip
        for _, row in bad.head(failures).iterrows():
            lines.append(f"| {row['point_id']} | {row['point']} | {row['controller']} | "
                         f"{row['status']} | {_md_text(row['message'])} |")  # fmt: skip
    Path(path).write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------------------ figures


def figure_name(field: str) -> str:
    """``sweep-vs-<field>.png`` with characters other than letters, digits, ``.``, ``_`` and
    ``-`` replaced by ``-``."""
    return f"{FIGURE_PREFIX}vs-{re.sub(r'[^A-Za-z0-9._-]', '-', field)}.png"


def _axis_values(series):
    """(x positions, tick labels or None, log scale?) of a parameter column."""
    values = list(series)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        x = np.asarray(values, dtype=float)
        pos = x[np.isfinite(x)]
        log = bool(pos.size and (pos > 0).all() and pos.max() / pos.min() >= 20)
        return x, None, log
    labels = list(dict.fromkeys(str(v) for v in values))
    index = {lab: i for i, lab in enumerate(labels)}
    return np.asarray([index[str(v)] for v in values], dtype=float), labels, False


def _plotted(table, ok) -> tuple[list[str], list[str]]:
    """(metrics to draw, ``name = value`` of those left out): a metric of the machine
    (:data:`~adcc.sweep.store.TIMING_COLUMNS`) is not a result of the sweep, and one with the
    same value in every ok run is said once instead of drawn flat."""
    drawn, flat = [], []
    for m in metric_names(table):
        if m in TIMING_COLUMNS:
            continue
        y = ok[m].to_numpy(dtype=float)
        defined = np.isfinite(y)
        y = y[defined]
        if y.size and np.all(y == y[0]):
            where = "" if defined.all() else f" (in the {y.size} of {defined.size} ok runs " \
                "that have it)"  # fmt: skip
            flat.append(f"{m} = {y[0]:.4g}{where}")
        else:
            drawn.append(m)
    return drawn, flat


def _note_flat(fig, flat: list[str]) -> None:
    if flat:
        fig.text(0.01, 0.005, "the same in every ok run: " + ", ".join(flat), fontsize=NOTE_PT,
                 ha="left", va="bottom", wrap=True)  # fmt: skip


def _grid(n: int) -> tuple[int, int]:
    cols = min(4, n)
    return math.ceil(n / cols), cols


def _schema_nodes(schema: dict, node: dict) -> list[dict]:
    """``node`` and what its ``$ref``, ``anyOf``, ``oneOf`` and ``allOf`` stand for."""
    out, todo = [], [node]
    while todo:
        n = todo.pop()
        out.append(n)
        if "$ref" in n:
            todo.append(schema["$defs"].get(n["$ref"].rsplit("/", 1)[-1], {}))
        for key in ("anyOf", "oneOf", "allOf"):
            todo += n.get(key, [])
    return out


def field_unit(field: str) -> str | None:
    """The unit of a scenario field (``surface.stiffness`` → ``N/m``): the first ``[unit]``
    of its description in the scenario's schema, where every part that has the field agrees
    on it; None for a field without one (a name, a choice) or not in the schema."""
    schema = _schema()
    nodes = [schema]
    for key in field.split("."):
        nodes = [n["properties"][key] for node in nodes for n in _schema_nodes(schema, node)
                 if key in n.get("properties", {})]  # fmt: skip
    units = set()
    for node in nodes:
        for n in _schema_nodes(schema, node):
            found = re.search(r"\[([^\[\]\s\d][^\[\]\s]*)\]", n.get("description", ""))
            if found:
                units.add(found.group(1))
    return units.pop() if len(units) == 1 else None


def _schema() -> dict:
    """The scenario's JSON schema (made once per process)."""
    global _SCHEMA
    if _SCHEMA is None:
        from adcc.scenario import scenario_json_schema

        _SCHEMA = scenario_json_schema()
    return _SCHEMA


_SCHEMA: dict | None = None


def _with_unit(name: str, unit: str | None) -> str:
    """``name [unit]``, or the name alone without a unit."""
    return f"{name} [{unit}]" if unit else name


def versus_figure(table: pd.DataFrame, field: str, is_grid: bool, log_draw: bool = False) -> Figure:
    """Every metric against one swept field (ok runs), one colour per controller; a log axis
    for a field drawn log-uniformly (``log_draw``) or spanning 20× or more. Each panel's
    axes say the field's and the metric's units (:func:`field_unit`, :func:`unit_of`)."""
    from adcc.plots import new_figure

    ok = table[table["status"] == "ok"]
    metrics, flat = _plotted(table, ok)
    if not metrics:
        metrics = metric_names(table)[:1]
    rows, cols = _grid(len(metrics))
    fig = new_figure((3.9 * cols + 1.6, 3.0 * rows + 0.6), dpi=SWEEP_DPI)
    axes = fig.subplots(rows, cols, squeeze=False)
    x_all, labels, log = _axis_values(table[field])
    log = log or (log_draw and labels is None)
    xlabel = _with_unit(field, None if labels is not None else field_unit(field))
    for ax, m in zip(axes.flat, metrics, strict=False):
        for c, ctrl in enumerate(controllers_of(table)):
            part = ok[ok["controller"] == ctrl]
            if not len(part):
                continue
            x = x_all[part.index.to_numpy()]
            y = part[m].to_numpy(dtype=float)
            color = f"C{c}"
            ax.plot(x, y, ".", color=color, alpha=0.35 if not is_grid else 0.6, ms=4,
                    label=ctrl)  # fmt: skip
            if is_grid:
                xs = np.unique(x[np.isfinite(x)])
                med = [np.nanmedian(y[x == v]) if np.isfinite(y[x == v]).any() else np.nan
                       for v in xs]  # fmt: skip
                ax.plot(xs, med, "-", color=color, lw=1.2)
        ax.set_ylabel(_with_unit(m, unit_of(m)), fontsize=LABEL_PT)
        ax.set_xlabel(xlabel, fontsize=LABEL_PT)
        ax.tick_params(labelsize=TICK_PT)
        if log:
            from matplotlib import ticker

            ax.set_xscale("log")
            ax.xaxis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
            ax.xaxis.set_minor_formatter(ticker.NullFormatter())
        if labels is not None:
            ax.set_xticks(range(len(labels)), labels, rotation=30, fontsize=TICK_PT)
        elif not log:
            ax.locator_params(axis="x", nbins=5)  # 8 pt labels side by side
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(metrics) :]:
        ax.axis("off")
    handles, names = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, names, loc="upper right", fontsize=LABEL_PT)
    fig.suptitle(f"metrics vs {field} (ok runs)", fontsize=TITLE_PT)
    fig.set_layout_engine("tight", rect=(0, 0.04, _legend_edge(fig), 0.96))
    _note_flat(fig, flat)
    return fig


def _legend_edge(fig) -> float:
    """Right edge of the panels (figure fraction) that leaves room for the figure's legend."""
    width = fig.get_size_inches()[0]
    return 1.0 - 1.6 / width if fig.legends else 1.0


def plot_versus(
    table: pd.DataFrame, field: str, is_grid: bool, path: Path, log_draw: bool = False
) -> None:
    """Write :func:`versus_figure` to ``path``."""
    from adcc.plots import save_figure

    save_figure(versus_figure(table, field, is_grid, log_draw), path)


def _label(value) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def _cell_grids(ok, ctrls, metric, xs, ys) -> list[np.ndarray]:
    """Per controller, the median of ``metric`` over each (y, x) cell (NaN: no ok run)."""
    grids = []
    for ctrl in ctrls:
        part = ok[ok["controller"] == ctrl]
        z = np.full((len(ys), len(xs)), np.nan)
        for a, xv in enumerate(xs):
            for b, yv in enumerate(ys):
                cell = part[(part["_x"] == xv) & (part["_y"] == yv)][metric].to_numpy(dtype=float)
                if np.isfinite(cell).any():
                    z[b, a] = np.nanmedian(cell)
        grids.append(z)
    return grids


def heatmap_figure(table: pd.DataFrame, fields: list[str]) -> Figure:
    """Median of the headline metrics over each cell of a two-field grid, per controller
    (the axes and colour bars with their units)."""
    import matplotlib

    from adcc.plots import new_figure

    fx, fy = fields
    metrics = [m for m in HEADLINE if m in table.columns]
    ctrls = controllers_of(table)
    keys = table.assign(_x=table[fx].map(_label), _y=table[fy].map(_label))
    ok = keys[keys["status"] == "ok"]
    xs = list(dict.fromkeys(keys["_x"]))
    ys = list(dict.fromkeys(keys["_y"]))
    fig = new_figure((3.9 * len(ctrls) + 1.6, 3.2 * len(metrics)), dpi=SWEEP_DPI,
                     layout="constrained")  # fmt: skip
    axes = fig.subplots(len(metrics), len(ctrls), squeeze=False)
    # what a cell without an ok run shows instead of a value: its runs' status
    status = {}
    for ctrl in ctrls:
        runs = keys[keys["controller"] == ctrl]
        for (xv, yv), cell in runs.groupby(["_x", "_y"], sort=False):
            bad = cell["status"][cell["status"] != "ok"]
            status[ctrl, xv, yv] = bad.mode().iloc[0] if len(bad) else "—"
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")  # no ok run: grey, named
    xlabel, ylabel = (_with_unit(f, field_unit(f)) for f in (fx, fy))
    for i, m in enumerate(metrics):
        grids = _cell_grids(ok, ctrls, m, xs, ys)
        finite = np.concatenate([g[np.isfinite(g)] for g in grids] + [np.zeros(0)])
        lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
        if hi <= lo:  # one value everywhere: the middle of the colour map in every panel
            pad = 0.5 * max(abs(lo), 1e-12)
            lo, hi = lo - pad, hi + pad
        for j, ctrl in enumerate(ctrls):
            ax = axes[i, j]
            im = ax.imshow(np.ma.masked_invalid(grids[j]), origin="lower", aspect="auto",
                           vmin=lo, vmax=hi, cmap=cmap)  # fmt: skip
            ax.set_xticks(range(len(xs)), xs, fontsize=TICK_PT)
            ax.set_yticks(range(len(ys)), ys, fontsize=TICK_PT)
            if len(xs) * len(ys) <= 64:
                for a in range(len(xs)):
                    for b in range(len(ys)):
                        v = grids[j][b, a]
                        if not np.isfinite(v):
                            ax.text(a, b, status.get((ctrl, xs[a], ys[b]), "—"), ha="center",
                                    va="center", fontsize=TICK_PT, color="k")  # fmt: skip
                            continue
                        light = hi > lo and (v - lo) / (hi - lo) > 0.6
                        ax.text(a, b, f"{v:.3g}", ha="center", va="center", fontsize=TICK_PT,
                                color="k" if light else "w")  # fmt: skip
            ax.set_title(f"{ctrl}: {m}", fontsize=LABEL_PT)
            ax.set_xlabel(xlabel, fontsize=LABEL_PT)
            ax.set_ylabel(ylabel, fontsize=LABEL_PT)
        bar = fig.colorbar(im, ax=list(axes[i]), shrink=0.8)
        bar.ax.tick_params(labelsize=TICK_PT)
        bar.set_label(_with_unit(m, unit_of(m)), fontsize=LABEL_PT)
        bar.formatter.set_useOffset(False)  # a ScalarFormatter
    return fig


def plot_heatmap(table: pd.DataFrame, fields: list[str], path: Path) -> None:
    """Write :func:`heatmap_figure` to ``path``."""
    from adcc.plots import save_figure

    save_figure(heatmap_figure(table, fields), path)


def distributions_figure(table: pd.DataFrame) -> Figure:
    """Empirical CDF of every metric over the ok runs, one line per controller (the metric
    with its unit on the horizontal axis)."""
    from adcc.plots import new_figure

    ok = table[table["status"] == "ok"]
    metrics, flat = _plotted(table, ok)
    if not metrics:
        metrics = metric_names(table)[:1]
    rows, cols = _grid(len(metrics))
    fig = new_figure((3.9 * cols + 1.6, 3.0 * rows + 0.6), dpi=SWEEP_DPI)
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, m in zip(axes.flat, metrics, strict=False):
        for c, ctrl in enumerate(controllers_of(table)):
            runs = table[table["controller"] == ctrl]
            y = np.sort(ok[ok["controller"] == ctrl][m].to_numpy(dtype=float))
            y = y[np.isfinite(y)]
            if y.size:
                failed = int((runs["status"] != "ok").sum())
                label = ctrl + (f" ({failed} runs not ok)" if failed else "")
                ax.step(y, np.arange(1, y.size + 1) / y.size, where="post", color=f"C{c}",
                        label=label)  # fmt: skip
        ax.set_xlabel(_with_unit(m, unit_of(m)), fontsize=LABEL_PT)
        ax.set_ylabel("fraction of runs [-]", fontsize=LABEL_PT)
        ax.set_ylim(0, 1.02)
        ax.locator_params(axis="x", nbins=5)  # 8 pt labels side by side
        ax.tick_params(labelsize=TICK_PT)
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(metrics) :]:
        ax.axis("off")
    handles, names = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, names, loc="upper right", fontsize=LABEL_PT)
    fig.suptitle("distributions over the random draws (ok runs; fraction of runs ≤ value)",
                 fontsize=TITLE_PT)  # fmt: skip
    fig.set_layout_engine("tight", rect=(0, 0.04, _legend_edge(fig), 0.96))
    _note_flat(fig, flat)
    return fig


def plot_distributions(table: pd.DataFrame, path: Path) -> None:
    """Write :func:`distributions_figure` to ``path``."""
    from adcc.plots import save_figure

    save_figure(distributions_figure(table), path)


def plot_sweep(table: pd.DataFrame, spec: SweepSpec, folder: Path) -> list[str]:
    """Write the figures of a sweep into ``folder``; returns their names."""
    return [name for name, _ in _sweep_figures(table, spec, folder, save=True)]


def build_sweep_figures(table: pd.DataFrame, spec: SweepSpec) -> list[tuple[str, object]]:
    """The figures of a sweep, not yet saved: ``[(file name, matplotlib Figure)]``."""
    return _sweep_figures(table, spec)


def _sweep_figures(table, spec, folder: Path | None = None, save: bool = False) -> list:
    """The sweep's figures (each saved into ``folder`` as soon as drawn with ``save``)."""
    from adcc.plots import save_figure

    table = table.reset_index(drop=True)
    out = []

    def add(name, fig):
        if save:
            save_figure(fig, cast("Path", folder) / name)
            fig = None  # let it go
        out.append((name, fig))

    for name in spec.fields:
        if table[name].nunique(dropna=False) < 2:
            continue
        log_draw = any(d.field == name and d.kind == "loguniform" for d in spec.draws)
        add(figure_name(name), versus_figure(table, name, name in spec.grid, log_draw))
    wide = [f for f in spec.grid if table[f].nunique(dropna=False) >= 2]
    if len(spec.grid) == 2 and len(wide) == 2:
        add(f"{FIGURE_PREFIX}heatmap.png", heatmap_figure(table, list(spec.grid)))
    if spec.draws:
        add(f"{FIGURE_PREFIX}distributions.png", distributions_figure(table))
    return out


def write_page(table: pd.DataFrame, spec: SweepSpec, folder: Path, figures: list[str]) -> str:
    """``report.html`` of a sweep: the summary per controller (``summary.csv``), the runs that
    did not end ok (their grid values, status and message, from ``results.parquet``'s table),
    and the distributions."""
    import pandas as pd

    from adcc.compare import unit_of
    from adcc.pages import frame_table, table_block, write_folder_page

    summary = pd.read_csv(folder / "summary.csv")
    failed = table[table["status"] != "ok"]
    keep = ["point_id", "controller", *[c for c in spec.grid if c in failed.columns],
            "status", "message"]  # fmt: skip
    failed = failed[[c for c in keep if c in failed.columns]]
    status = "ok" if failed.empty else f"{len(failed)} of {len(table)} runs not ok"
    units = {}
    for c in summary.columns:
        base = str(c).rsplit("_", 1)[0]
        if unit_of(base):
            units[str(c)] = unit_of(base) or ""
    blocks = [
        table_block("Summary per controller", frame_table(summary, "summary", units=units),
                    note=f"{len(table)} runs; statistics over the runs that ended ok."),
        table_block("Runs not ok", frame_table(failed, "failures"),
                    note="none" if failed.empty else ""),
    ]  # fmt: skip
    return write_folder_page(folder, f"Sweep: {spec.name}", status, blocks, figures,
                             ("results.parquet", "summary.csv", "summary.md"))  # fmt: skip


def write_summary(
    table: pd.DataFrame, spec: SweepSpec, out: str | Path, plots: bool = True
) -> list[Path]:
    """Write the sweep's final set: results.parquet, summary.csv, summary.md and (``plots``)
    the figures, replacing the folder's earlier set as a whole
    (:func:`adcc.sweep.store.write_set`: the old set or the new one, never a mix, even after a
    ``kill -9``); figures of an earlier sweep that this one does not make are gone with it.
    Then the journal entries of runs not in ``table`` are removed
    (:func:`adcc.sweep.store.prune`), so the folder describes one sweep.

    Returns:
        The paths written besides results.parquet.
    """
    from adcc.sweep.store import RESULTS, prune, write_set

    out = Path(out)

    def fill(tmp: Path) -> list[str]:
        summary = summarize(table)
        write_csv(summary, tmp / "summary.csv")
        write_markdown(table, summary, spec, tmp / "summary.md")
        names = ["summary.csv", "summary.md"]
        if plots and len(table):
            names += plot_sweep(table, spec, tmp)
        names.append(write_page(table, spec, tmp, [n for n in names if n.endswith(".png")]))
        return names

    names = write_set(out, table, fill)
    prune(out, set(table["point_id"]))
    return [out / name for name in names if name != RESULTS]

"""Figures of a run (PNG, matplotlib's Agg backend: no screen needed).

:func:`plot_run` draws the figures every run has from the record's core signals, adds the
curves the parts overlay on them and draws the parts' own figures (both from the run's
:class:`~adcc.report.RunReport`): it names no part's signal. A part draws with :func:`line`
and :func:`semilogy`, which reduce long series to their envelope.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from adcc.drawing import MAX_POINTS, envelope, line, semilogy

if TYPE_CHECKING:
    from adcc.run import RunResult

__all__ = ["ALL_FIGURES", "FIGURES", "MAX_POINTS", "envelope", "line", "plot_run", "semilogy"]

#: File names of the figures every run writes (a contract of the output folder); the parts add
#: their own (:meth:`adcc.parts.Part.compute_figures`): a controller with adaptive estimates
#: ``adaptive_estimates.png``, the unknown-stiffness planner ``generator.png``.
FIGURES = (
    "force.png",
    "position_error.png",
    "joint_errors.png",
    "torques.png",
)
#: Every figure the shipped parts may write (the contract of the output folder; a folder
#: written without the list of files in its metrics.json is read with it).
ALL_FIGURES = (*FIGURES, "adaptive_estimates.png", "generator.png")


def _pyplot():
    """matplotlib's pyplot on the Agg backend, imported only when a figure is drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, folder: Path, name: str) -> str:
    plt = _pyplot()
    w, h = fig.get_size_inches()  # fixed margins in inches (tight_layout costs more)
    fig.subplots_adjust(left=0.88 / w, right=1.0 - 0.24 / w, bottom=0.62 / h, top=1.0 - 0.34 / h,
                        hspace=0.12)  # fmt: skip
    fig.savefig(folder / name, dpi=110)
    plt.close(fig)
    return name


def _overlay(ax, overlays, figure: str) -> None:
    for o in overlays:
        if o.figure == figure:
            line(ax, o.t, o.y, o.style, lw=1.2, label=o.label)


def plot_run(result: RunResult, folder: str | Path) -> list[str]:
    """Write the figures of :data:`FIGURES` and the parts' own into ``folder``; returns their
    file names."""
    plt = _pyplot()
    folder = Path(folder)
    r = result.record
    name = result.setup.scenario.name
    t = r.t
    names = []

    from adcc.metrics import intervals, planned_off_surface

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    spans = intervals(t, planned_off_surface(r))  # gaps, and off the surface's edge
    for ax in (a1, a2):
        for k, (t0, t1) in enumerate(spans):
            label = "path over no surface (planned)" if k == 0 and ax is a1 else None
            ax.axvspan(t0, t1, color="0.85", lw=0, zorder=0, label=label)
    line(a1, t, r.f_nd, "k--", lw=1.5, label="wanted $f_{nd}$")
    line(a1, t, r.f_n, "C0", lw=1.2, label="contact $f_n$")
    _overlay(a1, result.report.overlays, "force.png")
    a1.set_ylabel("normal force [N]")
    a1.set_title(f"{name}: contact force")
    a1.legend(loc="best")
    line(a2, t, r.f_n - r.f_nd, "C3", lw=1.0)
    a2.axhline(0.0, color="k", lw=0.5)
    a2.set_ylabel("$f_n - f_{nd}$ [N]")
    a2.set_xlabel("time [s]")
    names.append(_save(fig, folder, "force.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    from adcc.metrics import wrap_difference  # a chart's seam is no error (as in the metrics)

    err = wrap_difference(r.x_c - r.x_cd, r.info.get("chart_period", ()))
    for j in range(err.shape[1]):
        line(ax, t, err[:, j] * 1e3, label=f"$x_{{c,{j + 1}}} - x_{{cd,{j + 1}}}$")
    _overlay(ax, result.report.overlays, "position_error.png")
    ax.set_ylabel("complementary position error [mm]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{name}: position error along the surface")
    ax.legend(loc="best")
    names.append(_save(fig, folder, "position_error.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    e1 = r.q - r.q_d
    for j in range(e1.shape[1]):
        line(ax, t, e1[:, j], lw=1.0, label=f"joint {j + 1}")
    _overlay(ax, result.report.overlays, "joint_errors.png")
    ax.set_ylabel("$q - q_d$ [rad]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{name}: joint tracking errors")
    ax.legend(loc="best", ncol=2, fontsize=8)
    names.append(_save(fig, folder, "joint_errors.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    for j in range(r.tau.shape[1]):
        line(ax, t, r.tau[:, j], lw=1.0, label=f"joint {j + 1}")
    _overlay(ax, result.report.overlays, "torques.png")
    ax.set_ylabel("torque τ [N·m]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{name}: joint torques")
    ax.legend(loc="best", ncol=2, fontsize=8)
    names.append(_save(fig, folder, "torques.png"))

    for figure in result.report.figures:
        names.append(_save(figure.draw(plt), folder, figure.name))
    return names

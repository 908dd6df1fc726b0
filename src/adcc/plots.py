"""Figures of a run (PNG, matplotlib's Agg backend: no screen needed)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from adcc.run import RunResult

#: File names of the figures every run writes (a contract of the output folder); a controller
#: with adaptive estimates adds ``adaptive_estimates.png``, unknown-stiffness runs add
#: ``generator.png`` (scheduled depth, measured force).
FIGURES = (
    "force.png",
    "position_error.png",
    "joint_errors.png",
    "torques.png",
)
#: Every figure a run may write (the contract of the output folder).
ALL_FIGURES = (*FIGURES, "adaptive_estimates.png", "generator.png")


def _pyplot():
    """matplotlib's pyplot on the Agg backend, imported only when a figure is drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Largest number of points drawn per line; longer series are drawn as their envelope.
MAX_POINTS = 2000


def envelope(
    t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to at most 2·max_points points that keep every bin's min and max.

    A figure 880 pixels wide cannot show more, and the envelope keeps what a user looks for
    (the peak force at first contact, a spike) where plain subsampling could drop it.
    """
    y = np.asarray(y)
    n = t.size
    if n <= 2 * max_points:
        return t, y
    edges = np.linspace(0, n, max_points + 1).astype(int)
    lo = np.minimum.reduceat(y, edges[:-1], axis=0)
    hi = np.maximum.reduceat(y, edges[:-1], axis=0)
    tt = np.repeat(t[edges[:-1]], 2)
    yy = np.empty((2 * max_points, *y.shape[1:]))
    yy[0::2] = lo
    yy[1::2] = hi
    return tt, yy


def _line(ax, t, y, *args, **kwargs):
    tt, yy = envelope(t, y)
    return ax.plot(tt, yy, *args, **kwargs)


def _semilogy(ax, t, y, *args, **kwargs):
    tt, yy = envelope(t, y)
    return ax.semilogy(tt, yy, *args, **kwargs)


def _save(fig, folder: Path, name: str) -> str:
    plt = _pyplot()
    w, h = fig.get_size_inches()  # fixed margins in inches (tight_layout costs more)
    fig.subplots_adjust(left=0.88 / w, right=1.0 - 0.24 / w, bottom=0.62 / h, top=1.0 - 0.34 / h,
                        hspace=0.12)  # fmt: skip
    fig.savefig(folder / name, dpi=110)
    plt.close(fig)
    return name


def plot_run(result: RunResult, folder: str | Path) -> list[str]:
    """Write the figures of :data:`FIGURES` into ``folder``; returns their file names."""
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
    _line(a1, t, r.f_nd, "k--", lw=1.5, label="wanted $f_{nd}$")
    _line(a1, t, r.f_n, "C0", lw=1.2, label="contact $f_n$")
    residual = result.metrics.get("force_residual_predicted")
    if residual is not None and r.f_nd[-1] > 0:  # the paper's generator: its steady state
        ratio = 1.0 - residual / r.f_nd[-1]  # κ_f k_f / (λ_f + κ_f k_f)
        _line(a1, t, ratio * r.f_nd, "C2:", lw=1.2,
              label=f"paper's predicted steady force ({ratio:.3g}·$f_{{nd}}$)")  # fmt: skip
    a1.set_ylabel("normal force [N]")
    a1.set_title(f"{name}: contact force")
    a1.legend(loc="best")
    _line(a2, t, r.f_n - r.f_nd, "C3", lw=1.0)
    a2.axhline(0.0, color="k", lw=0.5)
    a2.set_ylabel("$f_n - f_{nd}$ [N]")
    a2.set_xlabel("time [s]")
    names.append(_save(fig, folder, "force.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    from adcc.metrics import wrap_difference  # a chart's seam is no error (as in the metrics)

    err = wrap_difference(r.x_c - r.x_cd, r.info.get("chart_period", ()))
    for j in range(err.shape[1]):
        _line(ax, t, err[:, j] * 1e3, label=f"$x_{{c,{j + 1}}} - x_{{cd,{j + 1}}}$")
    ax.set_ylabel("complementary position error [mm]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{name}: position error along the surface")
    ax.legend(loc="best")
    names.append(_save(fig, folder, "position_error.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    e1 = r.q - r.q_d
    for j in range(e1.shape[1]):
        _line(ax, t, e1[:, j], lw=1.0, label=f"joint {j + 1}")
    ax.set_ylabel("$q - q_d$ [rad]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{name}: joint tracking errors")
    ax.legend(loc="best", ncol=2, fontsize=8)
    names.append(_save(fig, folder, "joint_errors.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    for j in range(r.tau.shape[1]):
        _line(ax, t, r.tau[:, j], lw=1.0, label=f"joint {j + 1}")
    ax.set_ylabel("torque τ [N·m]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{name}: joint torques")
    ax.legend(loc="best", ncol=2, fontsize=8)
    names.append(_save(fig, folder, "torques.png"))

    beta, d_hat, eps = (r.signal(f"adaptive.{k}") for k in ("beta_hat", "d_hat", "epsilon"))
    if beta is not None:  # a controller with adaptive estimates
        assert d_hat is not None and eps is not None  # recorded with beta_hat
        fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for j in range(beta.shape[1]):
            _line(a1, t, beta[:, j, 0], lw=1.0, label=f"joint {j + 1}")
            _line(a2, t, d_hat[:, j, 0], lw=1.0)
            _semilogy(a3, t, np.maximum(eps[:, j], 1e-300), lw=1.0)
        a1.set_ylabel(r"$\hat\beta_{i,1}$ [N·m]")
        a1.legend(loc="best", ncol=2, fontsize=8)
        a1.set_title(f"{name}: adaptive estimates and boundary layer")
        a2.set_ylabel(r"$\hat d_{i,1}$ [N·m]")
        a3.set_ylabel(r"$\varepsilon_i$ in use [N·m·rad]")
        a3.set_xlabel("time [s]")
        names.append(_save(fig, folder, "adaptive_estimates.png"))

    depth_d = r.signal("generator.depth_d")
    if depth_d is not None:  # unknown stiffness: the generator's state
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        _line(a1, t, depth_d * 1e3, "k--", lw=1.5, label=r"scheduled $\delta_d$")
        _line(a1, t, r.delta * 1e3, "C0", lw=1.0, label=r"depth $\delta$")
        a1.set_ylabel("depth [mm]")
        a1.set_title(f"{name}: motion modification generator")
        a1.legend(loc="best")
        f_m = r.signal("sensor.f_n")
        if f_m is not None:
            _line(a2, t, f_m, "C7", lw=0.6, label="measured")
        _line(a2, t, r.f_n, "C0", lw=1.2, label="true $f_n$")
        _line(a2, t, r.f_nd, "k--", lw=1.5, label="wanted $f_{nd}$")
        a2.set_ylabel("normal force [N]")
        a2.set_xlabel("time [s]")
        a2.legend(loc="best")
        names.append(_save(fig, folder, "generator.png"))
    return names

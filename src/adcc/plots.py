"""Figures of a run (PNG, matplotlib's Agg canvas: no screen, no pyplot).

:func:`build_figures` draws the figures every run has from the record's core signals, adds
the curves the parts overlay on them and draws the parts' own figures (both from the run's
:class:`~adcc.report.RunReport`; the force the sensor measured is the sensors' overlay): it
names no part's signal. :func:`save_figure` writes one as PNG after fitting its margins to its
text (:func:`fit_margins`: no label, tick label, title or legend leaves the canvas);
:func:`plot_run` does both. A part draws with :func:`line` and :func:`semilogy`, which reduce
long series to their envelope, and :func:`legend_outside`.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from adcc.drawing import MAX_POINTS, envelope, legend_outside, line, semilogy, wrap_label

if TYPE_CHECKING:
    from adcc.run import RunResult

__all__ = ["ALL_FIGURES", "DPI", "FIGURES", "MAX_POINTS", "build_figures", "envelope",
           "fit_margins", "legend_outside", "line", "new_figure", "plot_run", "save_figure",
           "semilogy", "text_extents", "wrap_label"]  # fmt: skip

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
#: Pixels per inch of the figures (drawn and saved at the same resolution).
DPI = 110
#: Gap kept between any text and the canvas's edge [px].
EDGE_PAD = 4.0
#: Margins a figure starts from [in] (left, right, bottom, top); :func:`fit_margins` widens
#: the sides its text needs.
MARGINS = (0.95, 0.15, 0.55, 0.35)
_SUBPLOT_KEYS = ("sharex", "sharey", "squeeze", "width_ratios", "height_ratios", "subplot_kw",
                 "gridspec_kw")  # fmt: skip


_RENDERERS = threading.local()


def _canvas_class() -> Any:
    """An Agg canvas that draws with one renderer per figure size and thread, kept between
    figures: text metrics and parsed formulas (cached per renderer) are measured once."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg

    global _CANVAS
    if _CANVAS is None:

        class Canvas(FigureCanvasAgg):
            def get_renderer(self) -> Any:
                w, h = self.get_width_height(physical=True)
                key = w, h, self.figure.dpi
                pool = _RENDERERS.__dict__.setdefault("pool", {})
                if key not in pool:
                    if len(pool) >= 6:  # a few MB each
                        del pool[next(iter(pool))]
                    pool[key] = RendererAgg(w, h, self.figure.dpi)
                self.renderer = pool[key]
                self._lastKey = key
                return self.renderer

        _CANVAS = Canvas
    return _CANVAS


_CANVAS: Any = None


def new_figure(figsize: tuple[float, float] = (8.0, 4.0), **kwargs: Any) -> Any:
    """A matplotlib ``Figure`` on an Agg canvas at :data:`DPI`, outside pyplot (nothing to
    close, no global state).

    Args:
        figsize: Width and height [in].
        **kwargs: Other arguments of ``matplotlib.figure.Figure``.
    """
    from matplotlib.figure import Figure

    kwargs.setdefault("dpi", DPI)
    fig = Figure(figsize=figsize, **kwargs)
    _canvas_class()(fig)
    return fig


class PlotMaker:
    """What a part's figure hook gets as ``plt`` (:class:`adcc.parts.Figure`): pyplot's
    ``subplots`` and ``figure``, making figures with :func:`new_figure`; any other attribute
    is pyplot's own."""

    def subplots(self, nrows: int = 1, ncols: int = 1, **kwargs: Any) -> tuple[Any, Any]:
        """``(fig, axes)`` as ``pyplot.subplots``."""
        sub = {k: kwargs.pop(k) for k in _SUBPLOT_KEYS if k in kwargs}
        fig = new_figure(**kwargs)
        return fig, fig.subplots(nrows, ncols, **sub)

    def figure(self, **kwargs: Any) -> Any:
        """A new figure, as ``pyplot.figure``."""
        return new_figure(**kwargs)

    def __getattr__(self, name: str) -> Any:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        return getattr(plt, name)


def _drawn_tick_labels(axis: Any, which: str = "both") -> list[Any]:
    """The tick labels an axis draws: those of its ticks inside the view, visible, not empty
    (``which``: "major", "minor" or "both"; in the order of the ticks)."""
    lo, hi = sorted(axis.get_view_interval())
    tr = axis.get_transform()
    a, b = sorted(float(v) for v in tr.transform([lo, hi]))
    tol = 1e-9 * max(abs(a), abs(b), 1.0)
    out = []
    ticks = [] if which == "minor" else axis.get_major_ticks()
    ticks = [*ticks, *([] if which == "major" else axis.get_minor_ticks())]
    for tick in ticks:
        try:
            loc = float(tr.transform([tick.get_loc()])[0])
        except (ValueError, TypeError):
            continue
        if a - tol <= loc <= b + tol:
            out += [t for t in (tick.label1, tick.label2) if t.get_visible() and t.get_text()]
    return out


def text_extents(fig: Any, renderer: Any = None) -> list[tuple[Any, Any]]:
    """Every text the figure draws with its extent on the canvas [px]: titles, axis labels,
    offsets, drawn tick labels, legends (their frames) and free texts (a visible text of a
    visible parent, not empty).

    Args:
        fig: A matplotlib figure (drawn, or its ticks are where the last draw put them).
        renderer: The figure's renderer (default its canvas's).

    Returns:
        ``[(artist, Bbox)]``.
    """
    from matplotlib.legend import Legend
    from matplotlib.text import Text

    renderer = renderer or fig.canvas.get_renderer()
    ticks, texts = [], []
    for ax in fig.axes:
        if not ax.get_visible() or not ax.axison:
            continue
        for axis in ax._axis_map.values():  # x, y (and z)
            if axis.get_visible():
                ticks += _drawn_tick_labels(axis)
    tick_ids = {id(t) for ax in fig.axes for axis in ax._axis_map.values()
                for tick in [*axis.majorTicks, *axis.minorTicks]
                for t in (tick.label1, tick.label2)}  # fmt: skip
    legends = [lg for lg in fig.findobj(Legend) if lg.get_visible()]
    in_legend = {id(t) for lg in legends for t in lg.findobj(Text)}
    for t in fig.findobj(Text):
        if id(t) in tick_ids or id(t) in in_legend or not t.get_text():
            continue
        if not t.get_visible() or (t.axes is not None and not t.axes.get_visible()):
            continue
        if t.axes is not None and not t.axes.axison and t not in t.axes.texts:
            continue  # the labels of an axes drawn without its axis
        texts.append(t)
    return [(a, a.get_window_extent(renderer)) for a in [*ticks, *texts, *legends]]


def _outer_texts(fig: Any) -> list[Any]:
    """The texts that reach furthest out, as a draw placed them: of each axis its label and
    its first and last drawn tick labels (a label sits beyond its tick labels; all of them
    when it has none), the offsets, titles, free texts and legends of each axes, the
    figure's own texts and legends. Fewer than :func:`text_extents`, the same bounds."""
    out: list[Any] = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        out += [*ax.texts, ax.title, ax._left_title, ax._right_title]
        if ax.get_legend() is not None:
            out.append(ax.get_legend())
        if not ax.axison:
            continue
        for axis in ax._axis_map.values():
            if not axis.get_visible():
                continue
            out += [axis.label, axis.offsetText]
            if axis.label.get_visible() and axis.label.get_text():
                major = _drawn_tick_labels(axis, "major")  # in the order of their values
                out += major[:2] + major[-2:] + _drawn_tick_labels(axis, "minor")
            else:
                out += _drawn_tick_labels(axis)
    out += [*fig.texts, *fig.legends]
    out += [t for t in (fig._suptitle, fig._supxlabel, fig._supylabel) if t is not None]
    return [a for a in out if a.get_visible() and (not hasattr(a, "get_text") or a.get_text())]


def _overflow(fig: Any) -> np.ndarray:
    """How far the figure's text reaches beyond each edge of the canvas, with
    :data:`EDGE_PAD` [px] (left, right, bottom, top; 0 where it is inside, and below half a
    pixel), as the last draw placed it (:func:`_outer_texts`)."""
    w, h = fig.canvas.get_width_height()
    renderer = fig.canvas.get_renderer()
    boxes = np.array([a.get_window_extent(renderer).extents for a in _outer_texts(fig)])
    boxes = boxes.reshape(-1, 4)
    boxes = boxes[np.isfinite(boxes).all(axis=1)]
    if not boxes.size:
        return np.zeros(4)
    x0, y0 = boxes[:, :2].min(axis=0)
    x1, y1 = boxes[:, 2:].max(axis=0)
    need = np.array([EDGE_PAD - x0, x1 - (w - EDGE_PAD), EDGE_PAD - y0, y1 - (h - EDGE_PAD)])
    return np.where(need > 0.5, need + 1.0, 0.0)


def _legend_room(fig: Any) -> float:
    """Width the legends right of their axes need beyond the axes [in] (0 if none)."""
    renderer = fig.canvas.get_renderer()
    x1 = max((ax.bbox.x1 for ax in fig.axes), default=0.0)
    room = [lg.get_window_extent(renderer).x1 - x1 for ax in fig.axes
            if (lg := ax.get_legend()) is not None and lg.get_visible()]  # fmt: skip
    return max(room, default=0.0) / fig.dpi


def _widen(fig: Any, need: np.ndarray) -> None:
    """Subplot margins widened by ``need`` [px] (left, right, bottom, top)."""
    w, h = fig.canvas.get_width_height()
    p = fig.subplotpars
    fig.subplots_adjust(left=min(p.left + need[0] / w, 0.45),
                        right=max(p.right - need[1] / w, 0.55),
                        bottom=min(p.bottom + need[2] / h, 0.45),
                        top=max(p.top - need[3] / h, 0.55))  # fmt: skip


def fit_margins(fig: Any, tries: int = 3) -> None:
    """Draw the figure, with subplot margins wide enough that no text leaves the canvas.

    A figure with a layout engine (``layout="constrained"``) is drawn as its engine places
    it. One without starts from :data:`MARGINS` (its spacing between panels is kept; the
    right margin as wide as its legends need), is drawn, and if any text leaves the canvas
    (:func:`text_extents`) each side is widened by what its text needs and drawn again.

    Args:
        fig: A matplotlib figure on an Agg canvas.
        tries: Most draws.
    """
    if fig.get_layout_engine() is not None:
        fig.canvas.draw()
        return
    w, h = fig.get_size_inches()
    left, right, bottom, top = MARGINS
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h)
    room = _legend_room(fig)
    if room > 0:
        fig.subplots_adjust(right=max(1 - (right + room) / w, 0.55))
    for _ in range(tries):
        fig.canvas.draw()
        need = _overflow(fig)
        if not need.any():
            return
        _widen(fig, need)
    fig.canvas.draw()


def save_figure(fig: Any, path: str | Path) -> None:
    """Fit the figure's margins (:func:`fit_margins`) and write it as PNG.

    The canvas drawn for the fit is encoded as it is (no second draw); a figure of pyplot's
    is closed.

    Args:
        fig: A matplotlib figure.
        path: The PNG file's path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fit_margins(fig)
    w, h = fig.canvas.get_width_height(physical=True)
    image = Image.frombuffer("RGBA", (w, h), fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    dpi = fig.dpi
    image.save(path, format="png", dpi=(dpi, dpi), compress_level=3)
    if getattr(fig.canvas, "manager", None) is not None:  # pyplot's: let it go
        import matplotlib.pyplot as plt

        plt.close(fig)


def _overlay(ax: Any, overlays: Any, figure: str) -> list:
    """Draw the parts' curves of ``figure`` into ``ax``; returns their lines."""
    drawn = []
    for o in overlays:
        if o.figure == figure:
            extra = {"ls": o.dashes} if o.dashes is not None else {}
            drawn += line(ax, o.t, o.y, o.style, lw=o.lw, zorder=o.zorder, alpha=o.alpha,
                          label=o.label, **extra)  # fmt: skip
    return drawn


def _force_figure(result: RunResult) -> Any:
    """``force.png``: the wanted force, the true contact force and the parts' curves (the
    force the controller's sensor measured:
    :meth:`adcc.sensors.suite.SensorSuite.compute_overlays`); below, the true error."""
    from adcc.metrics import intervals, planned_off_surface

    r = result.record
    t = r.t
    fig = new_figure((8.0, 6.0))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    spans = intervals(t, planned_off_surface(r))  # gaps, and off the surface's edge
    for ax in (a1, a2):
        for k, (t0, t1) in enumerate(spans):
            label = "path over no\nsurface (planned)" if k == 0 and ax is a1 else None
            ax.axvspan(t0, t1, color="0.85", lw=0, zorder=0, label=label)
    (wanted,) = line(a1, t, r.f_nd, "k--", lw=1.5, zorder=2.5, label="wanted $f_{nd}$")
    (true,) = line(a1, t, r.f_n, "C0", lw=1.6, zorder=2, label="true contact force $f_n$")
    # the parts' curves: the sensors' measured force among them (adcc.sensors.suite)
    shown = [wanted, true, *_overlay(a1, result.report.overlays, "force.png")]
    handles, _ = a1.get_legend_handles_labels()
    a1.set_ylabel("normal force [N]")
    a1.set_title(f"{result.setup.scenario.name}: contact force")
    legend_outside(a1, handles=shown + [h for h in handles if h not in shown])
    line(a2, t, r.f_n - r.f_nd, "C3", lw=1.0)
    a2.axhline(0.0, color="k", lw=0.5)
    a2.set_ylabel("true $f_n - f_{nd}$ [N]")
    a2.set_xlabel("time [s]")
    fig.subplots_adjust(hspace=0.12)
    return fig


def _joint_figure(result: RunResult, y: np.ndarray, name: str, ylabel: str, title: str) -> Any:
    """A figure of one curve per column of ``y`` (N, k), with the overlays on ``name``."""
    fig = new_figure((8.0, 4.0))
    ax = fig.subplots()
    for j in range(y.shape[1]):
        line(ax, result.record.t, y[:, j], lw=1.0, label=f"joint {j + 1}")
    _overlay(ax, result.report.overlays, name)
    ax.set_ylabel(ylabel)
    ax.set_xlabel("time [s]")
    ax.set_title(f"{result.setup.scenario.name}: {title}")
    legend_outside(ax)
    return fig


def build_figures(result: RunResult) -> list[tuple[str, Any]]:
    """The run's figures, not yet saved: those of :data:`FIGURES`, then the parts' own.

    Args:
        result: The run.

    Returns:
        ``[(file name, matplotlib Figure)]``.
    """
    from adcc.metrics import wrap_difference  # a chart's seam is no error (as in the metrics)

    r = result.record
    out = [("force.png", _force_figure(result))]
    fig = new_figure((8.0, 4.0))
    ax = fig.subplots()
    err = wrap_difference(r.x_c - r.x_cd, r.info.get("chart_period", ()))
    for j in range(err.shape[1]):
        line(ax, r.t, err[:, j] * 1e3, label=f"$x_{{c,{j + 1}}} - x_{{cd,{j + 1}}}$")
    _overlay(ax, result.report.overlays, "position_error.png")
    ax.set_ylabel("complementary position\nerror [mm]")
    ax.set_xlabel("time [s]")
    ax.set_title(f"{result.setup.scenario.name}: position error along the surface")
    legend_outside(ax)
    out.append(("position_error.png", fig))
    errors = _joint_figure(result, r.q - r.q_d, "joint_errors.png", "$q - q_d$ [rad]",
                           "joint tracking errors")  # fmt: skip
    torques = _joint_figure(result, r.tau, "torques.png", "torque τ [N·m]", "joint torques")
    out += [("joint_errors.png", errors), ("torques.png", torques)]
    maker = PlotMaker()
    out += [(figure.name, figure.draw(maker)) for figure in result.report.figures]
    return out


def plot_run(result: RunResult, folder: str | Path) -> list[str]:
    """Write the figures of :data:`FIGURES` and the parts' own into ``folder``; returns their
    file names."""
    folder = Path(folder)
    names = []
    for name, fig in build_figures(result):
        save_figure(fig, folder / name)
        names.append(name)
    return names

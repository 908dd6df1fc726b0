"""Tests of the figures: no text leaves the canvas, the force figure shows the measured force,
the comparison's overlays keep every controller in sight, the sweep's figures have readable
fonts and units on their axes.

The figures are built (:func:`adcc.plots.build_figures` and the like) and drawn as they are
saved (:func:`adcc.plots.fit_margins`); the checks read matplotlib's renderer: the extent of
every text artist on the canvas, and the drawn pixels.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_rgb
from matplotlib.legend import Legend
from matplotlib.text import Text

from adcc.compare import Comparison, ComparisonRow, build_comparison_figures, line_style
from adcc.drawing import envelope, legend_outside, wrap_label
from adcc.metrics import unit_of
from adcc.plots import EDGE_PAD, MARGINS, build_figures, fit_margins, new_figure, text_extents
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.sweep.summary import (
    distributions_figure,
    field_unit,
    heatmap_figure,
    versus_figure,
)
from conftest import short_scenario

#: Short runs of shipped scenarios: the three arms, known and unknown stiffness (the parts'
#: own figures, adaptive_estimates.png and generator.png, included), a noisy force sensor.
SCENARIOS = ("planar2-line-known-stiffness", "planar2-line-unknown-stiffness",
             "ur5-plane-known-stiffness", "panda-sphere-unknown-stiffness")  # fmt: skip


def run(name: str, duration: float = 0.3):
    return run_setup(build_setup(parse_scenario(short_scenario(name, duration=duration))))


@pytest.fixture(scope="module", params=SCENARIOS)
def drawn(request):
    """(scenario, run, [(name, figure)]) with every figure drawn as it is saved."""
    result = run(request.param)
    figures = build_figures(result)
    for _, fig in figures:
        fit_margins(fig)
    return request.param, result, figures


def _tick_texts(fig) -> set[int]:
    return {id(t) for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)
            for tick in [*axis.majorTicks, *axis.minorTicks]
            for t in (tick.label1, tick.label2)}  # fmt: skip


def outside(fig) -> list[str]:
    """The texts of a drawn figure that leave its canvas: every visible, non-empty text
    artist (found by walking the figure, not by :func:`adcc.plots.text_extents`), the tick
    labels and labels of every axis (``Axis.get_tightbbox``: the ticks drawn), and every
    legend."""
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    ticks = _tick_texts(fig)
    boxes = []
    for t in fig.findobj(Text):
        if id(t) in ticks or not t.get_visible() or not t.get_text():
            continue
        if t.axes is not None and not (t.axes.get_visible() and t.axes.axison):
            if t not in t.axes.texts:
                continue
        boxes.append((repr(t.get_text()), t.get_window_extent(renderer)))
    for ax in fig.axes:
        if ax.get_visible() and ax.axison:
            for axis in (ax.xaxis, ax.yaxis):
                bb = axis.get_tightbbox(renderer)
                if bb is not None:
                    boxes.append((f"{axis.axis_name} axis of {ax.get_title()!r}", bb))
    for lg in fig.findobj(Legend):
        if lg.get_visible():
            boxes.append(("legend", lg.get_window_extent(renderer)))
    return [f"{what}: {bb.extents.round(1)} beyond {canvas.extents}" for what, bb in boxes
            if bb.x0 < canvas.x0 or bb.y0 < canvas.y0 or bb.x1 > canvas.x1
            or bb.y1 > canvas.y1]  # fmt: skip


def test_no_text_leaves_the_canvas_of_a_run_figure(drawn):
    """Every label, tick label, title and legend of every figure of a run is on the canvas
    (was: joint_errors.png's y label cut off by fixed margins)."""
    name, _, figures = drawn
    names = [n for n, _ in figures]
    assert names[:4] == ["force.png", "position_error.png", "joint_errors.png", "torques.png"]
    if "unknown" in name:
        assert "generator.png" in names
    if "ur5" in name or "panda" in name:
        assert "adaptive_estimates.png" in names
    for fig_name, fig in figures:
        assert outside(fig) == [], fig_name
        # what the saving path measures agrees: every extent at least EDGE_PAD inside
        w, h = fig.canvas.get_width_height()
        for artist, bb in text_extents(fig):
            assert bb.x0 >= EDGE_PAD - 1 and bb.x1 <= w - EDGE_PAD + 1, (fig_name, artist)
            assert bb.y0 >= EDGE_PAD - 1 and bb.y1 <= h - EDGE_PAD + 1, (fig_name, artist)


def test_margins_grow_for_text_the_defaults_cannot_hold():
    """Long tick labels, a two-line label and a wide legend overflow the default margins
    (the check is not blind) and are on the canvas after :func:`fit_margins`."""
    fig = new_figure((6.0, 3.0))
    ax = fig.subplots()
    t = np.linspace(0.0, 1.0, 50)
    ax.plot(t, 1.0e-4 * np.sin(40 * t) - 123456.0, label="a curve with a long name " * 3)
    ax.set_ylabel("a label\non two lines [N]")
    ax.set_title("a title")
    ax.set_xlabel("time [s]")
    legend_outside(ax)
    w, h = fig.get_size_inches()
    left, right, bottom, top = MARGINS
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h)
    fig.canvas.draw()
    assert outside(fig) != []
    fit_margins(fig)
    assert outside(fig) == []


def test_force_figure_shows_the_measured_force(drawn):
    """force.png draws the force the sensor measured (``sensor.f_n``) beside the true and the
    wanted force, each named in the legend; a noise-free sensor's is drawn too, the legend
    saying it equals the true force."""
    _, result, figures = drawn
    fig = dict(figures)["force.png"]
    ax = fig.axes[0]
    rec = result.record
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert labels[:2] == ["wanted $f_{nd}$", "true contact force $f_n$"]
    measured = rec.signal("sensor.f_n")
    assert measured is not None
    (label,) = [x for x in labels if x.startswith("measured by the sensor")]
    tt, yy = envelope(rec.t, measured)
    np.testing.assert_array_equal(lines[label].get_ydata(), yy)
    np.testing.assert_array_equal(lines[label].get_xdata(), tt)
    np.testing.assert_array_equal(lines["true contact force $f_n$"].get_ydata(),
                                  envelope(rec.t, rec.f_n)[1])  # fmt: skip
    if np.array_equal(measured, rec.f_n):
        assert "equal to $f_n$" in label
        assert lines[label].get_linestyle() != "-"  # dashed over the true force
        assert lines[label].get_zorder() > lines["true contact force $f_n$"].get_zorder()
    else:
        assert "noise" in label
        assert lines[label].get_zorder() < lines["true contact force $f_n$"].get_zorder()


def test_the_noisy_and_the_ideal_sensor_are_both_covered(drawn):
    """The runs of this module have both kinds of sensor (else the test above is half
    blind)."""
    name, result, _ = drawn
    equal = np.array_equal(result.record.signal("sensor.f_n"), result.record.f_n)
    assert equal == (name in ("planar2-line-known-stiffness", "ur5-plane-known-stiffness"))


# ---------------------------------------------------------------------------- comparisons


def _pixels(fig, ax, color: str, tol: float = 0.08) -> int:
    """Pixels of ``color`` inside the axes (the drawn canvas)."""
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(float) / 255.0
    h = img.shape[0]
    x0, y0, x1, y1 = ax.bbox.extents
    crop = img[int(h - y1) + 2 : int(h - y0) - 2, int(x0) + 2 : int(x1) - 2]
    return int((np.abs(crop - np.array(to_rgb(color))).max(axis=-1) < tol).sum())


def test_two_controllers_with_the_same_curve_both_stay_visible():
    """Two rows with identical curves: distinct dash patterns and widths, the thinner drawn on
    top, and both colours on the drawn canvas; the legend outside the axes."""
    result = run("planar2-line-known-stiffness")
    rows = tuple(ComparisonRow(name, "ok", "", {}, "", 1.0, result) for name in ("a", "b"))
    figures = build_comparison_figures(Comparison("same", "", rows))
    assert [n for n, _ in figures] == ["compare-force.png", "compare-position.png",
                                       "compare-torque.png"]  # fmt: skip
    for name, fig in figures:
        fit_margins(fig)
        ax = fig.axes[0]
        a, b = (ln for ln in ax.get_lines() if ln.get_label() in ("a", "b"))
        assert a.get_linestyle() != b.get_linestyle(), name
        assert b.get_linewidth() < a.get_linewidth() and b.get_zorder() > a.get_zorder(), name
        assert _pixels(fig, ax, "C0") > 50 and _pixels(fig, ax, "C1") > 50, name
        legend = ax.get_legend().get_window_extent()
        assert legend.x0 >= ax.bbox.x1 - 0.5, name  # right of the axes: hides no curve
        assert outside(fig) == [], name


def test_line_styles_of_many_controllers_stay_apart():
    """Twelve controllers: twelve different (colour, dash, width), thinner always on top."""
    styles = [line_style(i) for i in range(12)]
    assert len({(s["color"], str(s["ls"]), s["lw"]) for s in styles}) == 12
    for s in styles:
        assert s["zorder"] == pytest.approx(2.0 + 1.0 / float(s["lw"]))  # type: ignore[arg-type]


def test_wrap_label_keeps_formulas_whole():
    text = "paper's predicted steady force (0.909·$f_{n} + x_{c,1} - x_{cd,1}$)"
    lines = wrap_label(text, 20).split("\n")
    assert len(lines) > 1 and " ".join(lines) == text
    assert all(line.count("$") % 2 == 0 for line in lines)


# ---------------------------------------------------------------------------------- sweeps


def sweep_table() -> pd.DataFrame:
    """A results table as a sweep writes it: a 3 × 2 grid of surface.stiffness and
    robot.payload, two controllers, two draws per cell, one run not ok (seeded values)."""
    rng = np.random.default_rng(7)
    rows = []
    for ctrl in ("adaptive_decentralized", "pid"):
        for k in (3.0e3, 1.0e4, 3.0e4):
            for m in (0.0, 2.0):
                for draw in range(2):
                    rows.append({"point_id": f"{ctrl}-{k}-{m}-{draw}", "controller": ctrl,
                                 "surface.stiffness": k, "robot.payload": m,
                                 "status": "ok", "message": ""})  # fmt: skip
    table = pd.DataFrame(rows)
    n = len(table)
    table.loc[3, ["status", "message"]] = ["diverged", "blew up"]
    metrics = {"force_rms_error": rng.uniform(0.01, 2.0, n), "force_final_error":
               rng.uniform(0.0, 1.0, n), "force_peak": rng.uniform(10, 30, n),
               "position_rms_error": rng.uniform(1e-4, 1e-3, n),
               "max_torque": rng.uniform(10, 100, n), "saturation_time": np.zeros(n)}  # fmt: skip
    for name, values in metrics.items():
        table[name] = values
    table["build_time"] = 0.02
    table["wall_time"] = rng.uniform(0.1, 0.3, n)
    return table


def _check_sweep_figure(fig) -> None:
    """Fonts of at least 8 pt (every text) and 9 pt (axis labels), a unit on every labelled
    axis, no text off the canvas."""
    fit_margins(fig)
    assert outside(fig) == []
    for t in fig.findobj(Text):  # tick labels, cell values, the note: 8 pt at least
        if t.get_visible() and t.get_text():
            assert t.get_fontsize() >= 8.0, t.get_text()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        if not ax.axison:
            continue
        lo, hi = sorted(ax.get_xlim())
        boxes = sorted((tick.label1.get_window_extent(renderer) for tick in ax.xaxis.majorTicks
                        if tick.label1.get_text() and lo <= tick.get_loc() <= hi),
                       key=lambda b: b.x0)  # the drawn ones  # fmt: skip
        for left, right in itertools.pairwise(boxes):
            assert left.x1 <= right.x0, f"tick labels overlap on {ax.get_xlabel()}"
        for label in (ax.xaxis.label, ax.yaxis.label):
            text = label.get_text()
            if not text:
                continue
            assert label.get_fontsize() >= 9.0, text
            name = text.split(" [")[0]
            unit = unit_of(name) or field_unit(name) or ("-" if "fraction" in name else None)
            assert unit is not None, text
            assert text.endswith(f"[{unit}]"), text


def test_field_units_come_from_the_schema():
    assert field_unit("surface.stiffness") == "N/m"
    assert field_unit("robot.payload") == "kg"
    assert field_unit("task.force.end") == "N"
    assert field_unit("controller.type") is None
    assert field_unit("no.such.field") is None


def test_sweep_figures_are_readable_with_units():
    """sweep-vs-<field>.png, sweep-heatmap.png and sweep-distributions.png of a table built
    here: every axis names its unit, fonts are readable, nothing leaves the canvas."""
    table = sweep_table()
    for field in ("surface.stiffness", "robot.payload"):
        fig = versus_figure(table, field, True)
        _check_sweep_figure(fig)
        xlabels = {ax.get_xlabel() for ax in fig.axes if ax.axison}
        assert xlabels == {f"{field} [{field_unit(field)}]"}
    fig = heatmap_figure(table, ["surface.stiffness", "robot.payload"])
    _check_sweep_figure(fig)
    bars = [ax for ax in fig.axes if ax.get_ylabel().startswith("force_rms_error")]
    assert bars and bars[0].get_ylabel() == "force_rms_error [N]"  # the colour bar's unit
    _check_sweep_figure(distributions_figure(table))


def test_the_residual_study_figure_keeps_its_text_on_the_canvas():
    """``residual.png`` (adcc study residual) on the run figures' canvas: no text leaves it,
    its legend right of the axes, a hollow dot for a run that did not end ok."""
    from adcc.studies.residual import ResidualStudy, predicted_residual, residual_figure

    k, lam = np.array([1e3, 1e4, 1e5]), np.array([0.3, 1.0, 3.0])
    pred = np.array([[predicted_residual(10.0, b, 1e-3, a) for b in lam] for a in k])
    status = np.full(pred.shape, "ok", dtype=object)
    status[2, 0] = "diverged"
    study = ResidualStudy("planar2-line-unknown-stiffness", k, lam, 1e-3, 10.0, 1.01 * pred,
                          pred, "sampled", status)  # fmt: skip
    fig = residual_figure(study)
    fit_margins(fig)
    assert outside(fig) == []
    (ax,) = fig.axes
    legend = ax.get_legend()
    renderer = fig.canvas.get_renderer()
    assert legend.get_window_extent(renderer).x0 > ax.get_window_extent(renderer).x1
    hollow = [ln for ln in ax.get_lines() if ln.get_markerfacecolor() == "none"]
    assert len(hollow) == 1 and hollow[0].get_xdata().tolist() == [1e5]

"""The replay and the report pages in a real browser (headless Chromium driven by Playwright).

Debian's ``chromium`` package is the browser (``.ci/run`` installs it and sets
``ADCC_REQUIRE_BROWSER=1``, so that CI fails rather than skips when it is missing). The pages
must load with no console error and no request but the page itself (everything is inlined),
draw the arm, move it with the slider to where the run recorded the tool, and carry the
numbers of the files beside them.
"""

from __future__ import annotations

import io
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from adcc.run import run_scenario, write_results
from adcc.scenario import parse_scenario
from conftest import load_shipped

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _browser_missing() -> str | None:
    if CHROMIUM is None:
        return "Debian's chromium is not installed (apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install '.[test]')"
    return None


_MISSING = _browser_missing()
if _MISSING and os.environ.get("ADCC_REQUIRE_BROWSER"):
    raise RuntimeError(f"ADCC_REQUIRE_BROWSER is set but {_MISSING}")
pytestmark = pytest.mark.skipif(_MISSING is not None, reason=_MISSING or "")

ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]  # fmt: skip
VIEW = {"width": 1000, "height": 700}


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


class Page:
    """A page opened in the browser, with what it logged and requested."""

    def __init__(self, browser, path: Path):
        self.page = browser.new_page(viewport=VIEW)
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.url = path.resolve().as_uri()
        self.page.goto(self.url)

    def foreign_requests(self) -> list[str]:
        """Requests for anything but the page itself and its inlined ``data:`` figures."""
        return [u for u in self.requests if u != self.url and not u.startswith("data:")]

    def pixels(self) -> np.ndarray:
        """The 3D pane as an (H, W, 3) float array in [0, 1]."""
        from PIL import Image

        png = self.page.locator("#meshcat-pane").screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float) / 255.0

    def settle(self) -> None:
        """Wait until the viewer has drawn two frames."""
        self.page.evaluate("() => new Promise(r => requestAnimationFrame(() => "
                           "requestAnimationFrame(r)))")  # fmt: skip


@pytest.fixture(scope="module")
def gap_run(tmp_path_factory):
    """``ur5-plane-gap`` (contact lost over the gap and regained), with its replay."""
    out = tmp_path_factory.mktemp("gap")
    result = run_scenario(parse_scenario(load_shipped("ur5-plane-gap")))
    write_results(result, out, plots=True, replay=True)
    return out, result


def _tool_pixel(px: np.ndarray) -> tuple[float, float] | None:
    """The centroid (x, y) [px] of the tool ball's magenta, or None if it is not drawn."""
    mask = (px[..., 0] > 0.8) & (px[..., 1] < 0.35) & (px[..., 2] > 0.8)
    if mask.sum() < 5:
        return None
    ys, xs = np.nonzero(mask)
    return float(xs.mean()), float(ys.mean())


def _projected(pg: Page, point: np.ndarray) -> tuple[float, float]:
    """Where the viewer's camera puts a point of adcc's world, in the pane's pixels (MeshCat's
    scene root turns adcc's z-up world into three.js's y-up one)."""
    return tuple(pg.page.evaluate(
        """(p) => { const v = new MeshCat.THREE.Vector3(p[0], p[1], p[2]);
        viewer.scene_tree.find(['adcc']).object.parent.localToWorld(v);
        v.project(viewer.camera); const c = viewer.renderer.domElement;
        return [(v.x + 1) / 2 * c.clientWidth, (1 - v.y) / 2 * c.clientHeight]; }""",
        [float(x) for x in point],
    ))  # fmt: skip


def test_replay_loads_offline_and_draws_the_arm(browser, gap_run):
    out, _ = gap_run
    pg = Page(browser, out / "replay.html")
    pg.page.wait_for_function("window.replay !== undefined")
    pg.settle()
    assert pg.errors == []
    assert pg.foreign_requests() == []
    shown = pg.pixels()
    pg.page.evaluate(
        "viewer.handle_command({type: 'set_property', path: '/adcc/robot', "
        "property: 'visible', value: false})"
    )
    pg.settle()
    hidden = pg.pixels()
    changed = (np.abs(shown - hidden).sum(axis=-1) > 0.1).mean()
    assert changed > 0.02, f"the arm covers only {changed:.2%} of the pane"
    pg.page.close()


def test_slider_moves_the_tool_to_where_the_run_recorded_it(browser, gap_run):
    out, result = gap_run
    rec = result.record
    pg = Page(browser, out / "replay.html")
    pg.page.wait_for_function("window.replay !== undefined")
    frames = pg.page.evaluate("replay.frames")
    times = np.asarray(pg.page.evaluate("replay.times"))
    assert frames == times.size and times[-1] == pytest.approx(rec.t[-1])
    seen = []
    for f in (0, frames // 2, frames - 1):
        pg.page.locator("#slider").fill(str(f))
        pg.settle()
        assert int(pg.page.locator("#slider").input_value()) == f
        i = int(np.searchsorted(rec.t, times[f]))
        drawn = _tool_pixel(pg.pixels())
        assert drawn is not None, f"no tool drawn at frame {f}"
        want = _projected(pg, rec.position[i])
        assert math.dist(drawn, want) < 3.0, (f, drawn, want)
        readout = pg.page.locator("#readout").inner_text()
        assert f"t = {rec.t[i]:.3f} s" in readout
        assert f"wanted {rec.f_nd[i]:.2f} N" in readout
        sensed = rec.signal("sensor.f_n")[i]
        assert f"measured {sensed:.2f} N" in readout and f"contact {rec.f_n[i]:.2f} N" in readout
        seen.append(drawn)
    assert math.dist(seen[0], seen[-1]) > 10.0  # the tool slid along the plane
    assert pg.errors == []
    pg.page.close()


def test_the_replay_shows_a_folder_s_text_as_text(browser, gap_run, tmp_path):
    """What the page shows of the folder (the status of metrics.json) is text, never markup:
    a status edited into HTML is shown as its characters and runs nothing."""
    out, _ = gap_run
    run = tmp_path / "run"
    shutil.copytree(out, run)
    metrics = json.loads((run / "metrics.json").read_text())
    metrics["status"] = '<img src=x onerror="document.title=1"><!--<script>'
    (run / "metrics.json").write_text(json.dumps(metrics))
    from adcc.run import write_view

    write_view(run)
    pg = Page(browser, run / "replay.html")
    pg.page.wait_for_function("window.replay !== undefined")
    assert pg.page.locator("img").count() == 0
    assert metrics["status"] in pg.page.locator("#readout").inner_text()
    assert pg.page.title().endswith("adcc replay")
    assert pg.errors == [] and pg.foreign_requests() == []
    pg.page.close()


def test_play_advances_and_stops_at_the_end(browser, gap_run):
    out, _ = gap_run
    pg = Page(browser, out / "replay.html")
    pg.page.wait_for_function("window.replay !== undefined")
    pg.page.select_option("#speed", "4")
    pg.page.click("#play")
    pg.page.wait_for_timeout(600)
    moved = int(pg.page.locator("#slider").input_value())
    assert moved > 0
    pg.page.wait_for_function("+document.getElementById('slider').value == replay.frames - 1",
                              timeout=10000)  # fmt: skip
    assert pg.page.locator("#play").inner_text().strip().endswith("play")
    pg.page.close()


def test_run_report_holds_the_numbers_of_metrics_json(browser, gap_run):
    out, _ = gap_run
    metrics = json.loads((out / "metrics.json").read_text())
    pg = Page(browser, out / "report.html")
    assert pg.errors == [] and pg.foreign_requests() == []
    assert pg.page.locator("#status").inner_text() == metrics["status"]
    cells = pg.page.eval_on_selector_all(
        "table[data-table=metrics] tbody tr",
        "rows => rows.map(r => [r.cells[0].textContent, r.cells[1].dataset.value, "
        "r.cells[2].textContent])",
    )
    numeric = {k: v for k, v in metrics.items()
               if isinstance(v, int | float) and not isinstance(v, bool)}  # fmt: skip
    assert {c[0] for c in cells} == set(numeric)
    for name, value, _ in cells:
        assert float(value) == numeric[name] or (math.isnan(numeric[name]) and value == "nan")
    units = {c[0]: c[2] for c in cells}
    assert units["force_peak"] == "N" and units["max_torque"] == "N·m"
    figures = sorted(n for n in metrics["files"] if n.endswith(".png"))
    shown = pg.page.eval_on_selector_all("figure figcaption", "c => c.map(x => x.textContent)")
    assert sorted(shown) == figures
    widths = pg.page.eval_on_selector_all("figure img", "i => i.map(x => x.naturalWidth)")
    assert min(widths) > 100  # the embedded PNGs decoded
    assert pg.page.locator("a[href='replay.html']").count() == 1
    # sorting by a metric's value, largest first
    pg.page.select_option("select[data-for=metrics]", "1")
    pg.page.check("input[data-desc-for=metrics]")
    values = pg.page.eval_on_selector_all(
        "table[data-table=metrics] tbody tr", "rows => rows.map(r => +r.cells[1].dataset.value)"
    )
    finite = [v for v in values if not math.isnan(v)]
    assert finite == sorted(finite, reverse=True)
    pg.page.close()


def _call(argv: list[str]) -> int:
    import contextlib

    from adcc.cli import main

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return main(argv)


def _table(pg: Page, name: str) -> tuple[list[str], list[list[str | None]]]:
    """A page table's header names and its cells (``data-value`` where a cell has one, else
    its text)."""
    head = pg.page.eval_on_selector_all(f"table[data-table={name}] th",
                                        "h => h.map(x => x.dataset.col)")  # fmt: skip
    rows = pg.page.eval_on_selector_all(
        f"table[data-table={name}] tbody tr",
        "rows => rows.map(r => [...r.cells].map(c => c.dataset.value ?? c.dataset.text ?? "
        "c.textContent))",
    )
    return head, rows


def _same(cell: str | None, value) -> bool:
    """Whether a page cell carries exactly ``value`` (a CSV or parquet cell)."""
    if isinstance(value, float) and math.isnan(value):
        return cell in ("nan", "", None)
    if isinstance(value, int | float | np.number) and not isinstance(value, bool):
        return cell is not None and float(cell) == float(value)
    return cell == str(value)


@pytest.fixture(scope="module")
def small_base(tmp_path_factory):
    from conftest import short_scenario, write_yaml

    root = tmp_path_factory.mktemp("pages")
    base = write_yaml(root / "base.yaml",
                      short_scenario("planar2-line-known-stiffness", duration=0.2))  # fmt: skip
    return root, base


def test_comparison_report_holds_comparison_csv_and_sorts_by_a_metric(browser, small_base):
    import pandas as pd

    root, base = small_base
    out = root / "cmp"
    rc = _call(["compare", str(base), "--controllers", "adaptive_decentralized,pd,impedance",
                "--out", str(out), "--quiet"])  # fmt: skip
    assert rc in (0, 1), rc
    csv = pd.read_csv(out / "comparison.csv")
    pg = Page(browser, out / "report.html")
    assert pg.errors == [] and pg.foreign_requests() == []
    head, rows = _table(pg, "comparison")
    assert set(head) == set(csv.columns)
    by_controller = {r[head.index("controller")]: r for r in rows}
    assert set(by_controller) == set(csv["controller"])
    for _, want in csv.iterrows():
        got = by_controller[want["controller"]]
        for col in csv.columns:
            assert _same(got[head.index(col)], want[col]), (want["controller"], col)
    # first sorted by the RMS force error (smallest first), as the page says
    k = head.index("force_rms_error")
    shown = [float(r[k]) for r in rows]
    assert shown == sorted(shown)
    # sorted by another metric, largest first
    pg.page.select_option("select[data-for=comparison]", str(head.index("force_peak")))
    pg.page.check("input[data-desc-for=comparison]")
    _, rows = _table(pg, "comparison")
    peaks = [float(r[head.index("force_peak")]) for r in rows]
    assert peaks == sorted(peaks, reverse=True)
    shown = pg.page.eval_on_selector_all("figure figcaption", "c => c.map(x => x.textContent)")
    assert sorted(shown) == sorted(p.name for p in out.glob("compare-*.png"))
    pg.page.close()


def test_sweep_report_lists_the_summary_and_every_run_not_ok(browser, small_base):
    import pandas as pd

    from conftest import write_yaml

    root, base = small_base
    sweep = write_yaml(root / "sweep.yaml", {
        "base": base.name, "grid": {"surface.stiffness": [1e4, 3e4, 1e12]},
        "controllers": ["adaptive_decentralized", "pd"]})  # fmt: skip
    out = root / "sweep"
    _call(["sweep", str(sweep), "--out", str(out), "--quiet", "--workers", "1"])
    results = pd.read_parquet(out / "results.parquet")
    summary = pd.read_csv(out / "summary.csv")
    pg = Page(browser, out / "report.html")
    assert pg.errors == [] and pg.foreign_requests() == []
    failed = results[results["status"] != "ok"]
    assert len(failed) > 0  # the 1e12 N/m points at least
    head, rows = _table(pg, "failures")
    assert sorted(r[head.index("point_id")] for r in rows) == sorted(failed["point_id"])
    for r in rows:
        want = failed[failed["point_id"] == r[head.index("point_id")]].iloc[0]
        for col in ("controller", "surface.stiffness", "status", "message"):
            assert _same(r[head.index(col)], want[col]), col
    head, rows = _table(pg, "summary")
    assert len(rows) == len(summary)
    for r, (_, want) in zip(rows, summary.iterrows(), strict=True):
        for col in summary.columns:
            assert _same(r[head.index(col)], want[col]), col
    status = pg.page.locator("#status").inner_text()
    assert status == f"{len(failed)} of {len(results)} runs not ok"
    pg.page.close()


def test_study_report_holds_residual_csv(browser, small_base):
    import pandas as pd

    from conftest import short_scenario, write_yaml

    root, _ = small_base
    data = short_scenario("planar2-line-unknown-stiffness", {"simulation.physics_dt": 1e-3},
                          duration=0.3)  # fmt: skip
    base = write_yaml(root / "unknown.yaml", data)
    out = root / "study"
    rc = _call(["study", "residual", str(base), "--stiffness", "1e4", "1e5", "--lambda-f", "1",
                "--out", str(out), "--quiet", "--workers", "1"])  # fmt: skip
    assert rc == 0
    csv = pd.read_csv(out / "residual.csv")
    pg = Page(browser, out / "report.html")
    assert pg.errors == [] and pg.foreign_requests() == []
    head, rows = _table(pg, "residual")
    assert head == list(csv.columns) and len(rows) == len(csv)
    for r, (_, want) in zip(rows, csv.iterrows(), strict=True):
        for col in csv.columns:
            assert _same(r[head.index(col)], want[col]), col
    assert pg.page.eval_on_selector_all("figure img", "i => i.map(x => x.naturalWidth)")[0] > 100
    pg.page.close()

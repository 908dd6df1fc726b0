"""Size and opening time of ``replay.html`` (``adcc view``, :mod:`adcc.replay`).

Targets (issue #24): a 10 s UR5 run's replay under 5 MB with the UR5's visual meshes, and a
120 s run's replay open (the scene built, the first frame drawn) in under 3 s in a browser.
Runs the main job's scenario with ``task.duration`` set to each length, writes its replay, and
opens it in headless Chromium (Debian's package, driven by Playwright) several times.

Usage::

    python benchmarks/bench_replay.py [--durations 10 120] [--repeat 3] [--scenario PATH]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]  # fmt: skip


def _open_times(page_path: Path, repeat: int) -> list[float]:
    """Seconds from navigation to the player's first frame, ``repeat`` times (new page each)."""
    from playwright.sync_api import sync_playwright

    times = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
        for _ in range(repeat):
            page = browser.new_page(viewport={"width": 1000, "height": 700})
            t0 = time.perf_counter()
            page.goto(page_path.as_uri())
            page.wait_for_function("window.replay !== undefined", timeout=60000)
            page.evaluate("() => new Promise(r => requestAnimationFrame(r))")
            times.append(time.perf_counter() - t0)
            page.close()
        browser.close()
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", type=float, nargs="+", default=[10.0, 120.0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios/ur5-plane-known-stiffness.yaml"))
    args = ap.parse_args()

    from adcc.replay import compute_scene, write_replay
    from adcc.run import run_scenario
    from adcc.scenario import load_yaml, merge_updates, parse_scenario

    text = Path(args.scenario).read_text()
    print(f"{'duration [s]':>12} {'frames':>7} {'size [MB]':>9} {'build [s]':>9} "
          f"{'open median [s]':>15} {'open max [s]':>12}")  # fmt: skip
    for duration in args.durations:
        scn = parse_scenario(merge_updates(load_yaml(text), {"task": {"duration": duration}}))
        result = run_scenario(scn)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            setup = result.setup
            scene = compute_scene(setup.robot, setup.contact, result.record, result.status,
                                  scn.name)  # fmt: skip
            write_replay(scene, tmp)
            build = time.perf_counter() - t0
            page = Path(tmp) / "replay.html"
            size = page.stat().st_size / 1e6
            opens = _open_times(page, args.repeat)
        print(f"{duration:12.0f} {scene.t.size:7d} {size:9.2f} {build:9.2f} "
              f"{statistics.median(opens):15.2f} {max(opens):12.2f}")  # fmt: skip


if __name__ == "__main__":
    main()

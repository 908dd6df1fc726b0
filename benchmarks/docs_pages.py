"""Screenshots of the pages adcc writes (docs/figures/page-*.png, shown in README and
docs/viewing.md): the replay of ``ur5-plane-gap`` over its gap, and the report pages of a run,
a comparison, a sweep and a residual study. Headless Chromium (Debian's package) via Playwright.

Usage (from the repository root, adcc installed)::

    python benchmarks/docs_pages.py [--out docs/figures] [--work runs/docs-pages]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]  # fmt: skip


def adcc(*argv: str) -> None:
    subprocess.run([sys.executable, "-m", "adcc", *argv, "--quiet"], check=False, cwd=ROOT)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs/figures"))
    ap.add_argument("--work", default=str(ROOT / "runs/docs-pages"))
    args = ap.parse_args()
    out, work = Path(args.out), Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    sc = ROOT / "scenarios"
    adcc("run", str(sc / "ur5-plane-gap.yaml"), "--out", str(work / "gap"), "--replay")
    adcc(
        "compare",
        str(sc / "ur5-plane-known-stiffness.yaml"),
        "--controllers",
        "adaptive_decentralized,pd_gravity,impedance,computed_torque",
        "--out",
        str(work / "cmp"),
    )
    sweep = work / "sweep.yaml"
    sweep.write_text(f"base: {sc / 'planar2-line-known-stiffness.yaml'}\n"
                     "grid: {surface.stiffness: [3.0e3, 1.0e4, 3.0e4], robot.payload: [0.0, 0.5]}\n"
                     "controllers: [adaptive_decentralized, pd]\n")  # fmt: skip
    adcc("sweep", str(sweep), "--out", str(work / "sweep"))
    adcc("study", "residual", str(sc / "planar2-line-unknown-stiffness.yaml"), "--stiffness",
         "1e3", "1e4", "1e5", "--lambda-f", "0.3", "1", "--duration", "6", "--out",
         str(work / "study"))  # fmt: skip

    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
        page = browser.new_page(viewport={"width": 1100, "height": 720})
        page.goto((work / "gap" / "replay.html").resolve().as_uri())
        page.wait_for_function("window.replay !== undefined")
        times = page.evaluate("replay.times")
        frame = min(range(len(times)), key=lambda k: abs(times[k] - 4.6))  # over the gap
        page.locator("#slider").fill(str(frame))
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => "
                      "requestAnimationFrame(r)))")  # fmt: skip
        page.screenshot(path=str(out / "page-replay.png"))
        for name, folder in (("run", "gap"), ("compare", "cmp"), ("sweep", "sweep"),
                             ("study", "study")):  # fmt: skip
            page = browser.new_page(viewport={"width": 1100, "height": 900})
            page.goto((work / folder / "report.html").resolve().as_uri())
            page.screenshot(path=str(out / f"page-report-{name}.png"))
        browser.close()
    for f in sorted(out.glob("page-*.png")):
        print(f"wrote {f.relative_to(ROOT) if f.is_relative_to(ROOT) else f}")


if __name__ == "__main__":
    main()

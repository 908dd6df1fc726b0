"""How long a run's figures take: :func:`adcc.plots.plot_run` timed on one run.

The scenario (default the main job, ``scenarios/ur5-plane-known-stiffness.yaml``: its five
PNGs) is run once; then ``plot_run`` writes its figures ``--repeat`` times into a temporary
folder. The first call is timed apart (it imports matplotlib and builds its font cache in
this process); the script prints the first call's time and the median and max of the others,
and the median and max of all calls, the first included [s]: wall-clock time, and the
process's CPU time (less affected by other load on a shared machine).

Usage: python benchmarks/bench_figures.py [--scenario PATH] [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "ur5-plane-known-stiffness.yaml"


def main() -> None:
    """Run the scenario once, then time ``plot_run`` on it and print the times [s]."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=SCENARIO)
    parser.add_argument("--repeat", type=int, default=7, help="calls of plot_run (>= 2)")
    args = parser.parse_args()
    from adcc.run import run_scenario

    result = run_scenario(args.scenario)
    from adcc.plots import plot_run  # imported after the run: its import is not timed

    wall, cpu = [], []
    names: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(max(2, args.repeat)):
            t0, c0 = time.perf_counter(), time.process_time()
            names = plot_run(result, tmp)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        sizes = [(Path(tmp) / n).stat().st_size for n in names]
    print(f"{args.scenario.name}: {len(names)} figures ({', '.join(names)}), "
          f"{sum(sizes) / 1e3:.0f} kB")  # fmt: skip
    for what, times in (("wall", wall), ("cpu", cpu)):
        rest = times[1:]
        print(
            f"{what:4}  first call {times[0]:.3f} s; later calls median "
            f"{statistics.median(rest):.3f} s, max {max(rest):.3f} s ({len(rest)} calls); "
            f"all calls median {statistics.median(times):.3f} s, max {max(times):.3f} s"
        )


if __name__ == "__main__":
    main()

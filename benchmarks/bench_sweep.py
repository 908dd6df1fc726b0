"""Wall time of ``adcc sweep``: Monte Carlo runs of a 10 s UR5 scenario at 1 kHz (the paper's
servo, known stiffness) with random payload, stiffness and disturbance.

1. The local pool (``adcc sweep`` as a user types it, ``--no-plots``, default workers: the
   cores) over ``--runs`` draws (the issue's case: 1,000 runs, target under 60 s on the 2-core
   machine). With fewer runs the time of 1,000 is extrapolated from the rate measured after
   the first run (the workers' start-up is counted once).
2. Where the time of one run goes, from the table (``build_time``: robot, identification,
   planning and checks; ``wall_time``: the simulation loop) and, in this process on a few
   points, the share of the planner itself (``KnownStiffnessPlanner.compute_reference``,
   timed by wrapping it here; the planner's code is not changed).
3. The floor: 1,000 times the Pinocchio calls of one run's loop alone (``floor_rtf`` of
   ``bench_sampled.py``), shared by the workers with a perfect speed-up: no sweep of these runs
   that simulates with RK4 at 1 kHz on this machine can be faster.
4. A Dask LocalCluster with 1 and with 2 workers over ``--dask-runs`` draws (speed-up), each
   cluster started and its workers warmed before the clock starts (``--dask-runs 0``: skipped).

The compiled laws are loaded from the disk cache (warmed first). Usage:
python benchmarks/bench_sweep.py [--runs 1000] [--dask-runs 100] [--profile-points 10]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from adcc.scenario import load_yaml

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "ur5-plane-known-stiffness.yaml"
DURATION = 10.0  # [s]
DRAWS = {
    "robot.payload": {"uniform": [0.0, 1.0]},  # [kg]
    "surface.stiffness": {"loguniform": [3.0e3, 3.0e4]},  # [N/m]
    "plant.disturbance.constant": {"uniform": [0.0, 0.4]},  # [N·m]
    "plant.disturbance.velocity": {"uniform": [0.0, 0.04]},  # [N·m·s/rad]
}
TARGET = 60.0  # [s] for 1,000 runs


def write_sweep(folder: Path, runs: int, seed: int = 0) -> Path:
    """The benchmark's base scenario and sweep file in ``folder``; returns the sweep file."""
    data = load_yaml(SCENARIO.read_text())
    data["task"]["duration"] = DURATION
    data["simulation"]["control_rate"] = 1000
    (folder / "base.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    sweep = {"base": "base.yaml", "random": {"samples": runs, "seed": seed, "draws": DRAWS}}
    path = folder / f"mc{runs}.yaml"
    path.write_text(yaml.safe_dump(sweep, sort_keys=False))
    return path


def warm_cache(sweep: Path):
    """Compile (or load) the laws once, in this process, on the first point; its setup."""
    from adcc.run import run_setup
    from adcc.scenario import build_setup, parse_scenario
    from adcc.sweep import expand, load_sweep

    run = expand(load_sweep(sweep))[0]
    setup = build_setup(parse_scenario(run.scenario))
    run_setup(setup)
    return setup


def time_cli(sweep: Path, out: Path, extra: list[str]) -> float:
    """Seconds of ``python -m adcc sweep`` (start-up of Python and the workers included)."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "adcc", "sweep", str(sweep), "--out", str(out),
                    "--quiet", "--no-plots", *extra], check=True, capture_output=True)  # fmt: skip
    return time.perf_counter() - t0


def planning_share(sweep: Path, points: int) -> tuple[float, float, float]:
    """Median per point [s] of building the setup, of planning within it, and of simulating."""
    from adcc.planning import KnownStiffnessPlanner
    from adcc.run import run_setup
    from adcc.scenario import build_setup, parse_scenario
    from adcc.sweep import expand, load_sweep

    spent = []
    original = KnownStiffnessPlanner.compute_reference

    def timed(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original(self, *args, **kwargs)
        finally:
            spent.append(time.perf_counter() - t0)

    KnownStiffnessPlanner.compute_reference = timed
    build, plan, sim = [], [], []
    try:
        for run in expand(load_sweep(sweep))[:points]:
            spent.clear()
            t0 = time.perf_counter()
            setup = build_setup(parse_scenario(run.scenario))
            t1 = time.perf_counter()
            run_setup(setup)
            t2 = time.perf_counter()
            build.append(t1 - t0)
            plan.append(sum(spent))
            sim.append(t2 - t1)
    finally:
        KnownStiffnessPlanner.compute_reference = original
    return float(np.median(build)), float(np.median(plan)), float(np.median(sim))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="runs on the local pool (1000)")
    ap.add_argument("--dask-runs", type=int, default=100,
                    help="runs on a Dask LocalCluster of 1, then 2 workers (100)")  # fmt: skip
    ap.add_argument("--profile-points", type=int, default=10,
                    help="points timed in this process for the planning share (10)")  # fmt: skip
    ap.add_argument("--workers", type=int, default=None, help="local workers (the cores)")
    args = ap.parse_args(argv)
    from adcc.sweep import expand, load_sweep, read_table, run_sweep
    from adcc.sweep.execute import dask_client, default_workers, run_task, task_of

    workers = args.workers or default_workers()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sweep = write_sweep(tmp, args.runs)
        first = warm_cache(sweep)
        print(f"UR5, {DURATION:g} s at 1 kHz, known stiffness; draws: "
              + ", ".join(f"{k} {v}" for k, v in DRAWS.items()))  # fmt: skip
        load = os.getloadavg()[0]
        print(f"load average before: {load:.2f} on {os.cpu_count()} cores"
              + ("  (other processes are running: the times are not clean)" if load > 0.5
                 else ""))  # fmt: skip
        # 1. the local pool
        (tmp / "one").mkdir()
        one = write_sweep(tmp / "one", 1)
        start = time_cli(one, tmp / "out-one", ["--workers", str(workers)])  # start-up + 1 run
        wall = time_cli(sweep, tmp / "out", ["--workers", str(workers)])
        table = read_table(tmp / "out")
        ok = int((table["status"] == "ok").sum())
        per_run = (wall - start) / max(args.runs - 1, 1)
        print(f"\nlocal pool, {workers} workers: {args.runs} runs in {wall:.1f} s "
              f"({ok} ok); start-up and first run {start:.1f} s, then "
              f"{per_run * 1e3:.1f} ms per run")  # fmt: skip
        if args.runs != 1000:
            est = start + per_run * 999
            flag = "ok" if est <= TARGET else "ABOVE TARGET"
            print(f"  1,000 runs extrapolated: {est:.0f} s (target {TARGET:g} s)  {flag}")
        else:
            flag = "ok" if wall <= TARGET else "ABOVE TARGET"
            print(f"  target {TARGET:g} s  {flag}")
        if workers > 1:  # the pool's own scaling, on at most 200 runs
            (tmp / "scale").mkdir()
            few = write_sweep(tmp / "scale", min(args.runs, 200))
            n_few = min(args.runs, 200)
            t1 = time_cli(few, tmp / "out-scale1", ["--workers", "1"])
            tn = time_cli(few, tmp / f"out-scale{workers}", ["--workers", str(workers)])
            print(
                f"  local pool on {n_few} runs: 1 worker {t1:.1f} s, {workers} workers "
                f"{tn:.1f} s: {t1 / tn:.2f}× (load average now {os.getloadavg()[0]:.2f})"
            )
        b = table["build_time"].to_numpy(dtype=float)
        s = table["wall_time"].to_numpy(dtype=float)
        print(f"  per run in the workers (median): build {np.median(b) * 1e3:.0f} ms, "
              f"simulation loop {np.median(s) * 1e3:.0f} ms; build is "
              f"{100 * b.sum() / (b.sum() + s.sum()):.0f} % of the two")  # fmt: skip
        # 2. planning within the build
        bt, pt, st = planning_share(sweep, args.profile_points)
        print(f"  in one process, {args.profile_points} points (median): build_setup "
              f"{bt * 1e3:.0f} ms, of which planning (compute_reference) {pt * 1e3:.0f} ms; "
              f"run_setup {st * 1e3:.0f} ms (loop, metrics, plausibility)")  # fmt: skip
        # 3. the floor: the loop's Pinocchio calls alone, perfectly shared by the workers
        from bench_sampled import floor_rtf

        floor = 1000 * DURATION / floor_rtf(first, DURATION) / workers
        print(f"  floor: the Pinocchio calls of 1,000 loops alone on {workers} workers (perfect "
              f"speed-up) take {floor:.0f} s (target {TARGET:g} s)")  # fmt: skip
        if args.dask_runs <= 0:
            return 0
        # 4. Dask LocalCluster, 1 and 2 workers (started and warmed before the clock starts)
        (tmp / "dask").mkdir()
        dspec = load_sweep(write_sweep(tmp / "dask", args.dask_runs))
        druns = expand(dspec)
        times = {}
        for n in (1, 2):
            print(f"  (load average before: {os.getloadavg()[0]:.2f})")
            t0 = time.perf_counter()
            with dask_client("local", n) as client:
                t1 = time.perf_counter()
                client.run(run_task, task_of(druns[0]))  # each worker loads the laws once
                t2 = time.perf_counter()
                run_sweep(dspec, tmp / f"out-dask{n}", client=client, plots=False, runs=druns)
                times[n] = time.perf_counter() - t2
            print(f"Dask LocalCluster, {n} worker(s): {args.dask_runs} runs in {times[n]:.1f} s "
                  f"({times[n] / args.dask_runs * 1e3:.0f} ms per run; cluster start "
                  f"{t1 - t0:.1f} s and warm-up {t2 - t1:.1f} s not counted)")  # fmt: skip
        print(f"  speed-up 1 → 2 workers: {times[1] / times[2]:.2f}×")
    return 0


if __name__ == "__main__":
    sys.exit(main())

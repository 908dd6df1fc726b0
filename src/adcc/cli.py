"""Command-line interface: ``adcc run | validate | robots | compare | sweep | study residual |
export``.

Bad input (any :class:`adcc.AdccError`) prints one line ``adcc: error: …`` on stderr and exits
with code 2, without a traceback and without writing into the output folder. A run that diverges
is a result: its folder is written (``"status": "diverged"`` in metrics.json), one line ``adcc:
diverged: …`` is printed and the exit code is 3. A run that finishes but that a real arm could
not have made (:mod:`adcc.plausibility`) is written with ``"status": "implausible"``, one line
``adcc: implausible: …`` per reason, exit code 4. ``adcc compare`` exits 0 when the comparison
is written, even if some controllers were refused or diverged (their rows say so). ``adcc
sweep`` exits 0 when the sweep is done and its summaries are written, whatever the runs'
statuses (failed runs are rows); interrupted (Ctrl-C) it exits 130, and the same command resumes
it.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings
from pathlib import Path

from adcc import __version__
from adcc.exceptions import AdccError

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130
EXIT_IMPLAUSIBLE = 4

#: What a run says while numba compiles the laws into an empty cache (on the 2-core machine:
#: 99 s for the main job, measured once; the online planner's laws later take about 9 s more).
COMPILING = "adcc: compiling the laws (once after an install, about 100 s)...\n"


class _Parser(argparse.ArgumentParser):
    """argparse with adcc's error format: one line naming what is wrong and where the help
    is, exit code 2 (argparse itself prints the whole usage block first)."""

    def error(self, message: str):
        where = self.prog.partition(" ")[2]  # the subcommand, "" for adcc itself
        head = f"{where}: " if where else ""
        self.exit(EXIT_USAGE, f"adcc: error: {head}{message} (see '{self.prog} -h')\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``adcc`` (a factory, so tests and docs can inspect it)."""
    parser = _Parser(
        prog="adcc",
        description="Adaptive decentralized compliant control of robot manipulators.",
    )
    parser.add_argument("--version", action="version", version=f"adcc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p_run = sub.add_parser("run", help="simulate a scenario and write metrics, series, figures")
    p_run.add_argument("scenario", help="scenario YAML file")
    p_run.add_argument("--out", help="output folder (default runs/<scenario name>/)")
    p_run.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p_run.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p_run.add_argument("--replay", action="store_true",
                       help="also write replay.html, the run in 3D in a browser "
                       "(as adcc view)")  # fmt: skip
    p_run.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                       help="override a scenario field, e.g. --set task.duration=2.0 (the "
                       "value is read as YAML; repeatable)")  # fmt: skip

    p_val = sub.add_parser("validate", help="check a scenario file without running it")
    p_val.add_argument("scenario", nargs="?", help="scenario YAML file")
    p_val.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                       help="override a scenario field, as adcc run --set")  # fmt: skip
    p_val.add_argument("--schema", action="store_true",
                       help="print the JSON Schema of a scenario file (every registered part) "
                       "and exit")  # fmt: skip

    sub.add_parser("robots", help="list the robot models of the registry")
    p_view = sub.add_parser("view", help="write replay.html into a run folder: the run in 3D, "
                            "offline in any browser")  # fmt: skip
    p_view.add_argument("run_dir", metavar="RUN_DIR", help="a folder written by adcc run")

    p_exp = sub.add_parser("export", help="write each joint's servo as code for a joint drive "
                           "(C99: header, source, parameters, Makefile)")  # fmt: skip
    p_exp.add_argument("scenario", help="scenario YAML file (a per-joint controller)")
    p_exp.add_argument("--target", default="c", help="what to write: c (default)")
    p_exp.add_argument("--out", required=True, help="output folder (replaced as a whole set)")
    p_exp.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                       help="override a scenario field, as adcc run --set")  # fmt: skip

    p_cmp = sub.add_parser(
        "compare",
        help="run a scenario once per controller; write comparison.csv, .md and overlay figures",
    )
    p_cmp.add_argument("scenario", help="scenario YAML file")
    p_cmp.add_argument(
        "--controllers",
        help="controller types separated by commas, e.g. adaptive_decentralized,pd (default with "
        "--engines: the scenario's controller)",
    )  # fmt: skip
    p_cmp.add_argument(
        "--engines",
        help="engines separated by commas, e.g. pinocchio,mujoco: every controller on each "
        "(default: the scenario's simulation.engine)",
    )  # fmt: skip
    p_cmp.add_argument("--out", help="output folder (default runs/<scenario name>-compare/)")
    p_cmp.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p_cmp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p_cmp.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                       help="override a scenario field for every controller, as adcc run "
                       "--set does (repeatable)")  # fmt: skip

    p_sw = sub.add_parser(
        "sweep",
        help="run a scenario over a grid and random draws; write results.parquet, summaries",
    )
    p_sw.add_argument("sweep", help="sweep YAML file (base, grid, random, controllers)")
    p_sw.add_argument("--out", help="output folder (default runs/<sweep file name>/)")
    p_sw.add_argument("--workers", help="local worker processes (default: the cores; with "
                      "--scheduler local, the LocalCluster's workers)")  # fmt: skip
    p_sw.add_argument("--scheduler", metavar="ADDRESS|local",
                      help="run on a Dask cluster: a scheduler's address, or local to start a "
                      "LocalCluster")  # fmt: skip
    p_sw.add_argument("--keep-timeseries", action="store_true",
                      help="keep each run's time series (series/<point_id>.npz)")  # fmt: skip
    p_sw.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p_sw.add_argument("--quiet", action="store_true", help="no progress on stderr")

    p_study = sub.add_parser("study", help="run a scenario over a grid of parameters")
    study_sub = p_study.add_subparsers(dest="study", required=True)
    p_res = study_sub.add_parser(
        "residual",
        help="residual force error of the paper's generator (Theorem 3.2) vs its closed form",
    )
    p_res.add_argument("scenario", help="scenario YAML file (unknown stiffness or not)")
    p_res.add_argument("--stiffness", type=float, nargs="+", default=[1e3, 1e4, 1e5],
                       help="k_f values [N/m] (default 1e3 1e4 1e5)")  # fmt: skip
    p_res.add_argument("--lambda-f", type=float, nargs="+", default=[0.3, 1.0, 3.0],
                       help="λ_f values [1/s] (default 0.3 1 3)")  # fmt: skip
    p_res.add_argument("--duration", type=float, help="override task.duration [s]")
    p_res.add_argument("--out", help="output folder (default runs/<scenario name>-residual/)")
    p_res.add_argument("--workers", help="local worker processes (default: the cores)")
    p_res.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return parser


class _Progress:
    """A run's progress (:class:`adcc.progress.Progress`, in percent of the simulated time),
    called with the share done [0, 1]; the bar ends at 100 %."""

    def __init__(self, label: str, enabled: bool):
        from adcc.progress import Progress

        self.bar = Progress(label, 100, "%", enabled)

    def __call__(self, fraction: float) -> None:
        self.bar.set(int(fraction * 100))
        if fraction >= 1.0:
            self.bar.close()


def _check_out(out: Path) -> None:
    """Refuse an output folder that cannot take a result, before any time is spent (a folder is
    made where it would be written, and removed: :func:`adcc.run.check_out_dir`)."""
    from adcc.run import check_out_dir

    check_out_dir(out)


def _cmd_run(args) -> int:
    from adcc._jit import cache_is_cold
    from adcc.run import run_setup, summary_lines, write_results
    from adcc.scenario import input_warnings, load_scenario

    scn = _scenario_with_overrides(args.scenario, args.set) if args.set else \
        load_scenario(args.scenario)  # fmt: skip
    if cache_is_cold() and not args.quiet:  # after the schema check: a bad file says one line
        sys.stderr.write(COMPILING)
    from adcc.scenario.build import compile_ahead

    compile_ahead(scn)  # the first run after an install: the engine compiles meanwhile
    setup = _build(scn, args.scenario)
    for line in input_warnings(setup):  # warnings are not progress: --quiet keeps them
        sys.stderr.write(f"adcc: warning: {line}\n")
    name = setup.scenario.name
    out = Path(args.out) if args.out else Path("runs") / name
    _check_out(out)
    result = run_setup(setup, _Progress(f"adcc run {name}", not args.quiet))
    with warnings.catch_warnings(record=True) as caught:  # a replay that cannot be made
        warnings.simplefilter("always", UserWarning)
        write_results(result, out, plots=not args.no_plots, replay=args.replay)
    for w in caught:
        if issubclass(w.category, UserWarning):
            sys.stderr.write(f"adcc: warning: {w.message}\n")
    coupling = setup.coupling
    if coupling is not None and not coupling.proof_holds:
        sys.stderr.write(f"adcc: warning: coupling check: {coupling.describe()}\n")
    for line in result.warnings:  # the generic checks' and the parts' (adcc.report)
        sys.stderr.write(f"adcc: warning: {line}\n")
    rec = result.record
    if rec.status != "ok":
        print(f"wrote {out}/")
        sys.stderr.write(
            f"adcc: {rec.status}: {name}: {rec.reason} at t = {rec.stop_time:.4f} s; the "
            f"series up to then are in {out}/ ("
            + (
                "a longer simulation.max_wall_time, looser tolerances or another solver"
                if rec.status == "stalled"
                else "lower the gains or the physics step"
            )
            + ")\n"
        )
        return EXIT_DIVERGED
    for line in summary_lines(result, out):
        print(line)
    print(f"wrote {out}/")
    if result.implausible:
        for reason in result.implausible:
            sys.stderr.write(f"adcc: implausible: {name}: {reason}\n")
        return EXIT_IMPLAUSIBLE
    return EXIT_OK


def _scenario_with_overrides(path: str, assignments: list[str]):
    """The scenario of a file with ``--set dotted.field=value`` overrides applied (validated).

    Raises:
        ConfigError: a bad assignment, file or field (before anything is simulated).
    """
    from adcc.exceptions import ConfigError
    from adcc.scenario import YAMLError, load_yaml, parse_scenario, read_scenario_text
    from adcc.sweep.spec import apply_overrides, parse_assignment

    overrides = dict(parse_assignment(text) for text in assignments)  # the last one wins
    p = Path(path)
    text = read_scenario_text(p)  # size cap, UTF-8, as for a file without --set
    try:
        data = load_yaml(text, source=str(p))
    except YAMLError:
        raise ConfigError("scenario", str(p), "valid YAML") from None
    if not isinstance(data, dict):
        raise ConfigError("scenario", type(data).__name__, "a mapping of fields")
    return parse_scenario(apply_overrides(data, overrides))


def _build(scn, path):
    """build_setup(scn), with any unexpected error as a ConfigError naming the file."""
    from adcc.scenario.build import build_from

    return build_from(scn, path)


def _cmd_validate(args) -> int:
    from adcc.scenario import input_warnings, load_scenario

    if args.schema:
        import json

        from adcc.scenario import scenario_json_schema

        print(json.dumps(scenario_json_schema(), indent=2))
        return EXIT_OK
    if args.scenario is None:
        from adcc.exceptions import ConfigError

        raise ConfigError("scenario", None, "a scenario YAML file (or --schema)")
    scn = _scenario_with_overrides(args.scenario, args.set) if args.set else \
        load_scenario(args.scenario)  # fmt: skip
    setup = _build(scn, args.scenario)
    for line in input_warnings(setup):
        sys.stderr.write(f"adcc: warning: {line}\n")
    s = setup.scenario
    print(
        f"{args.scenario}: ok ({s.name}: robot {setup.robot.name}, {setup.robot.nq} joints, "
        f"surface {s.surface.shape}, {s.task.duration:g} s, {s.simulation.mode} mode)"
    )
    c = setup.coupling
    if c is not None:
        print(
            f"coupling (derivation §8, {c.postures} planned postures): sampled damping "
            f"{c.damping:.3g} (needs < 2), lambda_max(M (gamma K_D)^-1) "
            f"{c.lyapunov_ratio:.3g} (needs < 1), mu {c.mu_min:.3g}..{c.mu_max:.3g}"
        )
        if not c.proof_holds:
            sys.stderr.write(f"adcc: warning: coupling check: {c.describe()}\n")
    return EXIT_OK


def _cmd_export(args) -> int:
    from adcc.exceptions import ConfigError
    from adcc.export import TARGETS, export_scenario
    from adcc.scenario import load_scenario

    if args.target not in TARGETS:  # before anything is built
        raise ConfigError("--target", args.target, f"one of {list(TARGETS)}")
    scn = _scenario_with_overrides(args.scenario, args.set) if args.set else \
        load_scenario(args.scenario)  # fmt: skip
    setup = _build(scn, args.scenario)
    files = export_scenario(setup, args.out, args.target)
    print(
        f"{scn.name}: {setup.controller.name}, {setup.controller.n} joint servos "
        f"({len(files)} files; build: make -C {args.out})"
    )
    print(f"wrote {args.out}/")
    return EXIT_OK


def _cmd_view(args) -> int:
    from adcc.run import write_view

    path = write_view(args.run_dir)
    print(f"wrote {path} (open it in a browser)")
    return EXIT_OK


def _cmd_robots(args) -> int:
    from adcc.robots import describe_robots

    for name, desc in describe_robots():
        print(f"{name:10s} {desc}")
    return EXIT_OK


def _cmd_compare(args) -> int:
    from adcc._jit import cache_is_cold
    from adcc.compare import (
        format_row,
        parse_controllers,
        parse_engines,
        run_comparison,
        write_comparison,
    )
    from adcc.exceptions import ConfigError
    from adcc.scenario import load_scenario

    if args.controllers is None and args.engines is None:  # argparse's own wording
        _Parser(prog="adcc compare").error("one of the arguments --controllers --engines is "
                                           "required")  # fmt: skip
    names = parse_controllers(args.controllers) if args.controllers is not None else None
    engines = parse_engines(args.engines) if args.engines is not None else None
    scn = _scenario_with_overrides(args.scenario, args.set) if args.set else \
        load_scenario(args.scenario)  # fmt: skip
    if names is None:
        names = [scn.controller.type]
    runs = len(names) * (1 if engines is None else len(engines))
    out = Path(args.out) if args.out else Path("runs") / f"{scn.name}-compare"
    _check_out(out)
    if cache_is_cold() and not args.quiet:
        sys.stderr.write(COMPILING)

    from adcc.progress import Progress

    bar = Progress(f"adcc compare {scn.name}", runs, "run", not args.quiet)
    shown = 1 if engines is None else len(engines)

    def progress(row, done: int, total: int) -> None:
        if not args.quiet:  # each row's result, and the bar
            bar.write(f"adcc compare {scn.name} [{done}/{total}] {format_row(row, shown)}")
        bar.update(1, failed=row.status != "ok")

    try:
        study = run_comparison(scn, names, progress, engines)
    finally:
        bar.close()
    if all(row.status == "refused" for row in study.rows):  # nothing ran: bad input
        first = study.rows[0]
        raise ConfigError("--controllers", args.controllers,
                          "at least one controller that this scenario can be built for",
                          hint=f"{first.controller}: {first.message}")  # fmt: skip
    write_comparison(study, out, plots=not args.no_plots)
    if any(row.result is not None and row.result.record.info.get("dynamics") == "python"
           for row in study.rows):  # fmt: skip
        from adcc import dynamics

        sys.stderr.write(
            "adcc: warning: Pinocchio is called through its Python bindings "
            f"({dynamics.fallback_reason()}); the runs and the step costs of model-based "
            "controllers are slower than with the compiled shim\n"
        )
    print(f"wrote {out}/")
    return EXIT_OK


#: The most local workers per core (``--workers``): the runs are CPU-bound, so more than one
#: per core only shares the cores; a few per core are allowed for a shared machine's test.
WORKERS_PER_CORE = 4


def _parse_workers(text: str | None) -> int | None:
    from adcc.exceptions import ConfigError
    from adcc.sweep.execute import default_workers

    if text is None:
        return None
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise ConfigError("--workers", text, "an integer >= 1")
    cores = default_workers()
    if n > WORKERS_PER_CORE * cores:
        raise ConfigError("--workers", text, f"at most {WORKERS_PER_CORE * cores} "
                          f"({WORKERS_PER_CORE} per core; this machine gives {cores})",
                          hint="the runs are CPU-bound: more workers than cores only share "
                          "them")  # fmt: skip
    return n


def _check_options(args) -> None:
    """Refuse an empty ``--out`` or ``--scheduler`` and a bad ``--workers`` before anything
    starts (a process, a file, an allocation)."""
    from adcc.exceptions import ConfigError

    for option in ("out", "scheduler"):
        value = getattr(args, option, None)
        if value is not None and not str(value).strip():
            what = "a folder" if option == "out" else "a scheduler's address or local"
            raise ConfigError(f"--{option}", value, what,
                              hint=f"leave --{option} out for its default")  # fmt: skip
    _parse_workers(getattr(args, "workers", None))


def _cmd_sweep(args) -> int:
    from adcc.exceptions import ConfigError
    from adcc.sweep.execute import LocalPool, default_workers  # (no numba, no pydantic yet)

    workers = _parse_workers(args.workers)
    if workers is not None and args.scheduler not in (None, "local"):
        raise ConfigError("--workers", args.workers, "no --workers with a scheduler's address",
                          hint="the cluster has its own workers")  # fmt: skip
    spec = _load_sweep(args.sweep)  # the file and its run count, before any process starts
    if args.keep_timeseries:  # and the disk its series need (from the base; each run's later)
        from adcc.sweep import joints_of
        from adcc.sweep.store import check_series_space, series_bytes

        out = Path(args.out) if args.out else Path("runs") / spec.name
        size = series_bytes(spec.base, joints_of(spec.base))
        check_series_space(out, [size] * spec.size)
    if args.scheduler is None:  # the workers start Python while the points are validated
        with LocalPool(min(workers or default_workers(), spec.size)) as pool:
            return _sweep(args, spec, workers, pool)
    return _sweep(args, spec, workers, None)


def _load_sweep(path):
    from adcc.sweep import load_sweep

    return load_sweep(path)


def _sweep(args, spec, workers: int | None, pool) -> int:
    """``adcc sweep`` once the sweep file is read: validate, run, summarize."""
    import contextlib

    from adcc._jit import cache_is_cold
    from adcc.sweep import check_builds, expand, first_runs, run_sweep
    from adcc.sweep.execute import SweepProgress, dask_client, default_workers, task_of

    if pool is not None:  # the workers build the first point's runs while the parent validates
        pool.check([task_of(r) for r in first_runs(expand(spec, points=1))], cache_is_cold())
    runs = expand(spec)  # every point validated before anything runs
    errors = None
    if pool is not None:
        errors = pool.checked()
        # the first point's first runs lead the sweep's; a controller that only later points
        # have (controller.type swept in the grid) is checked now
        more = first_runs(runs)[len(errors) :]
        if more:
            pool.check([task_of(r) for r in more])
            errors += pool.checked()
    check_builds(runs, errors)  # and the first run of each controller built
    out = Path(args.out) if args.out else Path("runs") / spec.name
    _check_out(out)
    points = len({r.point for r in runs})
    where = (f"Dask scheduler {args.scheduler}" if args.scheduler not in (None, "local") else
             f"{workers or default_workers()} "
             + ("Dask LocalCluster workers" if args.scheduler else "local workers"))  # fmt: skip
    if not args.quiet:
        per = f" × {len(spec.controllers)} controllers" if spec.controllers else ""
        sys.stderr.write(f"adcc sweep {spec.name}: {len(runs)} runs ({points} points{per}) on "
                         f"{where}\n")  # fmt: skip
        if cache_is_cold():
            sys.stderr.write(COMPILING)

    def progress(done: int, total: int) -> SweepProgress:
        if done and not args.quiet:
            sys.stderr.write(f"adcc sweep {spec.name}: {done} of {total} runs done already "
                             f"(in {out}/), resuming\n")  # fmt: skip
        return SweepProgress(f"adcc sweep {spec.name}", total, done, enabled=not args.quiet)

    ctx = dask_client(args.scheduler, workers) if args.scheduler else contextlib.nullcontext()
    try:
        with ctx as client:
            result = run_sweep(spec, out, workers=workers, client=client,
                               keep_series=args.keep_timeseries, plots=not args.no_plots,
                               progress=progress, runs=runs, pool=pool,
                               announce=None if args.quiet else lambda line: sys.stderr.write(
                                   f"adcc sweep {spec.name}: {line}\n"))  # fmt: skip
    except KeyboardInterrupt:
        sys.stderr.write(f"adcc: interrupted: the finished runs are kept in {out}/; the same "
                         "command resumes the sweep\n")  # fmt: skip
        return EXIT_INTERRUPTED
    table = result.table
    for ctrl in dict.fromkeys(table["controller"]):
        part = table[table["controller"] == ctrl]
        ok = part[part["status"] == "ok"]["force_rms_error"].dropna()
        counts = ", ".join(f"{n} {s}" for s, n in part["status"].value_counts().items())
        line = f"{ctrl}: {len(part)} runs ({counts})"
        if len(ok):
            line += (f"; force_rms_error median {ok.median():.4g} N, "
                     f"worst {ok.max():.4g} N")  # fmt: skip
        print(line)
    failed = int((table["status"] != "ok").sum())
    if failed:
        sys.stderr.write(f"adcc: warning: {failed} of {len(table)} runs did not end ok (their "
                         f"rows say why; summary.md lists them)\n")  # fmt: skip
    names = ", ".join(p.name for p in result.written)
    print(f"wrote {out}/ (results.parquet, {names})")
    return EXIT_OK


def _cmd_study(args) -> int:
    from adcc.scenario import load_scenario
    from adcc.studies.residual import run_residual_study, write_residual_study

    scn = load_scenario(args.scenario)
    out = Path(args.out) if args.out else Path("runs") / f"{scn.name}-residual"
    _check_out(out)

    from adcc.progress import Progress

    bars: list[Progress] = []

    def progress(done: int, total: int) -> None:
        if not bars:
            bars.append(Progress(f"adcc study residual {scn.name}", total, "run", not args.quiet))
        bars[0].set(done)

    workers = _parse_workers(args.workers)
    try:
        study = run_residual_study(scn, args.stiffness, args.lambda_f, args.duration, progress,
                                   out=out, workers=workers)  # fmt: skip
    finally:
        for bar in bars:
            bar.close()
    write_residual_study(study, out)
    print(f"{'k_f [N/m]':>10s} {'lambda_f':>9s} {'simulated [N]':>14s} {'predicted [N]':>14s} "
          f"{'rel. error':>10s}  status")  # fmt: skip
    for i, k in enumerate(study.stiffness):
        for j, lam in enumerate(study.lambda_f):
            print(
                f"{k:10.4g} {lam:9.4g} {study.simulated[i, j]:14.5g} "
                f"{study.predicted[i, j]:14.5g} {100 * study.relative_error[i, j]:9.2f}%  "
                f"{study.status[i, j]}"
            )
    failed = [str(x) for x in study.status.ravel() if x != "ok"]
    if failed:
        sys.stderr.write(f"adcc: warning: {len(failed)} of {study.status.size} runs did not end "
                         "ok (results.parquet says why)\n")  # fmt: skip
    print(f"wrote {out}/ (results.parquet, residual.csv, residual.md, residual.png)")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``adcc`` console script; returns the exit code."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the subcommand they were given to, with its help
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    handler = {"run": _cmd_run, "validate": _cmd_validate, "robots": _cmd_robots,
               "compare": _cmd_compare, "sweep": _cmd_sweep, "export": _cmd_export,
               "study": _cmd_study, "view": _cmd_view}[args.command]  # fmt: skip
    try:
        _check_options(args)
        return handler(args)
    except AdccError as err:
        sys.stderr.write(f"adcc: error: {err}\n")
        return EXIT_USAGE
    except BrokenPipeError:  # stdout closed early (``adcc validate --schema | head``): done
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as err:  # a file or folder the user named cannot be read or written
        sys.stderr.write(f"adcc: error: {err.filename or ''}: {err.strerror or err}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:  # Ctrl-C: one line, no traceback
        if sys.stderr.isatty():
            sys.stderr.write("\n")  # after a progress line rewritten in place
        sys.stderr.write("adcc: interrupted: an output folder is replaced only by a complete "
                         "result; an earlier one is kept as it was\n")  # fmt: skip
        return EXIT_INTERRUPTED
    except MemoryError:  # a last resort: the sizes a run allocates are capped when validated
        sys.stderr.write("adcc: error: memory: got a run larger than this machine's memory, "
                         "expected a shorter run or lower rates (task.duration, "
                         "simulation.control_rate)\n")  # fmt: skip
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

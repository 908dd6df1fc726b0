"""Running a sweep: one run in a worker (:func:`run_task`), the local pool, Dask, progress.

A worker is a long-lived process: it compiles (or loads from the disk cache) the laws once and
then builds and runs one scenario after another. What goes to a worker is a plain mapping (the
point's scenario and its controller), never a built setup: a Pinocchio model cannot be pickled,
and a worker on another machine builds its own.

* The local pool (:func:`run_local`) starts ``workers`` processes (``spawn``) that each take one
  run at a time through a pipe, so the parent knows which run a worker holds: a worker that
  dies (a crash, the kernel's OOM killer) is replaced, and the run it held gets a row
  ``error`` (after a second try if that worker had not finished a run yet); the other runs go
  on. If workers die before any run has finished, the pool stops with a
  :class:`~adcc.exceptions.SimulationError` (they cannot start). A worker whose parent is gone
  exits after its current run.
* Dask (:func:`run_dask`): the same tasks go to a ``distributed.Client`` (an address, or a
  ``LocalCluster`` started for the sweep); a task that kills its workers ends as a row
  ``error`` (Dask's ``KilledWorker``).

When no compiled law is cached yet, the first run goes alone, so that one worker compiles and
the others load the laws from the cache instead of compiling them all at once.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable, Iterator
from pathlib import Path
from time import perf_counter
from typing import TYPE_CHECKING, Any, Protocol, cast

from adcc.exceptions import SimulationError
from adcc.progress import Progress as _Progress
from adcc.sweep.spec import SweepRun
from adcc.sweep.store import JOURNAL_DEPTH, SERIES, Journal, build_table, check_store, write_table

if TYPE_CHECKING:
    import pandas as pd

#: Environment of the workers: one BLAS/OpenMP thread each (the pool is the parallelism).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: Seconds between two writes of results.parquet while a sweep runs.
TABLE_EVERY = 60.0
#: Worker deaths before any run finished after which the local pool gives up (an environment
#: where the workers cannot start, e.g. a ``__main__`` that ``spawn`` cannot import).
START_FAILURES = 3


#: glibc's malloc settings (mallopt) in the worker processes adcc starts (the local pool's, a
#: ``--scheduler local`` cluster's): blocks up to 32 MiB (the largest glibc allows; a 10 s run's
#: records are about 12 MiB) come from the heap, and freed memory stays there up to 1 GiB, so
#: that the next run reuses it instead of mapping fresh pages and faulting each one in (6–7 ms
#: of system time per 10 s UR5 run: docs/sweep.md). A worker then keeps the heap of its largest
#: run until it exits.
MALLOC_SETTINGS = {"M_MMAP_THRESHOLD": 32 * 1024 * 1024, "M_TRIM_THRESHOLD": 1024 * 1024 * 1024}
_MALLOPT_PARAM = {"M_TRIM_THRESHOLD": -1, "M_MMAP_THRESHOLD": -3}  # glibc's <malloc.h>
_allocator: dict[str, bool] = {}  # setting -> taken, once tried in this process


def tune_allocator() -> bool:
    """Apply :data:`MALLOC_SETTINGS` to this process, once (glibc only; elsewhere a no-op).

    Called by the worker processes that adcc starts, never in a caller's process (a user's
    own Dask workers keep their settings).

    Returns:
        True if glibc took every setting (on this call or an earlier one).
    """
    if not _allocator:
        _allocator.update(dict.fromkeys(MALLOC_SETTINGS, False))
        if sys.platform.startswith("linux"):
            import ctypes

            try:
                libc = ctypes.CDLL(None)
                libc.gnu_get_libc_version  # noqa: B018 - present in glibc only
                mallopt = libc.mallopt
            except (OSError, AttributeError):
                mallopt = None
            if mallopt is not None:
                mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
                mallopt.restype = ctypes.c_int
                for name, value in MALLOC_SETTINGS.items():
                    _allocator[name] = mallopt(_MALLOPT_PARAM[name], value) == 1
    return all(_allocator.values())


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def task_of(run: SweepRun, keep_series: bool = False) -> dict:
    """What a worker receives for a run (plain Python, picklable)."""
    return {"point_id": run.run_id, "controller": run.controller, "scenario": run.scenario,
            "keep_series": bool(keep_series)}  # fmt: skip


def failed_row(task: dict, status: str, message: str) -> dict:
    """A row for a run that produced no metrics."""
    return {"point_id": task["point_id"], "controller": task["controller"], "status": status,
            "message": message, "metrics": {}, "build_time": math.nan}  # fmt: skip


def run_task(task: dict) -> dict:
    """Build and run one sweep run in this process; a failure is a row, never an exception.

    Args:
        task: From :func:`task_of`.

    Returns:
        ``point_id``, ``controller``, ``status`` (:data:`adcc.sweep.store.STATUSES`, or the
        record's own status), ``message``, ``metrics`` (name → value), ``build_time`` [s], and
        with ``keep_series`` the run's ``series`` (name → array) and ``units``.
    """
    from adcc.compare import build_for
    from adcc.exceptions import AdccError
    from adcc.run import run_setup
    from adcc.scenario import parse_scenario

    t0 = perf_counter()
    try:
        setup, note = build_for(parse_scenario(task["scenario"]), task["controller"])
    except AdccError as err:
        return failed_row(task, "refused", str(err))
    except Exception as err:  # an unexpected failure of one run must not end the sweep
        return failed_row(task, "error", f"{type(err).__name__} while building: {err}")
    build_time = perf_counter() - t0
    try:
        result = run_setup(setup)
    except Exception as err:
        row = failed_row(task, "error", f"{type(err).__name__} while running: {err}")
        row["build_time"] = build_time
        return row
    rec = result.record
    status = getattr(result, "status", rec.status)  # ok, diverged, implausible (if checked)
    message = note
    if rec.status != "ok":
        message = f"{rec.reason} at t = {rec.stop_time:.4g} s" + (f"; {note}" if note else "")
    else:  # why it is implausible, then what it warns of (adcc.plausibility)
        said = [*getattr(result, "implausible", ()), *getattr(result, "warnings", ())]
        message = "; ".join([*said, *([note] if note else [])])
    row = {"point_id": task["point_id"], "controller": task["controller"],
           "status": status, "message": message,
           "metrics": {k: float(v) for k, v in result.metrics.items()},
           "build_time": build_time}  # fmt: skip
    if task.get("keep_series"):
        row["series"] = rec.arrays()
        row["units"] = rec.all_units()
    return row


def check_task(task: dict) -> tuple | None:
    """:func:`~adcc.sweep.spec.build_error` of a task, in plain values for the pipe: None (it
    builds, or fails for another reason than a bad value), else the error's field, its value as
    the message shows it, what was expected and the hint (:meth:`LocalPool.checked` makes the
    ConfigError again)."""
    from adcc.exceptions import Said, brief
    from adcc.sweep.spec import build_error

    try:
        err = build_error(task["scenario"], task["controller"])
    except Exception:  # an unexpected failure: the run itself will be a row ``error``
        return None
    return None if err is None else (err.field, Said(brief(err.value)), err.expected, err.hint)


# ------------------------------------------------------------------------------ local pool


def _preload() -> None:
    """Import what :func:`run_task` needs (pinocchio, numba, adcc: about 0.6 s), so that a
    worker started before the sweep's points are validated does that meanwhile. The compiled
    laws are loaded by the worker's first build (a check, :meth:`LocalPool.check`, or a run):
    loading them here, with a part of the cache missing, could have every worker compile the
    same laws at once."""
    import importlib

    for module in ("adcc.compare", "adcc.run"):
        importlib.import_module(module)


def _worker_main(conn) -> None:
    """A local worker: import adcc, then run the tasks that come through ``conn`` (or build
    them, for a task marked ``check``: :func:`check_task`) until it closes or sends None.

    Told to stop (None), the worker exits at once (``os._exit``): it holds nothing to save, and
    the interpreter's teardown of numba and Pinocchio took about 0.27 s per worker, which the
    end of every sweep waited for.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what Ctrl-C does
    tune_allocator()
    _preload()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if task is None:
            conn.close()
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(Exception):
                    stream.flush()
            os._exit(0)
        reply = {"check": check_task(task)} if task.get("check") else run_task(task)
        try:
            conn.send(reply)
        except (BrokenPipeError, OSError):  # pragma: no cover - the parent died meanwhile
            return


@contextlib.contextmanager
def _worker_env():
    """:data:`WORKER_ENV` in this process's environment while a worker starts (it inherits it)."""
    old = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored in this process while a worker starts (main thread only): the spawned
    interpreter inherits the disposition, so a Ctrl-C during its start-up (its imports, before
    :func:`_worker_main` ignores SIGINT itself) does not print its traceback; the parent
    handles Ctrl-C."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


class _Worker:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child,), daemon=True)
        with _sigint_ignored():
            self.proc.start()
        child.close()
        self.task: dict | None = None
        self.finished = 0

    def give(self, task: dict) -> bool:
        """Send the worker a run; False if it is dead (the run is not its)."""
        try:
            self.conn.send(task)
        except OSError:  # BrokenPipeError: it died before this run
            return False
        self.task = task
        return True

    def ask_to_stop(self) -> None:
        """Tell the worker to exit after the run it holds (:meth:`wait` for it)."""
        with contextlib.suppress(OSError):
            self.conn.send(None)

    def wait(self) -> None:
        """Wait for the worker asked to stop (5 s; then it is terminated)."""
        self.proc.join(timeout=5)
        if self.proc.is_alive():  # pragma: no cover - a worker stuck in a run
            self.proc.terminate()
            self.proc.join(timeout=5)
        self.conn.close()

    def kill(self) -> None:
        """End the process at once (it holds no run: nothing is lost)."""
        self.proc.terminate()
        self.proc.join(timeout=5)
        self.conn.close()


class LocalPool:
    """The local pool's worker processes, started ahead of the runs.

    ``adcc sweep`` starts them once the sweep file is read and its run count checked (no more
    workers than runs), so that the workers start Python and import adcc (:func:`_preload`)
    while the parent validates the points; :meth:`shrink` ends workers a caller has no run
    for. The first
    build of each controller, the check before the sweep, is theirs (:meth:`check`): it loads
    the compiled laws, which a worker does before its first run anyway, while the parent
    validates the points. :func:`run_local` uses them (and replaces those that die);
    :meth:`close` ends them: those that ran something gracefully (they exit at once, all
    together), the others (still importing, or never given a run: a bad point, a sweep with
    nothing left to do) at once.

    Args:
        workers: Number of processes (>= 1).
    """

    def __init__(self, workers: int):
        import multiprocessing

        self.ctx = multiprocessing.get_context("spawn")
        with _worker_env():
            self.workers = [_Worker(self.ctx) for _ in range(max(1, int(workers)))]
        self.closed = False
        self._checks: list[dict] = []
        self._sent: list[tuple[_Worker, int | None]] = []
        self._cold = False

    def shrink(self, workers: int) -> None:
        """Keep the first ``workers`` (>= 1) workers; end the others at once (they hold no run)."""
        keep = max(1, int(workers))
        for w in self.workers[keep:]:
            w.kill()
        del self.workers[keep:]

    def check(self, tasks: list[dict], cold: bool = False) -> None:
        """Have the workers build (not run) ``tasks`` (:func:`check_task`); :meth:`checked`
        waits for the answers.

        The tasks go round the workers, and a worker left over builds the first one too (it
        loads the compiled laws meanwhile, for its first run). With ``cold`` (no compiled law
        cached yet: the first build compiles them), the first task goes alone to the first
        worker, and the others once it is built, so that one worker compiles. A task that a
        dead worker cannot take goes to the next one.
        """
        self._checks = [dict(t, check=True) for t in tasks]
        self._sent = []
        self._cold = bool(cold) and len(self.workers) > 1
        if not self._checks:
            return
        if self._cold:
            self._round([0], self.workers[:1])
        else:
            self._round(list(range(len(self._checks))), self.workers)

    def _round(self, indices: list[int], workers: list[_Worker]) -> None:
        """Send the checks ``indices`` round ``workers``; a worker left over gets a warm-up (a
        check of the first of them, or of the first task, whose answer is not read)."""
        for j in range(max(len(indices), len(workers))):
            k = indices[j] if j < len(indices) else None
            task = self._checks[(indices or [0])[0] if k is None else k]
            w = self._send(task, workers[j % len(workers)], passed_on=k is not None)
            if w is not None:
                self._sent.append((w, k))

    def _send(self, task: dict, first: _Worker, passed_on: bool) -> _Worker | None:
        """Send ``task`` to ``first``, or where it is dead and ``passed_on``, to the next live
        worker (a dead one is replaced by run_local); the worker that took it, or None."""
        start = self.workers.index(first)
        order = self.workers[start:] + self.workers[:start] if passed_on else [first]
        for w in order:
            try:
                w.conn.send(task)
            except OSError:
                continue
            return w
        return None

    def checked(self) -> list:
        """The answers of :meth:`check`, in the order of its tasks: None (it builds) or the
        :class:`~adcc.exceptions.ConfigError` of its bad value (without the point's name).
        A check that no worker answered (they died) is built in this process."""
        from adcc.exceptions import ConfigError

        answers: list = [None] * len(self._checks)
        answered = [False] * len(self._checks)
        while self._sent or self._cold:
            sent, self._sent = self._sent, []
            for w, k in sent:
                try:
                    reply = w.conn.recv()
                except (EOFError, OSError):
                    continue
                if k is not None:
                    answers[k] = reply.get("check")
                    answered[k] = True
            if self._cold:  # the laws are compiled now: the other tasks, and the others warm up
                self._cold = False
                rest = list(range(1, len(self._checks)))
                self._round(rest, self.workers if rest else self.workers[1:])
        for k, done in enumerate(answered):
            if not done:
                answers[k] = check_task(self._checks[k])
        self._checks = []
        return [None if a is None else ConfigError(a[0], a[1], a[2], hint=a[3]) for a in answers]

    def close(self) -> None:
        """End the workers (idempotent)."""
        if self.closed:
            return
        self.closed = True
        ending = [w for w in self.workers if w.finished or w.task is not None]
        for w in self.workers:
            if w not in ending:
                w.kill()
        for w in ending:  # all at once: they exit together
            w.ask_to_stop()
        for w in ending:
            w.wait()

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, kind, err, tb) -> None:
        self.close()


class _Feeder:
    """The state of :func:`run_local`: the queue of tasks, the pool's workers (replaced in place
    when one dies) and the counts that tell a worker that cannot start from a run that kills
    it."""

    def __init__(self, pool: LocalPool, tasks: list[dict], hold: bool):
        self.ctx = pool.ctx
        self.ws = pool.workers
        self.queue = deque(tasks)
        self.hold = hold  # the first task alone (a cold compile cache: one worker compiles)
        self.finished = 0  # runs finished by any worker
        self.tries: dict[str, int] = {}  # workers that died holding a run, by point id
        self.idle_deaths = 0  # workers found dead before they were given a run, since the last

    def replace(self, w: Any) -> None:
        w.proc.join(timeout=1)
        w.conn.close()
        with _worker_env():
            self.ws[self.ws.index(w)] = _Worker(self.ctx)

    def feed(self) -> None:
        """Give every idle worker a run (a replaced one too)."""
        ws, queue = self.ws, self.queue
        again = True
        while again:
            again = False
            for w in list(ws):
                if w.task is not None or not queue or (self.hold and any(x.task for x in ws)):
                    continue
                if w.give(queue[0]):
                    queue.popleft()
                    continue
                code = w.proc.exitcode  # it died idle (in its start-up, or between runs)
                self.replace(w)
                self.idle_deaths += 1
                if self.idle_deaths >= START_FAILURES:  # in a row: they cannot start
                    raise SimulationError(
                        f"the local worker processes die before they are given a run "
                        f"({self.idle_deaths} in a row, exit code {code}); run the sweep from a "
                        "script file or the adcc command, or use --scheduler"
                    )  # fmt: skip
                again = True

    def died(self, w: Any) -> dict | None:
        """A worker died holding its task: the task again (None) or its failed row."""
        task = cast(dict, w.task)  # a busy worker's
        w.proc.join(timeout=1)
        code = w.proc.exitcode
        self.replace(w)
        self.tries[task["point_id"]] = self.tries.get(task["point_id"], 0) + 1
        if not self.finished:  # no worker has finished a run: they cannot start?
            if sum(self.tries.values()) >= START_FAILURES:
                raise SimulationError(
                    f"the local worker processes die before finishing any run "
                    f"(exit code {code}); run the sweep from a script file or "
                    "the adcc command, or use --scheduler"
                )  # fmt: skip
            self.queue.appendleft(task)
            return None
        if self.tries[task["point_id"]] < 2 and w.finished == 0:
            self.queue.appendleft(task)  # a fresh worker: give the run a second try
            return None
        return failed_row(task, "error", f"the worker process died (exit code {code}) during "
                          "this run")  # fmt: skip

    def done(self, w: Any) -> None:
        w.task = None
        w.finished += 1
        self.finished += 1
        self.idle_deaths = 0


def run_local(tasks: list[dict], workers: int, warm_first: bool = False,
              pool: LocalPool | None = None) -> Iterator[dict]:  # fmt: skip
    """Run tasks on a pool of ``workers`` local processes; yields rows as runs finish.

    Args:
        tasks: From :func:`task_of`.
        workers: Number of processes (at most one per task); ignored with ``pool``.
        warm_first: Run the first task alone (an empty compile cache: one worker compiles).
        pool: Workers started ahead (:class:`LocalPool`), used instead of new ones; the
            caller closes it.
    """
    from multiprocessing.connection import wait

    if not tasks:
        return
    own = pool is None
    if pool is None:
        pool = LocalPool(min(workers, len(tasks)))
    elif pool._sent:  # a check's answers still in the pipes would be read as rows
        pool.checked()
    feeder = _Feeder(pool, tasks, warm_first)
    ws = feeder.ws
    try:
        feeder.feed()
        while any(w.task is not None for w in ws):
            busy = [w for w in ws if w.task is not None]
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy])
            for w in busy:
                if w.conn in ready or w.proc.sentinel in ready:
                    try:
                        row = w.conn.recv() if w.conn.poll() else None
                    except (EOFError, OSError):
                        row = None
                    if row is None:  # the worker died holding this task
                        row = feeder.died(w)
                        if row is None:  # given again
                            continue
                    else:
                        feeder.done(w)
                    feeder.hold = False
                    feeder.feed()  # the next run starts while the caller journals this one
                    yield row
            feeder.feed()
    finally:
        for w in ws:
            if w.task is not None:  # interrupted: do not wait for its run
                w.proc.terminate()
                w.task = None
        if own:
            pool.close()


# ------------------------------------------------------------------------------ Dask


@contextlib.contextmanager
def dask_client(scheduler: str, workers: int | None) -> Iterator[Any]:
    """A ``distributed.Client``: to the scheduler at ``scheduler``, or to a ``LocalCluster`` of
    ``workers`` processes (one thread each) when ``scheduler`` is ``local``.

    Raises:
        ConfigError: Dask is not installed, or no scheduler answers at the address.
    """
    import logging

    from adcc.exceptions import ConfigError

    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - a dependency
        raise ConfigError("--scheduler", scheduler, "Dask's distributed installed",
                          hint="pip install 'dask[distributed]'") from None  # fmt: skip
    if scheduler == "local":
        with _worker_env():
            cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)  # fmt: skip
        try:
            with Client(cluster) as client:
                client.run(tune_allocator)  # the cluster's workers are this sweep's own
                yield client
        finally:
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError("--scheduler", scheduler, "local or the address of a running Dask "
                          "scheduler (tcp://host:8786)", hint=str(err)) from None  # fmt: skip
    try:
        yield client
    finally:
        client.close()


def run_dask(tasks: list[dict], client: Any, warm_first: bool = False) -> Iterator[dict]:
    """Run tasks on a Dask cluster; yields rows as runs finish."""
    from distributed import as_completed

    if not tasks:
        return
    rest = list(tasks)
    if warm_first:
        first = rest.pop(0)
        yield _dask_result(client.submit(run_task, first, pure=False), first)
    futures = {client.submit(run_task, t, key=f"adcc-run-{t['point_id']}-{os.getpid()}"): t
               for t in rest}  # fmt: skip
    try:
        for fut in as_completed(list(futures)):
            yield _dask_result(fut, futures[fut])
            fut.release()
    finally:
        for fut in futures:
            if not fut.done():
                fut.cancel()


def _dask_result(fut, task: dict) -> dict:
    try:
        return fut.result()
    except Exception as err:  # KilledWorker, a lost connection...
        return failed_row(task, "error", f"{type(err).__name__} on the cluster: {err}")


# ------------------------------------------------------------------------------ progress


class Progress(Protocol):
    """What :func:`execute` reports to: one ``update`` per finished run, then ``close``."""

    def update(self, row: dict) -> None: ...

    def close(self) -> None: ...


class SweepProgress(_Progress):
    """Progress of a sweep (:class:`adcc.progress.Progress`: a tqdm bar on a terminal, nothing
    in a log unless ``ADCC_PROGRESS=log``), counting the runs that did not end ok.

    Args:
        label: Shown before the counts.
        total: Runs of the sweep.
        done: Runs already done (a resumed sweep).
        enabled: False: nothing is printed.
        stream: Where to write (default stderr).
    """

    def __init__(self, label: str, total: int, done: int = 0, enabled: bool = True,
                 stream=None):  # fmt: skip
        super().__init__(label, total, "run", enabled, done, stream)

    def update(self, row: dict) -> None:  # type: ignore[override]
        """One run finished."""
        super().update(1, failed=row.get("status") != "ok")


# ------------------------------------------------------------------------------ the sweep


def execute(
    runs: list[SweepRun],
    out: Path,
    fields: list[str],
    random: bool,
    workers: int | None = None,
    client: Any = None,
    keep_series: bool = False,
    progress: Callable[[int, int], Progress] | None = None,
    pool: LocalPool | None = None,
    announce: Callable[[str], object] | None = None,
) -> tuple[pd.DataFrame, int]:
    """Run what the journal in ``out`` does not hold yet and journal each run (the table of the
    runs done is written as the folder's set every :data:`TABLE_EVERY` seconds and when the
    sweep is interrupted after a run finished; until then the folder keeps its earlier set; the
    final set is the caller's, :func:`adcc.sweep.store.write_set`).

    Args:
        runs: Every run of the sweep (:func:`adcc.sweep.spec.expand`).
        out: The output folder (created).
        fields: The swept fields (table columns).
        random: Whether the sweep has random draws (a ``sample`` column).
        workers: Local processes (default: the cores); ignored with ``client``.
        client: A ``distributed.Client``: the runs go to its cluster instead.
        keep_series: Keep each run's time series (``series/<point_id>.npz``).
        progress: Called with (runs done before, total) to make the progress reporter.
        pool: Local workers started ahead (:class:`LocalPool`), used instead of new ones
            (without ``client``); the caller closes it.
        announce: Called with a line when the journal held damaged entries.

    Returns:
        (the results table, the number of runs that were run now).
    """
    from adcc._jit import cache_is_cold

    out = Path(out)
    check_store(out)  # before the first run, not after the journal has rows
    out.mkdir(parents=True, exist_ok=True)
    # a run's series is about 12 MiB (10 s UR5): fewer of those wait for the disk
    with Journal(out, depth=8 if keep_series else JOURNAL_DEPTH) as journal:
        ids = {r.run_id for r in runs}
        rows = {k: v for k, v in journal.load().items() if k in ids}
        if journal.damaged and announce is not None:
            names = ", ".join(journal.damaged[:3]) + (", ..." if len(journal.damaged) > 3 else "")
            announce(f"{len(journal.damaged)} damaged journal entries ({names}): their runs "
                     "are done again")  # fmt: skip
        if keep_series:  # a run journaled without its series (an earlier sweep without it)
            folder = out / SERIES
            have = {p.stem for p in folder.glob("*.npz")} if folder.is_dir() else set()
            rows = {k: v for k, v in rows.items() if k in have}
        by_id = {r.run_id: r for r in runs}
        todo = [task_of(r, keep_series) for r in runs if r.run_id not in rows]
        reporter = progress(len(rows), len(runs)) if progress else None
        warm = bool(todo) and cache_is_cold()
        stream = run_dask(todo, client, warm) if client is not None else \
            run_local(todo, workers or default_workers(), warm, pool=pool)  # fmt: skip
        last_table = time.perf_counter()
        fresh = 0  # runs finished now
        try:
            for row in stream:
                run = by_id[row["point_id"]]
                series, units = row.pop("series", None), row.pop("units", None)
                row.update(point=run.point, sample=run.sample, params=run.params)
                journal.add(row, series, units)  # written and fsync'd by the journal's thread
                rows[run.run_id] = row
                fresh += 1
                if reporter is not None:
                    reporter.update(row)
                if time.perf_counter() - last_table > TABLE_EVERY:
                    write_table(build_table(runs, rows, fields, random), out, journal)
                    last_table = time.perf_counter()
        finally:
            if reporter is not None:
                reporter.close()
            with contextlib.suppress(Exception):
                close = getattr(stream, "close", None)
                if close is not None:
                    close()
            if fresh and len(rows) < len(runs):  # interrupted: what is done is in the table
                write_table(build_table(runs, rows, fields, random), out, journal)
    return build_table(runs, rows, fields, random), len(todo)

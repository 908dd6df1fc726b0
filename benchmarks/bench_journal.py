"""What journaling a sweep's rows costs the sweep's own thread (the one that hands runs to the
workers): ``--rows`` rows of a typical size (a 10 s UR5 run's row, about 2 KB of JSON) written

1. as before the writer thread: each row to a temporary file and ``os.replace`` on the caller's
   thread, no fsync (a kill kept every row, a power loss could lose them);
2. the same with the file and the folder fsync'd on the caller's thread (the cost the thread
   takes off: about 7.5 ms a row on this project's machine);
3. through :class:`adcc.sweep.store.Journal`: fsync'd by its thread; the time in ``add`` is what
   the caller pays, ``close`` waits for the last fsync.

Run in a folder on the disk the sweeps write to (default: a temporary folder under ``$TMPDIR``).
A row comes every ``--gap`` seconds in 3. (faster than the fsyncs, the bounded queue fills and
``add`` waits for the disk). Usage: python benchmarks/bench_journal.py [--rows 500]
[--gap 0.02] [--dir DIR]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from adcc.output import fsync_path
from adcc.sweep.store import JOURNAL, Journal, atomic_write_bytes


def row(i: int) -> dict:
    metrics = {f"metric_{k}": 0.1234567890123 * (k + i) for k in range(40)}
    return {"point_id": f"p{i:05d}-0123456789ab", "status": "ok", "message": "", "metrics": metrics,
            "params": {"robot.payload": 0.5, "surface.stiffness": 1.0e4}, "point": i,
            "sample": i, "build_time": 0.05, "wall_time": 0.08}  # fmt: skip


def caller_writes(folder: Path, rows: list[dict], sync: bool) -> float:
    (folder / JOURNAL).mkdir(parents=True)
    t0 = time.perf_counter()
    for r in rows:
        text = json.dumps(r, allow_nan=True).encode()
        atomic_write_bytes(folder / JOURNAL / f"{r['point_id']}.json", text, sync=sync)
        if sync:
            fsync_path(folder / JOURNAL)
    return time.perf_counter() - t0


def thread_writes(folder: Path, rows: list[dict], gap: float) -> tuple[float, float]:
    journal = Journal(folder)
    in_add = 0.0
    t0 = time.perf_counter()
    for r in rows:
        t = time.perf_counter()
        journal.add(r)
        in_add += time.perf_counter() - t
        time.sleep(gap)  # the caller's other work between two rows (it waits on the pool)
    journal.close()
    return in_add, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=500)
    ap.add_argument("--gap", type=float, default=0.02,
                    help="between two rows [s] (0.02; a 1,000-run sweep: 0.057)")  # fmt: skip
    ap.add_argument("--dir", default=None, help="where to write (default: $TMPDIR)")
    args = ap.parse_args(argv)
    rows = [row(i) for i in range(args.rows)]
    n = args.rows
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        tmp = Path(tmp)
        plain = caller_writes(tmp / "plain", rows, sync=False)
        synced = caller_writes(tmp / "synced", rows, sync=True)
        in_add, total = thread_writes(tmp / "thread", rows, args.gap)
        assert len(Journal(tmp / "thread").load()) == n
    print(f"{n} rows of {len(json.dumps(rows[0]))} bytes")
    print(f"  caller writes, no fsync:      {plain:.3f} s ({plain / n * 1e3:.3f} ms a row)")
    print(f"  caller writes and fsyncs:     {synced:.3f} s ({synced / n * 1e3:.3f} ms a row)")
    print(f"  journal thread fsyncs:        caller {in_add:.3f} s in add() "
          f"({in_add / n * 1e3:.3f} ms a row, {args.gap * 1e3:g} ms apart); all on disk "
          f"after {total:.3f} s "
          f"(with {n * args.gap:.1f} s of the caller's own work between rows)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

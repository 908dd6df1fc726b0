"""Fingerprints of the shipped scenarios: every metric and a hash of every time series.

A refactoring that must not change a result is checked with it: save the fingerprints before
the change, compare after (the wall time and the real-time factor are left out)::

    python benchmarks/shipped_metrics.py --save /tmp/before.json
    ... change ...
    python benchmarks/shipped_metrics.py --compare /tmp/before.json

``--compare`` prints every scenario whose metrics or series differ, with the largest relative
difference of each metric, and exits 1 if any differ.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: Metrics that measure the machine, not the run.
TIMING = ("wall_time", "realtime_factor")


def fingerprint(path: Path) -> dict:
    """The metrics and the series hashes of one shipped scenario."""
    from adcc.run import run_scenario

    result = run_scenario(path)
    metrics = {k: v for k, v in result.metrics.items() if k not in TIMING}
    series = {}
    for name, arr in sorted(result.record.arrays().items()):
        a = np.ascontiguousarray(arr)
        series[name] = hashlib.sha1(a.tobytes()).hexdigest()[:16]
    return {"status": result.status, "metrics": metrics, "series": series,
            "warnings": list(result.warnings), "notes": list(result.notes)}  # fmt: skip


def _relative(a, b) -> float:
    if isinstance(a, int | float) and isinstance(b, int | float):
        if a == b or (math.isnan(a) and math.isnan(b)):
            return 0.0
        return abs(a - b) / max(abs(a), abs(b), 1e-300)
    return 0.0 if a == b else math.inf


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", help="write the fingerprints to this JSON file")
    parser.add_argument("--compare", help="compare with the fingerprints in this JSON file")
    parser.add_argument("--only", nargs="*", help="scenario names (default: all shipped)")
    args = parser.parse_args(argv)
    paths = sorted((ROOT / "scenarios").glob("*.yaml"))
    if args.only:
        paths = [p for p in paths if p.stem in args.only]
    out = {p.stem: fingerprint(p) for p in paths}
    if args.save:
        Path(args.save).write_text(json.dumps(out, indent=1, default=float) + "\n")
    if not args.compare:
        return 0
    old = json.loads(Path(args.compare).read_text())
    bad = 0
    for name, new in out.items():
        ref = old.get(name)
        if ref is None:
            print(f"{name}: not in {args.compare}")
            continue
        diffs = []
        for key in sorted(set(ref["metrics"]) | set(new["metrics"])):
            r = _relative(ref["metrics"].get(key), new["metrics"].get(key))
            if r:
                diffs.append(f"{key} {r:.3g}")
        series = [k for k in sorted(set(ref["series"]) | set(new["series"]))
                  if ref["series"].get(k) != new["series"].get(k)]  # fmt: skip
        other = [k for k in ("status", "warnings", "notes") if ref.get(k) != new.get(k)]
        if diffs or series or other:
            bad += 1
            print(f"{name}: metrics {diffs or 'same'}; series {series or 'same'}; {other or ''}")
        else:
            print(f"{name}: bit-identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

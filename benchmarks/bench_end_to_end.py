"""Wall time of ``adcc run`` end to end: a 10 s UR5 run at 1 kHz (known stiffness), as a user
types it, with and without figures.

Each case is run once to warm numba's on-disk cache (a fresh install compiles once), then
``--repeat`` times; the best is printed against the targets of the issue "One loop for every
controller" (<= 0.7 s with --no-plots, <= 1.2 s with figures). Also prints the fixed start-up
cost of the imports (Python, NumPy, Pinocchio, pydantic, numba and its registries).

Usage: python benchmarks/bench_end_to_end.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from adcc.scenario import load_yaml

ROOT = Path(__file__).resolve().parent.parent
IMPORTS = (
    "import numpy, pinocchio, yaml, pydantic, numba;"
    "from numba.core.registry import cpu_target; cpu_target.target_context.refresh()"
)


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case (best is kept)")
    args = ap.parse_args(argv)
    data = load_yaml((ROOT / "scenarios" / "ur5-plane-known-stiffness.yaml").read_text())
    data["task"]["duration"] = 10.0
    with tempfile.TemporaryDirectory() as tmp:
        scn = Path(tmp) / "ur5-10s.yaml"
        scn.write_text(yaml.safe_dump(data))
        adcc = [sys.executable, "-m", "adcc", "run", str(scn), "--quiet", "--out",
                str(Path(tmp) / "out")]  # fmt: skip
        base = min(_time([sys.executable, "-c", IMPORTS]) for _ in range(args.repeat))
        print(f"{'case':24s} {'best [s]':>9s} {'target [s]':>11s}")
        print(f"{'imports (fixed cost)':24s} {base:9.2f} {'':>11s}")
        for label, extra, target in (("adcc run --no-plots", ["--no-plots"], 0.7),
                                     ("adcc run (figures)", [], 1.2)):  # fmt: skip
            _time(adcc + extra)  # warm the cache
            best = min(_time(adcc + extra) for _ in range(args.repeat))
            flag = "ok" if best <= target else "ABOVE TARGET"
            print(f"{label:24s} {best:9.2f} {target:11.2f}  {flag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Per-call cost of Pinocchio from numba: the shim versus the Python fallback, on the UR5.

Times, from inside a numba loop, ``pin_aba`` (the ExternalFunction symbol) and the array
wrappers ``aba`` and ``tool_kinematics`` of :mod:`adcc.dynamics`, plus the wrappers
called from Python (numba dispatch included). The fallback is measured in a subprocess with
``ADCC_DYNAMICS=python`` (the backend is chosen once per process).

Usage: python benchmarks/bench_dynamics.py [--calls 200000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

from adcc import dynamics
from adcc._jit import jit
from adcc.dynamics import aba, pin_aba, tool_kinematics
from adcc.robots import load_robot

#: The fallback is ~50x slower: it gets this fraction of the calls.
_FALLBACK_SHARE = 0.02


@jit
def _loop_pin_aba(h, q, v, tau, qdd, calls):
    rc = 0
    for k in range(calls):
        q[0] = 1e-9 * k
        rc |= pin_aba(h, q.ctypes, v.ctypes, tau.ctypes, qdd.ctypes)
    return rc


@jit
def _loop_aba(h, q, v, tau, qdd, calls):
    rc = 0
    for k in range(calls):
        q[0] = 1e-9 * k
        rc |= aba(h, q, v, tau, qdd)
    return rc


@jit
def _loop_tool_kinematics(h, q, p, R, J, calls):
    rc = 0
    for k in range(calls):
        q[0] = 1e-9 * k
        rc |= tool_kinematics(h, q, p, R, J)
    return rc


def _best(fn, calls: int, repeat: int) -> float:
    """Best wall time per call [s] over ``repeat`` runs of ``fn(calls)``."""
    fn(1)  # compile or load from the cache
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        rc = fn(calls)
        best = min(best, (time.perf_counter() - t0) / calls)
        assert rc == 0, dynamics.last_error()
    return best


def measure(calls: int, repeat: int) -> dict:
    """Per-call costs [s] on this process's backend."""
    robot = load_robot("ur5")
    n = robot.nq
    h = dynamics.create(robot.model, robot.tool_frame_id)
    rng = np.random.default_rng(0)
    q, v, tau = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-5, 5, n)
    qdd, p, R, J = np.zeros(n), np.zeros(3), np.zeros((3, 3)), np.zeros((6, n))

    def py_aba(c):
        for _ in range(c):
            aba(h, q, v, tau, qdd)
        return 0

    def py_tool_kinematics(c):
        for _ in range(c):
            tool_kinematics(h, q, p, R, J)
        return 0

    py_calls = max(1, calls // 20)
    try:
        return {
            "backend": dynamics.backend(),
            "numba: pin_aba": _best(lambda c: _loop_pin_aba(h, q, v, tau, qdd, c), calls, repeat),
            "numba: aba": _best(lambda c: _loop_aba(h, q, v, tau, qdd, c), calls, repeat),
            "numba: tool_kinematics": _best(
                lambda c: _loop_tool_kinematics(h, q, p, R, J, c), calls, repeat
            ),
            "python: aba": _best(py_aba, py_calls, repeat),
            "python: tool_kinematics": _best(py_tool_kinematics, py_calls, repeat),
        }
    finally:
        dynamics.destroy(h)


def _fmt(seconds: float) -> str:
    return f"{seconds * 1e9:9.0f} ns" if seconds < 1e-6 else f"{seconds * 1e6:9.2f} µs"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000, help="calls per timing (shim)")
    ap.add_argument("--repeat", type=int, default=3, help="timings per case (best is kept)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(measure(args.calls, args.repeat)))
        return 0
    here = measure(args.calls, args.repeat)
    env = dict(os.environ, ADCC_DYNAMICS="python")
    fb_calls = str(max(10, int(args.calls * _FALLBACK_SHARE)))
    out = subprocess.run(
        [sys.executable, __file__, "--child", "--calls", fb_calls, "--repeat", str(args.repeat)],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    there = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"UR5 (n = 6), per call; this process: {here['backend']}, subprocess: python")
    print(f"{'case':26s} {here['backend']:>12s} {'python':>12s} {'ratio':>7s}")
    for key in here:
        if key == "backend":
            continue
        print(f"{key:26s} {_fmt(here[key])} {_fmt(there[key])} {there[key] / here[key]:6.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Speed of the sampled loop: 10 s simulated, 1 kHz control, RK4, physics step = control step.

Prints the real-time factor (simulated time / wall time of the compiled loop, compile time
excluded: a first run warms the cache) of planar2 and the UR5 in contact, with the paper's
controller (known and unknown stiffness) and the plain joint PD, against the targets of the
issue "One loop for every controller" (UR5 >= 140x for known and unknown stiffness and for
pd, planar2 >= 400x, on one core).

Beside each case, in the same run, the ``floor``: the real-time factor of the Pinocchio calls
that the engine makes per control step, alone (RK4: four ABA with the contact force as an
external force, each split after its first pass, which gives the tool pose; the observation's
first pass is the first stage's), in a compiled loop on the same arm and posture. No loop that makes
these calls can be faster; a target above the floor cannot be met on this machine.

With ``--engines pinocchio,mujoco`` (the default) each case runs on both engines
(``simulation.engine``): the column ``vs pin`` is the MuJoCo loop's wall time over the
Pinocchio loop's on the same case (issue 22's target: 1.3 or less); the floor is Pinocchio's.

Usage: python benchmarks/bench_sampled.py [--duration 10] [--repeat 1] [--engines pinocchio,mujoco]
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

import time

import numpy as np
from _util import load_with

from adcc import dynamics
from adcc._jit import address, jit
from adcc.dynamics import pin_aba_first_pass, pin_aba_tool_force
from adcc.run import run_setup
from adcc.scenario import build_setup

CASES = {
    "planar2": ("planar2-line-known-stiffness", {}, 400.0),
    "ur5": ("ur5-plane-known-stiffness", {}, 140.0),
    "ur5-pd": ("ur5-plane-known-stiffness", {"controller": {"type": "pd"}}, 140.0),
    "ur5-unknown": ("ur5-plane-unknown-stiffness", {}, 140.0),
}


@jit
def _pinocchio_calls(h, q, v, tau, f, steps):
    """What the engine asks Pinocchio per RK4 control step, ``steps`` times (the raw shim
    calls, as the engine makes them: raw pointers, no argument checks)."""
    p = np.empty(3)
    R = np.empty(9)
    qdd = np.empty(q.size)
    rc = 0
    for _ in range(steps):
        for _stage in range(4):
            q[0] += 1e-12  # not a constant: nothing can be hoisted
            rc |= pin_aba_first_pass(h, address(q, 0), address(v, 0), address(p, 0),
                                     address(R, 0))  # fmt: skip
            rc |= pin_aba_tool_force(h, address(q, 0), address(v, 0), address(tau, 0),
                                     address(f, 0), address(qdd, 0))  # fmt: skip
    return rc


def floor_rtf(setup, duration: float, repeat: int = 5) -> float:
    """Real-time factor of the engine's Pinocchio calls alone over ``duration`` at 1 kHz."""
    robot = setup.robot
    handle = dynamics.Handle(robot.model, int(robot.tool_frame_id))
    q = np.array(setup.q0, dtype=float)
    v = np.full(robot.nq, 0.1)
    tau = np.zeros(robot.nq)
    f = np.array([0.5, -0.3, 10.0])  # [N] in contact
    steps = round(duration * 1000.0)
    _pinocchio_calls(handle.value, q, v, tau, f, 10)  # compile or load
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        rc = _pinocchio_calls(handle.value, q, v, tau, f, steps)
        best = min(best, time.perf_counter() - t0)
        assert rc == 0, dynamics.last_error()
    return duration / best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    ap.add_argument("--repeat", type=int, default=1, help="runs per robot (best is kept)")
    ap.add_argument("--engines", default="pinocchio,mujoco", help="engines, comma-separated")
    args = ap.parse_args(argv)
    print(f"{'case':12s} {'engine':10s} {'sim [s]':>8s} {'wall [s]':>9s} {'RTF':>8s} "
          f"{'floor':>7s} {'target':>7s} {'vs pin':>7s}  contact")  # fmt: skip
    for robot, (scn_name, extra, target) in CASES.items():
        walls: dict[str, float] = {}
        for engine in args.engines.split(","):
            walls[engine] = _case(robot, scn_name, extra, target, engine, args, walls)
    return 0


def _case(robot, scn_name, extra, target, engine, args, walls) -> float:
    """One case on one engine: its line of the table; its best wall time [s]."""
    scn = load_with(
        scn_name,
        task={"duration": args.duration},
        simulation={"mode": "sampled", "control_rate": 1000.0, "physics_dt": 0.001,
                "integrator": "rk4", "engine": engine},
        **extra,
    )  # fmt: skip
    setup = build_setup(scn)
    run_setup(setup)  # warm-up: compile or load the cached loop
    best = None
    for _ in range(args.repeat):
        res = run_setup(build_setup(scn))
        wall = res.record.info["wall_time"]
        best = wall if best is None else min(best, wall)
    in_contact = bool((res.record.delta > 0).all())
    rtf = args.duration / best
    floor = floor_rtf(setup, args.duration)
    flag = "ok" if rtf >= target else "BELOW TARGET"
    if floor < target:
        flag += " (target above the floor)"
    ratio = f"{best / walls['pinocchio']:7.2f}" if "pinocchio" in walls else f"{'':7s}"
    print(f"{robot:12s} {engine:10s} {args.duration:8.1f} {best:9.3f} {rtf:8.1f} "
          f"{floor:7.1f} {target:7.0f}x {ratio}  {'yes' if in_contact else 'no'}  "
          f"{flag}")  # fmt: skip
    return float(best)


if __name__ == "__main__":
    sys.exit(main())

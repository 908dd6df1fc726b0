"""Speed of the continuous mode on six runs that are not shipped scenarios (Radau).

Both stiffness cases, the disturbance terms of (2.2), payloads, 8-15 s, UR5 and Panda. Prints
per case the solver's wall time, the right-hand sides and compiled Jacobians, the final force
error and the status; ``--old DIR`` runs the same cases in another checkout (its ``src`` on
PYTHONPATH, in a subprocess) and prints its times beside them.

The stall this guards against: the compiled Jacobian's fixed forward-difference step
√eps·max(1, |y_j|) spanned the boundary layer once ε had decayed (half-width ε/ρ̂ ~ 10⁻⁹ rad
against a step of 2·10⁻⁸ rad), so its columns missed the layer's gain ρ̂²/ε by up to 80 %, and
Radau's Newton iterations failed step after step (``ur5-known-8s``: 6.4 s → 6.8 s took over
300 s). The step is now searched per column (:mod:`adcc.sim.closed_loop`).

Measured at commit 2251a3b on the brief's 2-core machine, shared with other sessions (load 2-6),
against ``/work/wt-cont-old``, the checkout of 4adc526 (continuous mode in Python over
Pinocchio, SciPy's own Jacobian; it raises where the solve fails). Wall time of the solve [s]:

==========================  ==============================  ==================================
case                        this commit                     4adc526
==========================  ==============================  ==================================
ur5-known-8s                6.14 ok (9,199 rhs, 211 jac),   7.45 and 7.86 ok (9,684 rhs),
                            |e_f| 2.16e-6 N                 |e_f| 2.17e-6 N
ur5-unknown-estimated-8s    6.11 ok (10,501 rhs, 426 jac,   raised (NaN in Radau's LU) at
                            1 guard crossing), 4.2e-7 N     7.42 s after 11.1
ur5-known-12s-heavy         9.6 s after 5.5, then about     raised at 9.81 s after 5.1
                            0.06 s simulated per s: NOT
                            finished (stopped after 2 min)
ur5-unknown-paper-12s       8.4 s after 9.9, then stalled:  raised at 9.20 s after 15.5
                            NOT finished
panda-known-10s             9.0 s after 51, then stalled:   raised at 1.62 s after 6.2
                            NOT finished in 600 s
panda-unknown-integral-10s  9.0 s after 18, then stalled:   raised in its 0.05 s warm-up run
                            NOT finished in 600 s
==========================  ==============================  ==================================

Left (the three stalls): once ε_i < 10⁻⁹ (t ≳ 9 s with ε(t0) and g of the shipped gains) Radau
needs steps of ~2·10⁻⁴ s and an LU per step although the Jacobian is right to 4·10⁻⁴ there
(``tests/test_continuous.py``) and the joints are inside their layers (ρ̂|z|/ε = 0.03-0.3); at
9.6 s of ``ur5-known-12s-heavy`` 0.1 s takes 1.6 s with the compiled Jacobian or with SciPy's, and
LSODA fails, BDF takes 39 s. z of joints 2 and 3 oscillates against each other at the step scale:
a fast coupled mode of the layer gain ρ̂²/ε ~ 10¹³ N·m/rad. The step is set by the absolute
tolerance: from the same state, Radau with rtol 1e-5 and atol 1e-7 does the 0.1 s in 0.027 s (139
right-hand sides, 14 LU), with rtol 1e-5 and atol 1e-9 it does not finish in 250 s, nor with atol
1e-7 on q̇ only or on the controller's state only; which components need which tolerance is not
yet found.

Usage: python benchmarks/bench_continuous.py [--old DIR] [--cases a,b] [--timeout S] [--json]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
import time

UR5_PLANE = {"shape": "plane", "point": [0.45, 0.1, 0.40], "normal": [0, 0, 1],
             "stiffness": 1.0e4}  # fmt: skip
PANDA_SPHERE = {"shape": "sphere", "center": [0.35, 0.0, 0.2], "radius": 0.25,
                "stiffness": 5.0e3}  # fmt: skip
DIST = {"constant": 0.2, "position": 0.05, "velocity": 0.02}


def _case(name, robot, surface, duration, force, path, controller, disturbance=None):
    data = {"name": name, "seed": 0, "robot": robot, "surface": surface,
            "task": {"duration": duration, "force": force, "path": path},
            "controller": controller,
            "simulation": {"mode": "continuous", "control_rate": 200}}  # fmt: skip
    if disturbance:
        data["plant"] = {"disturbance": disturbance}
    return data


UR5_LINE = {"profile": "line", "start": [0.0, 0.0], "end": [0.1, 0.0]}
PANDA_LINE = {"profile": "line", "start": [-0.05, 0.0], "end": [0.05, 0.0]}
RAMP = {"profile": "ramp", "start": 2.0, "end": 10.0, "duration": 1.0}
KNOWN = {"type": "adaptive_decentralized", "stiffness": "known"}


def _unknown(**generator):
    return {"type": "adaptive_decentralized", "stiffness": "unknown", "generator": generator}


#: The benchmark's cases (none is a shipped scenario).
CASES = {
    "ur5-known-8s": _case(
        "ur5-known-8s",
        {"model": "ur5", "payload": 0.8},
        UR5_PLANE,
        8.0,
        RAMP,
        UR5_LINE,
        KNOWN,
        DIST,
    ),
    "ur5-known-12s-heavy": _case(
        "ur5-known-12s-heavy",
        {"model": "ur5", "payload": 1.5},
        UR5_PLANE,
        12.0,
        {"profile": "ramp", "start": 2.0, "end": 15.0, "duration": 2.0},
        UR5_LINE,
        KNOWN,
        {"constant": 0.5, "position": 0.1, "velocity": 0.05},
    ),
    "panda-known-10s": _case(
        "panda-known-10s",
        {"model": "panda", "payload": 0.5},
        PANDA_SPHERE,
        10.0,
        {"profile": "ramp", "start": 2.0, "end": 8.0, "duration": 1.0},
        PANDA_LINE,
        KNOWN,
        DIST,
    ),
    "ur5-unknown-paper-12s": _case(
        "ur5-unknown-paper-12s",
        {"model": "ur5", "payload": 0.5},
        UR5_PLANE,
        12.0,
        {"profile": "constant", "value": 10.0},
        UR5_LINE,
        _unknown(variant="paper", lambda_f=50.0),
        DIST,
    ),
    "ur5-unknown-estimated-8s": _case(
        "ur5-unknown-estimated-8s",
        {"model": "ur5", "payload": 0.8},
        UR5_PLANE,
        8.0,
        {"profile": "constant", "value": 10.0},
        UR5_LINE,
        _unknown(variant="estimated_stiffness", lambda_f=1.0, stiffness_guess=1.0e4),
        DIST,
    ),
    "panda-unknown-integral-10s": _case(
        "panda-unknown-integral-10s",
        {"model": "panda", "payload": 0.3},
        PANDA_SPHERE,
        10.0,
        {"profile": "ramp", "start": 2.0, "end": 8.0, "duration": 1.0},
        PANDA_LINE,
        _unknown(variant="integral", lambda_f=0.0, gain=1.0e-3, max_depth=0.01),
        DIST,
    ),
}


def run_case(data: dict, report: bool = False) -> dict:
    """Run one case in this interpreter: wall time [s], evaluations, final force error, status.

    With ``report``, each chunk's progress is printed to stderr as ``progress <simulated s>
    <wall s>`` (what :func:`_run_child` reads when it stops a case at its timeout).
    """
    from adcc.run import run_setup
    from adcc.scenario import build_setup, parse_scenario

    warm = copy.deepcopy(data)  # compile or load the cached laws outside the timing
    warm["task"]["duration"] = 0.05
    run_setup(build_setup(parse_scenario(warm)))
    done = [0.0]
    t0 = time.perf_counter()

    def progress(f: float) -> None:
        done[0] = f
        if report:
            print(f"progress {f * data['task']['duration']:.4f} {time.perf_counter() - t0:.2f}",
                  file=sys.stderr, flush=True)  # fmt: skip

    try:
        res = run_setup(build_setup(parse_scenario(copy.deepcopy(data))), progress=progress)
    except Exception as err:  # 4adc526 raised where a solve failed
        return {"wall": time.perf_counter() - t0, "rhs": None, "jac": None, "status": "raised",
                "reason": repr(err)[:80], "simulated": done[0] * data["task"]["duration"],
                "force_final_error": float("nan")}  # fmt: skip
    info = res.record.info
    return {"wall": info["wall_time"], "rhs": info.get("rhs_evaluations"),
            "jac": info.get("jacobian_evaluations"),
            "status": getattr(res.record, "status", "ok"),  # (4adc526 raised instead)
            "reason": getattr(res.record, "reason", None), "simulated": info.get("duration"),
            "force_final_error": res.metrics.get("force_final_error")}  # fmt: skip


def _run_child(tree: str, name: str, timeout: float | None) -> dict:
    """One case in a subprocess with ``tree``'s src on PYTHONPATH, stopped after ``timeout`` [s].

    A case stopped at its timeout is ``"stalled"``, with the simulated time of its last chunk.
    """
    env = dict(os.environ, PYTHONPATH=os.path.join(tree, "src"))
    here = os.path.dirname(os.path.abspath(__file__))
    code = (f"import json, sys; sys.path.insert(0, {here!r}); import bench_continuous as b; "
            f"print(json.dumps(b.run_case(b.CASES[{name!r}], report=True)))")  # fmt: skip
    try:
        proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, cwd=tree, timeout=timeout)  # fmt: skip
    except subprocess.TimeoutExpired as stop:
        err = stop.stderr.decode() if isinstance(stop.stderr, bytes) else (stop.stderr or "")
        marks = [line.split() for line in err.splitlines() if line.startswith("progress ")]
        return {"wall": float(timeout or 0.0), "rhs": None, "jac": None, "status": "stalled",
                "reason": f"stopped after {timeout:g} s",
                "simulated": float(marks[-1][1]) if marks else 0.0,
                "force_final_error": float("nan")}  # fmt: skip
    lines = proc.stdout.strip().splitlines()
    if proc.returncode == 0 and lines:
        return json.loads(lines[-1])
    return {"status": "failed", "reason": proc.stderr.strip().splitlines()[-1:]}


def _run_elsewhere(tree: str, names: list[str], timeout: float | None = None) -> dict:
    return {name: _run_child(tree, name, timeout) for name in names}


def _fmt(r: dict | None) -> str:
    if r is None:
        return ""
    if r.get("status") == "failed":
        return f"failed: {r.get('reason')}"
    err = r.get("force_final_error")
    err = float("nan") if err is None else err
    return (f"{r['wall']:7.2f} s  {r['status']:<8} rhs {r['rhs']}  jac {r['jac']}  "
            f"|e_f| {err:.3g} N" + (f"  ({r['reason']} at {r['simulated']:.2f} s)"
                                    if r["status"] != "ok" else ""))  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", help="another checkout whose src to time the same cases with")
    ap.add_argument("--cases", help="comma-separated case names (default: all)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--timeout", type=float,
                    help="stop each case after this many seconds [s] (each case then runs in a "
                         "subprocess) and report how far it got")  # fmt: skip
    args = ap.parse_args(argv)
    names = args.cases.split(",") if args.cases else list(CASES)
    if args.timeout:
        here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        new = _run_elsewhere(here, names, args.timeout)
    else:
        new = {name: run_case(CASES[name]) for name in names}
    old = _run_elsewhere(args.old, names, args.timeout) if args.old else {}
    if args.json:
        print(json.dumps({"new": new, "old": old}, indent=1))
        return 0
    for name in names:
        print(f"{name:<28} new {_fmt(new[name])}")
        if name in old:
            print(f"{'':<28} old {_fmt(old[name])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Speed of the continuous mode on six runs that are not shipped scenarios (Radau).

Both stiffness cases, the disturbance terms of (2.2), payloads, 8-15 s, UR5 and Panda. Prints
per case the solver's wall time, the right-hand sides and compiled Jacobians, the final force
error and the status; ``--old DIR`` runs the same cases in another checkout (its ``src`` on
PYTHONPATH, in a subprocess) and prints its times beside them.

Two stalls this guards against. (1) The compiled Jacobian's fixed forward-difference step
√eps·max(1, |y_j|) spanned the boundary layer once ε had decayed (half-width ε/ρ̂ ~ 10⁻⁹ rad
against a step of 2·10⁻⁸ rad), so its columns missed the layer's gain ρ̂²/ε by up to 80 %
(``ur5-known-8s``: 6.4 s → 6.8 s took over 300 s); the step is now searched per column
(:mod:`adcc.sim.closed_loop`). (2) With the Jacobian right, the error control still held q to
rtol·|q| ≈ 1.5·10⁻⁷ rad, 10⁴ times the layer once ε < 10⁻⁹: accepted steps put z up to 10⁶
half-widths outside the layer, and every later step's Newton iteration (stage values on the
other side of the kink, rate 0.5-4 with a fresh Jacobian) failed until Radau's step was
~10⁻¹¹ s. Measured from the state at t = 10.36 s of ``ur5-known-12s-heavy`` (0.1 s to do; 30 s
allowed): rtol 1e-5/atol 1e-7 leaves the layer for good (from 9.6 s: z = 0.03 rad on joint 1 by
9.75 s, then the same stall); atol 1e-7, 1e-6, 1e-5 or 1e-12 on q̇ alone, 1e-20 on ε, 1e-13 on q
and q̇ with rtol 1e-7, rtol 1e-10, Radau with zero Newton starting values: none gets through; a full
Newton iteration with each stage's own Jacobian cycles for steps ≥ 10⁻⁹ s. From t = 9.6 s,
rtol 1e-13/atol 1e-15 on q with rtol 1e-10/atol 1e-12 on q̇ (the rest 1e-7/1e-9) did 1 s in
5.8 s where the defaults stall at 10.37 s; the same tight values from t = 0 do not finish
panda-known-10s's first second in 400 s. So the tolerance on q_i, q̇_i follows the layer: 5 % of
the widths the controller reports (:meth:`adcc.controllers.Controller.continuous_resolution`,
:func:`adcc.sim.continuous.joint_tolerances`, docs/derivation.md §12), the defaults elsewhere.

Measured at this commit on the brief's 2-core machine shared with three other sessions (load
3.5-5 for this column; the a94910c and 4adc526 columns ran 06:07-06:33 UTC at load 5 rising to
a 15-min average of 79, so their times are high), ``--timeout 150`` (300 for a94910c); 4adc526
is ``/work/wt-cont-old`` (continuous mode in Python over Pinocchio, SciPy's own Jacobian; it
raises where the solve fails). Wall time of the solve [s], status, final |e_f|; "stalled at
t" is the last chunk end reached (chunks of duration/10), the stall itself lies after it:

==========================  ==========================  ======================  ====================
case                        this commit                 a94910c (before)        4adc526
==========================  ==========================  ======================  ====================
ur5-known-8s                6.02 ok (9,262 rhs, 235     4.41 ok (9,199 rhs),    13.4 ok (9,684 rhs),
                            jac), 2.1605e-6 N           2.1596e-6 N             2.169e-6 N; 7.45 and
                                                                                7.86 at 2251a3b's
                                                                                measurement
ur5-known-12s-heavy         stalled at 10.80 s          stalled at 9.60 s       raised at 9.81 s
                            (150 s)                     (300 s)
panda-known-10s             stalled at 9.00 s (150 s)   stalled at 7.00 s       raised at 1.62 s
                                                        (300 s, load 79)
ur5-unknown-paper-12s       stalled at 8.40 s (150 s)   stalled at 8.40 s       raised at 9.20 s
ur5-unknown-estimated-8s    4.32 ok (10,547 rhs),       16.9 ok (10,501 rhs),   raised at 7.42 s
                            4.16e-7 N                   4.16e-7 N
panda-unknown-integral-10s  diverged at 9.56 s after    stalled at 9.00 s       raised in its 0.05 s
                            11.6 (Radau: step below     (300 s)                 warm-up
                            the spacing of t)
==========================  ==========================  ======================  ====================

Back to back at load 2.1-2.3 (07:05 UTC, ``--cases ur5-known-8s,ur5-unknown-estimated-8s``):
ur5-known-8s 2.60 s here against 3.46 s at 4adc526 (|e_f| 2.16e-6 and 2.17e-6 N);
ur5-unknown-estimated-8s 3.63 s here, 4adc526 raised at 7.42 s.

Left: four cases do not finish. ``ur5-known-12s-heavy`` and ``panda-unknown-integral-10s`` are
read as the floating-point limit of this approach (inferred, not proven: lowering the rtol floor
to 1e-15 or the fraction to 0.2 did not take the UR5 run past 10.8 s either): by t ≈ 10-11 s the
layer's half-width is ~10⁻¹³ rad, and q (|q| ≈ 1.5 rad, spacing 2·10⁻¹⁶) cannot be held to 5 % of
it (rtol is floored at 100 eps); Panda's run ends with Radau's step below the spacing of t.
``ur5-unknown-paper-12s`` did not move past its chunk: from its state at 8.395 s, with the
tolerances of that state held, Radau reaches 9.4711 s and then stalls with every joint inside
its layer (ρ̂|z|/ε ≤ 0.31), its Newton iteration failing on q̇ of joints 2, 3 and 5 at steps of
10⁻¹¹ s: not the layer's edge. It is not the tolerance (fractions 0.2 and 0.5 stall at
9.469-9.471 s too), nor q_d (the online planner's state, e1 = q − q_d, tightened the same way:
no change). A suspect, not proven: joint 5 (the wrist that does not move on this path) sits at
q̇_5 ≈ −2·10⁻¹² rad/s, q̇_d,5 ≈ 2·10⁻¹⁴ rad/s there, on the other kink of the law, |q̇_i| and
|q̇_d,i| in ρ̂_i ((3.12), N4), which no tolerance can resolve at q̇ = 0. Why
``panda-known-10s`` stops after 9.0 s was not measured. A remedy beyond the float limit would
integrate each layer's branch as its own smooth law and switch at the kink by events, or
integrate z (or q − q_d) instead of q.

Opt-in, not the paper's law: the existing boundary-layer floor ``controller.gains.gain_limit``
(k_max, ε_eff = max(ε, ρ̂²/k_max)) at 1e10 N·m/rad (with ``controller.coupling_check: warn``,
since the coupling check reads it as a sampled-loop gain) finishes all four, measured at this
commit (load 2-4): ur5-known-12s-heavy 4.54 s, |e_f| 2.02e-5 N; panda-known-10s 33.4 s,
5.64e-6 N; ur5-unknown-paper-12s 4.30 s, bias 9.960137 N against (G2)'s 9.960159 N;
panda-unknown-integral-10s 6.62 s, 7.7e-9 N.

``ur5-unknown-paper-12s`` is the paper's generator at λ_f = 50 (the issue's run stopped with NaN
inside Radau at 10.8 s; this case is its analogue, not known to be the same file). No NaN now: it
stalls after 8.40 s (at 9.47 s, above); the same case cut to 8 s ends ok in
2.25 s with a final bias of 9.960157 N against the closed form (G2) 9.960159 N (κ_f = 2·10⁻⁵ at
200 Hz, relative difference 2.5·10⁻⁷); sampled at 1 kHz (κ_f = 10⁻⁴) it gives 9.7208 N at 8 s and
9.7646 N at 12 s against 9.8039 N.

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
            "reason": getattr(res.record, "reason", None),
            "simulated": getattr(res.record, "stop_time", None) or info.get("duration"),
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

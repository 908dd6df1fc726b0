"""What a joint drive must compute per sample: the exported C servo (``adcc export``) timed.

For each controller of ``--controllers`` (default ``adaptive_decentralized`` and
``dob_decentralized``) the UR5 scenario is exported, a run of ``--duration`` s of the built-in
servo records every joint's inputs (q_i, q̇_i, q_d,i, q̇_d,i, τ_m,i), and a small C harness
(compiled with ``cc -O2 -ffp-contract=off``, as the export's Makefile does) calls
``adcc_servo_step`` on those inputs, every joint in turn, ``--repeat`` times over the run. It
prints, in ``double`` and ``float``:

* ns per joint per step (the best of the repeats: the machine is shared; the median too);
* bytes of a joint's parameters and state (``sizeof``);
* the floating-point operations of the step: the static count of the compiled step's
  floating-point instructions (``objdump -d`` of ``adcc_servo.o``: arithmetic, comparisons,
  calls of ``exp``), an upper bound of those one step executes (the code has no loop left at
  -O2 but the three regressor components, unrolled).

Usage: python benchmarks/bench_export.py [--duration 2] [--repeat 21] [--controllers ...]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from adcc.export import export_scenario
from adcc.run import run_setup
from adcc.scenario import load_scenario, parse_scenario
from adcc.scenario.build import build_setup

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "ur5-plane-known-stiffness.yaml"

HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "adcc_params.h"
#include "adcc_servo.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv)
{
    long steps = atol(argv[2]), repeat = atol(argv[3]), k, r;
    int n = ADCC_N_JOINTS, i;
    double *raw = malloc(sizeof(double) * steps * n * 5);
    adcc_servo_input *in = malloc(sizeof(adcc_servo_input) * steps * n);
    adcc_servo_state s[ADCC_N_JOINTS];
    adcc_servo_output out;
    volatile adcc_real sink = 0;
    FILE *f = fopen(argv[1], "rb");
    if (!f || fread(raw, sizeof(double), steps * n * 5, f) != (size_t)(steps * n * 5))
        return 1;
    fclose(f);
    for (k = 0; k < steps * n; k++) {
        in[k].q = (adcc_real)raw[5 * k]; in[k].qdot = (adcc_real)raw[5 * k + 1];
        in[k].q_d = (adcc_real)raw[5 * k + 2]; in[k].qdot_d = (adcc_real)raw[5 * k + 3];
        in[k].tau_m = (adcc_real)raw[5 * k + 4];
        in[k].dt = (adcc_real)ADCC_CONTROL_PERIOD; in[k].stale = 0;
    }
    (void)argc;
    for (r = 0; r < repeat; r++) {
        double t0;
        for (i = 0; i < n; i++)
            adcc_servo_init(&adcc_joint_params[i], &s[i]);
        t0 = now();
        for (k = 0; k < steps; k++)
            for (i = 0; i < n; i++) {
                adcc_servo_step(&adcc_joint_params[i], &s[i], &in[k * n + i], &out);
                sink += out.tau;
            }
        printf("%.4f\n", 1e9 * (now() - t0) / (double)(steps * n));
    }
    printf("bytes %d %d\n", (int)sizeof(adcc_servo_params), (int)sizeof(adcc_servo_state));
    return sink == 12345.0 ? 2 : 0;
}
"""

_FP = re.compile(r"\s(v?(add|sub|mul|div|max|min|sqrt)[sp][sd]|v?u?comis[sd]|v?and[n]?p[sd]|"
                 r"v?xorp[sd]|v?cvts[sd]2s[sd])\b")  # fmt: skip


def fp_operations(obj: Path) -> dict[str, int]:
    """Static count of the floating-point instructions in ``obj``'s step path (every function
    of adcc_servo.o but init and the output-only entry), and its calls of exp."""
    text = subprocess.run(["objdump", "-dr", "--no-show-raw-insn", str(obj)], check=True,
                          capture_output=True, text=True).stdout  # fmt: skip
    counts: dict[str, int] = {}
    keep = False
    for line in text.splitlines():
        head = re.match(r"^[0-9a-f]+ <([^>]+)>:", line)
        if head:
            keep = head.group(1) not in ("adcc_servo_init", "adcc_servo_torque")
            continue
        if not keep:
            continue
        m = _FP.search(line)
        if m:
            op = m.group(1).lstrip("v")
            kind = re.sub(r"[sp][sd]$", "", op)
            kind = {"ucomi": "compare", "comi": "compare", "andn": "abs/sign", "and": "abs/sign",
                    "xor": "abs/sign"}.get(kind, kind)  # fmt: skip
            counts[kind] = counts.get(kind, 0) + 1
        if re.search(r"R_X86_64_PLT32\s+(exp|expf)\b", line):
            counts["exp"] = counts.get("exp", 0) + 1
    return counts


def record_inputs(setup, path: Path) -> int:
    """Run the built-in servo; write every step's per-joint inputs (N, n, 5) as doubles."""
    rec = run_setup(setup).record
    tau_m = np.vstack([setup.engine.initial_torque[None, :], rec.tau_applied[:-1]])
    x = np.stack([rec.q, rec.qdot, rec.q_d, rec.qdot_d, tau_m], axis=2)
    np.ascontiguousarray(x, dtype=np.float64).tofile(path)
    return rec.t.size


def bench(kind: str, duration: float, repeat: int, work: Path) -> list[dict]:
    data = load_scenario(SCENARIO).model_dump(by_alias=True)
    data["task"]["duration"] = duration
    data["controller"] = {"type": kind, "stiffness": "known"}
    setup = build_setup(parse_scenario(data))
    folder = work / kind
    export_scenario(setup, folder)
    steps = record_inputs(setup, folder / "inputs.bin")
    (folder / "bench.c").write_text(HARNESS)
    rows = []
    for real in ("double", "float"):
        flags = ["-DADCC_FLOAT"] if real == "float" else []
        cc = ["cc", "-std=c99", "-O2", "-ffp-contract=off", *flags]
        subprocess.run([*cc, "-c", "-o", "adcc_servo.o", "adcc_servo.c"], cwd=folder, check=True)
        link = [*cc, "-D_POSIX_C_SOURCE=199309L", "-o", "bench", "bench.c", "adcc_servo.o",
                "adcc_params.c", "-lm"]  # fmt: skip
        subprocess.run(link, cwd=folder, check=True)
        done = subprocess.run(["./bench", "inputs.bin", str(steps), str(repeat)], cwd=folder,
                              check=True, capture_output=True, text=True)  # fmt: skip
        lines = done.stdout.split()
        times = [float(x) for x in lines[:repeat]]
        ops = fp_operations(folder / "adcc_servo.o")
        rows.append({"controller": kind, "real": real, "best": min(times),
                     "median": statistics.median(times), "params": int(lines[-2]),
                     "state": int(lines[-1]), "ops": ops, "steps": steps,
                     "joints": setup.controller.n})  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0, help="recorded run [s]")
    ap.add_argument("--repeat", type=int, default=21, help="passes over the recorded run")
    ap.add_argument("--controllers", default="adaptive_decentralized,dob_decentralized")
    args = ap.parse_args(argv)
    if shutil.which("cc") is None or shutil.which("objdump") is None:
        print("needs cc and objdump", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        rows = [r for kind in args.controllers.split(",")
                for r in bench(kind.strip(), args.duration, args.repeat, Path(tmp))]  # fmt: skip
    print(
        "| controller | real | ns/joint/step (best) | median | params [B] | state [B] | "
        "FP instructions (static) |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        ops = ", ".join(f"{k} {v}" for k, v in sorted(r["ops"].items()))
        total = sum(v for k, v in r["ops"].items())
        print(
            f"| {r['controller']} | {r['real']} | {r['best']:.1f} | {r['median']:.1f} | "
            f"{r['params']} | {r['state']} | {total}: {ops} |"
        )
    r0 = rows[0]
    load = os.getloadavg()[0]
    print(
        f"\n{r0['steps']} steps × {r0['joints']} joints per pass, {args.repeat} passes; "
        "one adcc_servo_step call per joint and step (inputs from a built-in run); "
        f"load average {load:.1f} on {os.cpu_count()} cores."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

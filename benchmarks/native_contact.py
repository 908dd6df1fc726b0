"""The tables of docs/engines.md's section "MuJoCo's own contact": ``surface.contact: native``
against the law (2.4), both on the MuJoCo engine.

Block ``native-vs-law``: every shipped scenario that MuJoCo's contact can model (one stiffness,
no gaps, extent or patch; the others are listed as refused), as shipped but for
``simulation.engine: mujoco``: sample by sample the largest and the RMS difference of the
normal force f_n [N] between the two contacts, the largest wanted force, each run's RMS force
error and its loop's wall time (after a warm-up run).

Block ``native-friction``: the UR5 and Panda main jobs with ``surface.friction: {mu,
smoothing_velocity: 1 mm/s}``, μ = 0.1, 0.3, 0.6: the RMS force error, the peak force and the
status with each contact (the paper's servo).

Block ``mujoco-integrators``: the UR5 main job and the payload pickup with each contact, every
integrator of the MuJoCo engine at physics_dt = 1 ms (adcc's and MuJoCo's own, ``mj_step``),
against a converged reference (adcc's RK4 at 0.1 ms, same contact): the RMS and the largest
difference of f_n [N] over the run, and the loop's wall time.

Usage: python benchmarks/native_contact.py [--check]
  (--check: print the cells that differ from the page and exit 1 if any does)
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from _doc_blocks import ROOT, check_or_write

from adcc.exceptions import ConfigError
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario

PAGE = ROOT / "docs" / "engines.md"
ARMS = {"ur5": "ur5-plane-known-stiffness", "panda": "panda-plane-known-stiffness"}
MUS = (0.1, 0.3, 0.6)


def _run(name: str, updates: dict, warm: bool = True):
    data = load_yaml((ROOT / "scenarios" / f"{name}.yaml").read_text())
    scn = parse_scenario(merge_updates(data, updates))
    if warm:
        run_setup(build_setup(scn))  # compile or load the cached laws
    return run_setup(build_setup(scn))


def _contact(mode: str, extra: dict | None = None) -> dict:
    return {"simulation": {"engine": "mujoco"}, "surface": {"contact": mode, **(extra or {})}}


def versus_law() -> str:
    lines = [
        "| scenario | max \\|Δf_n\\| [N] | rms Δf_n [N] | max f_nd [N] | force rms error, "
        "law / native [N] | wall time, law / native [s] |",
        "|---|---|---|---|---|---|",
    ]
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        name = path.stem
        try:
            native = _run(name, _contact("native"))
        except ConfigError as err:
            lines.append(f"| {name} | refused: `{err.field}` | | | | |")
            continue
        law = _run(name, _contact("law"))
        a, b = law.record, native.record
        gap = b.f_n - a.f_n
        lines.append(
            f"| {name} | {np.abs(gap).max():.2g} | {np.sqrt(np.mean(gap**2)):.2g} | "
            f"{a.f_nd.max():.3g} | {law.metrics['force_rms_error']:.4g} / "
            f"{native.metrics['force_rms_error']:.4g} | {a.info['wall_time']:.3f} / "
            f"{b.info['wall_time']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def friction() -> str:
    lines = [
        "| arm | μ | force rms error, law / native [N] | peak force, law / native [N] | "
        "status, law / native |",
        "|---|---|---|---|---|",
    ]
    for arm, name in ARMS.items():
        for mu in MUS:
            rows = {}
            for mode in ("law", "native"):
                extra = {"friction": {"mu": mu, "smoothing_velocity": 1.0e-3}}
                rows[mode] = _run(name, _contact(mode, extra), warm=False)
            law, nat = rows["law"], rows["native"]
            lines.append(
                f"| {arm} | {mu:g} | {law.metrics['force_rms_error']:.3g} / "
                f"{nat.metrics['force_rms_error']:.3g} | {law.metrics['force_peak']:.3g} / "
                f"{nat.metrics['force_peak']:.3g} | {law.status} / {nat.status} |"
            )
    return "\n".join(lines) + "\n"


INTEGRATORS = ("rk4", "rk3", "heun", "euler", "mujoco_rk4", "mujoco_implicitfast",
               "mujoco_euler")  # fmt: skip


def integrators() -> str:
    lines = ["| scenario | contact | integrator | rms \\|Δf_n\\| [N] | max \\|Δf_n\\| [N] | "
             "wall time [s] |", "|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("ur5-plane-known-stiffness", "ur5-plane-payload-pickup"):
        for mode in ("law", "native"):
            base = _contact(mode)
            ref = _run(name, {**base, "simulation": {"engine": "mujoco", "physics_dt": 1e-4}},
                       warm=False).record  # fmt: skip
            for integrator in INTEGRATORS:
                sim = {"engine": "mujoco", "physics_dt": 1e-3, "integrator": integrator}
                rec = _run(name, {**base, "simulation": sim}).record
                gap = rec.f_n - ref.f_n
                rms, top = np.sqrt(np.mean(gap**2)), np.abs(gap).max()
                lines.append(f"| {name} | {mode} | {integrator} | {rms:.2g} | {top:.2g} | "
                             f"{rec.info['wall_time']:.3f} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the page, write nothing")
    ap.add_argument("--only", default="", help="one block's key")
    args = ap.parse_args(argv)
    bad = 0
    blocks = (("native-vs-law", versus_law), ("native-friction", friction),
              ("mujoco-integrators", integrators))  # fmt: skip
    ap_only = [b for b in blocks if not args.only or b[0] == args.only]
    for key, make in ap_only:
        bad += check_or_write(PAGE, key, make(), args.check)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

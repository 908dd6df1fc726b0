"""The top-level function: scenario → setup → simulation → metrics → files.

A run flows one way: :func:`adcc.scenario.build_setup` builds the objects (and plans the
reference), :func:`run_setup` simulates in the chosen mode, :func:`adcc.metrics.compute_metrics`
reads the record, and :func:`write_results` writes the output folder atomically.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcc.exceptions import ConfigError
from adcc.metrics import compute_metrics
from adcc.planning import predicted_residual
from adcc.scenario import (
    TUNING_SOURCES,
    RunSetup,
    Scenario,
    build_setup,
    load_scenario,
    tuning_source,
)
from adcc.sim.record import RunRecord


@dataclass(frozen=True)
class RunResult:
    """The outcome of a run.

    Attributes:
        setup: The objects the run was built from.
        record: Time series at the control (record) rate.
        metrics: The metrics of ``metrics.json``.
    """

    setup: RunSetup
    record: RunRecord
    metrics: dict[str, float]


def run_setup(setup: RunSetup, progress: Callable[[float], None] | None = None) -> RunResult:
    """Simulate a built setup in its scenario's mode and compute the metrics.

    A run that diverges is a result, not an exception: its record ends where it stopped and
    the metrics say ``"status": "diverged"`` with the reason and the time.
    """
    scn = setup.scenario
    sim = scn.simulation
    common = dict(
        engine=setup.engine, controller=setup.controller, reference=setup.reference,
        duration=setup.duration, q0=setup.q0, coordinate_index=setup.coordinate_index,
        v_max=None, progress=progress,
    )  # fmt: skip
    if sim.mode == "sampled":
        from adcc.sim.sampled import simulate_sampled

        record = simulate_sampled(
            sensors=setup.sensors,
            control_rate=sim.control_rate,
            physics_dt=sim.physics_dt or 1.0 / sim.control_rate,
            **common,
        )
    else:
        from adcc.sim.continuous import simulate_continuous

        record = simulate_continuous(
            record_rate=sim.control_rate, method=sim.solver, rtol=sim.rtol, atol=sim.atol,
            **common,
        )  # fmt: skip
    record.info["approach_time"] = setup.duration - scn.task.duration
    metrics = compute_metrics(record)
    residual = predicted_force_residual(setup)
    if residual is not None:
        metrics["force_residual_predicted"] = residual
    return RunResult(setup=setup, record=record, metrics=metrics)


def predicted_force_residual(setup: RunSetup) -> float | None:
    """|f_n − f_nd| [N] that the paper's generator leaves in steady state, when it applies.

    The closed form f_nd λ_f / (λ_f + κ_f k_f) (docs/derivation.md §10) holds for the
    ``paper`` variant on a constant stiffness, with f_nd taken at the end of the run; None
    otherwise.
    """
    scn = setup.scenario
    if scn.controller.stiffness != "unknown":
        return None
    gen = getattr(setup.reference, "generator", None)
    if gen is None:
        return None
    if gen.variant != "paper" or callable(setup.contact.stiffness):
        return None
    f_end = setup.force.compute(setup.duration)
    return abs(predicted_residual(f_end, gen.lambda_f, gen.gain, float(setup.contact.stiffness)))


def run_scenario(
    scenario: Scenario | str | Path, progress: Callable[[float], None] | None = None
) -> RunResult:
    """Load (if a path), build and simulate a scenario."""
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    return run_setup(build_setup(scn), progress)


def _plain(obj):
    """Scenario dump with numpy values turned into plain Python (inf stays inf for YAML)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


def _start(setup) -> str:
    """``bumpless`` if the servos started from their drives' holding torque, else ``zero``
    (``controller.start: zero``, or a law without the integral to preset: the pure law)."""
    initial = getattr(setup.engine, "initial_torque", None)
    return "bumpless" if initial is not None and np.any(np.asarray(initial) != 0.0) else "zero"


def _controller_model(setup) -> str:
    """What model the controller was handed (``controller.model``), in words."""
    name = getattr(setup.controller, "model_name", None)
    if name is None:
        return "none"
    if name == "exact":
        return "exact (the plant's parameters at t0, payload included)"
    return f"nominal (no payload, link masses ×{setup.scenario.controller.model_mass_scale:g})"


def describe_run(result: RunResult) -> dict:
    """What ``metrics.json`` says about the run itself: version, controller, engine, backend."""
    from adcc import __version__

    rec = result.record
    out = {
        "status": rec.status,
        "scenario": result.setup.scenario.name,
        "adcc_version": __version__,
        "mode": rec.info.get("mode"),
        "controller": result.setup.controller.name,
        "model_knowledge": result.setup.controller.model_knowledge,
        "controller_model": _controller_model(result.setup),
        "tuning": TUNING_SOURCES[tuning_source(result.setup.scenario)],
        "start": _start(result.setup),
        "engine": result.setup.engine.name,
        "backend": rec.info.get("backend"),
        "dynamics": rec.info.get("dynamics"),
    }
    if result.setup.coupling is not None:  # the simulator's check, with the plant's model
        out["coupling"] = result.setup.coupling.as_dict()
    if rec.status != "ok":
        out["reason"] = rec.reason
        out["stop_time"] = rec.stop_time
    return out


def scenario_as_used(result: RunResult) -> dict:
    """The scenario with the gains that the controller actually used (plain Python)."""
    data = _plain(result.setup.scenario.model_dump())
    data["controller"]["gains"] = _plain(result.setup.gains)
    return data


def write_results(result: RunResult, out_dir: str | Path, plots: bool = True) -> list[Path]:
    """Write metrics.json, timeseries.npz, units.json, scenario.yaml and the figures.

    All files are first written into a temporary folder beside ``out_dir`` and only then moved
    in one by one with :func:`os.replace`, so a reader never sees a half-written file and a
    failure while writing leaves ``out_dir`` as it was. Figures of an earlier run that this run
    does not write (``--no-plots``, or a controller without estimates) are removed, so the
    folder describes one run.

    Returns:
        The paths written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", str(out), "a folder (an existing file is in the way)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        names = []
        metrics = describe_run(result)
        metrics.update(result.metrics)
        (tmp / "metrics.json").write_text(
            json.dumps(metrics, indent=2, default=_json_default) + "\n"
        )
        names.append("metrics.json")
        with open(tmp / "timeseries.npz", "wb") as fh:
            np.savez(fh, **result.record.arrays())
        names.append("timeseries.npz")
        (tmp / "units.json").write_text(
            json.dumps(result.record.all_units(), indent=2, ensure_ascii=False) + "\n"
        )
        names.append("units.json")
        import yaml

        (tmp / "scenario.yaml").write_text(
            yaml.safe_dump(scenario_as_used(result), sort_keys=False)
        )
        names.append("scenario.yaml")
        if plots:
            from adcc.plots import plot_run

            names += plot_run(result, tmp)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for name in names:
            os.replace(tmp / name, out / name)
            written.append(out / name)
        # files of an earlier run that this one did not write (e.g. figures after --no-plots)
        from adcc.plots import ALL_FIGURES

        for stale in set(ALL_FIGURES) - set(names):
            (out / stale).unlink(missing_ok=True)
        return written
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

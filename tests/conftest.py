"""Shared helpers of the scenario, CLI, suite and metrics tests: shipped scenarios, edits."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from adcc.scenario import load_yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIO_DIR = REPO / "scenarios"
SHIPPED = sorted(SCENARIO_DIR.glob("*.yaml"))
PLANAR2 = "planar2-line-known-stiffness"


def designed_controllers() -> list[str]:
    """The registered controller types a scenario can name by type alone (built from the
    default design): every one but those built from files (tag ``from_files``: ``exported``,
    checked against the built-in laws in tests/test_export.py)."""
    from adcc.controllers import CONTROLLERS
    from adcc.parts import FROM_FILES

    return sorted(k for k in CONTROLLERS if not CONTROLLERS[k].has(FROM_FILES))


#: Value of an edit that removes the key instead of setting it.
DELETE = object()


def load_shipped(name: str = PLANAR2) -> dict:
    """The parsed YAML (a plain dict) of a shipped scenario, by file stem."""
    return load_yaml((SCENARIO_DIR / f"{name}.yaml").read_text())


def apply_edits(data: dict, edits: dict | None) -> dict:
    """A deep copy of ``data`` with dotted-key edits applied (value DELETE removes the key).

    Missing intermediate mappings are created, so ``{"controller.gains.kp": 5.0}`` works on a
    scenario without a ``controller`` section.
    """
    out = copy.deepcopy(data)
    for dotted, value in (edits or {}).items():
        *parents, last = dotted.split(".")
        node = out
        for key in parents:
            node = node.setdefault(key, {})
        if value is DELETE:
            node.pop(last)
        else:
            node[last] = value
    return out


def short_scenario(base: str = PLANAR2, edits: dict | None = None, duration: float = 0.3) -> dict:
    """A shipped scenario shortened to ``duration`` seconds, then edited.

    A ``line`` path is shortened with the task, at the shipped speed (10 cm in 50 ms would be
    a run no arm could make, which adcc.plausibility reports).
    """
    data = load_shipped(base)
    task = data["task"]
    path = task.get("path", {})
    if path.get("profile") == "line" and duration < task["duration"]:
        scale = duration / task["duration"]
        path["end"] = [a + scale * (b - a) for a, b in zip(path["start"], path["end"],
                                                          strict=True)]  # fmt: skip
    return apply_edits(data, {"task.duration": duration, **(edits or {})})


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture
def make_scenario(tmp_path):
    """Factory: write an edited, shortened shipped scenario into tmp_path; returns its path."""

    def _make(
        base: str = PLANAR2,
        edits: dict | None = None,
        duration: float = 0.3,
        filename: str = "scenario.yaml",
    ) -> Path:
        return write_yaml(tmp_path / filename, short_scenario(base, edits, duration))

    return _make


def allocates(dispatcher, sig) -> bool:
    """True if a fresh (uncached) compile of the kernel for ``sig`` calls numba's allocator."""
    import numba

    fresh = numba.njit(sig, cache=False, error_model="numpy")(dispatcher.py_func)
    ir = fresh.inspect_llvm(sig.args)
    return "NRT_MemInfo_alloc" in ir or "NRT_Allocate" in ir


def static_torque(setup, record, k: int = -1):
    """g(q) − J_p(q)ᵀ f − d(t, q, q̇) [N·m] at sample k of a run: the torque that holds the plant
    at rest there (its payload included; Pinocchio's Python API on the plant's model, the
    recorded contact force, the plant's disturbance (2.2)); what the drives must apply once the
    arm has settled, whatever the controller."""
    import numpy as np
    import pinocchio as pin

    robot = setup.robot
    model = robot.model
    data = model.createData()
    q = record.q[k]
    pin.framesForwardKinematics(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, robot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
    d = setup.engine.disturbance.compute(float(record.t[k]), q, record.qdot[k])
    grav = pin.computeGeneralizedGravity(model, data, q)
    return grav - J[:3].T @ np.asarray(record.contact_force[k]) - np.asarray(d)

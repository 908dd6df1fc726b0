"""Determinism (issue 9, item 9): the same file and seed give bit-identical time series."""

from __future__ import annotations

import numpy as np
import pytest

from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from conftest import SHIPPED, designed_controllers, load_shipped, short_scenario


def arrays_of(data) -> dict[str, np.ndarray]:
    return run_setup(build_setup(parse_scenario(data))).record.arrays()


def assert_identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_a_shipped_scenario_reruns_bit_for_bit(path):
    data = load_shipped(path.stem)
    changes = data.get("plant", {}).get("payload_changes", [])
    data["task"]["duration"] = max([min(data["task"]["duration"], 2.0),
                                    *(c["time"] + 0.5 for c in changes)])  # fmt: skip
    assert_identical(arrays_of(data), arrays_of(data))


@pytest.mark.parametrize("controller", designed_controllers())
def test_every_controller_reruns_bit_for_bit_with_a_noisy_sensor(controller):
    """Seeded force noise (sensors.force.noise_std) is drawn again the same; another seed
    gives other numbers."""
    edits = {"controller.type": controller, "sensors.force": {"noise_std": 0.2}}
    data = short_scenario("ur5-plane-known-stiffness", edits, 0.5)
    first = arrays_of(data)
    assert_identical(first, arrays_of(data))
    other = arrays_of(short_scenario("ur5-plane-known-stiffness", {**edits, "seed": 1}, 0.5))
    assert not np.array_equal(first["sensor.f_n"], other["sensor.f_n"])

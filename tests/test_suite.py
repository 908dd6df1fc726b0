"""Suite test (like dm_control's suite_test): a small generic task for every registry robot.

Each robot presses a horizontal plane 1 mm below its tool at the rest posture with a constant
5 N (k_f = 5e3 N/m, so the planned depth is exactly 1 mm) and holds the start point for 0.2 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from adcc.robots import load_robot, robot_names
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario

DURATION = 0.2  # [s]
CONTROL_RATE = 1000.0  # [Hz]
STIFFNESS = 5.0e3  # [N/m]
FORCE = 5.0  # [N]
TORQUE_MARGIN = 3.0  # |τ_i| ≤ 3 τ_rated,i
MAX_CONTACT_LOST = 0.01  # [s]


def generic_scenario(robot_name: str, mode: str = "sampled") -> dict:
    robot = load_robot(robot_name)
    p, _ = robot.tool_pose(robot.q_rest)
    point = (np.asarray(p, float) - [0.0, 0.0, 1.0e-3]).tolist()
    return {
        "name": f"suite-{robot_name}-{mode}",
        "seed": 0,
        "robot": {"model": robot_name},
        "surface": {"shape": "plane", "point": point, "normal": [0, 0, 1],
                    "stiffness": STIFFNESS},
        "task": {
            "duration": DURATION,
            "force": {"profile": "constant", "value": FORCE},
            "path": {"profile": "hold", "at": [0.0] if robot.planar else [0.0, 0.0]},
        },
        "simulation": {"mode": mode, "control_rate": CONTROL_RATE},
    }  # fmt: skip


def run(data: dict):
    return run_setup(build_setup(parse_scenario(data)))


@pytest.fixture(scope="module", params=robot_names())
def two_runs(request):
    """(robot name, first result, second result) of the generic task of one robot."""
    data = generic_scenario(request.param)
    first, second = run(data), run(data)
    return request.param, first, second


def test_registry_is_not_empty():
    assert {"planar2", "planar3", "ur5", "panda"} <= set(robot_names())


def test_recorded_arrays_are_finite_and_shaped(two_runs):
    name, result, _ = two_runs
    robot = result.setup.robot
    N = round(DURATION * CONTROL_RATE)
    assert result.record.status == "ok", f"{name}: {result.record.reason}"
    assert result.record.reason is None and result.record.stop_time is None
    arrays = result.record.arrays()
    assert arrays["adaptive.beta_hat"].shape == (N, robot.nq, 3), "namespaced signals"
    for key, arr in arrays.items():
        assert np.isfinite(arr).all(), f"{name}: {key} not finite"
        assert arr.shape[0] == N, f"{name}: {key} has {arr.shape[0]} samples"
    assert arrays["q"].shape == (N, robot.nq)
    assert arrays["x_c"].shape == (N, 1 if robot.planar else 2)
    assert all(np.isfinite(v) for v in result.metrics.values() if isinstance(v, float))


def test_runs_are_deterministic(two_runs):
    name, a, b = two_runs
    arrays_a, arrays_b = a.record.arrays(), b.record.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        np.testing.assert_array_equal(arrays_a[key], arrays_b[key], err_msg=f"{name}: {key}")


def test_contact_is_kept(two_runs):
    name, result, _ = two_runs
    delta = result.record.delta
    lost = result.metrics["contact_lost_time"]
    assert (delta > 0).all() or lost <= MAX_CONTACT_LOST, f"{name}: contact lost {lost} s"
    assert delta[0] == pytest.approx(FORCE / STIFFNESS, rel=1e-3), "start on the planned depth"


def test_force_is_the_contact_law(two_runs):
    _, result, _ = two_runs
    r = result.record
    np.testing.assert_allclose(r.f_n, STIFFNESS * np.maximum(r.delta, 0.0), rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(r.f_nd, FORCE)


def test_torques_within_rated(two_runs):
    name, result, _ = two_runs
    rated = result.setup.robot.rated_torque
    ratio = np.max(np.abs(result.record.tau), axis=0) / rated
    assert (ratio <= TORQUE_MARGIN).all(), f"{name}: |τ|/τ_rated = {ratio.round(2).tolist()}"


def test_joints_within_limits(two_runs):
    name, result, _ = two_runs
    robot = result.setup.robot
    q = result.record.q
    assert (q >= robot.lower - 1e-6).all() and (q <= robot.upper + 1e-6).all(), name


def test_continuous_mode_planar2_is_finite():
    result = run(generic_scenario("planar2", mode="continuous"))
    arrays = result.record.arrays()
    N = round(DURATION * CONTROL_RATE)
    for key, arr in arrays.items():
        assert np.isfinite(arr).all(), key
        assert arr.shape[0] == N, key
    assert result.record.info["mode"] == "continuous"
    assert (result.record.delta > 0).all()
    assert result.record.status == "ok", result.record.reason
    gain_limit = result.setup.controller.gains.gain_limit
    assert np.isposinf(gain_limit).all(), "auto law is the paper law"
    assert np.isposinf(result.setup.gains["gain_limit"]).all(), "and is reported as used"

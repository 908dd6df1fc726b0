"""Suite test (like dm_control's suite_test): a small generic task for every registry robot.

Each robot presses a horizontal plane 1 mm below its tool at the rest posture with a constant
5 N (k_f = 5e3 N/m, so the planned depth is exactly 1 mm) and holds the start point for 0.2 s.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adcc.robots import load_robot, robot_names
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario

DURATION = 0.2  # [s]
CONTROL_RATE = 1000.0  # [Hz]
STIFFNESS = 5.0e3  # [N/m]
FORCE = 5.0  # [N]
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


def test_the_record_contract_every_array_finite_one_row_per_sample(two_runs):
    """A contract of the record (names, shapes, finiteness), and the recorded tool position
    is Pinocchio's forward kinematics of the recorded q."""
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
    data = robot.model.createData()
    for k in (0, N // 2, N - 1):
        pin.framesForwardKinematics(robot.model, data, result.record.q[k])
        tool = data.oMf[robot.tool_frame_id].translation
        np.testing.assert_allclose(result.record.position[k], tool, atol=1e-12)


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


def test_the_bumpless_servo_holds_the_start_on_the_statics(two_runs):
    """The task starts on the planned depth at rest and the servo starts bumpless on the
    holding torque: the arm never moves, and the torque the drives apply is the statics of
    the arm pressing with 5 N, g(q0) − J_p(q0)ᵀ f (Pinocchio's Python API here), to round-off
    of the ratings. (It replaces a bound of 3× the rated torque that a servo clipping its own
    command at the rating could never cross.)"""
    name, result, _ = two_runs
    robot, rec = result.setup.robot, result.record
    model = robot.model
    data = model.createData()
    q0 = rec.q[0]
    pin.framesForwardKinematics(model, data, q0)
    J = pin.computeFrameJacobian(model, data, q0, robot.tool_frame_id,
                                 pin.LOCAL_WORLD_ALIGNED)[:3]  # fmt: skip
    f = FORCE * np.array([0.0, 0.0, 1.0])  # the plane pushes the tool up
    static = pin.computeGeneralizedGravity(model, data, q0) - J.T @ f
    rated = np.asarray(robot.rated_torque, dtype=float)
    assert np.abs(rec.q - q0).max() < 1e-12, name
    np.testing.assert_allclose(rec.tau_applied, np.broadcast_to(static, rec.tau.shape),
                               rtol=0.0, atol=1e-12 * rated.max())  # fmt: skip
    np.testing.assert_allclose(rec.f_n, FORCE, rtol=1e-9)


def test_joints_within_limits(two_runs):
    name, result, _ = two_runs
    robot = result.setup.robot
    q = result.record.q
    assert (q >= robot.lower - 1e-6).all() and (q <= robot.upper + 1e-6).all(), name


def test_continuous_mode_planar2_converges_to_the_wanted_force():
    """The paper's law in continuous mode (the theorems' setting; no bumpless start, so the
    arm sags onto the plane first): every array finite, and after the first peak the force
    error shrinks at every 50 ms to below a fifth of the peak's within 1 s (Theorem 3.1:
    f_n → f_nd); a law that does not converge, or oscillates, crosses this."""
    data = generic_scenario("planar2", mode="continuous")
    data["task"]["duration"] = 1.0
    result = run(data)
    rec = result.record
    assert rec.status == "ok", rec.reason
    for key, arr in rec.arrays().items():
        assert np.isfinite(arr).all(), key
        assert arr.shape[0] == round(CONTROL_RATE), key
    assert rec.info["mode"] == "continuous"
    assert (rec.delta > 0).all()
    error = np.abs(rec.f_n - FORCE)
    peak = int(np.argmax(error))
    every = error[peak::50]
    assert (np.diff(every) < 0).all(), every.round(3)
    assert every[-1] < 0.2 * error[peak]
    gain_limit = result.setup.controller.gains.gain_limit
    assert np.isposinf(gain_limit).all(), "auto law is the paper law"
    assert np.isposinf(result.setup.gains["gain_limit"]).all(), "and is reported as used"

"""The engines' fixed-step integrators (``simulation.integrator``): each converges at its order.

The reference is SciPy's DOP853 at a 1e-13 tolerance over the engine's own q̈ (its
``acceleration``: the same plant, none of adcc's integrator code); the error at the end of a
swing of planar2 (gravity, a held torque, contact far away), in q and q̇, must fall by 2^p
when the step is halved, p the method's order: semi-implicit Euler 1, Heun 2, Kutta's RK3 3, RK4 4
(and MuJoCo's own on the MuJoCo engine: its Euler and implicitfast 1, its RK4 4).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adcc.contact import ContactModel
from adcc.engines.registry import ENGINES
from adcc.exceptions import ConfigError
from adcc.robots import load_robot
from adcc.scenario import parse_scenario
from adcc.sim.integrators import INTEGRATORS
from adcc.surfaces import Plane
from conftest import PLANAR2, short_scenario

FREE_SPACE = ContactModel(Plane([0.0, 0.0, -1.0e3], [0.0, 0.0, 1.0]), 1.0)
ORDER = {"euler": 1, "heun": 2, "rk3": 3, "rk4": 4}
#: MuJoCo's own integrators (the MuJoCo engine only): in free space, with a held torque and no
#: state-dependent load, MuJoCo's RK4 and semi-implicit Euler keep their orders.
MJ_ORDER = {"mujoco_euler": 1, "mujoco_implicitfast": 1, "mujoco_rk4": 4}
T = 0.24  # [s]
Q0, TAU = np.array([0.4, 0.9]), np.array([3.0, -1.0])


def _reference(engine) -> np.ndarray:
    """The state [q, q̇] at T (2n,)."""
    n = engine.n

    def rhs(t, y):
        return np.concatenate([y[n:], engine.acceleration(t, y[:n], y[n:], TAU)])

    sol = solve_ivp(rhs, (0.0, T), np.concatenate([Q0, np.zeros(n)]), method="DOP853",
                    rtol=1e-13, atol=1e-13)  # fmt: skip
    return sol.y[:, -1]


def test_every_integrator_is_named_in_the_registry_and_the_schema():
    assert set(ORDER) == set(INTEGRATORS)
    for name in ENGINES.names():
        own = set(MJ_ORDER) if name == "mujoco" else set()
        assert set(ENGINES[name].integrators) == set(INTEGRATORS) | own
    with pytest.raises(ConfigError, match=r"simulation\.integrator: got 'rk5'.*heun"):
        parse_scenario(short_scenario(PLANAR2, {"simulation.integrator": "rk5"}))
    with pytest.raises(ConfigError, match=r"simulation\.integrator: got 'mujoco_rk4'.*pinocchio"):
        parse_scenario(short_scenario(PLANAR2, {"simulation.integrator": "mujoco_rk4"}))


@pytest.mark.parametrize(("engine", "integrator"),
                         [(e, i) for e in ENGINES.names() for i in sorted(ORDER)]
                         + [("mujoco", i) for i in sorted(MJ_ORDER)])  # fmt: skip
def test_each_integrator_converges_at_its_order(engine, integrator):
    robot = load_robot("planar2")
    plant = ENGINES[engine](robot, FREE_SPACE, integrator=integrator, torque_limit=None)
    want = _reference(plant)
    errors = []
    for h in (4e-3, 2e-3, 1e-3):
        plant.reset(Q0)
        assert plant.step(TAU, round(T / h), h) == 0
        errors.append(np.abs(plant.state[: 2 * plant.n] - want).max())  # q [rad], q̇ [rad/s]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    p = {**ORDER, **MJ_ORDER}[integrator]
    assert np.all(orders > p - 0.25) and np.all(orders < p + 0.6), (errors, orders)
    assert errors[-1] > 1e-13  # still above the reference's own error

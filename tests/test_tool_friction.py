"""Friction at the tool (``surface.friction``): the law, the engines' use of it, a sliding run.

References are written here: the smoothed Coulomb law with numpy, the joint torque J_pᵀ f_t
against Pinocchio's M(q) times the change of q̈, and, on a run, the tangential part of the
recorded contact force against μ f_n and the tool's recorded motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from adcc._jit import jit
from adcc.engines.registry import ENGINES
from adcc.exceptions import ConfigError
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from adcc.surfaces.friction import tool_friction
from conftest import short_scenario

UR5 = "ur5-plane-known-stiffness"


@jit
def _law(mu, v_s, f, v):
    tool_friction(mu, v_s, f, v)


def _reference(mu, v_s, f, v):
    """f + f_t with f_t = −μ ‖f‖ tanh(‖v_t‖/v_s) v_t/‖v_t‖ (numpy)."""
    fn = np.linalg.norm(f)
    if fn == 0.0:
        return f.copy()
    n = f / fn
    vt = v - (v @ n) * n
    s = np.linalg.norm(vt)
    return f - mu * fn * np.tanh(s / v_s) * vt / s if s > 0 else f.copy()


def test_the_law_is_coulomb_smoothed_on_the_tangent_plane():
    rng = np.random.default_rng(3)
    for _ in range(200):
        f = rng.normal(size=3) * 10.0
        v = rng.normal(size=3) * rng.choice([1e-5, 1e-3, 0.1])
        mu, v_s = rng.uniform(0.05, 1.0), rng.choice([1e-4, 1e-3, 1e-2])
        got = f.copy()
        _law(mu, v_s, got, v)
        np.testing.assert_allclose(got, _reference(mu, v_s, f, v), rtol=0, atol=1e-12)
        ft = got - f
        n = f / np.linalg.norm(f)
        assert abs(ft @ n) < 1e-12  # no normal part
        assert np.linalg.norm(ft) <= mu * np.linalg.norm(f) * (1 + 1e-12)  # in the cone
        assert ft @ v <= 1e-15  # it opposes the sliding: dissipates
    zero = np.zeros(3)
    _law(0.5, 1e-3, zero, np.array([1.0, 0.0, 0.0]))  # out of contact: nothing
    np.testing.assert_array_equal(zero, 0.0)
    f = np.array([0.0, 0.0, 5.0])
    _law(0.5, 1e-3, f, np.array([0.0, 0.0, -2.0]))  # pressing, not sliding: nothing
    np.testing.assert_array_equal(f, [0.0, 0.0, 5.0])
    f = np.array([0.0, 0.0, 5.0])
    _law(0.5, 1e-3, f, np.array([1.0, 0.0, 0.0]))  # sliding fast: μ f_n
    np.testing.assert_allclose(f, [-2.5, 0.0, 5.0], rtol=0, atol=1e-12)


def _setup(engine: str, duration: float = 0.3, **friction):
    edits = {"surface.friction": friction or {"mu": 0.4, "smoothing_velocity": 0.01},
             "simulation.engine": engine}  # fmt: skip
    return build_setup(parse_scenario(short_scenario(UR5, edits, duration=duration)))


@pytest.mark.parametrize("engine", ENGINES.names())
def test_each_engine_applies_it_as_a_load_at_the_tool(engine):
    """M(q) (q̈ − q̈₀) = J_pᵀ f_t (Pinocchio's CRBA and Jacobian; q̈₀ on the same plant without
    friction at the tool), with f_t of the law written out for f of (2.4), at states in
    contact sliding every way and out of contact; the Observation's force is f + f_t and its
    f_n the normal force alone."""
    setup, plain = _setup(engine), _setup(engine, mu=0.0)
    robot, contact = setup.robot, setup.contact
    rng = np.random.default_rng(5)
    sliding = 0
    for _ in range(20):
        q = setup.q0 + rng.uniform(-0.01, 0.01, robot.nq)
        v, tau = rng.uniform(-0.5, 0.5, robot.nq), rng.uniform(-5.0, 5.0, robot.nq)
        p, _ = robot.tool_pose(q)
        jac = robot.tool_jacobian(q)[:3]
        f, depth = contact.compute_force(p)
        total = _reference(0.4, 0.01, f, jac @ v)
        load = robot.mass_matrix(q) @ (setup.engine.acceleration(0.0, q, v, tau)
                                       - plain.engine.acceleration(0.0, q, v, tau))  # fmt: skip
        np.testing.assert_allclose(load, jac.T @ (total - f), rtol=0, atol=1e-9)
        setup.engine.reset(q, v)
        obs = setup.engine.observe(0.0)
        np.testing.assert_allclose(obs.force, total, rtol=0, atol=1e-9)
        assert obs.f_n == pytest.approx(np.linalg.norm(f), abs=1e-9)
        if depth > 0:
            sliding += 1
            assert np.linalg.norm(total - f) > 0.05 * np.linalg.norm(f)  # it matters here
    assert sliding >= 5


def test_a_sliding_tool_drags_with_mu_times_the_normal_force_on_both_engines():
    """The UR5 main job with μ = 0.3 (v_s = 1 mm/s): while the tool slides along the path
    (2 cm/s; samples above 1 cm/s, ten times v_s), the tangential part of the recorded
    contact force is μ f_n tanh(‖v_t‖/v_s) (to 2e-3 relative, ‖v_t‖ by finite differences of
    the recorded tool position) and points against the tool's recorded motion on the plane;
    both engines give the same run (1e-6 N)."""
    records = {}
    for engine in ENGINES.names():
        setup = _setup(engine, duration=3.0, mu=0.3, smoothing_velocity=1e-3)
        records[engine] = rec = run_setup(setup).record
        assert rec.status == "ok"
        normal = setup.surface.compute_normal(rec.position[-1])
        f = rec.contact_force
        ft = f - np.outer(f @ normal, normal)
        np.testing.assert_allclose(f @ normal, rec.f_n, rtol=0, atol=1e-9)  # f_n: the normal
        vel = np.gradient(rec.position, rec.t, axis=0)
        vt = vel - np.outer(vel @ normal, normal)
        speed = np.linalg.norm(vt, axis=1)
        fast = (speed > 0.01) & (rec.f_n > 1.0)
        assert fast.sum() > 100
        expected = 0.3 * rec.f_n[fast] * np.tanh(speed[fast] / 1e-3)
        np.testing.assert_allclose(np.linalg.norm(ft[fast], axis=1), expected, rtol=2e-3)
        cosine = np.sum(ft[fast] * vt[fast], axis=1) / (np.linalg.norm(ft[fast], axis=1)
                                                        * speed[fast])  # fmt: skip
        assert cosine.max() < -0.99  # against the motion
    a, b = records["pinocchio"], records["mujoco"]
    np.testing.assert_allclose(b.contact_force, a.contact_force, rtol=0, atol=1e-6)


@pytest.mark.parametrize("engine", ENGINES.names())
def test_a_stiff_tool_friction_splits_the_step(monkeypatch, engine):
    """v_s = 1e-5 m/s: the law's slope μ f_n / v_s makes h λ ≫ 2.8 at h = 1 ms. With the split
    the run is the one at a 10× finer physics step (1e-3 N); without it (c_t = 0) the tool
    chatters about zero sliding speed and the force is off. On each engine."""
    import adcc.engines.rigid_body as module
    from adcc.engines.plant_laws import tool_friction_at

    def run(physics_dt=None, split=True):
        edits = {"surface.friction": {"mu": 0.5, "smoothing_velocity": 1e-5},
                 "simulation.engine": engine}  # fmt: skip
        if physics_dt is not None:
            edits["simulation.physics_dt"] = physics_dt
        with monkeypatch.context() as m:
            if not split:
                m.setattr(module, "tool_friction_split", lambda *a: 0.0)
            setup = build_setup(parse_scenario(short_scenario(UR5, edits, duration=0.6)))
            assert (setup.engine.tool_friction_stiffness() > 0.0) == split
            assert setup.engine.params[tool_friction_at(6) + 2] == (
                setup.engine.tool_friction_stiffness()
            )
            return run_setup(setup).record

    split, fine, unsplit = run(), run(1e-4), run(split=False)
    assert split.status == fine.status == "ok"
    n = min(split.t.size, fine.t.size)
    np.testing.assert_allclose(split.contact_force[:n], fine.contact_force[:n], rtol=0, atol=1e-3)
    off = np.nanmax(np.abs(unsplit.contact_force[:n] - fine.contact_force[:n])) if (
        unsplit.t.size >= n) else np.inf  # fmt: skip
    assert unsplit.status != "ok" or off > 1e-2


@pytest.mark.parametrize("value", [{"mu": -0.1}, {"mu": 3.0}, {"smoothing_velocity": 0.0},
                                   {"mu": 0.2, "kind": "coulomb"}])  # fmt: skip
def test_a_bad_friction_is_refused_naming_the_field(value):
    with pytest.raises(ConfigError, match=r"surface\.friction"):
        parse_scenario(short_scenario(UR5, {"surface.friction": value}))


def test_a_friction_too_stiff_to_integrate_is_refused_before_the_run():
    """v_s so small that a control period would need more than MAX_SUBSTEPS physics steps at
    twice the wanted force: refused at build time, naming the field and the smallest v_s."""
    edits = {"surface.friction": {"mu": 0.5, "smoothing_velocity": 1e-8}}
    with pytest.raises(ConfigError, match=r"surface\.friction\.smoothing_velocity: got 1e-08, "
                       r"expected at least about .* m/s"):  # fmt: skip
        build_setup(parse_scenario(short_scenario(UR5, edits)))

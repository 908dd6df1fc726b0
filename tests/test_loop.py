"""The compiled loop (adcc.sim.loop) and the engine against references written in this file.

The references do not share code with what they check: the plant (2.1) is written here with
Pinocchio's Python API (``pin.aba``, ``computeFrameJacobian``) and the surface's own depth and
normal (themselves checked against closed forms), integrated by a hand-written RK4, and driven
by a plain Python loop. The controller under test is only ever called through its public
``compute``; a controller written here shows that the loop serves any controller.
"""

from __future__ import annotations

import copy
import itertools
from pathlib import Path
from typing import ClassVar

import numpy as np
import pinocchio as pin
import pytest

from adcc._jit import jit, kernel
from adcc.controllers import CONTROLLERS, Controller
from adcc.controllers.pd import PDSpec
from adcc.engines.pinocchio_engine import PinocchioEngine
from adcc.engines.registry import ENGINES
from adcc.exceptions import ConfigError
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP
from adcc.sim.continuous import simulate_continuous
from adcc.sim.disturbance import InputDisturbance
from adcc.sim.loop import STATUS_REASONS, compiled_loop
from adcc.sim.sampled import simulate_sampled
from adcc.types import Observation

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
PLANAR2 = "planar2-line-known-stiffness"
UR5 = "ur5-plane-known-stiffness"
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def scenario(name: str, **updates):
    data = load_yaml((SCENARIOS / f"{name}.yaml").read_text())
    return parse_scenario(merge_updates(data, copy.deepcopy(updates)))


def setup_of(name: str, **updates):
    return build_setup(scenario(name, **updates))


def closed_form_contact(surface, p) -> tuple[float, np.ndarray]:
    """(δ, n_out) of a plane or a sphere from their textbook formulas."""
    prm = surface.params()
    if surface.name == "plane":
        n_out = np.asarray(prm["normal"], float)
        n_out = n_out / np.linalg.norm(n_out)
        return float((np.asarray(prm["point"], float) - p) @ n_out), n_out
    assert surface.name == "sphere", surface.name
    d = p - np.asarray(prm["center"], float)
    r = np.linalg.norm(d)
    return float(prm["radius"] - r), d / r


class PythonPlant:
    """(2.1) in plain Python: M q̈ + C q̇ + g = τ + J_pᵀ f + d, f = k_f max(δ, 0) n_out.

    Pinocchio's Python bindings for the rigid body (its own Data, not the engine's), the
    surface's depth / normal / chart methods for the contact, the scenario's numbers for the
    stiffness, the disturbance and the drives' limits (``actuators``: ``urdf`` = the robot's
    rated torques).
    """

    def __init__(self, setup):
        scn = setup.scenario
        self.robot = setup.robot
        self.model = setup.robot.model
        self.data = self.model.createData()
        self.fid = setup.robot.tool_frame_id
        self.n = n = setup.robot.nq
        self.surface = setup.surface
        assert isinstance(setup.contact.stiffness, float)
        self.k_f = float(scn.surface.stiffness)
        d = scn.plant.disturbance

        def per_joint(x):
            return np.broadcast_to(np.asarray(0.0 if x is None else x, float), (n,)).copy()

        self.d1 = per_joint(d.constant)
        self.d2 = per_joint(d.position)
        self.d3 = per_joint(d.velocity)
        act = scn.actuators
        limit = setup.robot.rated_torque if act.torque_limit == "urdf" else act.torque_limit
        self.torque_limit = per_joint(np.inf if limit is None else limit)
        rate = act.torque_rate_limit
        self.torque_rate_limit = per_joint(np.inf if rate is None else rate)

    def drive(self, tau, previous, T):
        """The torque the drives apply over a period T for the command τ: |Δτ| ≤ τ̇_max T from
        the torque applied over the last period, then |τ| ≤ τ_max."""
        step = self.torque_rate_limit * T
        return np.clip(np.clip(tau, previous - step, previous + step), -self.torque_limit,
                       self.torque_limit)  # fmt: skip

    def tool(self, q):
        """Tool position (3,) and translational Jacobian J_p (3, n), LOCAL_WORLD_ALIGNED."""
        pin.framesForwardKinematics(self.model, self.data, q)
        J = pin.computeFrameJacobian(self.model, self.data, q, self.fid, LWA)
        return self.data.oMf[self.fid].translation.copy(), J[:3].copy()

    def contact(self, p):
        """(f (3,), δ): the force of the surface on the tool, k_f δ n_out if δ > 0."""
        depth = self.surface.compute_depth(p)
        if depth <= 0:
            return np.zeros(3), depth
        return self.k_f * depth * self.surface.compute_normal(p), depth

    def disturbance(self, q, v):
        return self.d1 + self.d2 * q + self.d3 * v

    def acceleration(self, q, v, tau):
        p, J_p = self.tool(q)
        f, _ = self.contact(p)
        return pin.aba(self.model, self.data, q, v, tau + J_p.T @ f + self.disturbance(q, v))

    def rk4(self, q, v, tau, h):
        """One classical RK4 step of (q, q̇) under the held τ."""
        a1 = self.acceleration(q, v, tau)
        v2 = v + 0.5 * h * a1
        a2 = self.acceleration(q + 0.5 * h * v, v2, tau)
        v3 = v + 0.5 * h * a2
        a3 = self.acceleration(q + 0.5 * h * v2, v3, tau)
        v4 = v + h * a3
        a4 = self.acceleration(q + h * v3, v4, tau)
        return (q + h / 6 * (v + 2 * v2 + 2 * v3 + v4),
                v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4))  # fmt: skip

    def euler(self, q, v, tau, h):
        """One semi-implicit Euler step."""
        v = v + h * self.acceleration(q, v, tau)
        return q + h * v, v

    def observe(self, t, q, v, torque=None) -> Observation:
        """The Observation; ``torque``: what the drives applied over the last period."""
        p, _ = self.tool(q)
        f, depth = self.contact(p)
        x_c = self.surface.compute_coordinates(p)
        torque = np.zeros(self.n) if torque is None else np.asarray(torque, float).copy()
        return Observation(t=float(t), q=q.copy(), qdot=v.copy(), force=f,
                           f_n=float(np.linalg.norm(f)), frame=self.surface.compute_frame(x_c),
                           x_c=x_c, depth=float(depth), position=p,
                           torque=torque)  # fmt: skip


# --------------------------------------------------------------------------------------------
# (a) The engine is (2.1) on Pinocchio
# --------------------------------------------------------------------------------------------

ARMS = {"ur5": "ur5-plane-known-stiffness", "panda": "panda-sphere-known-stiffness"}


#: (arm, engine) pairs of the engine tests: every engine of the registry on the UR5, the
#: Panda on the default engine (MuJoCo's Panda: tests/test_mujoco_engine.py, which checks
#: every arm of the registry against Pinocchio; one setup fewer keeps the suite's time).
PAIRS = [("ur5", engine) for engine in ENGINES.names()] + [("panda", "pinocchio")]


@pytest.fixture(scope="module", params=PAIRS, ids=lambda pair: "-".join(pair))
def arm(request):
    """A shipped scenario's setup of ur5 / panda with a per-joint disturbance (2.2), on an
    engine of the registry (:data:`PAIRS`): every test of this section holds each engine to
    the same independent reference (Pinocchio's Python ABA and kinematics, (2.4) written out
    here)."""
    robot, engine = request.param
    n = 6 if robot == "ur5" else 7
    dist = {"constant": np.linspace(0.3, -0.2, n).tolist(),
            "position": np.linspace(-0.1, 0.15, n).tolist(),
            "velocity": np.linspace(0.05, -0.04, n).tolist()}  # fmt: skip
    setup = setup_of(ARMS[robot], task={"duration": 0.1}, plant={"disturbance": dist},
                     controller={"start": "zero"}, simulation={"engine": engine})  # fmt: skip
    assert setup.robot.nq == n
    assert setup.engine.name == engine
    return setup


def random_states(setup, count: int, seed: int = 3):
    """(t, q, q̇, τ) near the planned start: in contact and out of it."""
    rng = np.random.default_rng(seed)
    n = setup.robot.nq
    for _ in range(count):
        yield (rng.uniform(0.0, 1.0), setup.q0 + rng.uniform(-0.01, 0.01, n),
               rng.uniform(-1.0, 1.0, n), rng.uniform(-5.0, 5.0, n))  # fmt: skip


def test_engine_acceleration_is_pinocchio_aba(arm):
    """q̈ = ABA(q, q̇, τ + J_pᵀ f + d), in and out of contact, with the disturbance; 1e-9 (for
    the MuJoCo engine: MuJoCo's CRBA, RNE and applied-force Jacobian against Pinocchio's)."""
    plant = PythonPlant(arm)
    engine = arm.engine
    model, data = plant.model, plant.data
    engine.reset(arm.q0)
    state = engine.state.copy()
    seen = {True: 0, False: 0}
    for t, q, v, tau in random_states(arm, 30):
        p, J_p = plant.tool(q)
        f, depth = plant.contact(p)
        # the surface's methods are the textbook geometry
        depth_cf, n_cf = closed_form_contact(arm.surface, p)
        assert depth == pytest.approx(depth_cf, abs=1e-12)
        np.testing.assert_allclose(arm.surface.compute_normal(p), n_cf, rtol=0, atol=1e-12)
        d = plant.disturbance(q, v)
        want = pin.aba(model, data, q, v, tau + J_p.T @ f + d)
        got = engine.acceleration(t, q, v, tau)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        seen[depth > 0] += 1
        # each term matters at this tolerance: a missing force or disturbance would show
        assert np.abs(want - pin.aba(model, data, q, v, tau + J_p.T @ f)).max() > 1e-3
        if depth > 0:
            assert np.abs(want - pin.aba(model, data, q, v, tau + d)).max() > 1e-3
    assert seen[True] >= 5 and seen[False] >= 5, seen
    np.testing.assert_array_equal(engine.state, state)  # acceleration leaves the state alone


def test_the_sine_disturbance_is_a_time_varying_input_torque():
    """plant.disturbance.sine: q̈(t) = ABA(q, q̇, τ + J_pᵀ f + a sin(2π t / P)) at several t
    (the sine written out here, against Pinocchio's Python ABA), zero at t = 0."""
    a, period = [0.0, 3.0, -2.0, 1.0, 0.5, 0.0], [1.0, 0.5, 2.0, 1.0, 0.25, 1.0]
    sine = {"constant": 0.0, "position": 0.0, "velocity": 0.0,
            "sine": {"amplitude": a, "period": period}}  # fmt: skip
    setup = setup_of(ARMS["ur5"], task={"duration": 0.1}, plant={"disturbance": sine})
    plant = PythonPlant(setup)
    q, v, tau = setup.q0 + 0.01, np.full(6, 0.2), np.linspace(-5.0, 5.0, 6)
    p, J_p = plant.tool(q)
    f, _ = plant.contact(p)
    for t in (0.0, 0.07, 0.3, 0.61):
        d = np.asarray(a) * np.sin(2.0 * np.pi * t / np.asarray(period))
        want = pin.aba(plant.model, plant.data, q, v, tau + J_p.T @ f + d)
        np.testing.assert_allclose(setup.engine.acceleration(t, q, v, tau), want, rtol=1e-9,
                                   atol=1e-9)  # fmt: skip
        assert t == 0.0 or np.abs(d).max() > 0.5
    with pytest.raises(ConfigError, match=r"sine\.period"):
        setup_of(ARMS["ur5"], plant={"disturbance": {"sine": {"amplitude": 1.0, "period": 0.0}}})


def test_engine_observation_is_the_kinematics_and_the_surface(arm):
    plant = PythonPlant(arm)
    engine = arm.engine
    for t, q, v, _ in random_states(arm, 10, seed=5):
        engine.reset(q, v)
        got, want = engine.observe(t), plant.observe(t, q, v)
        assert got.t == t
        np.testing.assert_array_equal(got.q, q)
        np.testing.assert_array_equal(got.qdot, v)
        np.testing.assert_array_equal(got.torque, np.zeros(plant.n))  # nothing applied yet
        for name in ("position", "force", "x_c", "frame"):
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0,
                                       atol=1e-9, err_msg=name)  # fmt: skip
        assert got.f_n == pytest.approx(want.f_n, abs=1e-9)
        assert got.depth == pytest.approx(want.depth, abs=1e-12)


def test_compiled_rollout_is_the_step_law(arm):
    """PinocchioEngine.rollout (one compiled call: the drives' pulse tests) records what
    period-by-period steps from Python give (the base Engine.rollout), bit for bit, and leaves
    the engine in the same state."""
    from adcc.engines.base import Engine

    engine = copy.deepcopy(arm.engine)
    tau = engine.holding_torque(arm.q0) + 0.3
    engine.reset(arm.q0)
    fast = engine.rollout(tau, 25, 1e-3, t=0.2)
    end = engine.state.copy()
    engine.reset(arm.q0)
    slow = Engine.rollout(engine, tau, 25, 1e-3, t=0.2)
    np.testing.assert_array_equal(fast, slow)
    np.testing.assert_array_equal(engine.state, end)
    assert np.abs(fast[-1] - arm.q0).max() > 1e-6  # the arm moved


def test_batched_rollouts_are_one_rollout_per_torque(arm):
    """PinocchioEngine.rollouts_from (the pulse tests' batches) gives, row by row, what a
    reset to rest and a rollout give, bit for bit; a row of the wrong size is refused."""
    from adcc.exceptions import ConfigError

    engine = copy.deepcopy(arm.engine)
    hold = engine.holding_torque(arm.q0)
    taus = np.stack([hold + 0.3, hold - 0.2, hold * 1.1])
    batch = engine.rollouts_from(arm.q0, taus, 25, 1e-3)
    assert batch.shape == (3, 25, engine.n)
    for k, tau in enumerate(taus):
        engine.reset(arm.q0)
        np.testing.assert_array_equal(batch[k], engine.rollout(tau, 25, 1e-3))
    assert np.abs(batch[0, -1] - batch[1, -1]).max() > 1e-6  # the torques differ, so do they
    with pytest.raises(ConfigError, match="tau: got"):
        engine.rollouts_from(arm.q0, np.zeros((2, engine.n - 1)), 3, 1e-3)


def test_engine_refuses_a_torque_of_the_wrong_size(arm):
    """The compiled laws do not check sizes (a short τ would be read past its end): the
    engine's Python methods refuse it, naming the argument, and the state is untouched."""
    from adcc.exceptions import ConfigError

    engine = copy.deepcopy(arm.engine)
    engine.reset(arm.q0)
    before = engine.state.copy()
    n = engine.n
    for call in (lambda tau: engine.step(tau, 1, 1e-3), lambda tau: engine.rollout(tau, 3, 1e-3),
                 lambda tau: engine.acceleration(0.0, arm.q0, np.zeros(n), tau),
                 lambda tau: engine.compute_applied_torque(tau)):  # fmt: skip
        with pytest.raises(ConfigError, match=f"tau: got .*expected {n} numbers"):
            call(np.zeros(n - 1))
    with pytest.raises(ConfigError, match="q: got"):
        engine.holding_torque(np.zeros(n + 1))
    np.testing.assert_array_equal(engine.state, before)
    assert engine.step(np.zeros(n).tolist(), 1, 1e-3) == 0  # a list of n numbers is fine


def test_the_pose_cache_never_serves_a_stale_pose(arm):
    """The observation at t_k and the first RK4 stage from t_k share the tool pose at q_k (a
    cache keyed by q). Interleaved with resets, holding torques (which overwrite the pose
    buffer) and steps, the engine gives the numbers of a fresh engine that cached nothing."""
    plant = PythonPlant(arm)
    engine = copy.deepcopy(arm.engine)
    states = list(random_states(arm, 6, seed=13))
    for (t, q, v, tau), (_, q2, v2, _) in itertools.pairwise(states):
        engine.reset(q, v)
        engine.observe(t)  # the pose at q is cached
        engine.holding_torque(q2)  # the pose buffer now holds q2's pose
        assert engine.step(tau, 2, 5e-4, t) == 0
        fresh = copy.deepcopy(arm.engine)
        fresh.workspace[:] = 0.0  # nothing cached
        fresh.reset(q, v)
        assert fresh.step(tau, 2, 5e-4, t) == 0
        np.testing.assert_array_equal(engine.state, fresh.state)
        engine.reset(q2, v2)  # a new state: the cached pose (at the step's end) is not q2's
        got, want = engine.observe(t), plant.observe(t, q2, v2)
        for name in ("position", "force", "frame"):
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0,
                                       atol=1e-9, err_msg=name)  # fmt: skip


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_engine_step_integrates_that_acceleration(arm, integrator):
    """engine.step(τ, n, h) is n RK4 (or semi-implicit Euler) steps of the same q̈."""
    plant = PythonPlant(arm)
    d = arm.scenario.plant.disturbance
    engine = type(arm.engine)(arm.robot, arm.contact,
                              InputDisturbance(arm.robot.nq, d.constant, d.position, d.velocity),
                              integrator=integrator)  # fmt: skip
    step = plant.rk4 if integrator == "rk4" else plant.euler
    h, n_sub = 2.5e-4, 4
    for t, q, v, tau in random_states(arm, 4, seed=11):
        engine.reset(q, v)
        assert engine.step(tau, n_sub, h, t) == 0
        for _ in range(n_sub):
            q, v = step(q, v, tau, h)
        np.testing.assert_allclose(engine.q, q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(engine.qdot, v, rtol=0, atol=1e-9)
        # no actuator limits given: the drives applied τ as commanded, and report it
        np.testing.assert_array_equal(engine.observe(t).torque, tau)


# --------------------------------------------------------------------------------------------
# (b) The sampled loop is the plain loop
# --------------------------------------------------------------------------------------------


def test_sampled_run_is_a_plain_python_loop():
    """planar2, 0.3 s: per period observe → reference → controller.compute → the drives'
    limits → hold the applied τ over the physics substeps (RK4 around pin.aba); q, q̇, τ and
    the applied τ agree with the compiled loop to 1e-9."""
    setup = setup_of(PLANAR2, task={"duration": 0.3})
    sim = setup.scenario.simulation
    assert setup.sensors.ideal  # what the controller sees is the truth
    record = run_setup(setup).record
    assert record.status == "ok", record.reason

    plant = PythonPlant(setup)
    T = 1.0 / sim.control_rate
    n_sub = round(T / sim.physics_dt)
    h = T / n_sub
    N = round(setup.scenario.task.duration / T)
    assert n_sub == 4 and N == 300
    setup.controller.reset()
    setup.reference.reset()
    q, v, applied = setup.q0.copy(), np.zeros(plant.n), np.zeros(plant.n)
    Q, V, TAU, APPLIED, FN, BETA = [], [], [], [], [], []
    for k in range(N):
        t = k * T
        obs = plant.observe(t, q, v, applied)
        ref = setup.reference.step(t, obs, T)
        cmd = setup.controller.compute(obs, ref, T)
        applied = plant.drive(cmd.tau, applied, T)
        Q.append(q)
        V.append(v)
        TAU.append(cmd.tau)
        APPLIED.append(applied)
        FN.append(obs.f_n)
        BETA.append(cmd.signals["beta_hat"])
        for _ in range(n_sub):
            q, v = plant.rk4(q, v, applied, h)

    np.testing.assert_allclose(record.t, np.arange(N) * T, rtol=0, atol=1e-15)
    np.testing.assert_allclose(record.q, np.array(Q), rtol=0, atol=1e-9)
    np.testing.assert_allclose(record.qdot, np.array(V), rtol=0, atol=1e-9)
    np.testing.assert_allclose(record.tau, np.array(TAU), rtol=0, atol=1e-9)
    np.testing.assert_allclose(record.tau_applied, np.array(APPLIED), rtol=0, atol=1e-9)
    np.testing.assert_allclose(record.f_n, np.array(FN), rtol=0, atol=1e-9)
    np.testing.assert_allclose(record.signal("adaptive.beta_hat"), np.array(BETA), rtol=0,
                               atol=1e-9)  # fmt: skip
    # a run that does something: it presses and moves
    assert record.f_n.max() > 1.0 and np.ptp(record.q, axis=0).min() > 1e-3


# --------------------------------------------------------------------------------------------
# (c) The continuous mode is the T → 0 limit of the sampled mode
# --------------------------------------------------------------------------------------------

C_DURATION = 0.5  # [s]
C_AFTER = 0.2  # [s]: the landing transient (f_n overshoots to ~17 N) is left out
#: |f_n,sampled − f_n,continuous| / f_nd after C_AFTER at 1 kHz. The zero-order hold delays τ
#: by T/2 on average, a first-order error in T; measured 1.6 % (0.033 N) at 1 kHz, 0.017 N
#: at 2 kHz, halving again at 4 and 8 kHz.
C_BOUND = 0.02


@pytest.fixture(scope="module")
def ur5_sampled():
    """UR5, 0.5 s, the sampled law with its gains fixed (so the rate changes only the
    discretization): (gain overrides, record at 1 kHz, record at 2 kHz)."""
    base = setup_of(UR5, task={"duration": C_DURATION}, controller={"law": "sampled"})
    gains = {k: v for k, v in base.gains.items() if k not in ("rough_inertia", "rated_torque")}
    fixed = {"task": {"duration": C_DURATION}, "controller": {"law": "sampled", "gains": gains}}
    s1 = run_setup(base).record
    s2 = run_setup(setup_of(UR5, **fixed, simulation={"control_rate": 2000.0,
                                                      "physics_dt": 5e-4})).record  # fmt: skip
    assert s1.status == s2.status == "ok"
    return fixed, base.controller.params, s1, s2


@pytest.mark.parametrize("chunks", [1, None], ids=["one-chunk", "default-chunks"])
def test_continuous_mode_agrees_with_sampled_mode(ur5_sampled, chunks):
    """Same law and gains; continuous (Radau) vs sampled at 1 kHz: |Δf_n| ≤ 2 % f_nd after
    0.1 s, and the difference halves from 1 kHz to 2 kHz (first order in T)."""
    fixed, params, s1, s2 = ur5_sampled
    setup = setup_of(UR5, **fixed, simulation={"mode": "continuous", "control_rate": 1000.0})
    np.testing.assert_array_equal(setup.controller.params, params)  # the same law
    sim = setup.scenario.simulation
    c = simulate_continuous(
        setup.engine, setup.controller, setup.reference, C_DURATION, sim.control_rate,
        setup.q0, setup.coordinate_index, method=sim.solver, rtol=sim.rtol, atol=sim.atol,
        **({} if chunks is None else {"chunks": chunks}),
    )  # fmt: skip
    assert c.status == "ok", c.reason
    np.testing.assert_allclose(c.t, s1.t, rtol=0, atol=1e-12)
    after = c.t >= C_AFTER
    err1 = np.abs(s1.f_n - c.f_n)[after]
    err2 = np.abs(s2.f_n[::2] - c.f_n)[after]
    assert (err1 <= C_BOUND * c.f_nd[after]).all(), (err1 / c.f_nd[after]).max()
    assert 0.35 < err2.max() / err1.max() < 0.65, (err1.max(), err2.max())


def test_continuous_record_does_not_depend_on_chunks():
    """Cutting the solve into chunks (for progress reports) must not change the solution.

    Regression: each chunk once restarted at its end time from the state of the last recorded
    sample before it, losing up to a record period per chunk (0.34 N of f_n on the UR5 run of
    the test above, 10 % of f_nd, that did not shrink with T).
    """
    setup = setup_of(PLANAR2, task={"duration": 0.2}, controller={"type": "pd"},
                     simulation={"mode": "continuous", "control_rate": 200.0})  # fmt: skip
    runs = [simulate_continuous(setup.engine, setup.controller, setup.reference, 0.2, 200.0,
                                setup.q0, setup.coordinate_index, rtol=1e-9, atol=1e-11,
                                chunks=c) for c in (1, 8)]  # fmt: skip
    np.testing.assert_allclose(runs[1].q, runs[0].q, rtol=0, atol=1e-6)


@pytest.mark.parametrize(
    ("name", "updates", "samples"),
    [
        # (without drive limits: a saturating servo switches, which Radau cannot step over at
        # the 5 ms design period of this case; that run ends as "diverged", not as a crash)
        (PLANAR2, {"task": {"duration": 0.01}, "actuators": {"torque_limit": None}}, 2),
        ("planar2-line-unknown-stiffness",
         {"task": {"duration": 0.2}, "sensors": {"force": {"noise_std": 0.0, "cutoff_hz": None}}},
         40),
    ],
    ids=["two-samples", "online-planner"],
)  # fmt: skip
def test_continuous_mode_records_any_run_as_the_plants_state(name, updates, samples):
    """A run of fewer samples than ODE states, and one whose reference has a state (the online
    planner's), are recorded like any other: every sample is the plant's state at its time,
    consistent with itself (the tool position is Pinocchio's forward kinematics of the
    recorded q, δ the textbook depth of that position, f_n = k_f max(δ, 0))."""
    setup = setup_of(name, **updates, simulation={"mode": "continuous", "control_rate": 200.0})
    record = run_setup(setup).record
    assert record.status == "ok", record.reason
    assert record.t.size == samples
    assert all(np.isfinite(a).all() for a in record.arrays().values())
    robot = setup.robot
    data = robot.model.createData()
    k_f = setup.scenario.surface.stiffness
    for k in range(record.t.size):
        pin.framesForwardKinematics(robot.model, data, record.q[k])
        tool = data.oMf[robot.tool_frame_id].translation
        np.testing.assert_allclose(record.position[k], tool, atol=1e-12)
        depth, _ = closed_form_contact(setup.surface, tool)
        assert record.delta[k] == pytest.approx(depth, abs=1e-12)
        assert record.f_n[k] == pytest.approx(k_f * max(depth, 0.0), rel=1e-9, abs=1e-9)
    assert record.f_n[-1] > 0


# --------------------------------------------------------------------------------------------
# (d) The loop serves a controller it has never seen
# --------------------------------------------------------------------------------------------


@jit
def _pidff_torque(p, s, obs, ref, tau, sig):
    """τ_i = −K_P e1 − K_D e2 − K_I ∫e1 + b_i (a constant feedforward, no gravity model)."""
    n = int(p[0])
    for i in range(n):
        e1 = obs[1 + i] - ref[i]
        e2 = obs[1 + n + i] - ref[n + i]
        tau[i] = -p[1 + i] * e1 - p[1 + n + i] * e2 - p[1 + 2 * n + i] * s[i] + p[1 + 3 * n + i]
        if sig.size > 0:
            sig[i] = e1
            sig[n + i] = s[i]


@kernel(CONTROL_OUTPUT)
def pidff_output(p, s, obs, ref, tau, sig):
    _pidff_torque(p, s, obs, ref, tau, sig)
    return 0


@kernel(CONTROL_STEP)
def pidff_step(p, s, obs, ref, dt, tau, sig):
    _pidff_torque(p, s, obs, ref, tau, sig)
    n = int(p[0])
    for i in range(n):
        s[i] = s[i] + dt * (obs[1 + i] - ref[i])
    return 0


@kernel(CONTROL_DERIVATIVE)
def pidff_derivative(p, s, obs, ref, ds):
    n = int(p[0])
    for i in range(n):
        ds[i] = obs[1 + i] - ref[i]
    return 0


class FeedforwardPID(Controller):
    """A controller that adcc does not ship: PID with a constant feedforward, with a state
    (∫e1) and signals (e1 and ∫e1 at the instant)."""

    name = "test_feedforward_pid"
    namespace = "pidff"
    model_knowledge = "nothing"
    signal_units: ClassVar[dict[str, str]] = {"e1": "rad", "integral": "rad·s"}
    step_kernel = pidff_step
    output_kernel = pidff_output
    derivative_kernel = pidff_derivative
    Spec = PDSpec  # its gains in a scenario: kp, kd (and the design's)

    def __init__(self, kp, kd, ki, bias):
        self.kp, self.kd, self.ki, self.bias = (np.asarray(x, float) for x in (kp, kd, ki, bias))
        super().__init__(self.kp.size)

    @classmethod
    def from_gains(cls, gains):
        return cls(gains.kp, gains.kd, 2.0 * gains.kp, np.full(gains.n, 0.3))

    def compute_params(self):
        return np.concatenate([[float(self.n)], self.kp, self.kd, self.ki, self.bias])

    def compute_initial_state(self):
        return np.zeros(self.n)

    def signal_shapes(self):
        return {"e1": (self.n,), "integral": (self.n,)}


def _pidff_expected(record, ctrl: FeedforwardPID, T: float | None):
    """τ of the law from the record's q, q_d, q̇, q̇_d (∫e1 by its Euler sum, or as recorded)."""
    e1 = record.q - record.q_d
    e2 = record.qdot - record.qdot_d
    if T is None:
        integral = record.signal("pidff.integral")
    else:
        integral = np.vstack([np.zeros((1, ctrl.n)), np.cumsum(T * e1, axis=0)[:-1]])
    return e1, integral, -ctrl.kp * e1 - ctrl.kd * e2 - ctrl.ki * integral + ctrl.bias


def test_new_controller_runs_through_the_unchanged_loop():
    setup = setup_of(PLANAR2, task={"duration": 0.3})
    sim = setup.scenario.simulation
    ctrl = FeedforwardPID(setup.gains["kp"], setup.gains["kd"], [400.0, 40.0], [0.5, -0.3])
    loop = compiled_loop()
    record = simulate_sampled(setup.engine, ctrl, setup.reference, setup.sensors,
                              setup.scenario.task.duration, sim.control_rate, sim.physics_dt,
                              setup.q0, setup.coordinate_index)  # fmt: skip
    assert compiled_loop() is loop and len(loop.signatures) == 1  # no new specialization
    assert record.status == "ok", record.reason
    N = round(setup.scenario.task.duration * sim.control_rate)
    assert record.t.size == N
    e1, integral, tau = _pidff_expected(record, ctrl, 1.0 / sim.control_rate)
    np.testing.assert_allclose(record.tau, tau, rtol=0, atol=1e-9)
    np.testing.assert_allclose(record.signal("pidff.e1"), e1, rtol=0, atol=1e-15)
    np.testing.assert_allclose(record.signal("pidff.integral"), integral, rtol=0, atol=1e-12)
    assert record.units["pidff.integral"] == "rad·s"
    assert not any(k.startswith("adaptive.") for k in record.signals)
    assert np.abs(integral[-1]).max() > 0  # the state was used
    assert np.isfinite(record.q).all() and np.abs(record.q - record.q_d).max() < 0.05


@pytest.mark.parametrize("mode", ["sampled", "continuous"])
def test_new_controller_from_the_registry(monkeypatch, mode):
    """Registered under a new type name, it runs from a scenario file in both modes."""
    monkeypatch.setitem(CONTROLLERS, FeedforwardPID.name, FeedforwardPID)
    setup = setup_of(PLANAR2, task={"duration": 0.2},
                     controller={"type": FeedforwardPID.name, "gains": {"kp": [3000.0, 300.0]}},
                     simulation={"mode": mode, "control_rate": 1000.0})  # fmt: skip
    ctrl = setup.controller
    assert isinstance(ctrl, FeedforwardPID)
    np.testing.assert_array_equal(ctrl.kp, [3000.0, 300.0])
    result = run_setup(setup)
    record = result.record
    assert record.status == "ok", record.reason
    assert record.info["mode"] == mode and record.t.size == 200
    assert all(np.isfinite(a).all() for a in record.arrays().values())
    # continuous: τ is the law at the recorded state; sampled: also the Euler sum of ∫e1
    T = 1e-3 if mode == "sampled" else None
    _, _, tau = _pidff_expected(record, ctrl, T)
    np.testing.assert_allclose(record.tau, tau, rtol=0, atol=1e-9)
    assert result.metrics["max_torque"] == pytest.approx(np.abs(record.tau).max())


# --------------------------------------------------------------------------------------------
# (e) Determinism, (f) divergence
# --------------------------------------------------------------------------------------------


def _assert_identical(a, b):
    arrays_a, arrays_b = a.arrays(), b.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key, arr in arrays_a.items():
        np.testing.assert_array_equal(arr, arrays_b[key], err_msg=key)
        assert arr.dtype == arrays_b[key].dtype, key
    assert (a.status, a.reason, a.stop_time) == (b.status, b.reason, b.stop_time)
    assert a.units == b.units
    drop = ("wall_time",)
    assert {k: v for k, v in a.info.items() if k not in drop} == {
        k: v for k, v in b.info.items() if k not in drop
    }


def test_runs_are_bit_identical():
    """The same setup twice, and a setup rebuilt from the same scenario: identical records,
    with a noisy filtered force sensor and the online planner (states in every part)."""
    scn = scenario("planar2-line-unknown-stiffness", task={"duration": 0.3})
    setup = build_setup(scn)
    first = run_setup(setup).record
    second = run_setup(setup).record
    third = run_setup(build_setup(scn)).record
    assert first.status == "ok", first.reason
    # the randomness and the parts' states are really exercised
    assert np.abs(first.signal("sensor.f_n") - first.f_n).max() > 1e-3
    assert np.ptp(first.signal("generator.depth_d")) > 0
    _assert_identical(first, second)
    _assert_identical(first, third)


DIVERGING = {
    "task": {"duration": 1.0},
    "actuators": {"torque_limit": None},  # with the rated torques it saturates instead
    "controller": {"type": "pd", "gains": {"kp": 3.0e3, "kd": 30.0}, "coupling_check": "off"},
    "simulation": {"integrator": "euler", "control_rate": 100.0, "physics_dt": 0.01},
}


@pytest.mark.parametrize(
    ("v_max", "reason"),
    [(None, STATUS_REASONS[2]), (np.inf, STATUS_REASONS[1])],
    ids=["runaway", "non-finite"],
)
def test_divergence_is_a_result(v_max, reason):
    """PD gains 60× (joint 1) and 600× (joint 2) the default design at 100 Hz, far beyond what a
    10 ms semi-implicit Euler step holds: the run stops with status "diverged", the reason and
    the time, and the record ends there, finite. v_max = inf lets it run on to inf / NaN."""
    setup = setup_of(PLANAR2, **DIVERGING)
    sim = setup.scenario.simulation
    T = 1.0 / sim.control_rate
    runs = [simulate_sampled(setup.engine, setup.controller, setup.reference, setup.sensors,
                             1.0, sim.control_rate, sim.physics_dt, setup.q0,
                             setup.coordinate_index,
                             v_max=None if v_max is None else np.full(2, v_max))
            for _ in range(2)]  # fmt: skip
    r = runs[0]
    assert r.status == "diverged"
    assert r.reason == reason
    assert r.stop_time is not None and 0.0 < r.stop_time < 1.0
    m = r.t.size
    assert 3 <= m < 100
    # the last period recorded is the one whose step went bad
    assert r.t[-1] + T == pytest.approx(r.stop_time, abs=1e-12)
    for key, arr in r.arrays().items():
        assert arr.shape[0] == m, key
        assert np.isfinite(arr).all(), key
    assert np.abs(r.qdot).max() > 1.0  # it was on its way out
    _assert_identical(r, runs[1])  # and diverges the same way every time


def test_divergence_through_run_setup():
    result = run_setup(setup_of(PLANAR2, **DIVERGING))
    r = result.record
    assert r.status == "diverged" and r.reason in STATUS_REASONS.values()
    assert r.t[-1] < r.stop_time < 1.0
    assert np.isfinite(result.metrics["max_torque"])


_FALLBACK_RUN = """
import json, sys
import numpy as np
from adcc import dynamics
from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario
data = load_yaml(open(sys.argv[1]).read())
merge_updates(data, {"task": {"duration": 0.2}})
res = run_setup(build_setup(parse_scenario(data)))
print(json.dumps({"backend": dynamics.backend(), "dynamics": res.record.info["dynamics"],
                  "q": res.record.q.tolist(), "tau": res.record.tau.tolist()}))
"""


def test_the_same_loop_runs_on_the_python_dynamics_fallback(tmp_path):
    """Without the shim (no compiler at install time) the same compiled loop runs on
    Pinocchio's Python bindings, says so, and gives the same run."""
    import json
    import os
    import subprocess
    import sys

    path = SCENARIOS / f"{PLANAR2}.yaml"
    env = dict(os.environ, ADCC_DYNAMICS="python")
    out = subprocess.run([sys.executable, "-c", _FALLBACK_RUN, str(path)], env=env,
                         capture_output=True, text=True, timeout=300, check=True)  # fmt: skip
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["backend"] == "python" and got["dynamics"] == "python"
    res = run_setup(setup_of(PLANAR2, task={"duration": 0.2}))
    assert res.record.info["dynamics"] == "shim"
    np.testing.assert_allclose(np.array(got["q"]), res.record.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(got["tau"]), res.record.tau, rtol=0, atol=1e-6)


def test_payload_changes_must_keep_the_kinematics():
    """The engine's handles share one tool pose (the pose cache): a 'payload change' to an arm
    with another tool frame is refused, naming the field; another payload is accepted."""
    from adcc.contact import ContactModel
    from adcc.robots import Robot, load_robot
    from adcc.surfaces import Plane

    ur5 = load_robot("ur5")
    contact = ContactModel(Plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), 1.0e4)
    PinocchioEngine(ur5, contact, changes=[(0.5, load_robot("ur5", payload=1.0))])
    other_tool = Robot(load_robot("ur5").model, "forearm_link", name="ur5-forearm")
    with pytest.raises(ConfigError, match=r"plant\.payload_changes"):
        PinocchioEngine(ur5, contact, changes=[(0.5, other_tool)])


def test_the_runaway_check_reads_the_joint_speeds():
    """A joint started at 10 rad/s against a bound of 5 rad/s is stopped as a runaway after the
    first period, although every angle stays far below 5 (the check is on q̇, not q)."""
    setup = setup_of(PLANAR2)
    sim = setup.scenario.simulation
    T = 1.0 / sim.control_rate
    r = simulate_sampled(setup.engine, setup.controller, setup.reference, setup.sensors, 0.05,
                         sim.control_rate, sim.physics_dt or T, setup.q0, setup.coordinate_index,
                         v0=np.array([10.0, 0.0]), v_max=np.full(2, 5.0))  # fmt: skip
    assert r.status == "diverged" and r.reason == STATUS_REASONS[2]
    assert r.stop_time == pytest.approx(T) and np.abs(r.q).max() < 5.0


def test_a_non_finite_output_names_the_part_that_gave_it():
    """The loop's reason for a period's outputs: 4 for a non-finite Reference, 3 for a
    non-finite torque (:data:`STATUS_REASONS`), 0 when both are finite."""
    from adcc.sim.loop import _output_reason

    finite, bad = np.zeros(3), np.array([0.0, np.nan, 0.0])
    assert _output_reason(bad, finite) == 4 and STATUS_REASONS[4].startswith("the reference")
    assert _output_reason(finite, bad) == 3 and "torque" in STATUS_REASONS[3]
    assert _output_reason(bad, bad) == 4
    assert _output_reason(finite, finite) == 0

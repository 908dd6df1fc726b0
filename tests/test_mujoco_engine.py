"""The MuJoCo engine (``simulation.engine: mujoco``) against the Pinocchio engine: the same
plant by independent rigid-body code.

The references are Pinocchio's (its Python bindings: CRBA, RNE, frame Jacobian, kinematics)
and whole closed-loop runs on the Pinocchio engine; MuJoCo's numbers come from its C library
(the model built from the plant arm by adcc.engines.mujoco_model). The engine tests of
tests/test_loop.py run on both engines too (q̈ against pin.aba, the observation against (2.4)
written out, the integrators, the rollouts).
"""

from __future__ import annotations

import copy
import pickle
import sys

import numpy as np
import pytest

from adcc.engines.mujoco_model import MjArm
from adcc.exceptions import ConfigError
from adcc.robots import load_robot, robot_names, scale_masses
from adcc.run import run_setup
from adcc.scenario import build_setup, parse_scenario
from conftest import PLANAR2, short_scenario

pytest.importorskip("mujoco")


def _posture(robot, rng):
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    lo, hi = np.maximum(lo, -3.0), np.minimum(hi, 3.0)
    return rng.uniform(lo, hi)


@pytest.mark.parametrize("name", robot_names())
def test_mass_matrix_bias_jacobian_and_tool_pose_agree(name):
    """On every arm of the registry, with a payload, scaled link masses and rotor inertias
    (armature): MuJoCo's M(q),
    C(q, q̇) q̇ + g(q), tool Jacobian and tool pose equal Pinocchio's to 1e-9 at random states."""
    robot = load_robot(name, payload=0.7)
    robot = scale_masses(robot, np.linspace(0.8, 1.3, robot.nq))
    robot.model.armature = np.linspace(0.05, 0.3, robot.nq)  # rotor inertias on the diagonal
    robot.data = robot.model.createData()
    arm = MjArm(robot)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v = _posture(robot, rng), rng.normal(size=robot.nq)
        m_ref = robot.mass_matrix(q)
        np.testing.assert_allclose(
            arm.mass_matrix(q), m_ref, rtol=0, atol=1e-9 * np.abs(m_ref).max()
        )
        b_ref = robot.nonlinear_effects(q, v)
        np.testing.assert_allclose(arm.bias(q, v), b_ref, rtol=0, atol=1e-9 * np.abs(b_ref).max())
        np.testing.assert_allclose(arm.tool_jacobian(q), robot.tool_jacobian(q), rtol=0, atol=1e-9)
        p, rot = arm.tool_pose(q)
        p_ref, rot_ref = robot.tool_pose(q)
        np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rot, rot_ref, rtol=0, atol=1e-9)
    # the payload and the scale reach MuJoCo's model: the plain arm's M differs
    plain = MjArm(load_robot(name))
    assert np.abs(plain.mass_matrix(q) - arm.mass_matrix(q)).max() > 1e-3


#: Closed-loop cases (shipped scenario, duration [s], edits): the adaptive servo with known
#: stiffness, the generator (unknown stiffness), a payload picked up during the run, the
#: contact lost and regained over a gap, joint friction with the drives' limits.
RUNS = {
    "ur5-main": ("ur5-plane-known-stiffness", 2.0, {}),
    "panda-sphere": ("panda-sphere-known-stiffness", 1.5, {}),
    "planar2-generator": ("planar2-line-unknown-stiffness", 1.5, {}),
    "ur5-pickup": ("ur5-plane-payload-pickup", 4.5, {}),
    "ur5-gap": ("ur5-plane-gap", 7.0, {}),
    "ur5-friction": ("ur5-plane-known-stiffness", 1.0,
                     {"plant.friction": {"viscous": 0.5, "coulomb": 1.0,
                                         "smoothing_velocity": 0.05},
                      "simulation.integrator": "euler"}),
}  # fmt: skip


def _run(base, duration, edits, engine):
    data = short_scenario(base, {**edits, "simulation.engine": engine}, duration=duration)
    setup = build_setup(parse_scenario(data))
    assert setup.engine.name == engine
    return run_setup(setup).record


@pytest.mark.parametrize("case", sorted(RUNS))
def test_a_closed_loop_run_is_the_same_on_both_engines(case):
    """The same scenario, integrator and step on Pinocchio and on MuJoCo (contact ``law``):
    the contact force agrees to 1e-6 N and the joint angles to 1e-8 rad at every sample
    (issue 22's tolerances), over runs that press, slide, lose contact and pick up a load."""
    base, duration, edits = RUNS[case]
    pin_rec = _run(base, duration, edits, "pinocchio")
    mj_rec = _run(base, duration, edits, "mujoco")
    assert pin_rec.status == mj_rec.status == "ok"
    assert pin_rec.t.size == mj_rec.t.size and pin_rec.t.size > 100
    assert np.max(pin_rec.f_n) > 1.0  # in contact: the comparison sees the contact force
    if case == "ur5-gap":  # the contact is lost over the gap and regained after it
        lost = np.flatnonzero(pin_rec.f_n[pin_rec.t > 1.0] == 0.0)
        assert lost.size > 10 and pin_rec.f_n[-1] > 1.0
    np.testing.assert_allclose(mj_rec.contact_force, pin_rec.contact_force, rtol=0, atol=1e-6)
    np.testing.assert_allclose(mj_rec.q, pin_rec.q, rtol=0, atol=1e-8)


def test_holding_torque_agrees_in_contact():
    """What the drives measure at rest (g − J_pᵀ f − d, pressed into the surface, with a
    disturbance) is the same on both engines."""
    data = short_scenario("ur5-plane-known-stiffness", {"plant.disturbance.constant": 0.4})
    pin_setup = build_setup(parse_scenario(data))
    mj_setup = build_setup(
        parse_scenario({**data, "simulation": {**data["simulation"], "engine": "mujoco"}})
    )
    q = pin_setup.q0 + 1e-3  # pressed a little into the surface
    pin_setup.engine.reset(q)
    assert pin_setup.engine.observe().f_n > 1.0  # in contact: J_pᵀ f is part of it
    want = pin_setup.engine.holding_torque(q)
    np.testing.assert_allclose(mj_setup.engine.holding_torque(q), want, rtol=0, atol=1e-9)


def test_a_copy_has_its_own_data_and_an_engine_is_not_pickled():
    """A deep copy's parameters address its own mjData (every model of a payload change),
    never the original's: the original can go away and the copy steps on; it steps as the
    original does. Pickling is refused with a message (an address does not exist in another
    process)."""
    import gc

    from adcc.engines.mujoco_model import BLOCK, DATA, QFRC, QPOS, QVEL, TOOL

    data = short_scenario("ur5-plane-payload-pickup", {"simulation.engine": "mujoco"}, 4.5)
    setup = build_setup(parse_scenario(data))
    engine = setup.engine
    engine.reset(setup.q0)
    other = copy.deepcopy(engine)
    assert len(other._arms) == 2  # the arm before and after the pickup
    for k, arm in enumerate(other._arms):
        mine = other.params[other._extra + BLOCK * k : other._extra + BLOCK * (k + 1)]
        theirs = engine.params[engine._extra + BLOCK * k : engine._extra + BLOCK * (k + 1)]
        np.testing.assert_array_equal(mine, arm.block())  # its own addresses
        for slot in (DATA, QPOS, QVEL, QFRC, TOOL):
            assert mine[slot] != theirs[slot]
    tau = engine.holding_torque(setup.q0) + 1.0
    before = engine.state.copy()
    assert other.step(tau, 5, 1e-3) == 0
    np.testing.assert_array_equal(engine.state, before)  # the original is untouched
    assert engine.step(tau, 5, 1e-3) == 0
    np.testing.assert_array_equal(engine.state, other.state)
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(engine)
    assert engine.step(tau, 5, 1e-3, 5e-3) == 0
    want = engine.state.copy()
    del engine, setup
    gc.collect()  # the original's mjData is freed: the copy does not use it
    assert other.step(tau, 5, 1e-3, 5e-3) == 0
    np.testing.assert_array_equal(other.state, want)


def test_without_mujoco_the_engine_is_refused_in_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    data = short_scenario(PLANAR2, {"simulation.engine": "mujoco"})
    with pytest.raises(ConfigError, match=r"simulation\.engine.*pip install mujoco-core") as err:
        build_setup(parse_scenario(data))
    assert "\n" not in str(err.value)


def _mujoco_from_urdf(path: str, joints: list[str]):
    """MuJoCo's own URDF compiler on the file (geometry stripped: meshes are not needed),
    the joints that the arm does not move (the Panda's fingers) and their couplings removed."""
    import re

    import mujoco

    text = open(path, encoding="utf-8").read()
    text = re.sub(r"<(visual|collision)>.*?</\1>", "", text, flags=re.S)
    text = re.sub(
        r"(<robot[^>]*>)",
        r'\1<mujoco><compiler discardvisual="true" '
        r'fusestatic="false" balanceinertia="false"/></mujoco>',
        text,
        count=1,
    )
    spec = mujoco.MjSpec.from_string(text)
    for joint in list(spec.joints):
        if joint.name not in joints:
            spec.delete(joint)
    for eq in list(spec.equalities):
        spec.delete(eq)
    model = spec.compile()
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_the_model_is_what_mujocos_own_urdf_compiler_makes(name):
    """The engine's MuJoCo model is translated from the plant's Pinocchio model; MuJoCo's own
    URDF compiler, reading the same file, gives the same M(q) and g(q) to 1e-9: the
    translation (placements, axes, inertias) does not depend on Pinocchio's parse."""
    import mujoco

    robot = load_robot(name)
    assert robot.urdf_path is not None
    model, data = _mujoco_from_urdf(robot.urdf_path, robot.joint_names)
    assert [model.joint(i).name for i in range(model.njnt)] == robot.joint_names
    arm = MjArm(robot)
    rng = np.random.default_rng(11)
    for _ in range(4):
        q = _posture(robot, rng)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        m_urdf = np.zeros((robot.nq, robot.nq))
        mujoco.mj_fullM(model, data, m_urdf)
        np.testing.assert_allclose(arm.mass_matrix(q), m_urdf, rtol=0, atol=1e-9)
        np.testing.assert_allclose(arm.bias(q, np.zeros(robot.nq)), data.qfrc_bias, rtol=0,
                                   atol=1e-9)  # fmt: skip

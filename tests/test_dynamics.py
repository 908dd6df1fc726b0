"""The dynamics backend (adcc.dynamics) computes what Pinocchio's Python API computes.

Both backends are checked: the compiled shim (this dev install builds it) in this process, and
the Python fallback (ctypes callbacks under the same symbols) in a subprocess with
``ADCC_DYNAMICS=python``. The same numba code, cached on disk, runs on both.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from adcc import dynamics
from adcc.exceptions import ModelError
from adcc.robots import load_robot

ROBOTS = ("ur5", "panda", "planar2")
#: The repository (this file also runs as a script in a child process: no conftest there).
REPO = Path(__file__).resolve().parents[1]
TOL = 1e-10
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def tool_force_reference(model, data, fid, q, v, tau, f):
    """q̈ of Pinocchio's ABA under τ + J_pᵀ f, J_p from its frame Jacobian (an independent
    path: the wrappers apply f as ABA's external force, with no Jacobian)."""
    jac = pin.computeFrameJacobian(model, data, q, fid, _LWA)
    return pin.aba(model, data, q, v, tau + jac[:3].T @ f)


def robot_differences(name: str, seed: int = 7) -> dict[str, float]:
    """Largest |wrapper - Pinocchio| of every wrapper on ``name`` at random states."""
    robot = load_robot(name)
    model, fid, n = robot.model, robot.tool_frame_id, robot.nq
    data = model.createData()
    rng = np.random.default_rng(seed)
    h = dynamics.create(model, fid)
    err = dict.fromkeys(
        (
            "aba",
            "aba_tool_force",
            "aba_tool_force_after_pass",
            "aba_tool_force_stale_pass",
            "aba_tool_force_stale_q",
            "aba_tool_force_after_other_call",
            "aba_tool_force_zero",
            "first_pass_p",
            "first_pass_R",
            "rnea",
            "gravity",
            "crba",
            "p",
            "R",
            "J",
            "pose_p",
            "pose_R",
            "log3",
        ),
        0.0,
    )

    def upd(key, a, b):
        err[key] = max(err[key], float(np.max(np.abs(np.asarray(a) - np.asarray(b)))))

    try:
        for _ in range(3):
            q = rng.uniform(-np.pi, np.pi, n)
            v = rng.uniform(-2.0, 2.0, n)
            tau = rng.uniform(-10.0, 10.0, n)
            a = rng.uniform(-5.0, 5.0, n)
            out = np.full(n, np.nan)
            assert dynamics.aba(h, q, v, tau, out) == dynamics.OK
            upd("aba", out, pin.aba(model, data, q, v, tau))
            assert dynamics.rnea(h, q, v, a, out) == dynamics.OK
            upd("rnea", out, pin.rnea(model, data, q, v, a))
            assert dynamics.gravity(h, q, out) == dynamics.OK
            upd("gravity", out, pin.computeGeneralizedGravity(model, data, q))
            M = np.full((n, n), np.nan)
            assert dynamics.crba(h, q, M) == dynamics.OK
            m = pin.crba(model, data, q)
            upd("crba", M, np.triu(m) + np.triu(m, 1).T)

            p, R, J = np.full(3, np.nan), np.full((3, 3), np.nan), np.full((6, n), np.nan)
            assert dynamics.tool_kinematics(h, q, p, R, J) == dynamics.OK
            jac = pin.computeFrameJacobian(model, data, q, fid, _LWA)
            upd("J", J, jac)
            upd("p", p, data.oMf[fid].translation)
            upd("R", R, data.oMf[fid].rotation)
            p[:], R[:] = np.nan, np.nan
            assert dynamics.tool_pose(h, q, p, R) == dynamics.OK
            pin.forwardKinematics(model, data, q)
            pose = pin.updateFramePlacement(model, data, fid)
            upd("pose_p", p, pose.translation)
            upd("pose_R", R, pose.rotation)

            # ABA with the tool force as an external force = ABA under τ + J_pᵀ f, J_p from
            # Pinocchio's frame Jacobian (an independent path: no Jacobian in the wrapper)
            f = rng.uniform(-50.0, 50.0, 3)
            want = tool_force_reference(model, data, fid, q, v, tau, f)
            out[:] = np.nan
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            upd("aba_tool_force", out, want)
            # finishing the first pass kept in the handle (the engine's path): the pass's pose
            # is the tool pose, and the result is the same
            p[:], R[:], out[:] = np.nan, np.nan, np.nan
            assert dynamics.aba_first_pass(h, q, v, p, R) == dynamics.OK
            upd("first_pass_p", p, pose.translation)
            upd("first_pass_R", R, pose.rotation)
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            upd("aba_tool_force_after_pass", out, want)
            # a pass kept at another q̇ is not reused (it would give other bias forces)
            v2 = v + 0.5
            assert dynamics.aba_first_pass(h, q, v2, p, R) == dynamics.OK
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            upd("aba_tool_force_stale_pass", out, want)
            # nor one kept at another q with the same q̇
            assert dynamics.aba_first_pass(h, q + 0.4, v, p, R) == dynamics.OK
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            upd("aba_tool_force_stale_q", out, want)
            # another call on the handle between the two overwrites the data: forgotten
            assert dynamics.aba_first_pass(h, q, v, p, R) == dynamics.OK
            assert dynamics.aba(h, q + 0.3, v2, tau, np.zeros(n)) == dynamics.OK
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            upd("aba_tool_force_after_other_call", out, want)
            assert dynamics.aba_first_pass(h, q, v, p, R) == dynamics.OK
            assert dynamics.aba_tool_force(h, q, v, tau, np.zeros(3), out) == dynamics.OK
            upd("aba_tool_force_zero", out, pin.aba(model, data, q, v, tau))

            # log3: the tool orientation, a random rotation and one near π
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            for rot in (R.copy(), pin.exp3(rng.normal(size=3)), pin.exp3((np.pi - 1e-7) * axis)):
                w = np.full(3, np.nan)
                assert dynamics.log3(np.ascontiguousarray(rot), w) == dynamics.OK
                upd("log3", w, pin.log3(rot))
    finally:
        dynamics.destroy(h)
    return err


def report() -> dict:
    """Backend, differences on every robot and the error paths (also run in a subprocess)."""
    h = 0  # with the shim, a released handle is a dangling pointer: only 0 is safe
    if dynamics.backend() == "python":
        robot = load_robot("planar2")
        h = dynamics.create(robot.model, robot.tool_frame_id)
        dynamics.destroy(h)
    bad = dynamics.aba(h, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
    return {
        "backend": dynamics.backend(),
        "reason": dynamics.fallback_reason(),
        "diff": {name: robot_differences(name) for name in ROBOTS},
        "released_handle": int(bad),
        "released_error": dynamics.last_error() if bad == dynamics.BAD_HANDLE else "",
    }


def _check(rep: dict) -> None:
    for name in ROBOTS:
        worst = max(rep["diff"][name].values())
        assert worst < TOL, (name, rep["diff"][name])


@pytest.mark.skipif(
    bool(os.environ.get("ADCC_NO_KERNEL")), reason="shim disabled by ADCC_NO_KERNEL"
)
def test_shim_is_used():
    """The dev install builds the shim (CI must not silently fall back to Python)."""
    assert dynamics.backend() == "shim", dynamics.fallback_reason()
    assert dynamics.fallback_reason() == ""


@pytest.mark.parametrize("name", ROBOTS)
def test_wrappers_agree_with_pinocchio(name):
    err = robot_differences(name)
    assert max(err.values()) < TOL, err


def test_python_fallback_agrees():
    """With ADCC_DYNAMICS=python the same cached numba wrappers run on ctypes callbacks."""
    env = dict(os.environ, ADCC_DYNAMICS="python")
    code = f"import json, runpy; print(json.dumps(runpy.run_path({__file__!r})['report']()))"
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout.strip().splitlines()[-1])
    assert rep["backend"] == "python"
    assert "ADCC_DYNAMICS=python" in rep["reason"]
    _check(rep)
    assert rep["released_handle"] == dynamics.BAD_HANDLE
    assert "handle" in rep["released_error"]


def test_bad_arguments_and_handles():
    robot = load_robot("planar2")
    h = dynamics.create(robot.model, robot.tool_frame_id)
    try:
        assert dynamics.nv(h) == 2
        z = np.zeros(2)
        assert dynamics.aba(h, z, z, np.zeros(3), np.zeros(2)) == dynamics.BAD_ARGUMENTS
        assert dynamics.aba(h, z, z, z, np.zeros(4)[::2]) == dynamics.BAD_ARGUMENTS
        J = np.zeros((6, 3))
        assert dynamics.tool_kinematics(h, z, np.zeros(3), np.eye(3), J) == dynamics.BAD_ARGUMENTS
        assert dynamics.crba(h, z, np.zeros((3, 3))) == dynamics.BAD_ARGUMENTS
        assert dynamics.log3(np.eye(3), np.zeros(2)) == dynamics.BAD_ARGUMENTS
        assert dynamics.aba(0, z, z, z, z.copy()) == dynamics.BAD_HANDLE
        assert "handle" in dynamics.last_error()
    finally:
        dynamics.destroy(h)
    dynamics.destroy(h)  # released twice: no-op
    assert dynamics.nv(h) == -1
    with pytest.raises(ModelError, match="tool frame id"):
        dynamics.create(robot.model, len(robot.model.frames))
    with pytest.raises(TypeError):
        dynamics.create("planar2", 0)


def test_numba_caller_is_cached_and_runs_on_both_backends(tmp_path):
    """A cache=True numba function calling ``pin_aba`` compiles once (shim), then the cached
    code loads and runs on the Python fallback with the same result."""
    (tmp_path / "user_law.py").write_text(
        textwrap.dedent(
            """
            from adcc._jit import jit
            from adcc.dynamics import pin_aba

            @jit
            def accel(h, q, v, tau, qdd):
                return pin_aba(h, q.ctypes, v.ctypes, tau.ctypes, qdd.ctypes)
            """
        )
    )
    code = textwrap.dedent(
        """
        import json, sys
        import numpy as np
        sys.path.insert(0, sys.argv[1])
        import user_law
        from adcc import dynamics
        from adcc.robots import load_robot
        r = load_robot("ur5")
        h = dynamics.create(r.model, r.tool_frame_id)
        q, v, tau = np.linspace(-1, 1, 6), np.linspace(1, -1, 6), np.linspace(-3, 3, 6)
        qdd = np.zeros(6)
        rc = user_law.accel(h, q, v, tau, qdd)
        st = user_law.accel.stats
        print(json.dumps({"backend": dynamics.backend(), "rc": int(rc), "qdd": qdd.tolist(),
                          "hits": sum(st.cache_hits.values()),
                          "misses": sum(st.cache_misses.values())}))
        """
    )

    def run(mode):
        env = dict(os.environ, ADCC_DYNAMICS=mode)
        out = subprocess.run(
            [sys.executable, "-c", code, str(tmp_path)],
            env=env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout.strip().splitlines()[-1])

    first = run("auto")
    second = run("python")
    assert first["rc"] == second["rc"] == dynamics.OK
    assert first["misses"] >= 1 and first["hits"] == 0
    assert second["backend"] == "python" and second["hits"] >= 1 and second["misses"] == 0
    np.testing.assert_allclose(second["qdd"], first["qdd"], rtol=0, atol=TOL)


@pytest.mark.skipif(dynamics.backend() != "shim", reason="the shim is not in use")
def test_shim_reads_the_binary_and_the_text_serialization_alike():
    """Handles are made from Pinocchio's binary serialization (the text one is the fallback):
    both give the same numbers bit for bit, and a truncated buffer is refused, not read."""
    robot = load_robot("panda", payload=0.4)
    lib = dynamics._BACKEND.lib
    stream = pin.serialization.StreamBuffer()
    robot.model.saveToBinary(stream)
    binary = bytes(stream.tobytes())
    text = robot.model.saveToString().encode()
    fid = robot.tool_frame_id
    handles = [lib.adcc_pin_create_binary(binary, len(binary), fid),
               lib.adcc_pin_create(text, len(text), fid)]  # fmt: skip
    assert all(handles)
    try:
        rng = np.random.default_rng(3)
        q, v, tau = rng.uniform(-1.0, 1.0, (3, robot.nq))
        out = []
        for h in handles:
            a, M = np.zeros(robot.nq), np.zeros((robot.nq, robot.nq))
            assert lib.adcc_pin_nv(h) == robot.nq
            assert dynamics.aba(h, q, v, tau, a) == dynamics.OK
            assert dynamics.crba(h, q, M) == dynamics.OK
            out.append((a, M))
        np.testing.assert_array_equal(out[0][0], out[1][0])
        np.testing.assert_array_equal(out[0][1], out[1][1])
        np.testing.assert_array_equal(out[0][1], robot.mass_matrix(q))  # the payload is in
    finally:
        for h in handles:
            lib.adcc_pin_destroy(h)
    assert lib.adcc_pin_create_binary(binary[: len(binary) // 2], len(binary) // 2, fid) == 0
    assert dynamics.last_error()


@pytest.mark.parametrize(("frame", "moves"), [("base_link", False), ("shoulder_link", False),
                                              ("upper_arm_link", True), ("forearm_link", True),
                                              ("wrist_1_link", True)])  # fmt: skip
def test_tool_force_on_a_frame_inside_the_chain(frame, moves):
    """aba_tool_force with the tool frame on a middle link (its parent joint is not the last;
    base_link: the universe): Pinocchio's ABA under τ + J_pᵀ f, J_p that frame's Jacobian
    (zero on the base and on the first joint's axis, where f moves nothing)."""
    model = load_robot("ur5", payload=0.5).model
    fid = model.getFrameId(frame)
    data = model.createData()
    h = dynamics.create(model, fid)
    rng = np.random.default_rng(11)
    try:
        for _ in range(3):
            q, v, tau = rng.uniform(-2.0, 2.0, (3, 6))
            f = rng.uniform(-40.0, 40.0, 3)
            p, R = np.zeros(3), np.zeros((3, 3))
            assert dynamics.aba_first_pass(h, q, v, p, R) == dynamics.OK
            out = np.full(6, np.nan)
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            want = tool_force_reference(model, data, fid, q, v, tau, f)
            np.testing.assert_allclose(out, want, rtol=1e-10, atol=1e-10)
            effect = np.abs(want - pin.aba(model, data, q, v, tau)).max()
            assert effect > 1e-3 if moves else effect < 1e-12
    finally:
        dynamics.destroy(h)


def test_address_and_float_bits_are_the_views_they_replace():
    """``address(a, i)`` is the pointer of ``a[i:].ctypes`` (the shim reads the same numbers
    through both), and ``float_bits`` gives the int64 of a handle carried as a float64."""
    import numba

    from adcc._jit import address, float_bits
    from adcc.dynamics import pin_log3

    @numba.njit
    def log3_both(a, i, out):
        rc = pin_log3(address(a, i), address(out, 0))
        return rc | pin_log3(a[i:].ctypes, out[3:].ctypes)

    @numba.njit
    def bits(p, i):
        return float_bits(p[i]), p[i : i + 1].view(np.int64)[0]

    rot = pin.exp3(np.array([0.3, -0.2, 0.5]))
    a = np.concatenate([np.full(7, 9.0), rot.ravel()])
    out = np.full(6, np.nan)
    assert log3_both(a, 7, out) == dynamics.OK
    np.testing.assert_array_equal(out[:3], out[3:])
    np.testing.assert_allclose(out[:3], [0.3, -0.2, 0.5], atol=1e-12)
    robot = load_robot("planar2")
    handle = dynamics.Handle(robot.model, robot.tool_frame_id)
    p = np.array([2.0, handle.as_float(), 1.0])
    got, want = bits(p, 1)
    assert got == want == handle.value


def _owner_probe():
    """A compiled ``has_owner(a)``: whether the array a carries numba's owner (meminfo)."""
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def has_owner(typingctx, arr):
        def codegen(context, builder, sig, args):
            ary = context.make_array(sig.args[0])(context, builder, args[0])
            null = context.get_constant_null(types.voidptr)
            return builder.icmp_unsigned("!=", builder.bitcast(ary.meminfo, null.type), null)

        return types.boolean(arr), codegen

    return has_owner


def test_view_and_row_are_the_slices_they_replace_without_an_owner():
    """``view(a, i, j)`` is ``a[i:j]`` and ``row(b, k)`` is ``b[k]`` (same numbers, writes go
    through to the base), and neither carries numba's owner pointer (meminfo), which is what
    spares them the atomic reference counting: the slices they replace do carry it."""
    import numba

    from adcc._jit import row, view

    has_owner = _owner_probe()

    @numba.njit
    def both(a, b, i, j, k):
        v, r = view(a, i, j), row(b, k)
        v[0] = -1.0
        r[1] = -2.0
        owners = (has_owner(v), has_owner(r), has_owner(a[i:j]), has_owner(b[k]))
        return v.sum() - a[i:j].sum(), r.sum() - b[k].sum(), v.size, r.size, owners

    a = np.arange(10.0)
    b = np.arange(12.0).reshape(3, 4)
    dv, dr, nv, nr, owners = both(a, b, 2, 7, 1)
    assert (dv, dr, nv, nr) == (0.0, 0.0, 5, 4)
    assert a[2] == -1.0 and b[1, 1] == -2.0
    assert owners == (False, False, True, True)


def test_stack_empty_is_scratch_of_its_size_that_nothing_else_shares():
    """``stack_empty(k)`` gives k writable float64 slots, without an owner (no heap, no
    reference count); two made in one call do not overlap, and one made again in a loop is
    the same memory (its old contents there, as ``np.empty`` may have); a size that is not a
    compile-time integer is a typing error."""
    import numba
    from numba.core.errors import TypingError

    from adcc._jit import stack_empty

    has_owner = _owner_probe()

    @numba.njit
    def owners():
        return has_owner(stack_empty(2)), has_owner(np.empty(2))

    assert owners() == (False, True)

    @numba.njit
    def scratch(rounds):
        total = 0.0
        first = np.empty(0)
        for k in range(rounds):
            a = stack_empty(4)
            b = stack_empty(3)
            if k == 0:
                first = a.copy()  # (uninitialised: whatever was there)
                for i in range(4):
                    a[i] = 10.0 + i
            for i in range(3):
                b[i] = -1.0
            total += a.sum() + b.sum()
        return total, a.size, b.size, first.size

    total, na, nb, nf = scratch(3)
    assert (na, nb, nf) == (4, 3, 4)
    assert total == 3 * (10.0 + 11.0 + 12.0 + 13.0 - 3.0)  # a kept its values: b is elsewhere

    @numba.njit
    def sized(n):
        return stack_empty(n).size

    with pytest.raises(TypingError):
        sized(3)


def test_tool_force_with_rotor_inertia():
    """With armature (rotor inertia on each joint's diagonal, which ABA's backward pass adds),
    the split ABA still equals Pinocchio's ABA under τ + J_pᵀ f, first pass kept or not."""
    robot = load_robot("ur5", payload=0.3)
    model = robot.model.copy()
    model.armature = np.linspace(0.05, 0.3, model.nv)
    data = model.createData()
    fid = robot.tool_frame_id
    h = dynamics.create(model, fid)
    rng = np.random.default_rng(5)
    try:
        for _ in range(3):
            q, v, tau = rng.uniform(-2.0, 2.0, (3, 6))
            f = rng.uniform(-40.0, 40.0, 3)
            want = tool_force_reference(model, data, fid, q, v, tau, f)
            without = tool_force_reference(robot.model, robot.model.createData(), fid, q, v,
                                           tau, f)  # fmt: skip
            assert np.abs(want - without).max() > 1e-3  # the armature matters here
            out, p, R = np.full(6, np.nan), np.zeros(3), np.zeros((3, 3))
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            np.testing.assert_allclose(out, want, rtol=1e-10, atol=1e-10)
            assert dynamics.aba_first_pass(h, q, v, p, R) == dynamics.OK
            assert dynamics.aba_tool_force(h, q, v, tau, f, out) == dynamics.OK
            np.testing.assert_allclose(out, want, rtol=1e-10, atol=1e-10)
    finally:
        dynamics.destroy(h)


def test_address_refuses_what_it_cannot_point_into():
    """``address`` types only contiguous, writable 1-D float64 arrays (a strided, 2-D, float32
    or read-only array is a typing error, not a wrong pointer)."""
    import numba
    from numba.core.errors import TypingError

    from adcc._jit import address
    from adcc.dynamics import pin_log3

    @numba.njit
    def use(a):
        return pin_log3(address(a, 0), address(a, 0))

    read_only = np.eye(3).ravel()
    read_only.flags.writeable = False
    for bad in (np.eye(6).ravel()[::2], np.eye(3), np.eye(3, dtype=np.float32).ravel(),
                read_only):  # fmt: skip
        with pytest.raises(TypingError):
            use(bad)


def test_compile_elsewhere_compiles_in_a_child_and_the_kernel_waits(monkeypatch):
    """On a cold cache the engine's laws compile in a child process (adcc._jit.compile_elsewhere):
    the kernel waits for its own law (the child names each one it cached) and gives the same
    law; a child that fails leaves the kernel to compile in this process."""
    import adcc._jit as jitmod
    from adcc.controllers.pd import pd_output

    monkeypatch.setattr(jitmod, "_is_cached", lambda k: False)
    fresh = jitmod.Kernel(pd_output.signature, pd_output.py_func)
    assert jitmod.compile_elsewhere([fresh])
    child = fresh._pending
    assert child is not None
    p = np.array([2.0, 10.0, 20.0, 1.0, 2.0])
    obs = np.zeros(3 * 2 + 20)
    obs[1:3] = [0.1, -0.2]
    ref = np.zeros(2 * 2 + 4)
    tau, want = np.zeros(2), np.zeros(2)
    fresh(p, np.zeros(0), obs, ref, tau, np.zeros(0))
    # the kernel went on once the child said its law was in the cache
    assert fresh._pending is None and "adcc.controllers.pd:pd_output" in child.done
    assert child.proc.wait() == 0
    pd_output(p, np.zeros(0), obs, ref, want, np.zeros(0))
    np.testing.assert_array_equal(tau, want)
    np.testing.assert_allclose(tau, [-10.0 * 0.1, -20.0 * -0.2])
    assert not jitmod.compile_elsewhere([fresh])  # compiled: nothing to do
    broken = jitmod.Kernel(pd_output.signature, pd_output.py_func)
    broken.__module__ = "adcc.no_such_module"
    assert jitmod.compile_elsewhere([broken])
    child = broken._pending
    broken(p, np.zeros(0), obs, ref, tau, np.zeros(0))
    assert child.returncode != 0
    np.testing.assert_array_equal(tau, want)


def test_compile_ahead_takes_every_law_a_sampled_run_calls(monkeypatch):
    """compile_ahead hands the child the engine's laws first, then the loop, the sensors' law
    and the controller's laws (not the reference source's: the parent plans with them); the
    child finds a Kernel kept under another name than its law's (the loop's LOOP_KERNEL)."""
    import adcc._jit as jitmod
    import adcc.scenario.build as build
    from adcc.controllers.adaptive_decentralized import AdaptiveDecentralizedController as C
    from adcc.engines.pinocchio_engine import PinocchioEngine
    from adcc.scenario import load_yaml, parse_scenario
    from adcc.sensors.suite import SensorSuite
    from adcc.sim.loop import LOOP_KERNEL

    seen = []
    monkeypatch.setattr(build, "compile_elsewhere", lambda ks: seen.append(list(ks)) or True)
    data = load_yaml((REPO / "scenarios" / "ur5-plane-known-stiffness.yaml").read_text())
    assert build.compile_ahead(parse_scenario(data))
    want = [*PinocchioEngine.compiled_laws("sampled"), LOOP_KERNEL, SensorSuite.step_kernel,
            C.step_kernel, C.output_kernel, C.derivative_kernel]  # fmt: skip
    assert seen == [want]
    cont = REPO / "scenarios" / "ur5-plane-known-stiffness-continuous.yaml"
    build.compile_ahead(parse_scenario(load_yaml(cont.read_text())))
    assert seen[1] == PinocchioEngine.compiled_laws("continuous")
    jitmod._compile_named(["adcc.sim.loop:run_loop"])  # resolves to LOOP_KERNEL (cached)
    assert LOOP_KERNEL._dispatcher is not None

"""The exported C servos (issue #23): ``adcc export --target c`` and ``controller: exported``.

The C servo is a second copy of the per-joint law (adaptive_law, dob's observer). It is allowed
only because this file checks it, at every run of the suite, step for step against the built-in
law: compiled with ``cc`` and run in the simulator's loop on shipped scenarios (known and
unknown stiffness, the payload pickup, encoder noise with a glitch the input guard holds), the
exported servo's torques must agree with the built-in law's to 1e-12 relative in double at
every step; in float the closed-loop metrics within the bound of docs/hardware.md; fed
recorded inputs with jittered sample times and bad inputs (NaN, a stale encoder, a bad sample
time), its status and held output must be those the docs state.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from adcc.cli import main
from adcc.controllers import adaptive_law as law
from adcc.controllers.exported import _P_HEAD as PARAM_HEAD
from adcc.controllers.exported import BAD_DT, HELD, SATURATED, ExportedController
from adcc.export import export_scenario
from adcc.export.c import DT_MAX_PERIODS, param_fields
from adcc.run import run_setup
from adcc.scenario import parse_scenario
from adcc.scenario.build import build_setup
from adcc.types import make_observation, make_reference
from conftest import apply_edits, short_scenario

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc)")

UR5 = "ur5-plane-known-stiffness"
#: Relative agreement required in double at every step.
REL = 1e-12


def _exported(data: dict, folder: Path, precision: str = "double") -> dict:
    """``data`` with its controller replaced by the export in ``folder`` (same stiffness
    knowledge and generator, so the reference is the same)."""
    old = data.get("controller", {})
    ctrl = {"type": "exported", "from": str(folder), "precision": precision,
            "stiffness": old.get("stiffness", "known")}  # fmt: skip
    if "generator" in old:
        ctrl["generator"] = old["generator"]
    return apply_edits(data, {"controller": ctrl})


def _pair(tmp_path: Path, base: str, edits: dict | None, duration: float,
          precision: str = "double"):  # fmt: skip
    """(built-in result, exported result, export folder) of one short scenario."""
    data = short_scenario(base, edits, duration)
    setup = build_setup(parse_scenario(data))
    folder = tmp_path / f"export-{base}"
    export_scenario(setup, folder)
    builtin = run_setup(setup)
    exported = run_setup(build_setup(parse_scenario(_exported(data, folder, precision))))
    return builtin, exported, folder


def _assert_agree(builtin, exported) -> None:
    b, e = builtin.record, exported.record
    assert b.status == e.status == "ok", (b.reason, e.reason)
    assert b.tau.shape == e.tau.shape and b.t.size > 100
    err = np.abs(e.tau - b.tau)
    assert (err <= REL * np.abs(b.tau)).all(), f"worst {err.max():.3g} N·m"
    ns = builtin.setup.controller.namespace
    for name in ("u", "z", "rho", "epsilon"):  # the law's inner values too
        want, got = b.signals[f"{ns}.{name}"], e.signals[f"exported.{name}"]
        assert (np.abs(got - want) <= REL * np.abs(want)).all(), name


# fmt: off
CASES = {
    "known": (UR5, {}, 1.0),
    "unknown": ("ur5-plane-unknown-stiffness", {}, 1.0),
    "payload": ("ur5-plane-payload-pickup",
                {"plant.payload_changes": [{"time": 0.6, "payload": 3.5}]}, 1.0),
    "encoder_noise": (UR5, {"sensors.encoders": {"noise_std": 2e-5, "resolution": 1e-5,
                                                 "velocity": "differenced"},
                            "faults.encoder_glitch": [{"time": 0.4, "joint": 1, "jump": 0.05}]},
                      1.0),
    "pid": (UR5, {"controller.type": "pid"}, 0.6),
    "dob": (UR5, {"controller.type": "dob_decentralized"}, 0.6),
    "adaptive_position": (UR5, {"controller.type": "adaptive_position"}, 0.6),
    "planar2_unknown": ("planar2-line-unknown-stiffness", {}, 1.0),
}
# fmt: on


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_exported_servo_agrees_with_the_built_in_law_at_every_step(tmp_path, case):
    """Double: every torque (and u, z, ρ̂, ε_eff) within 1e-12 relative of the built-in
    law's, over the whole closed-loop run."""
    base, edits, duration = CASES[case]
    builtin, exported, _ = _pair(tmp_path, base, edits, duration)
    _assert_agree(builtin, exported)
    if case == "encoder_noise":  # the input guard held samples: the loop froze the C state too
        assert builtin.metrics.get("fault_events", 0) > 0
    if case == "dob":
        want = builtin.record.signals["dob.disturbance_estimate"]
        assert np.abs(exported.record.signals["exported.disturbance"] - want).max() <= \
            REL * np.abs(want).max()  # fmt: skip


def test_the_check_sees_a_wrong_parameter(tmp_path):
    """The agreement check can fail: one gain of one joint 0.1 % off in the exported table is
    seen in the torques."""
    data = short_scenario(UR5, None, 0.3)
    setup = build_setup(parse_scenario(data))
    folder = tmp_path / "export"
    export_scenario(setup, folder)
    builtin = run_setup(setup).record
    text = (folder / "adcc_params.c").read_text()
    head, _, tail = text.partition("/* joint 2:")
    kp = tail.split(".kp = ", 1)[1].split(",", 1)[0]
    tail = tail.replace(f".kp = {kp},", f".kp = {float(kp) * 1.001!r},", 1)
    (folder / "adcc_params.c").write_text(head + "/* joint 2:" + tail)
    wrong = run_setup(build_setup(parse_scenario(_exported(data, folder)))).record
    err = np.abs(wrong.tau - builtin.tau)
    assert err[:, 1].max() > 1e-6 and err[:, 1].max() > 1e3 * REL * np.abs(builtin.tau).max()


def _float_bound(builtin) -> dict[str, float]:
    """The bound of docs/hardware.md on the metrics' change from double to float: the servo in
    float sees its joint offsets by δq = 8 u q_max (u = 2⁻²⁴; q, q_d rounded to float, the
    subtraction, ∫e1 and the estimates' rounding, ×2); the arm's tool moves by at most
    R δq (R: the sum of the link lengths from the base to the tool, here the tool's largest
    distance from the first joint's axis bounds it: 1 m for the UR5), the force by k_f R δq."""
    rec = builtin.record
    u = 2.0**-24
    q_max = float(max(np.abs(rec.q).max(), np.abs(rec.q_d).max()))
    reach = 1.0  # [m] the UR5's reach bounds R
    dq = 8.0 * u * q_max
    k_f = float(builtin.setup.scenario.surface.stiffness)
    return {"position_final_error": reach * dq, "force_final_error": k_f * reach * dq,
            "force_peak": k_f * reach * dq}  # fmt: skip


@pytest.mark.parametrize("case", ["known", "payload", "unknown"])
def test_the_float_servo_keeps_the_metrics_within_the_derived_bound(tmp_path, case):
    """docs/hardware.md §2: position within R δq, force and peak within k_f R δq."""
    base, edits, duration = CASES[case]
    builtin, exported, _ = _pair(tmp_path, base, edits, duration, precision="float")
    assert exported.record.status == "ok" and exported.setup.controller.real_bytes == 4
    assert not np.array_equal(exported.record.tau, builtin.record.tau)  # float, really
    for name, bound in _float_bound(builtin).items():
        diff = abs(exported.metrics[name] - builtin.metrics[name])
        assert diff <= bound, (name, diff, bound)


@pytest.fixture(scope="module")
def ur5_export(tmp_path_factory):
    """(setup of the built-in servo, its export folder, the exported controller, a run's
    record) on a short UR5 run."""
    folder = tmp_path_factory.mktemp("ur5") / "export"
    setup = build_setup(parse_scenario(short_scenario(UR5, None, 0.5)))
    export_scenario(setup, folder)
    record = run_setup(setup).record
    exported = build_setup(parse_scenario(_exported(short_scenario(UR5, None, 0.5), folder)))
    return setup, folder, exported.controller, record


def _law_step(jp, js, x, dt):
    """The built-in law's step on one joint (adaptive_law.joint_step): (τ, saturated)."""
    out, ds = np.zeros(law.JOINT_OUTPUT), np.zeros(law.JOINT_STATE)
    law.joint_step(jp, js, *x, dt, out, ds)
    return out[law.OUT.tau], out[law.OUT.saturated] > 0


def _law_output(jp, js, x):
    out = np.zeros(law.JOINT_OUTPUT)
    law.joint_output(jp, js, *x, out)
    return out[law.OUT.tau]


def test_recorded_inputs_with_jittered_sample_times_and_bad_inputs(ur5_export):
    """Joint 2's C step fed a run's recorded inputs at sample times jittered by ±30 % agrees
    with the built-in law's step at the same dt (torque and state, 1e-12); a NaN or a stale
    encoder is held (status HELD, τ the law's at the last good inputs, state unchanged); a
    bad sample time (0, < 0, NaN, > dt_max) leaves the state unchanged (BAD_DT); a torque
    beyond the drive's limit is clipped and holds the estimates and the integral
    (SATURATED)."""
    setup, _, ctrl, rec = ur5_export
    i, T = 1, 1.0 / setup.scenario.simulation.control_rate
    jp = setup.controller.params[1 + law.JOINT_PARAMS * i : 1 + law.JOINT_PARAMS * (i + 1)].copy()
    js = law.initial_joint_state(jp)
    state = ctrl.compute_initial_state()
    sw = state.size // ctrl.n
    mine = state[sw * i : sw * (i + 1)]  # joint i's C state (a view: the C step advances it)
    rng = np.random.default_rng(23)
    prev = None
    for k in range(rec.t.size):
        x = (rec.q[k, i], rec.qdot[k, i], rec.q_d[k, i], rec.qdot_d[k, i],
             rec.tau_applied[k - 1, i] if k else 0.0)  # fmt: skip
        dt = T * (1.0 + 0.3 * rng.uniform(-1.0, 1.0))
        out, status = ctrl.call("step", i, np.array([*x, dt, 0.0]), mine)
        want, sat = _law_step(jp, js, x, dt)
        assert abs(out[0] - want) <= REL * abs(want), k
        assert status == (SATURATED if sat else 0)
        assert np.all(np.abs(mine[: law.JOINT_STATE] - js) <= REL * np.abs(js)), k
        prev = x
    assert prev is not None
    before = mine.copy()
    # a NaN q; an infinite q̇ (q is good and used); a stale encoder (q, q̇ replaced)
    bad = [(np.array([np.nan, *prev[1:], T, 0.0]), HELD, prev),
           (np.array([prev[0] + 0.1, np.inf, *prev[2:], T, 0.0]), HELD, (prev[0] + 0.1, *prev[1:])),
           (np.array([prev[0] + 0.1, prev[1] + 1.0, *prev[2:], T, 1.0]), HELD, prev)]  # fmt: skip
    for dt in (0.0, -T, np.nan, 1.01 * DT_MAX_PERIODS * T):
        bad.append((np.array([*prev, dt, 0.0]), BAD_DT, prev))
    for inputs, flag, used in bad:
        out, status = ctrl.call("step", i, inputs, mine)
        assert status & flag and np.array_equal(mine, before), (inputs, status)
        assert out[0] == pytest.approx(_law_output(jp, js, used), rel=REL, abs=0.0)
    limit = jp[law.JOINT.torque_limit]
    far = np.array([prev[0], prev[1], prev[2] + 2.0, *prev[3:], T, 0.0])  # 2 rad off
    out, status = ctrl.call("step", i, far, mine)
    assert status & SATURATED and abs(out[0]) == limit
    assert np.array_equal(mine[:6], before[:6]) and mine[7] == before[7]  # β̂, d̂, ∫e1 held
    assert mine[6] < before[6]  # ε decays


def _struct_fields(header: str, name: str) -> list[str]:
    body = header.split("typedef struct {", 1)[1] if name == "" else \
        header.split("} " + name + ";")[0].rsplit("typedef struct {", 1)[1]  # fmt: skip
    fields = []
    for line in body.splitlines():
        code = line.split("/*")[0].strip()
        if code.startswith("adcc_real"):
            names = code[len("adcc_real") :].rstrip(";").split(",")
            fields += [f.strip().split("[")[0] for f in names]
    return fields


def test_the_export_is_the_design_the_loop_runs_and_plain_c(ur5_export):
    """The C struct has the law's parameter layout in order; params.json and the compiled
    table hold exactly the controller's parameter vector; the library has no writable global
    (no state outside the structs) and calls nothing from libm but exp and sqrt; make builds
    the static library and the demo in double and float."""
    setup, folder, ctrl, _ = ur5_export
    header = (folder / "adcc_servo.h").read_text()
    assert _struct_fields(header, "adcc_servo_params") == [k for k, _ in param_fields()]
    fields = dict(param_fields())
    data = json.loads((folder / "params.json").read_text())
    p = setup.controller.params
    for i, joint in enumerate(data["joints"]):
        jp = p[1 + law.JOINT_PARAMS * i : 1 + law.JOINT_PARAMS * (i + 1)]
        flat = [v for k in law.JOINT.sizes for v in np.atleast_1d(joint["params"][k])]
        assert np.array_equal(np.array([float(v) for v in flat]), jp)  # "inf" reads back
        k = PARAM_HEAD + ctrl._pw * i
        table = ctrl.params[k : k + law.JOINT_PARAMS]
        assert np.array_equal(table, jp)
    assert sum(fields.values()) * 8 == ctrl.param_bytes
    work = folder.parent / "build"
    shutil.copytree(folder, work)
    for real in ("", "-DADCC_FLOAT"):
        subprocess.run(["make", "-s", "clean", "all", f"REAL={real}"], cwd=work, check=True,
                       capture_output=True)  # fmt: skip
        demo = subprocess.run(["./demo"], cwd=work, check=True, capture_output=True, text=True)
        lines = demo.stdout.splitlines()
        assert len(lines) == setup.controller.n and all("NaN input: status 2" in ln
                                                         for ln in lines)  # fmt: skip
        nm = subprocess.run(["nm", "libadcc_servo.a"], cwd=work, check=True,
                            capture_output=True, text=True).stdout  # fmt: skip
        symbols = [ln.split()[-2:] for ln in nm.splitlines() if len(ln.split()) >= 2]
        assert not [name for kind, name in symbols if kind in "DdBbCG"], nm  # no writable data
        defined = {name for kind, name in symbols if kind != "U"}
        undefined = {name for kind, name in symbols if kind == "U"} - defined
        # libm: exp (the servo), sqrt (the drive's gain design) and fabs (inlined)
        assert undefined <= {"exp", "expf", "sqrt", "sqrtf", "fabs", "fabsf"}, undefined


def test_a_link_delay_applies_each_torque_d_periods_later(ur5_export):
    """``link_delay: 3``: the controller's torques on an input sequence are those without the
    delay three periods earlier, the first three the bumpless torque in flight at t0."""
    _, folder, ctrl, rec = ur5_export
    delayed = ExportedController(ctrl.library, ctrl.n, str(folder), link_delay=3)
    plain = ExportedController(ctrl.library, ctrl.n, str(folder))
    hold = plain.compute_initial_torque()
    got, want = [], []
    for k in range(40):
        obs = make_observation(rec.t[k], q=rec.q[k], qdot=rec.qdot[k])
        ref = make_reference(q_d=rec.q_d[k], qdot_d=rec.qdot_d[k])
        got.append(delayed.compute(obs, ref, 1e-3).tau)
        want.append(plain.compute(obs, ref, 1e-3).tau)
    got, want = np.array(got), np.array(want)
    assert np.array_equal(got[:3], np.tile(hold, (3, 1)))
    assert np.array_equal(got[3:], want[:-3]) and not np.array_equal(got, want)


def test_the_link_delay_the_design_tolerates_is_the_predicted_one(tmp_path):
    """docs/hardware.md §4: the servos' damping mode v_{k+1} = v_k − ν v_{k−d} is stable for
    ν < 2 sin(π/(4d + 2)). On the UR5 (ν = 0.49 at the start posture) that allows d = 2 and
    not d = 3: with 2 periods the torque is as smooth as without delay, with 3 it jumps
    between the drives' limits (ν: the coupling check's, over the run's planned postures)."""
    import math

    data = short_scenario(UR5, None, 3.0)
    setup = build_setup(parse_scenario(data))
    nu = setup.coupling.damping
    assert 2 * math.sin(math.pi / 14) < nu < 2 * math.sin(math.pi / 10)  # between d = 3 and 2
    folder = tmp_path / "export"
    export_scenario(setup, folder)
    steps = {}
    for d in (0, 2, 3):
        run = _exported(data, folder)
        run["controller"]["link_delay"] = d
        rec = run_setup(build_setup(parse_scenario(run))).record
        assert rec.status == "ok"
        steps[d] = np.abs(np.diff(rec.tau[rec.t.size // 2 :], axis=0)).max()
    assert steps[2] < 2.0 * steps[0] + 0.01 and steps[3] > 1000.0 * steps[0]


def test_adcc_compare_runs_the_export_beside_the_built_in_servos(tmp_path, capsys, ur5_export):
    """A scenario of the exported controller compares with other types (its ``from`` dropped
    for them, said in the row); the exported row's step cost is measured like the others'."""
    _, folder, _, _ = ur5_export
    data = _exported(short_scenario(UR5, None, 0.3), folder)
    path = tmp_path / "s.yaml"
    path.write_text(json.dumps(data))
    out = tmp_path / "cmp"
    code, io = _cli(["compare", str(path), "--controllers", "exported,adaptive_decentralized",
                     "--out", str(out), "--no-plots", "--quiet"], capsys)  # fmt: skip
    assert code == 0, io.err
    text = (out / "comparison.csv").read_text()
    rows = {line.split(",")[0]: line for line in text.splitlines()[1:]}
    assert set(rows) == {"exported", "adaptive_decentralized"}
    assert all(",ok," in row for row in rows.values()), text
    assert "controller.from" in rows["adaptive_decentralized"]


@pytest.mark.parametrize("encoders", [None, {"noise_std": 2e-5, "resolution": 1e-5,
                                              "velocity": "differenced",
                                              "velocity_cutoff_hz": 200.0}])  # fmt: skip
def test_the_drive_tunes_itself_to_the_design_the_simulator_made(tmp_path, encoders):
    """Each joint's exported ``adcc_tune``, fed its own joint's encoder samples of the two
    pulses on the locked plant (the others braked, as identify_joints applies them), emits
    ±A = ±5 % of the rated torque and returns the built-in identification's inertia (1e-12)
    and static torque (1e-9), also when its torques step the plant sample by sample;
    ``adcc_tune_design`` from that inertia and the torque the drive holds at q0 gives the
    parameters of the export (the simulator's design) to 1e-12."""
    from adcc.contact import ContactModel
    from adcc.engines.pinocchio_engine import PinocchioEngine
    from adcc.procedures.identification import _locked, identify_joints
    from adcc.surfaces import Plane

    edits = None if encoders is None else {"sensors.encoders": encoders}
    data = short_scenario(UR5, edits, 0.2)
    setup = build_setup(parse_scenario(data))
    folder = tmp_path / "export"
    export_scenario(setup, folder)
    ctrl = build_setup(parse_scenario(_exported(data, folder))).controller
    robot, q0 = setup.robot, setup.q0
    T = 1.0 / setup.scenario.simulation.control_rate
    built_in = identify_joints(robot, q0, T)
    holding = setup.engine.holding_torque(q0)
    free_space = ContactModel(Plane([0.0, 0.0, -1.0e3], [0.0, 0.0, 1.0]), 1.0)
    for i in range(robot.nq):
        amp = 0.05 * robot.rated_torque[i]
        plant = PinocchioEngine(_locked(robot, q0, i), free_space)
        steps = max(round(0.02 / T), 4)
        qs = plant.rollouts_from(q0[i : i + 1], [[amp], [-amp]], steps, T)[:, :, 0]
        out, status = ctrl.tune(i, qs[0], qs[1], q0[i])
        assert status == 0 and out[2] == amp and out[3] == -amp and out[4] == steps
        assert out[0] == pytest.approx(built_in.inertia[i], rel=REL, abs=0.0)
        assert out[1] == pytest.approx(built_in.static_torque[i], rel=1e-9, abs=1e-12)
        # the same routine closed through the plant: its torques step the locked joint
        looped, status = ctrl.tune_in_loop(i, plant, q0[i], T)
        assert status == 0 and looped[0] == pytest.approx(out[0], rel=REL, abs=0.0)
        params, status = ctrl.design(i, out[0], holding[i])
        k = PARAM_HEAD + ctrl._pw * i
        want = ctrl.params[k : k + ctrl._pw]
        assert status == 0
        bad = [name for (name, size), a, b in zip(
            [(nm, sz) for nm, sz in param_fields() for _ in range(sz)], params, want,
            strict=False) if not (a == b or abs(a - b) <= REL * abs(b))]  # fmt: skip
        assert not bad, (i, bad, params, want)


def _cli(args, capsys):
    code = main(args)
    return code, capsys.readouterr()


def test_adcc_export_writes_the_set_and_refuses_what_it_cannot_export(tmp_path, capsys):
    out = tmp_path / "servo"
    code, io = _cli(["export", f"scenarios/{UR5}.yaml", "--out", str(out),
                     "--set", "task.duration=0.2"], capsys)  # fmt: skip
    assert code == 0 and f"wrote {out}/" in io.out
    assert {p.name for p in out.iterdir()} >= {"adcc_servo.c", "adcc_params.c", "params.json",
                                                 "Makefile"}  # fmt: skip
    code, io = _cli(["export", f"scenarios/{UR5}.yaml", "--out", str(tmp_path / "pd"),
                     "--set", "controller.type=pd"], capsys)  # fmt: skip
    assert code == 2 and io.err.count("\n") == 1 and "controller.type: got 'pd'" in io.err
    assert not (tmp_path / "pd").exists()
    code, io = _cli(["export", f"scenarios/{UR5}.yaml", "--out", str(tmp_path / "x"),
                     "--target", "rust"], capsys)  # fmt: skip
    assert code == 2 and "--target: got 'rust'" in io.err


def test_the_exported_controller_names_the_field_of_what_is_wrong(tmp_path, capsys, ur5_export):
    """A missing folder, an export for another arm, no compiler, sources that do not
    compile: exit 2, one line naming controller.from or controller.compiler."""
    _, folder, _, _ = ur5_export
    planar = tmp_path / "planar"
    export_scenario(build_setup(parse_scenario(short_scenario("planar2-line-known-stiffness",
                                                              None, 0.2))), planar)  # fmt: skip
    broken = tmp_path / "broken"
    shutil.copytree(folder, broken)
    (broken / "adcc_servo.c").write_text((broken / "adcc_servo.c").read_text() + "\nnot C;\n")
    cases = [({"from": str(tmp_path / "none")}, "controller.from", "no such folder"),
             ({"from": str(planar)}, "controller.from", "an export for an arm of 6 joints"),
             ({"from": str(folder), "compiler": "no-such-cc"}, "controller.compiler",
              "a C compiler on PATH"),
             ({"from": str(broken)}, "controller.from", "sources that"),
             ({"from": str(folder), "mode": "continuous"}, "simulation.mode",
              "sampled for exported")]  # fmt: skip
    for ctrl, field, words in cases:
        data = short_scenario(UR5, None, 0.2)
        mode = ctrl.pop("mode", None)
        data["controller"] = {"type": "exported", **ctrl}
        if mode is not None:
            data["simulation"]["mode"] = mode
        path = tmp_path / "s.yaml"
        path.write_text(json.dumps(data))  # JSON is YAML
        code, io = _cli(["validate", str(path)], capsys)
        assert code == 2 and io.err.count("\n") == 1, io.err
        assert io.err.startswith(f"adcc: error: {field}: ") and words in io.err, io.err

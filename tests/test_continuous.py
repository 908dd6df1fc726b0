"""Continuous mode: the compiled Jacobian along whole runs, and the generator's hold.

* The compiled Jacobian (:mod:`adcc.sim.closed_loop`) is checked column by column against
  central differences whose step is searched (the pair of consecutive steps that agree best)
  at states along runs: a thin boundary layer (ε down to 10⁻⁸ after seconds of (3.14)), the
  disturbance terms of (2.2), and contact transitions of the online planner. At the thin-layer
  states a fixed step √eps·max(1, |y_j|) (the Jacobian before) is off by far more than the
  tolerance, so the check can fail.
* The shipped gap scenario runs in both modes (ideal sensors: continuous mode takes no others)
  and the generator holds its depth in the gap in both, to the same value.
"""

from __future__ import annotations

import copy
import itertools
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adcc.run import run_setup
from adcc.scenario import build_setup, load_yaml, merge_updates, parse_scenario
from adcc.sim.continuous import ClosedLoopODE

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"

#: A column of the compiled Jacobian agrees with the reference to this fraction of its size
#: (Radau's Newton iteration needs a few per cent; the fixed step was off by up to 100 %).
JACOBIAN_TOLERANCE = 1.0e-2
#: The generator's held depth in the gap agrees between the modes to this fraction.
HOLD_TOLERANCE = 0.02


def setup_of(name: str, **updates):
    data = load_yaml((SCENARIOS / f"{name}.yaml").read_text())
    return build_setup(parse_scenario(merge_updates(data, copy.deepcopy(updates))))


def gap_data(mode: str) -> dict:
    """The shipped gap scenario in a mode, with ideal sensors (continuous mode takes no others)."""
    data = load_yaml((SCENARIOS / "ur5-plane-gap.yaml").read_text())
    data.pop("sensors")
    if mode == "continuous":
        data["simulation"] = {"mode": "continuous", "control_rate": 200.0}
    return data


def continuous_gap_setup():
    return build_setup(parse_scenario(gap_data("continuous")))


def reference_column(ode, t, y, j):
    """(∂ẏ/∂y_j by central differences at the best-agreeing step, their disagreement)."""
    scale = max(abs(y[j]), 1.0)
    cols = []
    for k in range(3, 14):
        h = scale * 10.0**-k
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        cols.append((ode.rhs(t, yp) - ode.rhs(t, ym)) / (yp[j] - ym[j]))
    best, miss = None, np.inf
    for a, b in itertools.pairwise(cols):
        size = max(np.abs(a).max(), np.abs(b).max())
        d = np.abs(a - b).max() / size if size > 0 else 0.0
        if d < miss:
            best, miss = b, d
    return best, miss


def fixed_step_column(ode, t, y, j):
    """The column of a forward difference with the fixed step √eps·max(1, |y_j|)."""
    yp = y.copy()
    yp[j] += 1.4901161193847656e-08 * max(1.0, abs(y[j]))
    return (ode.rhs(t, yp) - ode.rhs(t, y)) / (yp[j] - y[j])


def check_jacobian(ode, t, y):
    """Worst relative error of the compiled Jacobian's columns, and of the fixed step's."""
    J = ode.jac(t, y)
    worst, worst_fixed = 0.0, 0.0
    for j in range(y.size):
        col, miss = reference_column(ode, t, y, j)
        size = np.abs(col).max()
        if miss > 1e-6 or size == 0.0:  # a kink at y itself: no derivative to compare with
            continue
        worst = max(worst, np.abs(J[:, j] - col).max() / size)
        worst_fixed = max(worst_fixed, np.abs(fixed_step_column(ode, t, y, j) - col).max() / size)
    return worst, worst_fixed


def states_along(ode, times, **kw):
    sol = solve_ivp(ode.rhs, (0.0, times[-1]), ode.y0, method="Radau", t_eval=times, rtol=1e-7,
                    atol=1e-9, max_step=0.01, jac=ode.jac, **kw)  # fmt: skip
    assert sol.success, sol.message
    return sol.t, sol.y.T


def test_compiled_jacobian_along_a_known_stiffness_run():
    """UR5, 0.8 kg payload, the three disturbance terms of (2.2), ε decaying for 6.5 s."""
    setup = setup_of("ur5-plane-known-stiffness-continuous", task={"duration": 6.5},
                     robot={"model": "ur5", "payload": 0.8})  # fmt: skip
    ode = ClosedLoopODE(setup.engine, setup.controller, setup.reference, setup.q0)
    eps = slice(6, ode.m - 2 * ode.n, 8)  # ε_i in the controller's state (8 per joint)
    ts, ys = states_along(ode, [0.05, 1.0, 3.0, 6.5])
    thin = 0
    for t, y in zip(ts, ys, strict=True):
        worst, worst_fixed = check_jacobian(ode, t, y)
        assert worst <= JACOBIAN_TOLERANCE, (t, worst)
        if y[2 * ode.n :][eps].min() < 1e-6:  # a thin boundary layer
            thin += 1
            assert worst_fixed > 10 * JACOBIAN_TOLERANCE, (t, worst_fixed)
    assert thin >= 1


def test_compiled_jacobian_across_contact_transitions():
    """The online planner (unknown stiffness) on the gap scenario, before, in and after the
    gap: the planner's state, its rate law and the latch's hold in the Jacobian."""
    setup = continuous_gap_setup()
    ode = ClosedLoopODE(setup.engine, setup.controller, setup.reference, setup.q0)
    ts, ys = states_along(ode, [0.5, 3.99])
    for t, y in zip(ts, ys, strict=True):
        worst, _ = check_jacobian(ode, t, y)
        assert worst <= JACOBIAN_TOLERANCE, (t, worst)


def test_gap_hold_is_the_same_in_both_modes():
    """The shipped gap scenario (its first 7 s at the shipped speed: the gap is crossed from
    about 4.3 s to 5.4 s) in sampled and in continuous mode: the latch holds in the gap in
    both, and δ_d is held at the same depth, ≤ f_s / k̂_f deeper than at the loss."""
    runs = {}
    for mode in ("sampled", "continuous"):
        data = gap_data(mode)
        data["task"]["duration"] = 7.0
        data["task"]["path"]["end"] = [0.07, 0.0]
        runs[mode] = run_setup(build_setup(parse_scenario(data)))
        assert runs[mode].record.status == "ok", runs[mode].record.reason
    held = {}
    for mode, res in runs.items():
        rec = res.record
        t, f_n = rec.t, rec.f_n
        depth = rec.signals["generator.depth_d"]
        gen = res.setup.reference.generator
        off = np.flatnonzero((t > 3.0) & (f_n <= gen.contact_force))
        assert off.size and t[off[0]] < 4.5 and t[off[-1]] > 5.0, mode  # contact lost ~1 s
        window = (t > t[off[0]] + 0.2) & (t < t[off[-1]] - 0.05)  # in the gap, hold engaged
        before = depth[off[0] - 1]  # δ_d at the last sample in contact
        d = depth[window]
        # the rule's bound f_s / k̂_f, twice (k̂_f moves on the edge's last samples); without the
        # hold δ_d would wind up to (1 + α/λ_f) f_nd / k̂_f ≈ 31 mm (20 mm: max_depth)
        bound = 2.0 * gen.search_force / rec.signals["generator.stiffness_estimate"][off[0]]
        assert before - 1e-6 <= d.min() and d.max() <= before + bound, (mode, before, d.max())
        assert np.ptp(d) < 1e-7, mode  # held: δ_d does not move in the gap
        held[mode] = float(d.mean())
        print(
            f"{mode}: contact lost {t[off[0]]:.3f}-{t[off[-1]]:.3f} s, δ_d before {before:.6e} m, "
            f"held {held[mode]:.6e} m"
        )
        if mode == "continuous":
            assert rec.info["guard_crossings"] >= 2  # the loss and the re-contact
    # the same hold in both modes, to HOLD_TOLERANCE of the held depth
    assert abs(held["sampled"] - held["continuous"]) <= HOLD_TOLERANCE * held["sampled"], held


def test_the_servos_resolution_is_the_width_of_its_boundary_layer():
    """continuous_resolution's width in q is where (3.13) changes branch: inside it u is the
    spring −ρ̂² z/ε (|u| < ρ̂), just beyond it |u| = ρ̂; over a horizon ε decays as (3.14)."""
    from adcc.controllers import adaptive_law as law

    setup = setup_of("ur5-plane-known-stiffness-continuous")
    ode = ClosedLoopODE(setup.engine, setup.controller, setup.reference, setup.q0)
    ts, ys = states_along(ode, [1.0])
    y = ys[-1]
    wq, wv = ode.resolution(ts[-1], y, 0.0)
    sig = setup.controller.split_signals(ode.sig.copy())
    gamma = float(setup.controller.gains.gamma)
    for i in range(ode.n):
        rho, eps = float(sig["rho"][i]), float(sig["epsilon"][i])
        inside = law.compute_compensation(wq[i] * (1 - 1e-6), rho, eps)
        beyond = law.compute_compensation(wq[i] * (1 + 1e-6), rho, eps)
        assert abs(inside) < rho and abs(inside) > rho * (1 - 1e-5), (i, inside, rho)
        assert beyond == pytest.approx(-rho, rel=1e-12), (i, beyond, rho)
        assert wv[i] == pytest.approx(wq[i] / gamma, rel=1e-12)
    later, _ = ode.resolution(ts[-1], y, 1.0)
    decay = np.asarray(setup.controller.gains.epsilon_decay, dtype=float)
    np.testing.assert_allclose(later, wq * np.exp(-decay), rtol=1e-9)


def test_joint_tolerances_tighten_only_q_and_qdot_and_only_where_the_layer_is_thin():
    from adcc.sim.continuous import RESOLUTION_FRACTION, RTOL_FLOOR, joint_tolerances

    n = 2
    y = np.array([1.5, -0.3, 0.02, 0.0, 5.0, 1e-12, 7.0])
    wide = (np.full(n, 1.0), np.full(n, 10.0))
    assert joint_tolerances(y, n, 1e-7, 1e-9, wide) == (1e-7, 1e-9)
    assert joint_tolerances(y, n, 1e-7, 1e-9, None) == (1e-7, 1e-9)
    wq, wv = np.array([1e-11, np.inf]), np.array([2e-10, np.inf])
    rtol, atol = joint_tolerances(y, n, 1e-7, 1e-9, (wq, wv))
    weight = atol + rtol * np.abs(y)  # what the solver holds each component's error below
    need = RESOLUTION_FRACTION * np.concatenate([wq, wv])
    assert weight[0] <= 2 * need[0] and weight[2] <= 2 * need[2]  # joint 0's q and q̇
    assert weight[0] >= need[0] * 0.99 or rtol[0] == RTOL_FLOOR
    np.testing.assert_array_equal(rtol[[1, 3]], 1e-7)  # joint 1 has no layer
    np.testing.assert_array_equal(atol[[1, 3]], 1e-9)
    np.testing.assert_array_equal(rtol[2 * n :], 1e-7)  # the controller's states keep theirs
    np.testing.assert_array_equal(atol[2 * n :], 1e-9)
    assert rtol.min() >= RTOL_FLOOR


def test_a_solve_past_its_wall_time_budget_stops_as_stalled(tmp_path, capsys):
    """simulation.max_wall_time: past it the continuous solve stops with status "stalled", the
    reason naming the field, its series up to the last finished chunk; adcc run writes the
    folder, prints one line "adcc: stalled: …" and exits 3 (the budget is checked every 64
    right-hand sides, so a tiny one stops the first chunk)."""
    from adcc.cli import main
    from adcc.sim.continuous import STALLED

    path = SCENARIOS / "ur5-plane-known-stiffness-continuous.yaml"
    data = merge_updates(load_yaml(path.read_text()), {"simulation": {"max_wall_time": 1e-6}})
    result = run_setup(build_setup(parse_scenario(data)))
    rec = result.record
    assert rec.status == result.status == "stalled"
    assert rec.reason.startswith(STALLED) and "right-hand sides" in rec.reason
    assert rec.t.size >= 1 and rec.stop_time == 0.0
    assert result.metrics_json()["status"] == "stalled"
    out = tmp_path / "out"
    rc = main(["run", str(path), "--set", "simulation.max_wall_time=1.0e-6", "--out", str(out),
               "--no-plots", "--quiet"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 3 and err.startswith("adcc: stalled: ") and err.count("\n") == 1, err
    assert (out / "metrics.json").is_file()

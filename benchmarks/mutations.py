"""Mutation check of the laws (issue 26, item 5; not part of CI): do the tests fail a wrong law?

Each mutation below (a sign flipped, a term dropped, a gain or an index swapped, a frame read
transposed, a metric stubbed) is applied alone to a temporary copy of the tree (src/, tests/,
scenarios/, pyproject.toml; the compiled Pinocchio shim comes with src/adcc/_kernel/), and the
test files that cover the mutated file (:data:`COVERING`) are run on it with ``pytest -x``. A
mutation is *killed* when they fail, *survives* when they pass. The unmutated copy must pass
them first. The script prints each result, the mutation score (killed / total) and every
survivor, and exits 1 if one survives.

Compiling is most of the cost: adcc caches its compiled laws in a folder named after the hash
of all its sources (adcc._jit), so every mutant would compile everything again. Here the
unmutated copy's cache is kept as a seed and copied into each mutant's folder, less the cached
functions of the mutated module and of every module that imports it (directly or through
others: a compiled caller carries the code of what it calls), which the mutant compiles afresh.

    python benchmarks/mutations.py                 # all mutations (about 1 h on 2 busy cores)
    python benchmarks/mutations.py --only metrics  # those whose file or text contains a word
    python benchmarks/mutations.py --list          # the mutations and their test files

Run it with ``nice -n 10``: every mutant compiles the laws it touches (seconds to a minute).
"""

from __future__ import annotations

import argparse
import ast
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutation:
    """``old`` replaced by ``new`` (each must occur once in ``path``), and what that breaks."""

    path: str
    old: str
    new: str
    what: str


C = "src/adcc/controllers/"
#: The mutations, one law slip each.
MUTATIONS = [
    # -- per-joint servos
    Mutation(C + "pd.py", "-p[1 + i] * (obs[1 + i] - ref[i])", "+p[1 + i] * (obs[1 + i] - ref[i])",
             "pd: the sign of K_P flipped"),
    Mutation(C + "pd.py", "p[1 + n + i] * (obs[1 + n + i] - ref[n + i])",
             "p[1 + i] * (obs[1 + n + i] - ref[n + i])", "pd: K_P used for K_D"),
    Mutation(C + "adaptive_law.py", "return e1 + gamma * e2 + integral_rate * integral",
             "return e1 + gamma * e2 - integral_rate * integral",
             "servo: the integral term of z with the wrong sign"),
    Mutation(C + "adaptive_law.py", "+ (beta_hat[2] * abs(v_d) + d_hat[2] * abs(v)))",
             "+ (beta_hat[2] * abs(v_d) + d_hat[2] * abs(v_d)))",
             "servo: ρ̂'s regressor φ uses |q̇_d| instead of |q̇|"),
    Mutation(C + "adaptive_law.py", "return max(epsilon, rho * rho / gain_limit)",
             "return max(epsilon, rho / gain_limit)", "servo: the boundary-layer floor ρ̂/k_max"),
    Mutation(C + "adaptive_law.py", "return -rho * rho * z / max(epsilon, rho * abs(z))",
             "return rho * rho * z / max(epsilon, rho * abs(z))",
             "servo: the paper's printed sign of (3.13)"),
    Mutation(C + "adaptive_law.py", "return max(abs(z) - rho / gain_limit - dead_zone, 0.0)",
             "return max(abs(z) - rho / gain_limit, 0.0)", "servo: the dead zone dropped"),
    Mutation(C + "adaptive_law.py", "tau = u - jp[JOINT.kp] * e1 - jp[JOINT.kd] * e2",
             "tau = u - jp[JOINT.kp] * e1 - jp[JOINT.kp] * e2", "servo: K_P used for K_D"),
    Mutation(C + "adaptive_law.py",
             "step = abs(out[OUT.tau] - tau_applied) > jp[JOINT.torque_step_limit]",
             "step = False", "servo: the rate limit's anti-windup ignored"),
    Mutation(C + "adaptive_law.py",
             "rd = jp[JOINT.gain_d + j] * az * phi[j] - sigma * (js[d] - jp[JOINT.d0 + j])",
             "rd = jp[JOINT.gain_d + j] * az * w[j] - sigma * (js[d] - jp[JOINT.d0 + j])",
             "servo: d̂ adapted on the reference's regressor w"),
    Mutation(C + "adaptive_law.py",
             "rb = jp[JOINT.gain_beta + j] * az * w[j] - sigma * (js[b] - jp[JOINT.beta0 + j])",
             "rb = jp[JOINT.gain_beta + j] * az * w[j] + sigma * (js[b] - jp[JOINT.beta0 + j])",
             "servo: the leakage σ with the wrong sign"),
    Mutation(C + "adaptive_law.py",
             "js[STATE.epsilon] = js[STATE.epsilon] * math.exp(-jp[JOINT.epsilon_decay] * dt)",
             "js[STATE.epsilon] = js[STATE.epsilon] * (1.0 - jp[JOINT.epsilon_decay] * dt)",
             "servo: ε advanced by Euler instead of exactly"),
    Mutation(C + "adaptive_law.py", "        for j in range(6):  # β̂ and d̂\n",
             "        for j in range(3):  # β̂ and d̂\n",
             "servo: only β̂ held while the drive saturates"),
    Mutation(C + "dob.py", "rate = -gain * z - gain * (gain * mbar * v + obs[obs_torque(n) + i])",
             "rate = -gain * z - gain * (gain * mbar * v - obs[obs_torque(n) + i])",
             "dob: the drive torque's sign in the observer"),
    Mutation(C + "dob.py", "tau[i] = min(max(out[OUT.tau] - d_hat, -limit), limit)\n        s[",
             "tau[i] = min(max(out[OUT.tau] + d_hat, -limit), limit)\n        s[",
             "dob: the estimate added instead of cancelled (sampled step)"),
    Mutation(C + "dob.py", "obs[m + i] + d_hat, dt, out, ds)", "obs[m + i], dt, out, ds)",
             "dob: the servo's anti-windup told the total torque, not its share"),
    # -- model-based laws
    Mutation(C + "pd_gravity.py", "code = gravity(model_handle(p), q, tau)",
             "code = 0\n    tau[:] = 0.0", "pd_gravity: no gravity compensation"),
    Mutation(C + "computed_torque.py", "code = rnea(h, q, v, a, tau)",
             "code = rnea(h, q, np.zeros(n), a, tau)",
             "computed torque: velocity terms dropped (rnea(h, q, 0, a))"),
    Mutation(C + "computed_torque.py",
             "J6[0, j] * obs[k + 2] + J6[1, j] * obs[k + 5] + J6[2, j] * obs[k + 8]",
             "J6[0, j] * obs[k + 6] + J6[1, j] * obs[k + 7] + J6[2, j] * obs[k + 8]",
             "computed torque: the normal read as a row of the frame"),
    Mutation(C + "computed_torque.py", "tau[j] -= f_nd *", "tau[j] += f_nd *",
             "computed torque: the contact force fed forward with the wrong sign"),
    Mutation(C + "computed_torque.py",
             "a[i] = p[P_LAW + i] * (ref[i] - q[i]) + p[P_LAW + n + i] * (ref[n + i] - v[i])",
             "a[i] = p[P_LAW + n + i] * (ref[i] - q[i]) + p[P_LAW + i] * (ref[n + i] - v[i])",
             "computed torque: K_P and K_D swapped"),
    Mutation(C + "task_space.py", "nr[a] = -obs[k + 3 * r + 2] if r < 3 else 0.0",
             "nr[a] = -obs[k + 6 + r] if r < 3 else 0.0",
             "task space: the normal read as a row of the frame"),
    Mutation(C + "task_space.py", "E = R_d @ R.T", "E = R.T @ R_d",
             "task space: the orientation error in the tool frame"),
    Mutation(C + "task_space.py", "rate += J6d[r, j] * v_d[j] - J6[r, j] * v[j]",
             "rate += J6[r, j] * v_d[j] - J6[r, j] * v[j]",
             "task space: ẋ_d with J(q) instead of J(q_d)"),
    Mutation(C + "task_space.py",
             "F[a] = Fk[a] + Fd[a] - select * nr[a] * (pk - pd) + f_cmd * nr[a]",
             "F[a] = Fk[a] + Fd[a] - select * nr[a] * pk + f_cmd * nr[a]",
             "hybrid: the damping along the normal selected out too"),
    Mutation(C + "task_space.py", "select = p[kj + 2 * n + 4] if f_m > gains[3] else 0.0",
             "select = p[kj + 2 * n + 4]",
             "hybrid: the position loop off the normal without contact"),
    Mutation(C + "task_space.py", "return f_nd + gains[0] * (f_nd - f_m) + gains[1] * integral",
             "return f_nd + gains[0] * (f_nd - f_m) - gains[1] * integral",
             "force loops: the integral with the wrong sign"),
    Mutation(C + "task_space.py",
             "    if f_m <= gains[3]:\n        return 0.0\n    rate = f_nd - f_m",
             "    rate = f_nd - f_m", "force loops: the integral not held without contact"),
    Mutation(C + "task_space.py",
             "add_null_space_pd(Jx, p[kj : kj + n], p[kj + n : kj + 2 * n], obs, ref, tau)",
             "pass", "task space: no null-space PD on a redundant arm"),
    Mutation(C + "task_space.py", "        tau[j] += v\n", "        tau[j] -= v\n",
             "task space: τ = −J_xᵀF"),
    Mutation(C + "admittance.py", "y = np.linalg.solve(Jx @ Jx.T, nr)", "y = nr.copy()",
             "admittance: J_xᵀ n_in instead of J_x⁺ n_in"),
    Mutation(C + "admittance.py", "v_ref = ref[n + j] + dq * rate", "v_ref = ref[n + j]",
             "admittance: the shift's rate not fed to q̇_ref"),
    Mutation(C + "admittance.py", "rate = p[k] * (ref[2 * n + 2] - f_m)",
             "rate = p[k] * (f_m - ref[2 * n + 2])", "admittance: the outer loop's sign"),
    Mutation(C + "admittance.py", "if f_m <= p[k + 2]:\n        return 0.0",
             "if f_m < 0.0:\n        return 0.0", "admittance: δ_a not held without contact"),
    # -- sensors
    Mutation("src/adcc/sensors/encoders.py", "x = resolution * math.floor(x / resolution + 0.5)",
             "x = resolution * math.floor(x / resolution)", "encoders: quantization truncates"),
    Mutation("src/adcc/sensors/encoders.py", "v = (q - q_prev) / dt", "v = (q_prev - q) / dt",
             "encoders: the differenced velocity's sign"),
    Mutation("src/adcc/sensors/filters.py",
             "return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)",
             "return 1.0 - math.exp(-cutoff_hz * dt)", "filters: the cut-off read in rad/s"),
    Mutation("src/adcc/sensors/force_sensor.py", "return s[SENSOR_STATE_BUFFER + w]  #",
             "return s[SENSOR_STATE_BUFFER + (w + d) % (d + 1)]  #",
             "force sensor: one sample of delay too few"),
    Mutation("src/adcc/sensors/force_sensor.py", "x = force + p[SENSOR_BIAS]",
             "x = force - p[SENSOR_BIAS]", "force sensor: the bias subtracted"),
    # -- the generator
    Mutation("src/adcc/planning/generator.py", "rate = -lam * depth + gain * (f_nd - f_m)",
             "rate = lam * depth + gain * (f_nd - f_m)", "generator (paper): the leak's sign"),
    Mutation("src/adcc/planning/generator.py",
             "rate = (gain / k) * (f_nd - f_m) - lam * (depth - f_nd / k)",
             "rate = (gain / k) * (f_nd - f_m) - lam * depth",
             "generator (estimated): the pull towards f_nd/k̂ dropped"),
    Mutation("src/adcc/planning/generator.py",
             "s[GEN_S_DD] += a * (depth_measured * depth_measured - s[GEN_S_DD])",
             "s[GEN_S_DD] += a * (depth_measured - s[GEN_S_DD])",
             "generator: ⟨δ²⟩ averages δ"),
    Mutation("src/adcc/planning/generator.py",
             "if s[GEN_DEPTH] >= latch[LATCH_DEPTH] + p[GEN_SEARCH_FORCE] / k:",
             "if s[GEN_DEPTH] >= latch[LATCH_DEPTH] + p[GEN_SEARCH_FORCE] * k:",
             "generator: the hold's search depth f_s·k̂ instead of f_s/k̂"),
    # -- the plant's disturbance (2.2)
    Mutation("src/adcc/sim/disturbance.py",
             "out[i] = dp[i] + dp[n + i] * q[i] + dp[2 * n + i] * v[i]",
             "out[i] = dp[i] + dp[n + i] * v[i] + dp[2 * n + i] * q[i]",
             "disturbance: the position and velocity terms swapped"),
    Mutation("src/adcc/sim/disturbance.py", "out[i] += a * math.sin(dp[4 * n + i] * t)",
             "out[i] += a * math.cos(dp[4 * n + i] * t)", "disturbance: a cosine for the sine"),
    # -- metrics and plausibility
    Mutation("src/adcc/metrics.py",
             '"contact_lost_unplanned_time": float(np.count_nonzero(unplanned) * dt),',
             '"contact_lost_unplanned_time": 0.0,', "metrics: unplanned loss stubbed to 0"),
    Mutation("src/adcc/metrics.py", "contact = (record.delta > 0.0) & (record.f_n > 0.0)",
             "contact = record.delta > 0.0", "metrics: a gap (δ > 0, no force) is contact"),
    Mutation("src/adcc/metrics.py", "lose = np.r_[-1, lose]", "lose = lose",
             "metrics: the loss the approach leaves not counted"),
    Mutation("src/adcc/metrics.py", "peak = max(peak, float(np.max(record.f_n[i : i + window])))",
             "peak = max(peak, float(record.f_n[i]))",
             "metrics: the re-contact peak is the first sample's force"),
    Mutation("src/adcc/metrics.py", '"force_final_bias": float(np.mean(ef[tail])),',
             '"force_final_bias": float(np.mean(np.abs(ef[tail]))),',
             "metrics: the final bias unsigned"),
    Mutation("src/adcc/metrics.py", "return off | at_limit.any(axis=1)", "return off",
             "metrics: a drive at its limit is not saturation"),
    Mutation("src/adcc/metrics.py", "return float(t[last + 1])", "return float(t[last])",
             "metrics: the settling time one sample early"),
    Mutation("src/adcc/metrics.py",
             "return float(np.sum(np.abs(np.diff(record.tau, axis=0))) / (t[-1] - t[0]))",
             "return float(np.abs(np.sum(np.diff(record.tau, axis=0))) / (t[-1] - t[0]))",
             "metrics: torque variation as |Σ Δτ| (chatter cancels)"),
    Mutation("src/adcc/plausibility.py", "if lost > CONTACT_SHARE * task:", "if lost > task:",
             "plausibility: the contact-lost reason never given"),
    Mutation("src/adcc/plausibility.py", "if wanted > 0.0 and error > wanted:",
             "if wanted > 0.0 and error > 2.0 * wanted:",
             "plausibility: the force-off reason at twice the wanted force"),
    Mutation("src/adcc/plausibility.py", "if variation > CHATTER_RATE * float(np.sum(rated)):",
             "if variation > CHATTER_RATE * float(np.max(rated)) * 1e3:",
             "plausibility: the chatter warning never given"),
    # -- the loop, the planner and the builder's checks (session 13)
    Mutation("src/adcc/sim/loop.py", "if abs(ex[n + i]) > v_max[i]:", "if abs(ex[i]) > v_max[i]:",
             "loop: the runaway check reads q instead of q̇"),
    Mutation("src/adcc/sim/loop.py", "    if not _finite(ref):\n        return 4",
             "    if not _finite(ref):\n        return 3",
             "loop: a non-finite Reference named as τ"),
    Mutation("src/adcc/planning/online.py", "A[a * m + a] += sigma2 - s2_min",
             "A[a * m + a] += sigma2", "planner: damping λ² = σ̄² instead of σ̄² − σ_min²"),
    Mutation("src/adcc/scenario/build.py", "if (present & wanted).any():", "if present.any():",
             "builder: the contact check ignores where a force is wanted"),
    Mutation("src/adcc/scenario/plant.py", "(coulomb >= rated).any()", "(coulomb > rated).any()",
             "builder: Coulomb friction at the rating let through"),
    # -- what a user sees of a run (issue 24): the replay, the report pages, the progress
    Mutation("src/adcc/replay.py",
             'poses[f, m] = np.column_stack([pose.rotation, pose.translation]).ravel(order="F")',
             'poses[f, m] = np.column_stack([pose.rotation, pose.translation]).ravel(order="C")',
             "replay: the link poses stored row-major (the page reads columns)"),
    Mutation("src/adcc/replay.py", "into = -contact.surface.compute_normal(record.position[i])",
             "into = contact.surface.compute_normal(record.position[i])",
             "replay: the force arrows point out of the surface (into the arm)"),
    Mutation("src/adcc/replay.py", '"contact": [int(x > CONTACT_FORCE) for x in record.f_n[idx]]',
             '"contact": [int(x > 0) for x in record.f_n[idx]]',
             "replay: a grazing 1e-13 N is contact"),
    Mutation("src/adcc/replay.py", "if present[[v00, v01, v10, v11]].all():",
             "if present[[v00, v01, v10, v11]].any():",
             "replay: the surface drawn over the gap's edge cells"),
    Mutation("src/adcc/pages.py", '        return f"{x:.4g}", repr(x)',
             '        return f"{x:.4g}", f"{x:.4g}"', "pages: a cell's exact value rounded"),
    Mutation("src/adcc/progress.py", "        pct -= pct % 10\n", "",
             "progress: a log line per percent, not per 10 %"),
    Mutation("src/adcc/sensors/suite.py", "if np.array_equal(measured, record.f_n):",
             "if True:", "sensors: a noisy measured force labelled equal to the true one"),
    # -- the MuJoCo engine and the friction at the tool (issue 22, session 15)
    Mutation("src/adcc/sim/integrators.py", "return -1.0 if j == 0 else 2.0",
             "return -1.0 if j == 0 else 1.5", "integrators: Kutta's a₂₁ = 1.5 (not 2)"),
    Mutation("src/adcc/sim/integrators.py", "    return 2.0 / 3.0 if j == 1 else 1.0 / 6.0",
             "    return 0.5 if j == 1 else 0.25", "integrators: RK3 with weights ¼ ½ ¼"),
    Mutation("src/adcc/engines/mujoco_engine.py",
             "        new.params[new._extra :] = new._blocks()", "        pass",
             "mujoco: a copy keeps the original's mjData addresses"),
    Mutation("src/adcc/engines/rigid_body.py", "        if self.contact.friction.mu > 0.0:",
             "        if False:", "engines: the tool friction's stiffness never set at reset"),
    Mutation("src/adcc/engines/mujoco_engine.py", "np.int32(p[b + BODY]),",
             "np.int32(p[b + BODY]) - 1,", "mujoco: the contact force applied to the parent body"),
    Mutation("src/adcc/engines/mujoco_engine.py", "        bias[i] = qfrc[i] - bias[i]",
             "        bias[i] = qfrc[i] + bias[i]", "mujoco: C q̇ + g added, not subtracted"),
    Mutation("src/adcc/engines/mujoco_engine.py", "    mj_com_vel(m, d)\n    pos =",
             "    pos =", "mujoco: the bodies' velocities stale (no mj_comVel)"),
    Mutation("src/adcc/engines/mujoco_engine.py", "return view(res, 3, 6)",
             "return view(res, 0, 3)", "mujoco: the site's angular velocity as its sliding"),
    Mutation("src/adcc/engines/pinocchio_engine.py",
             "            s += jac[a * n + i] * v[i]", "            s += jac[i * 3 + a] * v[i]",
             "pinocchio: the tool velocity from a transposed Jacobian"),
    Mutation("src/adcc/surfaces/friction.py", "    f[0] -= g * t0\n    f[1] -= g * t1",
             "    f[0] += g * t0\n    f[1] += g * t1", "friction: the drag pushes the tool along"),
    Mutation("src/adcc/surfaces/friction.py", "g = mu * fn * math.tanh(speed / v_s) / speed",
             "g = mu * fn / speed", "friction: no smoothing (plain Coulomb)"),
    Mutation("src/adcc/engines/plant_laws.py",
             "lam = max(p[lambda_at(n)], p[tool_friction_at(n) + 2] * fn)",
             "lam = p[lambda_at(n)]", "friction: the step never split for the tool's friction"),
    Mutation("src/adcc/engines/plant_laws.py", "    add_tool_friction(p, f, vel)\n", "",
             "friction: the observation's force without the drag"),
    # -- MuJoCo's own contact (surface.contact: native, issue 22, session 16)
    Mutation("src/adcc/engines/mujoco_contact.py", "model.pair_solref[0] = [-k_f * w, -b_n * w]",
             "model.pair_solref[0] = [-k_f, -b_n * w]", "native: solref without Ã (k_f/Ã)"),
    Mutation("src/adcc/engines/mujoco_contact.py", "pos=surface.point - rho * surface.normal",
             "pos=surface.point", "native: the plane geom not moved by ρ (depth off by ρ)"),
    Mutation("src/adcc/engines/mujoco_contact.py", "size=[surface.radius - rho, 0.0, 0.0]",
             "size=[surface.radius, 0.0, 0.0]", "native: the sphere geom not shrunk by ρ"),
    Mutation("src/adcc/engines/mujoco_contact.py", "b_t = mu * native.reference_force / v_s",
             "b_t = mu / v_s", "native: the friction damping without its force scale"),
    Mutation("src/adcc/engines/mujoco_engine.py",
             "view(array_at(float_bits(p[b + CFRC]), 6), 3, 6)",
             "view(array_at(float_bits(p[b + CFRC]), 6), 0, 3)",
             "native: the tool body's torque recorded as its force"),
    Mutation("src/adcc/engines/mujoco_engine.py",
             "view(x, n, 2 * n), view(x, 2 * n, 3 * n), t, w, n)",
             "view(x, n, 2 * n), view(x, n, 2 * n), t, w, n)",
             "native: the observation under q̇ as the applied torque"),
    Mutation("src/adcc/engines/mujoco_engine.py", "w[0] = p[extra_at(p) + 1] if touching else 0.0",
             "w[0] = 0.0", "native: the step never split for the friction's damping"),
    Mutation("src/adcc/engines/mujoco_engine.py",
             "        mj_com_pos(m, d)  # (mj_applyFT's Jacobian reads the motion axes)\n", "",
             "mujoco integrators: the law's force applied with stale motion axes"),
    Mutation("src/adcc/engines/mujoco_engine.py", "    timestep[0] = h\n",
             "    timestep[0] = 2.0 * h\n", "mujoco integrators: mj_step over twice the step"),
    Mutation("src/adcc/engines/pinocchio_engine.py", "            b = next_change(p, a, end)\n",
             "            b = end\n", "pinocchio: a step not cut at a payload change"),
    Mutation("src/adcc/engines/mujoco_engine.py", "            b = next_change(p, a, end)\n",
             "            b = end\n", "mujoco: a step not cut at a payload change"),
    Mutation("src/adcc/engines/plant_laws.py", "normal += force[i] * frame[3 * i + 2]",
             "normal += force[i] * frame[3 * i + 1]", "native: f_n along a tangent"),
]  # fmt: skip

#: The test files that cover each mutated file (fastest first: ``pytest -x`` stops at the first
#: failure), by path prefix.
COVERING = {
    C: ["tests/test_law_references.py", "tests/test_controller.py",
        "tests/test_surface_contact.py"],
    "src/adcc/sensors/": ["tests/test_sensors.py", "tests/test_sensor_models.py"],
    "src/adcc/planning/generator.py": ["tests/test_generator.py", "tests/test_online_planner.py"],
    "src/adcc/metrics.py": ["tests/test_metrics.py", "tests/test_contact_transitions.py",
                            "tests/test_plausibility.py"],
    "src/adcc/plausibility.py": ["tests/test_plausibility.py"],
    "src/adcc/sim/disturbance.py": ["tests/test_actuators.py", "tests/test_loop.py"],
    "src/adcc/sim/integrators.py": ["tests/test_integrators.py"],
    "src/adcc/sim/loop.py": ["tests/test_loop.py"],
    "src/adcc/planning/online.py": ["tests/test_online_planner.py"],
    "src/adcc/scenario/": ["tests/test_bad_inputs.py"],
    "src/adcc/replay.py": ["tests/test_replay.py"],
    "src/adcc/pages.py": ["tests/test_pages_browser.py"],
    "src/adcc/progress.py": ["tests/test_progress.py", "tests/test_cli.py"],
    "src/adcc/sensors/suite.py": ["tests/test_sensors.py", "tests/test_figures.py"],
    "src/adcc/engines/": ["tests/test_tool_friction.py", "tests/test_mujoco_engine.py",
                          "tests/test_mujoco_native.py"],
    "src/adcc/engines/mujoco_contact.py": ["tests/test_mujoco_native.py"],
    "src/adcc/surfaces/friction.py": ["tests/test_tool_friction.py"],
}  # fmt: skip


def covering(path: str) -> list[str]:
    """The test files of :data:`COVERING` for a mutated file (the longest matching prefix)."""
    prefix = max((p for p in COVERING if path.startswith(p)), key=len, default=None)
    if prefix is None:
        raise SystemExit(f"mutations: no test files cover {path} (COVERING)")
    return COVERING[prefix]


def module_name(path: Path, src: Path) -> str:
    """adcc.x.y of src/adcc/x/y.py (a package's __init__: adcc.x)."""
    parts = list(path.relative_to(src).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def importers(src: Path) -> dict[str, set[str]]:
    """For each adcc module, the adcc modules that import it (``from m import x`` counts as
    importing m, and m.x where that is a module)."""
    files = {module_name(p, src): p for p in (src / "adcc").rglob("*.py")}
    out: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        for node in ast.walk(ast.parse(path.read_text())):
            names: list[str] = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                if name in out and name != mod:
                    out[name].add(mod)
    return out


def affected(module: str, graph: dict[str, set[str]]) -> set[str]:
    """The module and everything that imports it, directly or through others."""
    seen, todo = {module}, [module]
    while todo:
        for m in graph.get(todo.pop(), ()):
            if m not in seen:
                seen.add(m)
                todo.append(m)
    return seen


def drop_cached(folder: Path, modules: set[str], src: Path) -> int:
    """Remove numba's cached functions of ``modules`` from a cache folder; returns how many
    files. numba names them ``<file stem>.<function>-<line>.py311.nb[ic]`` inside a folder
    ``<source folder name>_<hash of its path>``."""
    count = 0
    for mod in modules:
        path = src.joinpath(*mod.split("."))
        stem, parent = ("__init__", path.name) if path.is_dir() else (path.name, path.parent.name)
        for sub in folder.glob(f"{parent}_*"):
            for f in sub.glob(f"{stem}.*"):
                f.unlink()
                count += 1
    return count


def run_tests(copy: Path, env: dict, tests: list[str], timeout: float) -> tuple[str, float]:
    """("pass" | "fail" | "timeout", seconds) of ``pytest -x`` on the copy."""
    start = time.perf_counter()
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    try:
        proc = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True,
                              timeout=timeout)  # fmt: skip
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start
    return ("pass" if proc.returncode == 0 else "fail"), time.perf_counter() - start


def cache_folder(copy: Path, env: dict) -> Path:
    """The folder adcc compiles into for the copy's sources as they are now (adcc._jit)."""
    out = subprocess.run([sys.executable, "-c", "import numba, adcc._jit; "
                          "print(numba.config.CACHE_DIR)"], cwd=copy, env=env,
                         capture_output=True, text=True, check=True)  # fmt: skip
    return Path(out.stdout.strip())


def make_copy(where: Path) -> Path:
    """src/, tests/, scenarios/ and pyproject.toml of the tree in ``where`` (times kept)."""
    copy = where / "tree"
    for name in ("src", "tests", "scenarios"):
        shutil.copytree(ROOT / name, copy / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))  # fmt: skip
    shutil.copy2(ROOT / "pyproject.toml", copy / "pyproject.toml")
    if not list((copy / "src" / "adcc" / "_kernel").glob("*.so")):
        raise SystemExit("mutations: no compiled shim in src/adcc/_kernel/ (copy it there first)")
    return copy


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", help="only mutations whose file or description contains this")
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument("--timeout", type=float, default=1200.0, help="per mutant [s]")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTATIONS
              if not args.only or args.only in m.path or args.only in m.what]  # fmt: skip
    if args.list:
        for m in chosen:
            print(f"{m.path}: {m.what}  [{' '.join(covering(m.path))}]")
        print(f"{len(chosen)} mutations")
        return 0
    for m in chosen:  # every mutation must apply to the tree as it is
        count = (ROOT / m.path).read_text().count(m.old)
        if count != 1:
            raise SystemExit(f"mutations: {m.path}: {m.what!r} matches {count} times, not once")
    with tempfile.TemporaryDirectory(prefix="adcc-mutations-") as tmp:
        where = Path(tmp)
        copy = make_copy(where)
        src = copy / "src"
        env = {**os.environ, "PYTHONPATH": str(src), "ADCC_CACHE_DIR": str(where / "cache"),
               "NUMBA_CACHE_DIR": str(where / "cache")}  # fmt: skip
        suites = sorted({tuple(covering(m.path)) for m in chosen})
        print(f"{len(chosen)} mutations; the unmutated copy first ({len(suites)} test sets)")
        for tests in suites:
            status, took = run_tests(copy, env, list(tests), args.timeout)
            print(f"  unmutated {' '.join(tests)}: {status} ({took:.0f} s)", flush=True)
            if status != "pass":
                raise SystemExit("mutations: the unmutated copy fails its tests")
        seed = where / "seed"
        shutil.copytree(cache_folder(copy, env), seed)
        graph = importers(src)
        results = []
        for k, m in enumerate(chosen, 1):
            target = copy / m.path
            text, stat = target.read_text(), target.stat()
            target.write_text(text.replace(m.old, m.new))
            try:
                folder = cache_folder(copy, env)
                shutil.copytree(seed, folder, dirs_exist_ok=True)
                mod = module_name(target, src)
                drop_cached(folder, affected(mod, graph), src)
                status, took = run_tests(copy, env, covering(m.path), args.timeout)
                shutil.rmtree(folder, ignore_errors=True)
            finally:
                target.write_text(text)
                os.utime(target, ns=(stat.st_atime_ns, stat.st_mtime_ns))
            verdict = "survived" if status == "pass" else f"killed ({status})"
            results.append((m, verdict))
            print(f"[{k}/{len(chosen)}] {verdict:16s} {took:5.0f} s  {m.path}: {m.what}",
                  flush=True)  # fmt: skip
    survivors = [m for m, v in results if v == "survived"]
    killed = len(results) - len(survivors)
    print(f"\nmutation score: {killed}/{len(results)} killed")
    for m in survivors:
        print(f"  survivor: {m.path}: {m.what}")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())

"""The cost of centralization (#8 item 4): compute time of one control step against n joints.

Every controller of the registry (:data:`adcc.controllers.CONTROLLERS`) is built with its
default design on planar serial revolute chains of n = 2, 4, 8, 16, 32, 64 joints (Pinocchio,
:func:`adcc.robots.planar.build_planar_model`: 1 m of uniform rods, 8 kg, bent into the same
circular arc for every n) and its compiled step law is timed with
:func:`adcc.compare.measure_step_cost` (compiled loop, median over batches, call overhead
subtracted), the least of several rounds kept. The observation puts every law at work:
q_i = q_d,i ± 0.01 rad and q̇_i = ±0.02 rad/s (alternating signs), 5 N measured along the
outward normal +z against 10 N wanted (force loops active, not at their anti-windup limits),
and the drives' measured torque equal to the law's own output (no rate limit engaged).

Also timed, as the yardsticks of the expected operation counts, the model pieces alone
(building blocks, not controllers): gravity ĝ(q), the tool Jacobian, one RNEA, the inertia
matrix M(q) (CRBA), and the per-step operational-space inertia Λ(q) = (J_x M⁻¹ J_xᵀ)⁻¹ (CRBA,
Cholesky, m triangular solves) that a task-space law with configuration-dependent gains would
need every step (adcc's task-space laws use Λ₀, computed once at design time).

Prints a Markdown table (µs per step) and the growth exponent of each row (least-squares slope
of log t against log n over n = 8..64), writes the figure (log-log, with faint n¹, n², n³
slopes) and the measured block of the docs page between its markers.

Usage: python benchmarks/bench_centralization.py [--rounds 7] [--no-write]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import time
from pathlib import Path

import numpy as np
from _doc_blocks import measured_on

from adcc._jit import jit, kernel
from adcc.compare import measure_step_cost
from adcc.controllers import CONTROLLERS, ControllerDesign, ModelBasedController, default_gains
from adcc.controllers.model_based import model_handle
from adcc.dynamics import crba, gravity, rnea, tool_kinematics
from adcc.robots import Robot
from adcc.robots.planar import build_planar_model
from adcc.signatures import CONTROL_OUTPUT, CONTROL_STEP, CONTROLLER_PERIOD
from adcc.types import make_observation, make_reference, pack_observation, pack_reference

ROOT = Path(__file__).resolve().parent.parent
FIGURE = ROOT / "docs" / "figures" / "centralization.png"
DOC = ROOT / "docs" / "centralization.md"
BEGIN, END = "<!-- BEGIN MEASURED (benchmarks/bench_centralization.py) -->", "<!-- END MEASURED -->"

NS = (2, 4, 8, 16, 32, 64)
#: The fit of the growth exponent uses these n (the smaller ones are dominated by fixed costs).
FIT_NS = (8, 16, 32, 64)
CONTROL_PERIOD = 1.0e-3  # [s], the shipped scenarios' 1 kHz
TOTAL_LENGTH = 1.0  # [m]
TOTAL_MASS = 8.0  # [kg]
TOTAL_BEND = 1.8  # [rad]: q_i = TOTAL_BEND / n, the same arc for every n
GRAVITY = 9.81  # [m/s²]
FORCE_RATED = 20.0  # [N] contact force the joints are rated to resist at the tool
TORQUE_MARGIN = 2.0  # rated torque = margin × (worst static gravity load + FORCE_RATED × reach)
Q_OFFSET = 0.01  # [rad] |q_i − q_d,i|, alternating in sign (the tool error stays small)
QDOT = 0.02  # [rad/s] |q̇_i|, alternating in sign like the position offset
FORCE_MEASURED = 5.0  # [N] along the outward normal +z
FORCE_WANTED = 10.0  # [N]
STIFFNESS = 1.0e4  # [N/m], known
#: Extra passes (at most) over the cells whose two least timings differ by more than SETTLED.
EXTRA_ROUNDS = 8
SETTLED = 0.05


# ---------------------------------------------------------------------------------------------
# The chains


def chain(n: int) -> Robot:
    """An n-joint planar chain of uniform rods: 1 m, 8 kg, rest posture a circular arc.

    Rated torques: twice the worst-case static load of each joint (arm stretched horizontally:
    gravity plus :data:`FORCE_RATED` at the tool), so that no law saturates at the timed instant.
    """
    lengths = [TOTAL_LENGTH / n] * n
    masses = [TOTAL_MASS / n] * n
    load = np.empty(n)
    for k in range(n):
        arm = np.cumsum([0.0, *lengths[k:]])[:-1] + 0.5 * np.asarray(lengths[k:])
        load[k] = GRAVITY * float(np.dot(masses[k:], arm)) + FORCE_RATED * sum(lengths[k:])
    rated = [float(TORQUE_MARGIN * t) for t in load]
    model = build_planar_model(lengths, masses, f"chain{n}", rated)
    return Robot(model, "tool", name=f"chain{n}", planar=True,
                 orientation_dim=0 if n == 2 else 1, q_rest=np.full(n, TOTAL_BEND / n))  # fmt: skip


def design_for(robot: Robot) -> ControllerDesign:
    """The default design: rough inertias = diag M(q_rest), rated torques, 1 kHz, exact model."""
    q0 = robot.q_rest.copy()
    rough = np.diag(robot.mass_matrix(q0)).copy()
    gains = default_gains(rough, robot.rated_torque, CONTROL_PERIOD)
    extra = {}
    if "holding_torque" in getattr(ControllerDesign, "__dataclass_fields__", {}):
        extra["holding_torque"] = robot.gravity(q0)  # what the drives hold at rest
    return ControllerDesign(gains=gains, rough_inertia=rough, rated_torque=robot.rated_torque,
                            control_period=CONTROL_PERIOD, stiffness=STIFFNESS,
                            stiffness_known=True, q0=q0, model=robot, model_name="exact",
                            **extra)  # fmt: skip


def inputs(robot: Robot, torque=None) -> tuple[np.ndarray, np.ndarray]:
    """Flat Observation and Reference of the timed instant (module docstring)."""
    n = robot.nq
    q_d = robot.q_rest
    sign = (-1.0) ** np.arange(n)
    q = q_d + Q_OFFSET * sign
    obs = make_observation(0.5, q, QDOT * sign, force=[0.0, 0.0, FORCE_MEASURED],
                           frame=np.eye(3), x_c=np.zeros(2), depth=5e-4,
                           position=robot.tool_pose(q)[0], torque=torque)  # fmt: skip
    ref = make_reference(q_d, np.zeros(n), f_nd=FORCE_WANTED, depth_d=1e-3)
    return pack_observation(obs), pack_reference(ref)


def build(cls, design: ControllerDesign):
    """The controller of its default design; a per-joint one is not handed the model."""
    if not cls.has("needs_model"):
        design = dataclasses.replace(design, model=None, model_name=None)
    return cls.from_design(design)


def first_step(ctrl, obs, ref) -> tuple[np.ndarray, int]:
    """τ and the return code of one step from the initial state."""
    s = ctrl.compute_initial_state().astype(np.float64)
    tau = np.zeros(ctrl.n)
    sig = np.zeros(ctrl.signal_size)
    code = int(CONTROLLER_PERIOD(*ctrl.laws(), ctrl.params, s, obs, ref, CONTROL_PERIOD, tau, sig))
    return tau, code


# ---------------------------------------------------------------------------------------------
# Building blocks: the model pieces alone, as step laws so that they are timed the same way


@kernel(CONTROL_STEP)
def _gravity_step(p, s, obs, ref, dt, tau, sig):
    n = int(p[0])
    return gravity(model_handle(p), np.ascontiguousarray(obs[1 : 1 + n]), tau)


@kernel(CONTROL_STEP)
def _jacobian_step(p, s, obs, ref, dt, tau, sig):
    n = int(p[0])
    pos = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    code = tool_kinematics(model_handle(p), np.ascontiguousarray(obs[1 : 1 + n]), pos, R, J6)
    tau[0] = J6[0, n - 1]
    return code


@kernel(CONTROL_STEP)
def _rnea_step(p, s, obs, ref, dt, tau, sig):
    n = int(p[0])
    q = np.ascontiguousarray(obs[1 : 1 + n])
    v = np.ascontiguousarray(obs[1 + n : 1 + 2 * n])
    a = np.ascontiguousarray(ref[0:n])
    return rnea(model_handle(p), q, v, a, tau)


@kernel(CONTROL_STEP)
def _crba_step(p, s, obs, ref, dt, tau, sig):
    n = int(p[0])
    M = np.empty((n, n))
    code = crba(model_handle(p), np.ascontiguousarray(obs[1 : 1 + n]), M)
    tau[0] = M[n - 1, n - 1]
    return code


@jit
def _cholesky(M):
    """M ← its Cholesky factor L (lower triangle, M = L Lᵀ) in place: n³/6 multiply-adds.

    Written out rather than ``np.linalg.cholesky`` (LAPACK through numba, which copies M and
    adds its call overhead) so that the operation count is the textbook one.
    """
    n = M.shape[0]
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= M[j, k] * M[j, k]
        d = math.sqrt(d)
        M[j, j] = d
        for i in range(j + 1, n):
            v = M[i, j]
            for k in range(j):
                v -= M[i, k] * M[j, k]
            M[i, j] = v / d


@kernel(CONTROL_STEP)
def _lambda_step(p, s, obs, ref, dt, tau, sig):
    """Λ(q) = (J_x M⁻¹ J_xᵀ)⁻¹: CRBA, Cholesky M = L Lᵀ, Y = L⁻¹ J_xᵀ, Λ = (YᵀY)⁻¹."""
    n = int(p[0])
    m = int(p[2])
    h = model_handle(p)
    q = np.ascontiguousarray(obs[1 : 1 + n])
    M = np.empty((n, n))
    code = crba(h, q, M)
    pos = np.empty(3)
    R = np.empty((3, 3))
    J6 = np.empty((6, n))
    code |= tool_kinematics(h, q, pos, R, J6)
    _cholesky(M)
    Y = np.empty((n, m))  # forward substitution L Y = J_xᵀ, O(m n²)
    for a in range(m):
        r = int(p[3 + a])
        for i in range(n):
            v = J6[r, i]
            for k in range(i):
                v -= M[i, k] * Y[k, a]
            Y[i, a] = v / M[i, i]
    lam = np.linalg.inv(Y.T @ Y)
    tau[0] = lam[0, 0]
    return code


@kernel(CONTROL_OUTPUT)
def _no_output(p, s, obs, ref, tau, sig):
    return 0


def _probe(label: str, step, note: str):
    """A ModelBasedController subclass whose step is one building block."""

    class Probe(ModelBasedController):
        name = label
        namespace = label
        step_kernel = step
        output_kernel = _no_output

        def compute_params(self):
            return self.compute_head()

    Probe.note = note
    return Probe


BLOCKS = {
    "gravity ĝ(q)": _probe("gravity", _gravity_step, "O(n)"),
    "Jacobian J(q)": _probe("jacobian", _jacobian_step, "O(n)"),
    "RNEA": _probe("rnea", _rnea_step, "O(n)"),
    "CRBA M(q)": _probe("crba", _crba_step, "O(n²)"),
    "Λ(q) per step": _probe("lambda", _lambda_step, "O(n²) + O(n³/6) + O(mn²)"),
}


# ---------------------------------------------------------------------------------------------
# Measuring


def measure_all(rounds: int) -> tuple[dict, dict, dict]:
    """(times [µs] or failure text by row and n, notes, peak |τ|/τ_r by controller and n)."""
    rows = {name: ("controller", cls) for name, cls in CONTROLLERS.items()}
    rows.update({name: ("block", cls) for name, cls in BLOCKS.items()})
    built: dict = {}
    result: dict = {name: {} for name in rows}
    load: dict = {name: {} for name in CONTROLLERS}
    for n in NS:
        robot = chain(n)
        design = design_for(robot)
        obs0, ref = inputs(robot)
        for name, (kind, cls) in rows.items():
            try:
                ctrl = build(cls, design) if kind == "controller" else cls(robot)
                tau, code = first_step(ctrl, obs0, ref)
                if code != 0:
                    raise RuntimeError(f"step returned code {code}")
                if not np.all(np.isfinite(tau)):
                    raise RuntimeError("non-finite torque")
                obs, _ = inputs(robot, torque=tau if kind == "controller" else None)
                if kind == "controller":
                    load[name][n] = float(np.max(np.abs(tau) / robot.rated_torque))
                built[name, n] = (ctrl, obs, ref)
            except Exception as err:
                result[name][n] = f"failed: {type(err).__name__}: {err}".splitlines()[0]
    samples: dict = {key: [] for key in built}
    failed: set = set()

    def one_pass(keys) -> None:
        for key in keys:
            ctrl, obs, ref = built[key]
            try:
                samples[key].append(measure_step_cost(ctrl, obs, ref, CONTROL_PERIOD))
            except Exception as err:
                result[key[0]][key[1]] = f"failed: {type(err).__name__}: {err}".splitlines()[0]
                failed.add(key)

    for _ in range(max(int(rounds), 1)):  # rounds interleave rows and n: least-loaded wins
        one_pass([k for k in built if k not in failed])
    for _ in range(EXTRA_ROUNDS):  # cells whose two best rounds disagree: the load varied
        unsettled = [k for k in built if k not in failed and _spread(samples[k]) > SETTLED]
        if not unsettled:
            break
        one_pass(unsettled)
    for key, values in samples.items():
        if key not in failed and values:
            result[key[0]][key[1]] = min(values)
    notes = {name: getattr(cls, "note", "") for name, (_, cls) in rows.items()}
    return result, notes, load


def _spread(values) -> float:
    """Relative gap between the two least values (inf with fewer than two)."""
    if len(values) < 2:
        return math.inf
    a, b = sorted(values)[:2]
    return (b - a) / a


def exponent(times: dict, ns=FIT_NS) -> float:
    """Least-squares slope of log t against log n over ``ns`` (nan if any failed)."""
    t = [times.get(n) for n in ns]
    if any(not isinstance(v, float) or not v > 0 for v in t):
        return math.nan
    return float(np.polyfit(np.log(ns), np.log(t), 1)[0])


def per_joint(times: dict) -> tuple[float, float]:
    """(fixed [µs], per joint [ns]) of the least-squares line t = a + b n over :data:`FIT_NS`."""
    t = [times.get(n) for n in FIT_NS]
    if any(not isinstance(v, float) for v in t):
        return math.nan, math.nan
    b, a = np.polyfit(FIT_NS, t, 1)
    return float(a), float(b) * 1e3


def _cell(v) -> str:
    if isinstance(v, str):
        return v
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.3f}" if abs(v) < 1 else f"{v:.2f}" if abs(v) < 10 else f"{v:.1f}"


def table(result: dict, names, title: str, expected: dict) -> str:
    """Markdown table: rows × n [µs], growth exponents, per-joint cost, the expected order."""
    head = (f"| {title} | " + " | ".join(f"n = {n}" for n in NS)
            + " | exponent 8..64 | slope 32→64 | per joint [ns] | expected |")  # fmt: skip
    lines = [head, "|" + "---|" * (len(NS) + 5)]
    for name in names:
        r = result[name]
        _, b = per_joint(r)
        lines.append(f"| {name} | " + " | ".join(_cell(r.get(n)) for n in NS)
                     + f" | {_cell(exponent(r))} | {_cell(exponent(r, (32, 64)))} | {_cell(b)}"
                     + f" | {expected.get(name, '?')} |")  # fmt: skip
    return "\n".join(lines)


#: The operation count each controller's step should have (m ≤ 6 task rows, fixed), from its
#: code; a controller added to the registry later shows "?".
EXPECTED = {
    "adaptive_decentralized": "O(n): n joint servos",
    "pid": "O(n): n joint servos",
    "pd": "O(n): n joint servos",
    "pd_gravity": "O(n): ĝ (RNEA)",
    "computed_torque": "O(n): RNEA + J",
    "impedance": "O(n): 2 J + ĝ + O(m²n + m³)",
    "hybrid": "O(n): 2 J + ĝ + O(m²n + m³)",
    "parallel": "O(n): 2 J + ĝ + O(m²n + m³)",
    "admittance": "O(n): J + ĝ + O(m²n + m³)",
    "dob_decentralized": "O(n): n joint servos + observers",
}


def figure(result: dict, path: Path) -> None:
    """Log-log time against n: controllers (left: per-joint solid, model-based dashed) and
    building blocks (right), with faint n¹, n², n³ slopes through the middle of the n = 8 data.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 6.4), sharey=True)
    ns = np.asarray(NS, dtype=float)
    groups = ((axes[0], CONTROLLERS, "controllers of the registry"),
              (axes[1], BLOCKS, "building blocks (model pieces alone)"))  # fmt: skip
    finite = [v for r in result.values() for v in r.values() if isinstance(v, float)]
    lo, hi = min(finite) / 2.0, max(finite) * 2.0
    colors = plt.get_cmap("tab10" if len(CONTROLLERS) <= 10 else "tab20").colors
    for ax, rows, title in groups:
        for i, (name, cls) in enumerate(rows.items()):
            pts = [(n, v) for n, v in result[name].items() if isinstance(v, float)]
            if not pts:
                continue
            x, y = zip(*sorted(pts), strict=True)
            k = exponent(result[name])
            label = f"{name}  (∝ n^{k:.2f})" if not math.isnan(k) else f"{name}  (failed)"
            central = bool(cls.has("needs_model"))
            style = {"ls": "--", "marker": "s"} if central else {"ls": "-", "marker": "o"}
            ax.plot(x, y, color=colors[i % len(colors)], lw=1.6, ms=4.5, label=label, **style)
        at8 = [result[name].get(8) for name in rows]
        at8 = [v for v in at8 if isinstance(v, float)]
        anchor = float(np.exp(np.mean(np.log(at8)))) if at8 else math.sqrt(lo * hi)
        for p in (1, 2, 3):
            ref = anchor * (ns / 8.0) ** p
            ax.plot(ns, ref, color="0.55", lw=0.9, ls=":", zorder=0)
            inside = np.flatnonzero(ref <= hi)
            k = int(inside[-1]) if inside.size else 0
            ax.annotate(f"n{'¹²³'[p - 1]}", (ns[k], ref[k]), color="0.45", fontsize=10,
                        xytext=(4, -4), textcoords="offset points")  # fmt: skip
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks(NS, [str(n) for n in NS])
        ax.set_xlim(NS[0] / 1.2, NS[-1] * 1.35)
        ax.set_ylim(lo, hi)
        ax.set_xlabel("joints n")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                  frameon=False)  # fmt: skip
    axes[0].set_ylabel("compute time of one control step [µs]")
    fig.suptitle("The cost of centralization: planar revolute chains (Pinocchio), one step at "
                 "1 kHz design; exponents fitted over n = 8..64", fontsize=11)  # fmt: skip
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_block(doc: Path, block: str) -> None:
    """Replace the measured block of the docs page (or create a page holding only it)."""
    text = doc.read_text() if doc.exists() else f"# The cost of centralization\n\n{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text = text.rstrip() + f"\n\n{BEGIN}\n{END}\n"
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
    doc.write_text(pattern.sub(lambda _: f"{BEGIN}\n{block}\n{END}", text))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7, help="timings per cell (the least is kept)")
    ap.add_argument("--no-write", action="store_true", help="print only (no figure, no docs)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    result, notes, load = measure_all(args.rounds)
    ctrl_table = table(result, list(CONTROLLERS), "controller [µs / step]", EXPECTED)
    block_table = table(result, list(BLOCKS), "building block [µs / call]", notes)
    over = ", ".join(f"{name} {max(r.values()):.2f} (n = {max(r, key=r.get)})"
                     for name, r in load.items() if r and max(r.values()) > 1.0)  # fmt: skip
    block = "\n".join([
        f"Measured at {measured_on()}, {time.strftime('%Y-%m-%d')}: the least of {args.rounds} "
        f"rounds per cell,",
        f"and of up to {EXTRA_ROUNDS} more where the two least differed by more than "
        f"{SETTLED:.0%}.",
        "",
        ctrl_table,
        "",
        block_table,
        "",
        "Largest |τ_i| / τ_r,i above 1 at the timed instant (the law's own output; no timed",
        f"law clips its torque): {over or 'none'}.",
    ])  # fmt: skip
    print(block)
    for name, r in result.items():
        for n, v in r.items():
            if isinstance(v, str):
                print(f"{name} n={n}: {v}", file=sys.stderr)
    if not args.no_write:
        figure(result, FIGURE)
        write_block(DOC, block)
        print(f"\nwrote {FIGURE.relative_to(ROOT)} and {DOC.relative_to(ROOT)}")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

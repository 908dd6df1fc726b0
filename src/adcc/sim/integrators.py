"""Fixed-step integrators of a plant under a held torque, and the step-count rule.

The integrators are compiled laws over the plant state (q, q̇), written as stages so that an
engine evaluates its own acceleration between them (numba caches code that calls a function
it names, not one it is handed)::

    for stage in range(4):
        dt = rk4_point(stage, h, q, v, iw)          # evaluation point into the workspace
        q_s, v_s = stage_point(iw, n)
        accel(q_s, v_s, t + dt) → rk4_slot(stage, iw, n)
    rk4_finish(h, q, v, iw)

and the semi-implicit Euler step is ``accel(q, v, t) → a; euler_finish(h, q, v, a)``. The
explicit Runge–Kutta methods of :data:`INTEGRATORS` share that shape through
:func:`rk_point` / :func:`rk_finish` (``for stage in range(stage_count(method))``): classical
RK4 (order 4), Heun's method (order 2, two evaluations) and Kutta's third-order method
(three), as Butcher tableaus over the state (q, q̇) with (q̇, q̈) as its derivative.
"""

from __future__ import annotations

import numpy as np

from adcc._jit import inline, view
from adcc.exceptions import ConfigError

#: Integrator names (``simulation.integrator``) and their ids in the engines' parameters:
#: classical RK4, semi-implicit Euler, Heun (explicit trapezoid, order 2) and Kutta's
#: third-order method.
INTEGRATORS = {"rk4": 0, "euler": 1, "heun": 2, "rk3": 3}
#: The id of the semi-implicit Euler step (not a Runge–Kutta tableau).
EULER = 1


def compute_n_steps(control_timestep: float, physics_timestep: float) -> int:
    """Number of physics steps per control step; refuses a non-integer ratio.

    Like dm_control's ``compute_n_steps``: the control step must be an integer multiple of the
    physics step (to within 1e-9 relative), so that the zero-order hold is exact.

    Raises:
        ConfigError: the ratio is not an integer, or a step is not positive.
    """
    if not (physics_timestep > 0 and np.isfinite(physics_timestep)):
        raise ConfigError("simulation.physics_dt", physics_timestep, "a time step > 0 [s]")
    if not (control_timestep > 0 and np.isfinite(control_timestep)):
        raise ConfigError("simulation.control_rate", 1 / control_timestep, "a rate > 0 [Hz]")
    ratio = control_timestep / physics_timestep
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ConfigError(
            "simulation.physics_dt",
            physics_timestep,
            f"a divisor of the control step {control_timestep:g} s (ratio is {ratio:.6g})",
            hint="pick physics_dt = control step / k for an integer k",
        )
    return n


#: Vectors of n in the integrators' workspace (layout below).
WORKSPACE_PER_JOINT = 9


def workspace_size(n: int) -> int:
    """Length of the integrators' workspace for n joints: 9 vectors of n."""
    return WORKSPACE_PER_JOINT * n


# Workspace layout (n each): 0 q_s, 1 v_s (the stage's evaluation point), 2 v2, 3 v3, 4 v4,
# 5 a1, 6 a2, 7 a3, 8 a4.


@inline
def rk4_point(stage: int, h: float, q: np.ndarray, v: np.ndarray, iw: np.ndarray) -> float:
    """Where stage ``stage`` (0…3) of classical RK4 evaluates q̈; returns its time offset [s].

    The point (q_s, v_s) is written into the workspace (:func:`stage_point`); the caller then
    evaluates q̈ there into :func:`rk4_slot` (stage).
    """
    n = q.size
    qs = view(iw, 0, n)
    vs = view(iw, n, 2 * n)
    if stage == 0:
        for i in range(n):
            qs[i] = q[i]
            vs[i] = v[i]
        return 0.0
    c = 0.5 * h if stage < 3 else h
    a_prev = view(iw, (4 + stage) * n, (5 + stage) * n)
    v_out = view(iw, (1 + stage) * n, (2 + stage) * n)
    for i in range(n):
        v_prev = v[i] if stage == 1 else iw[stage * n + i]
        qs[i] = q[i] + c * v_prev
        v_out[i] = v[i] + c * a_prev[i]
        vs[i] = v_out[i]
    return c


@inline
def stage_point(iw: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(q_s, v_s): the point of the current stage (views without an owner: compiled code
    only, never returned to Python)."""
    return view(iw, 0, n), view(iw, n, 2 * n)


@inline
def rk4_slot(stage: int, iw: np.ndarray, n: int) -> np.ndarray:
    """Where stage ``stage``'s q̈ goes (a_{stage+1}; a view without an owner: compiled code
    only, never returned to Python)."""
    return view(iw, (5 + stage) * n, (6 + stage) * n)


@inline
def rk4_finish(h: float, q: np.ndarray, v: np.ndarray, iw: np.ndarray) -> None:
    """q ← q + h/6 (v + 2 v2 + 2 v3 + v4), q̇ ← q̇ + h/6 (a1 + 2 a2 + 2 a3 + a4), in place."""
    n = q.size
    c = h / 6.0
    for i in range(n):
        q[i] = q[i] + c * (v[i] + 2.0 * iw[2 * n + i] + 2.0 * iw[3 * n + i] + iw[4 * n + i])
        v[i] = v[i] + c * (iw[5 * n + i] + 2.0 * iw[6 * n + i] + 2.0 * iw[7 * n + i]
                           + iw[8 * n + i])  # fmt: skip


@inline
def stage_count(method: int) -> int:
    """The evaluations of q̈ per step of an explicit Runge–Kutta method (``INTEGRATORS`` id)."""
    if method == 0:
        return 4
    if method == 2:
        return 2
    if method == 3:
        return 3
    return 1


@inline
def _a(method: int, stage: int, j: int) -> float:
    """Butcher coefficient a_{stage, j} (j < stage) of Heun (2) or Kutta's RK3 (3):
    Heun a₁₀ = 1; Kutta a₁₀ = ½, a₂₀ = −1, a₂₁ = 2."""
    if method == 2:
        return 1.0
    if stage == 1:
        return 0.5
    return -1.0 if j == 0 else 2.0


@inline
def _b(method: int, j: int) -> float:
    """Butcher weight b_j: Heun ½, ½; Kutta ⅙, ⅔, ⅙."""
    if method == 2:
        return 0.5
    return 2.0 / 3.0 if j == 1 else 1.0 / 6.0


@inline
def rk_point(method: int, stage: int, h: float, q: np.ndarray, v: np.ndarray,
             iw: np.ndarray) -> float:  # fmt: skip
    """Where stage ``stage`` of the explicit Runge–Kutta method ``method`` evaluates q̈; returns
    its time offset c_stage h [s] (RK4: :func:`rk4_point`, the same numbers).

    The stage's point is (q, q̇) + h Σ_j a_{stage,j} (V_j, A_j), with V_0 = q̇, V_j the q̇ of
    stage j's point and A_j its q̈ (:func:`rk4_slot`); the point goes into the workspace
    (:func:`stage_point`) and its q̇ is kept as V_stage for the finish.
    """
    if method == 0 or stage == 0:  # RK4, or any method's first stage: the point (q, q̇)
        return rk4_point(stage, h, q, v, iw)
    n = q.size
    qs = view(iw, 0, n)
    vs = view(iw, n, 2 * n)
    c = 0.0
    for j in range(stage):
        c += _a(method, stage, j)
    for i in range(n):
        dq = 0.0
        dv = 0.0
        for j in range(stage):
            a = _a(method, stage, j)
            dq += a * (v[i] if j == 0 else iw[(1 + j) * n + i])
            dv += a * iw[(5 + j) * n + i]
        qs[i] = q[i] + h * dq
        vs[i] = v[i] + h * dv
        iw[(1 + stage) * n + i] = vs[i]
    return c * h


@inline
def rk_finish(method: int, h: float, q: np.ndarray, v: np.ndarray, iw: np.ndarray) -> None:
    """q ← q + h Σ b_j V_j, q̇ ← q̇ + h Σ b_j A_j, in place (RK4: :func:`rk4_finish`)."""
    if method == 0:
        rk4_finish(h, q, v, iw)
        return
    n = q.size
    m = stage_count(method)
    for i in range(n):
        dq = 0.0
        dv = 0.0
        for j in range(m):
            b = _b(method, j)
            dq += b * (v[i] if j == 0 else iw[(1 + j) * n + i])
            dv += b * iw[(5 + j) * n + i]
        q[i] = q[i] + h * dq
        v[i] = v[i] + h * dv


@inline
def euler_finish(h: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    """Symplectic (semi-implicit) Euler: q̇ ← q̇ + h q̈(q, q̇); q ← q + h q̇, in place."""
    for i in range(q.size):
        v[i] = v[i] + h * a[i]
        q[i] = q[i] + h * v[i]

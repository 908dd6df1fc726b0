"""The coupling check of docs/derivation.md §8: can per-joint gains hold the arm at its postures?

A decentralized servo acts on each joint as if that joint's inertia were its design value m̄_i,
but the arm's inertia M(q) is coupled. Two conditions of §8 are checked at the planned postures:

* (S8) the sampled damping: with C = diag(K_D + γ k_max) the velocity feedback of all servos
  together, one control period maps a velocity v to (I − T M⁻¹C) v, so the loop needs
  ν = T λ_max(M⁻¹C) < 2. Where it fails the servos do not diverge at once: the fastest mode
  chatters between the boundary layer's edges and the torque limits (the Panda at
  [0.45, 0, 0.4] with the rest-posture solution; any arm whose guessed inertias are ×10 too
  large). The check refuses such a run by default (``controller.coupling_check``).
* (S3) γK_D − M > 0, i.e. r = λ_max((γK_D)^{-1/2} M (γK_D)^{-1/2}) < 1, which the Lyapunov
  argument needs. Too small an inertia guess (×0.1) breaks it with a run that is slow but fine:
  the proof does not cover that run, and the check warns only.

With D = diag(m̄) and μ the eigenvalues of D^{-1/2} M D^{-1/2}, the default rules give
ν ≤ (2ωT + η)/μ_min (so μ_min > 0.075 suffices) and r = μ_max/4; μ is reported too.

The check is the *simulator's*: it reads the plant's mass matrix, payload included, as a user
would with a manufacturer's model; the controller never sees it and its gains do not depend on
it. Its result goes to ``metrics.json`` (``coupling``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from adcc import dynamics
from adcc._jit import jit
from adcc.dynamics import crba

if TYPE_CHECKING:
    from adcc.robots import Robot

#: What ``controller.coupling_check`` may say.
COUPLING_POLICIES = ("refuse", "warn", "off")


class CouplingCheck(NamedTuple):
    """The coupling measures of one run's planned postures (module docstring).

    Attributes:
        damping: ν, the largest T λ_max(M⁻¹C) over the postures [-]; (S8) needs < 2.
        lyapunov_ratio: r, the largest λ_max((γK_D)^{-1/2} M (γK_D)^{-1/2}) [-]; (S3) needs
            < 1 (nan for a servo without a sliding term).
        mu_min: Smallest eigenvalue of D^{-1/2} M D^{-1/2} over the postures [-].
        mu_max: Largest one [-].
        time: Time [s] of the posture with the largest ν.
        joints: Names of the joints that move most in that posture's fastest-damped mode.
        postures: Number of postures checked.
    """

    damping: float
    lyapunov_ratio: float
    mu_min: float
    mu_max: float
    time: float
    joints: tuple[str, ...]
    postures: int

    @property
    def holds(self) -> bool:
        """(S8) holds at every checked posture: the servos' sampled damping is stable."""
        return self.damping < 2.0

    @property
    def proof_holds(self) -> bool:
        """(S3) holds too (the Lyapunov argument of §5 covers these gains at these postures)."""
        return self.holds and not self.lyapunov_ratio >= 1.0

    def describe(self) -> str:
        """One line that says which condition fails, where, and for which joints."""
        if not self.holds:
            return (f"at t = {self.time:.3f} s the planned posture gives the servos' damping "
                    f"T*lambda_max(M^-1 C) = {self.damping:.3g} (mu_min {self.mu_min:.3g}) in a "
                    f"mode of joints {', '.join(self.joints)}, which needs < 2 (derivation §8, "
                    "S8): expect the servos to chatter at their limits")  # fmt: skip
        return (
            f"the planned postures reach lambda_max(M (gamma K_D)^-1) = "
            f"{self.lyapunov_ratio:.3g} (mu_max {self.mu_max:.3g}), which (S3) needs < 1: "
            "the Lyapunov argument does not cover these gains (an inertia guess too small?)"
        )

    def as_dict(self) -> dict:
        """The measures for ``metrics.json``."""
        return {"damping": self.damping, "lyapunov_ratio": self.lyapunov_ratio,
                "mu_min": self.mu_min, "mu_max": self.mu_max, "time": self.time,
                "joints": list(self.joints), "postures": self.postures,
                "holds": self.holds, "proof_holds": self.proof_holds}  # fmt: skip


def joint_damping(gains: dict) -> tuple[np.ndarray, np.ndarray | None] | None:
    """C = K_D + γ k_max (n,) [N·m·s/rad] and γK_D (n,) [N·m·s²/rad] (None without γ).

    Args:
        gains: The gains as used (names → values): ``rough_inertia`` m̄ (n,) [kg·m²] and
            ``kd`` (n,) are required; ``gamma`` [s] and ``gain_limit`` k_max (n,) [N·m/rad]
            add the sliding term.

    Returns:
        None when the gains are not a per-joint design on a rough inertia.
    """
    if "rough_inertia" not in gains or "kd" not in gains:
        return None
    m = np.asarray(gains["rough_inertia"], dtype=float)
    kd = np.asarray(gains["kd"], dtype=float) * np.ones_like(m)
    if gains.get("gamma") is None:
        return kd, None
    g = np.asarray(gains["gamma"], dtype=float) * np.ones_like(m)
    c = kd.copy()
    limit = gains.get("gain_limit")
    if limit is not None and np.all(np.isfinite(limit)):
        c = c + g * np.asarray(limit, dtype=float)
    return c, g * kd


@jit
def _crba_rows(h, postures, out):
    """M(q_k) into out[k] for every row q_k of postures (K, n); 0 or the first failure code."""
    for k in range(postures.shape[0]):
        code = crba(h, postures[k], out[k])
        if code != 0:
            return code
    return 0


def mass_matrices(robot: Robot, postures: ArrayLike) -> np.ndarray:
    """M(q_k) (K, n, n) [kg·m²] of the plant's arm at the postures (K, n) [rad] (Pinocchio's
    CRBA from compiled code: one call from Python for all of them)."""
    from adcc.exceptions import ModelError

    postures = np.ascontiguousarray(postures, dtype=np.float64)
    out = np.empty((postures.shape[0], robot.nq, robot.nq))
    handle = dynamics.Handle(robot.model, int(robot.tool_frame_id))
    if _crba_rows(handle.value, postures, out) != 0:
        raise ModelError(f"mass matrix of {robot.name!r}: {dynamics.last_error()}")
    return out


def check_coupling(
    robot: Robot,
    times: np.ndarray,
    postures: np.ndarray,
    gains: dict,
    control_period: float,
    stride: int = 1,
) -> CouplingCheck | None:
    """ν, r and μ over the postures (module docstring).

    Args:
        robot: The plant's arm (payload included): its mass matrix is read.
        times: Times (N,) [s] of the postures.
        postures: Joint positions (N, n) [rad].
        gains: The gains as used (see :func:`joint_damping`).
        control_period: T [s].
        stride: Check every ``stride``-th posture (the last one always).

    Returns:
        The check, or None when the gains are not a per-joint design on a rough inertia.
    """
    damping = joint_damping(gains)
    if damping is None:
        return None
    c, gkd = damping
    postures = np.atleast_2d(np.asarray(postures, dtype=float))
    times = np.atleast_1d(np.asarray(times, dtype=float))
    idx = np.unique(np.r_[np.arange(0, len(postures), max(int(stride), 1)), len(postures) - 1])
    s = 1.0 / np.sqrt(np.asarray(gains["rough_inertia"], dtype=float))
    sc = 1.0 / np.sqrt(c)
    # every posture at once: numpy's batched eigen-solvers, one LAPACK call per matrix
    Ms = mass_matrices(robot, postures[idx])  # (K, n, n)
    mu = np.linalg.eigvalsh(s[:, None] * Ms * s[None, :])
    lo, hi = mu[:, 0].min(), mu[:, -1].max()
    # λ(M⁻¹C) = λ(C^{1/2} M⁻¹ C^{1/2}) = 1 / λ(C^{-1/2} M C^{-1/2})
    w, v = np.linalg.eigh(sc[:, None] * Ms * sc[None, :])
    nus = control_period / w[:, 0]
    worst = int(np.argmax(nus))  # the first of equal maxima, as a loop over the postures
    nu, k_worst, mode = nus[worst], idx[worst], sc * v[worst, :, 0]
    ratio = np.nan
    if gkd is not None:
        g = 1.0 / np.sqrt(gkd)
        ratio = np.linalg.eigvalsh(g[:, None] * Ms * g[None, :])[:, -1].max()
    weight = np.abs(mode) / s  # the mode's joint motion, weighted by √m̄ (its share of energy)
    joints = tuple(robot.joint_names[j] for j in np.flatnonzero(weight >= 0.5 * weight.max()))
    return CouplingCheck(float(nu), float(ratio), float(lo), float(hi), float(times[k_worst]),
                         joints, int(idx.size))  # fmt: skip

"""Per-joint auto-tuning: each drive measures the inertia it moves, on its own, before the task.

This is what servo drives do to tune themselves (HINTS: a short torque excitation of one axis,
inertia from torque over acceleration). Joint i's drive, at the start posture q0 with every
other joint held by its brake, applies two short torque pulses ±A from rest (A = a fraction
of its rated torque) and reads its own encoder. Over a pulse its joint obeys

    m_i q̈_i = ±A − τ_g,i          (the other joints locked; τ_g,i the static load at q0)

so fitting q_i(t) = q_i(0) + ½ a± t² to its own samples gives a±, and

    m_i = 2A / (a+ − a−),   τ_g,i = −m_i (a+ + a−) / 2.

Then the brakes release: every drive holds its τ_g and drive i repeats its pulses. With the
other joints free its joint starts with q̈_i = (M⁻¹)_ii (±A), so the same fit gives
1/(M⁻¹)_ii, the inertia its servo drives when the arm gives way (up to 10× smaller than M_ii
on the Panda's first joints at some postures). The gain design uses M_ii: with it the Lyapunov
condition γK_D > M of derivation §8 holds; the ratio of the two measures the coupling that
the sampled loop's condition (S8) needs small.

Nothing here reads the arm's model: the pulses are applied to the plant (the engine with the
other joints locked, in free space), and the estimate uses only joint i's torque and position,
which is what a drive measures. m_i is the inertia of joint i with the others locked, i.e. the
diagonal entry M_ii(q0) of the real arm, payload included.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from adcc.contact import ContactModel
from adcc.exceptions import ConfigError
from adcc.surfaces import Plane


class JointIdentification(NamedTuple):
    """What the drives measured.

    Attributes:
        inertia: m_i, the inertia each joint moves with the others locked, (n,) [kg·m²]:
            M_ii(q0), what the gain design uses.
        effective_inertia: The inertia each joint moves when the others are free and hold
            their static torque, (n,) [kg·m²]: 1/(M⁻¹)_ii(q0), smaller where the coupled arm
            gives way (a measure of the coupling of derivation §8).
        static_torque: τ_g,i, the static load each drive holds at q0, (n,) [N·m].
        amplitude: A, the pulse each drive applied, (n,) [N·m].
        duration: Length of each pulse [s].
    """

    inertia: np.ndarray
    effective_inertia: np.ndarray
    static_torque: np.ndarray
    amplitude: np.ndarray
    duration: float


def _locked(robot, q0, joint: int):
    """The arm with every joint but ``joint`` locked at q0 (its brakes), as a Robot."""
    from adcc.robots import Robot

    model = robot.model
    lock = [j for j in range(1, model.njoints) if j != joint + 1]
    reduced = pin.buildReducedModel(model, lock, np.asarray(q0, dtype=float))
    return Robot(reduced, robot.tool_frame, name=f"{robot.name}-joint{joint + 1}",
                 rated_torque=[robot.rated_torque[joint]],
                 velocity_limit=[robot.velocity_limit[joint]], lower=[robot.lower[joint]],
                 upper=[robot.upper[joint]], q_rest=[np.clip(q0[joint], robot.lower[joint],
                                                            robot.upper[joint])])  # fmt: skip


def _fit_acceleration(t: np.ndarray, q: np.ndarray, q_start: float) -> float:
    """a of q(t) = q_start + ½ a t² by least squares [rad/s²]."""
    x = 0.5 * t * t
    return float(np.dot(x, q - q_start) / np.dot(x, x))


def identify_joints(robot, q0, control_period: float, amplitude: float = 0.05,
                    duration: float = 0.02) -> JointIdentification:  # fmt: skip
    """Each drive's pulse experiment (module docstring) on the plant ``robot`` at q0.

    Args:
        robot: The plant (the real arm, payload included): its joints respond to the pulses.
        q0: Start posture (n,) [rad].
        control_period: The drives' sample time T [s] (encoder samples every T).
        amplitude: Pulse A as a fraction of each joint's rated torque.
        duration: Length of each pulse [s] (short: the joint moves a few mrad).

    Returns:
        The measured inertias and static loads.

    Raises:
        ConfigError: a drive could not measure its inertia (no motion, or a non-positive fit).
    """
    from adcc.engines.pinocchio_engine import PinocchioEngine

    q0 = np.asarray(q0, dtype=float)
    n = robot.nq
    steps = max(round(duration / control_period), 4)
    free_space = ContactModel(Plane([0.0, 0.0, -1.0e3], [0.0, 0.0, 1.0]), 1.0)
    t = np.arange(1, steps + 1) * control_period
    inertia, static = np.zeros(n), np.zeros(n)
    amp = amplitude * np.asarray(robot.rated_torque, dtype=float)
    for i in range(n):
        engine = PinocchioEngine(_locked(robot, q0, i), free_space)
        acc = []
        for sign in (1.0, -1.0):
            engine.reset([q0[i]])
            q = np.empty(steps)
            for k in range(steps):
                engine.step([sign * amp[i]], 1, control_period, k * control_period)
                q[k] = engine.q[0]
            acc.append(_fit_acceleration(t, q, q0[i]))
        gap = acc[0] - acc[1]
        if not (np.isfinite(gap) and gap > 0):
            raise ConfigError(
                "controller.gains.rough_inertia", "identify",
                f"a measurable response of joint {robot.joint_names[i]} to ±{amp[i]:.3g} N·m",
                hint="give controller.gains.rough_inertia [kg·m²] instead",
            )  # fmt: skip
        inertia[i] = 2.0 * amp[i] / gap
        static[i] = -inertia[i] * 0.5 * (acc[0] + acc[1])
    # Second pass, brakes released: every drive holds its static torque, drive i adds ±A.
    # Its joint then accelerates by (M⁻¹)_ii (±A) at first: the inertia its servo drives.
    engine = PinocchioEngine(robot, free_space)
    effective = np.zeros(n)
    for i in range(n):
        acc = []
        for sign in (1.0, -1.0):
            engine.reset(q0)
            tau = static.copy()
            tau[i] += sign * amp[i]
            q = np.empty(steps)
            for k in range(steps):
                engine.step(tau, 1, control_period, k * control_period)
                q[k] = engine.q[i]
            acc.append(_fit_acceleration(t, q, q0[i]))
        gap = acc[0] - acc[1]
        effective[i] = 2.0 * amp[i] / gap if np.isfinite(gap) and gap > 0 else inertia[i]
    return JointIdentification(inertia, effective, static, amp, steps * control_period)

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

Friction. A joint with friction τ_f = −b q̇ − f_c tanh(q̇/v_s) (``plant.friction``) biases the
pulses above: when the two pulses move the joint in opposite directions, Coulomb friction
opposes both and the fit gives up to m_i A/(A − f_c) (×1.2 on a UR5 wrist with f_c = 1 N·m
against A = 1.4 N·m, where the smoothed friction has not saturated yet); when one pulse cannot
overcome gravity and friction, the pair is off too (×1.3 on the UR5's shoulder at f_c = 9 N·m);
viscous friction slows both. So each drive checks its first result with
pulses centred on the static torque it just measured, three levels in each direction,

    u = τ̂_g + s k A,  s = ±1,  k = 1, 2, 3     (the joint moves in direction s at each level)

and fits q_i(t) = c₀ + c₁ t + ½ a t² + ⅙ j t³ (c₀, c₁ absorb the short lag while the
smoothed Coulomb friction builds up; a is then free of viscous friction to first order). At
every level of one direction the Coulomb friction is the same, so it cancels from the
differences: m_i = A / |a_{s3} − a_{s2}| (averaged over s), the sum a_{+2} + a_{−2} gives
τ_g,i free of friction too, and f̂_c = 2A − m_i (a_{+2} − a_{−2})/2 is what is left (reported
as :attr:`JointIdentification.friction`). The levels 1–2 must give the same m_i within 3 %;
where they do not, or the joint does not move in direction s at level 1 (f_c > A), the drive
centres its pulses again on the static torque of levels 2–3 (when those moved) or raises A by
half, while its largest pulse stays within half its rated torque. Where the check agrees
with the first result (m_i within 1 %, f̂_c ≤ 0.02 A: no friction worth the name), the first
result is kept as it is (so a run without friction is unchanged); where no level passes, the
drive reports that it cannot measure (a ConfigError: on the UR5 from f_c ≈ 15 % of the rated
torque). The effective inertia of the second pass is checked the same way.

Nothing here reads the arm's model: the pulses are applied to the plant (the engine with the
other joints locked, in free space), and the estimate uses only joint i's torque and position,
which is what a drive measures. m_i is the inertia of joint i with the others locked, i.e. the
diagonal entry M_ii(q0) of the real arm, payload included.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from adcc.contact import ContactModel
from adcc.exceptions import ConfigError
from adcc.surfaces import Plane

if TYPE_CHECKING:
    from adcc.engines.base import Engine
    from adcc.robots import Robot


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
        friction: f̂_c, the Coulomb friction each drive found, (n,) [N·m] (0 where its first
            measurement needed no check: module docstring).
    """

    inertia: np.ndarray
    effective_inertia: np.ndarray
    static_torque: np.ndarray
    amplitude: np.ndarray
    duration: float
    friction: np.ndarray | None = None


def _locked(robot, q0, joint: int):
    """The arm with every joint but ``joint`` locked at q0 (its brakes), as a Robot."""
    from adcc.robots import Robot

    model = robot.model
    lock = [j for j in range(1, model.njoints) if j != joint + 1]
    reduced = pin.buildReducedModel(model, lock, np.asarray(q0, dtype=float))
    locked = Robot(reduced, robot.tool_frame, name=f"{robot.name}-joint{joint + 1}",
                   rated_torque=[robot.rated_torque[joint]],
                   velocity_limit=[robot.velocity_limit[joint]], lower=[robot.lower[joint]],
                   upper=[robot.upper[joint]], q_rest=[np.clip(q0[joint], robot.lower[joint],
                                                              robot.upper[joint])])  # fmt: skip
    friction = getattr(robot, "friction", None)
    if friction is not None:  # the joint keeps its own friction (the plant's)
        locked.friction = friction.subset([joint])
    return locked


def _fit_acceleration(t: np.ndarray, q: np.ndarray, q_start: float) -> float:
    """a of q(t) = q_start + ½ a t² by least squares [rad/s²]."""
    x = 0.5 * t * t
    return float(np.dot(x, q - q_start) / np.dot(x, x))


def _fit_late_acceleration(t: np.ndarray, q: np.ndarray, q_start: float) -> float:
    """a of q(t) = c₀ + c₁ t + ½ a t² + ⅙ j t³ fitted to the pulse's samples [rad/s²].

    The free c₀, c₁ absorb the start, while the Coulomb friction still builds up through its
    smoothing (a short lag); a is the acceleration extrapolated to t = 0 of the motion after
    it, free of viscous friction to first order (which makes it decay: j ≈ −(b/m) a).
    """
    late, row = _late_fit_row(np.ascontiguousarray(t, dtype=float).tobytes())
    return float(row @ (q[late] - q_start))


@functools.lru_cache(maxsize=16)
def _late_fit_row(times: bytes) -> tuple[np.ndarray, np.ndarray]:
    """The samples the late fit uses and the row of the basis' pseudo-inverse that gives a
    (the least-squares solution lstsq gives, computed once per pulse grid ``times``)."""
    t = np.frombuffer(times, dtype=float)
    late = t > 0.1 * t[-1]
    tl = t[late]
    basis = np.column_stack([np.ones_like(tl), tl, 0.5 * tl * tl, tl**3 / 6.0])
    row = np.linalg.pinv(basis)[2]
    late.flags.writeable = False
    row.flags.writeable = False
    return late, row


def _pulses(engine, q0, taus, joint: int, steps: int, period: float, cubic: bool) -> list:
    """Hold each τ (rows of ``taus``) from rest at q0 for ``steps`` periods; the fitted
    accelerations of ``joint`` [rad/s²], one per pulse (all pulses in one compiled call)."""
    qs = engine.rollouts_from(q0, taus, steps, period)[:, :, joint]
    t = np.arange(1, steps + 1) * period
    fit = _fit_late_acceleration if cubic else _fit_acceleration
    return [fit(t, q, q0[joint]) for q in qs]


def _centred(pulses, centre: float, amp: float, limit: float):
    """The three-level check around ``centre`` (module docstring).

    Args:
        pulses: a list of u [N·m] → the fitted accelerations [rad/s²] of pulses u from rest.
        centre: τ̂_g [N·m].
        amp: First level A [N·m].
        limit: The largest pulse the drive may apply above ``centre`` [N·m].

    Returns:
        (m [kg·m²], τ_g [N·m], f̂_c [N·m]), or None where no level up to ``limit`` gives
        consistent pulses.
    """
    scales = [1.0]
    while 3.0 * scales[-1] * 1.5 * amp <= limit:
        scales.append(1.5 * scales[-1])
    scales.append(limit / (3.0 * amp))  # the largest check the drive may make
    tries = 0
    k = 0
    while k < len(scales) and tries < 2 * len(scales) + 2:
        tries += 1
        a = scales[k] * amp
        keys = [(s, j) for s in (1.0, -1.0) for j in (1, 2, 3)]
        acc = dict(zip(keys, pulses([centre + s * j * a for s, j in keys]), strict=True))
        moving = all(s * acc[s, 2] > 0.0 and s * acc[s, 3] > s * acc[s, 2] for s in (1.0, -1.0))
        if not moving:
            k += 1
            continue
        high = [a / (s * (acc[s, 3] - acc[s, 2])) for s in (1.0, -1.0)]
        m = 0.5 * (high[0] + high[1])
        static = centre - 0.5 * m * (acc[1.0, 2] + acc[-1.0, 2])
        low = [a / (s * (acc[s, 2] - acc[s, 1])) for s in (1.0, -1.0)]
        if (
            all(s * acc[s, 1] > 0.0 for s in (1.0, -1.0))
            and max(abs(lo - hi) / hi for lo, hi in zip(low, high, strict=True)) <= 0.03
        ):
            coulomb = 2.0 * a - 0.5 * m * (acc[1.0, 2] - acc[-1.0, 2])
            return m, static, max(coulomb, 0.0)
        if abs(static - centre) > 0.05 * a:  # levels 2–3 moved: centre on their static torque
            centre = static
        else:  # the friction is still building up at level 1 (its smoothing): larger pulses
            k += 1
    return None


def identify_joints(
    robot: Robot,
    q0: ArrayLike,
    control_period: float,
    amplitude: float = 0.05,
    duration: float = 0.02,
    engine: Callable[..., Engine] | None = None,
) -> JointIdentification:
    """Each drive's pulse experiment (module docstring) on the plant ``robot`` at q0.

    Args:
        robot: The plant (the real arm, payload and friction included): its joints respond
            to the pulses.
        q0: Start posture (n,) [rad].
        control_period: The drives' sample time T [s] (encoder samples every T).
        amplitude: Pulse A as a fraction of each joint's rated torque.
        duration: Length of each pulse [s] (short: the joint moves a few mrad).
        engine: The engine class the pulses run on (an :class:`~adcc.engines.base.Engine`
            with ``rollouts_from``: the scenario's ``simulation.engine``); default Pinocchio's.

    Returns:
        The measured inertias, static loads and Coulomb friction.

    Raises:
        ConfigError: a drive could not measure its inertia (no motion, or a non-positive fit).
    """
    if engine is None:
        from adcc.engines.pinocchio_engine import PinocchioEngine

        engine = PinocchioEngine

    q0 = np.asarray(q0, dtype=float)
    n = robot.nq
    steps = max(round(duration / control_period), 4)
    free_space = ContactModel(Plane([0.0, 0.0, -1.0e3], [0.0, 0.0, 1.0]), 1.0)
    inertia, static, coulomb = np.zeros(n), np.zeros(n), np.zeros(n)
    amp = amplitude * np.asarray(robot.rated_torque, dtype=float)
    limit = 0.5 * np.asarray(robot.rated_torque, dtype=float)  # the check's largest pulse
    for i in range(n):
        plant = engine(_locked(robot, q0, i), free_space)
        qi = q0[i : i + 1]

        def pulses(us, cubic=True, plant=plant, qi=qi):
            taus = np.reshape(np.asarray(us, dtype=float), (-1, 1))
            return _pulses(plant, qi, taus, 0, steps, control_period, cubic)

        acc = pulses([amp[i], -amp[i]], cubic=False)
        gap = acc[0] - acc[1]
        first = None
        if np.isfinite(gap) and gap > 0:
            first = 2.0 * amp[i] / gap, -(2.0 * amp[i] / gap) * 0.5 * (acc[0] + acc[1])
        check = _centred(pulses, 0.0 if first is None else first[1], amp[i], limit[i])
        if check is None and steps * control_period > 1.5 * duration:
            # the pulse was stretched to 4 samples: the arm moved too far for the fit
            raise ConfigError("simulation.control_rate", 1.0 / control_period,
                              f"a higher rate: the drives' pulse test lasts at least 4 samples "
                              f"(here {steps * control_period * 1e3:.0f} ms, {duration * 1e3:g} "
                              f"ms at {4.0 / duration:g} Hz or faster), and joint "
                              f"{robot.joint_names[i]} moved too far in it for a consistent "
                              "fit",
                              hint="or give controller.gains.rough_inertia [kg·m²]: no pulse "
                              "test")  # fmt: skip
        if check is None:  # (never without friction on the registry's arms)
            raise ConfigError(
                "controller.gains.rough_inertia", "identify",
                f"a measurable, consistent response of joint {robot.joint_names[i]} to pulses "
                f"of {amp[i]:.3g} to {limit[i]:.3g} N·m",
                hint="friction or a stuck joint? give controller.gains.rough_inertia [kg·m²] "
                "instead",
            )  # fmt: skip
        if (
            first is not None
            and abs(check[0] - first[0]) <= 0.01 * check[0]
            and (check[2] <= 0.02 * amp[i])
        ):
            inertia[i], static[i] = first  # no friction worth the name: the first result
        else:
            inertia[i], static[i], coulomb[i] = check
    # Second pass, brakes released: every drive holds its static torque, drive i adds ±A.
    # Its joint then accelerates by (M⁻¹)_ii (±A) at first: the inertia its servo drives.
    plant = engine(robot, free_space)
    effective = np.zeros(n)
    for i in range(n):

        def released(us, cubic=True, i=i):
            taus = np.tile(static, (len(us), 1))
            taus[:, i] += np.asarray(us, dtype=float)
            return _pulses(plant, q0, taus, i, steps, control_period, cubic)

        acc = released([amp[i], -amp[i]], cubic=False)
        gap = acc[0] - acc[1]
        effective[i] = 2.0 * amp[i] / gap if np.isfinite(gap) and gap > 0 else inertia[i]
        if coulomb[i] > 0.0:  # friction: the two-level check around the static torque
            check = _centred(
                lambda us, pulses=released, c=static[i]: pulses([u - c for u in us]),
                static[i], amp[i], limit[i],
            )  # fmt: skip
            if check is not None:
                effective[i] = check[0]
    return JointIdentification(inertia, effective, static, amp, steps * control_period, coulomb)

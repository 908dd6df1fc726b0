"""Plausibility of a finished run: what a real arm could not have done (issue 9, item 6).

A run that stays finite can still be meaningless. After a run that did not diverge,
:func:`check_plausibility` lists what breaks the physics of a real arm or the point of the
task; any reason makes the run's status ``"implausible"`` (``metrics.json``: ``status`` and
``implausible_reasons``; ``adcc run`` prints a warning line per reason and exits 4):

* a joint moved faster than the URDF's velocity limit;
* a drive was at its rated torque, or asked for more, for more than :data:`TORQUE_SHARE` of
  the run (with limits on, the plant got the limited torque; with ``torque_limit: null`` it got
  it all; a servo that clips its own command at its drive's rating, as the adaptive one does,
  shows it by the torque it applied);
* contact was lost for more than :data:`CONTACT_SHARE` of the task (after an approach),
  counting only unplanned loss (``contact_lost_unplanned_time``: a gap of the surface under
  the wanted path, or a wanted zero force, is planned);
* the force ends further from the wanted force than the wanted force itself (last 10 %);
* a part says its own state is at a guard (the reference source's
  :meth:`~adcc.planning.base.ReferenceSource.check_plausibility`: the generator's depth at
  ``max_depth``).

Each reason says what was measured and names the likely cause.
"""

from __future__ import annotations

import numpy as np

#: Share of the run for which a drive at its rating (or asked for more) is implausible.
TORQUE_SHARE = 0.2
#: Share of the task for which lost contact is implausible.
CONTACT_SHARE = 0.5


def reads_force_sensor(controller) -> bool:
    """Whether a controller closes a loop on the measured force (its ``model_knowledge``
    names the force sensor: ``hybrid``, ``parallel``, ``admittance``)."""
    return "force sensor" in str(getattr(controller, "model_knowledge", ""))


def check_plausibility(setup, record, metrics: dict) -> list[str]:
    """The reasons why a finished run is implausible (empty: plausible).

    Args:
        setup: The run's :class:`~adcc.scenario.RunSetup`.
        record: Its :class:`~adcc.sim.record.RunRecord` (status ``ok``).
        metrics: Its metrics (:func:`adcc.metrics.compute_metrics`).
    """
    reasons: list[str] = []
    robot = setup.robot
    t = record.t
    if t.size < 2:
        return reasons
    dt = float(t[1] - t[0])
    speed = np.abs(record.qdot).max(axis=0)
    over = speed / robot.velocity_limit
    if (over > 1.0 + 1e-9).any():
        k = int(np.argmax(over))
        reasons.append(
            f"joint {robot.joint_names[k]} moved at {speed[k]:.4g} rad/s, beyond its limit "
            f"{robot.velocity_limit[k]:.4g} rad/s (the gains or the physics step are too large "
            "for this arm, or the task asks for more than it can do)"
        )
    rated = np.asarray(robot.rated_torque, dtype=float)
    at_rating = ((np.abs(record.tau) > rated * (1.0 + 1e-9))
                 | (np.abs(record.tau_applied) >= rated * (1.0 - 1e-9)))  # (N, n)  # fmt: skip
    time_beyond = float(np.count_nonzero(at_rating.any(axis=1))) * dt
    if time_beyond > TORQUE_SHARE * float(t[-1] + dt):
        k = int(np.argmax(at_rating.sum(axis=0)))  # the joint at its rating the longest
        reasons.append(
            f"the drives were at their rated torque or asked for more for {time_beyond:.3g} s "
            f"of {t[-1] + dt:.3g} s (joint {robot.joint_names[k]} commanded up to "
            f"{np.abs(record.tau[:, k]).max():.4g} N·m, rated {rated[k]:.4g} N·m): "
            "the gains or the task ask more than the drives can give"
        )
    task = float(setup.scenario.task.duration)
    lost = float(metrics.get("contact_lost_unplanned_time", metrics.get("contact_lost_time", 0.0)))
    if lost > CONTACT_SHARE * task:
        reasons.append(
            f"contact was lost for {lost:.3g} s of the {task:.3g} s task, where the path is on "
            "the surface and a force is wanted (the wanted force is "
            "too small for the servos, the path leaves the surface, or the arm bounces)"
        )
    wanted = float(np.mean(record.f_nd[-max(1, t.size // 10) :]))
    error = float(metrics.get("force_final_error", 0.0))
    if wanted > 0.0 and error > wanted:
        reads_force = (reads_force_sensor(setup.controller)
                       or setup.scenario.controller.stiffness == "unknown")  # fmt: skip
        cause = ("the force loop could not hold it: a biased force sensor above "
                 "controller.contact_force, a hard re-contact, or gains too high for the "
                 "physics step" if reads_force else
                 "the controller has no force loop and its model or plan is wrong, or the "
                 "stiffness is far from what the plan assumed")  # fmt: skip
        reasons.append(f"the force ends {error:.4g} N off the wanted {wanted:.4g} N ({cause})")
    reasons += list(setup.reference.check_plausibility(record))
    return reasons

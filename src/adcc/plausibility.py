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
* and, added by :func:`adcc.report.compute_report`, what a part says of its own state
  (:meth:`adcc.parts.Part.compute_plausibility`: the generator's depth at ``max_depth``).

Each reason says what was measured and names the likely cause.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc.metrics import final_window, planned_no_contact
from adcc.parts import BUMPLESS, NEEDS_MODEL, PLANS_CONTACT, READS_FORCE_SENSOR

if TYPE_CHECKING:
    from adcc.scenario import RunSetup
    from adcc.sim.record import RunRecord

#: Share of the run for which a drive at its rating (or asked for more) is implausible.
TORQUE_SHARE = 0.2
#: Share of the task for which lost contact is implausible.
CONTACT_SHARE = 0.5


def _force_cause(setup) -> str:
    """The likely cause of a final force far from the wanted one, by what the law reads and
    knows (its class attributes: no controller internals)."""
    ctrl = setup.controller
    if READS_FORCE_SENSOR in ctrl.tags or setup.scenario.controller.stiffness == "unknown":
        return ("the force loop could not hold it: a biased force sensor above "
                "controller.contact_force, a hard re-contact, or gains too high for the "
                "physics step")  # fmt: skip
    if PLANS_CONTACT not in ctrl.tags:
        return f"{ctrl.name} is a position servo: its plan leaves out the contact"
    if NEEDS_MODEL in ctrl.tags:
        return ("the controller has no force loop and its model or plan is wrong, the "
                "stiffness is far from what the plan assumed, or a disturbance is not "
                "cancelled")  # fmt: skip
    return (
        "the controller has no force loop: the stiffness is far from what the plan "
        "assumed, a load or disturbance is not cancelled, or the servos saturate"
    )


def check_plausibility(setup: RunSetup, record: RunRecord, metrics: dict) -> list[str]:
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
    wanted = float(np.mean(record.f_nd[final_window(t.size)]))
    error = float(metrics.get("force_final_error", 0.0))
    if wanted > 0.0 and error > wanted:
        reasons.append(f"the force ends {error:.4g} N off the wanted {wanted:.4g} N "
                       f"({_force_cause(setup)})")  # fmt: skip
    return reasons


#: Total variation of the commanded torque [N·m/s] above which a run warns of chatter, per
#: N·m of the drives' summed rating: 10 /s is the whole rating ten times a second (the
#: shipped scenarios: 0.006–0.21 /s; encoder noise of 1 mrad on the UR5 at 1 kHz: 46 /s).
CHATTER_RATE = 10.0
#: A finished run whose force ends further than this share of the wanted force from it warns
#: (the task's force was missed, even where the run is not implausible).
FORCE_MISS_SHARE = 0.2


def run_warnings(setup: RunSetup, record: RunRecord, metrics: dict) -> list[str]:
    """What a user should look at in a finished run that is not implausible for it: a force
    peak above 1.25 × the largest wanted force + 1 N (with its likely cause), drives at their
    limits, a mean f_n − f_nd over the last 10 % where a force is wanted (not over a planned
    gap; as ``force_final_bias`` otherwise) more than :data:`FORCE_MISS_SHARE` of the wanted
    force off (not the paper's generator's designed residual), a chattering torque
    (:data:`CHATTER_RATE`); :func:`adcc.report.compute_report` adds the parts' own
    (:meth:`adcc.parts.Part.compute_warnings`: estimates on their bounds, a damped
    pseudo-inverse, the Python dynamics). ``metrics.json`` keeps them (``warnings``),
    ``adcc run`` prints them, a sweep's or a comparison's row carries them in its message.

    Args:
        setup: The run's :class:`~adcc.scenario.RunSetup`.
        record: Its :class:`~adcc.sim.record.RunRecord` (status ``ok``).
        metrics: Its metrics, the controller's own included.
    """
    out: list[str] = []
    if record.t.size < 2:
        return out
    wanted = float(np.max(record.f_nd)) if record.f_nd.size else 0.0
    peak = float(metrics.get("force_peak", 0.0))
    approach = float(record.info.get("approach_time", 0.0))
    if peak > 1.25 * wanted + 1.0:
        k = int(np.argmax(record.f_n))
        first = record.t[k] < approach + 0.5
        recontact = metrics.get("contact_losses", 0) > 0 and peak == metrics.get(
            "recontact_force_peak"
        )
        remedy = (
            "a slower task.approach" if approach > 0.0 else "a task.approach from above the surface"
        )
        kind = setup.scenario.controller.type
        servo = BUMPLESS in setup.controller.tags  # can start bumpless
        how = ""
        if getattr(setup.scenario.controller, "start", None) == "zero" and servo:
            remedy += ", or controller.start: bumpless"
        elif not servo and getattr(setup.controller, "model_name", None) == "nominal":
            how = (f"{kind} starts from its own torque, computed with its nominal model, "
                   "and the arm sags onto the surface; ")  # fmt: skip
            remedy += ", or controller.model: exact to see the model's share"
        cause = (
            f"a hard first contact: {how}try {remedy}"
            if first
            else "a re-contact after contact was lost: a gap or a wanted zero force"
            if recontact
            else "the controller does not hold the wanted force, or the load changed"
        )
        out.append(
            f"the normal force peaked at {peak:.4g} N at t = {record.t[k]:.3f} s, above 1.25 × "
            f"the largest wanted force ({wanted:.4g} N) + 1 N ({cause})"
        )
    if metrics.get("saturation_time", 0.0) > 0.0:
        out.append(
            f"the drives' torque limits were reached for {metrics['saturation_time']:.3g} s "
            f"(max commanded torque {metrics['max_torque']:.4g} N·m); the plant received the "
            "limited torque"
        )
    tail = final_window(record.t.size)
    wanted_here = ~planned_no_contact(record)[tail]  # not over a gap, a force wanted
    if wanted_here.any():
        f_nd = record.f_nd[tail][wanted_here]
        bias = float(np.mean(record.f_n[tail][wanted_here] - f_nd))
        final = float(np.mean(f_nd))
        designed = metrics.get("force_residual_predicted")  # the paper's generator: by design
        by_design = designed is not None and abs(abs(bias) - designed) <= 0.25 * designed
        error = float(metrics.get("force_final_error", 0.0))
        if FORCE_MISS_SHARE * final < abs(bias) and not by_design and error <= final:
            out.append(  # (an error above the wanted force is implausible: not repeated)
                f"the force ends {abs(bias):.4g} N ({100.0 * abs(bias) / final:.0f} %) "
                f"{'below' if bias < 0.0 else 'above'} the wanted {final:.4g} N on average "
                f"where a force is wanted: the task's force was missed ({_force_cause(setup)})"
            )
    rated = np.asarray(setup.robot.rated_torque, dtype=float)
    variation = float(metrics.get("torque_variation", 0.0))
    if variation > CHATTER_RATE * float(np.sum(rated)):
        out.append(
            f"the commanded torque chatters: its total variation is {variation:.4g} N·m/s, "
            f"{variation / float(np.sum(rated)):.3g} times the drives' summed rating per second "
            f"(largest |τ_i| / rating {metrics.get('max_torque_ratio', float('nan')):.2g}): "
            "noisy or quantized joint measurements through the servos' gains "
            "(sensors.encoders: noise_std, resolution, velocity), or gains too high for the "
            "control rate"
        )
    return out

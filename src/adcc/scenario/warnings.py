"""What in a valid scenario is likely not what the user meant: the warnings that ``adcc
validate`` and ``adcc run`` print before a run (and ``metrics.json`` keeps)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc.parts import READS_FORCE_SENSOR
from adcc.planning.generator import GeneratorSpec
from adcc.surfaces.charts import chart_points
from adcc.surfaces.stiffness import _region_mask

if TYPE_CHECKING:
    from adcc.scenario.build import RunSetup

__all__ = ["input_warnings"]


def input_warnings(setup: RunSetup) -> list[str]:
    """What in a valid scenario is likely not what the user meant (one line each, field first).

    * a force sensor whose bias and noise (|bias| + 3σ) reach the no-contact threshold of a
      part that reads the force (``controller.contact_force`` of the force loops,
      ``controller.generator.contact_force`` with unknown stiffness): a lost contact is not
      seen, and the loop winds up into a gap (docs/controllers.md);
    * force sensor settings in a run where nothing reads the force sensor (known stiffness
      and a controller without a force loop: they change nothing);
    * a force sensor delay as long as the run, approach included (no reading ever arrives);
    * a force dropout that runs past the end of the run;
    * a gap (or an extent) that the planned path never crosses (a unit slip, cm for m);
    * a payload (``robot.payload``, ``plant.payload_changes``) above the arm's rated payload
      (:attr:`Robot.rated_payload`, the maker's datasheet): the run goes on (an overload
      study); its drives may reach their rated torque.
    """
    scn = setup.scenario
    out: list[str] = []
    rated = getattr(setup.robot, "rated_payload", None)
    if rated is not None:
        loads = [("robot.payload", scn.robot.payload)]
        loads += [(f"plant.payload_changes.{k}.payload", c.payload)
                  for k, c in enumerate(scn.plant.payload_changes)]  # fmt: skip
        for field, mass in loads:
            if mass > rated:
                out.append(f"{field}: {mass:g} kg is above the {setup.robot.name}'s rated "
                           f"payload of {rated:g} kg (the maker's datasheet): the arm is not "
                           "made to carry it (its drives may reach their rated "
                           "torque)")  # fmt: skip
    fs = scn.sensors.force
    floor = abs(fs.bias) + 3.0 * fs.noise_std
    readers = []
    if READS_FORCE_SENSOR in setup.controller.tags:
        readers.append(("controller.contact_force", scn.controller.contact_force))
    if scn.controller.stiffness == "unknown":
        gen = scn.controller.generator or GeneratorSpec()
        readers.append(("controller.generator.contact_force", gen.contact_force))
    for field, threshold in readers:
        if floor >= threshold:
            out.append(f"sensors.force: |bias| + 3·noise_std = {floor:.3g} N reaches {field} = "
                       f"{threshold:.3g} N: a lost contact would not be seen (raise {field} "
                       "above the sensor's bias and noise)")  # fmt: skip
    force_set = sorted(fs.model_dump(exclude_defaults=True))
    if force_set and not readers and not scn.faults.force_dropout:
        out.append(f"sensors.force: {', '.join(force_set)} set, but nothing in this run reads "
                   f"the force sensor (controller {scn.controller.type} with known stiffness "
                   "plans the force through k_f): they change nothing")  # fmt: skip
    rate = float(scn.simulation.control_rate)
    if fs.delay_steps / rate >= setup.duration:  # the run: the approach and the task
        out.append(f"sensors.force.delay_steps: {fs.delay_steps} samples = "
                   f"{fs.delay_steps / rate:.4g} s, as long as the run's "
                   f"{setup.duration:.4g} s: no reading ever arrives (a delay in "
                   "ms?)")  # fmt: skip
    for k, d in enumerate(scn.faults.force_dropout):
        if d.start + d.duration > scn.task.duration + 1e-12:
            out.append(f"faults.force_dropout.{k}: ends at {d.start + d.duration:.4g} s, after "
                       f"the task's {scn.task.duration:.4g} s (a duration in ms?)")  # fmt: skip
    regions = getattr(setup.contact, "regions", None)
    if regions is not None and (regions.gaps or regions.extent is not None):
        ci = [int(i) for i in np.atleast_1d(setup.coordinate_index)]
        period = setup.surface.chart_period()
        t = np.linspace(0.0, scn.task.duration, 501)
        full = chart_points(setup.path.compute_array(t), ci, [float(period[i]) for i in ci])
        for k, g in enumerate(regions.gaps):
            if not _region_mask(g, full, closed=False).any():
                out.append(f"surface.gaps.{k}: the planned path never crosses this gap "
                           "(surface coordinates are in m)")  # fmt: skip
        if regions.extent is not None and not _region_mask(regions.extent, full, True).any():
            out.append("surface.extent: the planned path is never on the surface (surface "
                       "coordinates are in m)")  # fmt: skip
    return out

"""Building the sensors of a run: ``sensors`` (the force sensor, its rate, the encoders) and
``faults`` (injected faults and the input guard)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adcc.exceptions import ConfigError
from adcc.sensors import ForceSensor
from adcc.sensors.encoders import Encoders
from adcc.sensors.guard import EncoderGlitch, ForceDropout, Guard, fault_table
from adcc.sensors.suite import SensorSuite

if TYPE_CHECKING:
    from adcc.scenario.schema import Scenario

__all__ = ["build_sensors"]


def build_guard(
    scn: Scenario, n: int, encoders: Encoders, velocity_limit: np.ndarray | None
) -> Guard:
    """The input guard of ``faults.guard``: its speed bound (default the arm's joint speed
    limits, ``velocity_limit``) and whether it checks the encoders (``auto``: with non-ideal
    encoders or an encoder fault)."""
    faults = scn.faults
    gs = faults.guard
    speed = velocity_limit if gs.max_joint_speed is None else gs.max_joint_speed
    if speed is None:
        speed = np.full(n, np.inf)
    if np.ndim(speed) == 1 and np.size(speed) != n:
        raise ConfigError("faults.guard.max_joint_speed", gs.max_joint_speed,
                          f"one number or a list of {n} speeds [rad/s]")  # fmt: skip
    speed = np.broadcast_to(np.asarray(speed, dtype=float), (n,))
    speed = np.where(np.isfinite(speed) & (speed > 0), speed, 100.0)  # no limit: the runaway's
    check = gs.encoder_check == "on" or (
        gs.encoder_check == "auto" and (not encoders.ideal or bool(faults.encoder_glitch))
    )
    guard = Guard(enabled=gs.enabled, encoder_check=check, max_joint_speed=speed,
                  stale_after=gs.stale_after, resync_after=gs.resync_after)  # fmt: skip
    return guard


def build_sensors(
    scn: Scenario,
    n: int,
    duration: float,
    velocity_limit: np.ndarray | None = None,
    rng: np.random.Generator | None = None,
) -> SensorSuite:
    """The sensor suite of a scenario: ``sensors`` (force sensor, its rate, the encoders) and
    ``faults`` (the injected faults and the input guard).

    Args:
        scn: The scenario.
        n: The arm's joints.
        duration: The run's length [s] (the approach and the task).
        velocity_limit: The arm's joint speed limits (n,) [rad/s], the guard's default
            ``max_joint_speed``; None: not known yet (the scenario's validation builds the
            suite to check it, before the arm is).
        rng: The run's seeded generator (the force sensor's noise); None: a throwaway one.

    The encoders draw their noise from their own generator, seeded from the scenario's seed
    (``default_rng([seed, 1])``), so adding encoder noise leaves the force noise unchanged.

    Raises:
        ConfigError: a field of ``sensors`` or ``faults`` that this arm or run cannot take
            (a list of the wrong length, a force rate that does not divide the control rate, a
            fault outside the run or on a joint the arm has not, non-ideal sensors or faults
            in continuous mode).
    """
    sim = scn.simulation
    dt = 1.0 / sim.control_rate
    spec = scn.sensors
    enc = spec.encoders
    filters = [("sensors.encoders.velocity_cutoff_hz", enc.velocity_cutoff_hz)]
    if sim.mode == "sampled":  # continuous mode refuses a filtered force sensor (below)
        filters.append(("sensors.force.cutoff_hz", spec.force.cutoff_hz))
    for field, cutoff in filters:
        if cutoff is not None and cutoff >= 0.5 * sim.control_rate:
            raise ConfigError(field, cutoff,
                              f"a cut-off below half the control rate ({0.5 * sim.control_rate:g} "
                              "Hz)", hint="a filter sampled at the control rate cannot pass "
                              "more; a cut-off in rad/s?")  # fmt: skip
    force_sensor = ForceSensor(
        **spec.force.model_dump(exclude={"rate"}),
        rng=np.random.default_rng(scn.seed) if rng is None else rng,
    )
    if sim.mode == "continuous" and not force_sensor.ideal:
        raise ConfigError(
            "sensors.force", spec.force.model_dump(exclude_unset=True),
            "an ideal sensor in continuous mode",
            hint="noise, bias, filter and delay are sampled-mode effects",
        )  # fmt: skip
    encoders = Encoders(n, enc.resolution, enc.noise_std, enc.velocity, enc.velocity_cutoff_hz,
                        rng=np.random.default_rng([scn.seed, 1]))  # fmt: skip
    faults = scn.faults
    table = fault_table(
        n, duration, dt,
        [ForceDropout(d.start, d.duration, d.reading) for d in faults.force_dropout],
        [EncoderGlitch(g.time, g.joint, g.jump) for g in faults.encoder_glitch],
    )  # fmt: skip
    guard = build_guard(scn, n, encoders, velocity_limit)
    suite = SensorSuite(n, force_sensor, encoders, dt=dt, force_rate=spec.force.rate,
                        faults=table, guard=guard)  # fmt: skip
    if sim.mode == "continuous" and not suite.ideal:
        raise ConfigError(
            "sensors" if table.size == 0 else "faults",
            spec.model_dump(exclude_unset=True) if table.size == 0
            else faults.model_dump(exclude_unset=True),
            "ideal sensors and no faults in continuous mode",
            hint="quantization, noise, differencing, sensor rates and faults are sampled-mode "
            "effects",
        )  # fmt: skip
    return suite

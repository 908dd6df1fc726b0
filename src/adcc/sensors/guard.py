"""Faults of the sensors and the input guard between the sensed Observation and the controller.

**Faults** (scenario section ``faults``), injected into what the sensors report, at control
samples fixed before the run:

* a force sensor dropout from ``start`` [s] for ``duration`` [s]: the readings are NaN
  (``reading: nan``: the sensor sends invalid data) or frozen at the last sample it delivered
  (``reading: frozen``: it stops updating, its sample counter stands still);
* an encoder glitch at ``time`` [s]: one sample of joint ``joint`` (0-based) jumps by ``jump``
  [rad].

**The guard** (``faults.guard``) runs in the sensor suite's compiled law, after the sensors and
before the reference source and the controller, the same for every controller:

* an input that is not finite is replaced by its last good value;
* a joint position further than ``v_max,i T`` (+ a noise margin) from the one predicted from the
  last accepted sample (q + T q̇) is rejected: no joint can move that much in one period
  (``v_max``: ``max_joint_speed``, default the URDF's velocity limits); the prediction is used
  instead, and after ``resync_after`` rejections in a row the reading is accepted (a real step
  of the encoder's zero, not a glitch);
* the force is stale when the sensor delivered no new sample for longer than ``stale_after``
  [s] (default three of its periods).

While an input is flagged the reference source and the controller run on the held Observation
with their states frozen (the loop restores both states after the step: no adaptation, no
integration, no observer or filter update, the generator's depth and the online planner's q_d
held), as the paper's servo already holds its estimates while its drive saturates (conditional
integration). τ is the law's torque at the held inputs and frozen estimates: a position servo
on a held reference with its last force correction, which holds the arm safely through a short
dropout; holding the last torque instead would drop the position feedback too, and letting the
generator integrate the force error against a held force winds its depth up (measured: a 0.2 s
dropout during the force ramp, 9.7 N of overshoot on a 10 N goal, against 2.1 N with the
freeze). The price of the freeze: the online planner's path stands still while the force is
unknown and catches up afterwards (its K_c feedback). Each flagged stretch is an event of
:func:`fault_events` (``events.json``).

The flags are recorded per sample in the suite's signal ``sensor.flags`` (a bit mask,
:data:`FLAGS`) and ``sensor.rejected`` (per joint: 1 rejected, 2 re-synchronized).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, StrictBool, ValidationInfo, field_validator

from adcc.exceptions import ConfigError
from adcc.spec import Spec, joints, per_joint_length, refuse

#: Bits of ``sensor.flags``: what the guard found at a sample, and what it did.
FORCE_NONFINITE = 1
FORCE_STALE = 2
ENCODER_REJECTED = 4
ENCODER_RESYNC = 8
INPUT_NONFINITE = 16
#: The flags during which the controller runs on held inputs with its state frozen.
HOLD_MASK = FORCE_NONFINITE | FORCE_STALE | ENCODER_REJECTED | INPUT_NONFINITE

#: Event kind, sensor and action of each flag (``events.json``).
FLAGS = {
    FORCE_NONFINITE: ("force_nonfinite", "force",
                      "held the last good force; controller state frozen"),
    FORCE_STALE: ("force_stale", "force",
                  "force reading kept (no newer one); controller state frozen"),
    ENCODER_REJECTED: ("encoder_rejected", "encoder",
                       "position replaced by the prediction q + T q̇; controller state frozen"),
    ENCODER_RESYNC: ("encoder_resync", "encoder",
                     "reading accepted after repeated rejections (re-synchronized)"),
    INPUT_NONFINITE: ("input_nonfinite", "observation",
                      "held the last good value; controller state frozen"),
}  # fmt: skip

#: Fault kinds of the kernel's fault table.
FAULT_FORCE_NAN = 1.0
FAULT_FORCE_FROZEN = 2.0
FAULT_ENCODER_JUMP = 3.0
#: Floats per entry of the fault table: kind, first sample, end sample (excluded), joint, jump.
FAULT_ROW = 5


class ForceDropoutSpec(Spec):
    """One entry of ``faults.force_dropout``: from ``start`` [s] for ``duration`` [s] the force
    sensor reads NaN (``reading: nan``) or stays frozen (``reading: frozen``)."""

    #: Run time [s] at which the dropout starts (inside the run, approach included).
    start: float = Field(gt=0.0)
    #: How long it lasts [s].
    duration: float = Field(gt=0.0)
    #: ``nan``: the sensor sends invalid data; ``frozen``: it stops updating (its last sample
    #: stays).
    reading: Literal["nan", "frozen"] = "nan"


class EncoderGlitchSpec(Spec):
    """One entry of ``faults.encoder_glitch``: at ``time`` [s] one sample of joint ``joint``
    (0-based) reads ``jump`` [rad] off."""

    #: Run time [s] of the glitching sample (inside the run, approach included).
    time: float = Field(gt=0.0)
    #: The joint whose encoder glitches (0-based).
    joint: int = Field(ge=0)
    #: How far [rad] that one sample reads off.
    jump: float

    @field_validator("joint")
    @classmethod
    def _a_joint(cls, value, info: ValidationInfo):
        n = joints(info)
        if n is not None and value >= n:
            raise refuse(f"a joint of the arm, 0 to {n - 1}")
        return value


_Speed = Annotated[float, Field(gt=0.0)]


class GuardSpec(Spec):
    """``faults.guard``: the input guard between the sensors and the controller.

    ``encoder_check``: reject impossible joint-position jumps: ``auto`` (on when the encoders
    are not ideal or a glitch is configured: an ideal encoder cannot glitch), ``on``, ``off``;
    ``max_joint_speed`` [rad/s] (null: the URDF's velocity limits); ``stale_after`` [s] (null:
    three force sensor periods); ``resync_after`` [samples].
    """

    #: false: no checks (a NaN reaches the controller, which stops the run).
    enabled: StrictBool = True
    #: Reject impossible joint-position jumps: ``auto`` (on when the encoders are not ideal or a
    #: glitch is configured), ``on``, ``off``.
    encoder_check: Literal["auto", "on", "off"] = "auto"
    #: v_max,i [rad/s]: a position further than v_max,i T (+ a noise margin) from q + T q̇ is
    #: rejected; one number or one per joint; null: the URDF's velocity limits.
    max_joint_speed: list[_Speed] | _Speed | None = None
    #: Age [s] beyond which a force with no newer sample is stale; null: three force sensor periods.
    stale_after: float | None = Field(None, gt=0.0)
    #: Rejections in a row [samples] after which a joint's reading is accepted (a real step of the
    #: encoder's zero).
    resync_after: int = Field(5, ge=1)

    @field_validator("max_joint_speed")
    @classmethod
    def _per_joint(cls, value, info: ValidationInfo):
        why = per_joint_length(value, joints(info), "speeds [rad/s]")
        if why:
            raise refuse(why)
        return value


class FaultsSpec(Spec):
    """``faults``: sensor faults injected into a run, and the guard that handles them."""

    #: Force sensor dropouts (default: none).
    force_dropout: list[ForceDropoutSpec] = Field(default_factory=list)
    #: One-sample encoder glitches (default: none).
    encoder_glitch: list[EncoderGlitchSpec] = Field(default_factory=list)
    #: The input guard between the sensors and the controller.
    guard: GuardSpec = GuardSpec()


@dataclass(frozen=True)
class ForceDropout:
    """The force sensor reads NaN (``reading="nan"``) or stays frozen (``"frozen"``) from
    ``start`` [s] for ``duration`` [s]."""

    start: float
    duration: float
    reading: str = "nan"


@dataclass(frozen=True)
class EncoderGlitch:
    """One sample of joint ``joint`` at ``time`` [s] reads ``jump`` [rad] off."""

    time: float
    joint: int
    jump: float


@dataclass(frozen=True)
class Guard:
    """The input guard's settings.

    Attributes:
        enabled: False: no checks (a NaN reaches the controller, which stops the run).
        encoder_check: Check joint positions for jumps (the non-finite check is always on).
        max_joint_speed: (n,) speeds [rad/s] no joint can exceed.
        stale_after: Age [s] beyond which the force is stale (None: three sensor periods).
        resync_after: Rejections in a row after which a joint's reading is accepted.
    """

    enabled: bool = True
    encoder_check: bool = False
    max_joint_speed: np.ndarray | None = None
    stale_after: float | None = None
    resync_after: int = 5


def fault_table(
    n: int,
    duration: float,
    dt: float,
    dropouts: Sequence[ForceDropout] = (),
    glitches: Sequence[EncoderGlitch] = (),
) -> np.ndarray:
    """The faults as rows [kind, first sample, end sample, joint, jump] of the kernel.

    Args:
        n: Number of joints.
        duration: Length of the run [s].
        dt: Control period [s].
        dropouts: :class:`ForceDropout` entries (``faults.force_dropout``).
        glitches: :class:`EncoderGlitch` entries (``faults.encoder_glitch``).

    Raises:
        ConfigError: a time outside the run, a duration <= 0, an unknown reading, a joint
            index outside 0 … n−1, a non-finite jump.
    """
    rows = []
    for k, d in enumerate(dropouts):
        field = f"faults.force_dropout.{k}"
        if not (math.isfinite(d.start) and 0.0 < d.start < duration):
            raise ConfigError(f"{field}.start", d.start,
                              f"a time inside the run, 0 < t < {duration:g} s")  # fmt: skip
        if not (math.isfinite(d.duration) and d.duration > 0.0):
            raise ConfigError(f"{field}.duration", d.duration, "a duration > 0 [s]")
        if d.reading not in ("nan", "frozen"):
            raise ConfigError(f"{field}.reading", d.reading, "'nan' or 'frozen'")
        k0 = round(d.start / dt)
        k1 = max(k0 + 1, round((d.start + d.duration) / dt))
        kind = FAULT_FORCE_NAN if d.reading == "nan" else FAULT_FORCE_FROZEN
        rows.append([kind, k0, k1, -1.0, 0.0])
    for k, g in enumerate(glitches):
        field = f"faults.encoder_glitch.{k}"
        if not (math.isfinite(g.time) and 0.0 < g.time < duration):
            raise ConfigError(f"{field}.time", g.time,
                              f"a time inside the run, 0 < t < {duration:g} s")  # fmt: skip
        if isinstance(g.joint, bool) or not isinstance(g.joint, int | np.integer) or not (
                0 <= g.joint < n):  # fmt: skip
            raise ConfigError(f"{field}.joint", g.joint, f"a joint index 0 … {n - 1}")
        if not math.isfinite(g.jump):
            raise ConfigError(f"{field}.jump", g.jump, "a finite angle [rad]")
        k0 = max(1, round(g.time / dt))
        rows.append([FAULT_ENCODER_JUMP, k0, k0 + 1, float(g.joint), float(g.jump)])
    return np.array(rows, dtype=float).reshape(-1, FAULT_ROW)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, end) index pairs of the stretches where ``mask`` is True."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(d[0::2].tolist(), d[1::2].tolist(), strict=True))


def fault_events(
    t: np.ndarray,
    flags: np.ndarray,
    rejected: np.ndarray | None = None,
    joint_names: Sequence[str] | None = None,
) -> list[dict]:
    """The events of a run from the guard's recorded flags, in time order.

    Each stretch of consecutive samples with one flag set is one event: ``time`` [s] (its first
    sample), ``kind``, ``sensor``, ``joint`` (encoder events: index and name), ``duration`` [s]
    (samples × T), ``samples`` and the ``action`` taken.

    Args:
        t: (N,) sample times [s].
        flags: (N,) the ``sensor.flags`` bit masks.
        rejected: (N, n) ``sensor.rejected`` (1 rejected, 2 re-synchronized), for per-joint
            encoder events.
        joint_names: Names of the joints (optional).
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return []
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    bits = np.asarray(flags, dtype=float).astype(np.int64)
    events = []
    for bit, (kind, sensor, action) in FLAGS.items():
        if bit in (ENCODER_REJECTED, ENCODER_RESYNC) and rejected is not None:
            code = 1.0 if bit == ENCODER_REJECTED else 2.0
            for i in range(rejected.shape[1]):
                for a, b in _runs(rejected[:, i] == code):
                    ev = {"time": float(t[a]), "kind": kind, "sensor": sensor, "joint": i}
                    if joint_names is not None:
                        ev["joint_name"] = str(joint_names[i])
                    ev.update(duration=(b - a) * dt, samples=b - a, action=action)
                    events.append(ev)
            continue
        for a, b in _runs((bits & bit) != 0):
            events.append({"time": float(t[a]), "kind": kind, "sensor": sensor,
                           "duration": (b - a) * dt, "samples": b - a,
                           "action": action})  # fmt: skip
    events.sort(key=lambda e: (e["time"], e["kind"]))
    return events

"""What the controller's sensors report: the Observation as sensed (signature SENSE).

One compiled law, :func:`sense`, per control sample k, in this order:

1. **joint encoders** (:mod:`adcc.sensors.encoders`): quantized, noisy positions, and the
   glitches of ``faults.encoder_glitch`` added;
2. **the guard on the positions** (:mod:`adcc.sensors.guard`): a non-finite position, or one
   further from the prediction q_good + T q̇_good than a joint can move in one period, is
   replaced by the prediction (re-synchronized after ``resync_after`` rejections in a row);
3. **velocities**: the true q̇, or the differenced accepted positions through the optional
   low-pass filter;
4. **the tool force sensor** (:class:`~adcc.sensors.force_sensor.ForceSensor`: bias, noise,
   low-pass, delay, at the control rate), sampled and held at the sensor's own rate (a new
   reading every m = control_rate / rate samples; a counter of delivered readings), with the
   dropouts of ``faults.force_dropout`` (NaN readings, or frozen ones: nothing new delivered);
   the measured force vector keeps the true direction (the surface normal without contact);
5. **the guard on the rest**: a non-finite value is replaced by the last good one; the force
   is stale when no new reading came for more than ``stale_after``.

The law returns :data:`SENSE_HELD` (-1) when an input was flagged (the loop then freezes the
controller's state for that step, :mod:`adcc.sim.loop`), 0 otherwise, 7 if the very first
sample is not finite (nothing to hold). The other fields of the Observation (surface frame,
x_c, δ, p, τ_m) are the engine's, from the true state.

Noise is drawn before the run from seeded generators: one standard normal per control sample
for the force sensor (the scenario's generator) and one per joint and sample for the encoders
(their own generator, seeded from the scenario's seed).

Signals: ``f_n`` (the force the controller reads [N]), ``flags`` (bit mask of
:data:`adcc.sensors.guard.FLAGS`), ``rejected`` (n: 1 rejected, 2 re-synchronized; with the
encoder check on or encoder glitches) and, with non-ideal encoders or encoder glitches, ``q``
and ``qdot`` as the controller reads them (a run with ideal sensors records two floats per
sample more than before).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from adcc._jit import jit, kernel, view
from adcc.exceptions import ConfigError
from adcc.parts import Overlay, Part
from adcc.sensors.encoders import Encoders, EncodersSpec, encoder_position, encoder_velocity
from adcc.sensors.force_sensor import (
    SENSOR_N_PARAMS,
    ForceSensor,
    ForceSensorSpec,
    force_sensor_measure,
)
from adcc.sensors.guard import (
    ENCODER_REJECTED,
    ENCODER_RESYNC,
    FAULT_ENCODER_JUMP,
    FAULT_FORCE_FROZEN,
    FAULT_FORCE_NAN,
    FAULT_ROW,
    FORCE_NONFINITE,
    FORCE_STALE,
    HOLD_MASK,
    INPUT_NONFINITE,
    Guard,
    fault_events,
)
from adcc.signatures import SENSE, SENSE_HELD
from adcc.spec import Spec
from adcc.types import obs_fn, obs_force, obs_frame, observation_size

if TYPE_CHECKING:
    from adcc.sim.record import RunRecord

# -- parameter header (the offsets of the sections follow) ---------------------------------------
_P_N, _P_RATIO, _P_DIFF, _P_CUTOFF, _P_GUARD, _P_CHECK_Q, _P_STALE, _P_RESYNC = range(8)
_P_NFAULTS, _P_FORCE, _P_ENC, _P_FAULTS, _P_SIG_REJ, _P_SIG_Q = range(8, 14)
_HEADER = 14
# -- state: scalars, then per-joint vectors, the last good Observation, the force sensor's state
_S_K, _S_COUNT, _S_HELD, _S_LAST_NEW, _S_STARTED = range(5)
_S_BASE = 8


#: What the helpers of :func:`sense` return when the first sample is not finite (the run
#: cannot start: SENSE's code 7).
_NO_START = -1


@jit
def _sense_encoders(p, s, obs_true, noise, dt, obs, sig, k, first):
    """The encoders' q, q̇ into ``obs``, through the guard on the positions; the flags set, or
    :data:`_NO_START`."""
    n = int(p[_P_N])
    differenced = p[_P_DIFF] > 0.0
    cutoff = p[_P_CUTOFF]
    guard = p[_P_GUARD] > 0.0
    check_q = p[_P_CHECK_Q] > 0.0
    n_faults = int(p[_P_NFAULTS])
    pe = int(p[_P_ENC])
    pz = int(p[_P_FAULTS])
    sig_rej = int(p[_P_SIG_REJ])  # offset of ``rejected`` in sig (-1: not recorded)
    s_prev, s_y, s_qg, s_vg, s_rej = _S_BASE, _S_BASE + n, _S_BASE + 2 * n, _S_BASE + 3 * n, (
        _S_BASE + 4 * n)  # fmt: skip
    flags = 0
    for i in range(n):
        w = noise[1 + i] if noise.size > 1 + i else 0.0  # no column: no encoder noise
        qi = encoder_position(obs_true[1 + i], w, p[pe + n + i], p[pe + i])
        for f in range(n_faults):
            row = pz + FAULT_ROW * f
            if (p[row] == FAULT_ENCODER_JUMP and int(p[row + 3]) == i and p[row + 1] <= k
                    and k < p[row + 2]):  # fmt: skip
                qi += p[row + 4]
        rej = 0.0
        if first:
            if guard and not np.isfinite(qi):
                return _NO_START
        else:
            pred = s[s_qg + i] + dt * s[s_vg + i]
            bad = not np.isfinite(qi)
            if guard and (bad or (check_q and abs(qi - pred) > p[pe + 2 * n + i])):
                s[s_rej + i] += 1.0
                if not bad and s[s_rej + i] > p[_P_RESYNC]:
                    s[s_prev + i] = qi - dt * s[s_vg + i]  # no velocity spike at the step
                    s[s_rej + i] = 0.0
                    rej = 2.0
                    flags |= ENCODER_RESYNC
                else:
                    qi = pred
                    rej = 1.0
                    flags |= ENCODER_REJECTED
            else:
                s[s_rej + i] = 0.0
        if differenced:
            vi = encoder_velocity(qi, s[s_prev + i], s[s_y + i], first, cutoff, dt)
            s[s_y + i] = vi
        else:
            vi = obs_true[1 + n + i]
            if guard and not np.isfinite(vi) and not first:
                vi = s[s_vg + i]
                flags |= INPUT_NONFINITE
        obs[1 + i] = qi
        obs[1 + n + i] = vi
        s[s_prev + i] = qi
        s[s_qg + i] = qi
        s[s_vg + i] = vi
        if sig_rej >= 0:
            sig[sig_rej + i] = rej
    return flags


@jit
def _sense_force(p, s, obs_true, noise, dt, obs, k):
    """The force sensor at its rate, with its dropouts, into ``obs`` (f_n and the vector f)."""
    n = int(p[_P_N])
    ratio = int(p[_P_RATIO])
    n_faults = int(p[_P_NFAULTS])
    pf = int(p[_P_FORCE])
    pz = int(p[_P_FAULTS])
    s_force = _S_BASE + 5 * n + observation_size(n)
    kf = obs_fn(n)
    f_true = obs_true[kf]
    f_m = force_sensor_measure(view(p, pf, pf + SENSOR_N_PARAMS), view(s, s_force, s.size), f_true,
                               noise[0], dt)  # fmt: skip
    frozen = False
    invalid = False
    for f in range(n_faults):
        row = pz + FAULT_ROW * f
        if p[row + 1] <= k and k < p[row + 2]:
            if p[row] == FAULT_FORCE_NAN:
                invalid = True
            elif p[row] == FAULT_FORCE_FROZEN:
                frozen = True
    if not frozen and k % ratio == 0:
        s[_S_HELD] = f_m
        s[_S_COUNT] += 1.0
        s[_S_LAST_NEW] = k
    f_out = math.nan if invalid else s[_S_HELD]
    obs[kf] = f_out
    j = obs_force(n)
    if f_true > 0.0:
        scale = f_out / f_true
        for a in range(3):
            obs[j + a] = obs_true[j + a] * scale
    else:
        r = obs_frame(n)
        for a in range(3):
            obs[j + a] = f_out * obs_true[r + 3 * a + 2]  # column n_out of the row-major frame


@jit
def _guard_rest(p, s, obs, k, first, flags):
    """The guard on the force and on the rest of ``obs``: what is not finite is held at the
    last good Observation; the flags set, or :data:`_NO_START`."""
    n = int(p[_P_N])
    s_obs = _S_BASE + 5 * n
    kf = obs_fn(n)
    j = obs_force(n)
    size = obs.size
    if not np.isfinite(obs[kf]):
        if first:
            return _NO_START
        for a in range(3):
            obs[j + a] = s[s_obs + j + a]
        obs[kf] = s[s_obs + kf]
        flags |= FORCE_NONFINITE
    if k - s[_S_LAST_NEW] > p[_P_STALE]:
        flags |= FORCE_STALE
    for i in range(size):
        if not np.isfinite(obs[i]):
            if first:
                return _NO_START
            obs[i] = s[s_obs + i]
            flags |= INPUT_NONFINITE
    for i in range(size):
        s[s_obs + i] = obs[i]
    return flags


@kernel(SENSE)
def sense(
    p: np.ndarray,
    s: np.ndarray,
    obs_true: np.ndarray,
    noise: np.ndarray,
    dt: float,
    obs: np.ndarray,
    sig: np.ndarray,
) -> int:
    """The sensed Observation (signature SENSE); returns SENSE_HELD if an input was flagged."""
    n = int(p[_P_N])
    sig_q = int(p[_P_SIG_Q])  # offset of ``q`` (then ``qdot``) in sig (-1: not recorded)
    k = int(s[_S_K])
    first = s[_S_STARTED] == 0.0
    for i in range(obs_true.size):
        obs[i] = obs_true[i]
    flags = _sense_encoders(p, s, obs_true, noise, dt, obs, sig, k, first)
    if flags == _NO_START:
        return 7
    _sense_force(p, s, obs_true, noise, dt, obs, k)
    if p[_P_GUARD] > 0.0:
        flags = _guard_rest(p, s, obs, k, first, flags)
        if flags == _NO_START:
            return 7
    s[_S_K] = k + 1.0
    s[_S_STARTED] = 1.0
    kf = obs_fn(n)
    sig[0] = obs[kf]
    sig[1] = flags
    if sig_q >= 0:
        for i in range(n):
            sig[sig_q + i] = obs[1 + i]
            sig[sig_q + n + i] = obs[1 + n + i]
    if flags & HOLD_MASK:
        return SENSE_HELD
    return 0


class SensorsSpec(Spec):
    """``sensors``: what the controller measures: the tool force, the joint encoders."""

    #: The tool force sensor (default: ideal).
    force: ForceSensorSpec = ForceSensorSpec()
    #: The joint encoders (default: ideal).
    encoders: EncodersSpec = EncodersSpec()


class SensorSuite(Part):
    """The sensors of a run, as the loop uses them.

    Args:
        n: Number of joints.
        force: The tool force sensor (ideal if None).
        encoders: The joint encoders (ideal if None).
        dt: Control period [s] (the sensor rate, the fault times and the guard's thresholds are
            counted in its samples); needed for a force rate, faults or an encoder check.
        force_rate: The force sensor's rate [Hz] (None: the control rate); the control rate
            must be a whole multiple of it.
        faults: The fault table (:func:`adcc.sensors.guard.fault_table`), or None.
        guard: The input guard's settings (:class:`~adcc.sensors.guard.Guard`).
    """

    namespace = "sensor"
    signal_units: ClassVar[dict[str, str]] = {"f_n": "N", "flags": "-", "rejected": "-",
                                              "q": "rad", "qdot": "rad/s"}  # fmt: skip
    step_kernel = sense

    def __init__(self, n: int, force: ForceSensor | None = None,
                 encoders: Encoders | None = None, dt: float | None = None,
                 force_rate: float | None = None, faults: np.ndarray | None = None,
                 guard: Guard | None = None):  # fmt: skip
        self.n = int(n)
        self.force = force if force is not None else ForceSensor()
        self.encoders = encoders if encoders is not None else Encoders(self.n)
        self.guard = guard if guard is not None else Guard()
        self.faults = np.zeros((0, 5)) if faults is None else np.asarray(faults, float)
        self.ratio = 1
        if force_rate is not None:
            if dt is None:
                raise ConfigError("sensors.force.rate", force_rate, "null without a control rate")
            control = 1.0 / dt
            ratio = control / force_rate
            if not (math.isfinite(force_rate) and force_rate > 0 and ratio >= 1.0 - 1e-9
                    and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)):  # fmt: skip
                examples = f"{control:g}, {control / 2:g}, {control / 4:g}"
                raise ConfigError("sensors.force.rate", force_rate,
                                  f"a rate [Hz] that divides the control rate {control:g} Hz "
                                  f"(e.g. {examples})")  # fmt: skip
            self.ratio = round(ratio)
        self.force_rate = force_rate
        g = self.guard
        period = 1.0 if dt is None else float(dt)
        stale = 3.0 * self.ratio if g.stale_after is None else max(
            math.ceil(g.stale_after / period - 1e-9), self.ratio)  # fmt: skip
        speed = np.full(self.n, 100.0) if g.max_joint_speed is None else np.broadcast_to(
            np.asarray(g.max_joint_speed, float), (self.n,))  # fmt: skip
        enc = self.encoders
        # what a real move can differ from the prediction in one period: the speed limit, plus
        # noise (q_k − 2 q_{k−1} + q_{k−2} has 2.45 σ) and quantization (two steps either side)
        threshold = speed * period + 20.0 * enc.noise_std + 3.0 * enc.resolution
        header = np.zeros(_HEADER)
        header[_P_N] = self.n
        header[_P_RATIO] = self.ratio
        header[_P_DIFF] = 1.0 if enc.differenced else 0.0
        header[_P_CUTOFF] = enc.velocity_cutoff_hz or 0.0
        header[_P_GUARD] = 1.0 if g.enabled else 0.0
        header[_P_CHECK_Q] = 1.0 if g.encoder_check else 0.0
        header[_P_STALE] = stale
        header[_P_RESYNC] = g.resync_after
        header[_P_NFAULTS] = self.faults.shape[0]
        header[_P_FORCE] = _HEADER
        header[_P_ENC] = _HEADER + SENSOR_N_PARAMS
        header[_P_FAULTS] = _HEADER + SENSOR_N_PARAMS + 3 * self.n
        shapes = self.signal_shapes()
        offsets = np.cumsum([0] + [math.prod(v) for v in shapes.values()])
        where = dict(zip(shapes, offsets[:-1].tolist(), strict=True))
        header[_P_SIG_REJ] = where.get("rejected", -1)
        header[_P_SIG_Q] = where.get("q", -1)
        self.params = np.ascontiguousarray(
            np.concatenate([header, self.force.kernel_params(), enc.resolution, enc.noise_std,
                            threshold, self.faults.ravel()]), dtype=np.float64)  # fmt: skip
        self.reset()

    @property
    def ideal(self) -> bool:
        """True if every sensor reports the truth and no fault is injected."""
        return (self.force.ideal and self.encoders.ideal and self.ratio == 1
                and self.faults.shape[0] == 0)  # fmt: skip

    @property
    def stale_samples(self) -> int:
        """Control samples without a new force reading beyond which the force is stale."""
        return int(self.params[_P_STALE])

    @property
    def jump_threshold(self) -> np.ndarray:
        """(n,) the largest |q_k − (q_{k−1} + T q̇_{k−1})| [rad] the guard accepts."""
        pe = int(self.params[_P_ENC])
        return self.params[pe + 2 * self.n : pe + 3 * self.n].copy()

    def reset(self) -> None:
        """Sensor states back to the start; the noise streams restart."""
        self.force.reset()
        self.encoders.reset()
        size = _S_BASE + 5 * self.n + observation_size(self.n)
        self.state = np.ascontiguousarray(
            np.concatenate([np.zeros(size), self.force.kernel_state()]), dtype=np.float64
        )

    def draw_noise(self, n_samples: int) -> np.ndarray:
        """Standard normals for the run from the seeded generators: (n_samples, 1) for the
        force sensor (zeros without noise), then n columns for the encoders if they have
        noise."""
        f = self.force.draw_noise(n_samples).reshape(n_samples, 1)
        if not self.encoders.noise_std.any():
            return np.ascontiguousarray(f)  # the law reads no encoder column
        return np.ascontiguousarray(np.hstack([f, self.encoders.draw_noise(n_samples)]))

    def compute_overlays(self, record: RunRecord, metrics: dict) -> list[Overlay]:
        """The force the controller measured (``sensor.f_n``: bias, noise, filter) on
        ``force.png``, beside the true one: beneath it (its noise does not hide the true
        force), or thin and dashed over it with a noise-free sensor (and the legend says they
        are equal)."""
        measured = record.signal(f"{self.namespace}.f_n")
        if measured is None:
            return []
        if np.array_equal(measured, record.f_n):
            return [Overlay("force.png", "measured by the sensor:\nequal to $f_n$ (no noise)",
                            record.t, measured, "C1", lw=1.0, zorder=3.0,
                            dashes=(0, (3, 3)))]  # fmt: skip
        return [Overlay("force.png", "measured by the sensor\n(bias, noise, filter)", record.t,
                        measured, "C1", lw=0.7, zorder=1.5, alpha=0.85)]  # fmt: skip

    def compute_events(self, record: RunRecord) -> list[dict]:
        """The input guard's events of a run (``events.json``), from its recorded flags
        (:func:`adcc.sensors.guard.fault_events`)."""
        flags = record.signal(f"{self.namespace}.flags")
        if flags is None:
            return []
        return fault_events(record.t, flags, record.signal(f"{self.namespace}.rejected"),
                            record.info.get("joint_names"))  # fmt: skip

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        """``f_n`` [N] and ``flags``; ``rejected`` (n) with the encoder check or glitches;
        ``q``, ``qdot`` (n) with non-ideal encoders or glitches."""
        shapes: dict[str, tuple[int, ...]] = {"f_n": (), "flags": ()}
        glitches = bool((self.faults[:, 0] == FAULT_ENCODER_JUMP).any())
        if self.guard.encoder_check or glitches:
            shapes["rejected"] = (self.n,)
        if not self.encoders.ideal or glitches:
            shapes.update(q=(self.n,), qdot=(self.n,))
        return shapes

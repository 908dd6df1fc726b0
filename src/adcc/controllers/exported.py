"""``exported``: the C servos of ``adcc export --target c`` run in the simulator's loop.

``controller: {type: exported, from: DIR}`` compiles the sources of DIR (``adcc_servo.c``,
``adcc_params.c``, ``adcc_sil.c``) with the system's C compiler into a shared library, once per
content (cached beside numba's cache), and calls its ``adcc_sil_step`` from the compiled loop
through the function's address (:func:`adcc._jit.call_c4`): software in the loop, one C servo
per joint, each given only its own joint's q_i, q̇_i, q_d,i, q̇_d,i, τ_m,i and the period. The
parameters are the export's own table (what the drive would run), not the scenario's design.

Parameters ``p``: ``[n, step address, output address, words of a joint's parameters (pw),
words of its state (sw), the link delay d, the joints' parameter structs (n pw words, raw
bytes)]``; state: the joints' state structs (n sw words, raw bytes: floats in a ``float``
build), then with a link delay the queued torques (n d) and the queue's head. Signals per joint:
``status`` (the C step's bits: 1 saturated, 2 held input, 4 bad sample time), ``u``, ``z``,
``rho``, ``epsilon``, ``disturbance`` (the observer's d̂, 0 without one). Sampled mode only:
the C servo is a sampled law.
"""

from __future__ import annotations

import copy
import ctypes
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numba
import numpy as np
from pydantic import Field

from adcc._jit import address, call_c4, float_bits, inline, kernel, stack_empty
from adcc.controllers.controller import Controller, ControllerSpec
from adcc.controllers.registry import CONTROLLERS
from adcc.exceptions import (
    CompilerMissingError,
    ExportCompileError,
    ExportError,
    ExportMissingError,
)
from adcc.parts import BUMPLESS, FROM_FILES, PER_JOINT, PLANS_CONTACT
from adcc.signatures import CONTROL_OUTPUT, CONTROL_STEP
from adcc.types import obs_torque

if TYPE_CHECKING:
    from adcc.controllers.design import ControllerDesign
    from adcc.sim.record import RunRecord

#: The sources of an export that the simulator compiles, and the headers they include.
SOURCES = ("adcc_servo.c", "adcc_tune.c", "adcc_params.c", "adcc_sil.c")
HEADERS = ("adcc_servo.h", "adcc_tune.h", "adcc_params.h")
#: The compiler's flags: C99, no fused multiply-add (step-for-step agreement in double).
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared")
#: The C step's status bits.
SATURATED, HELD, BAD_DT = 1, 2, 4
#: The signals, in the order of the C step's output after τ (``status`` is its last entry).
SIGNAL_NAMES = ("status", "u", "z", "rho", "epsilon", "disturbance")
_OUT_INDEX = (6, 1, 2, 3, 4, 5)  # where each signal is in the C step's output
_P_HEAD = 6

#: The libraries loaded in this process, by path (kept loaded: the loop calls into them).
_LOADED: dict[str, ctypes.CDLL] = {}


@inline
def _inputs(inp, obs, ref, i, n, dt):
    """Joint i's own inputs [q, q̇, q_d, q̇_d, τ_m, dt, stale] for the C step."""
    inp[0] = obs[1 + i]
    inp[1] = obs[1 + n + i]
    inp[2] = ref[i]
    inp[3] = ref[n + i]
    inp[4] = obs[obs_torque(n) + i]
    inp[5] = dt
    inp[6] = 0.0


@inline
def _delayed(p, s, tau, n, sw):
    """The link delay (``link_delay`` d periods): τ out is the one computed d periods ago; the
    new τ joins the queue (state: n·sw joint words, then n·d queued torques, then the head)."""
    d = int(p[5])
    k0 = n * sw
    head = int(s[k0 + n * d])
    for i in range(n):
        slot = k0 + d * i + head
        old = s[slot]
        s[slot] = tau[i]
        tau[i] = old
    s[k0 + n * d] = float((head + 1) % d)


@inline
def _run(p, s, obs, ref, dt, tau, sig, which):
    """Every joint's C servo (``which``: 1 step, 2 output at the current state)."""
    n = int(p[0])
    fn = float_bits(p[which])
    pw = int(p[3])
    sw = int(p[4])
    inp = stack_empty(7)
    out = stack_empty(7)
    for i in range(n):
        _inputs(inp, obs, ref, i, n, dt)
        call_c4(fn, address(p, _P_HEAD + pw * i), address(s, sw * i), address(inp, 0),
                address(out, 0))  # fmt: skip
        tau[i] = out[0]
        if sig.size > 0:
            for k in range(6):
                sig[k * n + i] = out[_OUT_INDEX[k]]
    if which == 1 and p[5] > 0:
        _delayed(p, s, tau, n, sw)
    return 0


@kernel(CONTROL_STEP)
def exported_step(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    ref: np.ndarray,
    dt: float,
    tau: np.ndarray,
    sig: np.ndarray,
) -> int:
    """One period of the n C servos (signature CONTROL_STEP)."""
    return _run(p, s, obs, ref, dt, tau, sig, 1)


@kernel(CONTROL_OUTPUT)
def exported_output(
    p: np.ndarray, s: np.ndarray, obs: np.ndarray, ref: np.ndarray, tau: np.ndarray, sig: np.ndarray
) -> int:
    """The C servos' torque at their current state (signature CONTROL_OUTPUT)."""
    return _run(p, s, obs, ref, 0.0, tau, sig, 2)


class ExportedSpec(ControllerSpec):
    """``controller`` of ``exported``: the servos that ``adcc export --target c`` wrote."""

    #: The folder ``adcc export SCENARIO --target c --out DIR`` wrote (a relative path is taken
    #: from the current folder); its C sources are compiled at run time and run as the
    #: controller, one servo per joint.
    source: str = Field(alias="from", min_length=1)
    #: adcc_real of the compiled servos: ``double``, or ``float`` (-DADCC_FLOAT).
    precision: Literal["double", "float"] = "double"
    #: The C compiler to run (a name on PATH or a path); null: $CC, else cc.
    compiler: str | None = None
    #: Control periods between the computer that runs these servos and the drives (a servo
    #: run centrally, as a ros2_control controller): the torque computed from the sample at
    #: t_k is applied from t_k+d (the queue starts with the bumpless torque); 0: none (the
    #: servos on the drives). docs/hardware.md §4.
    link_delay: int = Field(0, ge=0, le=1000)


def _compiler(spec: ExportedSpec) -> str:
    name = spec.compiler or os.environ.get("CC") or "cc"
    found = shutil.which(name)
    if found is None:
        raise CompilerMissingError("controller.compiler", name, "a C compiler on PATH",
                                   hint="install cc (gcc or clang), or name one")  # fmt: skip
    return found


def compile_export(spec: ExportedSpec) -> Path:
    """The shared library of the export ``spec.source`` (compiled once per content, precision
    and compiler; cached beside numba's cache).

    Raises:
        ExportMissingError: ``controller.from`` is not an export's folder.
        CompilerMissingError: no compiler.
        ExportCompileError: the sources do not compile.
    """
    folder = Path(spec.source).expanduser()
    missing = [f for f in (*SOURCES, *HEADERS) if not (folder / f).is_file()]
    if missing:
        what = "no such folder" if not folder.is_dir() else f"no {missing[0]}"
        raise ExportMissingError("controller.from", spec.source,
                                 "a folder written by adcc export --target c",
                                 hint=what)  # fmt: skip
    cc = _compiler(spec)
    flags = [*CFLAGS, *(["-DADCC_FLOAT"] if spec.precision == "float" else [])]
    digest = hashlib.sha1(" ".join([cc, *flags]).encode())
    for name in (*SOURCES, *HEADERS):
        digest.update(name.encode())
        digest.update((folder / name).read_bytes())
    name = f"servo-{digest.hexdigest()[:16]}.so"
    for cache in (Path(numba.config.CACHE_DIR).parent / "exported",
                  Path(tempfile.gettempdir()) / f"adcc-exported-{os.getuid()}"):  # fmt: skip
        lib = cache / name
        if lib.is_file():
            return lib
        try:  # the cache beside numba's, or a temporary folder where that is not writable
            cache.mkdir(parents=True, exist_ok=True)
            if os.access(cache, os.W_OK):
                break
        except OSError:
            continue
    tmp = cache / f".{lib.name}.{os.getpid()}"
    cmd = [cc, *flags, "-o", str(tmp), *(str(folder / f) for f in SOURCES), "-lm"]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    except OSError as err:
        raise CompilerMissingError("controller.compiler", cc, "a C compiler that runs",
                                   hint=str(err.strerror or err)) from None  # fmt: skip
    except subprocess.TimeoutExpired:
        tmp.unlink(missing_ok=True)
        raise ExportCompileError("controller.from", spec.source,
                                 f"sources that {cc} compiles within 300 s") from None  # fmt: skip
    if done.returncode != 0:
        tmp.unlink(missing_ok=True)
        first = next(
            (ln for ln in done.stderr.splitlines() if "error" in ln),
            done.stderr.strip().splitlines()[0] if done.stderr.strip() else "",
        )
        raise ExportCompileError("controller.from", spec.source, f"sources that {cc} compiles",
                                 hint=first.strip()[:300])  # fmt: skip
    os.replace(tmp, lib)
    return lib


def _load(lib: Path) -> ctypes.CDLL:
    key = str(lib)
    if key not in _LOADED:
        cdll = ctypes.CDLL(key)
        vp = ctypes.c_void_p
        for name in ("adcc_sil_step", "adcc_sil_output", "adcc_sil_init"):
            getattr(cdll, name).argtypes = [vp, vp, vp, vp][: 2 if name == "adcc_sil_init" else 4]
            getattr(cdll, name).restype = ctypes.c_int
        cdll.adcc_sil_params.argtypes = [ctypes.c_int, vp]
        cdll.adcc_sil_sizes.argtypes = [vp]
        cdll.adcc_sil_tune.argtypes = [ctypes.c_int, vp, vp, ctypes.c_double, vp]
        cdll.adcc_sil_tune.restype = ctypes.c_int
        cdll.adcc_sil_design.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_double, vp]
        cdll.adcc_sil_design.restype = ctypes.c_int
        cdll.adcc_sil_tune_begin.argtypes = [ctypes.c_int, vp, ctypes.c_double]
        cdll.adcc_sil_tune_sample.argtypes = [ctypes.c_int, vp, ctypes.c_double, vp]
        cdll.adcc_sil_tune_resume.argtypes = [vp]
        cdll.adcc_sil_tune_result.argtypes = [ctypes.c_int, vp, vp]
        _LOADED[key] = cdll
    return _LOADED[key]


def _bits(pointer: Any) -> float:
    """The float64 whose bits are the address of a C function (how ``p`` carries it)."""
    value = ctypes.cast(pointer, ctypes.c_void_p).value or 0
    return float(np.array([value], dtype=np.int64).view(np.float64)[0])


@CONTROLLERS.register
class ExportedController(Controller):
    """The exported C servos, one per joint (module docstring).

    Args:
        library: The compiled export (:func:`compile_export`).
        n: The arm's number of joints (the export's must be the same).
        source: ``controller.from`` as given (for messages).
    """

    name = "exported"
    namespace = "exported"
    model_knowledge = "nothing"
    tags = frozenset({PLANS_CONTACT, PER_JOINT, BUMPLESS, FROM_FILES})
    Spec: ClassVar[type[ControllerSpec]] = ExportedSpec
    step_kernel = exported_step
    output_kernel = exported_output
    signal_units: ClassVar[dict[str, str]] = {"status": "-", "u": "N·m", "z": "rad",
                                               "rho": "N·m", "epsilon": "N·m·rad",
                                               "disturbance": "N·m"}  # fmt: skip

    @classmethod
    def plans_contact(cls, spec: ControllerSpec | None = None) -> bool:
        """As the exported controller's: an export of ``adaptive_position`` (params.json's
        ``controller``) follows a reference planned without the contact."""
        if not isinstance(spec, ExportedSpec):
            return True
        try:
            info = json.loads((Path(spec.source) / "params.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):  # no export there: refused when it is built
            return True
        return info.get("controller") != "adaptive_position"

    def __deepcopy__(self, memo: dict) -> ExportedController:
        """A copy with its own parameters and state, sharing the loaded library."""
        new = copy.copy(self)
        new.params = self.params.copy()
        new.state = self.state.copy()
        return new

    @classmethod
    def from_design(cls, design: ControllerDesign, spec: ControllerSpec | None = None
                    ) -> ExportedController:  # fmt: skip
        """The export ``spec.source`` compiled; the design is not used (the export carries the
        design it was made with)."""
        if not isinstance(spec, ExportedSpec):
            raise ExportMissingError("controller.from", None,
                                     "a folder written by adcc export --target c")  # fmt: skip
        return cls(compile_export(spec), design.gains.n, spec.source, spec.link_delay)

    def __init__(self, library: Path, n: int, source: str = "", link_delay: int = 0):
        self.library = Path(library)
        self.link_delay = int(link_delay)
        self.source = source or str(library)
        self._lib = _load(self.library)
        sizes = np.zeros(5, dtype=np.int64)
        self._lib.adcc_sil_sizes(sizes.ctypes.data)
        self.real_bytes = int(sizes[3])
        self.param_bytes, self.state_bytes = int(sizes[0]), int(sizes[1])
        self.tune_bytes = int(sizes[4])
        self._pw, self._sw = -(-self.param_bytes // 8), -(-self.state_bytes // 8)
        if int(sizes[2]) != int(n):
            raise ExportError("controller.from", self.source,
                              f"an export for an arm of {n} joints",
                              hint=f"it has {int(sizes[2])}")  # fmt: skip
        super().__init__(n)

    def compute_params(self) -> np.ndarray:
        n, pw = self.n, self._pw
        p = np.zeros(_P_HEAD + n * pw)
        p[0] = n
        p[1] = _bits(self._lib.adcc_sil_step)
        p[2] = _bits(self._lib.adcc_sil_output)
        p[3], p[4], p[5] = pw, self._sw, self.link_delay
        for i in range(n):
            self._lib.adcc_sil_params(i, p.ctypes.data + 8 * (_P_HEAD + pw * i))
        return p

    def compute_initial_state(self) -> np.ndarray:
        n, d = self.n, self.link_delay
        s = np.zeros(n * self._sw + (n * d + 1 if d > 0 else 0))
        for i in range(n):
            self._lib.adcc_sil_init(self.params.ctypes.data + 8 * (_P_HEAD + self._pw * i),
                                    s.ctypes.data + 8 * self._sw * i)  # fmt: skip
        if d > 0:  # the commands in flight at t0: the bumpless torque the drives hold
            self.state = s
            hold = self.compute_initial_torque()
            s[n * self._sw : n * self._sw + n * d] = np.repeat(hold, d)
        return s

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        return {k: (self.n,) for k in SIGNAL_NAMES}

    def call(self, which: str, joint: int, inputs: np.ndarray, state: np.ndarray | None = None
             ) -> tuple[np.ndarray, int]:  # fmt: skip
        """One joint's C ``adcc_sil_step`` or ``adcc_sil_output`` from Python (tests, tools):
        ``inputs`` = [q, q̇, q_d, q̇_d, τ_m, dt, stale]; ``state`` (default the controller's)
        is that joint's own slice of the state (advanced in place by a step). Returns (output
        (7,), status)."""
        if state is None:
            where = self.state.ctypes.data + 8 * self._sw * joint
        else:
            if state.dtype != np.float64 or not state.flags.c_contiguous or state.size < self._sw:
                raise ValueError(f"state: a contiguous float64 slice of {self._sw} words")
            where = state.ctypes.data
        inp = np.ascontiguousarray(inputs, dtype=float)
        if inp.size != 7:
            raise ValueError(f"inputs: 7 values, got {inp.size}")
        out = np.zeros(7)
        fn = getattr(self._lib, f"adcc_sil_{which}")
        status = fn(self.params.ctypes.data + 8 * (_P_HEAD + self._pw * joint), where,
                    inp.ctypes.data, out.ctypes.data)  # fmt: skip
        return out, int(status)

    def tune(self, joint: int, q_plus: np.ndarray, q_minus: np.ndarray, q_start: float
             ) -> tuple[np.ndarray, int]:  # fmt: skip
        """Joint ``joint``'s C pulse experiment (``adcc_tune``) on its positions after each
        period of +A and of −A from rest at ``q_start`` [rad]: (out = [m [kg·m²], τ_g [N·m],
        the torque of the +A pulse, of the −A pulse, samples per pulse], status)."""
        qp = np.ascontiguousarray(q_plus, dtype=float)
        qm = np.ascontiguousarray(q_minus, dtype=float)
        out = np.zeros(5)
        status = self._lib.adcc_sil_tune(joint, qp.ctypes.data, qm.ctypes.data, float(q_start),
                                         out.ctypes.data)  # fmt: skip
        return out, int(status)

    def tune_in_loop(self, joint: int, plant: Any, q_start: float, period: float
                     ) -> tuple[np.ndarray, int]:  # fmt: skip
        """Joint ``joint``'s C pulse experiment closed through ``plant`` (an engine of that
        joint alone, the others braked): each sample the routine reads the plant's q and gives
        the torque the plant is stepped under for one period; at its rest phase the plant is
        put back at rest at ``q_start`` (the brake). Returns ([m [kg·m²], τ_g [N·m]], status)."""
        lib = self._lib
        state = np.zeros(-(-self.tune_bytes // 8))
        sp = state.ctypes.data
        tau = np.zeros(1)
        plant.reset([q_start])
        phase = lib.adcc_sil_tune_begin(joint, sp, float(q_start))
        k = 0
        while phase != 3 and k < 100_000:  # ADCC_TUNE_DONE
            phase = lib.adcc_sil_tune_sample(joint, sp, float(plant.q[0]), tau.ctypes.data)
            if phase == 1:  # ADCC_TUNE_REST: the brake holds the joint at rest at q_start
                plant.reset([q_start])
                phase = lib.adcc_sil_tune_resume(sp)
                continue
            if phase != 3:
                plant.step(tau, 1, period, k * period)
            k += 1
        out = np.zeros(2)
        status = lib.adcc_sil_tune_result(joint, sp, out.ctypes.data)
        return out, int(status)

    def design(self, joint: int, inertia: float, holding_torque: float) -> tuple[np.ndarray, int]:
        """Joint ``joint``'s C gain design (``adcc_tune_design``) from a measured inertia
        [kg·m²] and holding torque [N·m]: (its parameter struct as words, status)."""
        out = np.zeros(self._pw)
        status = self._lib.adcc_sil_design(joint, float(inertia), float(holding_torque),
                                           out.ctypes.data)  # fmt: skip
        return out, int(status)

    def compute_initial_torque(self) -> np.ndarray:
        """Each servo's torque at t0 with zero errors (its baked preset: bumpless) [N·m]."""
        return np.array([self.call("output", i, np.zeros(7))[0][0] for i in range(self.n)])

    def compute_metrics(self, record: RunRecord) -> dict[str, float]:
        """``exported.saturated_time``, ``exported.held_time`` [s]: the time some joint's C
        servo reported saturation, a held input or a bad sample time."""
        status = record.signals.get(f"{self.namespace}.status")
        t = record.t
        if status is None or t.size < 2:
            return {}
        bits = np.asarray(status, dtype=np.int64).reshape(t.size, -1)
        dt = float(t[-1] - t[0]) / (t.size - 1)
        ns = self.namespace
        return {
            f"{ns}.saturated_time": float(np.count_nonzero((bits & SATURATED).any(1)) * dt),
            f"{ns}.held_time": float(np.count_nonzero((bits & (HELD | BAD_DT)).any(1)) * dt),
        }

    def describe(self) -> dict:
        return {**super().describe(), "from": self.source, "library": str(self.library),
                "real_bytes": self.real_bytes}  # fmt: skip

"""Pinocchio from numba: forward dynamics and tool kinematics through a tiny C shim.

Numba code calls Pinocchio's C++ through the plain-C functions of
``src/adcc/_kernel/pin_shim.cpp``, declared here as :class:`numba.types.ExternalFunction`
symbols (``adcc_pin_*``). Because they are resolved by name when the compiled code is linked,
the numba functions that call them are cached on disk (``cache=True``) and the same cached code
runs on either backend:

* ``"shim"``: the shim was built at install time for the Pinocchio that is imported; its
  library is loaded into LLVM's symbol search (``llvmlite.binding.load_library_permanently``).
* ``"python"``: no usable shim (no C++ compiler at install time, another Pinocchio version, or
  ``ADCC_DYNAMICS=python``): the same symbols are ctypes callbacks written with Pinocchio's
  Python bindings (``llvmlite.binding.add_symbol``). Slower, same results.

:func:`backend` and :func:`fallback_reason` tell which one is in use. The choice is made once,
on import. ``ADCC_DYNAMICS`` may be ``python`` (force the fallback), ``shim`` (fail on import
if the shim cannot be used) or unset / ``auto``.

Conventions of every function (numba declarations ``pin_*`` and array wrappers):

* A handle (int64, from :func:`create`) owns a copy of the model, its ``pin.Data``, the tool
  frame and work buffers. Calls on one handle are not thread-safe: one handle per thread.
* Arrays are float64, C-contiguous; matrices are row-major. Vectors have n = ``model.nv``
  (= ``model.nq``) entries.
* Return value: :data:`OK` (0) on success, else :data:`BAD_HANDLE`, :data:`FAILED` (message in
  :func:`last_error`) or, from the array wrappers, :data:`BAD_ARGUMENTS` (an array of the
  wrong size or not contiguous; nothing was computed).
"""

from __future__ import annotations

import ctypes
import glob
import os
import threading
from typing import TypeVar

import numpy as np
import pinocchio as pin
from llvmlite import binding as llvm
from numba import types

from adcc._jit import F8P, jit
from adcc.exceptions import ModelError

_T = TypeVar("_T")

__all__ = [
    "BAD_ARGUMENTS",
    "BAD_HANDLE",
    "FAILED",
    "OK",
    "aba",
    "aba_first_pass",
    "aba_tool_force",
    "backend",
    "crba",
    "create",
    "destroy",
    "fallback_reason",
    "gravity",
    "last_error",
    "log3",
    "nv",
    "pin_aba",
    "pin_aba_first_pass",
    "pin_aba_tool_force",
    "pin_crba",
    "pin_gravity",
    "pin_log3",
    "pin_nv",
    "pin_rnea",
    "pin_tool_kinematics",
    "pin_tool_pose",
    "rnea",
    "tool_kinematics",
    "tool_pose",
]

#: Success.
OK = 0
#: The handle is 0 or unknown.
BAD_HANDLE = 1
#: Pinocchio raised (message in :func:`last_error`).
FAILED = 2
#: An array wrapper got an array of the wrong size or not C-contiguous (nothing computed).
BAD_ARGUMENTS = 3

_I8 = types.int64
#: Symbol name -> numba signature of the functions that numba code calls.
SIGNATURES = {
    "adcc_pin_nv": _I8(_I8),
    "adcc_pin_tool_kinematics": _I8(_I8, F8P, F8P, F8P, F8P),
    "adcc_pin_tool_pose": _I8(_I8, F8P, F8P, F8P),
    "adcc_pin_aba": _I8(_I8, F8P, F8P, F8P, F8P),
    "adcc_pin_aba_first_pass": _I8(_I8, F8P, F8P, F8P, F8P),
    "adcc_pin_aba_tool_force": _I8(_I8, F8P, F8P, F8P, F8P, F8P),
    "adcc_pin_rnea": _I8(_I8, F8P, F8P, F8P, F8P),
    "adcc_pin_gravity": _I8(_I8, F8P, F8P),
    "adcc_pin_crba": _I8(_I8, F8P, F8P),
    "adcc_pin_log3": _I8(F8P, F8P),
}

#: ``pin_nv(h) -> n`` (-1 for a bad handle).
pin_nv = types.ExternalFunction("adcc_pin_nv", SIGNATURES["adcc_pin_nv"])
#: ``pin_tool_kinematics(h, q, p, R, J)``: forward kinematics, tool placement p (3) [m],
#: R (3×3), and tool Jacobian J (6×n, rows [v; ω], LOCAL_WORLD_ALIGNED).
pin_tool_kinematics = types.ExternalFunction(
    "adcc_pin_tool_kinematics", SIGNATURES["adcc_pin_tool_kinematics"]
)
#: ``pin_tool_pose(h, q, p, R)``: tool placement only.
pin_tool_pose = types.ExternalFunction("adcc_pin_tool_pose", SIGNATURES["adcc_pin_tool_pose"])
#: ``pin_aba(h, q, v, tau, qdd)``: forward dynamics (ABA).
pin_aba = types.ExternalFunction("adcc_pin_aba", SIGNATURES["adcc_pin_aba"])
#: ``pin_aba_first_pass(h, q, v, p, R)``: ABA's first pass at (q, q̇), which is the forward
#: kinematics: the tool placement out, the pass kept in the handle for the next
#: ``pin_aba_tool_force`` at the same (q, q̇) (any other call on the handle forgets it).
pin_aba_first_pass = types.ExternalFunction(
    "adcc_pin_aba_first_pass", SIGNATURES["adcc_pin_aba_first_pass"]
)
#: ``pin_aba_tool_force(h, q, v, tau, f, qdd)``: ABA with the force f (3) [N] (world axes) on
#: the tool frame's origin: q̈ under τ + J_pᵀ f without the Jacobian; reuses the first pass of
#: ``pin_aba_first_pass`` at exactly this (q, q̇), else runs it.
pin_aba_tool_force = types.ExternalFunction(
    "adcc_pin_aba_tool_force", SIGNATURES["adcc_pin_aba_tool_force"]
)
#: ``pin_rnea(h, q, v, a, tau)``: inverse dynamics (RNEA).
pin_rnea = types.ExternalFunction("adcc_pin_rnea", SIGNATURES["adcc_pin_rnea"])
#: ``pin_gravity(h, q, g)``: generalized gravity g(q).
pin_gravity = types.ExternalFunction("adcc_pin_gravity", SIGNATURES["adcc_pin_gravity"])
#: ``pin_crba(h, q, M)``: joint-space inertia M(q) (n×n, both triangles).
pin_crba = types.ExternalFunction("adcc_pin_crba", SIGNATURES["adcc_pin_crba"])
#: ``pin_log3(R, w)``: w = log3(R) (R row-major 3×3, w (3)).
pin_log3 = types.ExternalFunction("adcc_pin_log3", SIGNATURES["adcc_pin_log3"])

_NO_SHIM = "the Pinocchio shim was not built (no C++ compiler at install time)"


# --------------------------------------------------------------------------------------------
# The shim backend
# --------------------------------------------------------------------------------------------


def _shim_path() -> str | None:
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_kernel")
    paths = sorted(glob.glob(os.path.join(here, "_pin_shim*.so")))
    paths += sorted(glob.glob(os.path.join(here, "_pin_shim*.pyd")))
    return paths[0] if paths else None


def _load_pinocchio_globally() -> None:
    """Make libpinocchio_default visible where the shim's rpath does not reach it (editable
    installs): load it globally from the pin wheel first."""
    pin_lib = glob.glob(
        os.path.join(os.path.dirname(pin.__file__), *[".."] * 4, "lib", "libpinocchio_default.so*")
    )
    for p in sorted(pin_lib):
        try:
            ctypes.CDLL(p, mode=ctypes.RTLD_GLOBAL)
            return
        except OSError:
            pass


class _ShimBackend:
    """Handles are pointers to the shim's C++ struct; Python calls go through ctypes."""

    name = "shim"
    reason = ""

    def __init__(self, path: str):
        self.path = path
        _load_pinocchio_globally()
        lib = ctypes.CDLL(path)
        lib.adcc_pin_version.restype = ctypes.c_char_p
        lib.adcc_pin_version.argtypes = []
        self.built_for = lib.adcc_pin_version().decode()
        lib.adcc_pin_last_error.restype = ctypes.c_char_p
        lib.adcc_pin_last_error.argtypes = []
        for create in (lib.adcc_pin_create, lib.adcc_pin_create_binary):
            create.restype = ctypes.c_longlong
            create.argtypes = [ctypes.c_char_p, ctypes.c_longlong, ctypes.c_longlong]
        lib.adcc_pin_destroy.restype = None
        lib.adcc_pin_destroy.argtypes = [ctypes.c_longlong]
        lib.adcc_pin_nv.restype = ctypes.c_longlong
        lib.adcc_pin_nv.argtypes = [ctypes.c_longlong]
        for name in SIGNATURES:  # a shim built from older sources lacks some: AttributeError
            getattr(lib, name)
        self.lib = lib
        self.live: set[int] = set()

    def install(self) -> None:
        llvm.load_library_permanently(self.path)

    def create(self, model: pin.Model, tool_frame_id: int) -> int:
        """A handle on a copy of the model, passed in Pinocchio's binary serialization (ten
        times faster to write and read than the text one, which is the fallback)."""
        stream = pin.serialization.StreamBuffer()
        model.saveToBinary(stream)
        buf = bytes(stream.tobytes())
        h = int(self.lib.adcc_pin_create_binary(buf, len(buf), tool_frame_id))
        if not h:
            buf = model.saveToString().encode()
            h = int(self.lib.adcc_pin_create(buf, len(buf), tool_frame_id))
        if not h:
            raise ModelError(f"Pinocchio shim: {self.last_error()}")
        self.live.add(h)
        return h

    def destroy(self, handle: int) -> None:
        if handle in self.live:
            self.live.discard(handle)
            self.lib.adcc_pin_destroy(handle)

    def nv(self, handle: int) -> int:
        return int(self.lib.adcc_pin_nv(handle)) if handle in self.live else -1

    def last_error(self) -> str:
        return self.lib.adcc_pin_last_error().decode()


# --------------------------------------------------------------------------------------------
# The Python fallback: the same symbols as ctypes callbacks over Pinocchio's Python bindings
# --------------------------------------------------------------------------------------------

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: Convention of ABA: must be the one of adcc_pin_aba in pin_shim.cpp (same round-off).
_ABA_CONVENTION = pin.Convention.WORLD
_VIEW_CACHE_SIZE = 4096


class _BadHandle(Exception):
    pass


class _Entry:
    """What a fallback handle indexes: a model, its data and the tool frame."""

    __slots__ = ("data", "fid", "model", "n")

    def __init__(self, model: pin.Model, fid: int):
        self.model = model
        self.data = model.createData()
        self.fid = fid
        self.n = int(model.nv)


class _PythonBackend:
    """Handles index :attr:`registry`; the symbols are ctypes callbacks (kept in
    :data:`_CALLBACKS`)."""

    name = "python"

    def __init__(self, reason: str):
        self.reason = reason
        self.registry: dict[int, _Entry] = {}
        self.next_handle = 1
        self.errors = threading.local()
        self.views: dict[tuple[int | None, int], np.ndarray] = {}

    # -- Python API --------------------------------------------------------------------------

    def create(self, model: pin.Model, tool_frame_id: int) -> int:
        if model.nq != model.nv:
            raise ModelError(
                "Pinocchio shim: nq != nv: only models whose configuration is their velocity "
                "are supported"
            )
        if not 0 <= tool_frame_id < len(model.frames):
            raise ModelError(
                f"Pinocchio shim: tool frame id {tool_frame_id} out of range "
                f"[0, {len(model.frames)})"
            )
        h = self.next_handle
        self.next_handle += 1
        self.registry[h] = _Entry(model.copy(), tool_frame_id)
        return h

    def destroy(self, handle: int) -> None:
        self.registry.pop(handle, None)

    def nv(self, handle: int) -> int:
        e = self.registry.get(handle)
        return -1 if e is None else e.n

    def last_error(self) -> str:
        return getattr(self.errors, "msg", "")

    # -- callbacks ---------------------------------------------------------------------------

    def _entry(self, h: int) -> _Entry:
        e = self.registry.get(h)
        if e is None:
            raise _BadHandle(f"unknown Pinocchio handle {h}")
        return e

    def _view(self, addr: int | None, n: int) -> np.ndarray:
        """The n float64 at address addr as an ndarray (cached: loops reuse their buffers).

        A view only depends on (address, length), so reusing it for a later buffer at the same
        address is exact.
        """
        key = (addr, n)
        a = self.views.get(key)
        if a is None:
            if not addr:
                raise ValueError("null array pointer")
            if len(self.views) >= _VIEW_CACHE_SIZE:
                self.views.clear()
            buf = (ctypes.c_double * n).from_address(addr)
            a = np.frombuffer(buf, dtype=np.float64)  # type: ignore[call-overload]  # ctypes buffer
            self.views[key] = a
        return a

    def _guard(self, fn):
        errors = self.errors

        def cb(*args):
            try:
                fn(*args)
                return OK
            except _BadHandle as err:
                errors.msg = str(err)
                return BAD_HANDLE
            except Exception as err:
                errors.msg = f"{type(err).__name__}: {err}"
                return FAILED

        return cb

    def _nv(self, h):
        e = self.registry.get(h)
        if e is None:
            self.errors.msg = f"unknown Pinocchio handle {h}"
            return -1
        return e.n

    def _tool_kinematics(self, h, q, p, R, J):
        e = self._entry(h)
        n, view = e.n, self._view
        jac = pin.computeFrameJacobian(e.model, e.data, view(q, n), e.fid, _LWA)
        M = e.data.oMf[e.fid]
        view(p, 3)[:] = M.translation
        view(R, 9).reshape(3, 3)[:] = M.rotation
        view(J, 6 * n).reshape(6, n)[:] = np.asarray(jac).reshape(6, n)

    def _tool_pose(self, h, q, p, R):
        e = self._entry(h)
        pin.forwardKinematics(e.model, e.data, self._view(q, e.n))
        M = pin.updateFramePlacement(e.model, e.data, e.fid)
        self._view(p, 3)[:] = M.translation
        self._view(R, 9).reshape(3, 3)[:] = M.rotation

    def _aba(self, h, q, v, tau, qdd):
        e = self._entry(h)
        n, view = e.n, self._view
        view(qdd, n)[:] = pin.aba(
            e.model, e.data, view(q, n), view(v, n), view(tau, n), _ABA_CONVENTION
        )

    def _aba_first_pass(self, h, q, v, p, R):
        self._tool_pose(h, q, p, R)  # (ABA below runs its own first pass)

    def _aba_tool_force(self, h, q, v, tau, f, qdd):
        e = self._entry(h)
        n, view = e.n, self._view
        force = view(f, 3)
        if not force.any():
            self._aba(h, q, v, tau, qdd)
            return
        frame = e.model.frames[e.fid]
        pin.forwardKinematics(e.model, e.data, view(q, n))
        R = pin.updateFramePlacement(e.model, e.data, e.fid).rotation
        f_local = R.T @ force
        fext = pin.StdVec_Force()
        fext.extend([pin.Force.Zero() for _ in range(e.model.njoints)])
        fext[frame.parentJoint] = frame.placement.act(pin.Force(f_local, np.zeros(3)))
        view(qdd, n)[:] = pin.aba(
            e.model, e.data, view(q, n), view(v, n), view(tau, n), fext, _ABA_CONVENTION
        )

    def _rnea(self, h, q, v, a, tau):
        e = self._entry(h)
        n, view = e.n, self._view
        view(tau, n)[:] = pin.rnea(e.model, e.data, view(q, n), view(v, n), view(a, n))

    def _gravity(self, h, q, g):
        e = self._entry(h)
        n = e.n
        self._view(g, n)[:] = pin.computeGeneralizedGravity(e.model, e.data, self._view(q, n))

    def _crba(self, h, q, M):
        e = self._entry(h)
        n = e.n
        m = pin.crba(e.model, e.data, self._view(q, n))
        out = self._view(M, n * n).reshape(n, n)
        out[:] = np.triu(m)
        out += np.triu(m, 1).T

    def _log3(self, R, w):
        self._view(w, 3)[:] = pin.log3(self._view(R, 9).reshape(3, 3))

    def install(self) -> list:
        """Register the callbacks under the shim's symbol names; returns them (keep alive)."""
        i8, vp = ctypes.c_int64, ctypes.c_void_p
        impl = {
            "adcc_pin_tool_kinematics": (self._guard(self._tool_kinematics), 4),
            "adcc_pin_tool_pose": (self._guard(self._tool_pose), 3),
            "adcc_pin_aba": (self._guard(self._aba), 4),
            "adcc_pin_aba_first_pass": (self._guard(self._aba_first_pass), 4),
            "adcc_pin_aba_tool_force": (self._guard(self._aba_tool_force), 5),
            "adcc_pin_rnea": (self._guard(self._rnea), 4),
            "adcc_pin_gravity": (self._guard(self._gravity), 2),
            "adcc_pin_crba": (self._guard(self._crba), 2),
        }
        keep = [ctypes.CFUNCTYPE(i8, i8)(self._nv)]
        llvm.add_symbol("adcc_pin_nv", ctypes.cast(keep[0], vp).value)
        for name, (fn, n_ptr) in impl.items():
            cb = ctypes.CFUNCTYPE(i8, i8, *[vp] * n_ptr)(fn)
            keep.append(cb)
            llvm.add_symbol(name, ctypes.cast(cb, vp).value)
        cb = ctypes.CFUNCTYPE(i8, vp, vp)(self._guard(self._log3))
        keep.append(cb)
        llvm.add_symbol("adcc_pin_log3", ctypes.cast(cb, vp).value)
        return keep


# --------------------------------------------------------------------------------------------
# Choice of the backend (once per process, on import)
# --------------------------------------------------------------------------------------------


def _choose():
    mode = os.environ.get("ADCC_DYNAMICS", "").strip().lower()
    if mode not in ("", "auto", "shim", "python"):
        raise ValueError(f"ADCC_DYNAMICS={mode!r}: expected 'auto', 'shim' or 'python'")
    if mode == "python":
        reason = "ADCC_DYNAMICS=python is set"
    else:
        path = _shim_path()
        reason = _NO_SHIM
        if path is not None:
            try:
                shim = _ShimBackend(path)
            except (OSError, AttributeError) as err:
                reason = f"the Pinocchio shim could not be loaded ({err})"
            else:
                if shim.built_for == pin.__version__:
                    shim.install()
                    return shim
                reason = (
                    f"the Pinocchio shim was built for Pinocchio {shim.built_for}, "
                    f"{pin.__version__} is imported"
                )
        if mode == "shim":
            raise ImportError(f"ADCC_DYNAMICS=shim but {reason}")
    fallback = _PythonBackend(reason)
    _CALLBACKS.extend(fallback.install())
    return fallback


# Idempotent: a re-import (importlib.reload) keeps the backend, its handles and its callbacks.
#: The ctypes callbacks of the Python fallback (kept alive: LLVM holds their addresses).
_CALLBACKS: list = globals().get("_CALLBACKS", [])
_BACKEND = globals().get("_BACKEND") or _choose()


def backend() -> str:
    """``"shim"`` (Pinocchio's C++ through the compiled shim) or ``"python"`` (fallback)."""
    return _BACKEND.name


def fallback_reason() -> str:
    """Why the Python fallback is in use; ``""`` with the shim."""
    return _BACKEND.reason


def create(model: pin.Model, tool_frame_id: int) -> int:
    """A handle on a copy of ``model`` with its data and the tool frame.

    Args:
        model: The arm's model (nq = nv, e.g. revolute joints; payload included).
        tool_frame_id: Index of the tool frame in ``model.frames``.

    Returns:
        The handle (nonzero int64), to pass to the ``pin_*`` functions and wrappers; release it
        with :func:`destroy`.

    Raises:
        ModelError: The model is not supported or the frame does not exist.
    """
    if not isinstance(model, pin.Model):
        raise TypeError(f"expected a pinocchio.Model, got {type(model).__name__}")
    return _BACKEND.create(model, int(tool_frame_id))


class Handle:
    """An owned handle from :func:`create`: released when the owner goes away.

    Parts that keep a handle in their compiled parameters hold one of these. A deep copy
    makes a new handle on the same model (a bit-copied pointer would be freed twice); pickling
    is refused, since a handle does not exist in another process (rebuild the part there).

    Args:
        model: The arm's model.
        tool_frame_id: Index of the tool frame.
    """

    def __init__(self, model: pin.Model, tool_frame_id: int):
        self.model = model
        self.tool_frame_id = int(tool_frame_id)
        self.value = create(model, self.tool_frame_id)

    def __int__(self) -> int:
        return self.value

    def as_float(self) -> float:
        """The handle's bits as one float64 (how parameter vectors carry it)."""
        return float(np.array([self.value], dtype=np.int64).view(np.float64)[0])

    def __deepcopy__(self, memo) -> Handle:
        return Handle(self.model, self.tool_frame_id)

    def __reduce__(self):
        raise TypeError(
            "a Pinocchio handle cannot be pickled: build the part (engine, planner) in the "
            "process that runs it"
        )

    def __del__(self):
        value = getattr(self, "value", 0)
        if value:
            try:
                destroy(value)
            except Exception:  # pragma: no cover - interpreter shutdown
                pass
            self.value = 0


def copy_fields(obj: _T, memo: dict) -> _T:
    """A deep copy of ``obj`` field by field (for parts that rebind a handle after copying)."""
    import copy

    cls = type(obj)
    new = cls.__new__(cls)
    memo[id(obj)] = new
    for key, value in obj.__dict__.items():
        setattr(new, key, copy.deepcopy(value, memo))
    return new


def destroy(handle: int) -> None:
    """Release a handle from :func:`create` (unknown or already released handles: no-op)."""
    _BACKEND.destroy(int(handle))


def nv(handle: int) -> int:
    """The number n of joint velocities of a handle's model (-1 for an unknown handle)."""
    return _BACKEND.nv(int(handle))


def last_error() -> str:
    """The message of the last failure (``FAILED`` / ``BAD_HANDLE``) in this thread."""
    return _BACKEND.last_error()


# --------------------------------------------------------------------------------------------
# Array-level wrappers (numba; callable from numba code and from Python)
# --------------------------------------------------------------------------------------------


@jit
def _fits(a, size):
    return a.flags.c_contiguous and a.size == size


@jit
def _joints(h, q):
    """OK if q has one entry per joint of the handle's model and is contiguous; else why not."""
    n = pin_nv(h)
    if n < 0:
        return BAD_HANDLE
    if q.flags.c_contiguous and q.size == n:
        return OK
    return BAD_ARGUMENTS


@jit
def tool_kinematics(h: int, q: np.ndarray, p: np.ndarray, R: np.ndarray, J: np.ndarray) -> int:
    """Tool placement and Jacobian at q (forward kinematics included).

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        p: Output: tool position (3,) [m], world frame.
        R: Output: tool orientation (3, 3) (or (9,), row-major), world frame.
        J: Output: tool Jacobian (6, n) (or (6n,), row-major), rows [v; ω] in
            LOCAL_WORLD_ALIGNED: [m/rad] on top, [1] below.

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(p, 3) and _fits(R, 9) and _fits(J, 6 * n)):
        return BAD_ARGUMENTS
    return pin_tool_kinematics(h, q.ctypes, p.ctypes, R.ctypes, J.ctypes)


@jit
def tool_pose(h: int, q: np.ndarray, p: np.ndarray, R: np.ndarray) -> int:
    """Tool placement at q (forward kinematics included; cheaper than :func:`tool_kinematics`).

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        p: Output: tool position (3,) [m].
        R: Output: tool orientation (3, 3) (or (9,), row-major).

    Returns:
        OK (0) or an error code.
    """
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(p, 3) and _fits(R, 9)):
        return BAD_ARGUMENTS
    return pin_tool_pose(h, q.ctypes, p.ctypes, R.ctypes)


@jit
def aba(h: int, q: np.ndarray, v: np.ndarray, tau: np.ndarray, qdd: np.ndarray) -> int:
    """Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) (Pinocchio's ABA).

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        v: Joint velocities (n,) [rad/s].
        tau: Joint torques (n,) [N·m].
        qdd: Output: joint accelerations (n,) [rad/s²].

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(v, n) and _fits(tau, n) and _fits(qdd, n)):
        return BAD_ARGUMENTS
    return pin_aba(h, q.ctypes, v.ctypes, tau.ctypes, qdd.ctypes)


@jit
def aba_first_pass(h: int, q: np.ndarray, v: np.ndarray, p: np.ndarray, R: np.ndarray) -> int:
    """ABA's first pass at (q, q̇), which holds the forward kinematics: the tool placement.

    The pass stays in the handle: the next :func:`aba_tool_force` at exactly this (q, q̇)
    finishes ABA from it, so a force that depends on the tool pose costs one ABA and no
    separate forward kinematics. Any other call on the handle in between forgets it (and
    :func:`aba_tool_force` then runs the pass again: same result).

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        v: Joint velocities (n,) [rad/s].
        p: Output: tool position (3,) [m].
        R: Output: tool orientation (3, 3) (or (9,), row-major).

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(v, n) and _fits(p, 3) and _fits(R, 9)):
        return BAD_ARGUMENTS
    return pin_aba_first_pass(h, q.ctypes, v.ctypes, p.ctypes, R.ctypes)


@jit
def aba_tool_force(
    h: int, q: np.ndarray, v: np.ndarray, tau: np.ndarray, f: np.ndarray, qdd: np.ndarray
) -> int:
    """q̈ of M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + J_p(q)ᵀ f (Pinocchio's ABA, external force).

    The force acts on the tool frame's origin; it enters ABA as the external spatial force
    (f, p × f) at the world origin on the tool frame's parent joint, so that no Jacobian is
    formed (same q̈ as :func:`aba` under τ + J_pᵀ f, to round-off). Finishes the first pass of
    :func:`aba_first_pass` when it was run at exactly this (q, q̇) on the handle.

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        v: Joint velocities (n,) [rad/s].
        tau: Joint torques (n,) [N·m].
        f: Force on the tool (3,) [N], world axes.
        qdd: Output: joint accelerations (n,) [rad/s²].

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(v, n) and _fits(tau, n) and _fits(f, 3) and _fits(qdd, n)):
        return BAD_ARGUMENTS
    return pin_aba_tool_force(h, q.ctypes, v.ctypes, tau.ctypes, f.ctypes, qdd.ctypes)


@jit
def rnea(h: int, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau: np.ndarray) -> int:
    """Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (Pinocchio's RNEA).

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        v: Joint velocities (n,) [rad/s].
        a: Joint accelerations (n,) [rad/s²].
        tau: Output: joint torques (n,) [N·m].

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(v, n) and _fits(a, n) and _fits(tau, n)):
        return BAD_ARGUMENTS
    return pin_rnea(h, q.ctypes, v.ctypes, a.ctypes, tau.ctypes)


@jit
def gravity(h: int, q: np.ndarray, g: np.ndarray) -> int:
    """Generalized gravity g(q).

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        g: Output: gravity torques (n,) [N·m].

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(g, n)):
        return BAD_ARGUMENTS
    return pin_gravity(h, q.ctypes, g.ctypes)


@jit
def crba(h: int, q: np.ndarray, M: np.ndarray) -> int:
    """Joint-space inertia matrix M(q) (Pinocchio's CRBA), both triangles filled.

    Args:
        h: Handle from :func:`create`.
        q: Joint positions (n,) [rad].
        M: Output: inertia matrix (n, n) [kg·m²] (C-contiguous).

    Returns:
        OK (0) or an error code.
    """
    n = q.size
    code = _joints(h, q)
    if code != OK:
        return code
    if not (_fits(M, n * n)):
        return BAD_ARGUMENTS
    return pin_crba(h, q.ctypes, M.ctypes)


@jit
def log3(R: np.ndarray, w: np.ndarray) -> int:
    """Rotation vector w = log3(R) (Pinocchio's log3).

    Args:
        R: Rotation matrix (3, 3) (or (9,), row-major).
        w: Output: rotation vector (3,) [rad], ‖w‖ ∈ [0, π].

    Returns:
        OK (0) or an error code.
    """
    if not (_fits(R, 9) and _fits(w, 3)):
        return BAD_ARGUMENTS
    return pin_log3(R.ctypes, w.ctypes)

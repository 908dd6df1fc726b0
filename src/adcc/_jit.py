"""Conventions of adcc's fast path: every law is a plain function compiled with numba.

Each law (controller, surface, contact, sensor, generator, planner step, integrator) is written
once, as a function over float64 arrays and scalars that numba compiles. The Python classes
call that same compiled function, and the sampled loop (:mod:`adcc.sim.loop`) calls it
through numba's first-class function types, so the loop is compiled once, cached on disk, and
serves every controller.

* The compiled code is cached on disk in a folder keyed by the content of adcc's sources
  (:func:`_cache_dir`), so a run after an install or an edit never uses stale code.
* :func:`jit` compiles lazily with ``cache=True`` and ``error_model="numpy"`` (a division by
  zero gives inf or nan, which the loop reports as divergence, instead of raising).
* ``F8`` is the type of a contiguous 1-D float64 array, ``F8_2D`` of a C-contiguous 2-D one.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import importlib
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array


def _cache_dir() -> Path:
    """Where numba caches adcc's compiled laws: one folder per content of adcc's sources.

    numba keys a cached function by its own file only, while a compiled law carries the code
    of every law it calls (and inlines): a change to one file would leave stale machine code
    in the others' caches. A folder named after a hash of all of adcc's sources (and numba's
    version) cannot hold stale code. ``ADCC_CACHE_DIR`` chooses the parent folder (default
    ``$XDG_CACHE_HOME/adcc`` or ``~/.cache/adcc``); older folders are removed.
    """
    root = Path(__file__).resolve().parent
    digest = hashlib.sha1(numba.__version__.encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    parent = os.environ.get("ADCC_CACHE_DIR")
    if not parent:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        parent = os.path.join(xdg, "adcc")
    folder = Path(parent) / f"numba-{digest.hexdigest()[:16]}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        old = sorted(Path(parent).glob("numba-*"), key=lambda p: p.stat().st_mtime)
        for stale in [p for p in old if p != folder][:-2]:  # keep the two most recent others
            shutil.rmtree(stale, ignore_errors=True)
    except OSError:  # not writable: numba then caches beside the sources, or not at all
        return folder
    return folder


numba.config.CACHE_DIR = str(_cache_dir())


def cache_is_cold() -> bool:
    """True if no compiled law is cached yet for these sources (the next run compiles)."""
    return not any(Path(numba.config.CACHE_DIR).rglob("*.nbi"))


#: Contiguous 1-D float64 array.
F8 = types.float64[::1]
#: C-contiguous 2-D float64 array.
F8_2D = types.float64[:, ::1]
#: Pointer to float64 (arguments of the Pinocchio shim).
F8P = types.CPointer(types.float64)


def _index(t) -> bool:
    """Whether a numba type can be an index of the intrinsics below: an integer, or a member of
    an :class:`enum.IntEnum` (a named offset of :mod:`adcc.layout`)."""
    return isinstance(t, types.Integer | types.IntEnumMember)


_OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}


@intrinsic
def address(typingctx: Any, arr: Any, offset: Any) -> Any:
    """``address(a, i)``: pointer to ``a[i]`` of a contiguous, writable 1-D float64 array, for
    the Pinocchio shim's arguments (compiled code only).

    The same pointer as ``a[i:].ctypes``, without the view and the ctypes object, each of
    which numba reference-counts (an atomic increment and decrement per use: on the engine's
    path, many per RK4 stage). The pointer does not keep ``a`` alive, and numba frees a local
    array right after its last use, not at the end of its scope: ``a`` must be owned by the
    caller beyond the call the pointer is passed to (an argument of the compiled function, or
    a view of one, as every caller in adcc passes), never a temporary made just before.
    No bounds check.
    """
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and arr.ndim == 1
            and arr.layout == "C" and arr.mutable
            and _index(offset)):  # fmt: skip
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        index = context.cast(builder, args[1], sig.args[1], types.intp)
        return cgutils.pointer_add(builder, ary.data, builder.mul(index, context.get_constant(
            types.intp, 8)), return_type=context.get_value_type(F8P))  # fmt: skip

    return F8P(arr, offset), codegen


@intrinsic
def view(typingctx: Any, arr: Any, start: Any, stop: Any) -> Any:
    """``view(a, i, j)``: ``a[i:j]`` of a contiguous 1-D array without reference counting
    (compiled code only).

    numba reference-counts every view it makes: an atomic increment and decrement of the
    base's count per slice, which on the engine's path (a dozen slices per RK4 stage) cost
    more than the arithmetic they serve. This view carries no owner (its meminfo is null), so
    numba's increments and decrements of it are tests and branches. As with :func:`address`,
    ``a`` must be owned by the caller beyond the view's use (an argument of the compiled
    function, or a view of one), never a temporary made in the function. No bounds check:
    0 ≤ i ≤ j ≤ a.size is the caller's.
    """
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C"
            and _index(start) and _index(stop)):  # fmt: skip
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, args[0])
        i = context.cast(builder, args[1], sig.args[1], types.intp)
        j = context.cast(builder, args[2], sig.args[2], types.intp)
        out = context.make_array(sig.return_type)(context, builder)
        populate_array(out, data=builder.gep(src.data, [i], inbounds=True),
                       shape=[builder.sub(j, i)], strides=[src.itemsize],
                       itemsize=src.itemsize, meminfo=None)  # fmt: skip
        return out._getvalue()

    return arr(arr, start, stop), codegen


@intrinsic
def row(typingctx: Any, arr: Any, k: Any) -> Any:
    """``row(a, k)``: ``a[k]`` of a C-contiguous 2-D array as a 1-D view without reference
    counting (compiled code only; the conditions of :func:`view`, and 0 ≤ k < a.shape[0])."""
    if not (isinstance(arr, types.Array) and arr.ndim == 2 and arr.layout == "C"
            and _index(k)):  # fmt: skip
        return None
    out_type = arr.copy(ndim=1, layout="C")

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, args[0])
        i = context.cast(builder, args[1], sig.args[1], types.intp)
        width = cgutils.unpack_tuple(builder, src.shape, 2)[1]
        out = context.make_array(sig.return_type)(context, builder)
        populate_array(out, data=builder.gep(src.data, [builder.mul(i, width)], inbounds=True),
                       shape=[width], strides=[src.itemsize], itemsize=src.itemsize,
                       meminfo=None)  # fmt: skip
        return out._getvalue()

    return out_type(arr, k), codegen


@intrinsic
def stack_empty(typingctx: Any, size: Any) -> Any:
    """``stack_empty(k)``: an uninitialised float64 array of k elements (an integer literal or
    a module constant) on the stack of the compiled function that calls it (compiled code
    only): a scratch array without the heap allocation, the freeing and the atomic reference
    count of ``np.empty(k)``.

    Its memory lives as long as the call of the function it is made in (after inlining: of the
    compiled function it is inlined into), and is the same memory each time that function makes
    it again (in a loop): never return it, never keep it beyond the call.
    """
    if not isinstance(size, types.IntegerLiteral) or size.literal_value < 1:
        return None
    count = size.literal_value
    out_type = F8

    def codegen(context, builder, sig, args):
        data = cgutils.alloca_once(builder, context.get_value_type(types.float64), size=count)
        out = context.make_array(out_type)(context, builder)
        intp = context.get_value_type(types.intp)
        populate_array(out, data=data, shape=[intp(count)], strides=[intp(8)], itemsize=intp(8),
                       meminfo=None)  # fmt: skip
        return out._getvalue()

    return out_type(size), codegen


@intrinsic
def float_bits(typingctx: Any, x: Any) -> Any:
    """``float_bits(x)``: the int64 whose bits are those of the float64 x (how parameter
    vectors carry a handle; compiled code only): ``p[i:i+1].view(np.int64)[0]`` without the
    two reference-counted views."""
    if x != types.float64:
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], context.get_value_type(types.int64))

    return types.int64(x), codegen


@intrinsic
def pointer(typingctx: Any, addr: Any) -> Any:
    """``pointer(a)``: the int64 address ``a`` as a ``void *`` (a C library's object, e.g.
    MuJoCo's ``mjModel *``, whose address a parameter vector carries; compiled code only)."""
    if not isinstance(addr, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(addr), codegen


@intrinsic
def array_at(typingctx: Any, addr: Any, size: Any) -> Any:
    """``array_at(a, k)``: the k float64 at the int64 address ``a`` as a 1-D array without an
    owner (memory a C library owns, e.g. a field of MuJoCo's ``mjData``; compiled code only).

    The memory must stay allocated for as long as the array is used; no bounds check.
    """
    if not (isinstance(addr, types.Integer) and _index(size)):
        return None

    def codegen(context, builder, sig, args):
        data = builder.inttoptr(args[0], context.get_value_type(F8P))
        k = context.cast(builder, args[1], sig.args[1], types.intp)
        out = context.make_array(sig.return_type)(context, builder)
        intp = context.get_value_type(types.intp)
        populate_array(out, data=data, shape=[k], strides=[intp(8)], itemsize=intp(8),
                       meminfo=None)  # fmt: skip
        return out._getvalue()

    return F8(addr, size), codegen


@intrinsic
def call_c4(typingctx: Any, addr: Any, a: Any, b: Any, c: Any, d: Any) -> Any:
    """``call_c4(f, a, b, c, d)``: call the C function at address ``f`` (an int64, e.g. from
    :func:`float_bits` of a parameter vector's entry), ``int f(double *, double *, double *,
    double *)``, with four pointers (:func:`address`); returns its int as int64 (compiled code
    only).

    The address is a value, not a constant of the compiled code, so a law that calls a library
    loaded at run time (the ``exported`` controller's servo) is cached like any other. The
    caller must pass the address of a function of exactly that C signature, loaded for as long
    as the call can happen.
    """
    if not (isinstance(addr, types.Integer) and all(x == F8P for x in (a, b, c, d))):
        return None

    def codegen(context, builder, sig, args):
        from llvmlite import ir

        dbl = ir.PointerType(ir.DoubleType())
        fnty = ir.FunctionType(ir.IntType(32), [dbl, dbl, dbl, dbl])
        fn = builder.inttoptr(args[0], ir.PointerType(fnty))
        ret = builder.call(fn, list(args[1:]))
        return builder.sext(ret, ir.IntType(64))

    return types.int64(addr, a, b, c, d), codegen


def inline(func: Callable[..., Any]) -> Any:
    """``jit`` for a small helper of a hot path: inlined into its compiled callers.

    numba keeps a call between two compiled functions, with reference counting of every array
    argument; for the few-line helpers that the loop calls thousands of times per second
    (the integrator stages, the contact law, one joint's servo) that costs more than the
    helper itself, so they are inlined at numba's IR level (still callable from Python).
    """
    return numba.njit(inline="always", **_OPTIONS)(func)


def jit(*args: Any, **kwargs: Any) -> Any:
    """``numba.njit`` with adcc's options (cached, numpy error model).

    Used bare (``@jit``: lazy, compiled for the argument types of the first call) or with a
    signature (``@jit(sig)``: compiled eagerly, usable as a first-class function of that type).
    """
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return numba.njit(**_OPTIONS)(args[0])
    opts = dict(_OPTIONS)
    opts.update(kwargs)
    return numba.njit(*args, **opts)


class Kernel:
    """A law compiled for one fixed signature, on first use (not at import).

    The compiled dispatcher (:attr:`dispatcher`) is a first-class function of that signature:
    the compiled loop receives it as an argument, and Python code calls it directly. Compiling
    on first use keeps ``import adcc`` and ``adcc validate`` free of numba's start-up cost.

    Args:
        signature: The numba signature.
        func: The law, numba-compatible Python.
    """

    def __init__(self, signature, func, before: Callable[[], Any] | None = None):
        self.signature = signature
        #: Called before the law is compiled or loaded (e.g. to load the C library whose
        #: symbols it calls), in this process or in the child of :func:`compile_elsewhere`.
        self.before = before
        self._pending: _Child | None = None
        self.py_func = func
        self.__name__ = func.__name__
        self.__doc__ = func.__doc__
        self.__module__ = func.__module__
        self.__qualname__ = func.__qualname__
        self.__wrapped__ = func
        self._dispatcher = None

    @property
    def dispatcher(self) -> Any:
        """The compiled function (compiled or loaded from the cache on first access)."""
        if self._dispatcher is None:
            if self._pending is not None:  # compiled into the cache by a child process
                self._pending.wait_for(f"{self.__module__}:{self.__qualname__}")
                self._pending = None
            if self.before is not None:
                self.before()
            self._dispatcher = jit(self.signature)(self.py_func)
        return self._dispatcher

    def __call__(self, *args):
        return self.dispatcher(*args)


def kernel(
    signature: Any, before: Callable[[], Any] | None = None
) -> Callable[[Callable[..., Any]], Kernel]:
    """Decorator: a :class:`Kernel` of ``signature`` (``before``: see :attr:`Kernel.before`)."""

    def wrap(func):
        return Kernel(signature, func, before)

    return wrap


def compile_elsewhere(kernels: list[Kernel]) -> bool:
    """Compile ``kernels`` into the cache in a child process while this one goes on, when the
    cache does not hold them yet (the first run after an install); True if a child was
    started.

    numba compiles under one lock per process, so the laws of a run compile one after the
    other; the heaviest independent ones (the engine's step, some 25 s alone) compile on the
    other core instead. A kernel's :attr:`Kernel.dispatcher` waits for the child, then loads
    what it cached; if the child failed, it compiles here as it would have.
    """
    todo = [k for k in kernels if k._dispatcher is None and k._pending is None
            and not _is_cached(k)]  # fmt: skip
    if not todo or os.environ.get("ADCC_NO_BACKGROUND_COMPILE"):
        return False
    names = [f"{k.__module__}:{k.__qualname__}" for k in todo]
    code = "import sys; from adcc._jit import _compile_named; _compile_named(sys.argv[1:])"
    try:
        proc = subprocess.Popen([sys.executable, "-c", code, *names], stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                text=True)  # fmt: skip
    except OSError:
        return False
    child = _Child(proc)
    for k in todo:
        k._pending = child
    return True


class _Child:
    """The process of :func:`compile_elsewhere`: it prints each kernel's name once that
    kernel is in the cache, so a kernel waits for its own law, not for the whole list."""

    def __init__(self, proc: subprocess.Popen):
        self.proc = proc
        self.done: set[str] = set()
        atexit.register(self.close)  # the child goes on caching after this process ends

    def close(self) -> None:
        """Stop reading the child's names (it compiles on; its prints go nowhere)."""
        if self.proc.stdout is not None:
            with contextlib.suppress(OSError):
                self.proc.stdout.close()

    @property
    def returncode(self) -> int | None:
        return self.proc.returncode

    def wait_for(self, name: str) -> None:
        """Return once ``name`` is compiled into the cache, or the child has ended (then the
        caller compiles what is missing itself)."""
        stream = self.proc.stdout
        while name not in self.done and stream is not None:
            line = stream.readline()
            if not line:  # the child ended
                self.proc.wait()
                self.close()
                return
            self.done.add(line.strip())


def _is_cached(k: Kernel) -> bool:
    """Whether numba's cache holds an index for the kernel (``<file>.<qualname>-<line>.*.nbi``)."""
    stem = Path(k.py_func.__code__.co_filename).stem
    pattern = f"{stem}.{k.__qualname__}-*.nbi"
    return any(Path(numba.config.CACHE_DIR).rglob(pattern))


def _compile_named(names: list[str]) -> None:
    """The child of :func:`compile_elsewhere`: compile each ``module:qualname`` kernel (the
    module's :class:`Kernel` of that law, whatever its name there); exit 1 if any failed."""
    failed = False
    for name in names:
        module, _, attr = name.partition(":")
        try:
            mod = importlib.import_module(module)
            obj = getattr(mod, attr)
            if not isinstance(obj, Kernel):  # a module keeps its Kernel under another name
                obj = next(v for v in vars(mod).values()
                           if isinstance(v, Kernel) and v.py_func is obj)  # fmt: skip
            obj.dispatcher  # noqa: B018  (compiles into the cache)
            with contextlib.suppress(OSError):  # the parent may have ended: cache on
                print(name, flush=True)  # the parent's kernel of this law may go on
        except Exception:  # the parent compiles what the child could not; go on
            failed = True
    if failed:
        sys.exit(1)

"""Build of the optional Pinocchio shim (src/adcc/_kernel/pin_shim.cpp).

Everything else is in pyproject.toml. The shim is a tiny C API over Pinocchio's C++ (forward
dynamics, frame kinematics) that the numba-compiled simulation calls; it is compiled against
the C++ headers and libraries that the ``pin`` wheel ships (Eigen from ``cmeel-eigen``), both
build requirements. If it cannot be built (no compiler, no headers), the install still
succeeds and the same symbols are provided by ctypes callbacks over Pinocchio's Python
bindings (``optional=True``); ``adcc.dynamics.backend()`` tells which. Setting
``ADCC_NO_KERNEL`` skips the build.

The shim compiles Pinocchio's ABA passes itself (from its headers), so its compiler flags set
the speed of every RK4 stage: on an x86-64 machine that has them it uses the x86-64-v2
instructions (SSE3 to SSE4.2, POPCNT: every x86-64 CPU since about 2009), and it never reads
``errno`` nor traps on floating-point exceptions. Neither changes a result (no FMA, no AVX: the
alignment of Eigen's objects stays that of the ``pin`` wheel's library); the Pinocchio calls
of a 10 s UR5 run take about 6 % less (docs/sweep.md). The instructions are those of the
machine that builds, and the shim needs them where it runs (an x86-64 CPU without SSE4.2 would
stop with an illegal instruction): ``ADCC_KERNEL_PORTABLE=1`` leaves them out, for a build that
other machines will run (a wheel, an image).
"""

import os
import platform
import sys

from setuptools import Extension, setup


def _cmeel_prefix(marker: str) -> str | None:
    for p in sys.path:
        pref = os.path.join(p, "cmeel.prefix")
        if os.path.exists(os.path.join(pref, marker)):
            return pref
    return None


#: x86-64-v2 (/proc/cpuinfo's names; "pni" is SSE3) and the flags that enable it in GCC and clang.
_X86_64_V2 = {"pni": "-msse3", "ssse3": "-mssse3", "sse4_1": "-msse4.1", "sse4_2": "-msse4.2",
              "popcnt": "-mpopcnt", "cx16": "-mcx16", "lahf_lm": "-msahf"}  # fmt: skip


def _cpu_flags() -> list[str]:
    """The x86-64-v2 flags when this machine has every one of those instructions, else []."""
    portable = os.environ.get("ADCC_KERNEL_PORTABLE", "").strip().lower() not in ("", "0", "no")
    if portable or platform.machine() not in ("x86_64", "AMD64"):
        return []
    try:
        with open("/proc/cpuinfo") as f:
            line = next((ln for ln in f if ln.startswith("flags")), "")
    except OSError:  # not Linux: stay portable
        return []
    have = set(line.partition(":")[2].split())
    return list(_X86_64_V2.values()) if set(_X86_64_V2) <= have else []


def _extensions():
    if os.environ.get("ADCC_NO_KERNEL"):
        return []
    pin = _cmeel_prefix("include/pinocchio")
    eig = _cmeel_prefix("include/eigen3/Eigen")
    if pin is None or eig is None:
        print("adcc: pinocchio or Eigen headers not found; building without the Pinocchio shim")
        return []
    return [
        Extension(
            "adcc._kernel._pin_shim",
            sources=["src/adcc/_kernel/pin_shim.cpp"],
            include_dirs=[os.path.join(pin, "include"), os.path.join(eig, "include", "eigen3")],
            define_macros=[
                ("NDEBUG", None),
                ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
            ],
            library_dirs=[os.path.join(pin, "lib")],
            libraries=["pinocchio_default", "boost_serialization"],
            # installed layout: site-packages/adcc/_kernel/*.so, site-packages/cmeel.prefix/lib
            runtime_library_dirs=["$ORIGIN/../../cmeel.prefix/lib"],
            extra_compile_args=[
                "-std=c++17",
                "-O3",
                "-g0",
                "-Wno-deprecated-declarations",
                "-fno-math-errno",
                "-fno-trapping-math",
                *_cpu_flags(),
            ],
            language="c++",
            optional=True,
        )
    ]


setup(ext_modules=_extensions())

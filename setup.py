"""Build of the optional Pinocchio shim (src/adcc/_kernel/pin_shim.cpp).

Everything else is in pyproject.toml. The shim is a tiny C API over Pinocchio's C++ (forward
dynamics, frame kinematics) that the numba-compiled simulation calls; it is compiled against
the C++ headers and libraries that the ``pin`` wheel ships (Eigen from ``cmeel-eigen``), both
build requirements. If it cannot be built (no compiler, no headers), the install still
succeeds and the same symbols are provided by ctypes callbacks over Pinocchio's Python
bindings (``optional=True``); ``adcc.engines.dynamics.backend()`` tells which. Setting
``ADCC_NO_KERNEL`` skips the build.
"""

import os
import sys

from setuptools import Extension, setup


def _cmeel_prefix(marker: str) -> str | None:
    for p in sys.path:
        pref = os.path.join(p, "cmeel.prefix")
        if os.path.exists(os.path.join(pref, marker)):
            return pref
    return None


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
            extra_compile_args=["-std=c++17", "-O3", "-g0", "-Wno-deprecated-declarations"],
            language="c++",
            optional=True,
        )
    ]


setup(ext_modules=_extensions())

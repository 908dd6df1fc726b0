"""Plant engines: what integrates the arm and its contact, called from the compiled loop.

:mod:`adcc.dynamics` is the bridge from numba code to Pinocchio's C++ (a small C shim
built at install time, or the same symbols provided by Pinocchio's Python bindings).
"""

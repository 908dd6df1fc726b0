"""Named layouts of the flat vectors the compiled laws share: offsets made from declared fields.

A part's parameters, state and signals are flat float64 vectors whose layout only that part
knows. Written as literals (``jp[27]``, ``17 + 8 n``) a layout drifts from its docstring and
from the code that fills it; declared once as fields with sizes, its offsets come out of the
declaration::

    JOINT = layout("JointParams", kp=1, kd=1, gamma=1, gain_beta=3, ...)
    jp[JOINT.kp], view(jp, JOINT.gain_beta, JOINT.gain_beta + 3), JOINT.size

:func:`layout` makes an :class:`enum.IntEnum` whose members are the offsets (numba reads them
as compile-time constants, so a named offset costs nothing), with a member ``size`` for the
length. Blocks whose sizes depend on the number of joints n are declared with
:func:`joint_layout`: each field is ``(fixed, per_joint)`` entries, and its offset at n is
``layout.offset(name, n)`` in Python or ``at(L_NAME, n)`` in compiled code, with the module
constant ``L_NAME = layout.coefficients(name)``.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

from adcc._jit import inline

__all__ = ["JointLayout", "at", "joint_layout", "layout"]


def layout(name: str, **sizes: int) -> Any:
    """An IntEnum of the offsets of fields of the given sizes, in order; ``size``: the total.

    Typed ``Any``: the members are made at run time, so a type checker cannot see them.

    Args:
        name: The layout's name (the enum's).
        **sizes: Field name → number of entries (≥ 1).
    """
    offsets, k = {}, 0
    for field, size in sizes.items():
        if int(size) < 1:
            raise ValueError(f"{name}.{field}: a size >= 1, got {size}")
        offsets[field] = k
        k += int(size)
    offsets["size"] = k
    enum = IntEnum(name, offsets)  # type: ignore[misc]
    enum.sizes = dict(sizes)  # type: ignore[attr-defined]
    return enum


class JointLayout:
    """Offsets of fields whose sizes are ``fixed + per_joint · n`` (a vector of an n-joint
    arm), in declaration order.

    Args:
        name: The layout's name.
        **fields: Field name → ``(fixed, per_joint)`` entries.
    """

    def __init__(self, name: str, **fields: tuple[int, int]):
        self.name = name
        self.fields = dict(fields)
        self._coefficients: dict[str, tuple[int, int]] = {}
        a = b = 0
        for field, (fixed, per_joint) in fields.items():
            self._coefficients[field] = (a, b)
            a += int(fixed)
            b += int(per_joint)
        self._coefficients["size"] = (a, b)

    def coefficients(self, field: str) -> tuple[int, int]:
        """(a, b) of the offset a + b·n of ``field`` (``size``: the length)."""
        return self._coefficients[field]

    def offset(self, field: str, n: int) -> int:
        """The offset of ``field`` in the vector of an n-joint arm."""
        a, b = self._coefficients[field]
        return a + b * int(n)

    def size(self, n: int) -> int:
        """The vector's length for n joints."""
        return self.offset("size", n)

    def slices(self, n: int) -> dict[str, slice]:
        """Every field's slice for n joints."""
        out = {}
        for field, (fixed, per_joint) in self.fields.items():
            k = self.offset(field, n)
            out[field] = slice(k, k + int(fixed) + int(per_joint) * int(n))
        return out


def joint_layout(name: str, **fields: tuple[int, int]) -> JointLayout:
    """A :class:`JointLayout` (offsets a + b·n)."""
    return JointLayout(name, **fields)


@inline
def at(coefficients: tuple[int, int], n: int) -> int:
    """The offset a + b·n of a :class:`JointLayout` field in compiled code, from the module
    constant ``(a, b)`` its :meth:`JointLayout.coefficients` gives."""
    return coefficients[0] + coefficients[1] * n

"""What a part's configuration is made of: strict pydantic models and the field types they use.

Every part (a controller, a surface, a force profile or path, a sensor, a fault, an engine, the
generator) declares its own section of the scenario file as a :class:`Spec` beside its law;
:mod:`adcc.scenario.schema` assembles the scenario from them, with the parts of one kind as a
discriminated union on their name (``controller: {type: impedance, gains: {...}}``).

One rule for numbers in every file and option: a number is written as a number. Specs are
strict: ``'10'`` (a quoted number) is text, ``true`` is not 1, and an integer field does not
take ``5.0``; NaN and infinities are refused unless a field says otherwise (``.inf``: no limit).

A field can say in words what it takes (the one-line error's "expected …") with
:func:`expect`, e.g. ``rough_inertia: ... = Field(None, json_schema_extra=expect("..."))``;
otherwise the words are made from its type (``a number > 0``).

Checks that need to know the arm (a list with one entry per joint) read the number of joints
from the validation context, :func:`joints` (the scenario validates its ``robot`` first).
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, create_model
from pydantic.json_schema import JsonDict
from pydantic_core import PydanticCustomError

__all__ = [
    "NonNegative",
    "PerJoint",
    "PerJointNonNegative",
    "PerJointPositive",
    "Positive",
    "Spec",
    "Vector2",
    "Vector3",
    "expect",
    "joints",
    "per_joint_length",
    "refuse",
    "tagged",
]

#: A number > 0.
Positive = Annotated[float, Field(gt=0.0)]
#: A number ≥ 0.
NonNegative = Annotated[float, Field(ge=0.0)]
#: One number for every joint, or a list of one per joint.
PerJoint = list[float] | float
#: The same, each > 0.
PerJointPositive = list[Positive] | Positive
#: The same, each ≥ 0.
PerJointNonNegative = list[NonNegative] | NonNegative
#: A point or direction in the world frame [m] (3 numbers).
Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]
#: A point in surface coordinates [m] (1 or 2 numbers: planar arms use one).
Vector2 = Annotated[list[float], Field(min_length=1, max_length=2)]


class Spec(BaseModel):
    """Base of every section of a scenario file: frozen, unknown keys refused, strict.

    Subclasses list their fields with types, defaults, units in the docstring, and (where the
    type does not say it) :func:`expect`.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    #: The field of the parts' union that names the part (``type``, ``shape``, ``profile``);
    #: set by :func:`tagged` on the members it makes.
    tag_field: ClassVar[str | None] = None

    def arguments(self) -> dict[str, Any]:
        """The fields as plain values, without the tag (the part's constructor arguments)."""
        out = self.model_dump()
        if self.tag_field is not None:
            out.pop(self.tag_field, None)
        return out


def expect(text: str) -> JsonDict:
    """``json_schema_extra`` that says in words what a field takes (the error's "expected")."""
    return {"expected": text}


def tagged(spec: type[Spec], field: str, name: str) -> type[Spec]:
    """A member of a discriminated union: ``spec`` with ``field: Literal[name]``.

    A part declares its fields only (``class Spec(ControllerSpec): gains: ...``); the
    registry's name becomes the literal the scenario's union is discriminated on.
    """
    model = create_model(
        f"{spec.__name__}_{name}".replace(":", "_").replace(".", "_"),
        __base__=spec,
        __module__=spec.__module__,
        **{field: (Literal[name], name)},  # type: ignore[call-overload]
    )
    model.tag_field = field
    model.__doc__ = spec.__doc__
    return model


def joints(info: ValidationInfo) -> int | None:
    """The number of joints of the scenario's arm, from the validation context (or None when a
    section is validated on its own)."""
    context = info.context if info is not None else None
    if isinstance(context, dict):
        n = context.get("joints")
        return int(n) if n is not None else None
    return None


def per_joint_length(value: Any, n: int | None, what: str = "numbers") -> str | None:
    """Why ``value`` (one number or a list) is not one per joint of an n-joint arm, or None."""
    if n is None or not isinstance(value, list) or len(value) == n:
        return None
    return f"one number or a list of {n} {what} (one per joint)"


def refuse(expected: str, hint: str | None = None) -> PydanticCustomError:
    """The error a spec's validator raises: the scenario's one-line error then says
    ``<field>: got <value>, expected <expected> (<hint>)`` with the field and value where it
    was raised."""
    return PydanticCustomError("adcc", "{expected}", {"expected": expected, "hint": hint})

"""Exception hierarchy of adcc.

Every error that adcc raises on purpose derives from :class:`AdccError`. Messages carry the
bad value, the valid range and a hint, so that the CLI can print them on one line. A value is
echoed short (:func:`brief`): an error about a 50 MB string or a list of a million numbers is
still one readable line, and building it costs no more than the line.
"""

from __future__ import annotations

from typing import Any, cast

#: The longest echo of a bad value in a message [characters].
ECHO_LIMIT = 120


class Said(str):
    """Text that a message shows as it is, without quotes (``got <Said>``): a description of
    a value rather than the value, e.g. ``more than 100000 values``."""

    __slots__ = ()

    def __repr__(self) -> str:
        return str(self)


def brief(value: object, limit: int = ECHO_LIMIT) -> str:
    """``repr(value)`` cut to about ``limit`` characters, without building the whole repr.

    Strings are cut and say their length, containers show their first items and their size,
    NumPy values are shown as the plain numbers they hold. Nested deeper than 4 levels is
    ``...``.
    """
    return _brief(value, max(limit, 16), 0)


def _brief(value: object, room: int, depth: int) -> str:
    if isinstance(value, Said):
        return str(value)[:room]
    tolist = getattr(value, "tolist", None)  # NumPy scalars and arrays: their plain values
    if tolist is not None and type(value).__module__ == "numpy":
        size = getattr(value, "size", 1)
        if size > 64:  # only the first items (a huge array is never converted whole)
            flat = cast(Any, value).reshape(-1)[:8].tolist()
            return _brief_items(flat, "[", "]", room, depth, size)
        value = tolist()
    if isinstance(value, str):
        if len(value) <= room:
            return repr(value)
        return f"{value[: room - 24]!r}... ({len(value)} characters)"
    if depth >= 4 and isinstance(value, dict | list | tuple):
        return "..."
    if isinstance(value, dict):
        return _brief_items(list(_first(value.items(), 16)), "{", "}", room, depth, len(value))
    if isinstance(value, list | tuple):
        open_, close = ("[", "]") if isinstance(value, list) else ("(", ")")
        return _brief_items(list(_first(value, 16)), open_, close, room, depth, len(value))
    text = repr(value)
    return text if len(text) <= room else text[: room - 3] + "..."


def _first(items, n: int):
    for k, item in enumerate(items):
        if k == n:
            return
        yield item


def _brief_items(items: list, open_: str, close: str, room: int, depth: int, size: int) -> str:
    parts: list[str] = []
    used = 2
    for item in items:
        if isinstance(item, tuple) and open_ == "{":
            key, val = item
            text = f"{_brief(key, 40, depth + 1)}: {_brief(val, max(room - used, 16), depth + 1)}"
        else:
            text = _brief(item, max(room - used, 16), depth + 1)
        if used + len(text) > room and parts:
            break
        parts.append(text)
        used += len(text) + 2
    if len(parts) < size:
        parts.append(f"... ({size} items)")
    return open_ + ", ".join(parts) + close


class AdccError(Exception):
    """Base class of all adcc errors."""


class ConfigError(AdccError, ValueError):
    """A scenario field or a constructor argument has an invalid value.

    Args:
        field: Dotted name of the offending field, e.g. ``"surface.stiffness"``.
        value: The offending value (echoed short: :func:`brief`).
        expected: What would have been valid (a range, a list of names, ...).
        hint: Optional advice on how to fix it.
    """

    def __init__(self, field: str, value: object, expected: str, hint: str | None = None):
        self.field = field
        self.value = value
        self.expected = expected
        self.hint = hint
        msg = f"{field}: got {brief(value)}, expected {expected}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


class ModelError(AdccError):
    """A robot model cannot be built or used (missing file, unknown frame, bad joints)."""


class PlanningError(AdccError):
    """A reference trajectory cannot be planned (unreachable or singular target).

    Args:
        message: What failed, in words.
        time: The time [s] of the target that failed, if the failure is at one (the builder
            names the field behind it from this: the approach, or the path), else None.
    """

    def __init__(self, message: str, time: float | None = None):
        super().__init__(message)
        self.time = time


class SimulationError(AdccError):
    """The simulation failed (non-finite state, integrator failure)."""


class FieldModelError(ModelError, ConfigError):
    """A :class:`ModelError` traced to the scenario field that caused it (``robot.urdf``,
    ``robot.tool_frame``): still a ModelError, and a one-line ConfigError message."""


class FieldPlanningError(PlanningError, ConfigError):
    """A :class:`PlanningError` traced to the scenario field that caused it (``surface.point``,
    ``task.path``, ``task.approach.height``, ``controller.coupling_check``): still a
    PlanningError, and a one-line ConfigError message."""

    def __init__(self, field: str, value: object, expected: str, hint: str | None = None):
        ConfigError.__init__(self, field, value, expected, hint=hint)
        self.time = None


class ExportError(ConfigError):
    """An exported servo (``controller: {type: exported, from: DIR}``) cannot be used: one
    line naming the field (``controller.from``, ``controller.compiler``)."""


class ExportMissingError(ExportError):
    """``controller.from`` does not name a folder written by ``adcc export --target c``."""


class CompilerMissingError(ExportError):
    """The C compiler (``controller.compiler``, ``$CC``, ``cc``) cannot be run."""


class ExportCompileError(ExportError):
    """The exported sources do not compile (the compiler's first error is in the message)."""

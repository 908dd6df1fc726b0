"""The registries of the task profiles, and factories that check parameters by their specs.

A scenario names its profiles, e.g. ``task.force = {profile: ramp, start: 1, end: 10,
duration: 2}`` and ``task.path = {profile: line, start: [0.0], end: [0.2]}``; each profile
registers itself (:data:`FORCE_PROFILES`, :data:`PATHS`) and declares its parameters in its
``Spec``. The factories below validate a mapping by that spec and build the object; a bad name
or parameter is a :class:`~adcc.exceptions.ConfigError` naming the offending field.
"""

from __future__ import annotations

from adcc.tasks.force_profile import FORCE_PROFILES, ForceProfile
from adcc.tasks.path import PATHS, Path
from adcc.validation import validate

__all__ = ["FORCE_PROFILES", "PATHS", "make_force_profile", "make_path"]


def make_force_profile(profile: str, **params: object) -> ForceProfile:
    """Build a force profile from its scenario name and parameters.

    Args:
        profile: A name of :data:`FORCE_PROFILES` (``constant``, ``ramp``, ``sine``,
            ``steps``).
        **params: The profile's parameters, e.g. ``value=5.0`` [N].

    Raises:
        ConfigError: Unknown name (field ``task.force.profile``), unknown or missing
            parameter, or invalid value (field ``task.force.<parameter>``).
    """
    FORCE_PROFILES.resolve(profile)
    spec = validate(FORCE_PROFILES.spec(profile), {"profile": profile, **params},
                    prefix=("task", "force"))  # fmt: skip
    return spec.build()


def make_path(profile: str, duration: float, **params: object) -> Path:
    """Build a path from its scenario name and parameters.

    Args:
        profile: A name of :data:`PATHS` (``hold``, ``line``, ``circle``, ``sine``).
        duration: Duration of the task [s]; passed to the paths that take it (``line``,
            ``sine``), ignored by the others.
        **params: The path's parameters, e.g. ``start=[0.0], end=[0.2]`` [m].

    Raises:
        ConfigError: Unknown name (field ``task.path.profile``), unknown or missing
            parameter, or invalid value (field ``task.path.<parameter>``).
    """
    PATHS.resolve(profile)
    spec = validate(PATHS.spec(profile), {"profile": profile, **params},
                    prefix=("task", "path"))  # fmt: skip
    return spec.build(duration)

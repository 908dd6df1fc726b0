"""The registry of controllers by the name a scenario uses (``controller.type``).

A controller joins it where it is defined, with ``@CONTROLLERS.register``; another package adds
one through the entry-point group ``adcc.controllers``; a scenario may name one by its import
path (``controller: {type: "my_module:MyController"}``): :class:`adcc.registry.Registry`.
"""

from __future__ import annotations

from adcc.controllers.controller import Controller
from adcc.registry import Registry

CONTROLLERS: Registry[type[Controller]] = Registry(
    "controller", "controller.type", Controller, "adcc.controllers"
)

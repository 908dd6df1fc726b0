"""Registries of parts by the name a scenario file uses, open to other packages.

Each kind of part has one :class:`Registry`: controllers (``controller.type``), surfaces
(``surface.shape``), force profiles and paths (``task.force.profile``, ``task.path.profile``),
engines (``simulation.engine``). A part joins its registry where it is defined, with the
registry's decorator::

    from adcc.controllers import CONTROLLERS

    @CONTROLLERS.register
    class MyController(Controller):
        name = "my_controller"
        ...

Another installed package adds parts through an entry-point group ``adcc.<kind>s`` (the
pattern of pytest plugins): in its ``pyproject.toml``::

    [project.entry-points."adcc.controllers"]
    my_controller = "my_package.my_module:MyController"

and a scenario may name a class by its import path, ``controller: {type: "my_module:MyController"}``
(the module is imported from ``sys.path``, as Python would). Entry points and import paths are
resolved only when a name is not registered yet, so a run that uses the built-in parts never
scans the installed packages.
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from adcc.exceptions import ConfigError

if TYPE_CHECKING:
    from adcc.spec import Spec

T = TypeVar("T", bound=type)

#: A name that is an import path: ``module.sub:Class``.
IMPORT_SEPARATOR = ":"


class Registry(Mapping[str, T], Generic[T]):
    """Parts of one kind by name: a read-only mapping with a ``register`` decorator.

    Args:
        kind: What the parts are, for messages (``"controller"``).
        field: The scenario field that names one (``"controller.type"``); its last part is the
            tag that the scenario's union of the members' specs is discriminated on.
        base: The class every member derives from (checked when one registers).
        group: The entry-point group other packages add members through
            (``"adcc.controllers"``).
    """

    def __init__(self, kind: str, field: str, base: type, group: str):
        self.kind = kind
        self.field = field
        self.tag = field.rpartition(".")[2]
        self.base = base
        self.group = group
        self._members: dict[str, T] = {}
        self._entry_points_loaded = False
        self._specs: dict[str, tuple[type, type]] = {}
        #: Incremented whenever a member joins (the scenario schema is rebuilt then).
        self.version = 0

    # -- registration ---------------------------------------------------------------------
    def register(self, cls: T | None = None, *, name: str | None = None) -> Any:
        """Add a class under ``name`` (default: its ``name`` attribute); usable bare
        (``@REGISTRY.register``) or with a name (``@REGISTRY.register(name="x")``).

        Raises:
            ConfigError: the class is not a subclass of the registry's base, has no name, or
                the name is taken by another class.
        """

        def add(c: T) -> T:
            key = name or getattr(c, "name", None)
            if not isinstance(c, type) or not issubclass(c, self.base):
                raise ConfigError(self.field, getattr(c, "__name__", c),
                                  f"a subclass of {self.base.__name__}")  # fmt: skip
            if not isinstance(key, str) or not key:
                raise ConfigError(self.field, c.__name__, f"a {self.kind} class with a name",
                                  hint="set the class attribute name")  # fmt: skip
            old = self._members.get(key)
            if old is not None and old is not c and _qualname(old) != _qualname(c):
                raise ConfigError(self.field, key, f"a {self.kind} name not taken yet",
                                  hint=f"{key!r} is {_qualname(old)}")  # fmt: skip
            self._members[key] = c
            self.version += 1
            return c

        return add if cls is None else add(cls)

    def unregister(self, name: str) -> None:
        """Remove a member (tests that define a part of their own clean up with it)."""
        if self._members.pop(name, None) is not None:
            self.version += 1

    def __setitem__(self, name: str, cls: T) -> None:
        """``REGISTRY[name] = cls``: :meth:`register` under ``name`` (what pytest's
        ``monkeypatch.setitem`` does), replacing a member of that name."""
        self._members.pop(name, None)
        self.register(cls, name=name)

    def __delitem__(self, name: str) -> None:
        if name not in self._members:
            raise KeyError(name)
        self.unregister(name)

    # -- lookup -----------------------------------------------------------------------------
    def resolve(self, name: object) -> T:
        """The class registered as ``name``; an import path (``module:Class``) or an entry
        point of :attr:`group` joins the registry on first use.

        Raises:
            ConfigError: naming :attr:`field`, with the registered names.
        """
        if isinstance(name, str) and name in self._members:
            return self._members[name]
        if isinstance(name, str) and IMPORT_SEPARATOR in name:
            return self._import(name)
        if not self._entry_points_loaded:
            self.load_entry_points()
            if isinstance(name, str) and name in self._members:
                return self._members[name]
        hint = f"or a {self.kind} class by its import path, module:Class"
        raise ConfigError(self.field, name, f"one of {sorted(self._members)}", hint=hint)

    def _import(self, path: str) -> T:
        module, _, attr = path.partition(IMPORT_SEPARATOR)
        try:
            obj = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError, ValueError) as err:
            raise ConfigError(self.field, path, f"an importable {self.kind} class, module:Class",
                              hint=f"{type(err).__name__}: {err}") from None  # fmt: skip
        return self.register(obj, name=path)

    def load_entry_points(self) -> None:
        """Register the members other installed packages declare (group :attr:`group`)."""
        self._entry_points_loaded = True
        for ep in importlib.metadata.entry_points(group=self.group):
            if ep.name in self._members:
                continue
            try:
                cls = ep.load()
            except Exception as err:  # a broken plugin must not break adcc
                raise ConfigError(self.field, ep.name, f"a {self.kind} plugin that loads",
                                  hint=f"entry point {ep.value}: {err}") from None  # fmt: skip
            self.register(cls, name=ep.name)

    def names(self) -> list[str]:
        """The registered names, sorted (entry points included)."""
        if not self._entry_points_loaded:
            self.load_entry_points()
        return sorted(self._members)

    # -- Mapping ----------------------------------------------------------------------------
    def __getitem__(self, name: str) -> T:
        try:
            return self.resolve(name)
        except ConfigError:
            raise KeyError(name) from None

    def __contains__(self, name: object) -> bool:
        try:
            self.resolve(name)
        except ConfigError:
            return False
        return True

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def members(self) -> dict[str, T]:
        """The registered classes by name (a copy)."""
        self.names()
        return dict(self._members)

    # -- specs ------------------------------------------------------------------------------
    def spec(self, name: str) -> type[Spec]:
        """The spec of member ``name`` as a member of the union: its class's ``Spec`` with the
        tag field a one-value Literal (:func:`adcc.spec.tagged`; made once per class)."""
        from adcc.spec import tagged

        cls = self.resolve(name)
        made = self._specs.get(name)
        if made is None or made[0] is not cls:
            made = (cls, tagged(cls.Spec, self.tag, name))  # type: ignore[attr-defined]
            self._specs[name] = made
        return made[1]

    def union(self, names: Iterable[str] | None = None) -> Any:
        """The discriminated union (on :attr:`tag`) of the members' specs (``names``: these
        members only; default all), an annotation for a pydantic field."""
        from typing import Annotated, Union

        from pydantic import Field

        specs = tuple(self.spec(k) for k in (self.names() if names is None else names))
        if len(specs) == 1:
            return specs[0]
        return Annotated[Union[specs], Field(discriminator=self.tag)]  # noqa: UP007

    def where(self, predicate: Callable[[T], bool]) -> list[str]:
        """The names of the members for which ``predicate(cls)`` holds, sorted."""
        return [k for k in self.names() if predicate(self._members[k])]

    def __repr__(self) -> str:
        return f"Registry({self.kind}: {', '.join(sorted(self._members))})"


def _qualname(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"

"""Registries by decorator: descriptors, scenes and controllers are found by name.

A module registers what it defines where it defines it::

    @DESCRIPTORS.register("points", settings=PointsDescriptorConfig)
    class PointsDescriptor: ...

and the package's ``__init__`` imports its modules, so that adding one is one new file and
one import line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Entry(Generic[T]):
    """What was registered under ``name``, and what the registration said about it."""

    name: str
    target: T
    meta: dict[str, Any] = field(default_factory=dict)


class Registry(Generic[T]):
    """Names to registered objects, in registration order."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry[T]] = {}

    def register(self, name: str, **meta: Any) -> Callable[[T], T]:
        """Decorator: register the decorated object under ``name`` with ``meta``."""

        def add(target: T) -> T:
            if name in self._entries:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self._entries[name] = Entry(name, target, dict(meta))
            return target

        return add

    def __getitem__(self, name: str) -> Entry[T]:
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(f"unknown {self.kind} {name!r} (known: {', '.join(self.names())})") from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def names(self) -> tuple[str, ...]:
        return tuple(self._entries)

    def entries(self) -> tuple[Entry[T], ...]:
        return tuple(self._entries.values())

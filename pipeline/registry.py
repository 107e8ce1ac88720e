"""Registries by name: descriptors, scenes and controllers, each module imported when asked for.

A registry is a table of names and the modules that define them, kept in its package's
``__init__``; a module registers what it defines where it defines it::

    @DESCRIPTORS.register("points", settings=PointsDescriptorConfig)
    class PointsDescriptor: ...

Looking a name up imports its module then, and no other: a stage imports the descriptor,
scene or controller it uses, so editing another one leaves the stage up to date (dvc.yaml's
code deps are each stage's imports, ``tests/test_dvc_deps.py``). Adding one is one new file
and one line in the table.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Entry(Generic[T]):
    """What was registered under ``name``, and what the registration said about it."""

    name: str
    target: T
    meta: dict[str, Any] = field(default_factory=dict)


class Registry(Generic[T]):
    """Names to registered objects, in the order of the table; a name's module is imported on first use."""

    def __init__(self, kind: str, modules: Mapping[str, str]) -> None:
        self.kind = kind
        self._modules = dict(modules)  # name → the module that registers it
        self._entries: dict[str, Entry[T]] = {}

    def register(self, name: str, **meta: Any) -> Callable[[T], T]:
        """Decorator: register the decorated object under ``name`` with ``meta``."""

        def add(target: T) -> T:
            module = getattr(target, "__module__", None)
            if self._modules.get(name) != module:
                raise ValueError(
                    f"{self.kind} {name!r} is registered by {module}, but the table says "
                    f"{self._modules.get(name, 'nothing')}: add it to the {self.kind} table"
                )
            if name in self._entries:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self._entries[name] = Entry(name, target, dict(meta))
            return target

        return add

    def __getitem__(self, name: str) -> Entry[T]:
        if name not in self._entries:
            # __import__, not importlib.import_module: `python -X importtime` notes only the former,
            # and tests/test_pipeline_dvc.py checks what each stage imports by it
            __import__(self.module(name))
            if name not in self._entries:
                raise KeyError(f"{self._modules[name]} does not register the {self.kind} {name!r}")
        return self._entries[name]

    def __contains__(self, name: object) -> bool:
        return name in self._modules

    def names(self) -> tuple[str, ...]:
        """Every name in the table (importing nothing)."""
        return tuple(self._modules)

    def module(self, name: str) -> str:
        """The module that defines ``name`` (importing nothing)."""
        if name not in self._modules:
            raise KeyError(f"unknown {self.kind} {name!r} (known: {', '.join(self.names())})")
        return self._modules[name]

    def entries(self) -> tuple[Entry[T], ...]:
        """Every entry, each module imported: for tools and tests that need them all."""
        return tuple(self[name] for name in self._modules)

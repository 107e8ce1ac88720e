"""Global image descriptors, one module a descriptor, found by name.

A descriptor's module is imported when its name is first asked for (:mod:`pipeline.registry`),
so a stage imports the descriptors it computes and no other. :mod:`.base` says what a
descriptor is and checks what it returns.

To add one: write ``pipeline/descriptors/<name>.py`` (settings, computation, reference state,
marks; registered with ``@DESCRIPTORS.register``) and add its name to the table below.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pipeline.registry import Registry

if TYPE_CHECKING:
    from pipeline.descriptors.base import Descriptor
    from pipeline.settings import Section

# name → the module that registers it (the order error messages list them in)
DESCRIPTORS: Registry[type] = Registry(
    "descriptor",
    {
        "correlation": "pipeline.descriptors.correlation",
        "fourier": "pipeline.descriptors.fourier",
        "moments": "pipeline.descriptors.moments",
        "moments_hi": "pipeline.descriptors.moments",
        "moments_raw": "pipeline.descriptors.moments",
        "points": "pipeline.descriptors.points",
    },
)
# The ``descriptors.<key>`` section a descriptor reads, where the key is not its name: the
# moments variants share one.
SHARED_SETTINGS = {"moments_hi": "moments", "moments_raw": "moments"}

DESCRIPTOR_NAMES: tuple[str, ...] = DESCRIPTORS.names()


def settings_key(name: str) -> str:
    """The ``descriptors.<key>`` params section that descriptor ``name`` reads (importing nothing)."""
    DESCRIPTORS.module(name)  # an unknown name: a KeyError naming the known ones
    return SHARED_SETTINGS.get(name, name)


def settings_keys() -> tuple[str, ...]:
    """The keys of the ``descriptors`` section, one a settings class."""
    return tuple(dict.fromkeys(settings_key(n) for n in DESCRIPTOR_NAMES))


def descriptor_for_key(key: str) -> str:
    """A descriptor that reads ``descriptors.<key>`` (its module defines the key's settings)."""
    return next(n for n in DESCRIPTOR_NAMES if settings_key(n) == key)


def settings_class(name: str) -> type[Section]:
    """The settings class of descriptor ``name`` (imports its module)."""
    cls: type[Section] = DESCRIPTORS[name].meta["settings"]
    return cls


def build_descriptor(name: str, settings: Section | None = None) -> Descriptor:
    """The descriptor ``name`` with ``settings`` (its section's defaults if None)."""
    entry = DESCRIPTORS[name]
    cls = entry.meta["settings"]
    if settings is None:
        settings = cls()
    elif not isinstance(settings, cls):
        raise TypeError(f"descriptor {name!r} takes {cls.__name__}, got {type(settings).__name__}")
    descriptor: Descriptor = entry.target(settings=settings, name=name)
    return descriptor


__all__ = [
    "DESCRIPTORS",
    "DESCRIPTOR_NAMES",
    "SHARED_SETTINGS",
    "build_descriptor",
    "descriptor_for_key",
    "settings_class",
    "settings_key",
    "settings_keys",
]

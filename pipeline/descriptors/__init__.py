"""Global image descriptors, one module a descriptor, found by name (:mod:`.base`).

To add one: write ``pipeline/descriptors/<name>.py`` (settings, computation, reference state,
marks; registered with ``@DESCRIPTORS.register``) and import it below.
"""

from __future__ import annotations

# Registration order is the order of DESCRIPTOR_NAMES: the paper's order.
from pipeline.descriptors import correlation, fourier, moments, points  # noqa: F401,I001  (registration)
from pipeline.descriptors.base import (
    DESCRIPTORS,
    Descriptor,
    build_descriptor,
    checked_state,
    checked_values,
    checked_values_of,
    settings_class,
    settings_key,
)

DESCRIPTOR_NAMES: tuple[str, ...] = DESCRIPTORS.names()

__all__ = [
    "DESCRIPTORS",
    "DESCRIPTOR_NAMES",
    "Descriptor",
    "build_descriptor",
    "checked_state",
    "checked_values",
    "checked_values_of",
    "settings_class",
    "settings_key",
]
